//! Acceptance: 10 minutes of hover with the default sensor noise of the plant's SensorSuite.
//!
//! The GPS error is white noise (σ 0.8 m) plus a Gauss-Markov bias (σ 0.7 m, τ 120 s). No
//! sensor observes that bias, so the best any filter can do is remove the white part: the
//! expected floor of the RMS ratio EKF/GPS is √(0.7²/(0.7² + 0.8²)) = 0.66. Over one 10-minute
//! run (5 correlation times) the realised bias varies a lot, so the "30 % below the raw GPS"
//! criterion is asserted on the error pooled over 8 seeds, and each seed is reported.
use super::common;
use common::*;

struct HoverFigures {
    ekf_h_sq: f64,
    gps_h_sq: f64,
    n_ekf: usize,
    n_gps: usize,
    vel_rms: f64,
    att_rms: f64,
    yaw_rms: f64,
}

fn hover(seed: u64) -> HoverFigures {
    let dur = 600.0;
    let segs = vec![Seg::Sway { dur_s: dur + 1.0, rate_amp_rad_s: 0.05, accel_amp_m_s2: 0.2 }];
    let mut run = Run::new(segs, hover_at(10.0, 0.4), 50.0, seed);
    let home = *run.ekf.home();
    let mut truth_hist: Vec<(u64, [f64; 3])> = Vec::new();
    let (mut eh, mut ev, mut ea, mut eyaw, mut gps_h) = (vec![], vec![], vec![], vec![], vec![]);
    let settle_s = 30.0;
    while run.script.t_us < (dur * 1e6) as u64 {
        let (tick, frame, sol) = run.step(&mut |_, _| {});
        let t = tick.truth.time_us as f64 * 1e-6;
        truth_hist.push((tick.truth.time_us, tick.truth.pos_ned_m));
        if let Some(fix) = frame.gps {
            let z = home.to_ned(fix.lat_e7 as f64 * 1e-7, fix.lon_e7 as f64 * 1e-7, fix.alt_mm as f64 * 1e-3);
            let tp = truth_hist.iter().rev().find(|(ts, _)| *ts <= fix.time_us).unwrap().1;
            if t > settle_s {
                gps_h.push(((z[0] - tp[0]).powi(2) + (z[1] - tp[1]).powi(2)).sqrt());
            }
        }
        if t > settle_s {
            let e = error(&sol, &tick.truth);
            eh.push(e.pos.xy().norm());
            ev.push(e.vel.norm());
            ea.push(e.att.xy().norm());
            eyaw.push(e.heading);
            assert!(sol.valid.all(), "invalid at {t}: {:?}", sol.valid);
        }
    }
    let st = run.ekf.status();
    assert!(st.counters.gps_fused >= 590);
    assert!(st.counters.gps_pos_gated < 6, "{} GPS fixes gated in a clean hover", st.counters.gps_pos_gated);
    HoverFigures {
        ekf_h_sq: eh.iter().map(|x| x * x).sum(),
        gps_h_sq: gps_h.iter().map(|x| x * x).sum(),
        n_ekf: eh.len(),
        n_gps: gps_h.len(),
        vel_rms: rms(&ev),
        att_rms: rms(&ea),
        yaw_rms: rms(&eyaw),
    }
}

#[test]
fn hover_ten_minutes_beats_raw_gps_and_meets_accuracy() {
    let (mut se, mut sg, mut ne, mut ng) = (0.0, 0.0, 0, 0);
    for seed in 1..=8u64 {
        let f = hover(seed);
        let (rh, rg) = ((f.ekf_h_sq / f.n_ekf as f64).sqrt(), (f.gps_h_sq / f.n_gps as f64).sqrt());
        println!(
            "seed {seed}: horiz RMS EKF {rh:.3} m vs raw GPS {rg:.3} m (ratio {:.3}); vel RMS {:.4} m/s, tilt RMS {:.5} rad, heading RMS {:.5} rad",
            rh / rg, f.vel_rms, f.att_rms, f.yaw_rms
        );
        assert!(f.vel_rms <= 0.2, "velocity RMS {}", f.vel_rms);
        assert!(f.att_rms <= 0.01, "attitude RMS {}", f.att_rms);
        assert!(f.yaw_rms <= 0.03, "heading RMS {}", f.yaw_rms);
        // Never worse than the raw GPS, whatever the realised bias.
        assert!(rh < 0.9 * rg, "seed {seed}: {rh} vs {rg}");
        (se, sg, ne, ng) = (se + f.ekf_h_sq, sg + f.gps_h_sq, ne + f.n_ekf, ng + f.n_gps);
    }
    let (rh, rg) = ((se / ne as f64).sqrt(), (sg / ng as f64).sqrt());
    println!("pooled over 8 × 10 min: horiz RMS EKF {rh:.3} m vs raw GPS {rg:.3} m ({:.0} % lower; floor ≈ 34 %)", 100.0 * (1.0 - rh / rg));
    assert!(rh <= 0.7 * rg, "horizontal RMS {rh} not 30 % below GPS {rg}");
}
