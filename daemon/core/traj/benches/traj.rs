//! Benchmarks: compiling the demo show (`demo::show_mission`, every maneuver type) with the
//! airframe's cruise speed limit in the envelope (as the flight core compiles) and without it
//! (the compile computes it), the cruise speed limit alone, and one 50 Hz generator step.
use akro_params::HeliParams;
use akro_traj::*;
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let p = HeliParams::akroheli();
    let env = Envelope::default().with_cruise_limit(&p);
    let env_cold = Envelope::default();
    let items = demo::show_mission();
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    let traj = compile(&items, &start, &p, &env).expect("show mission compiles");
    println!("show mission: {} nodes, {:.1} s", traj.nodes.len(), traj.duration_s());
    c.bench_function("compile_show_mission", |b| b.iter(|| compile(black_box(&items), &start, &p, &env).unwrap()));
    // Without the limit in the envelope the show's first DO_CHANGE_SPEED computes it.
    c.bench_function("compile_show_mission_cold", |b| b.iter(|| compile(black_box(&items), &start, &p, &env_cold).unwrap()));
    c.bench_function("cruise_speed_limit", |b| b.iter(|| cruise_speed_limit_m_s(black_box(&p), &env_cold)));
    let mut g = TrajectoryGenerator::new(traj.clone(), 0.02);
    let mut pos = traj.start_pos_ned_m;
    let mut vel = [0.0; 3];
    c.bench_function("generator_step_50hz", |b| {
        b.iter(|| {
            if g.finished() {
                g = TrajectoryGenerator::new(traj.clone(), 0.02);
            }
            let r = g.step(black_box(pos), black_box(vel));
            pos = r.pos_ned_m;
            vel = r.vel_ned_m_s;
            r
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
