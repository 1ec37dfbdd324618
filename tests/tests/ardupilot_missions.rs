//! Closed loop (lockstep, truth from the plant, EKF navigation): ArduPilot-style missions and
//! waypoints as the MAVLink spec says (issue 13 classes 4 and 7).
//!
//! GIVEN a QGC square with pass radius 0 THEN the flown path passes each corner within 1.5 m
//! without stopping; GIVEN a survey with altitude changes between the legs THEN it is flown
//! without a stop; GIVEN a DO_JUMP loop THEN MISSION_ITEM_REACHED reports the real seqs on every
//! pass.

use akro_core::{CoreEvent, MissionItem};
use akro_lockstep::{items, Sim};

fn reached(sim: &Sim) -> Vec<(f64, u16)> {
    sim.events()
        .iter()
        .filter_map(|(t, e)| match e {
            CoreEvent::ItemReached(s) => Some((*t, *s)),
            _ => None,
        })
        .collect()
}

/// Closest horizontal distance of the flown (true) path to a point [m].
fn pass_distance(sim: &Sim, n: f64, e: f64) -> f64 {
    sim.trace().all().s.iter().map(|s| (s.truth.pos_ned_m[0] - n).hypot(s.truth.pos_ned_m[1] - e)).fold(f64::INFINITY, f64::min)
}

/// Lowest true horizontal speed between two times [m/s].
fn min_speed(sim: &Sim, t0: f64, t1: f64) -> f64 {
    sim.trace().between(t0, t1).s.iter().map(|s| s.truth.vel_ned_m_s[0].hypot(s.truth.vel_ned_m_s[1])).fold(f64::INFINITY, f64::min)
}

fn t_reached(r: &[(f64, u16)], seq: u16) -> f64 {
    r.iter().find(|x| x.1 == seq).unwrap().0
}

#[test]
fn square_with_pass_radius_0_passes_through_the_corners() {
    let mut sim = Sim::new(21).unwrap();
    let corners = [[80.0, 0.0], [80.0, 80.0], [0.0, 80.0]];
    let mut m = vec![items::takeoff(0, 15.0)];
    for (i, c) in corners.iter().enumerate() {
        m.push(items::waypoint(i as u16 + 1, [c[0], c[1], -15.0], 0.0, f32::NAN));
    }
    m.push(items::waypoint(4, [0.0, 0.0, -15.0], 0.0, f32::NAN));
    sim.fly_mission(m, 200.0).unwrap();
    let d: Vec<f64> = corners.iter().map(|c| pass_distance(&sim, c[0], c[1])).collect();
    let r = reached(&sim);
    let v = min_speed(&sim, t_reached(&r, 1), t_reached(&r, 3));
    println!("closed loop square, p3 = 0: corners passed at {d:.2?} m, lowest speed between corners 1 and 3 {v:.1} m/s");
    assert!(d.iter().all(|x| *x < 1.5), "{d:?}");
    // Never stops; the corners are flown at ≈ 3 m/s (swing out ≤ 5 m).
    assert!(v > 2.0, "{v}");
    assert_eq!(r.iter().map(|x| x.1).collect::<Vec<_>>(), vec![0, 1, 2, 3, 4]);
}

#[test]
fn survey_with_altitude_changes_without_stopping() {
    let mut sim = Sim::new(22).unwrap();
    let m = vec![
        items::takeoff(0, 20.0),
        items::waypoint(1, [100.0, 0.0, -20.0], 0.0, f32::NAN),
        items::waypoint(2, [100.0, 40.0, -30.0], 0.0, f32::NAN),
        items::waypoint(3, [0.0, 40.0, -25.0], 0.0, f32::NAN),
        items::waypoint(4, [0.0, 80.0, -35.0], 0.0, f32::NAN),
        items::waypoint(5, [100.0, 80.0, -20.0], 0.0, f32::NAN),
    ];
    sim.fly_mission(m, 300.0).unwrap();
    let r = reached(&sim);
    let v = min_speed(&sim, t_reached(&r, 1), t_reached(&r, 4));
    let alt_err: Vec<f64> = [(2u16, 30.0), (3, 25.0), (4, 35.0)]
        .iter()
        .map(|&(s, a)| {
            let t = t_reached(&r, s);
            let p = sim.trace().between(t - 0.05, t + 0.05).s[0].truth.pos_ned_m;
            (-p[2] - a).abs()
        })
        .collect();
    println!("closed loop survey: lowest speed from wp 1 to wp 4 {v:.1} m/s, altitude error at wp 2..4 {alt_err:.2?} m");
    assert!(v > 2.0, "stops: {v}");
    assert!(alt_err.iter().all(|e| *e < 1.5), "{alt_err:?}");
}

#[test]
fn do_jump_reports_the_real_items_on_every_pass() {
    let mut sim = Sim::new(23).unwrap();
    let jump = MissionItem { seq: 4, command: 177, // MAV_CMD_DO_JUMP
        frame: 2, params: [1.0, 1.0, 0.0, 0.0], pos_ned_m: [f64::NAN; 3], autocontinue: true };
    let m = vec![
        items::takeoff(0, 15.0),
        items::waypoint(1, [50.0, 0.0, -15.0], 0.0, f32::NAN),
        items::waypoint(2, [50.0, 50.0, -15.0], 0.0, f32::NAN),
        items::waypoint(3, [0.0, 50.0, -15.0], 0.0, f32::NAN),
        jump,
        items::waypoint(5, [0.0, 0.0, -15.0], 0.0, f32::NAN),
    ];
    sim.fly_mission(m, 300.0).unwrap();
    let seqs: Vec<u16> = reached(&sim).iter().map(|x| x.1).collect();
    println!("closed loop DO_JUMP (1 repeat): reached {seqs:?}");
    assert_eq!(seqs, vec![0, 1, 2, 3, 1, 2, 3, 5]);
    let mut current: Vec<u16> = sim
        .events()
        .iter()
        .filter_map(|(_, e)| match e {
            CoreEvent::MissionCurrent(s) => Some(*s),
            _ => None,
        })
        .collect();
    current.dedup();
    // The takeoff is current from the load on (no event for it when armed at item 0).
    current.retain(|s| *s != 0);
    assert_eq!(current, vec![1, 2, 3, 1, 2, 3, 5]);
}

/// DO_ORBIT as a command (MAVSDK `action.do_orbit`): one circle of 15 m radius about a point
/// 30 m north, nose to the centre, at 5 m/s; radius error and heading error to the centre on
/// the constant-speed part. Bad parameters are refused.
#[test]
fn do_orbit_circles_the_point_with_the_nose_in() {
    use akro_core::{CoreCommand, Refusal};
    let mut sim = Sim::new(24).unwrap();
    let orbit = |r: f64, turns: f64| CoreCommand::Orbit { center_ned_m: [30.0, 0.0, f64::NAN], radius_m: r, speed_m_s: 5.0, turns, heading_mode: 1 };
    sim.wait_nav_ready(60.0).unwrap();
    // On the ground: denied.
    assert_eq!(sim.command(orbit(15.0, 1.0)).unwrap_err().kind, Refusal::Denied);
    sim.takeoff(15.0, 40.0).unwrap();
    // Radius below the compiler's 2 m: failed with its reason.
    let e = sim.command(orbit(1.0, 1.0)).unwrap_err();
    assert_eq!(e.kind, Refusal::Failed);
    assert!(e.reason.contains("radius"), "{}", e.reason);
    let t0 = sim.time_s();
    sim.command(orbit(15.0, 1.0)).unwrap();
    // Until the circle is done and the reference hovers again.
    sim.run_until(120.0, |s| s.time_s() > t0 + 10.0 && s.status().reference.is_none_or(|r| r.vel_ned_m_s.iter().all(|v| v.abs() < 1e-3)));
    let w = sim.trace().since(t0);
    let circling: Vec<_> = w.s.iter().filter(|s| (s.ref_vel_ned_m_s[0].hypot(s.ref_vel_ned_m_s[1]) - 5.0).abs() < 0.05).collect();
    assert!(circling.len() > 500, "{} samples at 5 m/s", circling.len());
    let (mut r_err, mut h_err) = (0.0f64, 0.0f64);
    for s in &circling {
        let p = s.truth.pos_ned_m;
        r_err = r_err.max(((p[0] - 30.0).hypot(p[1]) - 15.0).abs());
        let q = s.truth.q_eb;
        let yaw = (2.0 * (q[0] * q[3] + q[1] * q[2])).atan2(1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
        let to_center = (-p[1]).atan2(30.0 - p[0]);
        let d = (yaw - to_center + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        h_err = h_err.max(d.abs());
    }
    println!("closed loop DO_ORBIT r 15 m at 5 m/s nose in: radius error max {r_err:.2} m, heading error to the centre max {:.1}°", h_err.to_degrees());
    assert!(r_err < 1.5, "{r_err}");
    assert!(h_err < 10f64.to_radians(), "{h_err}");
    assert_eq!(sim.status().mode, akro_core::FlightMode::Guided);
}

/// DO_SET_ROI_LOCATION: an 80 m square about a point, the nose on it all the way round (flown
/// sideways and backwards); the true heading error to the point and the tilt, from 5 s after
/// the ROI took effect to the last corner.
#[test]
fn roi_keeps_the_nose_on_the_point_around_a_square() {
    let mut sim = Sim::new(25).unwrap();
    let roi = MissionItem { seq: 1, command: 195, frame: 1, params: [0.0; 4], pos_ned_m: [40.0, 40.0, f64::NAN], autocontinue: true };
    let m = vec![
        items::takeoff(0, 15.0),
        roi,
        items::waypoint(2, [80.0, 0.0, -15.0], 0.0, f32::NAN),
        items::waypoint(3, [80.0, 80.0, -15.0], 0.0, f32::NAN),
        items::waypoint(4, [0.0, 80.0, -15.0], 0.0, f32::NAN),
    ];
    sim.fly_mission(m, 200.0).unwrap();
    let r = reached(&sim);
    let w = sim.trace().between(t_reached(&r, 1) + 5.0, t_reached(&r, 4));
    let mut err = 0.0f64;
    for s in w.s.iter() {
        let p: [f64; 3] = s.truth.pos_ned_m;
        let q: [f64; 4] = s.truth.q_eb;
        let yaw = (2.0 * (q[0] * q[3] + q[1] * q[2])).atan2(1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
        let to_roi = (40.0 - p[1]).atan2(40.0 - p[0]);
        err = err.max(((yaw - to_roi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI).abs());
    }
    let (_, vmin, vmax) = w.speed_stats();
    println!(
        "closed loop ROI square: heading error to the point max {:.1}° over {:.0} s, speed {vmin:.1}..{vmax:.1} m/s, tilt max {:.1}°",
        err.to_degrees(),
        w.s[w.s.len() - 1].t_s - w.s[0].t_s,
        w.max_tilt_rad().to_degrees()
    );
    assert!(err < 6f64.to_radians(), "{err}");
    // The corners bank at 3/4 of the 45° limit; sideways flight adds no tilt beyond it.
    assert!(w.max_tilt_rad() < 45f64.to_radians(), "{}", w.max_tilt_rad());
}
