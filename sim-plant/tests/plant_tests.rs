//! This crate's integration tests, one module per file, linked into one test binary (one link
//! instead of one per file: the suite's compile time).
//! Run one file's tests: `cargo test --release -p <crate> --test plant_tests -- <file>::`.

mod bad_input;
mod dynamics;
mod gps_faults;
mod gps_type;
mod ground;
mod linear_hover;
mod rotor_speed;
mod sensor_noise_change;
mod sensors;
mod trim;
mod turbulence;

/// With `autotests = false` a new file here would compile into nothing and its tests would never
/// run: each one must be a module of this binary.
#[test]
fn every_test_file_is_a_module_of_this_binary() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let this = std::fs::read_to_string(dir.join("plant_tests.rs")).unwrap();
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if let Some(m) = name.strip_suffix(".rs").filter(|m| *m != "plant_tests") {
            assert!(this.contains(&format!("\nmod {m};\n")), "tests/{name} is not a module of plant_tests.rs: add `mod {m};`");
        }
    }
}
