//! Shows in line (issue 16): a sequence of maneuvers at waypoints compiled into one flight, no
//! hover stop between them. Issue 16's mission: loop → aileron roll (22 m/s) → hammerhead, each
//! at the waypoint before it, 350 m legs north, the last leg 350 m back south.

use super::common;
use akro_traj::*;
use common::*;
use nalgebra::Vector3;

fn mission(alt: f64) -> Vec<MissionItem> {
    vec![
        takeoff(0, alt),
        wp(1, 350.0, 0.0, alt),
        item(2, cmd::LOOP, [0.0, 1.0, 0.0, 0.0]),
        wp(3, 700.0, 0.0, alt),
        item(4, cmd::AILERON_ROLL, [22.0, 1.0, 1.0, 0.0]),
        wp(5, 1050.0, 0.0, alt),
        item(6, cmd::HAMMERHEAD, [0.0, 1.0, 0.0, 0.0]),
        wp(7, 700.0, 0.0, alt),
    ]
}

fn end_node(t: &CompiledTrajectory, seq: u16) -> usize {
    t.item_end_node.iter().find(|(q, _)| *q == seq).unwrap_or_else(|| panic!("item {seq} not reached")).1
}

fn speed(n: &Node) -> f64 {
    Vector3::from(n.vel_ned_m_s).norm()
}

fn horizontal_speed(n: &Node) -> f64 {
    n.vel_ned_m_s[0].hypot(n.vel_ned_m_s[1])
}

#[test]
fn loop_roll_hammerhead_are_joined_in_flight() {
    let env = Envelope::default();
    let alt = 110.0;
    let t = compile(&mission(alt), &ground_start(), &params(), &env).expect("compiles");
    let n = &t.nodes;
    let first = n.iter().position(|x| x.aerobatic).unwrap();
    let last = n.iter().rposition(|x| x.aerobatic).unwrap();
    // No stop from the first maneuver to the last: the slowest guided node is the top of the
    // hammerhead's vertical line only (aerobatic), and no hover rotation or vertical climb.
    let guided_min = n[first..=last].iter().filter(|x| !x.aerobatic).map(speed).fold(f64::INFINITY, f64::min);
    assert!(guided_min > 0.95 * env.cruise_speed_m_s, "a guided node at {guided_min:.2} m/s between the maneuvers");
    let kinds: Vec<MoveKind> = n[first..].iter().map(|x| x.m.kind).collect();
    assert!(!kinds.contains(&MoveKind::Vertical) && !kinds.contains(&MoveKind::HoverRotate), "{kinds:?}");
    // The waypoint before each maneuver is passed at speed, straight on, and reached where the
    // plan passes it; the one after the loop faster than the cruise speed (the loop's exit speed,
    // kept down to what the climb back to the waypoint's altitude needs: the roll's speed gain
    // goes on from there, the exit speed of one maneuver feeds the next).
    let loop_exit = n[end_node(&t, 2)];
    for (seq, north) in [(1, 350.0), (3, 700.0), (5, 1050.0)] {
        let at = n[end_node(&t, seq)];
        assert!((at.pos_ned_m[0] - north).abs() < 3.0 && at.pos_ned_m[1].abs() < 0.5, "waypoint {seq} reached at {:?}", at.pos_ned_m);
        assert!(horizontal_speed(&at) > 0.95 * env.cruise_speed_m_s && at.vel_ned_m_s[0] > 0.0, "waypoint {seq} passed at {:?}", at.vel_ned_m_s);
    }
    let wp3 = n[end_node(&t, 3)];
    let u3 = horizontal_speed(&wp3);
    assert!(u3 > env.cruise_speed_m_s + 2.0 && u3 <= horizontal_speed(&loop_exit), "{:?} after the loop's {:?}", wp3.vel_ned_m_s, loop_exit.vel_ned_m_s);
    assert!(loop_exit.pos_ned_m[2] > -alt + 5.0 && (wp3.pos_ned_m[2] + alt).abs() < 0.3, "loop exit {:?}, waypoint 3 {:?}", loop_exit.pos_ned_m, wp3.pos_ned_m);
    // Never past a waypoint before reaching it: each leg's along-track coordinate stays short of
    // its waypoint (to the 0.2 s node) until the node that reaches it.
    let mut from = 0;
    for (seq, target) in [(1, 350.0), (3, 700.0), (5, 1050.0), (7, 700.0)] {
        let k = end_node(&t, seq);
        let dir = if seq == 7 { -1.0 } else { 1.0 };
        let past = n[from..=k].iter().filter(|x| !x.aerobatic).map(|x| dir * (x.pos_ned_m[0] - target)).fold(f64::MIN, f64::max);
        assert!(past < 4.0, "{past:.1} m past waypoint {seq}");
        from = k;
    }
    // The mission ends at its last waypoint, at its altitude, climbed back on the way (the
    // hammerhead exits ≈ 34 m below its entry).
    let end = n.last().unwrap().pos_ned_m;
    assert!((end[0] - 700.0).hypot(end[1]) < 0.5 && (end[2] + alt).abs() < 0.3, "{end:?}");
    assert!(n.iter().all(|x| x.u_nom[2].abs() <= 0.9));
}

/// What a waypoint between two maneuvers does not win back of the first one's loss goes into
/// the second, whose floor check counts it; where that breaks the margin the leg stops at the
/// waypoint and climbs the rest in hover (the height does not allow the join), so the lowest
/// mission that compiles is no higher than before (the refusal the same).
#[test]
fn the_floor_check_counts_what_a_join_carries_into_the_next_maneuver() {
    let env = Envelope::default();
    let lowest_above = |t: &CompiledTrajectory, seq: u16| t.nodes.iter().filter(|x| x.item_seq == Some(seq)).map(|x| -x.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
    // 100 m: joined; the hammerhead entered below the waypoint's altitude, above its floor margin
    // (10 m + 40 % of its 48 m span: 29 m).
    let t = compile(&mission(100.0), &ground_start(), &params(), &env).expect("100 m compiles");
    let hh_entry = t.nodes[end_node(&t, 5)].pos_ned_m[2];
    assert!(-hh_entry < 100.0 - 1.0, "entered at {:.1} m", -hh_entry);
    let hh_low = lowest_above(&t, 6);
    assert!(hh_low >= env.aerobatic_floor_agl_m + 29.0, "{hh_low}");
    let (first, last) = (t.nodes.iter().position(|x| x.aerobatic).unwrap(), t.nodes.iter().rposition(|x| x.aerobatic).unwrap());
    assert!(t.nodes[first..=last].iter().filter(|x| !x.aerobatic).all(|x| speed(x) > 1.0), "stopped at 100 m");
    // 76 m: joined, the hammerhead would be below its margin: the stop before it, climbed back.
    let t = compile(&mission(76.0), &ground_start(), &params(), &env).expect("76 m compiles");
    let wp5 = t.nodes[end_node(&t, 5)];
    assert!(speed(&wp5) < 0.1 && (wp5.pos_ned_m[2] + 76.0).abs() < 0.3, "{:?} {:?}", wp5.pos_ned_m, wp5.vel_ned_m_s);
    assert!(lowest_above(&t, 6) >= env.aerobatic_floor_agl_m + 29.0);
    // 64 m: refused as before the joins (from hover at the waypoint), with the same advice.
    let e = compile(&mission(64.0), &ground_start(), &params(), &env).unwrap_err();
    assert_eq!((e.item, e.rule), (Some(6), Rule::BelowFloor), "{e}");
    assert!(e.detail.starts_with("raise the entry by ≥ 2 m"), "{}", e.detail);
}

/// With the reference tracked (AKRO_GUIDE 1) and the hammerhead pulled out level, issue 16's loop
/// → roll → hammerhead mission compiles at 50 m AGL (lowest 46 m; it was 60 m with the pull-out
/// along the nose), each maneuver above its floor margin; 45 m is refused at an item with the
/// height to add.
#[test]
fn with_the_reference_tracked_the_mission_compiles_at_50_m() {
    let env = Envelope { maneuvers_tracked: true, ..Envelope::default() };
    let t = compile(&mission(50.0), &ground_start(), &params(), &env).unwrap_or_else(|e| panic!("50 m: {e}"));
    let lowest = t.nodes.iter().filter(|x| x.aerobatic).map(|x| -x.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
    println!("tracked, 50 m: lowest aerobatic node {lowest:.1} m above ground");
    assert!(lowest > env.aerobatic_floor_agl_m, "{lowest}");
    let e = compile(&mission(45.0), &ground_start(), &params(), &env).unwrap_err();
    assert_eq!(e.rule, Rule::BelowFloor, "{e}");
    assert!(e.detail.starts_with("raise the entry by ≥ "), "{}", e.detail);
}

/// A maneuver whose waypoint comes after a plain leg is entered in line; one after a leg with
/// a hold time starts from hover, as before (the per-maneuver Monte Carlo flies that entry).
#[test]
fn a_hold_at_the_waypoint_keeps_the_entry_from_hover() {
    let env = Envelope::default();
    let m = |hold: f32| vec![takeoff(0, 80.0), wp(1, 50.0, 0.0, 80.0).with_params([hold, 0.0, 0.0, f32::NAN]), item(2, cmd::LOOP, [0.0; 4]), wp(3, 700.0, 0.0, 80.0)];
    let in_line = compile(&m(0.0), &ground_start(), &params(), &env).unwrap();
    let held = compile(&m(1.0), &ground_start(), &params(), &env).unwrap();
    let at_wp = |t: &CompiledTrajectory| speed(&t.nodes[end_node(t, 1)]);
    assert!(at_wp(&in_line) > 0.95 * env.cruise_speed_m_s, "{}", at_wp(&in_line));
    assert!(at_wp(&held) < 0.1, "{}", at_wp(&held));
}
