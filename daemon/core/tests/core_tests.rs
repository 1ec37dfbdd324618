//! This crate's integration tests, one module per file, linked into one test binary (one link
//! instead of one per file: the suite's compile time).
//! Run one file's tests: `cargo test --release -p <crate> --test core_tests -- <file>::`.

#[allow(dead_code)]
mod common;
mod change_speed;
mod config_runtime;
mod ident;
mod loops;
mod plant_link;

/// With `autotests = false` a new file here would compile into nothing and its tests would never
/// run: each one must be a module of this binary.
#[test]
fn every_test_file_is_a_module_of_this_binary() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let this = std::fs::read_to_string(dir.join("core_tests.rs")).unwrap();
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if let Some(m) = name.strip_suffix(".rs").filter(|m| *m != "core_tests") {
            assert!(this.contains(&format!("\nmod {m};\n")), "tests/{name} is not a module of core_tests.rs: add `mod {m};`");
        }
    }
}
