//! ArduPilot's own autotest missions (`tests/data/ardupilot/`, public data, source in the README
//! there) load unchanged: the daemon, its home at the file's home line, accepts and compiles
//! each. ArduPilot-style edits of them that akro cannot fly are refused naming the item, with
//! the right MAV_MISSION_RESULT, and leave the loaded mission as it was.

use akro_core::CoreConfig;
use akro_frames::GeoHome;
use akrod::decode::ItemWire;
use akrod::mission_file::from_wpl;
use akrod::sim::Helicopter;
use akrod::vehicle::Vehicle;

const DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/ardupilot/");

fn load(name: &str) -> Vec<ItemWire> {
    let text = std::fs::read_to_string(format!("{DIR}{name}")).unwrap();
    from_wpl(&text).unwrap()
}

/// A simulated vehicle on the ground at the file's home line.
fn vehicle_at(items: &[ItemWire]) -> Helicopter {
    let h = &items[0];
    let home = GeoHome { lat_deg: h.x as f64 / 1e7, lon_deg: h.y as f64 / 1e7, alt_msl_m: h.z as f64 };
    let cfg = CoreConfig { home, ..CoreConfig::default() };
    let controllers = akro_core::ControllerSet::from_toml_str(akro_core::ControllerSet::SHIPPED_50HZ).unwrap();
    Helicopter::new(cfg, &akro_params::HeliParams::akroheli(), controllers, 1).unwrap()
}

#[test]
fn the_autotest_missions_load_unchanged() {
    for name in ["copter_spline_mission.txt", "copter_nav_delay.txt", "copter_loiterturns_mission.txt", "copter_mission_CHIAI.txt"] {
        let items = load(name);
        let mut v = vehicle_at(&items);
        v.load_mission(&items).unwrap_or_else(|r| panic!("{name} refused: {}", r.text));
        // The first flown item after the home line is current.
        assert_eq!(v.status().mission_current, Some(1), "{name}");
    }
}

#[test]
fn refusals_name_the_item_and_keep_the_mission() {
    let good = load("copter_spline_mission.txt");
    let mut v = vehicle_at(&good);
    v.load_mission(&good).unwrap();
    let refuse = |v: &mut Helicopter, edit: &dyn Fn(&mut Vec<ItemWire>)| {
        let mut items = good.clone();
        edit(&mut items);
        let r = v.load_mission(&items).expect_err("must be refused");
        println!("{} → MAV_MISSION_RESULT {}", r.text, r.code);
        (r.code, r.text)
    };
    // DO_JUMP forever (ArduPilot repeats −1 forever; akro compiles before flight).
    let (code, text) = refuse(&mut v, &|m| m[7].params[1] = -1.0);
    assert_eq!(code, 7, "MAV_MISSION_INVALID_PARAM2");
    assert!(text.contains("item 7") && text.contains("forever"), "{text}");
    // A jump to the home line (ArduPilot refuses a jump to item 0 too) or beyond the mission.
    for target in [0.0, 14.0] {
        let (code, text) = refuse(&mut v, &|m| m[7].params[0] = target);
        assert_eq!(code, 6, "MAV_MISSION_INVALID_PARAM1");
        assert!(text.contains("item 7") && text.contains("DO_JUMP target"), "{text}");
    }
    // An unsupported command (DO_SET_SERVO) in place of the jump.
    let (code, text) = refuse(&mut v, &|m| m[7].command = 183);
    assert_eq!(code, 3, "MAV_MISSION_UNSUPPORTED");
    assert!(text.contains("item 7") && text.contains("183"), "{text}");
    // The spline mission is still the loaded one.
    assert_eq!(v.status().mission_current, Some(1));
}
