//! Cost of one EKF tick at 50 Hz: strapdown prediction + baro + magnetometer every tick, GPS
//! position/velocity once a second (the sensor mix of the plant's SensorSuite).
use akro_frames::{SensorFrame, TruthState};
use akro_nav::{Ekf, EkfConfig, GeoHome};
use akro_params::{HeliParams, G_M_S2};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sim_plant::sensors::SensorSuite;

const N: usize = 500;
const DT_US: u64 = 20_000;

/// 10 s of frames of a helicopter hovering still at 10 m.
fn frames(p: &HeliParams) -> Vec<SensorFrame> {
    let home = GeoHome::default();
    let mut s = SensorSuite::new(p, 1, home);
    (1..=N as u64)
        .map(|k| {
            let (lat, lon, alt) = home.to_geo([0.0, 0.0, -10.0]);
            let t = TruthState {
                time_us: k * DT_US,
                pos_ned_m: [0.0, 0.0, -10.0],
                q_eb: [1.0, 0.0, 0.0, 0.0],
                accel_b_m_s2: [0.0, 0.0, -G_M_S2],
                lat_deg: lat,
                lon_deg: lon,
                alt_msl_m: alt,
                ..Default::default()
            };
            s.sample(&t, [0.0; 3], [0.0, 0.0, -G_M_S2])
        })
        .collect()
}

/// Replays the frames cyclically with advancing time (the hover is still, so it is consistent).
struct Feeder {
    frames: Vec<SensorFrame>,
    k: usize,
}

impl Feeder {
    fn next(&mut self) -> SensorFrame {
        let mut f = self.frames[self.k % N];
        let shift = (self.k / N) as u64 * N as u64 * DT_US;
        f.time_us += shift;
        if let Some(g) = f.gps.as_mut() {
            g.time_us += shift;
        }
        self.k += 1;
        f
    }
}

fn bench(c: &mut Criterion) {
    let p = HeliParams::akroheli();
    let mut feed = Feeder { frames: frames(&p), k: 0 };
    let mut ekf = Ekf::new(EkfConfig::from_params(&p), GeoHome::DEFAULT);
    for _ in 0..3 * N {
        ekf.update(&feed.next(), None);
    }
    assert!(ekf.solution().valid.all());
    c.bench_function("ekf tick (50 Hz mix: IMU+baro+mag, GPS 1 Hz)", |b| {
        b.iter(|| {
            let f = feed.next();
            black_box(ekf.update(black_box(&f), None));
        })
    });
    c.bench_function("ekf predict only (IMU)", |b| {
        b.iter(|| {
            let mut f = feed.next();
            f.gps = None;
            f.baro = None;
            f.mag_b_gauss = None;
            black_box(ekf.update(black_box(&f), None));
        })
    });
    c.bench_function("ekf solution()", |b| b.iter(|| black_box(ekf.solution())));
}

criterion_group!(benches, bench);
criterion_main!(benches);
