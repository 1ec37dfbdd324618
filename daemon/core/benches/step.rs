//! One flight-core step (EKF + trajectory generator + guidance + attitude/heave control) while
//! flying a mission leg at 10 m/s, sensor frames from the simulated plant.

use akro_core::traj::{cmd, frame, MissionItem};
use akro_core::{ControllerSet, CoreCommand, CoreConfig, FlightCore, FlightMode};
use akro_frames::SensorFrame;
use akro_params::HeliParams;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sim_plant::{Plant, SimConfig};

fn flying_core() -> (FlightCore, Vec<SensorFrame>) {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    let mut core = FlightCore::new(
        CoreConfig::default(),
        &p,
        ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap(),
    )
    .unwrap();
    let mut c = Default::default();
    let step = |core: &mut FlightCore, plant: &mut Plant, c: &mut akro_frames::ActuatorCmd| {
        let f = plant.step(c, 0.02).unwrap();
        *c = core.step(&f);
        f
    };
    for _ in 0..1000 {
        step(&mut core, &mut plant, &mut c);
    }
    let item = |seq, command, params, pos| MissionItem {
        seq,
        command,
        frame: frame::LOCAL_NED,
        params,
        pos_ned_m: pos,
        autocontinue: true,
    };
    let m = vec![
        item(0, cmd::NAV_TAKEOFF, [0.0, 0.0, 0.0, f32::NAN], [f64::NAN, f64::NAN, -10.0]),
        MissionItem {
            frame: frame::MISSION,
            ..item(1, cmd::DO_CHANGE_SPEED, [0.0, 10.0, -1.0, 0.0], [f64::NAN; 3])
        },
        item(2, cmd::NAV_WAYPOINT, [0.0, 0.0, 0.0, f32::NAN], [1200.0, 0.0, -10.0]),
    ];
    core.command(CoreCommand::LoadMissionItems(m)).unwrap();
    core.command(CoreCommand::SetMode(FlightMode::Auto)).unwrap();
    core.command(CoreCommand::Arm).unwrap();
    // fly to cruise, then record frames for replay
    for _ in 0..2500 {
        step(&mut core, &mut plant, &mut c);
    }
    let frames: Vec<SensorFrame> = (0..1000).map(|_| step(&mut core, &mut plant, &mut c)).collect();
    (core, frames)
}

fn bench(c: &mut Criterion) {
    let (mut core, frames) = flying_core();
    let mut i = 0usize;
    let mut t = frames.last().unwrap().time_us;
    c.bench_function("core_step_cruise_10m_s", |b| {
        b.iter(|| {
            // replay recorded frames with advancing timestamps (the core ignores old frames)
            let mut f = frames[i % frames.len()];
            t += 20_000;
            f.time_us = t;
            i += 1;
            black_box(core.step(black_box(&f)))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
