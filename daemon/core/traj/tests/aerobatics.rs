//! Aerobatic maneuvers: entry speeds, attitude sequence, rate margin, geometry, fading and a
//! steady exit.

use super::common;
use akro_traj::builder::Sample;
use akro_traj::*;
use common::*;
use nalgebra::Vector3;

fn fly(items: Vec<MissionItem>) -> (CompiledTrajectory, Vec<(Sample, Vector3<f64>)>) {
    fly_from(items, 90.0)
}

fn fly_from(items: Vec<MissionItem>, alt: f64) -> (CompiledTrajectory, Vec<(Sample, Vector3<f64>)>) {
    compile_detailed(&items, &hover_start(alt), &params(), &Envelope::default()).expect("compiles")
}

fn of_kind(s: &[(Sample, Vector3<f64>)], k: MoveKind) -> Vec<(Sample, Vector3<f64>)> {
    s.iter().filter(|x| x.0.m.kind == k).copied().collect()
}

/// z of the body 3-axis in NED (−1: belly up).
fn belly_down(s: &Sample) -> f64 {
    s.q_eb.transform_vector(&Vector3::z()).z
}

fn nose_up(s: &Sample) -> f64 {
    -s.q_eb.transform_vector(&Vector3::x()).z
}

/// Entry speed, peak |rate| and the steady state after the recovery.
fn common_checks(s: &[(Sample, Vector3<f64>)], kind: MoveKind, entry: f64) -> Vec<(Sample, Vector3<f64>)> {
    let m = of_kind(s, kind);
    assert!(!m.is_empty());
    let first = m[0].0;
    let v0 = first.vel.norm();
    assert!((v0 - entry).abs() < 0.5, "{kind:?} entry {v0}");
    let wmax = m.iter().map(|x| x.1.abs().max()).fold(0.0, f64::max);
    assert!(wmax <= Envelope::default().max_rate_rad_s + 1e-9, "{kind:?} rate {wmax}");
    assert!(m.iter().all(|x| x.0.f_akro == 1.0));
    // f_akro fades in before (eq. 7.9) and out after.
    let i0 = s.iter().position(|x| x.0.m.kind == kind).unwrap();
    let fade = Envelope::default().fade_s;
    let before = &s[i0 - (fade / DT_SAMPLE_S) as usize / 2];
    assert!(before.0.f_akro > 0.3 && before.0.f_akro < 0.7, "fade-in {}", before.0.f_akro);
    let i1 = i0 + m.len();
    let rec_end = s[i1..].iter().position(|x| x.0.m.kind != MoveKind::Recovery).unwrap() + i1;
    let after = s[rec_end - 1];
    assert_eq!(after.0.f_akro, 0.0);
    // Steady flight condition after the recovery: no rates, level velocity, no acceleration.
    assert!(after.1.norm() < 0.02, "{kind:?} exit rates {:?}", after.1);
    assert!(after.0.vel.z.abs() < 1e-6 && after.0.acc.norm() < 1e-6);
    println!(
        "{kind:?}: entry {v0:.1} m/s, peak rate {wmax:.2} rad/s, {:.1} s, exit {:.1} m/s, altitude change {:+.1} m",
        m.len() as f64 * DT_SAMPLE_S,
        after.0.vel.norm(),
        first.pos.z - after.0.pos.z
    );
    m
}

#[test]
fn loop_is_about_25_m() {
    let (_, s) = fly(vec![item(0, cmd::LOOP, [0.0, 1.0, 0.0, 0.0])]);
    let m = common_checks(&s, MoveKind::Loop, 18.0);
    let zmin = m.iter().map(|x| x.0.pos.z).fold(f64::MAX, f64::min);
    let zmax = m.iter().map(|x| x.0.pos.z).fold(f64::MIN, f64::max);
    println!("loop height {:.1} m", zmax - zmin);
    assert!((zmax - zmin - 25.0).abs() < 5.0);
    // Nose straight up, then belly up at the top, then back to upright.
    assert!(m.iter().any(|x| nose_up(&x.0) > 0.99));
    assert!(m.iter().any(|x| belly_down(&x.0) < -0.99));
    assert!(belly_down(&m.last().unwrap().0) > 0.95);
}

#[test]
fn aileron_rolls_left_and_right() {
    for dir in [1.0f32, -1.0] {
        // Thesis entry speed ≈29 m/s: beyond the 26.7 m/s level-flight limit, so the speed
        // gain is a dive (≈10°) and the roll needs ≈60 m of height above the aerobatic floor
        // plus the flown-loss margin (10 m + 40 % of its ≈50 m span).
        let (t, s) = fly_from(vec![item(0, cmd::AILERON_ROLL, [0.0, dir, 1.0, 0.0])], 100.0);
        let m = common_checks(&s, MoveKind::AileronRoll, 29.0);
        let gain = of_kind(&s, MoveKind::SpeedGain);
        let dive = gain.iter().map(|x| x.0.vel.z / x.0.vel.norm().max(1e-9)).fold(0.0, f64::max).asin();
        assert!(dive > 5f64.to_radians() && dive < 15f64.to_radians(), "dive {dive}");
        assert!(t.nodes.iter().all(|n| n.u_nom[2].abs() <= 0.9), "collective margin");
        assert!(m.iter().any(|x| belly_down(&x.0) < -0.95), "passes inverted");
        let p_peak = m.iter().map(|x| x.1.x * dir as f64).fold(f64::MIN, f64::max);
        assert!(p_peak > 1.7, "{p_peak}");
        // A full roll about the nose: heading unchanged at the end.
        let (_, _, y0) = m[0].0.q_eb.euler_angles();
        let (_, _, y1) = m.last().unwrap().0.q_eb.euler_angles();
        assert!((y1 - y0).abs() < 0.05, "{y0} {y1}");
    }
}

#[test]
fn hammerhead_left_and_right_reverses_the_track() {
    for dir in [1.0f32, -1.0] {
        let (_, s) = fly(vec![item(0, cmd::HAMMERHEAD, [0.0, dir, 0.0, 0.0])]);
        let m = common_checks(&s, MoveKind::Hammerhead, 19.0);
        // Pitch reaches ≥ 85° before the yaw (thesis 6.4), then the nose points down.
        assert!(m.iter().any(|x| nose_up(&x.0) > 85f64.to_radians().sin()));
        assert!(m.iter().any(|x| nose_up(&x.0) < -0.95));
        let r_peak = m.iter().map(|x| x.1.z * dir as f64).fold(f64::MIN, f64::max);
        assert!(r_peak > 1.5 && r_peak < 2.12, "{r_peak}");
        let v_in = m[0].0.vel;
        let v_out = m.last().unwrap().0.vel;
        assert!(v_in.x > 15.0 && v_out.x < -10.0, "{v_in:?} → {v_out:?}");
        // Pulled out level: the path leaves horizontal (it used to follow the nose, 15–20° and
        // 7 m/s down, and the fade-out levelled it 11 m lower), and the whole maneuver stays
        // within 23 m below its entry (was 33 m).
        assert!(v_out.z.abs() < 1.5, "exit sink {:.2} m/s", v_out.z);
        let (z_in, z_low) = (m[0].0.pos.z, m.iter().map(|x| x.0.pos.z).fold(f64::MIN, f64::max));
        println!("hammerhead {dir}: exit {:.1} m/s, sink {:.2} m/s, lowest {:.1} m below the entry", v_out.norm(), v_out.z, z_low - z_in);
        assert!(z_low - z_in < 23.0, "{:.1} m below the entry", z_low - z_in);
    }
}

#[test]
fn half_loop_into_inverted_flight_and_pull_out() {
    let (t, s) = fly(vec![
        item(0, cmd::TO_INVERTED, [0.0; 4]),
        item(1, cmd::NAV_LOITER_TIME, [3.0, 0.0, 0.0, f32::NAN]),
        item(2, cmd::TO_REGULAR, [0.0; 4]),
        item(3, cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, f32::NAN]),
    ]);
    let half = common_checks(&s, MoveKind::ToInverted, 20.0);
    assert!(belly_down(&half.last().unwrap().0) < -0.95);
    // Inverted hover: belly up, negative collective.
    let inv_hover: Vec<&Node> = t.nodes.iter().filter(|n| n.inverted && n.m.kind == MoveKind::Hover).collect();
    assert!(!inv_hover.is_empty() && inv_hover.iter().all(|n| n.u_nom[2] < -0.3 && n.alpha_bx[2] == std::f64::consts::PI));
    let out = of_kind(&s, MoveKind::PullOut);
    assert!(belly_down(&out[0].0) < -0.99 && belly_down(&out.last().unwrap().0) > 0.95);
    assert!(!t.nodes.last().unwrap().inverted);
    // From inverted flight at 5 m/s the pull-out is a half loop downwards into fast flight.
    let (_, s) = fly(vec![item(0, cmd::TO_INVERTED, [0.0; 4]), item(1, cmd::NAV_LOITER_TIME, [1.0, 0.0, 0.0, f32::NAN]), item(2, cmd::TO_REGULAR, [5.0, 0.0, 0.0, 0.0])]);
    let out = of_kind(&s, MoveKind::PullOut);
    let v_exit = out.last().unwrap().0.vel.norm();
    println!("pull-out from inverted flight at 5 m/s exits at {v_exit:.1} m/s");
    assert!(v_exit > 12.0 && v_exit < 25.0);
}

/// After a hammerhead (exits ≈ 22 m below its entry, flying back along its entry line) a
/// waypoint back along that line at the entry altitude is joined in flight: slow to cruise, a
/// curve onto the track to the waypoint, climb back at speed at the envelope's climb rate; no
/// stop and no climb in hover. A waypoint the same distance straight
/// behind the exit (the hammerhead left away from it): turned around in flight at the cruise
/// speed, no stop either (it used to stop, rotate in hover and fly back).
#[test]
fn hammerhead_exit_climbs_back_at_speed_on_the_way_to_the_next_waypoint() {
    let env = Envelope::default();
    let alt = 90.0;
    // Hover start heading north: the hammerhead flies north and exits south at (≈ 250, 0).
    let mission = |n: f64, e: f64| vec![item(0, cmd::HAMMERHEAD, [0.0; 4]), wp(1, n, e, alt), item(2, cmd::NAV_LOITER_TIME, [1.0, 0.0, 0.0, f32::NAN])];
    let end_of = |t: &CompiledTrajectory, seq: u16| t.item_end_node.iter().find(|(q, _)| *q == seq).unwrap().1;
    // What follows the hammerhead up to the waypoint: kinds, (lowest speed before the final
    // deceleration [m/s]), the waypoint's node.
    let joined = |t: &CompiledTrajectory| {
        let (hh_end, wp) = (end_of(t, 0), end_of(t, 1));
        let after: Vec<Node> = t.nodes[hh_end + 1..=wp].to_vec();
        let mut kinds: Vec<MoveKind> = after.iter().map(|n| n.m.kind).collect();
        kinds.dedup();
        let last_fast = after.iter().rposition(|n| n.m.kind != MoveKind::Decelerate && n.m.kind != MoveKind::Hover).unwrap();
        let v_min = after[..=last_fast].iter().map(|n| Vector3::from(n.vel_ned_m_s).norm()).fold(f64::INFINITY, f64::min);
        (kinds, v_min, after, t.nodes[wp])
    };
    let (t, _) = fly_from(mission(-300.0, 30.0), alt);
    let hh_end = end_of(&t, 0);
    let low = -t.nodes[hh_end].pos_ned_m[2];
    assert!(low < alt - 15.0, "hammerhead exit {low} m");
    let (kinds, v_min, after, wp_end) = joined(&t);
    assert!(!kinds.contains(&MoveKind::Vertical) && !kinds.contains(&MoveKind::HoverRotate), "{kinds:?}");
    assert!(kinds.contains(&MoveKind::Curve), "{kinds:?}");
    // Never hovering between the maneuver and the waypoint's stop.
    assert!(v_min > 0.95 * env.cruise_speed_m_s, "{v_min}");
    // The climb: at the envelope's rate, in forward flight at the cruise speed (the leg stops at
    // its waypoint, so it slows down first: no turn or climb at the exit speed).
    let w_up = after.iter().map(|n| -n.vel_ned_m_s[2]).fold(0.0, f64::max);
    assert!(w_up > 0.95 * env.max_climb_m_s && w_up <= env.max_climb_m_s + 1e-9, "{w_up}");
    let climbing: Vec<&Node> = after.iter().filter(|n| -n.vel_ned_m_s[2] > 1.0).collect();
    assert!(!climbing.is_empty() && climbing.iter().all(|n| (n.vel_ned_m_s[0].hypot(n.vel_ned_m_s[1]) - env.cruise_speed_m_s).abs() < 0.05));
    assert!(t.nodes.iter().all(|n| n.u_nom[2].abs() <= 0.9));
    assert!((wp_end.pos_ned_m[0] + 300.0).abs() < 0.5 && (wp_end.pos_ned_m[1] - 30.0).abs() < 0.5 && (wp_end.pos_ned_m[2] + alt).abs() < 0.3, "{:?}", wp_end.pos_ned_m);
    // The same distance and climb, the waypoint behind the exit.
    let exit = t.nodes[hh_end].pos_ned_m;
    let dist = (exit[0] + 300.0).hypot(exit[1] - 30.0);
    let (t2, _) = fly_from(mission(exit[0] + dist, exit[1]), alt);
    let (kinds2, v_min2, _, wp2) = joined(&t2);
    assert!(!kinds2.contains(&MoveKind::Vertical) && !kinds2.contains(&MoveKind::HoverRotate) && kinds2.contains(&MoveKind::Curve), "{kinds2:?}");
    assert!(v_min2 > 0.95 * env.cruise_speed_m_s, "{v_min2}");
    assert!((wp2.pos_ned_m[0] - exit[0] - dist).abs() < 0.5 && (wp2.pos_ned_m[2] + alt).abs() < 0.3, "{:?}", wp2.pos_ned_m);
    assert!(t2.nodes.iter().all(|n| n.u_nom[2].abs() <= 0.9));
    let t_join = wp_end.t_s - t.nodes[hh_end].t_s;
    let t_back = wp2.t_s - t2.nodes[end_of(&t2, 0)].t_s;
    println!("hammerhead exit at {low:.1} m → waypoint {dist:.0} m away at {alt} m: joined in flight {t_join:.1} s, turned around in flight {t_back:.1} s");
}

/// A waypoint too close to climb back before it (the last one: the trajectory stops there, 160
/// m ahead of the hammerhead's exit at 22 m/s, ≈ 155 m of slow-down; 150 m is too short to stop): the climb starts with the
/// slow-down and ends in hover at the stop, in the one segment (no hover rotation, no separate
/// vertical climb); the waypoint is reached at its altitude.
#[test]
fn a_climb_that_does_not_fit_is_finished_in_hover() {
    let alt = 90.0;
    // Where the hammerhead (from hover, heading north) exits, flying south.
    let (far, _) = fly_from(vec![item(0, cmd::HAMMERHEAD, [0.0; 4]), wp(1, -600.0, 0.0, alt)], alt);
    let exit_n = far.nodes[far.item_end_node.iter().find(|(q, _)| *q == 0).unwrap().1].pos_ned_m[0];
    let wp_n = exit_n - 160.0;
    let (t, _) = fly_from(vec![item(0, cmd::HAMMERHEAD, [0.0; 4]), wp(1, wp_n, 0.0, alt)], alt);
    let end_of = |seq: u16| t.item_end_node.iter().find(|(q, _)| *q == seq).unwrap().1;
    let after: Vec<&Node> = t.nodes[end_of(0) + 1..=end_of(1)].iter().collect();
    let mut kinds: Vec<MoveKind> = after.iter().map(|n| n.m.kind).collect();
    kinds.dedup();
    assert!(!kinds.contains(&MoveKind::Vertical) && !kinds.contains(&MoveKind::HoverRotate) && !kinds.contains(&MoveKind::Curve), "{kinds:?}");
    let speed = |n: &Node| n.vel_ned_m_s[0].hypot(n.vel_ned_m_s[1]);
    let moving: Vec<&&Node> = after.iter().filter(|n| speed(n) > 1.0).collect();
    let (z0, z1) = (after[0].pos_ned_m[2], moving.last().unwrap().pos_ned_m[2]);
    let in_hover = alt + z1;
    println!("climb at speed {:.1} m, in hover {in_hover:.1} m", z0 - z1);
    assert!(z0 - z1 > 5.0 && in_hover > 1.0, "{} {in_hover}", z0 - z1);
    // Never hovering before the stop: the speed falls once, to zero at the waypoint.
    let first_slow = after.iter().position(|n| speed(n) < 1.0).unwrap();
    assert!(after[first_slow..].iter().all(|n| speed(n) < 1.0), "stopped and went on");
    assert!(after.iter().all(|n| -n.vel_ned_m_s[2] <= Envelope::default().max_climb_m_s + 1e-9));
    let end = t.nodes.last().unwrap().pos_ned_m;
    assert!((end[0] - wp_n).hypot(end[1]) < 0.5 && (end[2] + alt).abs() < 0.3, "{end:?}");
}
