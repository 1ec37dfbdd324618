#![allow(deprecated)] // the MAV_FRAME_*_INT names GCSs still send
//! Nothing a link sends brings the helicopter down (issue 17): random and extreme GUIDED traffic
//! (commands in both encodings, setpoints in every frame, mode changes, guided mission items) sent
//! to a helicopter hovering at 50 m, through the real services (`Autopilot::handle`) and the
//! embedded simulation (real flight core and plant), in lockstep. Then LAND. The property: no
//! disarm while the skids are off the ground, no crash (ground contact faster than 1.5 m/s or
//! tilted beyond 45°), unless the traffic held a force-disarm (21196), which the generator never
//! sends. The generator is a seeded PRNG: a failure prints its seed and message log, and replays.

use akrod::autopilot::Out;
use akrod::vehicle::Vehicle;
use akrod::wire::{from_char_array, RawFrame};
use mavlink::dialects::common::*;
use num_traits::FromPrimitive;

use super::common;
use common::{cmd, frame, hovering, SimDaemon};

/// SplitMix64: a tiny deterministic generator (the test must replay from its seed alone).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len() as u64) as usize]
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A float a fuzzer would send: extremes, special values, plausible numbers.
    fn f32_param(&mut self) -> f32 {
        match self.below(6) {
            0 => self.pick(&[0.0, 1.0, -1.0, 2.0, 3.0, 4.0, 6.0, 9.0, 16.0, 21.0, 52.0, 90.0, -90.0, 180.0, -123.0]),
            1 => self.pick(&[f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, f32::MIN, 1e9, -1e9, 1e-30]),
            2 => (self.unit() * 200.0 - 100.0) as f32,
            3 => (self.unit() * 2e4 - 1e4) as f32,
            4 => (47.397 + self.unit() * 0.01) as f32,
            _ => (8.545 + self.unit() * 0.01) as f32,
        }
    }
    fn i32_coord(&mut self, lat: bool) -> i32 {
        match self.below(4) {
            0 => self.pick(&[0, 900_000_000, -900_000_000, 1_800_000_000, -1_230_000_000, i32::MAX, i32::MIN, 1]),
            1 => self.next() as i32,
            _ => {
                let base = if lat { 47.397_742 } else { 8.545_594 };
                ((base + (self.unit() - 0.5) * 0.01) * 1e7) as i32
            }
        }
    }
}

/// Commands a GUIDED client sends (and some it should not): every one the daemon implements,
/// plus unknown ones. Never COMPONENT_ARM_DISARM with the force magic 21196.
const COMMANDS: &[u16] = &[16, 17, 19, 20, 21, 22, 31, 34, 84, 85, 92, 93, 112, 113, 115, 176, 177, 178, 179, 183, 189, 192, 200, 201, 205, 207, 211, 214, 222, 224, 252, 300, 400, 410, 500, 511, 512, 520, 2500, 31010, 31011, 42003, 65535];
const FRAMES: &[u8] = &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 20, 21, 255];

fn command_frame(r: &mut Rng) -> (String, RawFrame) {
    let command = r.pick(COMMANDS);
    let mut p = [0f32; 7];
    for x in &mut p {
        *x = r.f32_param();
    }
    if command == 400 && p[1] == 21196.0 {
        p[1] = 0.0;
    }
    if r.below(2) == 0 {
        let Some(c) = MavCmd::from_u16(command) else {
            return ("(unknown COMMAND_LONG)".into(), cmd(MavCmd::MAV_CMD_NAV_WAYPOINT, p));
        };
        (format!("COMMAND_LONG {command} {p:?}"), cmd(c, p))
    } else {
        let c = MavCmd::from_u16(command).unwrap_or(MavCmd::MAV_CMD_NAV_LAND);
        let f = r.pick(FRAMES);
        let x = r.i32_coord(true);
        let y = r.i32_coord(false);
        let msg = MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            x,
            y,
            z: p[6],
            command: c,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::from_u8(f).unwrap_or(MavFrame::MAV_FRAME_GLOBAL),
            current: 0,
            autocontinue: 0,
        });
        (format!("COMMAND_INT {c:?} frame {f} x {x} y {y} {p:?}"), frame(msg))
    }
}

fn setpoint_frame(r: &mut Rng) -> (String, RawFrame) {
    let f = r.pick(FRAMES);
    let mask = PositionTargetTypemask::from_bits_truncate(r.next() as u16 & if r.below(2) == 0 { 0 } else { 0xffff });
    let mut v = [0f32; 11];
    for x in &mut v {
        *x = r.f32_param();
    }
    if r.below(2) == 0 {
        let msg = MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            time_boot_ms: 0,
            lat_int: r.i32_coord(true),
            lon_int: r.i32_coord(false),
            alt: v[0],
            vx: v[1],
            vy: v[2],
            vz: v[3],
            afx: v[4],
            afy: v[5],
            afz: v[6],
            yaw: v[7],
            yaw_rate: v[8],
            type_mask: mask,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::from_u8(f).unwrap_or(MavFrame::MAV_FRAME_GLOBAL_INT),
        });
        (format!("{msg:?}"), frame(msg))
    } else {
        let msg = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: 0,
            x: v[0],
            y: v[1],
            z: v[2],
            vx: v[3],
            vy: v[4],
            vz: v[5],
            afx: v[6],
            afy: v[7],
            afz: v[8],
            yaw: v[9],
            yaw_rate: v[10],
            type_mask: mask,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::from_u8(f).unwrap_or(MavFrame::MAV_FRAME_LOCAL_NED),
        });
        (format!("{msg:?}"), frame(msg))
    }
}

/// Modes a GUIDED client switches between: the navigated ones (the pilot modes need a pilot on
/// the sticks; `pilot_modes_in_flight_need_live_sticks` covers them).
fn mode_frame(r: &mut Rng) -> (String, RawFrame) {
    let custom = r.pick(&[3.0f32, 4.0, 5.0, 6.0, 9.0, 16.0, 7.0, 2.0, 17.0, 255.0, f32::NAN]);
    let p = [1.0, custom, r.f32_param(), 0.0, 0.0, 0.0, 0.0];
    (format!("DO_SET_MODE {p:?}"), cmd(MavCmd::MAV_CMD_DO_SET_MODE, p))
}

fn guided_item_frame(r: &mut Rng) -> (String, RawFrame) {
    let msg = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: r.f32_param(),
        param2: r.f32_param(),
        param3: r.f32_param(),
        param4: r.f32_param(),
        x: r.i32_coord(true),
        y: r.i32_coord(false),
        z: r.f32_param(),
        seq: 0,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        target_system: 1,
        target_component: 1,
        frame: MavFrame::from_u8(r.pick(FRAMES)).unwrap_or(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT),
        current: 2,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    });
    (format!("{msg:?}"), frame(msg))
}

fn fuzz_frame(r: &mut Rng) -> (String, RawFrame) {
    match r.below(10) {
        0..=3 => command_frame(r),
        4..=6 => setpoint_frame(r),
        7 => guided_item_frame(r),
        _ => mode_frame(r),
    }
}

/// What a flight went through; `Err` names the first violation.
struct Watch {
    log: Vec<String>,
}

impl Watch {
    /// One control step: the armed state may only drop with the skids on the ground, and the
    /// ground may only be met gently and upright.
    fn step(&mut self, d: &mut SimDaemon) -> Result<(), String> {
        let armed_before = d.v.status().armed;
        d.v.step().unwrap();
        let now = d.now();
        let outs = d.ap.tick(now, &mut d.v);
        self.texts(d, &outs);
        let st = d.v.status();
        let t = d.v.truth().unwrap();
        let agl = -t.pos_ned_m[2];
        if armed_before && !st.armed && !t.on_ground && agl > 0.3 {
            return Err(format!("disarmed in the air at {agl:.2} m AGL (mode {:?})", st.mode));
        }
        if t.on_ground {
            let q = t.q_eb;
            // Tilt of the body z axis from the vertical.
            let cos_tilt = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
            let vz = t.vel_ned_m_s[2];
            if vz > 1.5 || cos_tilt < 45f64.to_radians().cos() {
                return Err(format!("crashed: ground contact at {vz:.2} m/s down, tilt {:.0}°", cos_tilt.clamp(-1.0, 1.0).acos().to_degrees()));
            }
        }
        Ok(())
    }

    fn send(&mut self, d: &mut SimDaemon, what: String, f: &RawFrame) {
        self.log.push(format!("t={:.2} {what}", d.v.time_us() as f64 / 1e6));
        let outs = d.send(f);
        self.texts(d, &outs);
    }

    fn texts(&mut self, d: &SimDaemon, outs: &[Out]) {
        for o in outs {
            match &o.msg {
                MavMessage::STATUSTEXT(t) => self.log.push(format!("t={:.2}   < {}", d.v.time_us() as f64 / 1e6, from_char_array(&t.text))),
                MavMessage::COMMAND_ACK(a) => self.log.push(format!("t={:.2}   < ACK {:?} {:?}", d.v.time_us() as f64 / 1e6, a.command, a.result)),
                _ => {}
            }
        }
    }
}

/// A fuzz window: each message generated from its own seed, followed by that many control
/// steps (0–9 × 20 ms); proptest shrinks a failing window by dropping messages.
type Window = Vec<(u64, u8)>;

fn window(seed: u64, n_msgs: usize) -> Window {
    let mut r = Rng(seed);
    (0..n_msgs).map(|_| (r.next(), r.below(10) as u8)).collect()
}

/// The window sent to a helicopter hovering at 50 m (airframe seed `plant_seed`), then LAND
/// (GUIDED first, as a GCS would) and up to 150 s to land. `Err`: the violation with the log.
fn fuzz_flight(plant_seed: u64, w_msgs: &Window) -> Result<(), String> {
    let mut d = hovering(plant_seed);
    let mut w = Watch { log: Vec::new() };
    let fail = |w: &Watch, e: String| Err(format!("{e}\nlast messages:\n{}", w.log[w.log.len().saturating_sub(30)..].join("\n")));
    for &(seed, steps) in w_msgs {
        let (what, f) = fuzz_frame(&mut Rng(seed));
        w.send(&mut d, what, &f);
        for _ in 0..steps {
            if let Err(e) = w.step(&mut d) {
                return fail(&w, e);
            }
        }
    }
    w.send(&mut d, "DO_SET_MODE GUIDED".into(), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    w.send(&mut d, "NAV_LAND".into(), &cmd(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7]));
    for _ in 0..(50 * 150) {
        if let Err(e) = w.step(&mut d) {
            return fail(&w, e);
        }
        if !d.v.status().armed {
            return Ok(());
        }
    }
    let st = d.v.status();
    fail(&w, format!("LAND did not land in 150 s (mode {:?}, at {:.1} m)", st.mode, -d.v.truth().unwrap().pos_ned_m[2]))
}

/// LAND while descending: the landing trajectory starts from rest, so the heave loop first
/// brakes the descent — a pull of more than 1.25 g, which the core took for the skid impact and
/// disarmed in the air within 0.25 s (the mechanism behind issue 17's in-air disarms; the fuzzed
/// traffic only had to leave the helicopter descending).
#[test]
fn land_during_a_guided_descent_is_not_a_touchdown() {
    for (plant, to_alt, extra_s) in [(1, 20.0f32, 0), (2, 10.0, 8), (3, 5.0, 20)] {
        let mut d = hovering(plant);
        let mut w = Watch { log: Vec::new() };
        let target = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            z: -to_alt,
            type_mask: PositionTargetTypemask::from_bits_truncate(0b0000_1101_1111_1000),
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        });
        w.send(&mut d, format!("descend to {to_alt} m"), &frame(target));
        // Into the descent (after the sub-metre move over home), at its full speed.
        let mut vz_max: f64 = 0.0;
        for _ in 0..(50 * 20) {
            w.step(&mut d).unwrap();
            vz_max = vz_max.max(d.v.truth().unwrap().vel_ned_m_s[2]);
            if vz_max > 1.2 && d.v.truth().unwrap().vel_ned_m_s[2] > 1.2 {
                break;
            }
        }
        for _ in 0..(50 * extra_s) {
            w.step(&mut d).unwrap();
        }
        let alt = -d.v.truth().unwrap().pos_ned_m[2];
        assert!(vz_max > 0.8 && alt > to_alt as f64 + 5.0, "descending at {vz_max:.2} m/s, at {alt:.1} m\n{}", w.log.join("\n"));
        w.send(&mut d, "NAV_LAND".into(), &cmd(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7]));
        let t0 = d.v.time_us();
        while d.v.status().armed {
            w.step(&mut d).unwrap_or_else(|e| panic!("LAND at {alt:.1} m descending: {e}\n{}", w.log.join("\n")));
            assert!(d.v.time_us() - t0 < 150_000_000, "not landed after 150 s");
        }
        let t = d.v.truth().unwrap();
        println!("LAND at {alt:.1} m descending at {vz_max:.2} m/s: on the skids after {:.1} s", (d.v.time_us() - t0) as f64 / 1e6);
        assert!(-t.pos_ned_m[2] < 0.3);
    }
}

/// The kinds of traffic issue 17's report names (its recorded frames are not available):
/// out-of-range GUIDED commands and setpoints (NAV_LAND in frame 11 at 90° latitude, a setpoint
/// at −123° latitude, ±inf accelerations), each refused at the door, then LAND at ≈ 50 m lands.
#[test]
fn the_reported_kinds_of_traffic_are_refused_then_land_lands() {
    let mut d = hovering(1);
    let mut w = Watch { log: Vec::new() };
    let land_pole = MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        command: MavCmd::MAV_CMD_NAV_LAND,
        frame: MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
        x: 900_000_000,
        y: 85_455_940,
        z: 0.0,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    });
    let setpoint = |lat_int: i32, af: f32| {
        MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            lat_int,
            lon_int: 85_455_940,
            alt: 52.0,
            afx: af,
            afy: -af,
            afz: af,
            type_mask: PositionTargetTypemask::empty(),
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        })
    };
    let mut denied = 0;
    for k in 0..20 {
        for msg in [land_pole.clone(), setpoint(-1_230_000_000, 0.0), setpoint(473_977_420, f32::INFINITY), setpoint(473_977_420 + k * 100, f32::NEG_INFINITY)] {
            let outs = d.send(&frame(msg));
            denied += outs.iter().filter(|o| matches!(&o.msg, MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_DENIED)).count();
        }
        for _ in 0..10 {
            w.step(&mut d).unwrap();
        }
    }
    // Every NAV_LAND at the pole was refused at the door (the setpoints are refused in text).
    assert_eq!(denied, 20);
    assert!(d.v.status().armed);
    w.send(&mut d, "NAV_LAND".into(), &cmd(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7]));
    let t0 = d.v.time_us();
    while d.v.status().armed {
        w.step(&mut d).unwrap_or_else(|e| panic!("{e}\n{}", w.log.join("\n")));
        assert!(d.v.time_us() - t0 < 150_000_000, "not landed after 150 s");
    }
    let t = d.v.truth().unwrap();
    let secs = (d.v.time_us() - t0) as f64 / 1e6;
    println!("landed after {secs:.1} s at {:.2} m, {:.2} m/s down", -t.pos_ned_m[2], t.vel_ned_m_s[2]);
    assert!(secs > 50.0 / 1.5, "a 50 m descent takes time: {secs:.1} s");
    assert!(-t.pos_ned_m[2] < 0.3, "disarmed at {:.2} m", -t.pos_ned_m[2]);
}

#[test]
fn fuzzed_guided_traffic_never_brings_the_helicopter_down() {
    let seeds: u64 = std::env::var("AKRO_LINK_FUZZ_SEEDS").ok().and_then(|s| s.parse().ok()).unwrap_or(24);
    let mut failures = Vec::new();
    for seed in 0..seeds {
        if let Err(e) = fuzz_flight(1 + seed % 7, &window(seed, 300)) {
            println!("seed {seed}: {e}\n");
            failures.push(seed);
        }
    }
    assert!(failures.is_empty(), "seeds that brought it down: {failures:?}");
}

/// Ten minutes of fuzzed traffic in one flight (≈ 6000 messages), then LAND.
#[test]
fn ten_minutes_of_fuzzed_traffic_in_one_flight() {
    let w = window(0xA5A5, 6000);
    let steps: u64 = w.iter().map(|&(_, s)| s as u64).sum();
    println!("{} messages over {:.0} s of flight", w.len(), steps as f64 * 0.02);
    assert!(steps as f64 * 0.02 > 500.0);
    fuzz_flight(3, &w).unwrap_or_else(|e| panic!("{e}"));
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 16, failure_persistence: None, ..Default::default() })]
    /// The same property over proptest's windows; a failure shrinks to the fewest messages.
    #[test]
    fn no_window_of_traffic_brings_it_down(w in proptest::collection::vec((proptest::prelude::any::<u64>(), 0u8..10), 1..400), plant in 1u64..8) {
        if let Err(e) = fuzz_flight(plant, &w) {
            proptest::prop_assert!(false, "{}", e);
        }
    }
}

