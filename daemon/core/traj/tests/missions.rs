//! End-to-end compilation of regular missions and their replay.

use super::common;
use akro_traj::*;
use common::*;
use nalgebra::Vector3;

fn basic_mission() -> Vec<MissionItem> {
    vec![
        takeoff(0, 10.0),
        wp(1, 60.0, 0.0, 10.0),
        wp(2, 60.0, 50.0, 10.0),
        wp(3, 0.0, 50.0, 12.0),
        item(4, cmd::NAV_LOITER_TIME, [3.0, 0.0, 0.0, 90.0]),
        land(5),
    ]
}

#[test]
fn takeoff_waypoints_loiter_land() {
    let p = params();
    let t = compile(&basic_mission(), &ground_start(), &p, &Envelope::default()).expect("compiles");
    assert!(t.ends_on_ground);
    assert_eq!(t.dt_node_s, 0.2);
    let seqs: Vec<u16> = t.item_end_node.iter().map(|x| x.0).collect();
    assert_eq!(seqs, vec![0, 1, 2, 3, 4, 5]);
    // Reached in order, at increasing nodes.
    assert!(t.item_end_node.windows(2).all(|w| w[0].1 <= w[1].1));
    // Waypoint 1 is passed as a fly-by: the path comes within a few metres of the corner.
    let near = |n: f64, e: f64| t.nodes.iter().map(|x| ((x.pos_ned_m[0] - n).powi(2) + (x.pos_ned_m[1] - e).powi(2)).sqrt()).fold(f64::MAX, f64::min);
    assert!(near(60.0, 0.0) < 12.0, "corner 1: {}", near(60.0, 0.0));
    // Waypoint 3 (a loiter follows) is a stop: reached exactly.
    let n3 = t.item_end_node[3].1;
    let p3 = t.nodes[n3].pos_ned_m;
    assert!((p3[0]).abs() < 0.5 && (p3[1] - 50.0).abs() < 0.5 && (p3[2] + 12.0).abs() < 0.05, "{p3:?}");
    // Envelope: speed ≤ cruise, bank ≤ limit.
    let env = Envelope::default();
    for n in &t.nodes {
        let v = (n.vel_ned_m_s[0].powi(2) + n.vel_ned_m_s[1].powi(2)).sqrt();
        assert!(v <= env.cruise_speed_m_s + 1e-6);
        assert!(n.pos_ned_m[2] <= 1e-6, "below ground");
        for w in n.omega_b_rad_s {
            assert!(w.abs() < env.max_rate_rad_s);
        }
        for u in n.u_nom {
            assert!(u.abs() <= 1.0);
        }
    }
    // Ends on the ground at the loiter point, heading 90°.
    let last = t.nodes.last().unwrap();
    assert!(last.pos_ned_m[2].abs() < 1e-6);
    let q = last.q_eb;
    let yaw = (2.0 * (q[0] * q[3] + q[1] * q[2])).atan2(1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
    assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-6, "{yaw}");
}

#[test]
fn generator_replays_and_reports_items() {
    let p = params();
    let t = compile(&basic_mission(), &ground_start(), &p, &Envelope::default()).unwrap();
    let mut g = TrajectoryGenerator::new(t.clone(), 0.02);
    assert_eq!(g.state(), GenState::InitGuidance);
    let mut reached = Vec::new();
    let mut pos = t.start_pos_ned_m;
    let mut vel = [0.0; 3];
    let mut ticks = 0;
    while !g.finished() && ticks < 100_000 {
        let r = g.step(pos, vel);
        pos = r.pos_ned_m;
        vel = r.vel_ned_m_s;
        reached.extend(g.reached_items());
        ticks += 1;
    }
    assert!(g.finished());
    assert_eq!(g.state(), GenState::MaintainAll);
    assert_eq!(reached, vec![0, 1, 2, 3, 4, 5]);
    // Following the reference exactly, the replay takes the nominal time (±1 node).
    let nominal = t.duration_s() / 0.02;
    assert!((ticks as f64 - nominal).abs() <= 11.0, "{ticks} vs {nominal}");
}

#[test]
fn hover_at_holds_with_trim() {
    let p = params();
    let mut g = TrajectoryGenerator::hover_at([1.0, 2.0, -5.0], 0.5, false, &p, 0.02);
    assert_eq!(g.state(), GenState::MaintainAll);
    let r = g.step([0.0; 3], [0.0; 3]);
    assert_eq!(r.pos_ned_m, [1.0, 2.0, -5.0]);
    assert!(r.finished && r.vel_ned_m_s == [0.0; 3]);
    assert!((r.u_nom[2] - 0.35).abs() < 0.02, "{}", r.u_nom[2]);
    let mut gi = TrajectoryGenerator::hover_at([0.0, 0.0, -20.0], 0.0, true, &p, 0.02);
    let ri = gi.step([0.0; 3], [0.0; 3]);
    assert!(ri.inverted && ri.u_nom[2] < -0.3);
    // Body z points up in inverted hover.
    let q = ri.q_eb;
    let zz = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
    assert!((zz + 1.0).abs() < 1e-9);
}

#[test]
fn rtl_returns_to_home_and_lands() {
    let p = params();
    let env = Envelope { home_ned_m: Some([10.0, -20.0, 0.0]), ..Envelope::default() };
    let start = StartState { pos_ned_m: [50.0, 50.0, -15.0], yaw_rad: 1.0, on_ground: false };
    let m = vec![wp(0, 80.0, 50.0, 15.0), item(1, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4])];
    let t = compile(&m, &start, &p, &env).unwrap();
    let last = t.nodes.last().unwrap().pos_ned_m;
    assert!((last[0] - 10.0).abs() < 0.5 && (last[1] + 20.0).abs() < 0.5 && last[2].abs() < 1e-6, "{last:?}");
    assert!(t.ends_on_ground);
    // Flown at the current altitude until the descent.
    let before_land: Vec<&Node> = t.nodes.iter().filter(|n| n.m.kind == MoveKind::Straight).collect();
    assert!(before_land.iter().all(|n| (n.pos_ned_m[2] + 15.0).abs() < 1e-6));
}

#[test]
fn show_mission_flies_every_maneuver_and_ends_in_hover_at_the_start() {
    let t = compile(&demo::show_mission(), &ground_start(), &params(), &Envelope::default()).unwrap();
    let kinds: std::collections::HashSet<MoveKind> = t.nodes.iter().map(|n| n.m.kind).collect();
    for k in [MoveKind::Takeoff, MoveKind::Curve, MoveKind::NoseCircle, MoveKind::Pirouette, MoveKind::Loop, MoveKind::AileronRoll, MoveKind::Hammerhead, MoveKind::ToInverted, MoveKind::PullOut] {
        assert!(kinds.contains(&k), "{k:?}");
    }
    assert!(t.nodes.iter().any(|n| n.inverted && n.m.kind == MoveKind::Hover));
    let last = t.nodes.last().unwrap();
    assert_eq!(last.m.kind, MoveKind::Hover);
    assert!(last.pos_ned_m[0].abs() < 0.5 && last.pos_ned_m[1].abs() < 0.5, "{:?}", last.pos_ned_m);
    assert!((last.pos_ned_m[2] + demo::SHOW_ALT_M).abs() < 0.05, "{:?}", last.pos_ned_m);
    // Issue 6: ≈ 4 minutes from takeoff to the final hover, on a compact strip north of the start.
    let (n, e) = t.nodes.iter().fold((f64::MIN, 0.0f64), |(n, e), x| (n.max(x.pos_ned_m[0]), e.max(x.pos_ned_m[1].abs())));
    let track: f64 = t.nodes.windows(2).map(|w| (Vector3::from(w[1].pos_ned_m) - Vector3::from(w[0].pos_ned_m)).norm()).sum();
    println!("show mission: {} nodes, {:.1} s, {track:.0} m of track, north ≤ {n:.0} m, |east| ≤ {e:.0} m", t.nodes.len(), t.duration_s());
    assert!(t.duration_s() > 220.0 && t.duration_s() < 260.0, "{}", t.duration_s());
    assert!(n < 950.0 && e < 40.0 && track < 2500.0);
    // Every maneuver at its compiler-planned entry speed (p1 = 0), but the roll: entered level at
    // 22 m/s (the default 29 m/s dive is not robust to weak airframes, tests/tests/show.rs).
    for it in demo::show_mission().iter().filter(|it| [cmd::LOOP, cmd::AILERON_ROLL, cmd::HAMMERHEAD, cmd::TO_INVERTED].contains(&it.command)) {
        assert_eq!(it.params[0], if it.command == cmd::AILERON_ROLL { 22.0 } else { 0.0 }, "{it:?}");
    }
    assert!(t.nodes.iter().any(|n| n.m.kind == MoveKind::SpeedGain));
    // The leg home after the loop is joined in flight and climbs at speed from the slow-down on;
    // what of the height does not fit before the start point is climbed at the stop there (the
    // compact show's last leg is short).
    let loop_end = t.item_end_node.iter().find(|(q, _)| *q == 10).unwrap().1;
    let home = t.item_end_node.iter().find(|(q, _)| *q == 12).unwrap().1;
    let between = &t.nodes[loop_end..home];
    let hover_s: f64 = between
        .windows(2)
        .filter(|w| matches!(w[0].m.kind, MoveKind::Hover | MoveKind::HoverRotate | MoveKind::Vertical))
        .map(|w| w[1].t_s - w[0].t_s)
        .sum();
    println!("show mission: {hover_s:.1} s of hover/vertical climb between the loop and the start point");
    assert!(hover_s < 30.0, "{hover_s}");
    assert!(between.iter().any(|n| n.m.kind == MoveKind::Curve) && between.iter().any(|n| n.vel_ned_m_s[2] < -1.9));
    // Deterministic: compiling twice gives identical nodes.
    assert_eq!(t, compile(&demo::show_mission(), &ground_start(), &params(), &Envelope::default()).unwrap());
}

#[test]
fn compile_from_starts_mid_mission_with_the_mission_seqs() {
    let p = params();
    let items = basic_mission();
    let t = compile_from(&items, 2, &hover_start(10.0), &p, &Envelope::default()).expect("compiles from item 2");
    let seqs: Vec<u16> = t.item_end_node.iter().map(|x| x.0).collect();
    assert_eq!(seqs, vec![2, 3, 4, 5], "items before the start are not flown, seqs are the mission's");
    assert!(t.nodes.iter().filter_map(|n| n.item_seq).all(|s| s >= 2));
    // Item 2 is reached at (60, 50, 10).
    let n2 = t.nodes[t.item_end_node[0].1].pos_ned_m;
    assert!(((n2[0] - 60.0).powi(2) + (n2[1] - 50.0).powi(2)).sqrt() < 12.0, "{n2:?}");
    let e = compile_from(&items, 6, &hover_start(10.0), &p, &Envelope::default()).unwrap_err();
    assert_eq!((e.item, e.rule), (Some(6), Rule::BadSequence));
    // A refusal names the mission's seq: an item 3 below the floor.
    let mut bad = items.clone();
    bad[3] = wp(3, 0.0, 50.0, 1.0);
    let e = compile_from(&bad, 1, &hover_start(10.0), &p, &Envelope::default()).unwrap_err();
    assert_eq!(e.item, Some(3), "{e}");
}
