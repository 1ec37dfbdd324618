//! GPS loss (dead reckoning, recovery), glitches (rejected) and a long outage (invalid, reset).
use super::common;
use akro_nav::EkfMode;
use common::*;

fn hover_run(seed: u64) -> Run {
    Run::new(vec![Seg::Sway { dur_s: 200.0, rate_amp_rad_s: 0.05, accel_amp_m_s2: 0.2 }], hover_at(15.0, 1.0), 50.0, seed)
}

#[test]
fn ten_second_dropout_drifts_little_and_recovers_without_a_step() {
    let (t_loss, t_back) = (60.0, 70.0);
    let mut run = hover_run(11);
    let (mut err_at_loss, mut max_drift, mut max_step_after) = (None, 0.0f64, 0.0f64);
    let mut modes = vec![];
    let mut prev: Option<V3> = None;
    let mut max_std_in_loss = 0.0f64;
    while run.script.t_us < 100_000_000 {
        let (tick, _, sol) = run.step(&mut |t, fr| {
            if t >= t_loss && t < t_back {
                fr.gps = None;
            }
        });
        let t = tick.truth.time_us as f64 * 1e-6;
        let e = error(&sol, &tick.truth);
        if t >= t_loss && err_at_loss.is_none() {
            err_at_loss = Some(e.pos);
        }
        if t >= t_loss && t < t_back + 0.5 {
            max_drift = max_drift.max((e.pos - err_at_loss.unwrap()).xy().norm());
            max_std_in_loss = max_std_in_loss.max(sol.pos_std_m[0]);
            assert!(sol.valid.pos_horiz, "a 10 s loss keeps the position valid (dead reckoning)");
        }
        if t > t_back - 0.5 && t < t_back + 20.0 {
            if let Some(p) = prev {
                max_step_after = max_step_after.max((e.pos - p).norm());
            }
        }
        if (t - (t_loss + 5.0)).abs() < 1e-9 || (t - (t_back + 5.0)).abs() < 1e-9 {
            modes.push(run.ekf.status().mode);
        }
        prev = Some(e.pos);
    }
    let st = run.ekf.status();
    println!("10 s GPS dropout: drift {max_drift:.3} m, max σ_N {max_std_in_loss:.2} m, largest step after recovery {max_step_after:.3} m, modes {modes:?}");
    assert_eq!(modes, vec![EkfMode::DeadReckoning, EkfMode::Navigating]);
    assert!(max_drift <= 5.0, "drift {max_drift}");
    assert!(max_step_after <= 1.0, "recovery step {max_step_after}");
    assert_eq!(st.counters.pos_resets, 0);
}

#[test]
fn ten_metre_glitch_is_rejected() {
    let mut run = hover_run(12);
    let (mut max_err, mut gated_during) = (0.0f64, 0u64);
    let mut glitch_flag_seen = false;
    while run.script.t_us < 90_000_000 {
        let (tick, _, sol) = run.step(&mut |t, fr| {
            if let (Some(fix), true) = (fr.gps.as_mut(), (60.0..63.5).contains(&t)) {
                fix.lat_e7 += 900; // ≈ 10 m north
            }
        });
        let t = tick.truth.time_us as f64 * 1e-6;
        if t > 40.0 {
            max_err = max_err.max(error(&sol, &tick.truth).pos.xy().norm());
        }
        if (60.0..64.0).contains(&t) {
            glitch_flag_seen |= run.ekf.status().gps_glitch;
            gated_during = run.ekf.status().counters.gps_pos_gated;
        }
    }
    let st = run.ekf.status();
    println!("10 m glitch: {gated_during} fixes gated, max horizontal error {max_err:.2} m, counters {:?}", st.counters);
    assert!(gated_during >= 3, "the glitched fixes must be rejected");
    assert!(glitch_flag_seen && !st.gps_glitch);
    assert!(max_err < 2.5, "horizontal error {max_err}");
    assert_eq!(st.counters.pos_resets, 0);
}

#[test]
fn persistent_offset_converges_softly_and_far_offset_resets() {
    // 15 m persistent jump (receiver switched solution): within the glitch radius → soft.
    let mut run = hover_run(13);
    let mut max_step = 0.0f64;
    let mut prev: Option<V3> = None;
    while run.script.t_us < 150_000_000 {
        let (tick, _, sol) = run.step(&mut |t, fr| {
            if let (Some(fix), true) = (fr.gps.as_mut(), t >= 50.0) {
                fix.lat_e7 += 1350; // ≈ 15 m north, velocity unchanged
            }
        });
        let p = sol.pos_ned_m - V3::from(tick.truth.pos_ned_m);
        if tick.truth.time_us < 20_000_000 {
            continue; // before alignment and first fix
        }
        if let Some(q) = prev {
            max_step = max_step.max((p - q).norm());
        }
        prev = Some(p);
    }
    let e_end = run.ekf.solution().pos_ned_m.x - run.script.m.pos.x;
    println!("15 m persistent offset: estimate follows to {e_end:.2} m, largest step {max_step:.3} m, soft fusions {}", run.ekf.status().counters.gps_soft);
    assert!(e_end > 10.0, "the estimate must converge to the persistent GPS");
    assert!(max_step < 0.6, "{max_step}");
    assert_eq!(run.ekf.status().counters.pos_resets, 0);

    // 60 m jump: beyond the 25 m glitch radius → reset after the timeout.
    let mut run = hover_run(14);
    while run.script.t_us < 120_000_000 {
        run.step(&mut |t, fr| {
            if let (Some(fix), true) = (fr.gps.as_mut(), t >= 50.0) {
                fix.lat_e7 += 5400;
            }
        });
    }
    let e_end = run.ekf.solution().pos_ned_m.x - run.script.m.pos.x;
    println!("60 m persistent offset: reset to {e_end:.2} m, resets {}", run.ekf.status().counters.pos_resets);
    assert_eq!(run.ekf.status().counters.pos_resets, 1);
    assert!((e_end - 60.0).abs() < 3.0);
}

#[test]
fn long_outage_declares_position_invalid_then_resets() {
    let mut run = hover_run(15);
    let mut invalid_seen_at = None;
    while run.script.t_us < 100_000_000 {
        let (tick, _, sol) = run.step(&mut |t, fr| {
            if (40.0..70.0).contains(&t) {
                fr.gps = None;
            }
        });
        let t = tick.truth.time_us as f64 * 1e-6;
        if invalid_seen_at.is_none() && !sol.valid.pos_horiz && t > 40.0 {
            invalid_seen_at = Some(t);
            assert_eq!(run.ekf.status().mode, EkfMode::PositionLost);
        }
    }
    let sol = run.ekf.solution();
    let e = (sol.pos_ned_m - run.script.m.pos).xy().norm();
    println!("30 s outage: invalid from {:?} s, error 30 s after recovery {e:.2} m", invalid_seen_at);
    let t_inv = invalid_seen_at.expect("position must be declared invalid");
    assert!((t_inv - 55.0).abs() < 1.1, "invalid after dead_reckoning_max_s = 15 s: {t_inv}");
    assert!(sol.valid.pos_horiz && e < 2.5);
    assert_eq!(run.ekf.status().counters.pos_resets, 1);
}
