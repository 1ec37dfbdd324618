//! FLIP (31006) and FUNNEL (31007): the planned reference is consistent (attitude through
//! 360°, back to hover near the start, peak rates within the envelope, f_akro faded in and
//! out), and bad items are refused with their rule and text.

use super::common;
use akro_traj::builder::Sample;
use akro_traj::*;
use common::*;
use nalgebra::{UnitQuaternion, Vector3};

type Samples = Vec<(Sample, Vector3<f64>)>;

fn fly(items: Vec<MissionItem>, alt: f64) -> (CompiledTrajectory, Samples) {
    compile_detailed(&items, &hover_start(alt), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn of_kind(s: &Samples, k: MoveKind) -> Samples {
    s.iter().filter(|x| x.0.m.kind == k).copied().collect()
}

fn refuse(items: Vec<MissionItem>, alt: f64) -> CompileError {
    compile(&items, &hover_start(alt), &params(), &Envelope::default()).expect_err("must be refused")
}

/// Angle of the body attitude from `q0` about the body y axis, unwrapped over the samples [rad].
fn pitch_turned(s: &Samples, q0: &UnitQuaternion<f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(s.len());
    let mut prev = 0.0;
    let mut acc = 0.0;
    for x in s {
        let d = q0.inverse() * x.0.q_eb;
        let a = d.scaled_axis();
        // Signed rotation about y (the other components stay ≈ 0 in a flip).
        let ang = if a.norm() > 1e-12 { a.norm() * a.y.signum() } else { 0.0 };
        let mut step = ang - prev;
        step -= std::f64::consts::TAU * (step / std::f64::consts::TAU).round();
        acc += step;
        prev = ang;
        out.push(acc);
    }
    out
}

#[test]
fn flip_turns_360_degrees_and_ends_in_hover_near_its_start() {
    for dir in [1.0f32, -1.0] {
        let (_, s) = fly(vec![item(0, cmd::FLIP, [dir, 0.0, 0.0, 0.0])], 60.0);
        let m = of_kind(&s, MoveKind::Flip);
        assert!(!m.is_empty());
        let i0 = s.iter().position(|x| x.0.m.kind == MoveKind::Flip).unwrap();
        let i_item = s.iter().position(|x| x.0.item == Some(0)).unwrap();
        let start = s[i_item - 1].0;
        assert!(start.vel.norm() < 1e-9, "the item starts in hover");
        // The run-up against the drift is slow and guided.
        let run_up = s[i0 - 1].0.vel.norm();
        assert!(run_up < 2.6 && s[i_item..i0].iter().all(|x| x.0.vel.norm() <= run_up + 1e-6));
        // The attitude completes 360° about the pitch axis, nose up first for the back flip.
        let turned = pitch_turned(&m, &s[i0 - 1].0.q_eb);
        let total = *turned.last().unwrap();
        assert!((total - dir as f64 * std::f64::consts::TAU).abs() < 0.01, "turned {total}");
        assert!(turned[turned.len() / 8] * dir as f64 > 0.0);
        assert!(m.iter().all(|x| x.1.x.abs() < 1e-9 && x.1.z.abs() < 1e-9), "about the pitch axis only");
        let wmax = m.iter().map(|x| x.1.abs().max()).fold(0.0, f64::max);
        assert!(wmax <= Envelope::default().max_rate_rad_s + 1e-9, "rate {wmax}");
        // Upright thrust carries the weight, inverted it pushes (negative collective).
        let f: Vec<f64> = m.iter().map(|x| x.0.f_thrust.unwrap()).collect();
        let (f_min, f_max) = f.iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v)));
        assert!(f_min < -9.0 && f_max < 30.0 && f_min > -26.0, "thrust {f_min}..{f_max}");
        // Fades: f_akro 1 in the flip, 0 after the recovery, which ends in hover.
        assert!(m.iter().all(|x| x.0.f_akro == 1.0));
        let rec_end = s[i0 + m.len()..].iter().position(|x| x.0.m.kind != MoveKind::Recovery).unwrap() + i0 + m.len();
        let end = s[rec_end - 1].0;
        assert_eq!(end.f_akro, 0.0);
        assert!(end.vel.norm() < 1e-6 && end.acc.norm() < 1e-6, "hover at the end");
        let d = end.pos - start.pos;
        let dh = (d.x * d.x + d.y * d.y).sqrt();
        let reach = s[i_item..rec_end].iter().map(|x| (x.0.pos - start.pos).xy().norm()).fold(0.0, f64::max);
        let low = m.iter().map(|x| x.0.pos.z).fold(f64::MIN, f64::max) - start.pos.z;
        let high = start.pos.z - m.iter().map(|x| x.0.pos.z).fold(f64::MAX, f64::min);
        let v_end = m.last().unwrap().0.vel;
        println!(
            "flip dir {dir}: {:.2} s, peak rate {wmax:.2} rad/s, thrust {f_min:.1}..{f_max:.1} m/s², end of flip {:.2} m/s; run-up {run_up:.2} m/s, farthest {reach:.2} m from the start; hover end {dh:.2} m / {:+.2} m up from the start; lowest {low:.2} m below, highest {high:.2} m above",
            m.len() as f64 * DT_SAMPLE_S,
            v_end.norm(),
            -d.z
        );
        assert!(dh < 0.5 && reach < 6.0 && d.z.abs() < 1.0 && low < 1.5, "dh {dh}, reach {reach}, dz {}, low {low}", d.z);
    }
}

#[test]
fn funnel_flies_its_turns_at_the_bank_and_ends_in_hover() {
    for (p, bank_deg, r_m) in [([0.0f32, 0.0, 0.0, 0.0], 45.0, 10.0), ([7.4, 53.0, 2.0, -1.0], 53.0, 7.4)] {
        let (_, s) = fly(vec![item(0, cmd::FUNNEL, p)], 60.0);
        let m = of_kind(&s, MoveKind::Funnel);
        assert!(!m.is_empty());
        let turns = if p[2] == 0.0 { 1.0 } else { p[2] as f64 };
        let u = (r_m * 9.80665 * (bank_deg as f64).to_radians().tan()).sqrt();
        let i0 = s.iter().position(|x| x.0.m.kind == MoveKind::Funnel).unwrap();
        let first = s[i0 - 1].0;
        let center = first.pos + (first.q_eb.transform_vector(&Vector3::x()).component_mul(&Vector3::new(1.0, 1.0, 0.0))).normalize() * r_m;
        let mut worst_r: f64 = 0.0;
        let mut worst_nose: f64 = 0.0;
        let mut worst_bank: f64 = 0.0;
        for x in &m {
            let rel = x.0.pos - center;
            worst_r = worst_r.max(((rel.x * rel.x + rel.y * rel.y).sqrt() - r_m).abs());
            // The nose on the centre, pitched down towards it by the bank (tail up).
            let nose = x.0.q_eb.transform_vector(&Vector3::x());
            let to_c = -Vector3::new(rel.x, rel.y, 0.0).normalize();
            let nose_h = Vector3::new(nose.x, nose.y, 0.0).normalize();
            worst_nose = worst_nose.max(nose_h.dot(&to_c).clamp(-1.0, 1.0).acos());
            // The bank of the X frame (the body adds the sideways tilt of the drag, ≈ 3°).
            let zb = x.0.q_xe.transform_vector(&Vector3::z());
            worst_bank = worst_bank.max((zb.z.acos().to_degrees() - bank_deg as f64).abs());
            assert!(nose.z > 0.3, "tail up: nose down {}", nose.z);
            assert!((x.0.vel.norm() - u).abs() < 0.05, "speed {} vs {u}", x.0.vel.norm());
            assert_eq!(x.0.f_akro, 1.0);
        }
        // Whole turns at constant bank, f_akro faded in before and out after.
        let arc = m.len() as f64 * DT_SAMPLE_S * u / r_m;
        assert!((arc - turns * std::f64::consts::TAU).abs() < 0.05, "{arc} rad");
        assert!(of_kind(&s, MoveKind::FadeIn).iter().any(|x| x.0.f_akro > 0.3 && x.0.f_akro < 0.7));
        assert!(of_kind(&s, MoveKind::Recovery).iter().any(|x| x.0.f_akro > 0.3 && x.0.f_akro < 0.7));
        let wmax = s.iter().map(|x| x.1.abs().max()).fold(0.0, f64::max);
        assert!(wmax <= Envelope::default().max_rate_rad_s + 1e-9, "rate {wmax}");
        let end = s.last().unwrap().0;
        assert!(end.vel.norm() < 1e-6 && end.f_akro == 0.0, "hover at the end");
        println!(
            "funnel r {r_m} m bank {bank_deg}°: {u:.2} m/s, {:.1} s at full bank, radius error {worst_r:.3} m, nose off the centre {:.2}°, bank error {worst_bank:.2}°, peak rate {wmax:.2} rad/s",
            m.len() as f64 * DT_SAMPLE_S,
            worst_nose.to_degrees()
        );
        assert!(worst_r < 0.01 && worst_nose < 0.02 && worst_bank < 1.0);
    }
}

#[test]
fn funnel_about_a_given_centre_flies_there_first() {
    let mut it = item(0, cmd::FUNNEL, [8.0, 40.0, 1.0, 1.0]);
    it.pos_ned_m = [40.0, 0.0, -60.0];
    let (t, s) = fly(vec![it], 60.0);
    let m = of_kind(&s, MoveKind::Funnel);
    for x in &m {
        let rel = x.0.pos - Vector3::new(40.0, 0.0, -60.0);
        let r = (rel.x * rel.x + rel.y * rel.y).sqrt();
        // The leg to the entry point ends within a few cm of it.
        assert!((r - 8.0).abs() < 0.05, "radius {r}");
    }
    // The transit to the entry point 32 m north (the leg at cruise speed) comes first.
    assert!(t.nodes.iter().any(|n| n.m.kind == MoveKind::Accelerate && n.vel_ned_m_s[0] > 1.0));
}

#[test]
fn flip_and_funnel_after_a_leg_start_from_hover() {
    let m = vec![wp(0, 60.0, 0.0, 60.0), item(1, cmd::FLIP, [0.0; 4]), item(2, cmd::FUNNEL, [0.0; 4]), wp(3, 0.0, 0.0, 60.0)];
    let (_, s) = fly(m, 60.0);
    for seq in [1, 2] {
        let i = s.iter().position(|x| x.0.item == Some(seq)).unwrap();
        assert!(s[i - 1].0.vel.norm() < 1e-6, "item {seq} from hover");
    }
    assert!(s.iter().any(|x| x.0.m.kind == MoveKind::Flip) && s.iter().any(|x| x.0.m.kind == MoveKind::Funnel));
}

/// Lowest hover altitude [m] from which `command` compiles (1 m steps), with `env`.
fn lowest_entry_m(command: u16, env: &Envelope) -> f64 {
    (10..200).map(f64::from).find(|&h| compile(&[item(0, command, [0.0; 4])], &hover_start(h), &params(), env).is_ok()).expect("compiles from 200 m")
}

#[test]
fn flip_and_funnel_keep_the_margins_measured_for_them() {
    // 15 m floor + 1.5 × the worst loss beyond plan of `akro-maneuver-table` (50 plants): open
    // loop flip 12.7 m, funnel 11.3 m (more than 10 m + 40 % of their ≈ 1 m and 0 m spans);
    // tracked flip 6.2 m, funnel 3.0 m.
    let tracked = Envelope { maneuvers_tracked: true, ..Envelope::default() };
    for (command, open_want, tracked_want) in [(cmd::FLIP, 35.0, 25.0), (cmd::FUNNEL, 32.0, 20.0)] {
        let (open_m, tracked_m) = (lowest_entry_m(command, &Envelope::default()), lowest_entry_m(command, &tracked));
        println!("MAV_CMD {command} from hover: lowest entry {open_m:.0} m open loop, {tracked_m:.0} m tracked");
        assert_eq!((open_m, tracked_m), (open_want, tracked_want), "MAV_CMD {command}");
    }
}

#[test]
fn flip_and_funnel_refusals() {
    // Too low: the text tells how much higher.
    for command in [cmd::FLIP, cmd::FUNNEL] {
        let e = refuse(vec![item(0, command, [0.0; 4])], 20.0);
        assert_eq!(e.rule, Rule::BelowFloor, "{e}");
        assert!(e.detail.starts_with("raise the entry by ≥ "), "{e}");
        println!("{e}");
    }
    // Bad parameters.
    let e = refuse(vec![item(0, cmd::FLIP, [2.0, 0.0, 0.0, 0.0])], 60.0);
    assert_eq!(e.rule, Rule::InvalidParam(1), "{e}");
    assert!(e.detail.contains("direction 2 not ±1"), "{e}");
    let e = refuse(vec![item(0, cmd::FUNNEL, [1.0, 0.0, 0.0, 0.0])], 60.0);
    assert_eq!(e.rule, Rule::InvalidParam(1), "{e}");
    assert!(e.detail.contains("radius 1 m not in [3, 50]"), "{e}");
    let e = refuse(vec![item(0, cmd::FUNNEL, [0.0, 1e-6, 0.0, 0.0])], 60.0);
    assert_eq!(e.rule, Rule::InvalidParam(2), "{e}");
    assert!(e.detail.contains("< 15° (a nose-in NAV_LOITER_TURNS)"), "{e}");
    let e = refuse(vec![item(0, cmd::FUNNEL, [0.0, 0.0, -1.0, 0.0])], 60.0);
    assert_eq!(e.rule, Rule::InvalidParam(3), "{e}");
    let e = refuse(vec![item(0, cmd::FUNNEL, [0.0, 0.0, 0.0, 3.0])], 60.0);
    assert_eq!(e.rule, Rule::InvalidParam(4), "{e}");
    println!("{e}");
    // Bank beyond the funnel's limit, and banks the speed or yaw-rate limits do not allow.
    let e = refuse(vec![item(0, cmd::FUNNEL, [5.0, 65.0, 0.0, 0.0])], 60.0);
    assert_eq!(e.rule, Rule::BankLimit, "{e}");
    assert_eq!(e.detail, "funnel bank 65° > 60°");
    println!("{e}");
    let e = refuse(vec![item(0, cmd::FUNNEL, [10.0, 55.0, 0.0, 0.0])], 60.0);
    assert_eq!(e.rule, Rule::SpeedOverEnvelope, "{e}");
    assert!(e.detail.starts_with("funnel 55° at 10 m needs 11.8 m/s sideways > 10 m/s: radius ≤ "), "{e}");
    println!("{e}");
    let e = refuse(vec![item(0, cmd::FUNNEL, [3.0, 55.0, 0.0, 0.0])], 60.0);
    assert_eq!(e.rule, Rule::RateLimit, "{e}");
    println!("{e}");
    // From inverted flight: TO_REGULAR first.
    let e = refuse(vec![item(0, cmd::TO_INVERTED, [0.0; 4]), item(1, cmd::FLIP, [0.0; 4])], 150.0);
    assert_eq!((e.item, e.rule), (Some(1), Rule::Compatibility), "{e}");
    // Under a region of interest (the nose on it) neither can be flown.
    for command in [cmd::FLIP, cmd::FUNNEL] {
        let mut roi = item(0, cmd::DO_SET_ROI_LOCATION, [0.0; 4]);
        roi.frame = frame::GLOBAL_RELATIVE_ALT_INT;
        roi.pos_ned_m = [100.0, 100.0, -60.0];
        let e = refuse(vec![roi, item(1, command, [0.0; 4])], 60.0);
        assert_eq!(e.rule, Rule::Compatibility, "{e}");
        assert!(e.detail.contains("DO_SET_ROI_NONE first"), "{e}");
    }
    // On the ground: a takeoff first.
    let e = compile(&[item(0, cmd::FUNNEL, [0.0; 4])], &ground_start(), &params(), &Envelope::default()).unwrap_err();
    assert_eq!(e.rule, Rule::NotAirborne, "{e}");
}
