//! `tests/data/show_mission.waypoints`: the show mission of `akro_traj::demo::show_mission` as a
//! QGC WPL file (what `akrod --mission` and the e2e tests fly). The file must be what this test
//! generates from the demo (regenerate: `AKRO_BLESS=1 cargo test -p akrod --test integration -- show_mission_file`),
//! and the daemon must accept it.

use akro_core::CoreConfig;
use akrod::decode::ItemWire;
use akrod::mission_file::{from_wpl, to_wpl};
use akrod::sim::Helicopter;
use akrod::vehicle::Vehicle;

const PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/show_mission.waypoints");

/// MAVLink items of the demo about the default home: positions GLOBAL_RELATIVE_ALT (3);
/// navigation items without a horizontal position (takeoff; loiter "here") at lat = lon = 0
/// (NOTES §3), at their altitude or else the one flown before; other items in the MISSION
/// frame (2).
fn show_items() -> Vec<ItemWire> {
    let home = CoreConfig::default().home;
    let mut alt = 0.0f32;
    akro_traj::demo::show_mission()
        .iter()
        .map(|m| {
            let p = m.pos_ned_m;
            if p[2].is_finite() {
                alt = -p[2] as f32;
            }
            let (frame, x, y, z) = if p.iter().all(|v| v.is_finite()) {
                let (lat, lon, _) = home.to_geo(p);
                (3, (lat * 1e7).round() as i32, (lon * 1e7).round() as i32, alt)
            } else if m.command < 100 {
                (3, 0, 0, alt)
            } else {
                (2, 0, 0, 0.0)
            };
            ItemWire {
                seq: m.seq,
                frame,
                command: m.command,
                current: (m.seq == 0) as u8,
                autocontinue: m.autocontinue as u8,
                params: m.params,
                x,
                y,
                z,
                mission_type: 0,
                target_system: 0,
                target_component: 0,
            }
        })
        .collect()
}

#[test]
fn the_file_is_the_demo_and_the_daemon_accepts_it() {
    let text = to_wpl(&show_items());
    if std::env::var_os("AKRO_BLESS").is_some() {
        std::fs::write(PATH, &text).unwrap();
    }
    let on_disk = std::fs::read_to_string(PATH).expect("tests/data/show_mission.waypoints (AKRO_BLESS=1 writes it)");
    let items = from_wpl(&on_disk).unwrap();
    // Item by item, not text: the coordinates go through libm (geodesy), whose last bit may differ
    // on another machine and move a rounded 1e-7° by one unit (1 cm).
    let want = show_items();
    assert_eq!(items.len(), want.len(), "stale: AKRO_BLESS=1 cargo test -p akrod --test integration -- show_mission_file");
    for (a, b) in items.iter().zip(&want) {
        let same = (a.seq, a.frame, a.command, a.autocontinue) == (b.seq, b.frame, b.command, b.autocontinue)
            && a.params.iter().zip(&b.params).all(|(p, q)| p == q || (p.is_nan() && q.is_nan()))
            && (a.x - b.x).abs() <= 1
            && (a.y - b.y).abs() <= 1
            && (a.z - b.z).abs() <= 1e-3;
        assert!(same, "stale item {}: {a:?} vs {b:?} (AKRO_BLESS=1 cargo test -p akrod --test integration -- show_mission_file)", a.seq);
    }
    assert_eq!(items.len(), akro_traj::demo::show_mission().len());
    let controllers = akro_core::ControllerSet::from_toml_str(akro_core::ControllerSet::SHIPPED_50HZ).unwrap();
    let mut v = Helicopter::new(CoreConfig::default(), &akro_params::HeliParams::akroheli(), controllers, 1).unwrap();
    v.load_mission(&items).unwrap_or_else(|r| panic!("refused: {}", r.text));
    assert_eq!(v.status().mission_current, Some(0));
}
