#![allow(dead_code)]
use akro_params::HeliParams;
use akro_traj::*;

pub fn params() -> HeliParams {
    HeliParams::akroheli()
}

pub fn ground_start() -> StartState {
    StartState { pos_ned_m: [0.0, 0.0, 0.0], yaw_rad: 0.0, on_ground: true }
}

pub fn hover_start(alt: f64) -> StartState {
    StartState { pos_ned_m: [0.0, 0.0, -alt], yaw_rad: 0.0, on_ground: false }
}

pub fn takeoff(seq: u16, alt: f64) -> MissionItem {
    MissionItem::new(seq, cmd::NAV_TAKEOFF).at([f64::NAN, f64::NAN, -alt])
}

pub fn wp(seq: u16, n: f64, e: f64, alt: f64) -> MissionItem {
    MissionItem::new(seq, cmd::NAV_WAYPOINT).with_params([0.0, 0.0, 0.0, f32::NAN]).at([n, e, -alt])
}

pub fn land(seq: u16) -> MissionItem {
    MissionItem::new(seq, cmd::NAV_LAND)
}

pub fn item(seq: u16, command: u16, params: [f32; 4]) -> MissionItem {
    MissionItem::new(seq, command).with_params(params)
}

/// Replays at 50 Hz following the reference exactly; returns all references.
pub fn replay(traj: &CompiledTrajectory) -> Vec<Reference> {
    let mut g = TrajectoryGenerator::new(traj.clone(), 0.02);
    let mut out = Vec::new();
    let mut pos = traj.start_pos_ned_m;
    let mut vel = [0.0; 3];
    for _ in 0..(traj.nodes.len() * 10 + 20) {
        let r = g.step(pos, vel);
        pos = r.pos_ned_m;
        vel = r.vel_ned_m_s;
        out.push(r);
        if g.finished() {
            break;
        }
    }
    out
}

pub const NAN: f64 = f64::NAN;

/// A mission with every regular segment type.
pub fn regular_mission() -> Vec<MissionItem> {
    vec![
        takeoff(0, 15.0),
        wp(1, 80.0, 0.0, 15.0),
        wp(2, 80.0, 70.0, 15.0),
        wp(3, 0.0, 60.0, 15.0),
        item(4, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, 200.0]),
        item(5, cmd::NAV_LOITER_TURNS, [1.0, 0.0, 15.0, 0.0]).at([0.0, 30.0, -15.0]),
        item(6, cmd::NAV_LOITER_TURNS, [1.0, 1.0, -12.0, 0.0]).at([0.0, 30.0, -15.0]),
        item(7, cmd::NAV_LOITER_TURNS, [1.0, 2.0, 12.0, 0.0]).at([0.0, 30.0, -15.0]),
        item(8, cmd::NAV_LOITER_TURNS, [1.0, 3.0, 12.0, 0.0]).at([0.0, 30.0, -15.0]),
        item(9, cmd::CONDITION_YAW, [90.0, 30.0, 1.0, 1.0]),
        item(10, cmd::PIROUETTE, [1.0, 45.0, 0.0, 0.0]),
        wp(11, 0.0, 230.0, 15.0),
        item(12, cmd::DO_CHANGE_SPEED, [0.0, 12.0, 0.0, 0.0]),
        wp(13, -60.0, 230.0, 20.0),
        item(14, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4]),
    ]
}

/// A mission with every aerobatic segment type (starts in hover at 60 m).
pub fn aerobatic_mission() -> Vec<MissionItem> {
    vec![
        item(0, cmd::LOOP, [0.0, 1.0, 0.0, 0.0]),
        item(1, cmd::AILERON_ROLL, [0.0, 1.0, 1.0, 0.0]),
        item(2, cmd::HAMMERHEAD, [0.0, -1.0, 0.0, 0.0]),
        item(3, cmd::TO_INVERTED, [0.0; 4]),
        item(4, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, f32::NAN]),
        wp(5, 0.0, 60.0, 110.0),
        item(6, cmd::TO_REGULAR, [0.0; 4]),
        item(7, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, f32::NAN]),
    ]
}
