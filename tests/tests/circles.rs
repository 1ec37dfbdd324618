//! GIVEN hover at 15 m WHEN the mission flies circles at 10 m/s with a 30° bank (radius
//! v²/(g·tan 30°) = 17.7 m) with the nose forward, in (nose circle), out (tail circle) or at a
//! constant heading, or a pirouette superimposed on a straight leg THEN the path RMS stays
//! ≤ 1.5 m over the maneuver.

use akro_core::CoreEvent;
use akro_lockstep::{items, Sim};

const RADIUS_M: f32 = 17.7;

/// Fly `maneuver` (item 3) after a speed item and an entry waypoint; report the path RMS over
/// item 3 only.
fn fly(name: &str, maneuver: akro_core::MissionItem, speed: f32, seed: u64) -> f64 {
    let mut sim = Sim::new(seed).unwrap();
    let m = vec![
        items::takeoff(0, 15.0),
        items::speed(1, speed),
        items::waypoint(2, [60.0, 0.0, -15.0], 0.0, f32::NAN),
        maneuver,
    ];
    let t_end = sim.fly_mission(m, 300.0).unwrap();
    let t0 = sim.event_time(|e| *e == CoreEvent::ItemReached(2)).expect("entry reached");
    let t1 = sim.event_time(|e| *e == CoreEvent::ItemReached(3)).unwrap_or(t_end);
    let w = sim.trace().between(t0, t1);
    let f = w.path_figures();
    let (_, vmin, vmax) = w.speed_stats();
    println!(
        "{name}: {t0:.1}-{t1:.1} s path rms {:.3} m, xtrack rms {:.3} (mean {:.3}), alt rms {:.3}, att rms {:.4}, tilt max {:.3} rad, speed {vmin:.1}..{vmax:.1} m/s",
        f.path_rms_m,
        f.xtrack_rms_m,
        f.xtrack_mean_m,
        f.alt_rms_m,
        f.att_rms_rad,
        w.max_tilt_rad()
    );
    assert!(t1 - t0 > 5.0, "maneuver too short: {t0}-{t1}");
    f.path_rms_m
}

#[test]
fn nose_circle() {
    let rms = fly(
        "nose circle",
        items::circle(3, [60.0, RADIUS_M as f64, -15.0], 1.0, RADIUS_M, 1.0),
        10.0,
        21,
    );
    assert!(rms <= 1.5, "{rms}");
}

#[test]
fn tail_circle() {
    let rms = fly(
        "tail circle",
        items::circle(3, [60.0, RADIUS_M as f64, -15.0], 1.0, RADIUS_M, 2.0),
        10.0,
        22,
    );
    assert!(rms <= 1.5, "{rms}");
}

#[test]
fn constant_heading_circle() {
    let rms = fly(
        "constant-heading circle",
        items::circle(3, [60.0, RADIUS_M as f64, -15.0], 1.0, RADIUS_M, 3.0),
        10.0,
        23,
    );
    assert!(rms <= 1.5, "{rms}");
}

#[test]
fn pirouette_in_straight_flight() {
    let mut sim = Sim::new(24).unwrap();
    let m = vec![
        items::takeoff(0, 15.0),
        items::speed(1, 8.0),
        items::waypoint(2, [-20.0, 0.0, -15.0], 0.0, 180.0),
        items::waypoint(3, [60.0, 0.0, -15.0], 0.0, 180.0),
        items::pirouette(4, 1.5, 90.0),
        items::waypoint(5, [200.0, 0.0, -15.0], 0.0, f32::NAN),
        // (akro-traj refuses a pirouette leg that is the last item: reported to the integrator)
        items::waypoint(6, [200.0, 150.0, -15.0], 0.0, f32::NAN),
    ];
    let t_end = sim.fly_mission(m, 300.0).unwrap();
    let t0 = sim.event_time(|e| *e == CoreEvent::ItemReached(3)).expect("entry reached");
    let t1 = sim.event_time(|e| *e == CoreEvent::ItemReached(5)).unwrap_or(t_end);
    let w = sim.trace().between(t0, t1);
    let f = w.path_figures();
    let (y0, y1) = (w.s[0].truth.q_eb, w.s[w.s.len() - 1].truth.q_eb);
    println!(
        "pirouette: {t0:.1}-{t1:.1} s path rms {:.3} m, xtrack rms {:.3}, att rms {:.4}, yaw {:.2} -> {:.2}",
        f.path_rms_m,
        f.xtrack_rms_m,
        f.att_rms_rad,
        akro_lockstep::uq(y0).euler_angles().2,
        akro_lockstep::uq(y1).euler_angles().2
    );
    assert!(f.path_rms_m <= 1.5, "{f:?}");
}
