//! Where a stored mission starts: the one path by which the daemon and the closed-loop tests turn
//! a stored MAVLink mission into the trajectory that is flown, from wherever the helicopter is
//! (on the ground or in hover) and at whichever item (the first, a MISSION_SET_CURRENT, the item
//! an interruption left off at).
//!
//! Rules on top of [`compile_from`] (the item compiler):
//! - A QGC WPL home line (seq 0: a NAV_WAYPOINT at home on the ground, what MAVProxy and QGC
//!   upload first) is not flown (ArduPilot treats item 0 as home).
//! - On the ground, a mission whose first navigation item is not a NAV_TAKEOFF starts with a
//!   vertical climb to that item's altitude (PX4 and MAVSDK plans; ArduPilot would refuse to take
//!   off in AUTO). The climb belongs to the first flown item: MISSION_CURRENT shows it, no
//!   MISSION_ITEM_REACHED is reported for it.
//! - In the air, a NAV_TAKEOFF at or below the current altitude is already done (the compiler).

use crate::builder::{Builder, Regular, SAMPLES_PER_NODE};
use crate::compiler::{compile, compile_from};
use crate::node::{MoveKind, DT_NODE_S};
use crate::quat::V3;
use crate::segments::{accel, wrap_pi};
use crate::envelope::Envelope;
use crate::error::{CompileError, Rule};
use crate::mission::{cmd, frame, MissionItem, StartState};
use crate::node::CompiledTrajectory;
use akro_params::HeliParams;

/// Takeoff altitude above ground when neither the command nor the mission gives one [m].
pub const DEFAULT_TAKEOFF_ALT_M: f64 = 10.0;
/// A home line lies within this horizontal distance of home [m].
const HOME_LINE_M: f64 = 5.0;

/// MAV_CMD_NAV_DELAY: a navigation command that does not move the helicopter.
const NAV_DELAY: u16 = 93;

/// Navigation items that move the helicopter (vs DO_/CONDITION_ items and NAV_DELAY, which can
/// wait on the ground before the takeoff).
fn is_nav(command: u16) -> bool {
    (command < 100 && command != NAV_DELAY) || command >= 31000
}

/// Ground level (NED down) the compiler uses for this start.
fn ground_down_m(start: &StartState, env: &Envelope) -> f64 {
    env.ground_down_m.filter(|g| g.is_finite()).unwrap_or(match env.home_ned_m {
        Some(h) if h[2].is_finite() => h[2],
        _ if start.on_ground => start.pos_ned_m[2],
        _ => 0.0,
    })
}

/// Item 0 is a home line: a NAV_WAYPOINT in a global frame, at home (or at lat = lon = 0, which
/// the caller passes as NaN) and at ground level (±5 m absolute, ±0.5 m relative altitude).
pub fn is_home_line(it: &MissionItem, env: &Envelope) -> bool {
    if it.seq != 0 || it.command != cmd::NAV_WAYPOINT {
        return false;
    }
    let home = env.home_ned_m.unwrap_or([0.0; 3]);
    let [x, y, z] = it.pos_ned_m;
    let here = (x.is_nan() && y.is_nan()) || (x - home[0]).hypot(y - home[1]) < HOME_LINE_M;
    let ground_tol_m = match it.frame {
        frame::GLOBAL | frame::GLOBAL_INT => 5.0,
        frame::GLOBAL_RELATIVE_ALT | frame::GLOBAL_RELATIVE_ALT_INT => 0.5,
        _ => return false,
    };
    here && (z - home[2]).abs() < ground_tol_m
}

/// The item a mission starts at when started from the beginning (after a home line).
pub fn first_flown_seq(items: &[MissionItem], env: &Envelope) -> u16 {
    match items.first() {
        Some(it) if items.len() > 1 && is_home_line(it, env) => 1,
        _ => 0,
    }
}

/// NAV_TAKEOFF items below the altitude floor: (seq, asked height above ground [m]); they
/// climb to `env.floor_agl_m` (the operator is told at upload).
pub fn raised_takeoffs(items: &[MissionItem], start: &StartState, env: &Envelope) -> Vec<(u16, f64)> {
    let ground = ground_down_m(start, env);
    items
        .iter()
        .filter(|it| it.command == cmd::NAV_TAKEOFF && it.pos_ned_m[2].is_finite())
        .map(|it| (it.seq, ground - it.pos_ned_m[2]))
        .filter(|(_, agl)| *agl < env.floor_agl_m)
        .collect()
}

/// Compiles the stored mission `items` (seq == index) from `start`, flying from item
/// `first_seq` on (0: from the beginning, a home line skipped); the rules are in the module
/// comment. Seqs in the result are the mission's.
pub fn compile_mission(items: &[MissionItem], first_seq: u16, start: &StartState, params: &HeliParams, env: &Envelope) -> Result<CompiledTrajectory, CompileError> {
    if items.is_empty() {
        return Err(CompileError::new(None, Rule::EmptyMission, "no items"));
    }
    let first = if first_seq == 0 { first_flown_seq(items, env) } else { first_seq };
    if first as usize >= items.len() {
        return Err(CompileError::new(Some(first), Rule::BadSequence, format!("start item {first} is beyond the last item {}", items.len() - 1)));
    }
    // A jump to the home line would fly to the ground at home (ArduPilot refuses a jump to 0 too).
    if first_flown_seq(items, env) == 1 {
        if let Some(j) = items.iter().find(|it| it.command == cmd::DO_JUMP && it.params[0] == 0.0) {
            return Err(CompileError::new(Some(j.seq), Rule::InvalidParam(1), "DO_JUMP target 0 is the home line, which is not flown"));
        }
    }
    let first_nav = items[first as usize..].iter().find(|it| is_nav(it.command));
    let needs_climb = start.on_ground && first_nav.is_some_and(|it| it.command != cmd::NAV_TAKEOFF);
    if !needs_climb {
        return compile_from(items, first, start, params, env);
    }
    // The implicit takeoff: to the first navigation item's altitude (the compiler raises it to
    // the floor), compiled alone, then the mission from the hover it ends in.
    let ground = ground_down_m(start, env);
    let agl = first_nav.map(|it| ground - it.pos_ned_m[2]).filter(|a| a.is_finite() && *a > 1.0).unwrap_or(DEFAULT_TAKEOFF_ALT_M);
    let takeoff = MissionItem {
        seq: 0,
        command: cmd::NAV_TAKEOFF,
        frame: frame::LOCAL_NED,
        params: [0.0; 4],
        pos_ned_m: [f64::NAN, f64::NAN, ground - agl],
        autocontinue: true,
    };
    let climb = compile(&[takeoff], start, params, env).map_err(|mut e| {
        // The climb is the first flown item's.
        e.item = Some(first);
        e
    })?;
    let end = climb.nodes.last().map_or(start.pos_ned_m, |n| n.pos_ned_m);
    let hover = StartState { pos_ned_m: end, yaw_rad: start.yaw_rad, on_ground: false };
    // The rest is compiled in the air: the ground stays where the climb left it.
    let env_air = Envelope { ground_down_m: Some(ground), ..env.clone() };
    let rest = compile_from(items, first, &hover, params, &env_air)?;
    Ok(append(climb, rest, first))
}

/// As [`compile_mission`] for a helicopter in flight moving at `vel_ned_m_s` (a jump with
/// MISSION_SET_CURRENT while the mission is flown): the trajectory starts where the helicopter
/// is at its speed, decelerates along its track to hover (the speed-change law of every other
/// deceleration, at the envelope's limit), and flies the mission from where it stops, so the
/// reference does not jump to a standstill. Below 1 m/s, or on the ground, as `compile_mission`.
pub fn compile_mission_in_flight(items: &[MissionItem], first_seq: u16, start: &StartState, vel_ned_m_s: [f64; 3], params: &HeliParams, env: &Envelope) -> Result<CompiledTrajectory, CompileError> {
    let u0 = vel_ned_m_s[0].hypot(vel_ned_m_s[1]);
    if start.on_ground || !u0.is_finite() || u0 < 1.0 || items.is_empty() {
        return compile_mission(items, first_seq, start, params, env);
    }
    let first = if first_seq == 0 { first_flown_seq(items, env) } else { first_seq };
    let p = V3::from(start.pos_ned_m);
    let chi = vel_ned_m_s[1].atan2(vel_ned_m_s[0]);
    let mut b = Builder::new(params, env, p, start.yaw_rad, MoveKind::Decelerate);
    // The first sample: steady level flight along the track at the current speed (ψ = χ − β).
    let steady = Regular { vel: V3::new(vel_ned_m_s[0], vel_ned_m_s[1], 0.0), acc: V3::zeros(), chi, theta_xr: 0.0, phi_xr: 0.0, beta: wrap_pi(chi - start.yaw_rad), u_x: u0 };
    b.push_regular_at(p, &steady);
    b.samples.remove(0);
    b.samples[0].t = 0.0;
    b.item = Some(first);
    accel::change_speed(&mut b, 0.0, 0.0, MoveKind::Decelerate);
    b.hold_samples(SAMPLES_PER_NODE);
    let stop = b.pos();
    let yaw = b.heading();
    let nodes = b.finish();
    let head = CompiledTrajectory { nodes, dt_node_s: DT_NODE_S, item_end_node: Vec::new(), start_pos_ned_m: start.pos_ned_m, start_yaw_rad: start.yaw_rad, ends_on_ground: false };
    let env_air = Envelope { ground_down_m: Some(ground_down_m(start, env)), ..env.clone() };
    let hover = StartState { pos_ned_m: [stop.x, stop.y, stop.z], yaw_rad: yaw, on_ground: false };
    let rest = compile_mission(items, first, &hover, params, &env_air)?;
    Ok(append(head, rest, first))
}

/// `head` then `tail` (which starts in the hover `head` ends in): one trajectory, the head's
/// nodes labelled as item `head_seq`, node times and maneuver ids continued.
fn append(mut head: CompiledTrajectory, tail: CompiledTrajectory, head_seq: u16) -> CompiledTrajectory {
    for n in &mut head.nodes {
        n.item_seq = Some(head_seq);
    }
    let t0 = head.duration_s();
    let id0 = head.nodes.iter().map(|n| n.m.id).max().unwrap_or(0);
    let k0 = head.nodes.len().saturating_sub(1);
    // The tail's first node is the head's last (the same hover).
    head.nodes.extend(tail.nodes.iter().skip(1).map(|n| {
        let mut n = *n;
        n.t_s += t0;
        n.m.id += id0;
        n
    }));
    head.item_end_node = tail.item_end_node.iter().map(|&(s, k)| (s, k + k0)).collect();
    head.ends_on_ground = tail.ends_on_ground;
    head
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wp(seq: u16, ned: [f64; 3]) -> MissionItem {
        MissionItem { seq, command: cmd::NAV_WAYPOINT, frame: frame::GLOBAL_RELATIVE_ALT_INT, params: [0.0, 0.0, 0.0, f32::NAN], pos_ned_m: ned, autocontinue: true }
    }

    #[test]
    fn home_line_only_at_seq_0_at_home_on_the_ground() {
        let env = Envelope::default();
        assert!(is_home_line(&wp(0, [1.0, -2.0, 0.2]), &env));
        assert!(is_home_line(&wp(0, [f64::NAN, f64::NAN, 0.0]), &env));
        assert!(!is_home_line(&wp(0, [1.0, -2.0, -10.0]), &env), "above home: a real waypoint");
        assert!(!is_home_line(&wp(0, [30.0, 0.0, 0.0]), &env), "away from home");
        assert!(!is_home_line(&wp(1, [0.0, 0.0, 0.0]), &env), "only item 0");
        let abs = MissionItem { frame: frame::GLOBAL_INT, ..wp(0, [0.0, 0.0, 3.0]) };
        assert!(is_home_line(&abs, &env), "absolute altitude within 5 m of home's");
        let items = [wp(0, [0.0, 0.0, 0.0]), wp(1, [0.0, 0.0, -10.0])];
        assert_eq!(first_flown_seq(&items, &env), 1);
        assert_eq!(first_flown_seq(&items[..1], &env), 0, "a lone home line is the mission");
    }

    #[test]
    fn implicit_takeoff_belongs_to_the_first_item() {
        let p = HeliParams::akroheli();
        let env = Envelope::default();
        let ground = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
        let items = [wp(0, [0.0, 0.0, 0.0]), wp(1, [40.0, 0.0, -12.0]), wp(2, [40.0, 30.0, -12.0])];
        let t = compile_mission(&items, 0, &ground, &p, &env).unwrap();
        let seqs: Vec<u16> = t.item_end_node.iter().map(|x| x.0).collect();
        assert_eq!(seqs, vec![1, 2], "home line not flown, no reached event for the climb");
        assert!(t.nodes.iter().all(|n| n.item_seq.map_or(true, |s| s >= 1)));
        // It climbs vertically to 12 m before leaving: the node at 11.5 m is still over home.
        let n = t.nodes.iter().find(|n| n.pos_ned_m[2] < -11.5).unwrap();
        assert!(n.pos_ned_m[0].hypot(n.pos_ned_m[1]) < 0.5, "{:?}", n.pos_ned_m);
        assert!(t.nodes.windows(2).all(|w| w[1].t_s > w[0].t_s && (w[1].t_s - w[0].t_s - t.dt_node_s).abs() < 1e-9));
        let end = t.nodes[t.item_end_node[1].1].pos_ned_m;
        assert!((end[0] - 40.0).abs() < 1.0 && (end[1] - 30.0).abs() < 1.0 && (end[2] + 12.0).abs() < 0.5, "{end:?}");
        // Start at item 2 from the ground: the climb is item 2's.
        let t2 = compile_mission(&items, 2, &ground, &p, &env).unwrap();
        assert_eq!(t2.item_end_node.iter().map(|x| x.0).collect::<Vec<_>>(), vec![2]);
        assert_eq!(compile_mission(&items, 3, &ground, &p, &env).unwrap_err().rule, Rule::BadSequence);
    }

    #[test]
    fn a_jump_in_flight_decelerates_from_the_current_speed() {
        let p = HeliParams::akroheli();
        let env = Envelope::default();
        let items = [wp(0, [0.0, 0.0, 0.0]), wp(1, [100.0, 0.0, -10.0]), wp(2, [0.0, 60.0, -10.0])];
        let here = StartState { pos_ned_m: [30.0, 0.0, -10.0], yaw_rad: 0.0, on_ground: false };
        let t = compile_mission_in_flight(&items, 2, &here, [10.0, 0.0, 0.0], &p, &env).unwrap();
        let n0 = &t.nodes[0];
        assert!((n0.vel_ned_m_s[0] - 10.0).abs() < 0.1 && (n0.pos_ned_m[0] - 30.0).abs() < 1e-6, "starts at the current speed: {:?}", n0.vel_ned_m_s);
        assert_eq!(t.item_end_node.iter().map(|x| x.0).collect::<Vec<_>>(), vec![2]);
        assert!(t.nodes.iter().all(|n| n.item_seq.map_or(true, |s| s == 2)));
        // No jump in the reference: consecutive nodes 0.2 s apart move ≤ 10 m/s × 0.2 s.
        assert!(t.nodes.windows(2).all(|w| {
            let d = (0..3).map(|k| (w[1].pos_ned_m[k] - w[0].pos_ned_m[k]).powi(2)).sum::<f64>().sqrt();
            d <= 10.0 * 0.2 + 0.05
        }));
        // Stops ahead (the braking distance), then item 2.
        let stop_x = t.nodes.iter().find(|n| n.vel_ned_m_s[0].abs() < 0.01).unwrap().pos_ned_m[0];
        assert!(stop_x > 35.0 && stop_x < 70.0, "{stop_x}");
        let end = t.nodes[t.item_end_node[0].1].pos_ned_m;
        assert!(end[0].abs() < 1.0 && (end[1] - 60.0).abs() < 1.0, "{end:?}");
        // Slow: as compile_mission.
        assert_eq!(compile_mission_in_flight(&items, 2, &here, [0.2, 0.0, 0.0], &p, &env).unwrap(), compile_mission(&items, 2, &here, &p, &env).unwrap());
    }

    #[test]
    fn takeoff_below_the_floor_is_raised_and_reported() {
        let env = Envelope::default();
        let ground = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
        let to = MissionItem { seq: 0, command: cmd::NAV_TAKEOFF, frame: frame::GLOBAL_RELATIVE_ALT_INT, params: [0.0; 4], pos_ned_m: [f64::NAN, f64::NAN, -2.5], autocontinue: true };
        let r = raised_takeoffs(&[to], &ground, &env);
        assert_eq!(r.len(), 1);
        assert!((r[0].1 - 2.5).abs() < 1e-9);
        let t = compile_mission(&[to], 0, &ground, &HeliParams::akroheli(), &env).unwrap();
        let top = t.nodes.iter().map(|n| -n.pos_ned_m[2]).fold(f64::MIN, f64::max);
        assert!((top - env.floor_agl_m).abs() < 0.05, "climbs to the floor: {top}");
        assert!(raised_takeoffs(&[MissionItem { pos_ned_m: [f64::NAN, f64::NAN, -5.0], ..to }], &ground, &env).is_empty());
    }
}
