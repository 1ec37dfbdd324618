//! This crate's integration tests, one module per file, linked into one test binary (one link
//! instead of one per file: the suite's compile time).
//! Run one file's tests: `cargo test --release -p <crate> --test traj_tests -- <file>::`.

#[allow(dead_code)]
mod common;
mod aerobatics;
mod ardupilot;
mod continuity;
mod fingerprints;
mod generator;
mod glide_reach;
mod golden;
mod in_line;
mod in_place;
mod missions;
mod properties;
mod refusals;
mod regressions;
mod segments;

/// With `autotests = false` a new file here would compile into nothing and its tests would never
/// run: each one must be a module of this binary.
#[test]
fn every_test_file_is_a_module_of_this_binary() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let this = std::fs::read_to_string(dir.join("traj_tests.rs")).unwrap();
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if let Some(m) = name.strip_suffix(".rs").filter(|m| *m != "traj_tests") {
            assert!(this.contains(&format!("\nmod {m};\n")), "tests/{name} is not a module of traj_tests.rs: add `mod {m};`");
        }
    }
}
