//! The state dir at the start (`run::prepare`, no sockets): every parameter at both ends of its
//! range restarts and flies; a damaged params/mission/fence/rally file is named, moved aside to
//! `<name>.corrupt-<UTC>` and replaced by defaults / an empty list; a hand-written file without
//! the integrity line loads with a warning.

use akrod::cli::{check, Cli};
use akrod::decode::ItemWire;
use akrod::mission_file::to_wpl;
use akrod::persist::seal;
use akrod::run::{prepare, Prepared, FENCE_FILE, MISSION_FILE, PARAMS_FILE, RALLY_FILE};
use akrod::services::param_table::{ParamValues, PARAMS};
use akrod::services::params::ParamStore;
use akrod::vehicle::Vehicle;
use clap::Parser;
use mavlink::dialects::common::MavSeverity;
use std::path::{Path, PathBuf};

fn state_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("akrod-state-files-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn start(dir: &Path) -> Result<Prepared, String> {
    let cli = Cli::parse_from(["akrod", "--sim", "--gcs", "udpout:127.0.0.1:9", "--state-dir", dir.to_str().unwrap()]);
    prepare(&check(cli)?)
}

/// The daemon's params.toml for one changed value (as `persist` writes it).
fn params_file(name: &str, x: f32) -> String {
    let mut s = ParamStore::new();
    s.set(name, x).unwrap();
    seal(&s.to_toml())
}

fn notices(p: &Prepared) -> String {
    p.notices.iter().map(|(sev, t)| format!("[{}] {t}\n", *sev as u8)).collect()
}

#[test]
fn every_parameter_at_both_ends_of_its_range_restarts_and_steps() {
    let dir = state_dir("ends");
    let mut cases = 0;
    for (i, p) in PARAMS.iter().enumerate() {
        let mut xs = vec![p.min, p.max];
        xs.extend_from_slice(p.choices);
        xs.retain(|x| p.choices.is_empty() || p.choices.contains(x));
        for x in xs {
            std::fs::write(dir.join(PARAMS_FILE), params_file(p.name, x)).unwrap();
            let mut prep = start(&dir).unwrap_or_else(|e| panic!("{} = {x}: start refused: {e}", p.name));
            assert!(prep.notices.is_empty(), "{} = {x}: {}", p.name, notices(&prep));
            assert_eq!(prep.autopilot.params.values.get(i), Some(x), "{} = {x} kept", p.name);
            // One simulated second: the core (EKF tuned from the value) and the plant step.
            let steps = (1.0 / prep.vehicle.dt_s()).round() as usize;
            for k in 0..steps {
                prep.vehicle.step().unwrap_or_else(|e| panic!("{} = {x}: step {k}: {e}", p.name));
            }
            let nav = prep.vehicle.status().nav;
            assert!(nav.q_eb.iter().chain(&nav.pos_ned_m).all(|c| c.is_finite()), "{} = {x}: {nav:?}", p.name);
            cases += 1;
        }
    }
    assert!(cases >= 2 * PARAMS.len(), "{cases}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn perfect_simulated_sensors_restart() {
    // The brick: all four SIM_* noise levels 0 persisted together.
    let dir = state_dir("zero");
    let mut s = ParamStore::new();
    for n in ["SIM_ACC_NOISE", "SIM_GYRO_NOISE", "SIM_GPS_NOISE", "SIM_BARO_NOISE", "SIM_GPS_BIAS"] {
        s.set(n, 0.0).unwrap();
    }
    std::fs::write(dir.join(PARAMS_FILE), seal(&s.to_toml())).unwrap();
    let mut prep = start(&dir).unwrap();
    assert!(prep.notices.is_empty(), "{}", notices(&prep));
    assert_eq!(prep.autopilot.params.values, s.values);
    for _ in 0..(10.0 / prep.vehicle.dt_s()) as usize {
        prep.vehicle.step().unwrap();
    }
    let nav = prep.vehicle.status().nav;
    assert!(nav.att_valid && nav.pos_h_valid && nav.pos_v_valid, "{nav:?}");
    assert!(nav.pos_ned_m.iter().all(|c| c.abs() < 1.0), "perfect sensors, at home: {nav:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn values_refused_at_start_fall_back_to_their_default() {
    // Hand-edited: out of range, unknown, not a number; the good key is kept.
    let dir = state_dir("refused");
    std::fs::write(dir.join(PARAMS_FILE), "WPNAV_SPEED = 7.5\nLIM_RATE_DPS = 500\nNOPE = 1\nLIM_VZ = \"fast\"\n").unwrap();
    let prep = start(&dir).unwrap();
    let v = &prep.autopilot.params.values;
    assert_eq!((v.wpnav_speed_m_s, v.lim_rate_dps, v.lim_vz_m_s), (7.5, ParamValues::default().lim_rate_dps, 1.0));
    let n = notices(&prep);
    assert!(n.contains("no integrity line"), "{n}");
    for key in ["LIM_RATE_DPS", "NOPE", "LIM_VZ"] {
        assert!(n.contains(&format!("[{}] {PARAMS_FILE}: {key}: ", MavSeverity::MAV_SEVERITY_CRITICAL as u8)), "{key}: {n}");
    }
    assert!(dir.join(PARAMS_FILE).exists(), "a readable file with bad keys is not damaged");
    std::fs::remove_dir_all(&dir).unwrap();
}

fn item(seq: u16, frame: u8, command: u16, p1: f32, lat: f64, lon: f64, z: f32) -> ItemWire {
    ItemWire {
        seq,
        frame,
        command,
        current: (seq == 0) as u8,
        autocontinue: 1,
        params: [p1, 0.0, 0.0, 0.0],
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z,
        mission_type: 0,
        target_system: 0,
        target_component: 0,
    }
}

const HOME: (f64, f64) = (47.397742, 8.545594);

/// Home, takeoff 10 m, two waypoints, land: what an upload stores.
fn mission() -> Vec<ItemWire> {
    vec![
        item(0, 0, 16, 0.0, HOME.0, HOME.1, 488.0),
        item(1, 3, 22, 0.0, HOME.0, HOME.1, 10.0),
        item(2, 3, 16, 0.0, HOME.0 + 0.0002, HOME.1, 10.0),
        item(3, 3, 16, 0.0, HOME.0 + 0.0002, HOME.1 + 0.0003, 10.0),
        item(4, 3, 21, 0.0, HOME.0, HOME.1, 0.0),
    ]
}

/// A 4-vertex inclusion polygon about home.
fn fence() -> Vec<ItemWire> {
    let d = 0.002;
    [(d, d), (d, -d), (-d, -d), (-d, d)].iter().enumerate().map(|(k, (a, b))| item(k as u16, 0, 5001, 4.0, HOME.0 + a, HOME.1 + b, 0.0)).collect()
}

fn rally() -> Vec<ItemWire> {
    (0..3).map(|k| item(k, 3, 5100, 0.0, HOME.0 + 0.0005 * k as f64, HOME.1, 15.0)).collect()
}

/// How many items of each list the start restored.
fn loaded(p: &Prepared) -> [usize; 4] {
    let m = &p.autopilot.mission;
    let changed = (0..PARAMS.len()).filter(|&i| p.autopilot.params.values.get(i) != Some(PARAMS[i].default)).count();
    [changed, m.items().len(), m.fence().len(), m.rally().len()]
}

/// Each damage case on each daemon-written file: named on stderr/STATUSTEXT, moved aside, that
/// file's state empty, the others intact.
#[test]
fn damaged_state_files_are_named_kept_aside_and_replaced_by_defaults() {
    let files: [(&str, String, usize); 4] = [
        // params.toml: 12.5 so that a cut inside the number leaves a valid "1".
        (PARAMS_FILE, {
            let mut s = ParamStore::new();
            s.set("LIM_ALT_MAX", 12.5).unwrap();
            s.set("WPNAV_SPEED", 7.25).unwrap();
            seal(&s.to_toml())
        }, 0),
        (MISSION_FILE, seal(&to_wpl(&mission())), 1),
        (FENCE_FILE, seal(&to_wpl(&fence())), 2),
        (RALLY_FILE, seal(&to_wpl(&rally())), 3),
    ];
    let intact = [2, mission().len(), fence().len(), rally().len()];
    let dir = state_dir("damage");
    let write_all = |dir: &Path| {
        for (name, text, _) in &files {
            std::fs::write(dir.join(name), text).unwrap();
        }
    };
    // Missing files: a fresh start, no word. Intact files: everything restored, no word.
    let p = start(&dir).unwrap();
    assert_eq!((loaded(&p), p.notices.len()), ([0; 4], 0));
    write_all(&dir);
    let p = start(&dir).unwrap();
    assert_eq!((loaded(&p), p.notices.len()), (intact, 0), "{}", notices(&p));
    for (name, text, slot) in &files {
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        let last_number = text.rfind(|c: char| c.is_ascii_digit()).unwrap();
        let damage: Vec<(&str, Vec<u8>, &str)> = vec![
            ("non-UTF-8 byte", { let mut b = text.as_bytes().to_vec(); b[text.len() / 2] = 0xff; b }, "not UTF-8 text"),
            ("truncated at a line boundary", lines[..lines.len() - 1].concat().into_bytes(), "the integrity line says"),
            ("truncated inside a number", text[..last_number].as_bytes().to_vec(), "checksum mismatch"),
            ("two lines swapped", { let mut l = lines.clone(); let n = l.len(); l.swap(n - 1, n - 2); l.concat().into_bytes() }, "checksum mismatch"),
            ("bad checksum", { let at = text.find("crc32=").unwrap() + 6; let mut b = text.as_bytes().to_vec(); b[at] = if b[at] == b'0' { b'1' } else { b'0' }; b }, "checksum mismatch"),
        ];
        for (case, bytes, why) in damage {
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            write_all(&dir);
            std::fs::write(dir.join(name), &bytes).unwrap();
            let p = start(&dir).unwrap_or_else(|e| panic!("{name} {case}: start refused: {e}"));
            let mut want = intact;
            want[*slot] = 0;
            assert_eq!(loaded(&p), want, "{name} {case}: {}", notices(&p));
            assert_eq!(p.notices.len(), 1, "{name} {case}: {}", notices(&p));
            let (sev, t) = &p.notices[0];
            assert_eq!(*sev, MavSeverity::MAV_SEVERITY_ERROR, "{t}");
            assert!(t.starts_with(&format!("{name} damaged: ")) && t.contains(why) && t.contains(&format!("kept as {name}.corrupt-20")), "{name} {case}: {t}");
            let aside: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).filter(|n| n.starts_with(&format!("{name}.corrupt-"))).collect();
            assert_eq!(aside.len(), 1, "{name} {case}: {aside:?}");
            assert_eq!(std::fs::read(dir.join(&aside[0])).unwrap(), bytes, "{name} {case}: kept as it was");
            assert!(!dir.join(name).exists(), "{name} {case}: moved, not copied");
        }
        // Without its integrity line (hand-written, older akrod): loaded, with a warning; still
        // strictly: swapped sequence numbers are refused.
        let body = akrod::persist::unseal(text).unwrap().0;
        write_all(&dir);
        std::fs::write(dir.join(name), &body).unwrap();
        let p = start(&dir).unwrap();
        assert_eq!(loaded(&p), intact, "{name} unchecked: {}", notices(&p));
        assert_eq!(p.notices.len(), 1, "{}", notices(&p));
        assert_eq!(p.notices[0].0, MavSeverity::MAV_SEVERITY_WARNING);
        assert!(p.notices[0].1.starts_with(&format!("{name}: no integrity line")), "{}", notices(&p));
        if *slot > 0 {
            let mut l: Vec<&str> = body.split_inclusive('\n').collect();
            let n = l.len();
            l.swap(n - 1, n - 2);
            std::fs::write(dir.join(name), l.concat()).unwrap();
            let p = start(&dir).unwrap();
            assert_eq!(loaded(&p)[*slot], 0, "{name} unchecked, swapped");
            assert!(notices(&p).contains("sequence number"), "{name}: {}", notices(&p));
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Hand-edited mission/fence/rally files with extreme numbers (NaN, ±inf, 1e30, huge
/// coordinates, any command and frame) in every field: the start names or loads them, never
/// panics or refuses to start. (A small deterministic generator, no dependency.)
#[test]
fn hand_edited_lists_with_extreme_numbers_never_break_the_start() {
    let dir = state_dir("extreme");
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    // (Not altitudes of kilometres: the trajectory compiler samples a climb of any height —
    // a stored or uploaded takeoff to 100 km takes 0.9 GB, −9e8 m in frame 255 aborts on a 4.5 GB
    // allocation: a compiler limit left to its owners, see the issue-17 report.)
    const NUMBERS: [&str; 14] = ["0", "1", "-1", "3", "16", "22", "21", "5001", "5100", "nan", "inf", "-inf", "1e30", "-900"];
    let mut named = 0;
    for case in 0..120 {
        let mut text = String::from("QGC WPL 110\n");
        for seq in 0..(next() % 6) {
            let mut f: Vec<String> = (0..12).map(|_| NUMBERS[(next() % NUMBERS.len() as u64) as usize].to_string()).collect();
            f[0] = seq.to_string();
            // Plausible coordinates half of the time, so that some lists get to the compiler.
            if next() % 2 == 0 {
                f[8] = format!("{}", HOME.0 + (next() % 100) as f64 * 1e-4);
                f[9] = format!("{}", HOME.1);
            }
            text.push_str(&(f.join("\t") + "\n"));
        }
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for name in [MISSION_FILE, FENCE_FILE, RALLY_FILE] {
            std::fs::write(dir.join(name), &text).unwrap();
        }
        let p = start(&dir).unwrap_or_else(|e| panic!("case {case}: start refused: {e}\n{text}"));
        named += p.notices.iter().filter(|(sev, _)| *sev != MavSeverity::MAV_SEVERITY_WARNING).count();
    }
    assert!(named > 100, "most of these lists are refused, each named: {named}");
    std::fs::remove_dir_all(&dir).unwrap();
}
