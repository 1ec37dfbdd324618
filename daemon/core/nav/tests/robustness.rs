//! Bad inputs, other IMU rates, in-air alignment, reset, time faults, determinism.
use super::common;
use akro_frames::{BaroSample, GpsFix};
use akro_nav::{EkfMode, Outcome, RejectReason};
use common::*;

fn finite(sol: &akro_nav::NavSolution) -> bool {
    sol.pos_ned_m.iter().chain(sol.vel_ned_m_s.iter()).chain(sol.omega_b_rad_s.iter()).all(|v| v.is_finite())
        && sol.q_eb.coords.iter().all(|v| v.is_finite())
        // σ is +∞ while a quantity is unknown (before alignment / first fix), finite after.
        && (!sol.valid.pos_horiz || sol.pos_std_m.iter().all(|v| v.is_finite()))
        && sol.pos_std_m.iter().chain(sol.vel_std_m_s.iter()).chain(sol.att_std_rad.iter()).all(|v| !v.is_nan())
}

#[test]
fn nan_inf_and_absurd_samples_are_rejected_counted_and_never_escape() {
    let mut run = Run::new(vec![Seg::Sway { dur_s: 100.0, rate_amp_rad_s: 0.05, accel_amp_m_s2: 0.2 }], hover_at(10.0, 0.0), 50.0, 21);
    let mut outcomes = vec![];
    let mut max_err = 0.0f64;
    while run.script.t_us < 90_000_000 {
        let (tick, _, sol) = run.step(&mut |t, fr| {
            let k = (t * 50.0).round() as u64;
            if t < 30.0 {
                return;
            }
            match k % 97 {
                // IMU: NaN, ∞, absurd.
                0 => fr.imu.gyro_b_rad_s[0] = f32::NAN,
                1 => fr.imu.accel_b_m_s2[2] = f32::INFINITY,
                2 => fr.imu.gyro_b_rad_s[2] = 1e4,
                // Baro: NaN, absurd.
                3 => fr.baro = Some(BaroSample { pressure_alt_m: f32::NAN, ..Default::default() }),
                4 => fr.baro = Some(BaroSample { pressure_alt_m: 1e6, ..Default::default() }),
                // Mag: NaN, zero field, 10× field.
                5 => fr.mag_b_gauss = Some([f32::NAN, 0.0, 0.4]),
                6 => fr.mag_b_gauss = Some([0.0, 0.0, 0.0]),
                7 => fr.mag_b_gauss = fr.mag_b_gauss.map(|m| m.map(|c| 10.0 * c)),
                // GPS: absurd latitude, far away, absurd speed, no fix.
                8 => fr.gps = Some(GpsFix { fix_type: 3, lat_e7: 1_000_000_000, ..fr.gps.unwrap_or_default() }),
                9 => fr.gps = Some(GpsFix { fix_type: 3, lat_e7: 0, lon_e7: 0, ..fr.gps.unwrap_or_default() }),
                10 => fr.gps = Some(GpsFix { fix_type: 3, vn_cm_s: 30_000, ..fr.gps.unwrap_or_default() }),
                11 => fr.gps = Some(GpsFix { fix_type: 1, ..fr.gps.unwrap_or_default() }),
                _ => {}
            }
        });
        let t = tick.truth.time_us as f64 * 1e-6;
        assert!(finite(&sol), "non-finite solution at {t}");
        if t > 30.0 {
            max_err = max_err.max(error(&sol, &tick.truth).pos.norm());
            outcomes.push(run.ekf.status().last_tick);
        }
    }
    let c = run.ekf.status().counters;
    println!("bad inputs: {c:?}, max position error {max_err:.2} m");
    let n = outcomes.len() as u64 / 97; // occurrences of each kind
    assert!(c.imu_rejected >= 3 * n, "{}", c.imu_rejected);
    assert!(c.baro_bad >= 2 * n && c.mag_bad >= 3 * n && c.gps_bad >= 3 * n && c.gps_no_fix >= n);
    assert!(outcomes.iter().any(|o| o.imu == Outcome::Rejected(RejectReason::NotFinite)));
    assert!(outcomes.iter().any(|o| o.imu == Outcome::Rejected(RejectReason::OutOfRange)));
    assert!(outcomes.iter().any(|o| o.gps_pos == Outcome::Rejected(RejectReason::OutOfRange)));
    assert!(outcomes.iter().any(|o| o.gps_pos == Outcome::Rejected(RejectReason::NoFix)));
    assert!(outcomes.iter().any(|o| o.mag == Outcome::Rejected(RejectReason::NotFinite)));
    assert!(outcomes.iter().any(|o| o.baro == Outcome::Rejected(RejectReason::OutOfRange)));
    assert!(max_err < 3.0, "{max_err}");
    assert!(run.ekf.solution().valid.all());
}

#[test]
fn time_faults_and_gaps_are_handled() {
    let mut run = Run::new(vec![Seg::Hold { dur_s: 30.0 }], hover_at(5.0, 0.0), 50.0, 22);
    for _ in 0..500 {
        run.step(&mut |_, _| {});
    }
    let tick = run.script.next();
    let mut frame = run.sensors.sample(&tick.truth, tick.mean_omega_b, tick.mean_f_b);
    run.ekf.update(&frame, None);
    // The same timestamp again, and an older one: refused.
    let r = run.ekf.update(&frame, None);
    assert_eq!(r.imu, Outcome::Rejected(RejectReason::OutOfRange));
    frame.time_us -= 40_000;
    run.ekf.update(&frame, None);
    assert_eq!(run.ekf.status().counters.time_faults, 2);
    // A 1 s gap: the filter re-aligns.
    frame.time_us += 1_040_000;
    run.ekf.update(&frame, None);
    let st = run.ekf.status();
    assert_eq!(st.counters.imu_gaps, 1);
    assert_eq!(st.mode, EkfMode::Aligning);
    run.ekf.reset();
    assert_eq!(run.ekf.status().counters.ticks, 0);
    assert!(!run.ekf.solution().valid.attitude);
}

/// Prediction at 100–400 Hz: same accuracy class as at 50 Hz.
#[test]
fn works_at_100_to_400_hz() {
    for rate in [100.0, 200.0, 400.0] {
        let segs = vec![Seg::Sway { dur_s: 121.0, rate_amp_rad_s: 0.1, accel_amp_m_s2: 0.5 }];
        let mut run = Run::new(segs, hover_at(10.0, -0.5), rate, 31);
        let (mut ep, mut ea) = (vec![], vec![]);
        while run.script.t_us < 120_000_000 {
            let (tick, _, sol) = run.step(&mut |_, _| {});
            if tick.truth.time_us > 30_000_000 {
                let e = error(&sol, &tick.truth);
                ep.push(e.vel.norm());
                ea.push(e.att.norm());
            }
        }
        println!("{rate} Hz: velocity RMS {:.4} m/s, attitude RMS {:.5} rad", rms(&ep), rms(&ea));
        assert!(rms(&ep) < 0.2 && rms(&ea) < 0.01);
    }
}

/// Alignment in the air: started while flying at 10 m/s, rolling and yawing.
#[test]
fn aligns_in_the_air() {
    let start = Motion {
        pos: V3::new(0.0, 0.0, -30.0),
        vel: V3::new(8.0, 6.0, 0.0),
        q: nalgebra::UnitQuaternion::from_euler_angles(0.1, -0.05, 0.6),
    };
    let segs = vec![Seg::Sway { dur_s: 60.0, rate_amp_rad_s: 0.3, accel_amp_m_s2: 1.0 }];
    let mut run = Run::new(segs, start, 50.0, 41);
    let mut at = vec![];
    while run.script.t_us < 40_000_000 {
        let (tick, _, sol) = run.step(&mut |_, _| {});
        for t in [1_000_000u64, 5_000_000, 20_000_000, 40_000_000] {
            if tick.truth.time_us == t {
                let e = error(&sol, &tick.truth);
                at.push((t / 1_000_000, e.att.norm(), e.heading.abs(), e.vel.norm(), sol.valid.all()));
            }
        }
    }
    println!("in-air alignment (t s, att err, heading err, vel err, valid): {at:?}");
    // Before the first fix the tilt error is bounded by the non-gravitational acceleration
    // during the 0.2 s average (1 m/s² ⇒ ≈ 0.1 rad) and the solution says so (not valid).
    assert!(at[0].1 < 0.25 && !at[0].4, "after 1 s: {:?}", at[0]);
    assert!(at[1].1 < 0.03 && at[1].2 < 0.03 && at[1].4, "after 5 s: {:?}", at[1]);
    assert!(at[3].1 < 0.01 && at[3].2 < 0.02 && at[3].3 < 0.2 && at[3].4, "after 40 s: {:?}", at[3]);
}

#[test]
fn runs_are_deterministic() {
    let go = || {
        let mut run = Run::new(vec![Seg::Sway { dur_s: 30.0, rate_amp_rad_s: 0.1, accel_amp_m_s2: 0.5 }], hover_at(10.0, 0.0), 50.0, 5);
        let mut last = None;
        for _ in 0..1000 {
            last = Some(run.step(&mut |_, _| {}).2);
        }
        last.unwrap()
    };
    assert_eq!(go(), go());
}

/// Telemetry flags follow the filter state (EKF_STATUS_FLAGS / ESTIMATOR_STATUS_FLAGS bits).
#[test]
fn status_flags_follow_the_filter_state() {
    use akro_nav::status::{ekf_flags as kf, estimator_flags as ef};
    let mut run = Run::new(vec![Seg::Sway { dur_s: 80.0, rate_amp_rad_s: 0.05, accel_amp_m_s2: 0.2 }], hover_at(10.0, 0.0), 50.0, 51);
    run.step(&mut |_, _| {});
    let st = run.ekf.status();
    assert_eq!(st.mode, EkfMode::Aligning);
    assert_eq!(st.ekf_flags, kf::UNINITIALIZED);
    let mut seen_const_pos = false;
    let mut glitch_bits = (false, false);
    let mut ratios_at_glitch = [0.0f32; 4];
    while run.script.t_us < 70_000_000 {
        run.step(&mut |t, fr| {
            if let (Some(fix), true) = (fr.gps.as_mut(), (50.0..53.0).contains(&t)) {
                fix.lon_e7 += 2000; // ≈ 15 m east
            }
        });
        let st = run.ekf.status();
        seen_const_pos |= st.mode == EkfMode::AttitudeOnly && st.ekf_flags & kf::CONST_POS_MODE != 0;
        if st.gps_glitch {
            glitch_bits = (st.ekf_flags & kf::GPS_GLITCH != 0, st.estimator_flags & ef::GPS_GLITCH != 0);
            ratios_at_glitch = st.ekf_status_report_variances();
        }
    }
    let st = run.ekf.status();
    let nav = kf::ATTITUDE | kf::VELOCITY_HORIZ | kf::VELOCITY_VERT | kf::POS_HORIZ_REL | kf::POS_HORIZ_ABS | kf::POS_VERT_ABS;
    assert!(seen_const_pos, "before the first fix: constant position mode");
    assert_eq!(st.ekf_flags & nav, nav);
    assert_eq!(st.ekf_flags & (kf::UNINITIALIZED | kf::GPS_GLITCH | kf::CONST_POS_MODE), 0);
    assert_eq!(glitch_bits, (true, true));
    println!("EKF_STATUS_REPORT variances during the glitch {ratios_at_glitch:?}, after {:?}", st.ekf_status_report_variances());
    assert!(ratios_at_glitch[1] > 1.0, "pos_horiz_variance > 1 while the GPS fails its gate");
    assert!(st.ekf_status_report_variances().iter().all(|&v| v < 1.0));
    assert!(st.innovations.gps_pos_var_m2.iter().all(|&v| v > 0.0) && st.innovations.mag_var.iter().all(|&v| v > 0.0));
}

/// The aid is used only on clipped axes and only when it is consistent with the clipped
/// reading (same sign, at least the clip level, finite).
#[test]
fn rate_aid_is_used_only_where_it_is_credible() {
    use akro_nav::RateAid;
    let mut run = Run::new(vec![Seg::Hold { dur_s: 30.0 }], hover_at(10.0, 0.0), 50.0, 81);
    while run.script.t_us < 5_000_000 {
        run.step(&mut |_, _| {});
    }
    let tick = run.script.next();
    let mut frame = run.sensors.sample(&tick.truth, tick.mean_omega_b, tick.mean_f_b);
    let mut feed = |ekf: &mut akro_nav::Ekf, gyro_x: f32, aid: Option<[f64; 3]>| {
        frame.time_us += 20_000;
        frame.gps = None;
        frame.imu.gyro_b_rad_s[0] = gyro_x;
        ekf.update(&frame, aid.map(|a| RateAid { omega_b_rad_s: a }).as_ref());
        let st = ekf.status();
        (st.gyro_clipped, st.gyro_aided, ekf.solution().omega_b_rad_s.x)
    };
    let ekf = &mut run.ekf;
    assert!(!feed(ekf, 0.5, Some([3.0, 0.0, 0.0])).1, "not clipped: aid ignored");
    let (c, a, w) = feed(ekf, 2.12, Some([2.8, 0.0, 0.0]));
    assert!(c && a && (w - 2.8).abs() < 1e-12, "clipped, credible aid used: {w}");
    assert!(!feed(ekf, 2.12, Some([-2.8, 0.0, 0.0])).1, "wrong sign");
    assert!(!feed(ekf, -2.12, Some([-1.0, 0.0, 0.0])).1, "below the clip level");
    assert!(!feed(ekf, 2.12, Some([f64::NAN, 0.0, 0.0])).1, "NaN aid");
    let (c, a, _) = feed(ekf, 2.12, None);
    assert!(c && !a);
    let st = ekf.status();
    assert_eq!((st.counters.gyro_clipped, st.counters.gyro_aided), (5, 1));
    assert!(ekf.solution().pos_ned_m.iter().all(|v| v.is_finite()));
}
