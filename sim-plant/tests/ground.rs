//! Ground contact: resting, lift-off, touchdown (no sinking, no numerical bounce).

use akro_frames::ActuatorCmd;
use akro_params::HeliParams;
use sim_plant::{InitialState, Plant, SimConfig};

const DT: f64 = 0.02;

#[test]
fn resting_60_s_with_zero_collective_neither_sinks_nor_bounces() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    let mut max_z: f64 = 0.0;
    let mut min_z: f64 = 0.0;
    for _ in 0..(60.0 / DT) as usize {
        plant.step(&ActuatorCmd::default(), DT).unwrap();
        let z = plant.truth().pos_ned_m[2];
        max_z = max_z.max(z);
        min_z = min_z.min(z);
    }
    let t = plant.truth();
    println!("rest: z in [{min_z:e}, {max_z:e}] m, final vz {:e}", t.vel_ned_m_s[2]);
    assert!(max_z < 1e-3 && min_z > -1e-3);
    assert!(t.vel_ned_m_s[2].abs() < 1e-3);
    assert!(t.on_ground);
    assert!(t.vel_ned_m_s.iter().all(|v| v.abs() < 1e-6) && t.omega_b_rad_s.iter().all(|w| w.abs() < 1e-6));
    // At rest the accelerometer reads one g upwards.
    assert!((t.accel_b_m_s2[2] + akro_params::G_M_S2).abs() < 1e-3);
}

#[test]
fn lifts_off_with_collective_above_trim_only() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    // Below trim: stays down.
    for _ in 0..100 {
        plant.step(&ActuatorCmd { d_col: trim.cmd.d_col - 0.05, ..Default::default() }, DT).unwrap();
    }
    assert!(plant.truth().on_ground && plant.truth().pos_ned_m[2] > -1e-3);
    for _ in 0..150 {
        plant.step(&ActuatorCmd { d_col: trim.cmd.d_col + 0.1, ..Default::default() }, DT).unwrap();
    }
    let t = plant.truth();
    println!("after 3 s at trim+0.1: z {:.2} m, vz {:.2} m/s", t.pos_ned_m[2], t.vel_ned_m_s[2]);
    assert!(!t.on_ground && t.pos_ned_m[2] < -2.0);
    // Climb rate approaches the heave DC gain: 0.1 × 17 m/s = 1.7 m/s.
    assert!((t.vel_ned_m_s[2] + 1.7).abs() < 0.2);
}

#[test]
fn touchdown_at_half_a_metre_per_second_settles_without_bounce() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -2.0], vel_ned_m_s: [0.0, 0.0, 0.5], ..Default::default() }).unwrap();
    // Collective for a steady 0.5 m/s descent: trim − 0.5/17.
    let descend = ActuatorCmd { d_col: trim.cmd.d_col - 0.5 / 17.0, ..Default::default() };
    let mut touch_vz = None;
    let mut min_z_after: f64 = 0.0;
    let mut max_z: f64 = f64::MIN;
    let mut prev_vz = 0.0;
    for _ in 0..500 {
        let cmd = if touch_vz.is_some() {
            ActuatorCmd { d_col: 0.0, ..Default::default() }
        } else {
            descend
        };
        plant.step(&cmd, DT).unwrap();
        let t = plant.truth();
        max_z = max_z.max(t.pos_ned_m[2]);
        if t.on_ground && touch_vz.is_none() {
            // Sink rate of the last airborne frame (contact stops it within one 20 ms frame).
            touch_vz = Some(prev_vz);
        }
        prev_vz = t.vel_ned_m_s[2];
        if touch_vz.is_some() {
            min_z_after = min_z_after.min(t.pos_ned_m[2]);
        }
    }
    let t = plant.truth();
    let vz = touch_vz.expect("touched down");
    println!("touchdown at {vz:.3} m/s, deepest {max_z:e} m, highest after touch {min_z_after:e} m");
    assert!((vz - 0.5).abs() < 0.1);
    assert!(max_z < 2e-3, "sank {max_z}");
    assert!(min_z_after > -1e-3, "bounced to {min_z_after}");
    assert!(t.vel_ned_m_s[2].abs() < 1e-3 && t.pos_ned_m[2].abs() < 1e-3 && t.on_ground);
}

/// Regression: with the identified flapping signs (Aβ1s, Bβ1c > 0) any restoring moment from the
/// skids made the roll/pitch axes diverge: a touchdown with a small rate, or a pedal input on
/// the ground, rolled the helicopter onto its side. Kicked on the skids with the rotor at speed
/// and zero inputs, it must settle upright.
#[test]
fn kicked_on_the_skids_it_settles_upright() {
    let p = HeliParams::akroheli();
    for omega in [[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.3, -0.3, 0.4]] {
        let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
        plant.set_state(&InitialState { omega_b_rad_s: omega, ..Default::default() }).unwrap();
        let mut max_tilt: f64 = 0.0;
        for k in 0..(10.0 / DT) as usize {
            // a small pedal sine as well (the yaw channel excites roll through the skids)
            let d_yaw = 0.03 * (k as f64 * DT * 6.0).sin() as f32;
            plant.step(&ActuatorCmd { d_yaw, ..Default::default() }, DT).unwrap();
            let q = plant.truth().q_eb;
            // tilt of the body z axis from the vertical
            let cos_tilt = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
            max_tilt = max_tilt.max(cos_tilt.clamp(-1.0, 1.0).acos());
        }
        let t = plant.truth();
        println!("kick {omega:?}: max tilt {max_tilt:.4} rad, final |ω| {:.2e}", t.omega_b_rad_s.iter().map(|w| w * w).sum::<f64>().sqrt());
        assert!(max_tilt < 0.1, "kick {omega:?}: tilted {max_tilt} rad");
        assert!(t.on_ground);
        assert!(t.omega_b_rad_s[0].abs() < 0.01 && t.omega_b_rad_s[1].abs() < 0.01);
    }
}
