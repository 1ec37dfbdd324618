//! akrod's integration tests, one module per file, linked into one test binary (one link of
//! the daemon instead of one per file: the suite's compile time).
//! Run one file's tests: `cargo test --release -p akrod --test integration -- link_fuzz::`.

mod common;
mod ardupilot_missions;
mod autopilot;
mod board;
mod ekf_failsafe;
mod ident;
mod link_fuzz;
mod params_runtime;
mod shell_loop;
mod show_mission_file;
mod sim_noise_runtime;
mod state_files;

/// With `autotests = false` a new file here would compile into nothing and its tests would never
/// run: each one must be a module of this binary.
#[test]
fn every_test_file_is_a_module_of_this_binary() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let this = std::fs::read_to_string(dir.join("integration.rs")).unwrap();
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if let Some(m) = name.strip_suffix(".rs").filter(|m| *m != "integration") {
            assert!(this.contains(&format!("\nmod {m};\n")), "tests/{name} is not a module of integration.rs: add `mod {m};`");
        }
    }
}
