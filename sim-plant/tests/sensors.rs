//! Sensor models against the parameters: saturation, rates, noise statistics, determinism.

use akro_frames::TruthState;
use akro_params::HeliParams;
use sim_plant::sensors::SensorSuite;
use akro_frames::GeoHome;

fn truth_at(t_us: u64, home: &GeoHome) -> TruthState {
    let (lat, lon, alt) = home.to_geo([0.0; 3]);
    TruthState {
        time_us: t_us,
        q_eb: [1.0, 0.0, 0.0, 0.0],
        accel_b_m_s2: [0.0, 0.0, -9.80665],
        lat_deg: lat,
        lon_deg: lon,
        alt_msl_m: alt,
        ..Default::default()
    }
}

const DT_US: u64 = 20_000;

#[test]
fn gyro_clips_at_2_12_rad_s_and_accel_at_10_g() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let mut s = SensorSuite::new(&p, 3, home);
    let truth = truth_at(0, &home);
    let f = s.sample(&truth, [5.0, -3.0, 2.0], [0.0, 0.0, -200.0]);
    assert_eq!(f.imu.gyro_b_rad_s[0], 2.12f32);
    assert_eq!(f.imu.gyro_b_rad_s[1], -2.12f32);
    assert!(f.imu.gyro_b_rad_s[2] < 2.12 && f.imu.gyro_b_rad_s[2] > 1.9);
    assert_eq!(f.imu.accel_b_m_s2[2], -98.0665f32);
    assert!(f.mag_b_gauss.is_some() && f.baro.is_some());
}

#[test]
fn gps_rate_latency_and_noise_match_params() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let mut s = SensorSuite::new(&p, 11, home);
    let n_samples = 4000 * 50; // 4000 s at 50 Hz
    let mut fixes = Vec::new();
    for k in 0..n_samples {
        let t = k as u64 * DT_US;
        let f = s.sample(&truth_at(t, &home), [0.0; 3], [0.0, 0.0, -9.80665]);
        if let Some(g) = f.gps {
            // Latency: the fix describes the state 0.1 s before delivery.
            assert_eq!(t - g.time_us, 100_000);
            assert_eq!(g.fix_type, 3);
            fixes.push(g);
        }
    }
    // 1 Hz: one fix per second (the first one is delivered at 0.1 s).
    assert_eq!(fixes.len(), 4000);
    assert!(fixes.windows(2).all(|w| w[1].time_us - w[0].time_us == 1_000_000));
    let ned: Vec<[f64; 3]> = fixes
        .iter()
        .map(|g| home.to_ned(g.lat_e7 as f64 * 1e-7, g.lon_e7 as f64 * 1e-7, g.alt_mm as f64 * 1e-3))
        .collect();
    // Consecutive differences remove the slow Gauss-Markov bias: std(Δ)/√2 = white σ.
    let std_diff = |i: usize| {
        let d: Vec<f64> = ned.windows(2).map(|w| w[1][i] - w[0][i]).collect();
        let m = d.iter().sum::<f64>() / d.len() as f64;
        (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (d.len() - 1) as f64 / 2.0).sqrt()
    };
    let (sn, se, sd) = (std_diff(0), std_diff(1), std_diff(2));
    println!("GPS white noise σ: north {sn:.3} east {se:.3} down {sd:.3} m");
    for (got, want) in [(sn, p.sensors.gps_h_noise_m), (se, p.sensors.gps_h_noise_m), (sd, p.sensors.gps_v_noise_m)] {
        assert!((got / want - 1.0).abs() < 0.10, "σ {got} vs {want}");
    }
    // Total horizontal error: white ⊕ bias = √(0.8² + 0.7²) = 1.06 m (bias is slow: 20 % tolerance).
    let total = (ned.iter().map(|x| x[0] * x[0]).sum::<f64>() / ned.len() as f64).sqrt();
    let want = p.sensors.gps_h_noise_m.hypot(p.sensors.gps_h_bias_m);
    println!("GPS total north error σ {total:.3} m (expect {want:.3})");
    assert!((total / want - 1.0).abs() < 0.2);
    let vel: Vec<f64> = fixes.iter().map(|g| g.vn_cm_s as f64 * 0.01).collect();
    let sv = (vel.iter().map(|v| v * v).sum::<f64>() / vel.len() as f64).sqrt();
    assert!((sv / p.sensors.gps_vel_noise_m_s - 1.0).abs() < 0.10, "velocity σ {sv}");
}

#[test]
fn gps_steps_after_aerobatics_and_recovers() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let mut s = SensorSuite::new(&p, 5, home);
    let mut t = 0;
    for _ in 0..50 {
        s.sample(&truth_at(t, &home), [0.0; 3], [0.0, 0.0, -9.8]);
        t += DT_US;
    }
    assert_eq!(s.gps_aero_offset_m(), [0.0, 0.0]);
    // Two seconds of a 3 rad/s loop (above gps_aero_rate_rad_s = 1.5): one step of 5–10 m.
    for _ in 0..100 {
        s.sample(&truth_at(t, &home), [0.0, 3.0, 0.0], [0.0, 0.0, -9.8]);
        t += DT_US;
    }
    let step = s.gps_aero_offset_m()[0].hypot(s.gps_aero_offset_m()[1]);
    assert!((4.5..10.0).contains(&step), "step {step} m");
    // After one recovery time constant (20 s) it decayed to 1/e.
    for _ in 0..(20 * 50) {
        s.sample(&truth_at(t, &home), [0.0; 3], [0.0, 0.0, -9.8]);
        t += DT_US;
    }
    let later = s.gps_aero_offset_m()[0].hypot(s.gps_aero_offset_m()[1]);
    assert!((later / step - (-1.0f64).exp()).abs() < 0.01, "{later} vs {step}");
}

#[test]
fn same_seed_is_bit_identical_other_seed_differs() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let run = |seed| {
        let mut s = SensorSuite::new(&p, seed, home);
        (0..300u64).map(|k| s.sample(&truth_at(k * DT_US, &home), [0.1, 0.0, 0.0], [0.0, 0.0, -9.8])).collect::<Vec<_>>()
    };
    let (a, b, c) = (run(1), run(1), run(2));
    assert_eq!(a, b);
    assert_ne!(a[0].imu, c[0].imu);
    assert!(a[155].gps.is_some());
    assert_ne!(a[155].gps, c[155].gps);
}

#[test]
fn imu_noise_and_mag_field_statistics() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let mut s = SensorSuite::new(&p, 9, home);
    let n = 20_000;
    let (mut g, mut g2, mut mz) = (0.0, 0.0, 0.0);
    let mut prev = None;
    let mut d2 = 0.0;
    for k in 0..n {
        let f = s.sample(&truth_at(k * DT_US, &home), [0.0; 3], [0.0, 0.0, -9.80665]);
        let x = f.imu.gyro_b_rad_s[0] as f64;
        g += x;
        g2 += x * x;
        if let Some(px) = prev {
            d2 += (x - px) * (x - px);
        }
        prev = Some(x);
        mz += f.mag_b_gauss.unwrap()[2] as f64;
    }
    // The mean over 400 s is the turn-on bias (σ 0.01 rad/s) plus noise: it must not be zero.
    let mean = g / n as f64;
    assert!(mean.abs() > 1e-5 && (g2 / n as f64 - mean * mean).sqrt() < 0.01);
    // White part from successive differences (the bias moves only 1e-4·√0.02 per sample).
    let white = (d2 / (n - 1) as f64 / 2.0).sqrt();
    assert!((white / p.sensors.gyro_noise_rad_s - 1.0).abs() < 0.05, "gyro σ {white}");
    // Level, north: mag z = B·sin(inclination) = 0.48·sin 63.5° = 0.4296 G.
    let want = p.sensors.mag_field_gauss * p.sensors.mag_inclination_deg.to_radians().sin();
    assert!((mz / n as f64 - want).abs() < 1e-3);
}

#[test]
fn baro_noise_and_altitude_match_params() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let mut s = SensorSuite::new(&p, 21, home);
    let n = 20_000;
    let mut d2 = 0.0;
    let mut prev: Option<f64> = None;
    let mut mean = 0.0;
    for k in 0..n {
        let f = s.sample(&truth_at(k * DT_US, &home), [0.0; 3], [0.0, 0.0, -9.8]);
        let b = f.baro.unwrap();
        let alt = b.pressure_alt_m as f64;
        // Pressure and pressure altitude agree (ISA): 488 m ⇔ ≈ 955 hPa.
        assert!((sim_plant::atmosphere::pressure_altitude_m(b.abs_pressure_hpa as f64 * 100.0) - alt).abs() < 0.5);
        if let Some(pa) = prev {
            d2 += (alt - pa) * (alt - pa);
        }
        prev = Some(alt);
        mean += alt;
    }
    let white = (d2 / (n - 1) as f64 / 2.0).sqrt();
    println!("baro white σ {white:.3} m, mean {:.2} m, drift now {:.3} m", mean / n as f64, s.baro_drift_m());
    assert!((white / p.sensors.baro_noise_m - 1.0).abs() < 0.05);
    assert!((mean / n as f64 - 488.0).abs() < 1.0);
    assert!(s.baro_drift_m() != 0.0);
}
