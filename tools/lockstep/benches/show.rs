//! The whole show mission in lockstep (plant at 500 Hz + flight core at 50 Hz), from the ground
//! to the final hover: wall time per run (target: ≥ 1000× real time).

use akro_lockstep::{show_mission, Sim, SimOptions};
use criterion::{criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("lockstep");
    g.sample_size(10);
    g.bench_function("show_mission", |b| {
        b.iter(|| {
            let mut o = SimOptions::new(51);
            o.trace_every = 0;
            let mut sim = Sim::with(o).unwrap();
            sim.fly_mission(show_mission(), 900.0).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
