//! The stable smoke run of every fuzz target (scripts/test.sh runs it with the workspace tests):
//! each target's body over its committed corpus (fuzz/corpus/<target>/: seeds and regression
//! inputs), then over pseudo-random mutations of it from a fixed-seed PRNG (`akro_fuzz::mutate`),
//! so a run is reproducible. `AKRO_FUZZ_SMOKE_N=<n>` changes the number of mutated inputs per
//! target (default below; the command target's share is smaller, as one input flies the
//! simulation for up to two minutes).

use rand::SeedableRng;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Instant;

const DEFAULT_N: usize = 10_000;

fn corpus(name: &str) -> Vec<(String, Vec<u8>)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus").join(name);
    let mut out: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    out.sort();
    assert!(!out.is_empty(), "{}: empty corpus", dir.display());
    out
}

fn run(name: &str, n: usize) {
    let body = akro_fuzz::target(name).unwrap();
    let files = corpus(name);
    let t0 = Instant::now();
    for (f, bytes) in &files {
        if catch_unwind(AssertUnwindSafe(|| body(bytes))).is_err() {
            panic!("{name}: corpus file {f} fails");
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0xA4C0 ^ name.len() as u64);
    for i in 0..n {
        let a = &files[i % files.len()].1;
        let b = &files[(i / files.len() + 1) % files.len()].1;
        let input = akro_fuzz::mutate(a, b, &mut rng);
        if catch_unwind(AssertUnwindSafe(|| body(&input))).is_err() {
            let path = std::env::temp_dir().join(format!("akro-fuzz-{name}-{i}.bin"));
            std::fs::write(&path, &input).unwrap();
            panic!("{name}: mutated input {i} fails (written to {}; replay it with the cargo-fuzz target or akro_fuzz::target)", path.display());
        }
    }
    eprintln!("{name}: {} corpus files + {n} mutations in {:.1} s", files.len(), t0.elapsed().as_secs_f64());
}

fn n() -> usize {
    std::env::var("AKRO_FUZZ_SMOKE_N").ok().and_then(|s| s.parse().ok()).unwrap_or(DEFAULT_N)
}

/// One `#[test]` per target: `name => share of n()`.
macro_rules! smoke {
    ($($name:ident => $n:expr;)*) => { $( #[test] fn $name() { run(stringify!($name), $n); } )* };
}

smoke! {
    framer => n();
    hil_codec => n();
    mission => n();
    params => n();
    commands => n() / 100;
    commands_fake => n();
    wpl => n();
    params_toml => n();
    controllers_toml => n();
    heli_toml => n();
}

/// The committed seeds are the ones `write-seeds` makes (a change to a message or a file shows).
/// Not hil_codec's: those are frames of the simulated plant, floating point from this machine.
#[test]
fn committed_seeds_are_current() {
    for (name, _) in akro_fuzz::TARGETS.iter().filter(|(n, _)| *n != "hil_codec") {
        let committed = corpus(name);
        for (file, bytes) in akro_fuzz::seeds(name) {
            let c = committed.iter().find(|(f, _)| *f == file).unwrap_or_else(|| panic!("{name}/{file} not committed: run write-seeds"));
            assert!(c.1 == bytes, "{name}/{file} differs from its generator: run `cargo run --release -p akro-fuzz --bin write-seeds`");
        }
    }
}

/// The command seeds fly: the hover seed leaves the helicopter armed in the air (so mutations of
/// it fuzz commands in flight, not only on the ground).
#[test]
fn hover_seed_reaches_the_air() {
    let seed = akro_fuzz::seeds("commands").into_iter().find(|(f, _)| f == "hover").unwrap().1;
    let mut d = akro_fuzz::SimDaemon::new(7);
    akro_fuzz::drive_commands(&seed, &mut d);
    let st = akrod::vehicle::Vehicle::status(&d.v);
    assert!(st.armed, "not armed after the hover seed");
    assert!(st.nav.pos_ned_m[2] < -5.0, "altitude {:.1} m after the hover seed", -st.nav.pos_ned_m[2]);
}
