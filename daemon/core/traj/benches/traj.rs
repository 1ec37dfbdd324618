//! Benchmarks: compiling the demo show (`demo::show_mission`, every maneuver type), the cruise
//! speed limit the compiler keeps per airframe, and one 50 Hz generator step.
use akro_params::HeliParams;
use akro_traj::*;
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let p = HeliParams::akroheli();
    let env = Envelope::default();
    let items = demo::show_mission();
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    let traj = compile(&items, &start, &p, &env).expect("show mission compiles");
    println!("show mission: {} nodes, {:.1} s", traj.nodes.len(), traj.duration_s());
    c.bench_function("compile_show_mission", |b| b.iter(|| compile(black_box(&items), &start, &p, &env).unwrap()));
    // The cruise speed limit that every DO_CHANGE_SPEED checks against is kept per airframe and
    // envelope: a process's first compile costs this on top of `compile_show_mission`.
    c.bench_function("cruise_speed_limit_uncached", |b| b.iter(|| cruise_speed_limit_uncached_m_s(black_box(&p), &env)));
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
