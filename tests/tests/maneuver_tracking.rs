//! GIVEN a maneuver (loop, aileron roll entered level at 22 m/s, hammerhead) flown on ±20 %
//! plants in light turbulence WHEN the reference is tracked through the maneuver (AKRO_GUIDE 1,
//! `akro_core::maneuver_tracking`) THEN it keeps much closer to R* and loses less height beyond
//! its plan than the thesis's open-loop maneuver (AKRO_GUIDE 0) on the same plants, with no servo
//! step > 0.2 per tick. The short version (3 plants) of `akro-maneuver-table`'s 50-run Monte
//! Carlo (figures in docs/akrod.md "Maneuver tracking figures").

use akro_lockstep::maneuver::{fly, options, Worst, CASES};

fn worst(case: usize, tracking: bool) -> Worst {
    let mut w = Worst::new();
    for run in 0..3 {
        let r = fly(&CASES[case], options(run, true, true, tracking));
        if let Err(e) = &r {
            panic!("{} (AKRO_GUIDE {}), run {run}: {e}", CASES[case].name, tracking as u8);
        }
        w.add(&r);
    }
    w
}

fn compare(case: usize, max_path_m: f64, max_loss_m: f64) {
    let (open, tracked) = (worst(case, false), worst(case, true));
    let name = CASES[case].name;
    for (mode, w) in [("open loop", &open), ("tracked", &tracked)] {
        println!(
            "{name} {mode}: path dev. RMS {:.2} m, max {:.2} m; height lost beyond plan {:.1} m; exit att. err. {:.3} rad; servo step {:.3}",
            w.path_rms_m, w.path_max_m, w.loss_beyond_plan_m, w.exit_att_err_rad, w.max_servo_step
        );
    }
    assert_eq!(tracked.completed, 3);
    assert!(tracked.path_max_m <= max_path_m, "{name}: path deviation {:.2} m", tracked.path_max_m);
    assert!(tracked.loss_beyond_plan_m <= max_loss_m, "{name}: height lost beyond plan {:.1} m", tracked.loss_beyond_plan_m);
    // The improvement is the result: at most half the open loop's deviation, and less than 70 %
    // of its loss (measured on these 3 plants, the maneuvers from hover after a 1 s hold at the
    // first waypoint: loop 2.1 vs 10.6 m RMS, 3.0 vs 13.1 m lost; roll 3.0 vs 6.5 m, 0.8 vs
    // 4.0 m; hammerhead 1.6 vs 7.1 m, 2.6 vs 9.2 m).
    assert!(tracked.path_rms_m < 0.5 * open.path_rms_m, "{name}: {:.2} vs {:.2} m", tracked.path_rms_m, open.path_rms_m);
    assert!(tracked.loss_beyond_plan_m < 0.7 * open.loss_beyond_plan_m, "{name}: {:.1} vs {:.1} m", tracked.loss_beyond_plan_m, open.loss_beyond_plan_m);
    assert!(tracked.max_servo_step <= 0.2 && tracked.exit_att_err_rad <= 0.2, "{name}: {tracked:?}");
}

#[test]
fn loop_tracked_through() {
    compare(0, 6.0, 6.0);
}

#[test]
fn aileron_roll_22_tracked_through() {
    compare(1, 6.0, 6.0);
}

#[test]
fn hammerhead_tracked_through() {
    compare(3, 6.0, 6.0);
}

/// AKRO_GUIDE 1 → 0 is refused while a trajectory with maneuvers planned on the tracked margins
/// is flown, and accepted once it is over; 0 → 1 is accepted at any time.
#[test]
fn guidance_mode_does_not_drop_to_open_loop_under_a_tracked_plan() {
    use akro_core::{CoreCommand, CoreEvent, LimitsConfig, Refusal};
    use akro_lockstep::{maneuver::mission, Sim};
    let o = options(0, false, false, true);
    let limits = o.core.limits;
    let mut sim = Sim::with(o).unwrap();
    sim.wait_nav_ready(120.0).unwrap();
    sim.command(CoreCommand::LoadMissionItems(mission(&CASES[0]))).unwrap();
    sim.command(CoreCommand::SetMode(akro_core::FlightMode::Auto)).unwrap();
    sim.command(CoreCommand::Arm).unwrap();
    assert!(sim.run_until(300.0, |s| s.events().iter().any(|(_, e)| matches!(e, CoreEvent::ManeuverStarted { .. }))));
    let off = LimitsConfig { maneuver_tracking: false, ..limits };
    let e = sim.command(CoreCommand::SetLimits(off)).unwrap_err();
    assert_eq!(e.kind, Refusal::Denied, "{e:?}");
    assert!(e.reason.contains("AKRO_GUIDE 0"), "{}", e.reason);
    // Setting it again to 1 changes nothing and is accepted.
    sim.command(CoreCommand::SetLimits(limits)).unwrap();
    sim.wait_finished(300.0).unwrap();
    // Finished (hovering at the last waypoint, no maneuver ahead): accepted.
    sim.command(CoreCommand::SetLimits(off)).unwrap();
    sim.command(CoreCommand::SetLimits(limits)).unwrap();
}
