//! Rigid-body checks of the integrated plant: free fall, exact quaternion integration, energy
//! conservation, trimmed hover held open loop, IMU means, determinism.

use akro_frames::ActuatorCmd;
use akro_params::{HeliParams, G_M_S2};
use sim_plant::math::{q_from_euler, q_norm};
use sim_plant::{InitialState, ModelSwitches, Plant, SimConfig};

const DT: f64 = 0.02;

fn vacuum() -> SimConfig {
    SimConfig { switches: ModelSwitches { rotor: false, drag: false, ground: false, gyroscopic: true }, ..Default::default() }
}

fn in_air(z: f64) -> InitialState {
    InitialState { pos_ned_m: [0.0, 0.0, z], ..Default::default() }
}

#[test]
fn free_fall_with_zero_thrust_accelerates_at_g() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, vacuum()).unwrap();
    plant.set_state(&in_air(-500.0)).unwrap();
    let mut last = None;
    for _ in 0..150 {
        last = Some(plant.step(&ActuatorCmd::default(), DT).unwrap());
    }
    let t = plant.truth();
    assert!((t.vel_ned_m_s[2] - G_M_S2 * 3.0).abs() < 1e-9, "{:?}", t.vel_ned_m_s);
    assert!((t.pos_ned_m[2] - (-500.0 + 0.5 * G_M_S2 * 9.0)).abs() < 1e-9);
    // An accelerometer in free fall reads zero specific force (plus bias and noise).
    assert!(t.accel_b_m_s2.iter().all(|a| a.abs() < 1e-12));
    let imu = last.unwrap().imu.accel_b_m_s2;
    assert!(imu.iter().all(|a| a.abs() < 0.5), "{imu:?}");
}

#[test]
fn constant_yaw_rate_integrates_quaternion_exactly_for_10_min() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, vacuum()).unwrap();
    let r = 1.3;
    plant.set_state(&InitialState { omega_b_rad_s: [0.0, 0.0, r], ..in_air(-1e6) }).unwrap();
    let mut worst_norm: f64 = 0.0;
    for _ in 0..(600.0 / DT) as usize {
        plant.step(&ActuatorCmd::default(), DT).unwrap();
        worst_norm = worst_norm.max((q_norm(plant.truth().q_eb) - 1.0).abs());
    }
    let t = plant.truth();
    let time = t.time_us as f64 * 1e-6;
    assert_eq!(t.time_us, 600_000_000);
    let exact = [(0.5 * r * time).cos(), 0.0, 0.0, (0.5 * r * time).sin()];
    let err = (0..4).map(|i| (t.q_eb[i] - exact[i]).abs()).fold(0.0, f64::max);
    println!("10 min at {r} rad/s: max |q|−1 = {worst_norm:e}, quaternion error {err:e}");
    assert!(worst_norm < 1e-9);
    assert!(err < 1e-7);
}

#[test]
fn energy_is_conserved_with_rotor_and_drag_off() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, vacuum()).unwrap();
    plant
        .set_state(&InitialState {
            pos_ned_m: [0.0, 0.0, -1000.0],
            vel_ned_m_s: [3.0, -2.0, -15.0],
            q_eb: q_from_euler(0.4, -0.3, 1.0),
            omega_b_rad_s: [1.0, 0.5, -0.7],
        })
        .unwrap();
    let inertia = [p.body.ixx_kg_m2, p.body.iyy_kg_m2, p.body.izz_kg_m2];
    let energy = |pl: &Plant| {
        let t = pl.truth();
        let v2: f64 = t.vel_ned_m_s.iter().map(|v| v * v).sum();
        let rot: f64 = (0..3).map(|i| inertia[i] * t.omega_b_rad_s[i].powi(2)).sum();
        0.5 * p.body.mass_kg * v2 + 0.5 * rot - p.body.mass_kg * G_M_S2 * t.pos_ned_m[2]
    };
    let e0 = energy(&plant);
    let mut worst: f64 = 0.0;
    for _ in 0..(60.0 / DT) as usize {
        plant.step(&ActuatorCmd::default(), DT).unwrap();
        worst = worst.max((energy(&plant) - e0).abs() / e0.abs());
    }
    // The tumbling body really exchanges rate between axes (gyroscopic terms are active).
    let w = plant.truth().omega_b_rad_s;
    assert!((w[0] - 1.0).abs() > 1e-3);
    println!("relative energy drift over 60 s: {worst:e}");
    assert!(worst < 1e-9);
}

#[test]
fn trimmed_hover_is_held_open_loop_regular_and_inverted() {
    let p = HeliParams::akroheli();
    for inverted in [false, true] {
        let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
        let trim = plant.hover_trim(inverted).unwrap();
        plant.set_state(&InitialState { q_eb: trim.q_eb, ..in_air(-20.0) }).unwrap();
        let mut frame = None;
        for _ in 0..500 {
            frame = Some(plant.step(&trim.cmd, DT).unwrap());
        }
        let t = plant.truth();
        let drift = t.pos_ned_m[0].hypot(t.pos_ned_m[1]).max((t.pos_ned_m[2] + 20.0).abs());
        println!("inverted={inverted}: after 10 s drift {drift:.2e} m, thrust {:.3} N", t.thrust_n);
        assert!((t.pos_ned_m[2] + 20.0).abs() < 0.01 && t.pos_ned_m[0].abs() < 0.01 && t.pos_ned_m[1].abs() < 0.01);
        assert!((t.thrust_n.abs() - p.body.mass_kg * G_M_S2).abs() < 0.01);
        assert!(!t.on_ground);
        // The accelerometer reads −T/m on zB: −g upright, +g inverted (T < 0).
        let f = frame.unwrap().imu.accel_b_m_s2;
        let want = if inverted { G_M_S2 } else { -G_M_S2 };
        assert!((f[2] as f64 - want).abs() < 0.3, "{f:?}");
    }
}

#[test]
fn cyclic_step_rolls_right_and_gyro_clips() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    plant.set_state(&in_air(-50.0)).unwrap();
    let cmd = ActuatorCmd { d_lat: 0.4, ..trim.cmd };
    for _ in 0..50 {
        plant.step(&cmd, DT).unwrap();
    }
    // DC roll-rate gain 2.514 rad/s per unit (NOTES §1), scaled by the velocity-dependent input
    // gain 1 + kup|u| + kvp|v| (eq. 4.84) as the helicopter starts to slide sideways.
    let t = plant.truth();
    let r = sim_plant::math::q_to_dcm(t.q_eb);
    let v_b = sim_plant::math::mat_t_vec(&r, t.vel_ned_m_s);
    let gain = 1.0 + p.roll.k_up * v_b[0].abs() + p.roll.k_vp * v_b[1].abs();
    println!("roll rate {:.4} rad/s, expected {:.4} (v_b {:?})", t.omega_b_rad_s[0], 0.4 * 2.514 * gain, v_b);
    assert!(v_b[1] > 1.0);
    assert!((t.omega_b_rad_s[0] - 0.4 * 2.514 * gain).abs() < 0.02, "{:?}", t.omega_b_rad_s);
    let cmd = ActuatorCmd { d_lat: 1.0, ..trim.cmd };
    let mut f = None;
    for _ in 0..25 {
        f = Some(plant.step(&cmd, DT).unwrap());
    }
    assert!(plant.truth().omega_b_rad_s[0] > 2.3);
    assert_eq!(f.unwrap().imu.gyro_b_rad_s[0], 2.12f32);
}

#[test]
fn same_seed_is_bit_identical_and_seed_changes_only_noise() {
    let p = HeliParams::akroheli();
    let run = |seed| {
        let mut plant = Plant::new(&p, SimConfig { seed, ..Default::default() }).unwrap();
        let mut frames = Vec::new();
        for k in 0..300 {
            let cmd = ActuatorCmd { d_col: 0.5, d_lat: 0.1 * (k as f32 * 0.1).sin(), ..Default::default() };
            frames.push(plant.step(&cmd, DT).unwrap());
        }
        (frames, plant.truth())
    };
    let (a, ta) = run(1);
    let (b, tb) = run(1);
    let (c, tc) = run(2);
    assert_eq!(a, b);
    assert_eq!(ta, tb);
    assert_ne!(a, c);
    assert_eq!(ta, tc);
    assert!(ta.pos_ned_m[2] < -5.0, "it took off: {:?}", ta.pos_ned_m);
}

#[test]
fn level_flight_trim_is_held_open_loop() {
    let p = HeliParams::akroheli();
    for (dir, inverted) in [([1.0, 0.0], false), ([0.0, 1.0], false), ([-1.0, 0.0], true)] {
        let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
        let trim = plant.level_flight_trim(10.0, dir, inverted).unwrap();
        plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -50.0], vel_ned_m_s: trim.vel_ned_m_s, q_eb: trim.q_eb, omega_b_rad_s: [0.0; 3] }).unwrap();
        assert!((plant.servo_positions()[2] - trim.d_col).abs() < 1e-9, "{:?} vs {}", plant.servo_positions(), trim.d_col);
        for _ in 0..150 {
            plant.step(&trim.cmd, DT).unwrap();
        }
        let t = plant.truth();
        let dv = (0..3).map(|i| (t.vel_ned_m_s[i] - trim.vel_ned_m_s[i]).abs()).fold(0.0, f64::max);
        println!("{dir:?} inverted={inverted}: after 3 s |Δv| {dv:.2e} m/s, Δz {:.2e} m", t.pos_ned_m[2] + 50.0);
        assert!(dv < 0.01 && (t.pos_ned_m[2] + 50.0).abs() < 0.01);
    }
}

#[test]
fn steady_wind_drags_the_hovering_helicopter_along() {
    let p = HeliParams::akroheli();
    let wind = sim_plant::WindConfig { steady_ned_m_s: [0.0, 8.0, 0.0], turbulence: None };
    let mut plant = Plant::new(&p, SimConfig { wind, ..Default::default() }).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    // Start at rest relative to the ground: 8 m/s of relative wind from the west.
    plant.set_state(&InitialState { q_eb: trim.q_eb, ..in_air(-50.0) }).unwrap();
    for _ in 0..250 {
        plant.step(&trim.cmd, DT).unwrap();
    }
    let t = plant.truth();
    // Sideways drag at 8 m/s: m·g·tan(0.005·8 + 0.003·64) = 15.9 N → ≈ 2.3 m/s² initially.
    println!("after 5 s in 8 m/s wind: ve {:.2} m/s", t.vel_ned_m_s[1]);
    assert!(t.vel_ned_m_s[1] > 3.0 && t.vel_ned_m_s[1] < 8.0);
}

#[test]
fn turbulence_is_seeded_and_bounded() {
    let p = HeliParams::akroheli();
    let wind = sim_plant::WindConfig { steady_ned_m_s: [3.0, 0.0, 0.0], turbulence: Some(sim_plant::Turbulence { w20_m_s: 7.7 }) };
    let run = |seed| {
        let mut plant = Plant::new(&p, SimConfig { seed, wind, ..Default::default() }).unwrap();
        let trim = plant.hover_trim(false).unwrap();
        plant.set_state(&in_air(-30.0)).unwrap();
        let mut max_gust: f64 = 0.0;
        for _ in 0..250 {
            plant.step(&trim.cmd, DT).unwrap();
            let w = plant.wind_ned_m_s();
            max_gust = max_gust.max((w[0] - 3.0).abs()).max(w[1].abs()).max(w[2].abs());
        }
        (plant.truth(), max_gust)
    };
    let (a, ga) = run(4);
    let (b, _) = run(4);
    let (c, _) = run(5);
    assert_eq!(a, b);
    assert_ne!(a.pos_ned_m, c.pos_ned_m);
    assert!(ga > 0.05 && ga < 10.0, "gust {ga}");
    assert!(a.pos_ned_m.iter().all(|x| x.is_finite()));
}

#[test]
fn aggressive_open_loop_manoeuvres_stay_finite() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    plant.set_state(&in_air(-400.0)).unwrap();
    // Full cyclic, pedal and collective reversals: loops, rolls, inverted pushes, fast descents.
    for k in 0..1500 {
        let ph = k as f32 * 0.02;
        let cmd = ActuatorCmd { d_lat: (ph * 0.7).sin(), d_lon: (ph * 1.3).cos(), d_col: (ph * 0.9).sin(), d_yaw: (ph * 2.1).sin(), motor: None };
        let f = plant.step(&cmd, DT).unwrap();
        let t = plant.truth();
        if t.on_ground {
            break;
        }
        assert!(t.pos_ned_m.iter().chain(&t.vel_ned_m_s).chain(&t.omega_b_rad_s).all(|v| v.is_finite()));
        assert!((q_norm(t.q_eb) - 1.0).abs() < 1e-12);
        assert!(f.imu.gyro_b_rad_s.iter().all(|g| g.abs() <= 2.12));
        // Full collective without inflow gives ½ρca0NbΩ²R³θmax/3 ≈ 6.8 weights (no blade stall in
        // the thesis model); the momentum inflow keeps the thrust below that.
        assert!(t.thrust_n.abs() < 7.0 * p.body.mass_kg * G_M_S2, "k {k}: T {}", t.thrust_n);
    }
}
