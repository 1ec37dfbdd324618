//! GPS latency compensation (fusion at the delayed horizon) and ground alignment.
use super::common;
use akro_nav::{Ekf, EkfConfig, GeoHome};
use common::*;

/// Straight flight at 20 m/s: a fix describes the position 0.1 s old, 2 m behind.
fn along_track_bias(compensate: bool) -> (f64, f64) {
    let segs = vec![
        Seg::Sway { dur_s: 20.0, rate_amp_rad_s: 0.05, accel_amp_m_s2: 0.3 },
        Seg::Accel { dur_s: 8.0, dv_ned: [20.0, 0.0, 0.0] },
        Seg::Hold { dur_s: 60.0 },
    ];
    let mut run = Run::new(segs, hover_at(30.0, 0.0), 50.0, 61);
    if !compensate {
        // A filter told there is no latency, given fixes without a time of validity.
        let p = params();
        let mut cfg = EkfConfig::from_params(&p);
        cfg.gps_latency_s = 0.0;
        run.ekf = Ekf::new(cfg, GeoHome::default());
    }
    let (mut sum, mut n, mut max_abs) = (0.0, 0.0, 0.0f64);
    while run.script.t_us < 88_000_000 {
        let (tick, _, sol) = run.step(&mut |_, fr| {
            if !compensate {
                if let Some(g) = fr.gps.as_mut() {
                    g.time_us = 0;
                }
            }
        });
        if tick.truth.time_us > 40_000_000 {
            let e = error(&sol, &tick.truth).pos.x;
            sum += e;
            n += 1.0;
            max_abs = max_abs.max(e.abs());
        }
    }
    (sum / n, max_abs)
}

#[test]
fn delayed_horizon_fusion_removes_the_latency_lag() {
    let (with, with_max) = along_track_bias(true);
    let (without, _) = along_track_bias(false);
    println!("20 m/s, 0.1 s GPS latency: mean along-track error {with:.3} m compensated (max {with_max:.2}), {without:.3} m uncompensated");
    assert!(with.abs() < 0.3, "compensated bias {with}");
    assert!(without < -1.0, "uncompensated filter lags: {without}");
}

#[test]
fn aligns_on_the_ground_within_a_second() {
    let mut run = Run::new(vec![Seg::Hold { dur_s: 30.0 }], hover_at(0.0, 2.5), 50.0, 71);
    let mut at_1s = None;
    while run.script.t_us < 30_000_000 {
        let (tick, _, sol) = run.step(&mut |_, _| {});
        if tick.truth.time_us == 1_000_000 {
            at_1s = Some(error(&sol, &tick.truth));
        }
    }
    let e1 = at_1s.unwrap();
    let e30 = error(&run.ekf.solution(), &run.script.next().truth);
    println!("ground alignment: after 1 s tilt {:.4} heading {:.4} rad; after 30 s tilt {:.4} heading {:.4} rad",
        e1.att.xy().norm(), e1.heading.abs(), e30.att.xy().norm(), e30.heading.abs());
    assert!(e1.att.xy().norm() < 0.015 && e1.heading.abs() < 0.04);
    assert!(e30.att.xy().norm() < 0.01 && e30.heading.abs() < 0.03);
}
