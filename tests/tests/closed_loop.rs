//! The closed-loop simulation tests, one module per file, linked into one test binary (one
//! link of the lockstep stack instead of one per file: the suite's compile time).
//! Run one file's tests: `cargo test --release -p akro-tests -- hover::`.

mod aerobatics;
mod ardupilot_missions;
mod auto_air;
mod autorotation;
mod circles;
mod control_rate;
mod geofence;
mod hover;
mod in_place;
mod inverted;
mod landing;
mod maneuver_tracking;
mod modes;
mod nav_hover;
mod rate_aid;
mod rotor_speed;
mod rtk;
mod show;
mod shows_in_line;
mod straight;
mod weathervane;
mod wind_estimate;
mod wind_hover;

/// With `autotests = false` a new file here would compile into nothing and its tests would never
/// run: each one must be a module of this binary.
#[test]
fn every_test_file_is_a_module_of_this_binary() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let this = std::fs::read_to_string(dir.join("closed_loop.rs")).unwrap();
    for e in std::fs::read_dir(&dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if let Some(m) = name.strip_suffix(".rs").filter(|m| *m != "closed_loop") {
            assert!(this.contains(&format!("\nmod {m};\n")), "tests/{name} is not a module of closed_loop.rs: add `mod {m};`");
        }
    }
}
