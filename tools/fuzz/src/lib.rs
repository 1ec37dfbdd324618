#![allow(deprecated)] // MISSION_ITEM / MISSION_REQUEST are deprecated in common.xml but still spoken by GCSs.
//! Fuzz target bodies. Each `fn(&[u8])` takes one fuzzer input and panics only on a bug (a panic
//! of the code under test, or a broken invariant checked here). Two drivers share them:
//!
//! - `fuzz/` (cargo-fuzz, nightly, libFuzzer): one `fuzz_target!` per body;
//! - `tests/smoke.rs` (stable `cargo test`): every body over its committed seed corpus
//!   (`fuzz/corpus/<target>/`) plus seeded pseudo-random mutations of it ([`mutate`]).
//!
//! The stateful targets (mission, params, commands) read their input as a sequence of
//! records `[kind, len, payload[len]]`: `kind` picks a message (or an action such as "step the
//! simulation") from the target's table, `payload` is that message's MAVLink payload as it goes
//! on the wire (short payloads are zero-extended, as MAVLink 2 truncation does). A fuzzer
//! mutating the bytes therefore mutates field values, and the seeds are real messages
//! ([`seeds`]).

use akrod::autopilot::Autopilot;
use akrod::decode::ItemWire;
use akrod::services::mission::{MissionConfig, MissionRefusal, MissionServer};
use akrod::services::param_table::{ParamValues, PARAMS};
use akrod::services::params::ParamStore;
use akrod::vehicle::{Vehicle, VehicleKind};
use akrod::wire::{Encoder, FrameParser, RawFrame};
use mavlink::dialects::common::*;
use mavlink::{Message, MavlinkVersion};

pub mod seeds;
pub use seeds::seeds;

/// Every target: name (also the cargo-fuzz target and corpus directory name) and body.
pub const TARGETS: &[(&str, fn(&[u8]))] = &[
    ("framer", framer),
    ("hil_codec", hil_codec),
    ("mission", mission),
    ("params", params),
    ("commands", commands),
    ("commands_fake", commands_fake),
    ("wpl", wpl),
    ("params_toml", params_toml),
    ("controllers_toml", controllers_toml),
    ("heli_toml", heli_toml),
];

/// The body of target `name`.
pub fn target(name: &str) -> Option<fn(&[u8])> {
    TARGETS.iter().find(|(n, _)| *n == name).map(|(_, f)| *f)
}

// ---------------------------------------------------------------------------------------------
// Input plumbing.

/// The records of a stateful target's input: (kind, payload).
pub fn records(data: &[u8]) -> impl Iterator<Item = (u8, &[u8])> {
    let mut at = 0usize;
    std::iter::from_fn(move || {
        if at + 2 > data.len() {
            return None;
        }
        let kind = data[at];
        let len = data[at + 1] as usize;
        let start = at + 2;
        let end = (start + len).min(data.len());
        at = end;
        Some((kind, &data[start..end]))
    })
}

/// One record (the inverse of [`records`]): what the seeds are made of.
pub fn record(out: &mut Vec<u8>, kind: u8, payload: &[u8]) {
    let n = payload.len().min(255);
    out.push(kind);
    out.push(n as u8);
    out.extend_from_slice(&payload[..n]);
}

/// `msg`'s MAVLink 2 payload (trailing zeros kept: the parser truncates on its own).
pub fn payload_of(msg: &MavMessage) -> Vec<u8> {
    let mut buf = [0u8; 255];
    let n = msg.ser(MavlinkVersion::V2, &mut buf);
    buf[..n].to_vec()
}

/// A CRC-valid frame of `msgid` with `payload` from a GCS (255, 190), as the links hand it to
/// the services: framed, then taken out of a fresh parser.
pub fn gcs_frame(msgid: u32, payload: &[u8]) -> Option<RawFrame> {
    let mut enc = Encoder::new(255, 190);
    let bytes = enc.encode_raw(msgid, &payload[..payload.len().min(255)]);
    FrameParser::new().push(&bytes).pop()
}

/// What the daemon's integration tests share (daemon/tests/common: GCS frames, the fake clock,
/// `SimDaemon` — the services wired to the embedded simulation as `run` wires them), compiled
/// into this crate too so that the fuzz targets drive the daemon exactly as those tests do.
#[path = "../../../daemon/tests/common/mod.rs"]
pub mod common;
pub use common::{clock_at_us, SimDaemon};

// ---------------------------------------------------------------------------------------------
// A cheap vehicle for the framer target (the command target flies the real one).

/// A vehicle that accepts every core command and mission, with a real geodetic home: cheap
/// enough to put every parsed frame of the framer target through `Autopilot::handle`.
pub struct FakeVehicle {
    pub status: akro_core::CoreStatus,
    home: akro_frames::GeoHome,
}

impl Default for FakeVehicle {
    fn default() -> Self {
        Self {
            status: akro_core::CoreStatus {
                nav: akro_core::NavState { att_valid: true, pos_h_valid: true, pos_v_valid: true, ..Default::default() },
                ..Default::default()
            },
            home: akro_frames::GeoHome::DEFAULT,
        }
    }
}

impl Vehicle for FakeVehicle {
    fn kind(&self) -> VehicleKind {
        VehicleKind::Simulated
    }
    /// Simulated sensors that take any level the parameter table allows.
    fn set_sim_noise(&mut self, _values: &akrod::services::param_table::ParamValues) -> Result<(), String> {
        Ok(())
    }
    fn status(&self) -> akro_core::CoreStatus {
        self.status.clone()
    }
    fn command(&mut self, cmd: akro_core::CoreCommand) -> Result<(), akro_core::CommandError> {
        match cmd {
            akro_core::CoreCommand::Arm => self.status.armed = true,
            akro_core::CoreCommand::Disarm { .. } => self.status.armed = false,
            akro_core::CoreCommand::SetMode(m) => self.status.mode = m,
            _ => {}
        }
        Ok(())
    }
    fn take_events(&mut self) -> Vec<akro_core::CoreEvent> {
        Vec::new()
    }
    fn load_mission(&mut self, _items: &[ItemWire]) -> Result<(), MissionRefusal> {
        Ok(())
    }
    fn to_ned(&self, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> Option<[f64; 3]> {
        self.home.try_to_ned(lat_deg, lon_deg, alt_msl_m).ok()
    }
    fn truth(&self) -> Option<akro_frames::TruthState> {
        None
    }
    fn last_sensors(&self) -> Option<akro_frames::SensorFrame> {
        None
    }
}

// ---------------------------------------------------------------------------------------------
// Targets.

/// The MAVLink framer of the ground-station links (daemon/src/wire.rs `FrameParser`), fed in
/// chunks whose sizes the input chooses; every frame it hands out must be CRC-valid and
/// self-consistent (re-parsing its bytes gives it back), and goes through `Autopilot::handle`
/// (with a fake vehicle) as the vehicle task would.
pub fn framer(data: &[u8]) {
    let Some((&ctl, stream)) = data.split_first() else { return };
    let mut p = FrameParser::new();
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = FakeVehicle::default();
    // Chunk sizes 1..=64 from the control byte: split frames, whole datagrams and everything between.
    let chunk = 1 + (ctl as usize & 0x3F);
    let mut t_us = 0u64;
    for (i, c) in stream.chunks(chunk).enumerate() {
        let mut frames = p.push(c);
        // Now and then the line goes quiet (serial resync) or a datagram ends.
        if ctl & 0x40 != 0 && i % 7 == 6 {
            frames.extend(p.resync());
        }
        if ctl & 0x80 != 0 && i % 5 == 4 {
            p.finish();
        }
        assert!(p.pending() <= 4096 + 280, "parser holds {} bytes", p.pending());
        for f in frames {
            check_frame(&f);
            t_us += 20_000;
            let _ = ap.handle(clock_at_us(t_us), &f, &mut v);
            let _ = ap.tick(clock_at_us(t_us), &mut v);
        }
    }
    p.finish();
    assert_eq!(p.pending(), 0);
}

/// A frame from the parser: its bytes parse back to the same frame, its payload decodes or is
/// counted undecodable (no panic), and a decoded message re-encodes to a frame that parses.
fn check_frame(f: &RawFrame) {
    let again = FrameParser::new().push(&f.bytes);
    assert_eq!(again.len(), 1, "a frame's own bytes must parse to one frame");
    assert_eq!(again[0].bytes, f.bytes);
    assert_eq!((again[0].msgid, again[0].sysid, again[0].compid, again[0].seq), (f.msgid, f.sysid, f.compid, f.seq));
    if let Some(m) = f.decode() {
        assert_eq!(m.message_id(), f.msgid);
        let re = akrod::wire::encode_v2(f.sysid, f.compid, f.seq, &m);
        let back = FrameParser::new().push(&re);
        assert_eq!(back.len(), 1, "re-encoded {} does not parse", m.message_name());
    }
}

/// The HIL plant link (daemon/hil): its stream parser (`framing::StreamParser`, decoding on the
/// way) and the codec of the four HIL messages. A message the codec accepts must survive
/// decode → encode → decode unchanged (the codec's "bit for bit" promise; truth within its units).
pub fn hil_codec(data: &[u8]) {
    use akro_hil::codec::*;
    use akro_hil::framing::StreamParser;
    let Some((&ctl, stream)) = data.split_first() else { return };
    let mut p = StreamParser::new();
    let origin = akro_frames::GeoHome::DEFAULT;
    let chunk = 1 + (ctl as usize & 0x7F);
    let mut msgs = Vec::new();
    for c in stream.chunks(chunk) {
        p.push_with(c, |_, m| msgs.push(m));
    }
    if ctl & 0x80 != 0 {
        p.finish();
    }
    // Also read the raw bytes as each HIL message's payload (truncated/zero-extended), so the
    // codec sees every bit pattern even without a valid frame around it.
    for id in [107u32, 113, 93, 115] {
        if let Ok(m) = MavMessage::parse(MavlinkVersion::V2, id, &stream[..stream.len().min(255)]) {
            msgs.push(m);
        }
    }
    for m in msgs {
        match m {
            MavMessage::HIL_SENSOR(d) => {
                if let Ok(s) = decode_sensor(&d) {
                    let enc = encode_sensor(&s.frame, s.reset).expect("a decoded sensor frame re-encodes");
                    let back = decode_sensor(&enc.sensor).expect("a re-encoded sensor frame decodes");
                    assert_eq!(back, s);
                }
            }
            MavMessage::HIL_GPS(d) => {
                if let Ok(g) = decode_gps(&d) {
                    let enc = encode_gps(&g).expect("a decoded GPS fix re-encodes");
                    assert_eq!(decode_gps(&enc).expect("a re-encoded GPS fix decodes"), g);
                }
            }
            MavMessage::HIL_ACTUATOR_CONTROLS(d) => {
                if let Ok(a) = decode_actuators(&d) {
                    let enc = encode_actuators(a.frame_time_us, &a.cmd, a.flags).expect("decoded actuators re-encode");
                    assert_eq!(decode_actuators(&enc).expect("re-encoded actuators decode"), a);
                }
            }
            MavMessage::HIL_STATE_QUATERNION(d) => {
                if let Ok(t) = decode_truth(&d, &origin) {
                    let enc = encode_truth(&t).expect("decoded truth re-encodes");
                    let back = decode_truth(&enc, &origin).expect("re-encoded truth decodes");
                    for (a, b) in t.vel_ned_m_s.iter().zip(&back.vel_ned_m_s) {
                        assert!((a - b).abs() <= 0.006, "velocity {a} → {b}");
                    }
                }
            }
            _ => {}
        }
    }
}

/// Kinds of the mission target's records.
pub mod mission_kind {
    pub const COUNT: u8 = 0;
    pub const ITEM: u8 = 1;
    pub const ITEM_INT: u8 = 2;
    pub const REQUEST: u8 = 3;
    pub const REQUEST_INT: u8 = 4;
    pub const REQUEST_LIST: u8 = 5;
    pub const ACK: u8 = 6;
    pub const CLEAR_ALL: u8 = 7;
    /// payload[0..2]: advance the clock by that many ms, then `poll` (timeouts, retries).
    pub const ADVANCE: u8 = 8;
    /// payload[0] bit 0: the accept hook refuses (1) or accepts (0) the next complete mission.
    pub const REFUSE: u8 = 9;
    /// payload[0]: the sender's component id from now on (two GCSs talking at once).
    pub const PEER: u8 = 10;
    pub const N: u8 = 11;
}

/// The mission protocol server (daemon/src/services/mission.rs), stateful: any sequence of
/// MISSION_COUNT/ITEM/ITEM_INT/REQUEST/REQUEST_INT/REQUEST_LIST/ACK/CLEAR_ALL from one or two
/// peers, with time passing and the accept hook refusing or not. Invariants: the stored mission
/// changes only to a list the hook accepted (or to empty on an accepted clear), never beyond
/// `max_items`; every reply goes to a peer that spoke.
pub fn mission(data: &[u8]) {
    use mission_kind as k;
    let cfg = MissionConfig { max_items: 64, ..MissionConfig::default() };
    let mut s = MissionServer::new(cfg);
    let mut now_us = 1_000_000u64;
    let mut refuse = false;
    let mut peer = (255u8, 190u8);
    let mut peers = vec![peer];
    for (kind, pl) in records(data) {
        let msgid = match kind % k::N {
            k::COUNT => 44,
            k::ITEM => 39,
            k::ITEM_INT => 73,
            k::REQUEST => 40,
            k::REQUEST_INT => 51,
            k::REQUEST_LIST => 43,
            k::ACK => 47,
            k::CLEAR_ALL => 45,
            k::ADVANCE => {
                let ms = u16::from_le_bytes([pl.first().copied().unwrap_or(0), pl.get(1).copied().unwrap_or(0)]);
                now_us += ms as u64 * 1000;
                for r in s.poll(now_us) {
                    assert!(r.to.map_or(true, |p| peers.contains(&p)), "poll answered {:?}, who never spoke", r.to);
                }
                continue;
            }
            k::REFUSE => {
                refuse = pl.first().map_or(false, |b| b & 1 == 1);
                continue;
            }
            _ => {
                peer = (255, pl.first().copied().unwrap_or(190));
                if !peers.contains(&peer) {
                    peers.push(peer);
                }
                continue;
            }
        };
        let Some(mut f) = gcs_frame(msgid, pl) else { continue };
        f.compid = peer.1;
        let before = s.items().to_vec();
        // The load hook: a list (an upload) or none (a clear), refused or taken.
        let mut accepted: Option<Vec<ItemWire>> = None;
        let mut offered = false;
        let mut accept = |items: &[ItemWire]| {
            offered = true;
            if refuse {
                Err(MissionRefusal { code: 1, text: "refused by the fuzz harness".into() })
            } else {
                accepted = Some(items.to_vec());
                Ok(())
            }
        };
        let replies = s.handle(now_us, peer, &f, &mut accept);
        for r in &replies {
            assert!(r.to.map_or(true, |p| peers.contains(&p)), "answered {:?}, who never spoke", r.to);
        }
        let after = s.items();
        assert!(after.len() <= cfg.max_items as usize, "{} items stored (max {})", after.len(), cfg.max_items);
        if let Some(list) = accepted {
            // (A clear is the empty list.)
            assert!(same_items(after, &list), "the stored mission is not the accepted list:\n{after:?}\n{list:?}");
        } else {
            assert!(same_items(after, &before), "the mission changed without an accepted upload (offered: {offered})");
        }
        now_us += 1000;
    }
}

/// Item lists equal field by field, floats by their bits (a NaN parameter equals itself).
fn same_items(a: &[ItemWire], b: &[ItemWire]) -> bool {
    let key = |i: &ItemWire| {
        (i.seq, i.frame, i.command, i.current, i.autocontinue, i.x, i.y, i.mission_type, i.target_system, i.target_component, i.params.map(f32::to_bits), i.z.to_bits())
    };
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| key(x) == key(y))
}

/// Kinds of the params target's records.
pub mod params_kind {
    pub const SET: u8 = 0;
    pub const REQUEST_READ: u8 = 1;
    pub const REQUEST_LIST: u8 = 2;
    /// payload[0] bit 0: the apply hook (the core) refuses (1) or takes (0) the next changes.
    pub const REFUSE: u8 = 3;
    pub const N: u8 = 4;
}

/// The parameter protocol server (daemon/src/services/params.rs), stateful: any sequence of
/// PARAM_SET / PARAM_REQUEST_READ / PARAM_REQUEST_LIST with the apply hook refusing or not.
/// Invariants: every stored value passes the table's check; a value changes only through an
/// applied PARAM_SET that names it; the persisted form (`to_toml`) loads back to the same values.
pub fn params(data: &[u8]) {
    use params_kind as k;
    let mut s = ParamStore::new();
    let mut refuse = false;
    for (kind, pl) in records(data) {
        let msgid = match kind % k::N {
            k::SET => 23,
            k::REQUEST_READ => 20,
            k::REQUEST_LIST => 21,
            _ => {
                refuse = pl.first().map_or(false, |b| b & 1 == 1);
                continue;
            }
        };
        let Some(f) = gcs_frame(msgid, pl) else { continue };
        let before = s.values;
        let mut applied = None;
        let out = s.handle_with(&f, (1, 1), |_v: &ParamValues, i| {
            if refuse {
                Err("refused by the fuzz harness".into())
            } else {
                applied = Some(i);
                Ok(())
            }
        });
        if let Some(i) = out.changed {
            assert_eq!(applied, Some(i), "changed {} without the apply hook", PARAMS[i].name);
        }
        for (i, p) in PARAMS.iter().enumerate() {
            let (a, b) = (before.get(i).unwrap(), s.values.get(i).unwrap());
            if a.to_bits() != b.to_bits() {
                assert_eq!(out.changed, Some(i), "{} changed from {a} to {b} without being reported", p.name);
            }
            if let Err(e) = ParamStore::check(i, b) {
                panic!("stored {} = {b} fails its own check: {e}", p.name);
            }
        }
        for m in &out.send {
            if let MavMessage::PARAM_VALUE(d) = m {
                assert_eq!(d.param_count as usize, PARAMS.len());
                assert!((d.param_index as usize) < PARAMS.len());
            }
        }
    }
    // Persistence round trip: what the daemon writes, it reads back, bit for bit.
    let text = s.to_toml();
    let mut back = ParamStore::new();
    back.load_toml("params.toml", &text).unwrap_or_else(|e| panic!("own params file refused: {e}\n{text}"));
    for (i, p) in PARAMS.iter().enumerate() {
        assert_eq!(back.values.get(i).unwrap().to_bits(), s.values.get(i).unwrap().to_bits(), "{} does not survive to_toml/load_toml", p.name);
    }
}

/// Kinds of the command target's records (a MAVLink message unless said otherwise).
pub mod command_kind {
    pub const COMMAND_LONG: u8 = 0;
    pub const COMMAND_INT: u8 = 1;
    pub const SET_POSITION_TARGET_LOCAL_NED: u8 = 2;
    pub const SET_POSITION_TARGET_GLOBAL_INT: u8 = 3;
    pub const SET_MODE: u8 = 4;
    pub const MANUAL_CONTROL: u8 = 5;
    pub const HEARTBEAT: u8 = 6;
    pub const MISSION_SET_CURRENT: u8 = 7;
    pub const MISSION_COUNT: u8 = 8;
    pub const MISSION_ITEM_INT: u8 = 9;
    pub const PARAM_SET: u8 = 10;
    /// payload[0]: step the simulation that many control steps (each followed by the services' tick).
    pub const STEP: u8 = 11;
    pub const N: u8 = 12;
}

/// Most control steps one input may run (120 s at 50 Hz): bounds the time of one execution.
pub const COMMANDS_MAX_STEPS: u32 = 6000;

/// The command path: `Autopilot::handle` with COMMAND_LONG / COMMAND_INT / SET_POSITION_TARGET_*
/// / SET_MODE / MANUAL_CONTROL (and the odd mission and parameter message) against the real
/// embedded simulation (flight core + plant, `Helicopter`, wired as daemon/tests/common
/// `SimDaemon`), stepping the simulation between messages. Invariants: no panic, the simulation
/// never fails a step (a plant error ends the daemon's vehicle task), the core's estimate stays
/// finite. Slow (a real flight per input): see [`commands_fake`] for the fast variant.
pub fn commands(data: &[u8]) {
    let mut d = SimDaemon::new(7);
    drive_commands(data, &mut d);
    // Let what was commanded play out for a second.
    for _ in 0..50 {
        Daemon::step(&mut d);
    }
}

/// The same input as [`commands`] against [`FakeVehicle`] (every core command accepted, a
/// "step" is the services' tick 20 ms later): the command decoding, mode, setpoint and mission
/// paths of `Autopilot` at libFuzzer speed, without the flight core.
pub fn commands_fake(data: &[u8]) {
    let mut d = FakeDaemon { ap: Autopilot::new(1, ParamStore::new()), v: FakeVehicle::default(), t_us: 0 };
    drive_commands(data, &mut d);
}

/// What the command target drives: a daemon that takes frames and steps.
pub trait Daemon {
    fn send(&mut self, f: &RawFrame);
    fn step(&mut self);
    /// Most steps one input may run: bounds the time of one execution.
    fn max_steps(&self) -> u32 {
        COMMANDS_MAX_STEPS
    }
}

/// The services around [`FakeVehicle`], time advancing 20 ms a step.
pub struct FakeDaemon {
    pub ap: Autopilot,
    pub v: FakeVehicle,
    pub t_us: u64,
}

impl Daemon for FakeDaemon {
    fn send(&mut self, f: &RawFrame) {
        let _ = self.ap.handle(clock_at_us(self.t_us), f, &mut self.v);
    }
    fn step(&mut self) {
        self.t_us += 20_000;
        let _ = self.ap.tick(clock_at_us(self.t_us), &mut self.v);
    }
    /// 10 s: the fake needs no EKF settling, and GCS-loss and protocol timeouts are shorter.
    fn max_steps(&self) -> u32 {
        500
    }
}

/// Feed the records of `data` to `d` (the body of both command targets).
pub fn drive_commands(data: &[u8], d: &mut impl Daemon) {
    use command_kind as k;
    let mut steps = 0u32;
    let max_steps = d.max_steps();
    for (kind, pl) in records(data) {
        let msgid = match kind % k::N {
            k::COMMAND_LONG => 76,
            k::COMMAND_INT => 75,
            k::SET_POSITION_TARGET_LOCAL_NED => 84,
            k::SET_POSITION_TARGET_GLOBAL_INT => 86,
            k::SET_MODE => 11,
            k::MANUAL_CONTROL => 69,
            k::HEARTBEAT => 0,
            k::MISSION_SET_CURRENT => 41,
            k::MISSION_COUNT => 44,
            k::MISSION_ITEM_INT => 73,
            k::PARAM_SET => 23,
            _ => {
                let n = pl.first().copied().unwrap_or(1) as u32;
                for _ in 0..n {
                    if steps >= max_steps {
                        break;
                    }
                    d.step();
                    steps += 1;
                }
                continue;
            }
        };
        let Some(f) = gcs_frame(msgid, pl) else { continue };
        d.send(&f);
    }
}

impl Daemon for SimDaemon {
    fn send(&mut self, f: &RawFrame) {
        let _ = SimDaemon::send(self, f);
    }

    /// One control step (a failed simulation step panics: it would end the vehicle task), and
    /// the estimate must stay finite.
    fn step(&mut self) {
        SimDaemon::step(self);
        let st = self.v.status();
        let n = &st.nav;
        assert!(n.pos_ned_m.iter().chain(&n.vel_ned_m_s).all(|x| x.is_finite()), "non-finite estimate: {n:?}");
    }
}

/// The persisted mission (daemon/src/mission_file.rs, QGC WPL 110). Whatever it parses must be
/// written back (`to_wpl`) to a file that parses to the same items, and the fence/rally checks
/// the start-up runs on a loaded plan must not panic.
pub fn wpl(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(items) = akrod::mission_file::from_wpl(text) else { return };
    let back = akrod::mission_file::from_wpl(&akrod::mission_file::to_wpl(&items)).expect("to_wpl output parses");
    assert_eq!(back.len(), items.len());
    for (a, b) in items.iter().zip(&back) {
        assert_eq!((a.seq, a.frame, a.command, a.current, a.autocontinue, a.x, a.y), (b.seq, b.frame, b.command, b.current, b.autocontinue, b.x, b.y));
        for (p, q) in a.params.iter().chain([&a.z]).zip(b.params.iter().chain([&b.z])) {
            assert!(p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()), "{p} → {q}");
        }
    }
    let mut s = MissionServer::new(MissionConfig::default());
    for mt in [akrod::decode::MISSION_TYPE_FENCE, akrod::decode::MISSION_TYPE_RALLY] {
        let _ = s.set_plan(mt, items.clone());
    }
}

/// The persisted parameters (`ParamStore::load_toml`): a file it accepts holds only values the
/// table accepts, and round-trips through `to_toml`.
pub fn params_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let mut s = ParamStore::new();
    if s.load_toml("params.toml", text).is_err() {
        return;
    }
    for (i, p) in PARAMS.iter().enumerate() {
        let v = s.values.get(i).unwrap();
        if let Err(e) = ParamStore::check(i, v) {
            panic!("loaded {} = {v} fails its check: {e}", p.name);
        }
    }
    let mut back = ParamStore::new();
    back.load_toml("params.toml", &s.to_toml()).expect("own params file loads");
    for i in 0..PARAMS.len() {
        assert_eq!(back.values.get(i).unwrap().to_bits(), s.values.get(i).unwrap().to_bits());
    }
}

/// The controller files (`ControllerSet::from_toml_str`, `--controllers`).
pub fn controllers_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = akro_core::ControllerSet::from_toml_str(text);
}

/// The airframe files (`HeliParams::from_toml_str`, `--plant-airframe`, sim-plant).
pub fn heli_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = akro_params::HeliParams::from_toml_str(text);
}

// ---------------------------------------------------------------------------------------------
// The stable smoke run's mutator.

/// Byte patterns worth planting: NaN, ±inf, f32 extremes, i32 extremes and ±90° in 1e-7 deg, 21196.
const INTERESTING: &[[u8; 4]] = &[
    [0x00, 0x00, 0xC0, 0x7F], // NaN
    [0x00, 0x00, 0x80, 0x7F], // +inf
    [0x00, 0x00, 0x80, 0xFF], // -inf
    [0xFF, 0xFF, 0x7F, 0x7F], // f32::MAX
    [0x01, 0x00, 0x00, 0x00], // subnormal / 1
    [0xFF, 0xFF, 0xFF, 0x7F], // i32::MAX
    [0x00, 0x00, 0x00, 0x80], // i32::MIN / -0.0
    [0x00, 0xE9, 0xA4, 0x35], // 900000000
    [0x00, 0x17, 0x5B, 0xCA], // -900000000
    [0x00, 0x98, 0xA5, 0x46], // 21196.0
    [0x00, 0x00, 0x00, 0x00],
    [0xFF, 0xFF, 0xFF, 0xFF],
];

/// One pseudo-random mutation of `seed` (flip, set, plant an interesting value, insert, delete,
/// duplicate or splice a range), a few times over: the stable stand-in for libFuzzer.
pub fn mutate(seed: &[u8], other: &[u8], rng: &mut impl rand::Rng) -> Vec<u8> {
    let mut d = seed.to_vec();
    let rounds = rng.gen_range(1..=8);
    for _ in 0..rounds {
        let n = d.len();
        match rng.gen_range(0..8) {
            0 if n > 0 => {
                let i = rng.gen_range(0..n);
                d[i] ^= 1 << rng.gen_range(0..8);
            }
            1 if n > 0 => {
                let i = rng.gen_range(0..n);
                d[i] = rng.gen();
            }
            2 if n >= 4 => {
                let i = rng.gen_range(0..=n - 4);
                d[i..i + 4].copy_from_slice(&INTERESTING[rng.gen_range(0..INTERESTING.len())]);
            }
            3 => {
                let i = rng.gen_range(0..=n);
                let k = rng.gen_range(1..=8);
                for _ in 0..k {
                    d.insert(i, rng.gen());
                }
            }
            4 if n > 0 => {
                let i = rng.gen_range(0..n);
                let k = rng.gen_range(1..=(n - i).min(16));
                d.drain(i..i + k);
            }
            5 if n > 0 => {
                let i = rng.gen_range(0..n);
                let k = rng.gen_range(1..=(n - i).min(64));
                let piece = d[i..i + k].to_vec();
                let at = rng.gen_range(0..=d.len());
                d.splice(at..at, piece);
            }
            6 if !other.is_empty() => {
                let i = rng.gen_range(0..other.len());
                let k = rng.gen_range(1..=(other.len() - i).min(128));
                let at = rng.gen_range(0..=d.len());
                d.splice(at..at, other[i..i + k].iter().copied());
            }
            _ if n > 0 => {
                // Text inputs: swap in a character that matters to TOML/WPL.
                let i = rng.gen_range(0..n);
                const CHARS: &[u8] = b"0123456789.-+eE\n\t =[]\"#infa";
                d[i] = CHARS[rng.gen_range(0..CHARS.len())];
            }
            _ => d.push(rng.gen()),
        }
    }
    d.truncate(64 * 1024);
    d
}
