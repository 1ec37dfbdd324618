//! GIVEN the helicopter at rest on the ground at home WHEN the filter initialises its position
//! from the first GPS fix (vertical σ 1.5 m) THEN the height follows the barometer (σ 0.3 m,
//! referenced to the home altitude) at once instead of sitting up to metres below the ground
//! while the GPS fixes average out; and a barometer that is NOT referenced (a 20 m offset) is
//! recognised at its first sample and its offset taken from the GPS height (no gate storm).
use super::common;
use common::*;

/// Vertical errors (estimate − truth, NED z: > 0 is below the ground) at 2 s (1 s of baro
/// samples after the first fix) and the largest one from 2 s to 20 s, for one seed.
fn ground_run(seed: u64, baro_offset_m: f32) -> (f64, f64, akro_nav::EkfStatus) {
    let mut run = Run::new(vec![Seg::Hold { dur_s: 21.0 }], hover_at(0.0, 0.2 * seed as f64), 50.0, seed);
    let (mut at_2s, mut worst) = (f64::NAN, 0.0f64);
    while run.script.t_us < 20_000_000 {
        let (tick, _, sol) = run.step(&mut |_, f| {
            if let Some(b) = f.baro.as_mut() {
                b.pressure_alt_m += baro_offset_m;
            }
        });
        if !sol.valid.pos_vert {
            continue;
        }
        let ez = sol.pos_ned_m.z - tick.truth.pos_ned_m[2];
        if tick.truth.time_us < 2_000_000 {
            continue;
        }
        if at_2s.is_nan() {
            at_2s = ez;
        }
        worst = worst.max(ez.abs());
    }
    (at_2s, worst, run.ekf.status())
}

#[test]
fn height_on_the_ground_follows_the_barometer_from_the_first_fix() {
    let mut worst_all = 0.0f64;
    for seed in 0..20u64 {
        let (at_2s, worst, st) = ground_run(seed, 0.0);
        assert_eq!(st.counters.baro_referenced, 1, "seed {seed}");
        assert!(at_2s.is_finite(), "seed {seed}: no vertical position at 2 s");
        // Before: the first GPS fix's vertical error (σ 1.5 m) stayed, up to 2.2 m in the
        // closed-loop runs. Now the baro's noise averaged over the samples plus its drift.
        assert!(at_2s.abs() < 0.15, "seed {seed}: {at_2s} m at 2 s");
        assert!(worst < 0.25, "seed {seed}: worst {worst} m");
        assert_eq!(st.counters.baro_gated, 0, "seed {seed}");
        worst_all = worst_all.max(worst);
    }
    println!("20 seeds on the ground: worst |height error| over 20 s {worst_all:.3} m");
}

#[test]
fn an_unreferenced_barometer_takes_its_offset_from_the_gps() {
    for seed in 0..5u64 {
        let (_, _, st) = ground_run(seed, 20.0);
        assert_eq!(st.counters.baro_referenced, 0, "seed {seed}");
        // Absorbed at once: no sample of the offset baro is gated afterwards.
        assert_eq!(st.counters.baro_gated, 0, "seed {seed}");
        assert!(st.counters.baro_fused > 900, "seed {seed}: {}", st.counters.baro_fused);
    }
    // The height is then as good as the averaged GPS: within 4σ of 1.5 m/√20.
    let mut run = Run::new(vec![Seg::Hold { dur_s: 21.0 }], hover_at(0.0, 0.0), 50.0, 3);
    let mut ez = f64::NAN;
    while run.script.t_us < 20_000_000 {
        let (tick, _, sol) = run.step(&mut |_, f| {
            if let Some(b) = f.baro.as_mut() {
                b.pressure_alt_m += 20.0;
            }
        });
        ez = sol.pos_ned_m.z - tick.truth.pos_ned_m[2];
    }
    assert!(ez.abs() < 4.0 * 1.5 / 20f64.sqrt(), "{ez}");
}
