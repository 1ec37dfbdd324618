//! GIVEN regular forward flight WHEN the mission flies a half loop into inverted flight, an
//! inverted hover, inverted forward flight at 5 m/s and the pull-out to regular flight THEN the
//! inverted hover holds position (RMS about its mean ≤ 1 m horizontal, ≤ 0.5 m vertical) with
//! the heave sign change of eq. 7.57, and the flight returns to regular flight.

use akro_core::CoreEvent;
use akro_lockstep::{items, uq, Sim};
use nalgebra::Vector3;

#[test]
fn half_loop_inverted_hover_and_flight_pull_out() {
    let mut sim = Sim::new(41).unwrap();
    // 60 m: the pull-out (a 22 m half loop down) keeps the aerobatic floor + flown-loss margin.
    let alt = 60.0;
    let m = vec![
        items::takeoff(0, alt),
        items::waypoint(1, [50.0, 0.0, -alt], 0.0, f32::NAN),
        items::to_inverted(2),
        items::loiter_time(3, [f64::NAN; 3], 30.0),
        items::speed(4, 5.0),
        items::waypoint(5, [350.0, 0.0, -alt], 0.0, f32::NAN),
        items::to_regular(6),
        items::waypoint(7, [800.0, 0.0, -alt], 0.0, f32::NAN),
    ];
    let t_end = sim.fly_mission(m, 500.0).unwrap();
    let reached = |seq: u16| sim.event_time(|e| *e == CoreEvent::ItemReached(seq)).unwrap();
    let (t3, t4, t5, t6) = (reached(2), reached(3), reached(5), reached(6));
    // inverted hover: the last 20 s of the loiter
    let w = sim.trace().between(t4 - 20.0, t4);
    assert!(w.s.iter().all(|s| s.inverted), "not inverted during the loiter");
    let upside_down = w.s.iter().all(|s| (uq(s.truth.q_eb) * Vector3::z()).z < -0.9);
    let f = w.hover_figures(w.s[0].ref_pos_ned_m.unwrap());
    // inverted flight: the constant-speed part of leg 5 (reference at 5 m/s), after 2 s
    let cruise: Vec<f64> = sim
        .trace()
        .between(t4, t5)
        .s
        .iter()
        .filter(|s| (s.ref_vel_ned_m_s[0].hypot(s.ref_vel_ned_m_s[1]) - 5.0).abs() < 0.05)
        .map(|s| s.t_s)
        .collect();
    let (c0, c1) = (cruise[0] + 2.0, *cruise.last().unwrap());
    let leg = sim.trace().between(c0, c1);
    let fl = leg.path_figures();
    let (v_mean, _, _) = leg.speed_stats();
    // pull-out (item 6) and the 5 s after it
    let pull = sim.trace().between(t5, t6 + 5.0);
    let (_, _, v_pull) = sim.trace().between(t6, t6 + 5.0).speed_stats();
    let exit = sim.trace().between(t6 - 1.0, t6 + 1.0);
    println!(
        "inverted: half loop done {t3:.1} s; inverted hover rms h {:.3} m v {:.3} m offset {:.2?} att rms {:.4} (upside down: {upside_down}); \
         inverted flight ({:.0} s) at {v_mean:.2} m/s xtrack rms {:.3} (speed err max {:.2}) alt rms {:.3}; after pull-out max speed {v_pull:.1} m/s, \
         servo step {:.3}, exit att err {:.3}; mission end {t_end:.1} s",
        f.rms_h_m,
        f.rms_v_m,
        f.mean_offset_m,
        f.att_rms_rad,
        c1 - c0,
        fl.xtrack_rms_m,
        fl.speed_err_max_m_s,
        fl.alt_rms_m,
        pull.max_cmd_step(),
        exit.att_err_max_rad()
    );
    assert!(upside_down);
    assert!(f.rms_h_m <= 1.0, "{f:?}");
    assert!(f.rms_v_m <= 0.5, "{f:?}");
    assert!(leg.s.iter().all(|s| s.inverted));
    assert!(c1 - c0 > 20.0);
    assert!((v_mean - 5.0).abs() < 0.5, "inverted speed {v_mean}");
    assert!(fl.xtrack_rms_m <= 1.0, "{fl:?}");
    assert!(pull.max_cmd_step() <= 0.2);
    assert!(exit.att_err_max_rad() <= 0.1);
    assert!(
        sim.trace().since(t6 + 5.0).s.iter().all(|s| !s.inverted),
        "still inverted after the pull-out"
    );
    let z = (uq(sim.truth().q_eb) * Vector3::z()).z;
    assert!(z > 0.99, "not upright at the end: {z}");
}
