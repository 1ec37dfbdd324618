//! Dryden turbulence in the plant (requests/sim-plant.md #1): with light turbulence (W20 =
//! 7.7 m/s) the plant blew up (15 g on the ground, 30 m/s gusts, NaN truth). These runs stay
//! finite and physical, and the gusts seen by the helicopter have the MIL-F-8785C intensities.

use akro_frames::ActuatorCmd;
use akro_params::{HeliParams, G_M_S2};
use sim_plant::wind::dryden_scales;
use sim_plant::{InitialState, Plant, PlantError, SimConfig, Turbulence, WindConfig};

const DT: f64 = 0.02;
const LIGHT_W20: f64 = 7.7;

fn turbulent(seed: u64, w20_m_s: f64) -> SimConfig {
    SimConfig { seed, wind: WindConfig { steady_ned_m_s: [0.0; 3], turbulence: Some(Turbulence { w20_m_s }) }, ..Default::default() }
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn finite(p: &Plant) -> bool {
    let t = p.truth();
    t.pos_ned_m.iter().chain(&t.vel_ned_m_s).chain(&t.q_eb).chain(&t.omega_b_rad_s).chain(&t.accel_b_m_s2).all(|v| v.is_finite())
        && t.thrust_n.is_finite()
        && p.wind_ned_m_s().iter().all(|v| v.is_finite())
}

/// Disarmed (zero commands) on the ground for `secs`: (max |specific force|, max height above
/// ground, max horizontal drift, always touching).
fn rest_on_ground(seed: u64, w20_m_s: f64, secs: f64) -> (f64, f64, f64, bool) {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, turbulent(seed, w20_m_s)).unwrap();
    let (mut f_max, mut h_max, mut drift_max, mut touching) = (0.0f64, 0.0f64, 0.0f64, true);
    for _ in 0..(secs / DT) as usize {
        let frame = plant.step(&ActuatorCmd::default(), DT).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(finite(&plant), "seed {seed}: {:?}", plant.truth());
        let t = plant.truth();
        f_max = f_max.max(norm(t.accel_b_m_s2));
        // The IMU frame (interval mean) must not see the spikes either.
        let a = frame.imu.accel_b_m_s2;
        f_max = f_max.max(norm([a[0] as f64, a[1] as f64, a[2] as f64]) - 0.5);
        h_max = h_max.max(-t.pos_ned_m[2]);
        drift_max = drift_max.max(t.pos_ned_m[0].hypot(t.pos_ned_m[1]));
        touching &= t.on_ground;
    }
    (f_max, h_max, drift_max, touching)
}

#[test]
fn disarmed_on_the_ground_in_light_turbulence_stays_down_below_2_g() {
    // 1012 and 1007 are the seeds of the request (15 g at 4.6 s; NaN); 2 and 3 blew up here.
    for seed in [1012, 1007, 2, 3] {
        let (f_max, h_max, drift, touching) = rest_on_ground(seed, LIGHT_W20, 60.0);
        println!("seed {seed}: 60 s on the ground: max |f| {:.2} g, max height {h_max:.2e} m, drift {drift:.3} m", f_max / G_M_S2);
        assert!(f_max < 2.0 * G_M_S2, "seed {seed}: {f_max} m/s²");
        assert!(touching && h_max < 0.01, "seed {seed}: left the ground ({h_max} m)");
        assert!(drift < 0.5, "seed {seed}: slid {drift} m");
    }
}

/// Open-loop hover at `h_m` for `secs` holding the trim: per sample the gust in the gust frame
/// (u north as the steady wind is calm, v east, w down) divided by the MIL-F-8785C σ at the
/// helicopter's height then. Returns the sums of squares and the sample count.
fn hover_gusts(seed: u64, h_m: f64, secs: f64) -> ([f64; 3], usize) {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, turbulent(seed, LIGHT_W20)).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -h_m], q_eb: trim.q_eb, ..Default::default() }).unwrap();
    let (mut ss, mut n) = ([0.0; 3], 0);
    for _ in 0..(secs / DT) as usize {
        plant.step(&trim.cmd, DT).unwrap_or_else(|e| panic!("seed {seed}, {h_m} m: {e}"));
        assert!(finite(&plant), "seed {seed}, {h_m} m: {:?}", plant.truth());
        let h = -plant.truth().pos_ned_m[2];
        let (_, (s_uv, s_w)) = dryden_scales(h, LIGHT_W20);
        let g = plant.wind_ned_m_s();
        for (i, s) in [s_uv, s_uv, s_w].into_iter().enumerate() {
            ss[i] += (g[i] / s).powi(2);
        }
        n += 1;
    }
    (ss, n)
}

#[test]
fn open_loop_hover_in_light_turbulence_is_finite_with_mil_f_8785c_gusts() {
    // Ensemble over seeds (each run starts in the stationary distribution): the correlation times
    // in hover (L/V_min, V_min = 5 m/s: 13.5 s/2 s for u/w at 10 m, 40 s/10 s at 50 m) are
    // comparable to the 30 s of one run.
    // 200 runs: standard error of each σ ≤ 5 % (u: about one independent sample per run).
    const SEEDS: u64 = 200;
    for (h_m, seed_base) in [(10.0, 10_000), (50.0, 20_000)] {
        let (mut ss, mut n) = ([0.0; 3], 0);
        for seed in 0..SEEDS {
            let (s, k) = hover_gusts(seed_base + seed, h_m, 30.0);
            (0..3).for_each(|i| ss[i] += s[i]);
            n += k;
        }
        let ratio = ss.map(|s| (s / n as f64).sqrt());
        let ((l_uv, l_w), (s_uv, s_w)) = dryden_scales(h_m, LIGHT_W20);
        println!(
            "hover at {h_m} m ({SEEDS} seeds x 30 s): sigma_u/v/w over MIL-F-8785C = {:.3} {:.3} {:.3} (nominal {s_uv:.3}/{s_uv:.3}/{s_w:.3} m/s, L {l_uv:.1}/{l_w:.1} m)",
            ratio[0], ratio[1], ratio[2]
        );
        for (name, r) in ["u", "v", "w"].iter().zip(ratio) {
            assert!((r - 1.0).abs() < 0.15, "{h_m} m: sigma_{name} ratio {r}");
        }
    }
}

#[test]
fn fifty_seeds_for_60_s_on_the_ground_and_in_the_air_stay_finite() {
    let p = HeliParams::akroheli();
    let mut worst_f: f64 = 0.0;
    for seed in 0..50u64 {
        let (f_max, _, _, touching) = rest_on_ground(2000 + seed, LIGHT_W20, 60.0);
        assert!(touching && f_max < 2.0 * G_M_S2, "seed {seed}: {f_max}");
        worst_f = worst_f.max(f_max);
        // In the air: hover trim open loop from 30 m for 60 s; the helicopter wanders with the
        // air and may come down, but every step succeeds with finite truth.
        let mut plant = Plant::new(&p, turbulent(3000 + seed, LIGHT_W20)).unwrap();
        let trim = plant.hover_trim(false).unwrap();
        plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -30.0], q_eb: trim.q_eb, ..Default::default() }).unwrap();
        for _ in 0..(60.0 / DT) as usize {
            plant.step(&trim.cmd, DT).unwrap_or_else(|e| panic!("seed {seed} in the air: {e}"));
            assert!(finite(&plant), "seed {seed} in the air: {:?}", plant.truth());
        }
    }
    println!("50 seeds x 60 s on the ground: worst |f| {:.2} g", worst_f / G_M_S2);
}

#[test]
fn severe_turbulence_on_the_ground_and_in_the_air_stays_finite() {
    // W20 = 23.2 m/s (severe): 10 seeds × 30 s each.
    let p = HeliParams::akroheli();
    for seed in 0..10u64 {
        let (f_max, _, _, _) = rest_on_ground(4000 + seed, 23.2, 30.0);
        assert!(f_max.is_finite());
        let mut plant = Plant::new(&p, turbulent(5000 + seed, 23.2)).unwrap();
        let trim = plant.hover_trim(false).unwrap();
        plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -30.0], q_eb: trim.q_eb, ..Default::default() }).unwrap();
        for _ in 0..(30.0 / DT) as usize {
            plant.step(&trim.cmd, DT).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
            assert!(finite(&plant));
        }
    }
}

#[test]
fn a_step_that_would_become_non_finite_is_refused_and_the_state_kept() {
    // 1e150 m/s is finite but its drag overflows: the step must refuse, not return NaN.
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, turbulent(1, LIGHT_W20)).unwrap();
    plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -100.0], vel_ned_m_s: [1e150, 0.0, 0.0], ..Default::default() }).unwrap();
    let before = plant.truth();
    let (servo, wind) = (plant.servo_positions(), plant.wind_ned_m_s());
    let r = plant.step(&ActuatorCmd::default(), DT);
    assert!(matches!(r, Err(PlantError::NonFinite { .. })), "{r:?}");
    assert_eq!(plant.truth(), before);
    assert_eq!((plant.servo_positions(), plant.wind_ned_m_s()), (servo, wind));
    // Refused again, not advanced.
    assert!(matches!(plant.step(&ActuatorCmd::default(), DT), Err(PlantError::NonFinite { .. })));
    assert_eq!(plant.truth().time_us, before.time_us);
}
