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
    assert!(v > 4.0, "{v}");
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
