//! Rotor speed: hover torque balance, spool-up at full throttle, free windmill descent with the
//! engine off, the shaft's energy balance, and the ideal governor (no motor channel) unchanged.

use akro_frames::ActuatorCmd;
use akro_params::{HeliParams, G_M_S2};
use sim_plant::{InitialState, Plant, SimConfig};

const DT: f64 = 0.02;
/// Collective of a steady vertical autorotation near the nominal rotor speed.
const D_COL_AUTO: f32 = -0.35;

fn hover_plant(alt_m: f64) -> (HeliParams, Plant, ActuatorCmd) {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -alt_m], ..Default::default() }).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    (p, plant, trim.cmd)
}

#[test]
fn hover_torque_balance_at_the_governed_speed_keeps_the_trim() {
    let (p, mut plant, trim) = hover_plant(50.0);
    let omega0 = p.rotor.omega_rad_s;
    let cmd = ActuatorCmd { motor: Some(p.engine.gov_throttle as f32), ..trim };
    let mut max_dev: f64 = 0.0;
    for _ in 0..(10.0 / DT) as usize {
        plant.step(&cmd, DT).unwrap();
        max_dev = max_dev.max((plant.rotor_speed_rad_s() / omega0 - 1.0).abs());
    }
    let b = plant.shaft_balance();
    let t = plant.truth();
    let w = p.body.mass_kg * G_M_S2;
    let p_main = b.q_main_nm * plant.rotor_speed_rad_s();
    println!(
        "hover with the governor: speed deviation max {:.2e}, thrust {:.2} N (weight {w:.2} N), torque engine {:.3} N m = main {:.3} + tail {:.3}; \
         shaft power {:.0} W (main {p_main:.0} W) of {:.0} W, vz {:.4} m/s",
        max_dev, t.thrust_n, b.q_engine_nm, b.q_main_nm, b.q_tail_nm, b.q_engine_nm * plant.rotor_speed_rad_s(), p.engine.power_max_w, t.vel_ned_m_s[2]
    );
    // Same trim as the thesis model (ideal governor) within 1 %: speed, thrust, no drift.
    assert!(max_dev < 1e-3, "{max_dev}");
    assert!((t.thrust_n / w - 1.0).abs() < 0.01, "{}", t.thrust_n);
    assert!(t.vel_ned_m_s[2].abs() < 0.05 && t.pos_ned_m[2] > -50.5 && t.pos_ned_m[2] < -49.5, "{t:?}");
    assert!((b.q_engine_nm - b.q_main_nm - b.q_tail_nm).abs() < 1e-3 * b.q_engine_nm, "{b:?}");
    // Hover power by hand: κ·T·vi (vi = √(T/2ρA)) + σCd0/8·ρA(ΩR)³ + tail rotor.
    let rho = plant.air_density_kg_m3();
    let (r, e) = (&p.rotor, &p.engine);
    let vi = (w / (2.0 * rho * r.disc_area_m2)).sqrt();
    let p_hand = e.kappa_induced * w * vi + r.solidity * e.cd0 / 8.0 * rho * r.disc_area_m2 * (omega0 * r.radius_m).powi(3);
    assert!((p_main / p_hand - 1.0).abs() < 0.01, "{p_main} vs {p_hand}");
    // A plausible hover power for a 6.75 kg, 1.8 m helicopter: 20–50 % of the engine's 3.1 hp.
    let frac = b.q_engine_nm * omega0 / e.power_max_w;
    assert!((0.2..0.5).contains(&frac), "{frac}");
}

#[test]
fn spool_up_at_full_throttle_matches_the_torque_curve() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    assert_eq!(plant.rotor_speed_rad_s(), 0.0, "at rest the rotor stands");
    let omega0 = p.rotor.omega_rad_s;
    let cmd = ActuatorCmd { motor: Some(1.0), ..Default::default() };
    let h = plant.step_size_s();
    let mut t_nom = None;
    let mut t = 0.0;
    while t < 10.0 {
        plant.step(&cmd, h).unwrap();
        t += h;
        if t_nom.is_none() && plant.rotor_speed_rad_s() >= omega0 {
            t_nom = Some(t);
        }
    }
    let t_nom = t_nom.expect("reaches the nominal speed");
    // The same spool-up by hand: J·Ω̇ = Q_max(Ω) − profile torque (flat pitch on the ground: no
    // thrust), Euler in 1 ms steps.
    let rho = plant.air_density_kg_m3();
    let (r, e) = (&p.rotor, &p.engine);
    let k_main = r.solidity * e.cd0 / 8.0 * rho * r.disc_area_m2 * r.radius_m.powi(3);
    let k_tail = e.tail_solidity * e.cd0 / 8.0 * rho * r.tail_disc_area_m2 * (r.tail_radius_m * e.tail_gear_ratio).powi(3);
    let (mut om, mut th) = (0.0f64, 0.0);
    while om < omega0 {
        let q_max = e.power_max_w / om.max(0.5 * omega0);
        let n = om / omega0;
        let t_tr = (q_max / e.tail_arm_m).min(1.5 * e.power_max_w / omega0 / e.tail_arm_m * n * n);
        let q_tail_induced = e.kappa_induced * t_tr.powf(1.5) / (2.0 * rho * r.tail_disc_area_m2).sqrt() / om.max(1e-3 * omega0);
        om += 1e-4 * (q_max - (k_main + k_tail) * om * om - q_tail_induced) / e.rotor_inertia_kg_m2;
        th += 1e-4;
    }
    println!("spool-up 0 → {omega0} rad/s at full throttle: {t_nom:.3} s (by hand {th:.3} s); after 10 s {:.1} rad/s", plant.rotor_speed_rad_s());
    assert!((t_nom / th - 1.0).abs() < 0.03, "{t_nom} vs {th}");
    // A real spool-up takes seconds, not a blink; the governor then holds its set speed
    // (throttle 1 = 1/0.7 of nominal, within the torque it has).
    assert!((0.5..5.0).contains(&t_nom));
    let set = omega0 / p.engine.gov_throttle;
    assert!(plant.rotor_speed_rad_s() > omega0 && plant.rotor_speed_rad_s() <= set * 1.001, "{}", plant.rotor_speed_rad_s());
    assert!(plant.truth().on_ground);
}

#[test]
fn free_windmill_descent_with_the_engine_off() {
    let (p, mut plant, trim) = hover_plant(400.0);
    plant.set_engine_failed(true);
    let omega0 = p.rotor.omega_rad_s;
    // A fixed low collective that keeps the rotor near its nominal speed in a vertical descent.
    let cmd = ActuatorCmd { d_col: D_COL_AUTO, motor: Some(0.0), ..trim };
    let mut min_om = f64::INFINITY;
    for _ in 0..(30.0 / DT) as usize {
        plant.step(&cmd, DT).unwrap();
        min_om = min_om.min(plant.rotor_speed_rad_s());
    }
    let (t, b) = (plant.truth(), plant.shaft_balance());
    let om = plant.rotor_speed_rad_s();
    let sink = t.vel_ned_m_s[2];
    // Steady: Ω̇ ≈ 0 and the sink rate where the rotor power is zero:
    // w = κ·vi + (profile + tail power)/T with vi = √(T/2ρA).
    let rho = plant.air_density_kg_m3();
    let (r, e) = (&p.rotor, &p.engine);
    let vi = (t.thrust_n / (2.0 * rho * r.disc_area_m2)).sqrt();
    let p0 = r.solidity * e.cd0 / 8.0 * rho * r.disc_area_m2 * (om * r.radius_m).powi(3);
    let p_tail = e.tail_solidity * e.cd0 / 8.0 * rho * r.tail_disc_area_m2 * (om * r.tail_radius_m * e.tail_gear_ratio).powi(3);
    let w_hand = e.kappa_induced * vi + (p0 + p_tail) / t.thrust_n;
    let disc_loading = p.body.mass_kg * G_M_S2 / r.disc_area_m2;
    // The parachute bound of a disc in the windmill-brake state (C_D ≈ 1.2, no profile losses):
    let w_parachute = (2.0 * disc_loading / (rho * 1.2)).sqrt();
    println!(
        "engine off, δcol {D_COL_AUTO}: after 30 s Ω {om:.1} rad/s ({:.1} %, min {:.1} %), sink {sink:.2} m/s (power balance {w_hand:.2} m/s; \
         parachute bound {w_parachute:.2} m/s at {disc_loading:.1} N/m²), thrust {:.1} N, Ω̇ {:.3} rad/s², height lost {:.0} m",
        100.0 * om / omega0,
        100.0 * min_om / omega0,
        t.thrust_n,
        b.omega_dot,
        400.0 + t.pos_ned_m[2]
    );
    assert!(b.q_engine_nm == 0.0 && b.omega_dot.abs() < 0.5, "{b:?}");
    assert!((sink / w_hand - 1.0).abs() < 0.03, "{sink} vs {w_hand}");
    // Plausible for this disc loading: faster than the lossless parachute, well below free fall.
    assert!(sink > w_parachute && sink < 15.0, "{sink}");
    assert!(om > 0.8 * omega0 && om < 1.2 * omega0, "{om}");
    assert!(t.pos_ned_m[2] < -50.0, "still in the air");
}

#[test]
fn shaft_energy_balance_after_an_engine_failure_in_hover() {
    let (p, mut plant, trim) = hover_plant(100.0);
    let model = sim_plant::rotor_speed::RotorSpeedModel::new(&p, plant.air_density_kg_m3());
    let cmd = ActuatorCmd { motor: Some(p.engine.gov_throttle as f32), ..trim };
    plant.step(&cmd, DT).unwrap();
    plant.set_engine_failed(true);
    let h = plant.step_size_s();
    let e0 = model.energy_j(plant.rotor_speed_rad_s());
    let power = |pl: &Plant| {
        let b = pl.shaft_balance();
        (b.q_engine_nm - b.q_main_nm - b.q_tail_nm) * pl.rotor_speed_rad_s()
    };
    let mut work = 0.0;
    let mut prev = power(&plant);
    let mut om_1s = 0.0;
    for k in 0..(2.0 / h) as usize {
        plant.step(&cmd, h).unwrap();
        let now = power(&plant);
        work += 0.5 * (prev + now) * h;
        prev = now;
        if k + 1 == (1.0 / h) as usize {
            om_1s = plant.rotor_speed_rad_s();
        }
    }
    let e1 = model.energy_j(plant.rotor_speed_rad_s());
    println!(
        "engine failure at hover collective: rotor energy {e0:.0} J → {e1:.0} J in 2 s (shaft work {work:.0} J); speed after 1 s {:.1} %, after 2 s {:.1} %",
        100.0 * om_1s / p.rotor.omega_rad_s,
        100.0 * plant.rotor_speed_rad_s() / p.rotor.omega_rad_s
    );
    assert!(((e1 - e0) / work - 1.0).abs() < 0.005, "ΔE {} vs work {work}", e1 - e0);
    assert!(e1 < e0 && plant.engine_failed());
    // Collective held at hover: the rotor decays fast (a real pilot has ~1 s to lower it).
    assert!(om_1s < 0.9 * p.rotor.omega_rad_s, "{om_1s}");
}

#[test]
fn engine_failure_scheduled_in_the_config() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig { engine_failure_at_s: Some(0.5), ..SimConfig::default() }).unwrap();
    plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -50.0], ..Default::default() }).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    // Without a motor channel the ideal governor holds the speed until the failure.
    plant.step(&trim.cmd, 0.4).unwrap();
    assert!(!plant.engine_failed() && plant.rotor_speed_rad_s() == p.rotor.omega_rad_s);
    plant.step(&trim.cmd, 0.6).unwrap();
    assert!(plant.engine_failed() && plant.rotor_speed_rad_s() < 0.97 * p.rotor.omega_rad_s, "{}", plant.rotor_speed_rad_s());
}

#[test]
fn ideal_governor_and_governed_engine_fly_the_same_at_nominal_speed() {
    // An open-loop collective doublet: the engine's governor keeps the speed within 2 %, and the
    // height differs from the ideal governor's by centimetres.
    let run = |motor: Option<f32>| {
        let (_, mut plant, trim) = hover_plant(50.0);
        let mut dev: f64 = 0.0;
        for k in 0..(4.0 / DT) as usize {
            let dc = if k < 50 { 0.1 } else if k < 100 { -0.1 } else { 0.0 };
            plant.step(&ActuatorCmd { d_col: trim.d_col + dc, motor, ..trim }, DT).unwrap();
            dev = dev.max((plant.rotor_speed_rad_s() / 172.8 - 1.0).abs());
        }
        (plant.truth().pos_ned_m[2], dev)
    };
    let (z_ideal, d_ideal) = run(None);
    let (z_gov, d_gov) = run(Some(0.7));
    println!("collective doublet ±0.1: height ideal {z_ideal:.3} m, governed {z_gov:.3} m; speed deviation ideal {d_ideal:e}, governed {:.2} %", 100.0 * d_gov);
    assert_eq!(d_ideal, 0.0);
    assert!(d_gov > 1e-4 && d_gov < 0.02, "{d_gov}");
    assert!((z_ideal - z_gov).abs() < 0.2, "{z_ideal} {z_gov}");
}

#[test]
fn a_slow_rotor_cannot_carry_the_weight_whatever_the_collective() {
    // The blade-loading limit C_T/σ_max·σρA(ΩR)² is 5.4 g at the nominal speed and falls with
    // Ω²: at 40 % speed even full collective gives less than the weight (the lift ∝ Ω² and the
    // limit both).
    let (p, mut plant, trim) = hover_plant(200.0);
    let model = sim_plant::rotor_speed::RotorSpeedModel::new(&p, plant.air_density_kg_m3());
    let w = p.body.mass_kg * G_M_S2;
    let at_nominal = model.thrust_max_n(p.rotor.omega_rad_s);
    assert!((at_nominal / w - 5.35).abs() < 0.05, "{}", at_nominal / w);
    plant.set_engine_failed(true);
    let cmd = ActuatorCmd { d_col: 1.0, motor: Some(0.0), ..trim };
    while plant.rotor_speed_rad_s() > 0.4 * p.rotor.omega_rad_s {
        plant.step(&cmd, DT).unwrap();
    }
    let limit = model.thrust_max_n(plant.rotor_speed_rad_s());
    let t = plant.truth();
    println!("full collective at {:.0} % speed: thrust {:.1} N, limit {limit:.1} N (weight {w:.1} N), sink {:.1} m/s", 100.0 * plant.rotor_speed_rad_s() / p.rotor.omega_rad_s, t.thrust_n, t.vel_ned_m_s[2]);
    assert!(t.thrust_n <= limit * 1.01 && limit < 0.9 * w, "{} {limit}", t.thrust_n);
}
