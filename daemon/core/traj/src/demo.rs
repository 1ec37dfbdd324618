//! The show mission: every segment type in one flight (≈7 minutes, 2200 nodes, at 120 m), ending in hover at the
//! start point. Used by the benchmark and available to the flight-core and daemon tests.

use crate::mission::{cmd, MissionItem};

fn wp(seq: u16, n: f64, e: f64, alt: f64) -> MissionItem {
    MissionItem::new(seq, cmd::NAV_WAYPOINT).with_params([0.0, 0.0, 0.0, f32::NAN]).at([n, e, -alt])
}

fn it(seq: u16, c: u16, p: [f32; 4]) -> MissionItem {
    MissionItem::new(seq, c).with_params(p)
}

/// The show mission for a start on the ground at NED (0, 0, 0) heading north.
pub fn show_mission() -> Vec<MissionItem> {
    // High enough that every maneuver flies its compiler-planned entry (the aileron roll's
    // 29 m/s speed gain is a ≈45 m dive) and the sequence loop → roll → hammerhead keeps the
    // aerobatic floor plus the flown-loss margin.
    let alt = 120.0;
    let nan = f64::NAN;
    vec![
        MissionItem::new(0, cmd::NAV_TAKEOFF).at([nan, nan, -alt]),
        it(1, cmd::DO_CHANGE_SPEED, [0.0, 10.0, 0.0, 0.0]),
        wp(2, 120.0, 0.0, alt),
        wp(3, 120.0, 120.0, alt),
        it(4, cmd::NAV_LOITER_TURNS, [1.0, 1.0, 15.0, 0.0]).at([120.0, 150.0, -alt]),
        it(5, cmd::PIROUETTE, [1.5, 45.0, 0.0, 0.0]),
        wp(6, 120.0, 360.0, alt),
        it(7, cmd::LOOP, [0.0, 1.0, 0.0, 0.0]),
        it(8, cmd::AILERON_ROLL, [0.0, -1.0, 1.0, 0.0]),
        it(9, cmd::HAMMERHEAD, [0.0, 1.0, 0.0, 0.0]),
        wp(10, 60.0, 400.0, alt),
        it(11, cmd::TO_INVERTED, [0.0; 4]),
        it(12, cmd::NAV_LOITER_TIME, [5.0, 0.0, 0.0, f32::NAN]),
        it(13, cmd::TO_REGULAR, [5.0, 0.0, 0.0, 0.0]),
        wp(14, 0.0, 0.0, alt),
        it(15, cmd::NAV_LOITER_TIME, [5.0, 0.0, 0.0, 0.0]),
    ]
}
