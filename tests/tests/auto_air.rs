//! AUTO from the air, in closed loop, by the mission path the daemon flies
//! (`CoreCommand::LoadMissionItems` → `akro_traj::compile_mission`): a mission uploaded on the
//! ground started from hover after a GUIDED takeoff (its takeoff item already done), a jump with
//! MISSION_SET_CURRENT in the middle of a leg, and AUTO resuming at the interrupted item after
//! LOITER. Figures: path error (truth vs the reference) and the end point.

use akro_core::{CoreCommand, CoreEvent, FlightMode, Refusal};
use akro_lockstep::{items::*, Sim};

/// Takeoff 10 m, a 60 × 40 m dog-leg at 10 m/s, back over the start (NED).
fn dogleg() -> Vec<akro_core::MissionItem> {
    vec![
        takeoff(0, 10.0),
        speed(1, 10.0),
        waypoint(2, [60.0, 0.0, -10.0], 0.0, f32::NAN),
        waypoint(3, [60.0, 40.0, -10.0], 0.0, f32::NAN),
        waypoint(4, [0.0, 40.0, -10.0], 0.0, f32::NAN),
        waypoint(5, [0.0, 0.0, -10.0], 2.0, f32::NAN),
    ]
}

fn reached(sim: &Sim, since_s: f64) -> Vec<u16> {
    sim.events().iter().filter(|(t, _)| *t >= since_s).filter_map(|(_, e)| if let CoreEvent::ItemReached(s) = e { Some(*s) } else { None }).collect()
}

fn at(sim: &Sim, p: [f64; 3]) -> f64 {
    let t = sim.truth().pos_ned_m;
    ((t[0] - p[0]).powi(2) + (t[1] - p[1]).powi(2) + (t[2] - p[2]).powi(2)).sqrt()
}

/// Loaded on the ground, taken off in GUIDED, hovering at 10 m: the mission is flown at once.
fn hovering_with_mission(seed: u64) -> Sim {
    let mut sim = Sim::new(seed).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.command(CoreCommand::LoadMissionItems(dogleg())).unwrap();
    sim.takeoff(10.0, 40.0).unwrap();
    sim.run_seconds(3.0);
    sim
}

#[test]
fn auto_from_hover_skips_the_satisfied_takeoff() {
    let mut sim = hovering_with_mission(21);
    let t0 = sim.time_s();
    sim.command(CoreCommand::SetMode(FlightMode::Auto)).expect("AUTO from hover");
    let t_end = sim.wait_finished(120.0).unwrap();
    let r = reached(&sim, t0);
    let f = sim.trace().between(t0, t_end).path_figures();
    let end_err = at(&sim, [0.0, 0.0, -10.0]);
    println!("AUTO from hover: items {r:?}, {:.1} s; path rms {:.2} m, xtrack rms {:.2} m, alt rms {:.2} m; end error {end_err:.2} m", t_end - t0, f.path_rms_m, f.xtrack_rms_m, f.alt_rms_m);
    assert_eq!(r, vec![0, 1, 2, 3, 4, 5], "the takeoff counts as done at once");
    let first = sim.events().iter().find(|(t, e)| *t >= t0 && matches!(e, CoreEvent::ItemReached(_))).unwrap().0;
    assert!(first - t0 < 0.5, "the takeoff item is reached without climbing ({:.2} s)", first - t0);
    // The height never dips: no new climb from the ground.
    let (lo, _) = sim.trace().between(t0, t_end).height_range();
    assert!(lo > 8.5, "lowest {lo:.2} m");
    assert!(f.path_rms_m < 2.0 && f.alt_rms_m < 1.0, "{f:?}");
    assert!(end_err < 2.0);
}

#[test]
fn set_current_mid_leg_jumps_from_here() {
    let mut sim = hovering_with_mission(22);
    let t0 = sim.time_s();
    sim.command(CoreCommand::SetMode(FlightMode::Auto)).unwrap();
    // Halfway along the first leg (to item 2), jump to item 4.
    assert!(sim.run_until(60.0, |s| s.truth().pos_ned_m[0] > 30.0));
    let t_jump = sim.time_s();
    sim.command(CoreCommand::SetMissionCurrent(4)).expect("jump in flight");
    assert_eq!(sim.status().mission_current, Some(4));
    let t_end = sim.wait_finished(120.0).unwrap();
    let r = reached(&sim, t0);
    // The switch: the helicopter brakes from 10 m/s and turns to item 4; its path error.
    let sw = sim.trace().between(t_jump, t_jump + 8.0).path_figures();
    let rest = sim.trace().between(t_jump, t_end).path_figures();
    println!("jump at {:.1} s: items {r:?}; switch path rms {:.2} m (speed err max {:.2} m/s), rest path rms {:.2} m; end error {:.2} m", t_jump - t0, sw.path_rms_m, sw.speed_err_max_m_s, rest.path_rms_m, at(&sim, [0.0, 0.0, -10.0]));
    assert_eq!(r, vec![0, 1, 4, 5], "items 2 and 3 are skipped");
    assert!(sim.trace().between(t_jump, t_end).s.iter().all(|s| s.truth.pos_ned_m[0] < 55.0), "never reaches item 2");
    // The new trajectory starts at the current speed and brakes along the track (a
    // standstill reference here gave 7.9 m rms and 7.2 m/s speed error in this window).
    assert!(sw.path_rms_m < 2.0 && sw.speed_err_max_m_s < 1.5 && rest.path_rms_m < 1.5, "{sw:?} {rest:?}");
    assert!(at(&sim, [0.0, 0.0, -10.0]) < 2.0);
    // A jump to an item that does not exist is refused; the mission goes on.
    let e = sim.command(CoreCommand::SetMissionCurrent(9)).unwrap_err();
    assert_eq!(e.kind, Refusal::Failed, "{e}");
    assert!(e.reason.contains("item 9"), "{e}");
}

#[test]
fn auto_after_loiter_resumes_at_the_interrupted_item() {
    let mut sim = hovering_with_mission(23);
    let t0 = sim.time_s();
    sim.command(CoreCommand::SetMode(FlightMode::Auto)).unwrap();
    // Interrupted on the second leg (to item 3; the corner at item 2 is flown as item 2's).
    assert!(sim.run_until(60.0, |s| s.status().mission_current == Some(3) && s.truth().pos_ned_m[1] > 20.0));
    sim.command(CoreCommand::SetMode(FlightMode::Loiter)).unwrap();
    sim.run_seconds(6.0);
    let held = sim.truth().pos_ned_m;
    let t_resume = sim.time_s();
    sim.command(CoreCommand::SetMode(FlightMode::Auto)).expect("resume");
    assert_eq!(sim.status().mission_current, Some(3));
    let t_end = sim.wait_finished(120.0).unwrap();
    let r = reached(&sim, t0);
    let f = sim.trace().between(t_resume, t_end).path_figures();
    println!("LOITER at {held:.1?}, resumed: items {r:?}; path rms after resume {:.2} m; end error {:.2} m", f.path_rms_m, at(&sim, [0.0, 0.0, -10.0]));
    assert_eq!(r, vec![0, 1, 2, 3, 4, 5], "every item once, 3 after the resume");
    let t3 = sim.events().iter().find(|(_, e)| *e == CoreEvent::ItemReached(3)).unwrap().0;
    assert!(t3 > t_resume);
    assert!(f.path_rms_m < 2.0, "{f:?}");
    assert!(at(&sim, [0.0, 0.0, -10.0]) < 2.0);
}

#[test]
fn auto_after_a_finished_mission_starts_it_again() {
    let mut sim = hovering_with_mission(24);
    sim.command(CoreCommand::SetMode(FlightMode::Auto)).unwrap();
    sim.wait_finished(120.0).unwrap();
    sim.command(CoreCommand::SetMode(FlightMode::Loiter)).unwrap();
    sim.run_seconds(2.0);
    let t0 = sim.time_s();
    // ArduPilot: AUTO after the end of the mission starts it from the beginning.
    sim.command(CoreCommand::SetMode(FlightMode::Auto)).unwrap();
    assert_eq!(sim.status().mission_current, Some(0));
    let t_end = sim.wait_finished(120.0).unwrap();
    let r = reached(&sim, t0);
    println!("second run: items {r:?} in {:.1} s", t_end - t0);
    assert_eq!(r, vec![0, 1, 2, 3, 4, 5]);
}

/// The deterministic start (`akrod --arm-at`) is the core's: `StartAt` arms and starts the
/// mission at the first step at or after its time; before the EKF is ready it is refused, said,
/// and kept for the daemon (which stops with it).
#[test]
fn start_at_arms_and_starts_the_mission_at_its_step_or_says_why_not() {
    let mut sim = Sim::new(22).unwrap();
    sim.command(CoreCommand::LoadMissionItems(dogleg())).unwrap();
    sim.command(CoreCommand::StartAt { time_us: 40_000_000 }).unwrap();
    assert!(!sim.run_until(39.9, |s| s.status().armed), "not before its time");
    assert!(sim.run_until(1.0, |s| s.status().armed), "armed at 40 s");
    let t_arm = sim.time_s();
    println!("StartAt 40 s: armed at {t_arm:.3} s, mode {:?}", sim.status().mode);
    assert!((40.0..40.03).contains(&t_arm), "armed at {t_arm:.3} s");
    assert_eq!(sim.status().mode, FlightMode::Auto);
    assert!(sim.core_mut().take_start_refusal().is_none());
    assert!(sim.wait_finished(120.0).is_ok(), "the mission is flown");
    // Too early (EKF not settled): refused once, with the reason.
    let mut sim = Sim::new(23).unwrap();
    sim.command(CoreCommand::LoadMissionItems(dogleg())).unwrap();
    sim.command(CoreCommand::StartAt { time_us: 100_000 }).unwrap();
    sim.run_seconds(1.0);
    let why = sim.core_mut().take_start_refusal().expect("refused");
    assert!(why.starts_with("--arm-at 0.100 s: refused at 0.1") && why.contains("PreArm"), "{why}");
    assert!(sim.core_mut().take_start_refusal().is_none(), "once");
    assert!(!sim.status().armed);
}
