//! Changing the sensor noise of a running suite (akrod's SIM_* parameters): the new levels
//! apply from the next sample, deterministically, and bad levels are refused.

use akro_frames::TruthState;
use akro_params::HeliParams;
use sim_plant::sensors::{SensorNoise, SensorSuite};
use akro_frames::GeoHome;

const DT_US: u64 = 20_000;

fn truth_at(t_us: u64, home: &GeoHome) -> TruthState {
    let (lat, lon, alt) = home.to_geo([0.0; 3]);
    TruthState { time_us: t_us, q_eb: [1.0, 0.0, 0.0, 0.0], accel_b_m_s2: [0.0, 0.0, -9.80665], lat_deg: lat, lon_deg: lon, alt_msl_m: alt, ..Default::default() }
}

/// North positions of the GPS fixes and gyro x samples between two sample indices.
fn run(s: &mut SensorSuite, home: &GeoHome, k0: u64, k1: u64) -> (Vec<f64>, Vec<f64>) {
    let (mut north, mut gyro) = (Vec::new(), Vec::new());
    for k in k0..k1 {
        let f = s.sample(&truth_at(k * DT_US, home), [0.0; 3], [0.0, 0.0, -9.80665]);
        gyro.push(f.imu.gyro_b_rad_s[0] as f64);
        if let Some(g) = f.gps {
            north.push(home.to_ned(g.lat_e7 as f64 * 1e-7, g.lon_e7 as f64 * 1e-7, g.alt_mm as f64 * 1e-3)[0]);
        }
    }
    (north, gyro)
}

/// Standard deviation of first differences / √2: the white part, free of the slow bias.
fn white_sigma(x: &[f64]) -> f64 {
    let d: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let m = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt() / 2f64.sqrt()
}

#[test]
fn new_levels_apply_from_the_next_sample() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let mut s = SensorSuite::new(&p, 7, home);
    let start = s.noise();
    assert_eq!(start.gps_h_noise_m, p.sensors.gps_h_noise_m);
    assert_eq!(start.gyro_noise_rad_s, p.sensors.gyro_noise_rad_s);
    // 1000 s at the shipped levels (1 Hz GPS: 1000 fixes), then 1000 s at 5 m / 0.03 rad/s.
    let (n0, g0) = run(&mut s, &home, 0, 50_000);
    let louder = SensorNoise { gps_h_noise_m: 5.0, gyro_noise_rad_s: 0.03, ..start };
    s.set_noise(&louder).unwrap();
    assert_eq!(s.noise(), louder);
    let (n1, g1) = run(&mut s, &home, 50_000, 100_000);
    let (sg0, sg1) = (white_sigma(&n0), white_sigma(&n1));
    // The GPS white part follows the parameter (the 0.7 m bias decorrelates slowly: τ 60 s).
    assert!((sg0 - 0.8).abs() < 0.15, "GPS white σ before {sg0:.3} m");
    assert!((sg1 - 5.0).abs() < 0.5, "GPS white σ after {sg1:.3} m");
    let (gg0, gg1) = (white_sigma(&g0), white_sigma(&g1));
    assert!((gg0 - 0.003).abs() < 0.0005, "gyro σ before {gg0}");
    assert!((gg1 - 0.03).abs() < 0.002, "gyro σ after {gg1}");
}

#[test]
fn same_changes_at_the_same_times_give_the_same_frames() {
    let p = HeliParams::akroheli();
    let home = GeoHome::default();
    let frames = |change_at: u64| {
        let mut s = SensorSuite::new(&p, 3, home);
        let mut out = Vec::new();
        for k in 0..2_000u64 {
            if k == change_at {
                s.set_noise(&SensorNoise { gps_h_noise_m: 5.0, gps_h_bias_m: 2.0, baro_noise_m: 1.0, accel_noise_m_s2: 0.2, gyro_noise_rad_s: 0.01, gps_type: Default::default() }).unwrap();
            }
            out.push(s.sample(&truth_at(k * DT_US, &home), [0.0; 3], [0.0, 0.0, -9.80665]));
        }
        out
    };
    let (a, b, c) = (frames(1_000), frames(1_000), frames(1_001));
    assert_eq!(a, b, "bit-identical");
    assert_eq!(a[..1_000], c[..1_000], "nothing changes before the change");
    assert_ne!(a[1_000], c[1_000], "the new level applies at the next sample");
}

#[test]
fn bad_levels_are_refused_and_change_nothing() {
    let p = HeliParams::akroheli();
    let mut s = SensorSuite::new(&p, 1, GeoHome::default());
    let before = s.noise();
    for bad in [f64::NAN, -0.1, f64::INFINITY] {
        let e = s.set_noise(&SensorNoise { baro_noise_m: bad, ..before }).unwrap_err();
        assert!(e.to_string().contains("baro_noise_m"), "{e}");
        assert_eq!(s.noise(), before);
    }
    // Bias σ 0 → 0.7 m: the bias starts at 0 and grows (no division by the old σ).
    s.set_noise(&SensorNoise { gps_h_bias_m: 0.0, ..before }).unwrap();
    s.set_noise(&SensorNoise { gps_h_bias_m: 0.7, ..before }).unwrap();
    assert_eq!(s.noise().gps_h_bias_m, 0.7);
}
