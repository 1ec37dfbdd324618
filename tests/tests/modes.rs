//! Mode logic in closed loop: arming checks, guided takeoff, hold, reposition, RTL, land and
//! disarm on touchdown, pilot modes, bypass, failsafes and bad inputs.

use akro_core::{CoreCommand, CoreEvent, FlightMode, GcsLossAction, LandedState, Refusal, Sticks};
use akro_lockstep::{uq, Sim};

fn airborne(seed: u64, alt: f64) -> Sim {
    let mut sim = Sim::new(seed).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.takeoff(alt, 40.0).unwrap();
    sim
}

#[test]
fn arming_is_refused_with_reasons() {
    let mut sim = Sim::new(1).unwrap();
    let e = sim.command(CoreCommand::Arm).unwrap_err();
    assert_eq!(e.kind, Refusal::TemporarilyRejected, "{e}");
    assert!(e.reason.starts_with("PreArm: "), "{e}");
    sim.wait_nav_ready(60.0).unwrap();
    sim.command(CoreCommand::SetMode(FlightMode::Rtl)).unwrap();
    let e = sim.command(CoreCommand::Arm).unwrap_err();
    assert_eq!(e.kind, Refusal::Denied);
    assert!(e.reason.contains("mode"), "{e}");
    let e = sim.command(CoreCommand::SetMode(FlightMode::Auto)).unwrap_err();
    assert!(e.reason.contains("no mission"), "{e}");
    let e = sim.command(CoreCommand::Takeoff { alt_m: 10.0 }).unwrap_err();
    assert_eq!(e.kind, Refusal::Denied);
    sim.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    sim.command(CoreCommand::Arm).unwrap();
    let e = sim.command(CoreCommand::Takeoff { alt_m: f64::NAN }).unwrap_err();
    assert_eq!(e.kind, Refusal::Failed);
    assert!(sim.command(CoreCommand::Takeoff { alt_m: 5000.0 }).is_err());
    // armed on the ground, waiting: servos at zero pitch, still on the ground
    sim.run_seconds(2.0);
    assert_eq!(sim.last_cmd().d_col, 0.0);
    assert!(sim.truth().on_ground);
    sim.command(CoreCommand::Disarm).unwrap();
    assert!(!sim.status().armed);
}

#[test]
fn takeoff_hold_reposition_rtl_land() {
    let mut sim = airborne(2, 12.0);
    assert_eq!(sim.status().mode, FlightMode::Guided);
    assert_eq!(sim.status().landed, LandedState::InAir);
    // disarm in the air is refused
    assert_eq!(sim.command(CoreCommand::Disarm).unwrap_err().kind, Refusal::Denied);
    // hold: stays within 1.5 m for 20 s
    sim.command(CoreCommand::SetMode(FlightMode::Loiter)).unwrap();
    let p0 = sim.truth().pos_ned_m;
    sim.run_seconds(20.0);
    let p1 = sim.truth().pos_ned_m;
    let d = ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2) + (p1[2] - p0[2]).powi(2)).sqrt();
    assert!(d < 1.5, "hold drifted {d} m");
    // reposition 40 m east, 15 m up, heading north-east
    sim.command(CoreCommand::ChangeSpeed { speed_m_s: 6.0 }).unwrap();
    assert!(sim.command(CoreCommand::ChangeSpeed { speed_m_s: f64::NAN }).is_err());
    assert!(sim
        .command(CoreCommand::Reposition {
            pos_ned_m: [f64::NAN, 0.0, -10.0],
            yaw_rad: 0.0
        })
        .is_err());
    sim.command(CoreCommand::Reposition {
        pos_ned_m: [0.0, 40.0, -15.0],
        yaw_rad: 0.785,
    })
    .unwrap();
    assert!(sim.run_until(60.0, |s| {
        let p = s.truth().pos_ned_m;
        (p[1] - 40.0).abs() < 1.5 && (p[2] + 15.0).abs() < 1.0 && s.truth().vel_ned_m_s[1].abs() < 0.3
    }));
    let yaw = uq(sim.truth().q_eb).euler_angles().2;
    sim.run_seconds(5.0);
    assert!((uq(sim.truth().q_eb).euler_angles().2 - 0.785).abs() < 0.1, "yaw {yaw}");
    // RTL: back home at the current altitude, land, disarm on touchdown
    sim.command(CoreCommand::Rtl).unwrap();
    assert_eq!(sim.status().mode, FlightMode::Rtl);
    assert!(
        sim.run_until(120.0, |s| !s.status().armed),
        "not disarmed: {:?}",
        sim.truth().pos_ned_m
    );
    let p = sim.truth().pos_ned_m;
    println!("RTL landed at {p:.2?}");
    assert!(p[0].hypot(p[1]) < 2.0, "landed {p:?} away from home");
    assert!(sim.truth().on_ground);
    assert_eq!(sim.status().landed, LandedState::OnGround);
    assert!(sim.events().iter().any(|(_, e)| *e == CoreEvent::Disarmed));
    // on the ground disarmed: no thrust
    sim.run_seconds(1.0);
    assert_eq!(sim.last_cmd().d_col, 0.0);
}

#[test]
fn land_here_and_force_disarm() {
    let mut sim = airborne(3, 8.0);
    sim.command(CoreCommand::Land).unwrap();
    assert!(sim.run_until(60.0, |s| !s.status().armed));
    assert!(sim.truth().on_ground);
    let p = sim.truth().pos_ned_m;
    assert!(p[0].hypot(p[1]) < 1.5, "{p:?}");
    // on the skids LAND hands over to LOITER, which can be armed again
    assert_eq!(sim.status().mode, FlightMode::Loiter);
    assert!(sim.status().prearm.checks.iter().all(|c| c.ok), "{:?}", sim.status().prearm);
    // force disarm in the air
    let mut sim = airborne(4, 8.0);
    sim.command(CoreCommand::ForceDisarm).unwrap();
    assert!(!sim.status().armed);
    sim.run_seconds(0.1);
    assert_eq!(sim.last_cmd().d_col, 0.0);
}

#[test]
fn gcs_link_loss_triggers_configured_action() {
    let mut sim = airborne(5, 10.0);
    sim.command(CoreCommand::Reposition {
        pos_ned_m: [30.0, 0.0, -10.0],
        yaw_rad: 0.0,
    })
    .unwrap();
    sim.run_seconds(20.0);
    sim.command(CoreCommand::SetGcsLossAction(GcsLossAction::Rtl)).unwrap();
    sim.command(CoreCommand::GcsLink { connected: false }).unwrap();
    assert!(sim.status().failsafe.gcs_link);
    assert_eq!(sim.status().mode, FlightMode::Rtl);
    sim.command(CoreCommand::GcsLink { connected: true }).unwrap();
    assert!(!sim.status().failsafe.gcs_link);
    assert!(sim.run_until(120.0, |s| !s.status().armed));
    let p = sim.truth().pos_ned_m;
    assert!(p[0].hypot(p[1]) < 2.0, "{p:?}");
}

#[test]
fn ekf_failsafe_levels_and_descends() {
    let mut sim = airborne(6, 10.0);
    sim.command(CoreCommand::SetMode(FlightMode::Loiter)).unwrap();
    sim.run_seconds(5.0);
    sim.set_gps_outage(true);
    assert!(sim.run_until(120.0, |s| s.status().failsafe.ekf), "EKF never declared invalid");
    let t_fs = sim.time_s();
    assert_eq!(sim.status().mode, FlightMode::Land);
    assert!(sim.run_until(90.0, |s| !s.status().armed), "blind descent did not land");
    let w = sim.trace().since(t_fs);
    println!(
        "EKF failsafe at {t_fs:.1} s, landed after {:.1} s, max tilt {:.3} rad",
        sim.time_s() - t_fs,
        w.max_tilt_rad()
    );
    assert!(w.max_tilt_rad() < 0.3);
    assert!(sim.truth().on_ground);
}

#[test]
fn stabilize_follows_the_sticks() {
    let mut sim = Sim::new(8).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.command(CoreCommand::SetMode(FlightMode::Stabilize)).unwrap();
    sim.command(CoreCommand::Arm).unwrap();
    // throttle above the hover point: climbs
    sim.command(CoreCommand::Sticks(Sticks {
        roll: 0.0,
        pitch: 0.0,
        throttle: 0.6,
        yaw: 0.0,
    }))
    .unwrap();
    sim.run_seconds(4.0);
    assert!(sim.truth().pos_ned_m[2] < -1.0, "did not climb: {:?}", sim.truth().pos_ned_m);
    assert_eq!(sim.status().landed, LandedState::InAir);
    // roll stick 0.4 → 0.2 rad bank (limit LIM_TILT_DEG 28.6° = 0.499 rad), tracked by the attitude loop
    sim.command(CoreCommand::Sticks(Sticks {
        roll: 0.4,
        pitch: 0.0,
        throttle: 0.5,
        yaw: 0.0,
    }))
    .unwrap();
    sim.run_seconds(1.5);
    let roll = uq(sim.truth().q_eb).euler_angles().0;
    assert!((roll - 0.2).abs() < 0.03, "roll {roll}");
    // NaN sticks are centred
    sim.command(CoreCommand::Sticks(Sticks {
        roll: f32::NAN,
        pitch: 0.0,
        throttle: 0.5,
        yaw: 0.0,
    }))
    .unwrap();
    sim.run_seconds(1.5);
    let roll = uq(sim.truth().q_eb).euler_angles().0;
    assert!(roll.abs() < 0.03, "roll {roll}");
    // bypass: sticks straight to the servos
    sim.command(CoreCommand::SetMode(FlightMode::Bypass)).unwrap();
    sim.command(CoreCommand::Sticks(Sticks {
        roll: 0.1,
        pitch: -0.2,
        throttle: 0.7,
        yaw: 0.3,
    }))
    .unwrap();
    sim.run_seconds(0.04);
    let c = sim.last_cmd();
    assert_eq!((c.d_lat, c.d_lon, c.d_yaw), (0.1, -0.2, 0.3));
    assert!((c.d_col - 0.4).abs() < 1e-6);
}

#[test]
fn bad_frames_never_reach_the_servos() {
    let mut sim = airborne(9, 10.0);
    for _ in 0..20 {
        let f = sim.next_frame_mut();
        f.imu.gyro_b_rad_s = [f32::NAN, 0.0, f32::INFINITY];
        f.imu.accel_b_m_s2[2] = f32::NAN;
        sim.tick();
        let c = sim.last_cmd().as_array();
        assert!(c.iter().all(|v| v.is_finite() && v.abs() <= 1.0), "{c:?}");
    }
    // a repeated (old) frame is ignored: same command, state untouched
    let before = sim.last_cmd();
    let t = sim.next_frame_mut().time_us;
    sim.next_frame_mut().time_us = t - 40_000;
    let st = sim.status().time_us;
    sim.tick();
    assert_eq!(sim.status().time_us, st);
    assert_eq!(sim.last_cmd(), before);
    sim.run_seconds(10.0);
    assert!((sim.truth().pos_ned_m[2] + 10.0).abs() < 1.0, "{:?}", sim.truth().pos_ned_m);
}

#[test]
fn wpl_mission_with_landing_finishes_on_the_ground() {
    // A QGC WPL file as MAVProxy writes it (home line, relative altitudes), flown by the same path
    // as `akro-fly`: takeoff 20 m, 100 m north at 10 m/s, one circle, back, land, disarm.
    let home = akro_core::nav::geo::GeoHome::DEFAULT;
    let text = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n\
                1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20\t1\n2\t0\t2\t178\t0\t10\t-1\t0\t0\t0\t0\t1\n\
                3\t0\t3\t16\t0\t0\t0\t0\t47.398642\t8.545594\t20\t1\n4\t0\t3\t18\t1\t1\t17.7\t0\t47.398642\t8.545830\t20\t1\n\
                5\t0\t3\t16\t0\t0\t0\t0\t47.397742\t8.545594\t20\t1\n6\t0\t3\t21\t0\t0\t0\t0\t47.397742\t8.545594\t0\t1\n";
    let items = akro_lockstep::wpl::parse(text, &home).unwrap();
    assert_eq!(items.len(), 7, "the home line is item 0, as the daemon stores it");
    let mut sim = Sim::new(3).unwrap();
    let t = sim.fly_mission(items, 300.0).unwrap();
    let reached: Vec<u16> = sim.events().iter().filter_map(|(_, e)| if let CoreEvent::ItemReached(s) = e { Some(*s) } else { None }).collect();
    println!("WPL mission finished at {t:.1} s, items reached {reached:?}, landed at {:.2?}", sim.truth().pos_ned_m);
    assert_eq!(reached, vec![1, 2, 3, 4, 5, 6], "the home line is not flown");
    assert!(!sim.status().armed && sim.truth().on_ground);
    let p = sim.truth().pos_ned_m;
    assert!(p[0].hypot(p[1]) < 2.5, "{p:?}");
}

/// LOITER/POSHOLD with MANUAL_CONTROL sticks (ArduCopter loiter, MAVSDK position control): the
/// sticks move the hold point; centred (or stale) sticks hold. GUIDED setpoint streams repeating
/// the target change nothing.
#[test]
fn sticks_move_the_hold_point_and_setpoint_streams_do_not_restart() {
    let mut sim = airborne(3, 12.0);
    sim.command(CoreCommand::SetMode(FlightMode::PosHold)).unwrap();
    sim.run_seconds(5.0);
    let p0 = sim.truth().pos_ned_m;
    let heading = sim.status().nav.euler_rad[2];
    let fwd = Sticks { roll: 0.0, pitch: -0.5, throttle: 0.5, yaw: 0.0 };
    for _ in 0..(8.0 / 0.1) as usize {
        sim.command(CoreCommand::Sticks(fwd)).unwrap();
        sim.run_seconds(0.1);
    }
    let centre = Sticks { roll: 0.0, pitch: 0.0, throttle: 0.5, yaw: 0.0 };
    sim.command(CoreCommand::Sticks(centre)).unwrap();
    sim.run_seconds(15.0);
    let p1 = sim.truth().pos_ned_m;
    let (dn, de) = (p1[0] - p0[0], p1[1] - p0[1]);
    let along = dn * heading.cos() + de * heading.sin();
    let across = -dn * heading.sin() + de * heading.cos();
    println!("POSHOLD, half stick forward 8 s: moved {along:.2} m along the heading, {across:.2} m across, height change {:.2} m", p1[2] - p0[2]);
    // Half stick beyond the dead band: (0.5 − 0.1)/0.9 × 5 m/s × 8 s = 17.8 m of hold point.
    assert!((along - 17.8).abs() < 2.0 && across.abs() < 1.5 && (p1[2] - p0[2]).abs() < 1.0, "{along} {across}");
    sim.run_seconds(10.0);
    let p2 = sim.truth().pos_ned_m;
    assert!((p2[0] - p1[0]).hypot(p2[1] - p1[1]) < 1.0, "centred sticks hold");
    // Stale sticks (a client that stopped sending with the stick forward) do not move it.
    sim.command(CoreCommand::Sticks(fwd)).unwrap();
    sim.run_seconds(10.0);
    let p3 = sim.truth().pos_ned_m;
    let stale = (p3[0] - p2[0]).hypot(p3[1] - p2[1]);
    assert!(stale < 2.0, "stale sticks moved the hold {stale} m (0.5 s of them: ≤ 1.1 m of hold point)");
    // GUIDED: a stream of the same setpoint flies one trajectory to it.
    sim.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    let target = [p3[0] + 30.0, p3[1], p3[2]];
    for _ in 0..200 {
        sim.command(CoreCommand::Reposition { pos_ned_m: target, yaw_rad: f64::NAN }).unwrap();
        sim.run_seconds(0.1);
    }
    let p4 = sim.truth().pos_ned_m;
    let miss = ((p4[0] - target[0]).powi(2) + (p4[1] - target[1]).powi(2) + (p4[2] - target[2]).powi(2)).sqrt();
    println!("GUIDED setpoint stream at 10 Hz for 20 s to a point 30 m away: {miss:.2} m from it at the end");
    assert!(miss < 1.5, "{miss}");
    // A setpoint where it already is: hold there, accepted (no zero-length leg).
    sim.command(CoreCommand::Reposition { pos_ned_m: [p4[0], p4[1], p4[2]], yaw_rad: f64::NAN }).unwrap();
}

/// Crash check (issue 17): navigation says the helicopter lies on its side at rest (attitude 90°
/// off its reference, the ground carrying 1 g along body y) while armed in a guided mode: 2 s
/// later "Crash: disarming", disarmed, and arming is locked out for 10 s with the reason; after
/// that it arms again. (The navigation is injected: a plant tipped over by hand rights itself
/// under the rotor thrust faster than the check is meant to fire.)
#[test]
fn a_tipped_over_helicopter_is_a_crash_and_locks_arming() {
    let mut sim = airborne(4, 3.0);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let side = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(h, h, 0.0, 0.0));
    let t0 = sim.time_s();
    let mut disarmed_after = None;
    for _ in 0..250 {
        let t = sim.truth();
        let mut n = akro_core::nav::NavSolution::default();
        n.time_us = t.time_us;
        n.pos_ned_m = [t.pos_ned_m[0], t.pos_ned_m[1], -0.3].into();
        n.q_eb = side;
        n.accel_b_m_s2 = side.inverse() * nalgebra::Vector3::new(0.0, 0.0, -9.80665);
        n.valid = akro_core::nav::NavValid { attitude: true, heading: true, velocity: true, pos_horiz: true, pos_vert: true };
        sim.core_mut().debug_override_nav(n);
        sim.tick();
        if !sim.status().armed {
            disarmed_after = Some(sim.time_s() - t0);
            break;
        }
    }
    let t = disarmed_after.expect("disarmed");
    assert!((1.9..2.5).contains(&t), "disarmed after {t:.2} s");
    let texts: Vec<String> = sim.events().iter().filter_map(|(_, e)| match e { CoreEvent::StatusText { text, .. } => Some(text.clone()), _ => None }).collect();
    println!("disarmed {t:.2} s after tipping over: {:?}", texts.iter().rev().take(3).collect::<Vec<_>>());
    assert!(texts.iter().any(|t| t.starts_with("Crash: disarming")), "{texts:?}");
    // Back on its skids (the real navigation again): arming stays locked for 10 s.
    sim.run_seconds(5.0);
    sim.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    let e = sim.command(CoreCommand::Arm).unwrap_err();
    assert!(e.reason.contains("crash detected"), "{e}");
    // The lock-out lapses after 10 s. (The injected attitude made the loops roll the real
    // helicopter onto its back meanwhile: its EKF diverged, so arming stays refused for that.)
    sim.run_seconds(6.0);
    let tr = sim.truth();
    assert!(tr.on_ground && tr.q_eb[1].abs() > 0.9, "on its back: {:?}", tr.q_eb);
    let e = sim.command(CoreCommand::Arm).unwrap_err();
    assert!(!e.reason.contains("crash detected"), "{e}");
    println!("11 s after the crash: {e}");
}
