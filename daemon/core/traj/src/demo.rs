//! The show mission of issue 6: every maneuver type in one flight of ≈ 4 minutes (231 s compiled,
//! 1.8 km of track, at 102 m): takeoff, nose-in circle, pirouette, aileron roll,
//! hammerhead, half loop into inverted flight, inverted hover, pull-out, loop, and back to hover
//! over the start point. Used by the benchmarks, the closed-loop and daemon tests and the e2e tests.
//!
//! Its order follows the height each maneuver needs and loses (compiled from hover at 100 m,
//! the compiler's floor margin of [`crate::compile`] is 10 m + 40 % of a maneuver's span above
//! the 15 m aerobatic floor): the aileron roll (entered level at 22 m/s) comes first; the
//! hammerhead (−22 m, pulled out level) turns the sequence back toward the start; the half loop into inverted
//! flight wins 35 m back before the pull-out into hover (−22 m) and the loop (−8 m, from hover: a
//! settled entry); after the loop the compiler joins the last leg in flight and climbs back while
//! slowing to 12 m/s and on the way home, the rest in the stop at the start. The footprint is a strip of
//! ≈ 690 m × 45 m north of the start (the 440 s show before it: 1350 m × 135 m).

use crate::mission::{cmd, MissionItem};

fn wp(seq: u16, n: f64, e: f64, alt: f64) -> MissionItem {
    MissionItem::new(seq, cmd::NAV_WAYPOINT).with_params([0.0, 0.0, 0.0, f32::NAN]).at([n, e, -alt])
}

fn it(seq: u16, c: u16, p: [f32; 4]) -> MissionItem {
    MissionItem::new(seq, c).with_params(p)
}

/// Altitude of the show [m]: the lowest point of the sequence (the hammerhead's exit) keeps the
/// compiler's floor margin.
pub const SHOW_ALT_M: f64 = 102.0;

/// The show mission for a start on the ground at NED (0, 0, 0) heading north.
pub fn show_mission() -> Vec<MissionItem> {
    let alt = SHOW_ALT_M;
    let nan = f64::NAN;
    vec![
        MissionItem::new(0, cmd::NAV_TAKEOFF).at([nan, nan, -alt]),
        it(1, cmd::DO_CHANGE_SPEED, [0.0, 10.0, 0.0, 0.0]),
        // One nose-in turn, r 12 m, entered at the start point.
        it(2, cmd::NAV_LOITER_TURNS, [1.0, 1.0, 12.0, 0.0]).at([0.0, 12.0, -alt]),
        // One turn at 90°/s on the 200 m leg north (200 m, not 150 m: the leg home after the
        // loop then has room to slow down and climb back before the start point).
        it(3, cmd::PIROUETTE, [1.0, 90.0, 0.0, 0.0]),
        wp(4, 200.0, 0.0, alt),
        // The roll entered level at 22 m/s (p1): the compiler's default 29 m/s entry is a dive
        // that saturates the collective on weak airframes (2/50 calm, 6/50 turbulent runs of the
        // ±20 % Monte Carlo go below the floor, tests/tests/show.rs); at 22 m/s all 50 hold.
        // The other maneuvers at their compiler-planned entry (p1 = 0): hammerhead 19, half
        // loop 20, loop 18 m/s.
        it(5, cmd::AILERON_ROLL, [22.0, -1.0, 1.0, 0.0]),
        it(6, cmd::HAMMERHEAD, [0.0, 1.0, 0.0, 0.0]),
        it(7, cmd::TO_INVERTED, [0.0; 4]),
        it(8, cmd::NAV_LOITER_TIME, [5.0, 0.0, 0.0, f32::NAN]),
        // Pull-out from inverted hover into hover: the loop then starts from a settled hover.
        it(9, cmd::TO_REGULAR, [0.0; 4]),
        it(10, cmd::LOOP, [0.0, 1.0, 0.0, 0.0]),
        // Home at 12 m/s: the climb back after the loop fits before the start point.
        it(11, cmd::DO_CHANGE_SPEED, [0.0, 12.0, 0.0, 0.0]),
        wp(12, 0.0, 0.0, alt),
        it(13, cmd::NAV_LOITER_TIME, [5.0, 0.0, 0.0, f32::NAN]),
    ]
}

/// The show with its aileron roll at the compiler's default entry (p1 = 0: the 29 m/s dive of
/// the thesis, 8.3.4) instead of the shipped 22 m/s level entry; everything else as shipped (the
/// robustness comparison of `tests/tests/show.rs` and akro-verify's `@demo-show-roll29`).
pub fn show_mission_roll_29() -> Vec<MissionItem> {
    let mut m = show_mission();
    for it in m.iter_mut().filter(|it| it.command == cmd::AILERON_ROLL) {
        it.params[0] = 0.0;
    }
    m
}
