//! Cost of the link per frame, both ends, without I/O: plant encodes a frame bundle (HIL_GPS +
//! HIL_SENSOR + HIL_STATE_QUATERNION), the board link parses and assembles it and encodes the
//! reply, the plant server takes the reply.

use akro_frames::{ActuatorCmd, BaroSample, GpsFix, SensorFrame, TruthState};
use akro_hil::{BoardEvent, BoardLinkConfig, HilBoardLink, HilPlantServer, PlantAction, PlantServerConfig};
use criterion::{criterion_group, criterion_main, Criterion};

fn frame(t: u64, gps: bool) -> SensorFrame {
    let mut f = SensorFrame {
        time_us: t,
        mag_b_gauss: Some([0.21, 0.01, 0.43]),
        baro: Some(BaroSample { abs_pressure_hpa: 955.2, pressure_alt_m: 488.1, temperature_degc: 11.8 }),
        gps: gps.then_some(GpsFix { time_us: t - 100_000, fix_type: 3, lat_e7: 473_977_420, lon_e7: 85_455_940, alt_mm: 488_000, ..Default::default() }),
        ..Default::default()
    };
    f.imu.accel_b_m_s2 = [0.012, -0.031, -9.807];
    f.imu.gyro_b_rad_s = [0.001, -0.002, 0.0005];
    f
}

fn bench(c: &mut Criterion) {
    let truth = TruthState { q_eb: [1.0, 0.0, 0.0, 0.0], lat_deg: 47.397742, lon_deg: 8.545594, alt_msl_m: 490.0, ..Default::default() };
    let mut server = HilPlantServer::new(PlantServerConfig { speedup: 0.0, ..Default::default() }).unwrap();
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut t = 0u64;
    let mut now = 0u64;
    c.bench_function("hil/frame_bundle_plant_to_daemon_and_reply", |b| {
        b.iter(|| {
            now += 10;
            loop {
                match server.poll(now) {
                    PlantAction::Step { .. } => {
                        t += 20_000;
                        let bytes = server.frame_bytes(now, &frame(t, t % 1_000_000 == 0), Some(&TruthState { time_us: t, ..truth })).unwrap();
                        for e in link.on_bytes(now, &bytes) {
                            if let BoardEvent::Frame(_) = e {
                                let r = link.reply(now, &ActuatorCmd { d_col: 0.35, ..Default::default() }, true).unwrap();
                                server.on_bytes(now, &r);
                            }
                        }
                        break; // one frame per iteration
                    }
                    PlantAction::Send(_) => continue,
                    PlantAction::Wait { .. } => break,
                }
            }
        })
    });
    assert!(link.stats().frames_accepted > 100 && link.errors_comm() == 0);
}

criterion_group!(benches, bench);
criterion_main!(benches);
