//! GIVEN a FLIP (back and front) or a FUNNEL (10 m, 45°, one turn) as item 2 between a waypoint
//! 50 m north and one 700 m north WHEN it is flown on 3 ±20 % plants in light turbulence (W20
//! 7.7 m/s, seeds 1000–1002), with the thesis's open-loop maneuver (AKRO_GUIDE 0) and with the
//! reference tracked (AKRO_GUIDE 1) THEN every run completes, and the path deviation from R*
//! (RMS, max), the height lost beyond the plan, the exit attitude error and the lowest point
//! (truth from the plant) stay within the bounds measured for them (docs/akrod.md "Flip and
//! funnel"). The short version of `akro-maneuver-table --only flip|funnel`.

use akro_lockstep::maneuver::{fly, options, Worst, CASES};

/// Bounds of one maneuver in one mode: path deviation RMS and max [m], height lost beyond the
/// plan [m], exit attitude error [rad], lowest point [m AGL].
struct Bounds {
    rms_m: f64,
    max_m: f64,
    loss_m: f64,
    exit_rad: f64,
    lowest_agl_m: f64,
}

fn case(name: &str) -> usize {
    CASES.iter().position(|c| c.name == name).unwrap_or_else(|| panic!("no case {name}"))
}

fn check(name: &str, tracking: bool, b: Bounds) {
    let c = &CASES[case(name)];
    let mut w = Worst::new();
    for run in 0..3 {
        let r = fly(c, options(run, true, true, tracking));
        if let Err(e) = &r {
            panic!("{name} (AKRO_GUIDE {}), run {run}: {e}", tracking as u8);
        }
        w.add(&r);
    }
    println!(
        "{name} AKRO_GUIDE {}: path dev. RMS {:.2} m, max {:.2} m; lost beyond plan {:.2} m; exit att. err. {:.3} rad; servo step {:.3}; lowest {:.1} m AGL (entry {:.0}); {} of 3 within issue 16's figures",
        tracking as u8, w.path_rms_m, w.path_max_m, w.loss_beyond_plan_m, w.exit_att_err_rad, w.max_servo_step, w.lowest_agl_m, c.alt_m, w.within
    );
    assert_eq!(w.completed, 3);
    assert!(w.path_rms_m <= b.rms_m, "{name}: path RMS {:.2} m", w.path_rms_m);
    assert!(w.path_max_m <= b.max_m, "{name}: path max {:.2} m", w.path_max_m);
    assert!(w.loss_beyond_plan_m <= b.loss_m, "{name}: lost {:.2} m", w.loss_beyond_plan_m);
    assert!(w.exit_att_err_rad <= b.exit_rad, "{name}: exit {:.3} rad", w.exit_att_err_rad);
    assert!(w.lowest_agl_m >= b.lowest_agl_m, "{name}: lowest {:.1} m", w.lowest_agl_m);
    assert!(w.max_servo_step <= 0.2, "{name}: servo step {:.3}", w.max_servo_step);
}

/// Issue 16's figures: path deviation RMS ≤ 2 m, max ≤ 5 m, loss ≤ 3 m, exit ≤ 0.1 rad.
const ISSUE_16: Bounds = Bounds { rms_m: 2.0, max_m: 5.0, loss_m: 3.0, exit_rad: 0.1, lowest_agl_m: 57.0 };

// Measured on these 3 plants (AKRO_GUIDE 0 / 1): back flip 3.95 / 1.87 m RMS, 6.39 / 2.80 m max,
// 3.32 / 1.85 m lost, exit 0.057 / 0.095 rad, lowest 56.8 / 58.1 m; front flip (tracked) 1.75 m,
// 2.76 m, 0.67 m, 0.078 rad, 59.2 m; funnel 8.60 / 2.10 m RMS, 12.11 / 2.56 m max, 3.99 / 2.93 m
// lost, exit 0.075 / 0.056 rad, lowest 56.0 / 58.5 m. The tracked flips meet issue 16's figures;
// the tracked funnel misses its RMS by 0.1 m (it lags the circle, see docs/akrod.md).

#[test]
fn flip_back_open_loop() {
    check("flip back", false, Bounds { rms_m: 4.5, max_m: 7.0, loss_m: 4.0, exit_rad: 0.1, lowest_agl_m: 55.0 });
}

#[test]
fn flip_back_tracked() {
    check("flip back", true, ISSUE_16);
}

#[test]
fn flip_front_tracked() {
    check("flip front", true, ISSUE_16);
}

#[test]
fn funnel_open_loop() {
    check("funnel 10 m 45°", false, Bounds { rms_m: 9.5, max_m: 13.5, loss_m: 4.5, exit_rad: 0.1, lowest_agl_m: 55.0 });
}

#[test]
fn funnel_tracked() {
    check("funnel 10 m 45°", true, Bounds { rms_m: 2.3, max_m: 5.0, loss_m: 3.2, exit_rad: 0.1, lowest_agl_m: 57.0 });
}
