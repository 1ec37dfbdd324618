//! Invalid missions are refused with their specific rule, item and MAV_MISSION_RESULT code.

use super::common;
use akro_traj::*;
use common::*;

fn refuse(items: Vec<MissionItem>, start: StartState) -> CompileError {
    compile(&items, &start, &params(), &Envelope::default()).expect_err("must be refused")
}

fn check(e: &CompileError, item: Option<u16>, rule: Rule, code: u8) {
    assert_eq!(e.item, item, "{e}");
    assert_eq!(e.rule, rule, "{e}");
    assert_eq!(e.mav_mission_result(), code, "{e}");
    println!("{e}  → MAV_MISSION_RESULT {code}");
}

const UNSUPPORTED: u8 = 3;
const UNSUPPORTED_FRAME: u8 = 2;
const INVALID_SEQUENCE: u8 = 13;
const DENIED: u8 = 14;
fn land_at(seq: u16, n: f64, e: f64) -> MissionItem {
    let mut it = item(seq, cmd::NAV_LAND, [0.0; 4]);
    it.pos_ned_m = [n, e, 0.0];
    it
}

/// MAV_MISSION_INVALID_PARAM1 = 6 … INVALID_PARAM7 = 12.
const fn invalid_param(i: u8) -> u8 {
    5 + i
}

#[test]
fn unknown_command() {
    let e = refuse(vec![takeoff(0, 10.0), item(1, 183, [1.0, 1500.0, 0.0, 0.0])], ground_start());
    check(&e, Some(1), Rule::UnknownCommand, UNSUPPORTED);
    assert_eq!(e.to_string(), "item 1: unknown command: MAV_CMD 183 is not supported");
}

#[test]
fn nan_parameters() {
    let mut w = wp(1, 20.0, 0.0, 10.0);
    w.params[0] = f32::NAN;
    check(&refuse(vec![takeoff(0, 10.0), w], ground_start()), Some(1), Rule::InvalidParam(1), invalid_param(1));
    check(&refuse(vec![takeoff(0, 10.0), wp(1, f64::NAN, 0.0, 10.0)], ground_start()), Some(1), Rule::InvalidParam(5), invalid_param(5));
    check(&refuse(vec![takeoff(0, 10.0), wp(1, 5.0, f64::INFINITY, 10.0)], ground_start()), Some(1), Rule::InvalidParam(6), invalid_param(6));
    check(&refuse(vec![takeoff(0, f64::NAN)], ground_start()), Some(0), Rule::InvalidParam(7), invalid_param(7));
    let s = item(1, cmd::DO_CHANGE_SPEED, [0.0, f32::NAN, 0.0, 0.0]);
    check(&refuse(vec![takeoff(0, 10.0), s], ground_start()), Some(1), Rule::InvalidParam(2), invalid_param(2));
}

#[test]
fn waypoint_below_the_floor() {
    let e = refuse(vec![takeoff(0, 10.0), wp(1, 30.0, 0.0, 1.0)], ground_start());
    check(&e, Some(1), Rule::BelowFloor, DENIED);
    assert!(e.detail.contains("floor 3.0 m"), "{e}");
    // A takeoff below the floor is not refused: it climbs to the floor (see missions.rs).
    let t = compile(&[takeoff(0, 2.0)], &ground_start(), &params(), &Envelope::default()).expect("raised to the floor");
    let top = t.nodes.iter().map(|n| -n.pos_ned_m[2]).fold(f64::MIN, f64::max);
    assert!((top - 3.0).abs() < 0.05, "{top}");
}

#[test]
fn landing_here_below_the_floor_is_not_refused() {
    // Hovering at 2.9 m (a takeoff to the 3 m floor settles a little low): land here works,
    // a move to another landing point at that height is refused.
    let here = land_at(0, 0.0, 0.0);
    compile(&[here], &hover_start(2.9), &params(), &Envelope::default()).expect("land here");
    let e = refuse(vec![land_at(0, 20.0, 0.0)], hover_start(2.9));
    check(&e, Some(0), Rule::BelowFloor, DENIED);
}

#[test]
fn frames_matter_only_where_the_position_is_used() {
    // RTL, and LAND/LOITER without coordinates, in MAV_FRAME_MISSION (what MAVSDK and QGC send).
    for (c, p) in [(cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4]), (cmd::NAV_LAND, [0.0; 4]), (cmd::NAV_LOITER_TIME, [2.0, 0.0, 0.0, f32::NAN])] {
        let mut it = item(2, c, p);
        it.frame = frame::MISSION;
        it.pos_ned_m = [0.0; 3];
        let m = vec![takeoff(0, 10.0), wp(1, 30.0, 0.0, 10.0), it];
        let t = compile(&m, &ground_start(), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("MAV_CMD {c}: {e}"));
        let end = t.nodes[t.item_end_node.last().unwrap().1].pos_ned_m;
        let want_x = if c == cmd::NAV_RETURN_TO_LAUNCH { 0.0 } else { 30.0 };
        assert!((end[0] - want_x).abs() < 1.0, "MAV_CMD {c} ends at {end:?}");
    }
    // ... any frame for a command that ignores the position (here: frame 4, LOCAL_ENU).
    let mut rtl = item(2, cmd::NAV_RETURN_TO_LAUNCH, [0.0; 4]);
    rtl.frame = 4;
    compile(&[takeoff(0, 10.0), wp(1, 30.0, 0.0, 10.0), rtl], &ground_start(), &params(), &Envelope::default()).expect("RTL ignores its frame");
    // A waypoint needs a position frame; LAND with coordinates in a position-less frame is refused.
    let mut w = wp(1, 30.0, 0.0, 10.0);
    w.frame = frame::MISSION;
    let e = refuse(vec![takeoff(0, 10.0), w], ground_start());
    check(&e, Some(1), Rule::UnsupportedFrame, UNSUPPORTED_FRAME);
    let mut land = item(1, cmd::NAV_LAND, [0.0; 4]);
    land.frame = frame::MISSION;
    land.pos_ned_m = [5.0, 0.0, 0.0];
    let e = refuse(vec![takeoff(0, 10.0), land], ground_start());
    check(&e, Some(1), Rule::UnsupportedFrame, UNSUPPORTED_FRAME);
    assert!(e.detail.contains("must be 0"), "{e}");
}

#[test]
fn speed_over_the_envelope() {
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::DO_CHANGE_SPEED, [0.0, 40.0, 0.0, 0.0])], ground_start());
    check(&e, Some(1), Rule::SpeedOverEnvelope, DENIED);
    assert!(e.detail.contains("35"));
    let e = refuse(vec![item(0, cmd::AILERON_ROLL, [40.0, 1.0, 1.0, 0.0])], hover_start(80.0));
    check(&e, Some(0), Rule::SpeedOverEnvelope, DENIED);
}

#[test]
fn zero_length_leg() {
    let e = refuse(vec![takeoff(0, 10.0), wp(1, 30.0, 0.0, 10.0), wp(2, 30.0, 0.2, 10.0)], ground_start());
    check(&e, Some(2), Rule::ZeroLengthLeg, DENIED);
}

#[test]
fn inverted_item_without_transition() {
    // TO_REGULAR while flying regular.
    check(&refuse(vec![item(0, cmd::TO_REGULAR, [0.0; 4])], hover_start(60.0)), Some(0), Rule::Compatibility, INVALID_SEQUENCE);
    // A loop from inverted flight, a landing while inverted.
    let m = vec![item(0, cmd::TO_INVERTED, [0.0; 4]), item(1, cmd::LOOP, [0.0; 4])];
    check(&refuse(m, hover_start(60.0)), Some(1), Rule::Compatibility, INVALID_SEQUENCE);
    let m = vec![item(0, cmd::TO_INVERTED, [0.0; 4]), land(1)];
    check(&refuse(m, hover_start(60.0)), Some(1), Rule::Compatibility, INVALID_SEQUENCE);
    let m = vec![item(0, cmd::TO_INVERTED, [0.0; 4]), item(1, cmd::TO_INVERTED, [0.0; 4])];
    check(&refuse(m, hover_start(60.0)), Some(1), Rule::Compatibility, INVALID_SEQUENCE);
}

#[test]
fn aerobatics_from_hover_without_room_to_gain_speed() {
    let e = refuse(vec![item(0, cmd::LOOP, [0.0; 4]).at([30.0, 0.0, -60.0])], hover_start(60.0));
    check(&e, Some(0), Rule::NoRoomForSpeedGain, DENIED);
    assert!(e.detail.contains("run-up"), "{e}");
    let e = refuse(vec![item(0, cmd::HAMMERHEAD, [0.0; 4]).at([0.0, 0.0, -60.0])], hover_start(60.0));
    check(&e, Some(0), Rule::NoRoomForSpeedGain, DENIED);
}

#[test]
fn aerobatics_below_the_aerobatic_floor() {
    // The hammerhead exits well below its entry altitude.
    let e = refuse(vec![item(0, cmd::HAMMERHEAD, [0.0; 4])], hover_start(25.0));
    check(&e, Some(0), Rule::BelowFloor, DENIED);
}

#[test]
fn aerobatics_keep_a_margin_for_the_flown_loss_above_the_floor() {
    // A hammerhead from hover at 55 m plans its lowest point above the 15 m floor, but not the
    // margin of 10 m + 40 % of its span for what a flown maneuver loses beyond the plan.
    let e = refuse(vec![item(0, cmd::HAMMERHEAD, [0.0; 4])], hover_start(55.0));
    check(&e, Some(0), Rule::BelowFloor, DENIED);
    assert!(e.detail.contains("margin"), "{e}");
    let agl: f64 = e.detail.split(" m above").next().unwrap().rsplit(' ').next().unwrap().parse().unwrap();
    assert!(agl > 15.0, "{e}");
    // From 85 m it compiles, and the planned lowest point keeps floor + margin.
    let t = compile(&[item(0, cmd::HAMMERHEAD, [0.0; 4])], &hover_start(85.0), &params(), &Envelope::default()).unwrap();
    let zs = t.nodes.iter().map(|n| -n.pos_ned_m[2]);
    let (lo, hi) = zs.fold((f64::MAX, f64::MIN), |(l, h), z| (l.min(z), h.max(z)));
    println!("hammerhead from 85 m: lowest {lo:.1} m, span {:.1} m", hi - lo);
    assert!(lo >= 15.0 + 10.0 + 0.4 * (hi - lo) - 1.0, "lowest {lo} span {}", hi - lo);
}

/// Lowest hover altitude [m] from which `command` compiles (1 m steps), with `env`.
fn lowest_entry_m(command: u16, env: &Envelope) -> f64 {
    (20..200).map(f64::from).find(|&h| compile(&[item(0, command, [0.0; 4])], &hover_start(h), &params(), env).is_ok()).expect("compiles from 200 m")
}

#[test]
fn tracked_maneuvers_keep_the_margin_measured_for_them() {
    // AKRO_GUIDE 1 (the reference tracked through the maneuver): the margin is 1.5 × the worst
    // loss beyond plan measured in that mode: smaller than the open loop's 10 m + 40 % of the
    // span for the loop (45 → 37 m entry) and the hammerhead (66 → 46 m); larger for the
    // aileron roll (its worst tracked loss, 51 % of the span, is a plant whose collective
    // saturates before the roll: 92 → 99 m for the default 29 m/s dive entry).
    let tracked = Envelope { maneuvers_tracked: true, ..Envelope::default() };
    for (command, name) in [(cmd::LOOP, "loop"), (cmd::AILERON_ROLL, "aileron roll"), (cmd::HAMMERHEAD, "hammerhead")] {
        let (open_m, tracked_m) = (lowest_entry_m(command, &Envelope::default()), lowest_entry_m(command, &tracked));
        println!("{name} from hover: lowest entry {open_m:.0} m open loop, {tracked_m:.0} m tracked");
        if command == cmd::AILERON_ROLL {
            assert!(tracked_m > open_m, "{name}: {tracked_m} vs {open_m}");
        } else {
            assert!(tracked_m + 5.0 < open_m, "{name}: {tracked_m} vs {open_m}");
        }
        // Just below, the refusal names the tracked margin.
        let e = compile(&[item(0, command, [0.0; 4])], &hover_start(tracked_m - 1.0), &params(), &tracked).unwrap_err();
        check(&e, Some(0), Rule::BelowFloor, DENIED);
        let margin: f64 = e.detail.split(" + ").nth(1).and_then(|m| m.split(' ').next()).and_then(|m| m.parse().ok()).unwrap_or_else(|| panic!("{e}"));
        let expected = match command {
            cmd::LOOP => 1.5 * 9.1,
            cmd::HAMMERHEAD => 1.5 * 5.7,
            _ => margin,
        };
        assert!((margin - expected).abs() <= 0.5, "{name}: {e}");
    }
    // The hammerhead from hover at 60 m: refused open loop, compiles tracked.
    refuse(vec![item(0, cmd::HAMMERHEAD, [0.0; 4])], hover_start(60.0));
    compile(&[item(0, cmd::HAMMERHEAD, [0.0; 4])], &hover_start(60.0), &params(), &tracked).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn a_refusal_below_the_aerobatic_floor_says_how_much_higher_to_enter() {
    let e = refuse(vec![item(0, cmd::HAMMERHEAD, [0.0; 4])], hover_start(55.0));
    check(&e, Some(0), Rule::BelowFloor, DENIED);
    let raise: f64 = e.detail.strip_prefix("raise the entry by ≥ ").and_then(|r| r.split(' ').next()).and_then(|r| r.parse().ok()).unwrap_or_else(|| panic!("{e}"));
    println!("{e}");
    assert!(raise >= 1.0 && raise.fract() == 0.0, "{e}");
    // The advice fits the first two 50-byte STATUSTEXT chunks of the daemon's refusal text.
    let text = format!("mission refused: {e}");
    let advice = format!("raise the entry by ≥ {raise:.0} m");
    assert!(text.find(&advice).unwrap() + advice.len() <= 100, "{text}");
    // Exactly that much higher compiles; a metre less is still refused.
    compile(&[item(0, cmd::HAMMERHEAD, [0.0; 4])], &hover_start(55.0 + raise), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    let e2 = refuse(vec![item(0, cmd::HAMMERHEAD, [0.0; 4])], hover_start(55.0 + raise - 1.0));
    check(&e2, Some(0), Rule::BelowFloor, DENIED);
    assert!(e2.detail.starts_with("raise the entry by ≥ 1 m"), "{e2}");
}

#[test]
fn not_airborne_sequence_and_frame() {
    check(&refuse(vec![wp(0, 50.0, 0.0, 10.0)], ground_start()), Some(0), Rule::NotAirborne, INVALID_SEQUENCE);
    let mut m = vec![takeoff(0, 10.0), wp(2, 50.0, 0.0, 10.0)];
    check(&refuse(m.clone(), ground_start()), Some(2), Rule::BadSequence, INVALID_SEQUENCE);
    m[1].seq = 1;
    m[1].frame = 10; // GLOBAL_TERRAIN_ALT
    check(&refuse(m, ground_start()), Some(1), Rule::UnsupportedFrame, UNSUPPORTED_FRAME);
    let e = compile(&[], &ground_start(), &params(), &Envelope::default()).unwrap_err();
    assert_eq!((e.item, e.rule), (None, Rule::EmptyMission));
}

#[test]
fn rate_limits() {
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::CONDITION_YAW, [90.0, 200.0, 1.0, 1.0])], ground_start());
    check(&e, Some(1), Rule::RateLimit, DENIED);
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::PIROUETTE, [1.0, 150.0, 0.0, 0.0]), wp(2, 200.0, 0.0, 10.0)], ground_start());
    check(&e, Some(1), Rule::RateLimit, DENIED);
}

#[test]
fn pirouette_needs_a_long_enough_straight_leg() {
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::PIROUETTE, [1.0, 30.0, 0.0, 0.0]), land(2)], ground_start());
    check(&e, Some(1), Rule::Compatibility, INVALID_SEQUENCE);
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::PIROUETTE, [2.0, 30.0, 0.0, 0.0]), wp(2, 40.0, 0.0, 10.0)], ground_start());
    check(&e, Some(2), Rule::LegTooShort, DENIED);
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::PIROUETTE, [0.3, 30.0, 0.0, 0.0]), wp(2, 40.0, 0.0, 10.0)], ground_start());
    check(&e, Some(1), Rule::InvalidParam(1), invalid_param(1));
}

#[test]
fn bad_loiter_and_maneuver_parameters() {
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::NAV_LOITER_TURNS, [1.0, 0.0, 0.5, 0.0])], ground_start());
    check(&e, Some(1), Rule::InvalidParam(3), invalid_param(3));
    let e = refuse(vec![takeoff(0, 10.0), item(1, cmd::NAV_LOITER_TURNS, [1.0, 7.0, 10.0, 0.0])], ground_start());
    check(&e, Some(1), Rule::InvalidParam(2), invalid_param(2));
    let e = refuse(vec![item(0, cmd::AILERON_ROLL, [0.0, 2.0, 1.0, 0.0])], hover_start(80.0));
    check(&e, Some(0), Rule::InvalidParam(2), invalid_param(2));
    let e = refuse(vec![item(0, cmd::LOOP, [0.0, 1.5, 0.0, 0.0])], hover_start(80.0));
    check(&e, Some(0), Rule::InvalidParam(2), invalid_param(2));
    let e = refuse(vec![item(0, cmd::LOOP, [5.0, 1.0, 0.0, 0.0])], hover_start(80.0));
    check(&e, Some(0), Rule::InvalidParam(1), invalid_param(1));
}

#[test]
fn out_of_range() {
    let e = refuse(vec![takeoff(0, 10.0), wp(1, 5000.0, 0.0, 10.0)], ground_start());
    check(&e, Some(1), Rule::OutOfRange, DENIED);
}

#[test]
fn home_line_on_the_ground_is_accepted() {
    // MAVProxy uploads the QGC WPL home line as seq 0 (a waypoint at home).
    let m = vec![wp(0, 0.0, 0.0, 0.0), takeoff(1, 10.0), wp(2, 40.0, 0.0, 10.0), land(3)];
    let t = compile(&m, &ground_start(), &params(), &Envelope::default()).unwrap();
    assert_eq!(t.item_end_node.iter().map(|x| x.0).collect::<Vec<_>>(), vec![0, 1, 2, 3]);
}

#[test]
fn speed_the_airframe_cannot_hold() {
    // Within the 35 m/s envelope, but level flight needs |δcol| > 0.9 above 26.7 m/s
    // (akro-model): the DO_CHANGE_SPEED itself is refused, naming the level-flight limit.
    let m = vec![takeoff(0, 20.0), item(1, cmd::DO_CHANGE_SPEED, [0.0, 32.0, 0.0, 0.0]), wp(2, 900.0, 0.0, 20.0)];
    let e = refuse(m, ground_start());
    check(&e, Some(1), Rule::ControlLimit, DENIED);
    assert!(e.detail.contains("δcol") && e.detail.contains("26.7 m/s"), "{e}");
    println!("{e}");
    // Just below the limit the leg compiles and keeps the collective margin.
    let m = vec![takeoff(0, 20.0), item(1, cmd::DO_CHANGE_SPEED, [0.0, 24.0, 0.0, 0.0]), wp(2, 900.0, 0.0, 20.0)];
    let t = compile(&m, &ground_start(), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    let col = t.nodes.iter().map(|n| n.u_nom[2]).fold(0.0, f64::max);
    assert!(col > 0.8 && col <= 0.9, "{col}");
    // Entry speeds beyond what a dive can hold within the margin are refused as a control limit.
    let e = refuse(vec![item(0, cmd::AILERON_ROLL, [35.0, 1.0, 1.0, 0.0])], hover_start(500.0));
    check(&e, Some(0), Rule::ControlLimit, DENIED);
    assert!(e.detail.contains("δcol"), "{e}");
}

#[test]
fn invalid_envelope_and_start() {
    let env = Envelope { max_accel_m_s2: f64::NAN, ..Envelope::default() };
    let e = compile(&[takeoff(0, 10.0)], &ground_start(), &params(), &env).unwrap_err();
    assert_eq!((e.item, e.rule, e.mav_mission_result()), (None, Rule::Synthesis, 1));
    assert!(e.detail.contains("max_accel_m_s2"));
    let start = StartState { pos_ned_m: [0.0, f64::NAN, 0.0], yaw_rad: 0.0, on_ground: true };
    let e = compile(&[takeoff(0, 10.0)], &start, &params(), &Envelope::default()).unwrap_err();
    assert_eq!((e.item, e.rule), (None, Rule::Synthesis));
}

/// Sizes a link can send that the compiler must refuse before it samples them (issue 17: a
/// takeoff to 99 999 m took 0.9 GB, a waypoint at z = −9·10⁸ m aborted on a 4.5 GB allocation,
/// a 10⁹ s loiter would take the memory and the CPU).
#[test]
fn absurd_heights_and_durations_are_refused_without_sampling_them() {
    let e = refuse(vec![takeoff(0, 99_999.0), land(1)], ground_start());
    check(&e, Some(0), Rule::OutOfRange, DENIED);
    assert!(e.to_string().contains("ceiling 1000 m"), "{e}");
    let e = refuse(vec![takeoff(0, 20.0), wp(1, 10.0, 0.0, 9e8), land(2)], ground_start());
    check(&e, Some(1), Rule::OutOfRange, DENIED);
    // LOITER_TIME (19) for 10⁹ s: the trajectory would outlast any flight.
    let mut loiter = item(1, 19, [1e9, 0.0, 0.0, 0.0]);
    loiter.pos_ned_m = [f64::NAN, f64::NAN, f64::NAN];
    let e = refuse(vec![takeoff(0, 20.0), loiter, land(2)], ground_start());
    check(&e, Some(1), Rule::OutOfRange, DENIED);
    assert!(e.to_string().contains("more than 2 h"), "{e}");
    // (Each refused without sampling the absurd part: sampling the 10⁹ s hold would take hours.)
    // A long but real hold is still fine: 30 min.
    let mut loiter = item(1, 19, [1800.0, 0.0, 0.0, 0.0]);
    loiter.pos_ned_m = [f64::NAN, f64::NAN, f64::NAN];
    compile(&[takeoff(0, 20.0), loiter, land(2)], &ground_start(), &params(), &Envelope::default()).unwrap();
}
