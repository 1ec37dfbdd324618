//! Regression tests of the requests from core (briefs/requests/traj.md items 2 and 3).

use super::common;
use akro_traj::*;
use common::*;

fn compile_ok(items: Vec<MissionItem>, env: &Envelope) -> CompiledTrajectory {
    compile(&items, &ground_start(), &params(), env).unwrap_or_else(|e| panic!("refused: {e}"))
}

#[test]
fn pirouette_waypoint_then_loiter_compiles() {
    let t = compile_ok(
        vec![takeoff(0, 10.0), item(1, cmd::PIROUETTE, [1.0, 30.0, 0.0, 0.0]), wp(2, 150.0, 0.0, 10.0), item(3, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, 0.0]), land(4)],
        &Envelope::default(),
    );
    let seqs: Vec<u16> = t.item_end_node.iter().map(|x| x.0).collect();
    assert!([0, 1, 2, 3, 4].iter().all(|s| seqs.contains(s)), "{seqs:?}");
    // The pirouette is flown on leg 2: heading turns through a full turn during it.
    assert!(t.nodes.iter().any(|n| n.omega_b_rad_s[2].abs() > 0.3 && n.item_seq == Some(2)));
}

#[test]
fn pirouette_leg_length_is_checked_against_its_own_leg() {
    // Leg 2 is long enough for the pirouette; leg 3 is short. Must compile.
    compile_ok(vec![takeoff(0, 10.0), item(1, cmd::PIROUETTE, [1.0, 30.0, 0.0, 0.0]), wp(2, 150.0, 0.0, 10.0), wp(3, 160.0, 0.0, 10.0)], &Envelope::default());
    // Leg 2 too short, leg 3 long: refused naming item 2.
    let e = compile(&[takeoff(0, 10.0), item(1, cmd::PIROUETTE, [1.0, 30.0, 0.0, 0.0]), wp(2, 10.0, 0.0, 10.0), wp(3, 300.0, 0.0, 10.0)], &ground_start(), &params(), &Envelope::default()).unwrap_err();
    assert_eq!((e.item, e.rule), (Some(2), Rule::LegTooShort), "{e}");
}

#[test]
fn pirouette_leg_as_last_item_compiles() {
    let t = compile_ok(vec![takeoff(0, 10.0), item(1, cmd::PIROUETTE, [1.0, 30.0, 0.0, 0.0]), wp(2, 150.0, 0.0, 10.0)], &Envelope::default());
    let seqs: Vec<u16> = t.item_end_node.iter().map(|x| x.0).collect();
    assert!(seqs.contains(&1) && seqs.contains(&2), "{seqs:?}");
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!((last[0] - 150.0).abs() < 0.5, "{last:?}");
}

#[test]
fn return_to_launch_goes_to_home_not_the_start() {
    // Compiled in the air away from home: RTL must fly to Envelope::home_ned_m and land there.
    let env = Envelope { home_ned_m: Some([0.0, 0.0, 0.0]), ..Envelope::default() };
    let start = StartState { pos_ned_m: [80.0, -40.0, -20.0], yaw_rad: 0.0, on_ground: false };
    let items = [wp(0, 120.0, -40.0, 20.0), item(1, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4])];
    let t = compile(&items, &start, &params(), &env).unwrap_or_else(|e| panic!("{e}"));
    assert!(t.ends_on_ground);
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!(last[0].abs() < 0.5 && last[1].abs() < 0.5 && last[2].abs() < 0.05, "landed at {last:?}, home is the origin");
    // Returns at the current altitude (20 m) before the descent.
    let n_home = t.nodes.iter().position(|n| n.pos_ned_m[0].abs() < 0.5 && n.pos_ned_m[1].abs() < 0.5).unwrap();
    assert!((t.nodes[n_home].pos_ned_m[2] + 20.0).abs() < 0.5, "{:?}", t.nodes[n_home].pos_ned_m);
    // Another home: lands there.
    let env = Envelope { home_ned_m: Some([10.0, 30.0, 0.0]), ..Envelope::default() };
    let t = compile(&items, &start, &params(), &env).unwrap();
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!((last[0] - 10.0).abs() < 0.5 && (last[1] - 30.0).abs() < 0.5 && last[2].abs() < 0.05, "{last:?}");
}

#[test]
fn return_to_launch_goes_to_the_nearest_rally_point() {
    // ArduPilot Copter: RTL (also the mission item) lands at the nearest of home and the rally
    // points. From (120, -40): the rally point at (100, -60) (28 m) beats home and (-50, 0).
    let start = StartState { pos_ned_m: [80.0, -40.0, -20.0], yaw_rad: 0.0, on_ground: false };
    let items = [wp(0, 120.0, -40.0, 20.0), item(1, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4])];
    let env = Envelope { rally_ne_m: vec![[-50.0, 0.0], [100.0, -60.0]], ..Envelope::default() };
    let t = compile(&items, &start, &params(), &env).unwrap_or_else(|e| panic!("{e}"));
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!((last[0] - 100.0).abs() < 0.5 && (last[1] + 60.0).abs() < 0.5 && last[2].abs() < 0.05, "landed at {last:?}");
    // Home nearer than every rally point: home.
    let env = Envelope { rally_ne_m: vec![[300.0, 0.0]], ..Envelope::default() };
    let last = compile(&items, &start, &params(), &env).unwrap().nodes.last().unwrap().pos_ned_m;
    assert!(last[0].abs() < 0.5 && last[1].abs() < 0.5, "landed at {last:?}, home is nearer");
}

#[test]
fn return_to_launch_without_explicit_home_goes_to_the_ned_origin() {
    let start = StartState { pos_ned_m: [80.0, -40.0, -20.0], yaw_rad: 0.0, on_ground: false };
    let items = [wp(0, 120.0, -40.0, 20.0), item(1, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4])];
    let t = compile(&items, &start, &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!(last[0].abs() < 0.5 && last[1].abs() < 0.5 && last[2].abs() < 0.05, "landed at {last:?}, not at the NED origin");
}

#[test]
fn pirouette_after_waypoints_and_from_hover() {
    let env = Envelope::default();
    let p = params();
    // From a hover start, after a waypoint, followed by a waypoint and other items (50 m: the
    // loop keeps the aerobatic floor + its flown-loss margin).
    for tail in [
        vec![item(3, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, 0.0])],
        vec![wp(3, 350.0, 0.0, 50.0), item(4, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, 0.0])],
        vec![item(3, cmd::DO_CHANGE_SPEED, [0.0, 5.0, 0.0, 0.0]), wp(4, 350.0, 30.0, 50.0), land(5)],
        vec![wp(3, 330.0, 0.0, 50.0), wp(4, 330.0, 5.0, 50.0)],
        vec![item(3, cmd::LOOP, [0.0, 1.0, 0.0, 0.0])],
    ] {
        let mut m = vec![wp(0, 20.0, 0.0, 50.0), item(1, cmd::PIROUETTE, [1.0, 30.0, 0.0, 0.0]), wp(2, 300.0, 0.0, 50.0)];
        m.extend(tail);
        let t = compile(&m, &hover_start(50.0), &p, &env).unwrap_or_else(|e| panic!("{:?}: {e}", m.iter().map(|i| i.command).collect::<Vec<_>>()));
        assert!(t.nodes.iter().any(|n| n.m.kind == MoveKind::Pirouette && n.item_seq == Some(2)));
    }
}

#[test]
fn core_request_1_aileron_roll_keeps_the_collective_margin() {
    // traj.md item 1: takeoff, WP, AILERON_ROLL(p1 = 0), WP. The default entry (29 m/s) is
    // reached in a dive within |u*_col| ≤ 0.9; at 40 m there is no room for the dive above
    // the 15 m aerobatic floor and its flown-loss margin (refused, naming the item), at 100 m
    // it compiles.
    let m = |alt: f64| vec![takeoff(0, alt), wp(1, 50.0, 0.0, alt), item(2, cmd::AILERON_ROLL, [0.0, 1.0, 1.0, 0.0]), wp(3, 900.0, 0.0, alt)];
    let e = compile(&m(40.0), &ground_start(), &params(), &Envelope::default()).unwrap_err();
    assert_eq!((e.item, e.rule), (Some(2), Rule::BelowFloor), "{e}");
    let t = compile(&m(100.0), &ground_start(), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(t.nodes.iter().all(|n| n.u_nom[2].abs() <= 0.9));
    // With a level entry speed (24 m/s) 50 m suffice.
    let mut lvl = m(50.0);
    lvl[2].params[0] = 24.0;
    let t = compile(&lvl, &ground_start(), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(t.nodes.iter().all(|n| n.u_nom[2].abs() <= 0.9));
}
