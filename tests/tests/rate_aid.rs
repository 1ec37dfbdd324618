//! What the reference-rate aid (the EKF propagates with the trajectory's body rate on a clipped
//! gyro axis, thesis 7.3 / NOTES) buys in closed loop: the aileron roll and the loop flown with
//! and without it, measuring the EKF's attitude error through the maneuver.
//!
//! The compiler plans aerobatic rates ≤ 0.85 × the 2.12 rad/s gyro range, and the EKF only
//! believes an aid at or above the clip level; with the shipped gyro the aid is therefore idle
//! (asserted below). To measure it, the same maneuvers are flown with a smaller gyro range in the
//! plant and the core's EKF (sensor option, not a default: 1.5 rad/s under the roll's planned
//! 1.8 rad/s, 1.1 rad/s under the loop's 1.3 rad/s), so that the gyro clips.

use akro_core::{CoreCommand, CoreEvent, FlightMode};
use akro_lockstep::{items, uq, Sim, SimOptions};

struct AidFigures {
    completed: bool,
    clipped_ticks: usize,
    aided_ticks: usize,
    /// EKF attitude error (angle of q̂⁻¹·q) in the maneuver and 5 s after: max, RMS [rad].
    att_err_max_rad: f64,
    att_err_rms_rad: f64,
}

fn fly(maneuver: akro_core::MissionItem, gyro_range_rad_s: Option<f64>, aid: bool, seed: u64) -> AidFigures {
    let mut o = SimOptions::new(seed);
    if let Some(r) = gyro_range_rad_s {
        o.plant_params.sensors.gyro_range_rad_s = r;
        o.core_params.sensors.gyro_range_rad_s = r;
    }
    let mut sim = Sim::with(o).unwrap();
    sim.core_mut().measure_without_rate_aid(!aid);
    let alt = 50.0;
    let m = vec![
        items::takeoff(0, alt),
        items::waypoint(1, [50.0, 0.0, -alt], 0.0, f32::NAN),
        maneuver,
        items::waypoint(3, [700.0, 0.0, -alt], 0.0, f32::NAN),
    ];
    sim.wait_nav_ready(120.0).unwrap();
    sim.command(CoreCommand::LoadMissionItems(m)).unwrap();
    sim.command(CoreCommand::SetMode(FlightMode::Auto)).unwrap();
    sim.command(CoreCommand::Arm).unwrap();
    let completed = sim.run_until(400.0, |s| s.events().iter().any(|(_, e)| *e == CoreEvent::MissionFinished));
    let c = sim.core().ekf_status().counters;
    let (clipped, aided) = (c.gyro_clipped as usize, c.gyro_aided as usize);
    let t0 = sim.event_time(|e| matches!(e, CoreEvent::ManeuverStarted { .. })).unwrap_or(f64::NAN);
    let t1 = sim.event_time(|e| matches!(e, CoreEvent::ManeuverFinished { .. })).unwrap_or(f64::NAN);
    let errs: Vec<f64> = sim
        .trace()
        .between(t0, t1 + 5.0)
        .s
        .iter()
        .map(|s| uq(s.est_q_eb).angle_to(&uq(s.truth.q_eb)))
        .collect();
    AidFigures {
        completed,
        clipped_ticks: clipped,
        aided_ticks: aided,
        att_err_max_rad: errs.iter().copied().fold(0.0, f64::max),
        att_err_rms_rad: (errs.iter().map(|e| e * e).sum::<f64>() / errs.len().max(1) as f64).sqrt(),
    }
}

#[test]
fn rate_aid_effect_while_the_gyro_clips() {
    // Gyro ranges below the planned peak rates: roll 1.8 rad/s, loop 1.3 rad/s.
    for (name, item, range, seed) in [
        ("aileron roll", items::aileron_roll(2, 22.0, 1.0), 1.5, 61u64),
        ("loop", items::loop_(2, 0.0), 1.1, 62),
    ] {
        let shipped = fly(item, None, true, seed);
        let with = fly(item, Some(range), true, seed);
        let without = fly(item, Some(range), false, seed);
        println!(
            "{name}: shipped gyro (2.12 rad/s): clipped {} ticks, aided {}, EKF att err max {:.4} rad (rms {:.4}); \
             {range} rad/s gyro WITH aid: completed {}, clipped {}, aided {}, att err max {:.4} rad (rms {:.4}); \
             WITHOUT aid: completed {}, clipped {}, att err max {:.4} rad (rms {:.4})",
            shipped.clipped_ticks,
            shipped.aided_ticks,
            shipped.att_err_max_rad,
            shipped.att_err_rms_rad,
            with.completed,
            with.clipped_ticks,
            with.aided_ticks,
            with.att_err_max_rad,
            with.att_err_rms_rad,
            without.completed,
            without.clipped_ticks,
            without.att_err_max_rad,
            without.att_err_rms_rad
        );
        assert!(shipped.completed && shipped.aided_ticks == 0, "{name}: the aid acts with the shipped gyro");
        assert!(with.completed, "{name}: not completed with the aid");
        assert!(with.clipped_ticks > 0 && with.aided_ticks > 0, "{name}: the {range} rad/s gyro did not clip / was not aided");
        assert_eq!(without.aided_ticks, 0);
    }
}
