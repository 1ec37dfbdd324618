//! A malformed controller file is refused with the key and the reason.

use akro_control::{ControllerFileError, ControllerSet};

fn load(text: &str) -> ControllerFileError {
    ControllerSet::from_toml_str(text).expect_err("must be refused")
}

const GOOD: &str = ControllerSet::SHIPPED_50HZ;

/// Replaces the first occurrence of `from` after the line `[section]`.
fn edit(section: &str, from: &str, to: &str) -> String {
    let head = format!("[{section}]\n");
    let start = GOOD.find(&head).unwrap() + head.len();
    let pos = start + GOOD[start..].find(from).unwrap();
    format!("{}{}{}", &GOOD[..pos], to, &GOOD[pos + from.len()..])
}

#[test]
fn shipped_file_is_accepted() {
    assert!(ControllerSet::from_toml_str(GOOD).is_ok());
}

#[test]
fn missing_loop_and_missing_key() {
    // the [loops.yaw] header gone: its sub-tables remain, its keys are missing
    let e = load(&GOOD.replace("[loops.yaw]", "[loops.yaw_old]"));
    assert_eq!(e.key, "loops.yaw.inputs", "{e}");
    assert_eq!(e.reason, "missing");
    let e = load(&edit("loops.roll", "gamma = ", "gamma_x = "));
    assert_eq!(e.key, "loops.roll.gamma");
    assert_eq!(e.reason, "missing");
    let e = load(&GOOD.replace("format_version = 1", ""));
    assert_eq!(e.key, "meta.format_version");
}

#[test]
fn wrong_dimensions() {
    // roll has 2 inputs: give it three input names
    let e = load(&edit("loops.roll", "inputs = [\"e_phi_rad\", \"e_p_rad_s\"]", "inputs = [\"e_phi_rad\", \"e_p_rad_s\", \"e_x\"]"));
    assert_eq!(e.key, "loops.roll.input_units", "{e}");
    let e = load(&edit("loops.roll", "order = ", "order = 1"));
    assert!(e.key.starts_with("loops.roll.a"), "{e}");
    assert!(e.reason.contains("expected"), "{e}");
}

#[test]
fn nan_and_infinity_are_refused() {
    let e = load(&edit("loops.pitch", "d = [\n    [", "d = [\n    [nan, "));
    assert!(e.key.starts_with("loops.pitch.d"), "{e}");
    let e = load(&edit("loops.heave", "a = [\n    [", "a = [\n    [inf, "));
    assert!(e.key.starts_with("loops.heave.a"), "{e}");
    let e = load(&edit("loops.heave", "gamma = ", "gamma = nan #"));
    assert_eq!(e.key, "loops.heave.gamma");
    assert!(e.reason.contains("not finite"), "{e}");
}

#[test]
fn unstable_garbage_is_refused() {
    // pos_3x is first order: make its pole 1.5
    let section = "[loops.pos_3x]\n";
    let start = GOOD.find(section).unwrap();
    let a_at = start + GOOD[start..].find("a = [\n    [").unwrap() + "a = [\n    [".len();
    let end = a_at + GOOD[a_at..].find(']').unwrap();
    let text = format!("{}1.5{}", &GOOD[..a_at], &GOOD[end..]);
    let e = load(&text);
    assert_eq!(e.key, "loops.pos_3x.a");
    assert!(e.reason.contains("unstable"), "{e}");
}

#[test]
fn wrong_types_rate_and_syntax() {
    let e = load(&edit("loops.vel_2x", "frame = \"X\"", "frame = \"Q\""));
    assert_eq!(e.key, "loops.vel_2x.frame");
    let e = load(&edit("loops.vel_2x", "rate_hz = 50.0", "rate_hz = 100.0"));
    assert_eq!(e.key, "loops.vel_2x.rate_hz");
    let e = load(&edit("loops.vel_2x", "gamma = ", "gamma = \"big\" #"));
    assert_eq!(e.reason, "expected a number");
    let e = load("this is = = not toml");
    assert_eq!(e.key, "<file>");
    let e = load(&format!("{GOOD}\n[loops.extra]\nx = 1\n"));
    assert_eq!(e.key, "loops.extra");
}
