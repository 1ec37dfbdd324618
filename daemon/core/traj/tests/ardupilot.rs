//! ArduPilot mission semantics (issue 13 class 4) and waypoints as the MAVLink spec says
//! (class 7), measured on the compiled trajectory.

use super::common;
use akro_traj::*;
use common::*;

fn wp_p(seq: u16, n: f64, e: f64, alt: f64, params: [f32; 4]) -> MissionItem {
    MissionItem::new(seq, cmd::NAV_WAYPOINT).with_params(params).at([n, e, -alt])
}

/// Closest horizontal distance of the 50 Hz path to a point [m].
fn pass_distance(samples: &[(builder::Sample, nalgebra::Vector3<f64>)], n: f64, e: f64) -> f64 {
    samples.iter().map(|(s, _)| (s.pos.x - n).hypot(s.pos.y - e)).fold(f64::INFINITY, f64::min)
}

fn seqs(t: &CompiledTrajectory) -> Vec<u16> {
    t.item_end_node.iter().map(|x| x.0).collect()
}

/// Horizontal speed between two nodes (inclusive) [m/s]: the lowest.
fn min_speed(t: &CompiledTrajectory, from: usize, to: usize) -> f64 {
    t.nodes[from..=to].iter().map(|n| n.vel_ned_m_s[0].hypot(n.vel_ned_m_s[1])).fold(f64::INFINITY, f64::min)
}

fn end_of(t: &CompiledTrajectory, seq: u16) -> usize {
    t.item_end_node.iter().find(|(s, _)| *s == seq).unwrap().1
}

/// A plain QGC square (p3 = 0): the path passes through every corner.
#[test]
fn a_square_with_pass_radius_0_passes_through_each_corner() {
    let env = Envelope::default();
    let corners = [(80.0, 0.0), (80.0, 80.0), (0.0, 80.0)];
    let mut items = vec![takeoff(0, 15.0)];
    for (i, (n, e)) in corners.iter().enumerate() {
        items.push(wp(i as u16 + 1, *n, *e, 15.0));
    }
    items.push(wp(4, 0.0, 0.0, 15.0));
    let (t, samples) = compile_detailed(&items, &ground_start(), &params(), &env).expect("compiles");
    let d: Vec<f64> = corners.iter().map(|(n, e)| pass_distance(&samples, *n, *e)).collect();
    // The turn starts at the point: the path overshoots the first corner (north, then east)
    // on its outside by about the turn's diameter at the corner speed.
    let over = samples.iter().map(|(s, _)| s.pos.x).fold(f64::MIN, f64::max) - 80.0;
    println!("square, p3 = 0: distance of the path to the corners {d:.2?} m, overshoot beyond corner 1 {over:.1} m");
    assert!(d.iter().all(|x| *x < 1.0), "{d:?}");
    assert!(over > 0.0 && over < 5.5, "{over}");
    // Flown without stopping from the first corner to the last.
    let v = min_speed(&t, end_of(&t, 1), end_of(&t, 3));
    println!("square: lowest speed between the corners {v:.1} m/s");
    // Corners at ≈ 3 m/s: the turn through the point may swing out ≤ 5 m.
    assert!(v > 2.5, "{v}");
    // Bank within the corner limit (3/4 of the envelope's) on every node.
    let bank = t.nodes.iter().map(|n| { let q = &n.q_xe; (2.0 * (q[0] * q[1] + q[2] * q[3])).atan2(1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])).abs() }).fold(0.0, f64::max);
    assert!(bank <= 0.75 * env.max_bank_rad + 1e-3, "bank {bank}");
    // Reached at the corner (within a metre), in order.
    assert_eq!(seqs(&t), vec![0, 1, 2, 3, 4]);
    for (i, (n, e)) in corners.iter().enumerate() {
        let p = t.nodes[end_of(&t, i as u16 + 1)].pos_ned_m;
        // Nodes are 0.2 s apart: at 10 m/s the reached node lies within 2 m of the point.
        assert!((p[0] - n).hypot(p[1] - e) < 2.5, "corner {i}: {p:?}");
    }
}

/// p3 > 0: a fly-by curve tangent to both legs that passes the point at p3 (MAVLink: the
/// radius to pass by the waypoint), never farther.
#[test]
fn a_pass_radius_gives_a_fly_by_within_it() {
    let env = Envelope::default();
    for r in [3.0f32, 8.0, 10.0, 15.0] {
        let items = vec![takeoff(0, 15.0), wp_p(1, 80.0, 0.0, 15.0, [0.0, 0.0, r, f32::NAN]), wp(2, 80.0, 80.0, 15.0)];
        let (t, samples) = compile_detailed(&items, &ground_start(), &params(), &env).expect("compiles");
        let d = pass_distance(&samples, 80.0, 0.0);
        // Around the corner (within 20 m of it).
        let v = t.nodes.iter().filter(|n| (n.pos_ned_m[0] - 80.0).hypot(n.pos_ned_m[1]) < 20.0).map(|n| n.vel_ned_m_s[0].hypot(n.vel_ned_m_s[1])).fold(f64::INFINITY, f64::min);
        println!("fly-by p3 = {r} m: passes {d:.2} m from the point, lowest speed {v:.1} m/s");
        assert!(d <= r as f64 + 0.3 && d >= r as f64 - 1.0, "{d}");
        assert!(v > 2.0, "{v}");
    }
    // The conformance square (test_conf_protocol): a slow turn through b after a climb, then
    // p3 = 10 at c with a descent on the next leg.
    let items = vec![
        takeoff(0, 20.0),
        wp(1, 60.0, 0.0, 20.0),
        wp(2, 60.0, 60.0, 30.0),
        wp_p(3, 0.0, 60.0, 30.0, [0.0, 0.0, 10.0, f32::NAN]),
        wp_p(4, 0.0, 0.0, 25.0, [0.0, 10.0, 0.0, f32::NAN]),
        land(5),
    ];
    let (_, samples) = compile_detailed(&items, &ground_start(), &params(), &env).expect("compiles");
    let d = pass_distance(&samples, 0.0, 60.0);
    println!("square with climbs, p3 = 10 m at c: passes {d:.2} m from c");
    assert!((9.0..=10.3).contains(&d), "{d}");
}

/// p2: MISSION_ITEM_REACHED once within the acceptance radius (before the stop at the point).
#[test]
fn the_acceptance_radius_reports_the_waypoint_early() {
    let items = |p2: f32| vec![takeoff(0, 15.0), wp_p(1, 100.0, 0.0, 15.0, [2.0, p2, 0.0, f32::NAN])];
    let t0 = compile(&items(0.0), &ground_start(), &params(), &Envelope::default()).unwrap();
    let t10 = compile(&items(10.0), &ground_start(), &params(), &Envelope::default()).unwrap();
    let at = |t: &CompiledTrajectory| t.nodes[end_of(t, 1)].pos_ned_m;
    let (p0, p10) = (at(&t0), at(&t10));
    println!("reached at {:.1} m (p2 = 0, after the 2 s hold) / {:.1} m (p2 = 10) from the point", 100.0 - p0[0], 100.0 - p10[0]);
    assert!((p0[0] - 100.0).abs() < 0.3);
    assert!((100.0 - p10[0]) > 7.0 && (100.0 - p10[0]) <= 10.0, "{p10:?}");
    assert_eq!(t0.nodes.len(), t10.nodes.len(), "the flight is the same");
}

/// A survey-like mission with altitude changes between the legs: flown without stopping, the
/// climbs and descents on the legs at the envelope's rates.
#[test]
fn a_survey_with_altitude_changes_is_flown_without_stopping() {
    let env = Envelope::default();
    let items = vec![
        takeoff(0, 20.0),
        wp(1, 100.0, 0.0, 20.0),
        wp(2, 100.0, 40.0, 30.0),
        wp(3, 0.0, 40.0, 25.0),
        wp(4, 0.0, 80.0, 35.0),
        wp(5, 100.0, 80.0, 20.0),
        land(6),
    ];
    let t = compile(&items, &ground_start(), &params(), &env).expect("compiles");
    // From waypoint 1 to the deceleration before the landing at waypoint 5.
    let stop = (end_of(&t, 4)..t.nodes.len()).find(|&k| t.nodes[k].m.kind == MoveKind::Decelerate).unwrap();
    let v = min_speed(&t, end_of(&t, 1), stop);
    println!("survey with altitude changes: lowest horizontal speed from wp 1 to wp 5: {v:.1} m/s");
    assert!(v > 2.0, "stops: {v}");
    let kinds: Vec<MoveKind> = t.nodes[end_of(&t, 1)..end_of(&t, 4)].iter().map(|n| n.m.kind).collect();
    assert!(!kinds.contains(&MoveKind::Vertical) && !kinds.contains(&MoveKind::HoverRotate), "{kinds:?}");
    for (seq, alt) in [(2, 30.0), (3, 25.0), (4, 35.0), (5, 20.0)] {
        let z = t.nodes[end_of(&t, seq)].pos_ned_m[2];
        assert!((z + alt).abs() < 0.5, "wp {seq}: {z} vs {alt}");
    }
    let w = t.nodes.iter().map(|n| n.vel_ned_m_s[2]).fold((0.0f64, 0.0f64), |(lo, hi), w| (lo.min(w), hi.max(w)));
    assert!(-w.0 <= env.max_climb_m_s + 1e-6 && w.1 <= env.max_descent_m_s.max(env.touchdown_m_s) + 1e-6, "{w:?}");
    assert!(t.nodes.iter().all(|n| n.u_nom[2].abs() <= 0.9));
}

/// DO_CHANGE_SPEED: the commanded speed is reached on a leg long enough.
#[test]
fn a_changed_speed_is_reached_on_a_long_leg() {
    let env = Envelope::default();
    for v in [5.0f32, 15.0] {
        let items = vec![takeoff(0, 20.0), item(1, cmd::DO_CHANGE_SPEED, [1.0, v, -1.0, 0.0]), wp(2, 300.0, 0.0, 20.0)];
        let t = compile(&items, &ground_start(), &params(), &env).unwrap();
        let top = t.nodes.iter().map(|n| n.vel_ned_m_s[0].hypot(n.vel_ned_m_s[1])).fold(0.0, f64::max);
        println!("DO_CHANGE_SPEED {v} m/s: top speed on a 300 m leg {top:.2} m/s");
        assert!((top - v as f64).abs() < 0.05, "{top}");
    }
}

/// DO_JUMP: the loop is flown 1 + repeats times; the reached items are the real seqs in order.
#[test]
fn do_jump_repeats_the_loop_with_the_real_seqs() {
    let items = vec![
        takeoff(0, 15.0),
        wp(1, 60.0, 0.0, 15.0),
        wp(2, 60.0, 60.0, 15.0),
        wp(3, 0.0, 60.0, 15.0),
        item(4, cmd::DO_JUMP, [1.0, 2.0, 0.0, 0.0]),
        land(5),
    ];
    let t = compile(&items, &ground_start(), &params(), &Envelope::default()).expect("compiles");
    assert_eq!(seqs(&t), vec![0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 5]);
    assert!(t.item_end_node.windows(2).all(|w| w[0].1 <= w[1].1));
    // MISSION_CURRENT along the nodes follows the same order.
    let mut cur: Vec<u16> = t.nodes.iter().filter_map(|n| n.item_seq).collect();
    cur.dedup();
    assert_eq!(cur, vec![0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 5]);
    // The reported order on replay.
    let mut g = TrajectoryGenerator::new(t.clone(), 0.02);
    let mut reached = Vec::new();
    let (mut pos, mut vel) = (t.start_pos_ned_m, [0.0; 3]);
    while !g.finished() {
        let r = g.step(pos, vel);
        pos = r.pos_ned_m;
        vel = r.vel_ned_m_s;
        reached.extend(g.reached_items());
    }
    assert_eq!(reached, vec![0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 5]);
    // Started inside the loop (compile_from): the jump's counter starts afresh.
    let t = compile_from(&items, 3, &hover_start(15.0), &params(), &Envelope::default()).unwrap();
    assert_eq!(seqs(&t), vec![3, 1, 2, 3, 1, 2, 3, 5]);
    // A forever jump is refused naming it.
    let mut forever = items.clone();
    forever[4].params[1] = -1.0;
    let e = compile(&forever, &ground_start(), &params(), &Envelope::default()).unwrap_err();
    assert_eq!((e.item, e.rule), (Some(4), Rule::InvalidParam(2)), "{e}");
}

/// Position 0 (NaN here) and altitude 0 = where the previous item leaves the helicopter.
#[test]
fn missing_position_and_altitude_mean_here() {
    let p = params();
    let env = Envelope::default();
    // Altitude "current" on a waypoint: the leg stays at 15 m.
    let items = vec![takeoff(0, 15.0), wp(1, 50.0, 0.0, 15.0), MissionItem::new(2, cmd::NAV_WAYPOINT).with_params([0.0; 4]).at([50.0, 50.0, f64::NAN])];
    let t = compile(&items, &ground_start(), &p, &env).unwrap();
    let z = t.nodes[end_of(&t, 2)].pos_ned_m;
    assert!((z[2] + 15.0).abs() < 0.05 && (z[1] - 50.0).abs() < 0.5, "{z:?}");
    // lat/lon/alt 0 on a waypoint with a hold: hover there; on LAND: land here.
    let items = vec![takeoff(0, 15.0), wp(1, 50.0, 0.0, 15.0), MissionItem::new(2, cmd::NAV_WAYPOINT).with_params([3.0, 0.0, 0.0, 0.0]), land(3)];
    let t = compile(&items, &ground_start(), &p, &env).unwrap();
    assert_eq!(seqs(&t), vec![0, 1, 2, 3]);
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!((last[0] - 50.0).abs() < 0.5 && last[1].abs() < 0.5, "{last:?}");
    // LOITER_TIME and LOITER_TURNS at "here" with altitude "current".
    let items = vec![
        takeoff(0, 15.0),
        wp(1, 50.0, 0.0, 15.0),
        item(2, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, 0.0]),
        item(3, cmd::NAV_LOITER_TURNS, [1.0, 0.0, 5.0, 0.0]),
    ];
    let t = compile(&items, &ground_start(), &p, &env).unwrap();
    let far = t.nodes.iter().map(|n| (n.pos_ned_m[0] - 50.0).hypot(n.pos_ned_m[1])).skip(end_of(&t, 1)).fold(0.0, f64::max);
    assert!((far - 5.0).abs() < 0.3, "circle of radius 5 m about the point: {far}");
}

#[test]
fn loiter_unlimited_delays_home_and_land_start() {
    let p = params();
    let env = Envelope::default();
    let items = vec![
        takeoff(0, 15.0),
        wp(1, 50.0, 0.0, 15.0),
        item(2, cmd::NAV_DELAY, [4.0, 0.0, 0.0, 0.0]),
        item(3, cmd::CONDITION_DELAY, [2.0, 0.0, 0.0, 0.0]),
        item(4, cmd::DO_SET_HOME, [1.0, 0.0, 0.0, 0.0]),
        wp(5, 50.0, 60.0, 15.0),
        item(6, cmd::DO_LAND_START, [0.0; 4]),
        item(7, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4]),
    ];
    let t = compile(&items, &ground_start(), &p, &env).expect("compiles");
    assert_eq!(seqs(&t), vec![0, 1, 2, 3, 4, 5, 6, 7]);
    // The delays hover (4 s + 2 s at the point).
    let dt = t.nodes[end_of(&t, 3)].t_s - t.nodes[end_of(&t, 1)].t_s;
    assert!((dt - 6.0).abs() < 0.3, "{dt}");
    // RTL returns to the home set at waypoint 1.
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!((last[0] - 50.0).abs() < 0.5 && last[1].abs() < 0.5 && t.ends_on_ground, "{last:?}");
    // LOITER_UNLIM: flown to, hovered at, never reached; what follows is not flown.
    let items = vec![takeoff(0, 15.0), wp(1, 50.0, 0.0, 15.0), MissionItem::new(2, cmd::NAV_LOITER_UNLIM).at([50.0, 40.0, -20.0]), land(3)];
    let t = compile(&items, &ground_start(), &p, &env).unwrap();
    assert_eq!(seqs(&t), vec![0, 1]);
    let last = t.nodes.last().unwrap();
    assert!((last.pos_ned_m[1] - 40.0).abs() < 0.5 && (last.pos_ned_m[2] + 20.0).abs() < 0.05 && !t.ends_on_ground);
    assert!(t.nodes.iter().rev().skip(6).find_map(|n| n.item_seq) == Some(2));
    // NAV_DELAY until a time of day is refused.
    let e = compile(&[takeoff(0, 10.0), item(1, cmd::NAV_DELAY, [-1.0, 12.0, 0.0, 0.0])], &ground_start(), &p, &env).unwrap_err();
    assert_eq!((e.item, e.rule), (Some(1), Rule::InvalidParam(1)), "{e}");
}

/// CONDITION_DISTANCE (ArduPilot Copter): the condition and the DO items after it are reached
/// where the next leg first comes within param1 m of its waypoint; the path is unchanged.
#[test]
fn condition_distance_holds_the_do_items_until_near_the_next_waypoint() {
    let p = params();
    let env = Envelope::default();
    let items = vec![
        takeoff(0, 15.0),
        wp(1, 40.0, 0.0, 15.0),
        item(2, cmd::CONDITION_DISTANCE, [10.0, 0.0, 0.0, 0.0]),
        item(3, cmd::DO_SET_HOME, [1.0, 0.0, 0.0, 0.0]),
        wp(4, 40.0, 60.0, 15.0),
        item(5, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4]),
    ];
    let t = compile(&items, &ground_start(), &p, &env).expect("compiles");
    assert_eq!(seqs(&t), vec![0, 1, 2, 3, 4, 5]);
    let d_at = |seq| {
        let n = t.nodes[end_of(&t, seq)].pos_ned_m;
        (n[0] - 40.0).hypot(n[1] - 60.0)
    };
    println!("CONDITION_DISTANCE 10 m: condition reached {:.1} m, DO_SET_HOME {:.1} m from waypoint 4", d_at(2), d_at(3));
    // Within 10 m, and not long before: one node (0.2 s) at ≤ 10 m/s is ≤ 2 m.
    for seq in [2, 3] {
        assert!((8.0..=10.0 + 1e-6).contains(&d_at(seq)), "item {seq}: {}", d_at(seq));
    }
    assert!(end_of(&t, 3) <= end_of(&t, 4) && end_of(&t, 1) < end_of(&t, 2));
    // DO_SET_HOME p1 = 1 acts where the previous item leaves the helicopter (waypoint 1,
    // as without the condition: the compiler's home is the item's, not the reach point).
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!((last[0] - 40.0).abs() < 0.5 && last[1].abs() < 0.5 && t.ends_on_ground, "{last:?}");
    // Followed by a NAV item other than a waypoint: the DO items act where the previous ends.
    let items = vec![takeoff(0, 15.0), wp(1, 40.0, 0.0, 15.0), item(2, cmd::CONDITION_DISTANCE, [5.0, 0.0, 0.0, 0.0]), item(3, cmd::DO_LAND_START, [0.0; 4]), land(4)];
    let t = compile(&items, &ground_start(), &p, &env).expect("compiles");
    assert_eq!(seqs(&t), vec![0, 1, 2, 3, 4]);
    // Bad distances are refused naming the item.
    for bad in [-1.0, f32::NAN] {
        let items = vec![takeoff(0, 15.0), item(1, cmd::CONDITION_DISTANCE, [bad, 0.0, 0.0, 0.0]), wp(2, 40.0, 0.0, 15.0)];
        let e = compile(&items, &ground_start(), &p, &env).unwrap_err();
        assert_eq!((e.item, e.rule), (Some(1), Rule::InvalidParam(1)), "{e}");
    }
}

/// NAV_SPLINE_WAYPOINT: a smooth path through the points: each passed within a metre, the
/// bank (curvature) continuous and within the corner limit.
#[test]
fn spline_waypoints_are_a_smooth_path_through_the_points() {
    let env = Envelope::default();
    let pts = [(60.0, 0.0, 20.0), (90.0, 40.0, 25.0), (60.0, 80.0, 20.0), (0.0, 80.0, 20.0)];
    let mut items = vec![takeoff(0, 20.0)];
    for (i, (n, e, a)) in pts.iter().enumerate() {
        items.push(MissionItem::new(i as u16 + 1, cmd::NAV_SPLINE_WAYPOINT).with_params([0.0; 4]).at([*n, *e, -*a]));
    }
    let (t, samples) = compile_detailed(&items, &ground_start(), &params(), &env).expect("compiles");
    let d: Vec<f64> = pts.iter().map(|(n, e, _)| pass_distance(&samples, *n, *e)).collect();
    println!("spline: distance to the points {d:.2?} m");
    assert!(d.iter().all(|x| *x < 1.0), "{d:?}");
    let v = min_speed(&t, end_of(&t, 1), end_of(&t, 3));
    assert!(v > 2.0, "{v}");
    // Bank of X: within the corner limit, and changing at most at the bank rate (no jumps).
    let bank: Vec<f64> = samples.iter().map(|(s, _)| s.q_xe.euler_angles().0).collect();
    let peak = bank.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let step = bank.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max);
    println!("spline: peak bank {:.1}°, largest bank step {:.3}° per 20 ms", peak.to_degrees(), step.to_degrees());
    assert!(peak <= 0.75 * env.max_bank_rad + 1e-3, "{peak}");
    assert!(step <= env.bank_rate_rad_s * 0.02 * 1.05 + 1e-6, "{step}");
}

fn yaw_of(q: &[f64; 4]) -> f64 {
    (2.0 * (q[0] * q[3] + q[1] * q[2])).atan2(1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]))
}

fn wrap(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// DO_SET_ROI_LOCATION: the nose on the point along the following legs (flown sideways and
/// backwards), within the envelope; DO_SET_ROI_NONE: back to the nose along the track.
#[test]
fn roi_points_the_nose_at_the_point_along_the_legs() {
    let env = Envelope::default();
    // A location item: sent in a global frame (QGC, MAVProxy), converted to NED by the daemon.
    let roi = MissionItem { frame: frame::GLOBAL_RELATIVE_ALT_INT, ..MissionItem::new(1, cmd::DO_SET_ROI_LOCATION).at([40.0, 40.0, NAN]) };
    let items = vec![
        takeoff(0, 15.0),
        roi,
        wp(2, 80.0, 0.0, 15.0),
        wp(3, 80.0, 80.0, 15.0),
        wp(4, 0.0, 80.0, 15.0),
        item(5, cmd::DO_SET_ROI_NONE, [0.0; 4]),
        wp(6, 0.0, 0.0, 15.0),
    ];
    let t = compile(&items, &ground_start(), &params(), &env).expect("compiles");
    // From 3 s after the ROI took effect (the turn onto it) to waypoint 4.
    let t0 = t.nodes[end_of(&t, 1)].t_s + 3.0;
    let span: Vec<&Node> = t.nodes[..=end_of(&t, 4)].iter().filter(|n| n.t_s >= t0).collect();
    let err = span.iter().map(|n| wrap(yaw_of(&n.q_eb) - (40.0 - n.pos_ned_m[1]).atan2(40.0 - n.pos_ned_m[0])).abs()).fold(0.0, f64::max);
    let side = span.iter().map(|n| n.alpha_bx[1].sin().abs() * n.vel_ned_m_s[0].hypot(n.vel_ned_m_s[1])).fold(0.0, f64::max);
    println!("ROI: heading error to the point max {:.2}° over {} nodes, sideways speed up to {side:.1} m/s", err.to_degrees(), span.len());
    // The largest errors are at the corners, where the hover yaw acceleration limit bites.
    assert!(span.len() > 100 && err < 3f64.to_radians(), "{err}");
    assert!(side > 5.0 && side <= env.max_side_speed_m_s + 1e-3, "{side}");
    // After DO_SET_ROI_NONE the nose comes back along the track.
    let last = t.nodes[end_of(&t, 6) - 30..end_of(&t, 6) - 20].iter().map(|n| wrap(yaw_of(&n.q_eb) - n.vel_ned_m_s[1].atan2(n.vel_ned_m_s[0])).abs()).fold(0.0, f64::max);
    assert!(last < 1f64.to_radians(), "{last}");
    // Rates within the gyro limit (the final check would have refused).
    assert!(t.nodes.iter().all(|n| n.omega_b_rad_s.iter().all(|w| w.abs() <= env.max_rate_rad_s)));
    // An ROI mode other than location / none is refused naming the item.
    let e = compile(&[takeoff(0, 10.0), item(1, cmd::DO_SET_ROI, [2.0, 0.0, 0.0, 0.0])], &ground_start(), &params(), &env).unwrap_err();
    assert_eq!((e.item, e.rule), (Some(1), Rule::InvalidParam(1)), "{e}");
}

/// ArduPilot's autotest DO_CHANGE_SPEED mission (tests/e2e/conformance/data, local NED about
/// its home): speed changes between long legs with a 118° corner and altitude changes compile
/// within the rate limit.
#[test]
fn ardupilot_do_change_speed_mission_compiles_within_the_rate_limit() {
    let env = Envelope::default();
    let sp = |seq, v: f32| item(seq, cmd::DO_CHANGE_SPEED, [1.0, v, 0.0, 0.0]);
    let wp = |seq, n, e, alt| wp_p(seq, n, e, alt, [0.0; 4]);
    let items = vec![
        wp(0, 0.0, 0.0, 0.0),
        takeoff(1, 20.0),
        item(2, cmd::DO_CHANGE_SPEED, [0.0, 4.0, 0.0, 0.0]),
        wp(3, 67.3, -15.0, 20.0),
        sp(4, 15.0),
        wp(5, 343.2, 242.5, 14.0),
        sp(6, 10.0),
        wp(7, -3.8, 363.8, 18.0),
        sp(8, 16.0),
        wp(9, -94.8, 46.3, 20.0),
        item(10, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4]),
    ];
    let mut worst = 0.0f64;
    for k in 0..8 {
        let start = StartState { pos_ned_m: [0.3 * (k as f64 - 4.0), 0.2, 0.0], yaw_rad: k as f64 * 0.8, on_ground: true };
        let t = match compile_mission(&items, 0, &start, &params(), &env) {
            Ok(t) => t,
            Err(e) => panic!("start {start:?}: {e}"),
        };
        let wmax = t.nodes.iter().flat_map(|n| n.omega_b_rad_s.iter()).fold(0.0f64, |a, w| a.max(w.abs()));
        worst = worst.max(wmax);
    }
    println!("DO_CHANGE_SPEED mission: largest nominal body rate {worst:.2} rad/s (limit {:.2})", env.max_rate_rad_s);
    assert!(worst <= env.max_rate_rad_s, "{worst}");
}
