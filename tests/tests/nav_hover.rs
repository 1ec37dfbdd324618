//! Closed-loop navigation diagnostic: GIVEN the helicopter hovering at 10 m on EKF navigation
//! (sim-plant, default noise) heading north or east, WHEN it holds position for 120 s, THEN the
//! EKF error about its mean is compared per axis with the raw GPS error and with the part of it
//! no GPS/INS filter can see (the receiver's slowly varying bias). A shadow EKF fed with the same
//! frames exposes the filter's internal GPS-bias estimate.
//!
//! Also: on the ground, before takeoff, the vertical estimate must not sit below the ground.

use akro_core::nav::{Ekf, EkfConfig};
use akro_core::CoreCommand;
use akro_lockstep::Sim;
use akro_params::HeliParams;
use std::collections::VecDeque;

/// Per-axis figures of one run [m].
#[derive(Debug, Clone, Copy, Default)]
struct Figures {
    /// EKF position error (estimate − truth) about its mean, N / E.
    ekf_n: f64,
    ekf_e: f64,
    /// Raw GPS error (fix − truth at its time of validity) about its mean, N / E.
    gps_n: f64,
    gps_e: f64,
    /// 20 s centred moving average of the raw GPS error (≈ the receiver's bias) about its mean.
    gps_slow_n: f64,
    gps_slow_e: f64,
    /// True position about its mean, N / E.
    truth_n: f64,
    truth_e: f64,
    /// Height error (estimate − truth, NED z: > 0 is below the ground) while the helicopter
    /// rests on its skids: largest from 1 s after the vertical position became valid, and at
    /// the arming command [m].
    ground_z_err_max: f64,
    ground_z_err_at_arm: f64,
}

fn rms_about_mean(v: &[f64]) -> f64 {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n).sqrt()
}

fn moving_average(v: &[f64], half: usize) -> Vec<f64> {
    (0..v.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(v.len()));
            v[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect()
}

/// Hover 120 s at 10 m, nose at `yaw_rad`. Returns the figures.
fn hover(seed: u64, yaw_rad: f64) -> Figures {
    let mut sim = Sim::new(seed).unwrap();
    let home = sim.home();
    let mut f = Figures::default();
    let mut shadow = Ekf::new(EkfConfig::from_params(&HeliParams::akroheli()), home);

    // Truth history to compare each fix with the truth at its time of validity.
    let mut hist: VecDeque<(u64, [f64; 3])> = VecDeque::new();
    let mut gps_err: Vec<[f64; 2]> = Vec::new();
    let mut ekf_err: Vec<[f64; 2]> = Vec::new();
    let mut truth_pos: Vec<[f64; 2]> = Vec::new();
    let mut bias_est: Vec<[f64; 2]> = Vec::new();

    let mut v_valid = 0u32;
    let v_valid_ticks = &mut v_valid;
    let mut tick = |sim: &mut Sim, rec: bool, f: &mut Figures| {
        let frame = *sim.next_frame_mut();
        shadow.update(&frame, None);
        let t = sim.truth();
        hist.push_back((t.time_us, t.pos_ned_m));
        while hist.len() > 100 {
            hist.pop_front();
        }
        sim.tick();
        let st = sim.status();
        if !rec {
            if st.nav.pos_v_valid && !st.armed {
                let ez = st.nav.pos_ned_m[2] - t.pos_ned_m[2];
                *v_valid_ticks += 1;
                if *v_valid_ticks > 50 {
                    f.ground_z_err_max = f.ground_z_err_max.max(ez.abs());
                }
                f.ground_z_err_at_arm = ez;
                if std::env::var("NAV_HOVER_TRACE").is_ok() {
                    println!("{:.2} z est {:.3} truth {:.3} std {:.3}", sim.time_s(), st.nav.pos_ned_m[2], t.pos_ned_m[2], st.nav.pos_std_m[2]);
                }
            }
            return;
        }
        if let Some(fix) = frame.gps {
            if let Some((_, p)) = hist.iter().find(|(tu, _)| *tu == fix.time_us) {
                let z = home.to_ned(fix.lat_e7 as f64 * 1e-7, fix.lon_e7 as f64 * 1e-7, fix.alt_mm as f64 * 1e-3);
                gps_err.push([z[0] - p[0], z[1] - p[1]]);
            }
        }
        let tr = sim.truth();
        ekf_err.push([st.nav.pos_ned_m[0] - tr.pos_ned_m[0], st.nav.pos_ned_m[1] - tr.pos_ned_m[1]]);
        truth_pos.push([tr.pos_ned_m[0], tr.pos_ned_m[1]]);
        bias_est.push(shadow.sensor_biases().0);
    };

    // On the ground until the pre-arm checks pass, plus 3 s more on the skids.
    let mut n = 0;
    while !sim.status().prearm.all_ok() {
        tick(&mut sim, false, &mut f);
        n += 1;
        assert!(n < 3000, "navigation not ready");
    }
    for _ in 0..150 {
        tick(&mut sim, false, &mut f);
    }
    sim.takeoff(10.0, 40.0).unwrap();
    let p = sim.status().nav.pos_ned_m;
    sim.command(CoreCommand::Reposition { pos_ned_m: [p[0] + 1.0, p[1], -10.0], yaw_rad }).unwrap();
    for _ in 0..1000 {
        tick(&mut sim, false, &mut f);
    }
    for _ in 0..6000 {
        tick(&mut sim, true, &mut f);
    }
    let col = |v: &[[f64; 2]], k: usize| v.iter().map(|x| x[k]).collect::<Vec<_>>();
    f.ekf_n = rms_about_mean(&col(&ekf_err, 0));
    f.ekf_e = rms_about_mean(&col(&ekf_err, 1));
    f.gps_n = rms_about_mean(&col(&gps_err, 0));
    f.gps_e = rms_about_mean(&col(&gps_err, 1));
    f.gps_slow_n = rms_about_mean(&moving_average(&col(&gps_err, 0), 10));
    f.gps_slow_e = rms_about_mean(&moving_average(&col(&gps_err, 1), 10));
    f.truth_n = rms_about_mean(&col(&truth_pos, 0));
    f.truth_e = rms_about_mean(&col(&truth_pos, 1));
    let yaw = sim.status().nav.euler_rad[2];
    println!(
        "seed {seed} yaw {:5.1}°: EKF err N/E {:.3}/{:.3} m | raw GPS {:.3}/{:.3} | GPS 20 s mean {:.3}/{:.3} | truth {:.3}/{:.3} | ground z err max {:.2} m, at arming {:+.2} m | shadow bias est end {:.2?}",
        yaw.to_degrees(),
        f.ekf_n,
        f.ekf_e,
        f.gps_n,
        f.gps_e,
        f.gps_slow_n,
        f.gps_slow_e,
        f.truth_n,
        f.truth_e,
        f.ground_z_err_max,
        f.ground_z_err_at_arm,
        bias_est.last().unwrap()
    );
    f
}

#[test]
fn hover_nav_error_is_isotropic_and_follows_the_gps_bias() {
    let mut all = Vec::new();
    for yaw in [0.0, std::f64::consts::FRAC_PI_2] {
        for seed in [7u64, 8, 9] {
            all.push((seed, yaw, hover(seed, yaw)));
        }
    }
    for (seed, yaw, f) in &all {
        // The EKF cannot see the receiver's slow bias; beyond it, its error must be small:
        // per axis within the slow GPS error plus 0.15 m (≈ 0.8 m white noise averaged).
        for (e, g) in [(f.ekf_n, f.gps_slow_n), (f.ekf_e, f.gps_slow_e)] {
            assert!(e <= g + 0.15, "seed {seed} yaw {yaw}: {f:?}");
        }
        // Issue 4: the EKF horizontal error RMS ≥ 30 % below the raw GPS's.
        let ekf_h = f.ekf_n.hypot(f.ekf_e);
        let gps_h = f.gps_n.hypot(f.gps_e);
        assert!(ekf_h <= 0.7 * gps_h, "seed {seed} yaw {yaw}: {f:?}");
        // On the skids the height follows the barometer (before: 0.64 / 2.17 / 0.00 m below the
        // ground for seeds 7 / 8 / 9, the first GPS fix's vertical error).
        assert!(f.ground_z_err_max < 0.3 && f.ground_z_err_at_arm.abs() < 0.2, "seed {seed}: {f:?}");
    }
}

/// The plant's GPS error is isotropic over many seeds: the east excess of seeds 7–9 is their
/// bias realisation. 200 seeds, 130 s at rest each, fixes after 30 s.
#[test]
fn plant_gps_error_is_isotropic_over_seeds() {
    use akro_frames::TruthState;
    let p = HeliParams::akroheli();
    let home = akro_frames::GeoHome::DEFAULT;
    let (mut slow, mut raw) = ([0.0f64; 2], [0.0f64; 2]);
    let seeds = 200u64;
    for seed in 0..seeds {
        let mut s = sim_plant::sensors::SensorSuite::new(&p, seed, home);
        let (mut en, mut ee) = (Vec::new(), Vec::new());
        for k in 1..=(150 * 50u64) {
            let t = TruthState {
                time_us: 20_000 * k,
                q_eb: [1.0, 0.0, 0.0, 0.0],
                accel_b_m_s2: [0.0, 0.0, -9.81],
                lat_deg: home.lat_deg,
                lon_deg: home.lon_deg,
                alt_msl_m: home.alt_msl_m,
                ..Default::default()
            };
            if let Some(g) = s.sample(&t, [0.0; 3], t.accel_b_m_s2).gps {
                if g.time_us > 30_000_000 {
                    let z = home.to_ned(g.lat_e7 as f64 * 1e-7, g.lon_e7 as f64 * 1e-7, g.alt_mm as f64 * 1e-3);
                    en.push(z[0]);
                    ee.push(z[1]);
                }
            }
        }
        for (k, v) in [en, ee].iter().enumerate() {
            slow[k] += rms_about_mean(&moving_average(v, 10)).powi(2) / seeds as f64;
            raw[k] += rms_about_mean(v).powi(2) / seeds as f64;
        }
    }
    let (slow, raw) = (slow.map(f64::sqrt), raw.map(f64::sqrt));
    println!("{seeds} seeds: GPS error about its mean, 20 s average N/E {:.3}/{:.3} m, raw {:.3}/{:.3} m", slow[0], slow[1], raw[0], raw[1]);
    assert!((slow[0] / slow[1] - 1.0).abs() < 0.1, "{slow:?}");
    assert!((raw[0] / raw[1] - 1.0).abs() < 0.05, "{raw:?}");
}
