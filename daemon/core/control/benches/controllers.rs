//! Cost of running the controllers each control tick and of loading a controller file at start.

use akro_control::ControllerSet;
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn bench(c: &mut Criterion) {
    let mut set = ControllerSet::shipped(50).unwrap();
    c.bench_function("roll_step_into", |b| {
        let roll = &mut set.get_mut("roll").unwrap().ss;
        let mut y = [0.0];
        b.iter(|| roll.step_into(black_box(&[0.01, -0.02]), &mut y).unwrap());
    });
    c.bench_function("all_nine_loops_one_tick", |b| {
        let mut y = [0.0];
        let names = akro_control::LOOP_NAMES;
        b.iter(|| {
            for n in names {
                let ss = &mut set.get_mut(n).unwrap().ss;
                let u = [0.01, -0.02];
                ss.step_into(black_box(&u[..ss.n_inputs()]), &mut y).unwrap();
            }
        });
    });
    c.bench_function("load_controllers_50hz", |b| b.iter(|| ControllerSet::from_toml_str(black_box(ControllerSet::SHIPPED_50HZ)).unwrap()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
