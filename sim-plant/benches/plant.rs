//! Plant steps per second at the default 500 Hz integration rate with all sensors.
//! Target: ≥ 2 000 000 RK4 plant steps/s (a 4-minute mission, 120 000 steps, in ≤ 60 ms).

use akro_frames::ActuatorCmd;
use akro_params::HeliParams;
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use sim_plant::{InitialState, Plant, SimConfig};

fn hovering_plant() -> (Plant, ActuatorCmd) {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    let trim = plant.hover_trim(false).unwrap();
    plant.set_state(&InitialState { pos_ned_m: [0.0, 0.0, -30.0], ..Default::default() }).unwrap();
    (plant, trim.cmd)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant");
    // One 50 Hz frame = 10 RK4 steps + one sensor sample; throughput counted in RK4 steps.
    g.throughput(Throughput::Elements(10));
    let (mut plant, trim) = hovering_plant();
    let mut k = 0u32;
    g.bench_function("frame_20ms_10_rk4_steps_with_sensors", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            // A small cyclic/collective wobble keeps every term of the model active.
            let s = ((k % 100) as f32 * 0.0628).sin();
            let cmd = ActuatorCmd { d_lat: 0.05 * s, d_lon: -0.05 * s, d_col: trim.d_col + 0.02 * s, d_yaw: 0.05 * s, motor: None };
            black_box(plant.step(black_box(&cmd), 0.02).unwrap())
        })
    });
    // Resting on the ground: the contact model is evaluated in every stage.
    let p = HeliParams::akroheli();
    let mut ground = Plant::new(&p, SimConfig::default()).unwrap();
    g.bench_function("frame_20ms_on_ground", |b| b.iter(|| black_box(ground.step(&ActuatorCmd::default(), 0.02).unwrap())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
