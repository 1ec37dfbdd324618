//! Issue 15, weathervane (WVANE_GAIN): GIVEN a steady 10 m/s wind from the east and the
//! helicopter hovering at 10 m nose north WHEN the weathervane is on THEN it turns its nose into
//! the wind (within the roll deadzone's share: ≈ 10° short) without holding the point worse
//! than with the heading held; WHEN it is off (the default) the heading stays north.
//!
//! Measured (seeds 1 / 2 / 3, 30 s settle, 120 s hold, HOLD_VEL_GAIN 1.75): heading 82.3 / 82.9 /
//! 83.1° with the vane; hover RMS horizontal 0.556 / 0.674 / 0.771 m with it, 0.566 / 0.559 /
//! 0.793 m without (with the thesis's velocity-loop gain 1: 0.732 / 0.930 / 0.939 m with it,
//! 0.863 / 0.890 / 0.972 m without). Asserted: with the vane within 25 % of without, and ≤ 0.9 m.

use akro_lockstep::{Sim, SimOptions};
use sim_plant::WindConfig;

fn run(seed: u64, gain: f64) -> (f64, f64) {
    let mut o = SimOptions::new(seed);
    // Air moving west: a wind from 090°.
    o.wind = WindConfig { steady_ned_m_s: [0.0, -10.0, 0.0], turbulence: None };
    o.core.limits.weathervane_gain = gain;
    let mut sim = Sim::with(o).unwrap();
    let f = sim.hover_hold(10.0, 30.0, 120.0).unwrap();
    let yaw = sim.status().nav.euler_rad[2].to_degrees();
    println!("seed {seed} gain {gain}: heading {yaw:.1}°, hover RMS about the mean horizontal {:.3} m, attitude RMS {:.4} rad", f.rms_h_m, f.att_rms_rad);
    (yaw, f.rms_h_m)
}

#[test]
fn weathervane_turns_into_a_crosswind_and_holds_as_well() {
    for seed in [1u64, 2, 3] {
        let (yaw_off, rms_off) = run(seed, 0.0);
        let (yaw_on, rms_on) = run(seed, 1.0);
        assert!(yaw_off.abs() < 5.0, "off: heading held north, {yaw_off}");
        assert!((yaw_on - 90.0).abs() < 20.0, "on: nose into the wind from 090°, {yaw_on}");
        assert!(rms_on < 1.25 * rms_off && rms_on <= 0.9, "on {rms_on} vs off {rms_off}");
    }
}
