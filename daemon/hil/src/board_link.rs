//! Daemon side of the plant link (`--board`): turns HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION
//! from a flight board or the `sim-plant` process into `SensorFrame`s and `TruthState`s, answers
//! each frame with HIL_ACTUATOR_CONTROLS, and watches the link. Pure: the shell passes the
//! monotonic time `now_us` and the received bytes, and writes out what it gets back.
//!
//! Rules (docs/hil.md):
//! - Only messages from the plant's system id are used; others are rejected and counted.
//! - HIL_SENSOR time_usec must increase strictly; equal → duplicate, smaller → out of order,
//!   both rejected (never passed on). A duplicate of the frame last answered means the plant
//!   lost our reply: the reply is sent again (the core does not see the frame twice).
//! - A frame with HIL_SENSOR_UPDATED_RESET, or a frame whose time restarts after a link loss,
//!   begins a new plant session ([`BoardEvent::PlantReset`]).
//! - A HIL_GPS rides with the first accepted HIL_SENSOR whose time_usec ≥ the fix time that
//!   arrives after it; a plant sends it just before that HIL_SENSOR (a fix sent after its
//!   sensor frame goes with the next frame).
//! - A RAW_RPM (index 0: the main rotor) rides with the next accepted HIL_SENSOR the same way
//!   (a plant sends it just before); other indices are ignored, a bad reading is rejected.
//! - No accepted HIL_SENSOR for more than `silence_timeout_us` → [`BoardEvent::LinkLost`] (the
//!   failsafe trigger) once; the next accepted frame → [`BoardEvent::LinkRestored`].
//! - Lockstep: a frame not answered within `reply_timeout_us` → [`BoardEvent::ReplyMissing`].

use akro_frames::{ActuatorCmd, GeoHome, GpsFix, SensorFrame, TruthState};
use mavlink::dialects::common::{MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA};

use crate::codec::{decode_gps, decode_rpm, decode_sensor, decode_truth, encode_actuators, ActuatorFlags, CodecError};
use crate::framing::{FrameEncoder, Sender, StreamParser};

/// Default system id of a plant (sim-plant `--sysid`).
pub const DEFAULT_PLANT_SYSID: u8 = 1;
/// Component id of the plant (MAV_COMP_ID_AUTOPILOT1 on a board; sim-plant uses the same).
pub const DEFAULT_PLANT_COMPID: u8 = 1;

#[derive(Debug, Clone, PartialEq)]
pub struct BoardLinkConfig {
    /// System id the plant must send from; None: lock onto the first HIL sender seen (and again
    /// after a plant reset).
    pub plant_sysid: Option<u8>,
    /// Our identity on the link.
    pub own_sysid: u8,
    pub own_compid: u8,
    /// The plant waits for our reply (sets the LOCKSTEP flag, enables reply watching).
    pub lockstep: bool,
    /// Link silence that triggers the failsafe event [µs] (NOTES/brief: 100 ms).
    pub silence_timeout_us: u64,
    /// Lockstep: longest time between a frame and its reply [µs].
    pub reply_timeout_us: u64,
    /// HEARTBEAT period toward the plant [µs] (also tells a UDP plant where we are).
    pub heartbeat_period_us: u64,
    /// NED origin for decoded truth positions (the daemon's home).
    pub origin: GeoHome,
}

impl Default for BoardLinkConfig {
    fn default() -> Self {
        Self {
            plant_sysid: Some(DEFAULT_PLANT_SYSID),
            own_sysid: 1,
            own_compid: 1,
            lockstep: true,
            silence_timeout_us: 100_000,
            reply_timeout_us: 50_000,
            heartbeat_period_us: 1_000_000,
            origin: GeoHome::DEFAULT,
        }
    }
}

/// Why a received message was not passed on.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejected {
    WrongSystem { sysid: u8 },
    Duplicate { time_us: u64 },
    OutOfOrder { time_us: u64, last_us: u64 },
    Invalid(CodecError),
}

/// What the link tells the shell.
#[derive(Debug, Clone, PartialEq)]
pub enum BoardEvent {
    /// A new sensor frame for the flight core (answer it with [`HilBoardLink::reply`]).
    Frame(SensorFrame),
    /// Truth from a simulated plant (HIL_STATE_QUATERNION).
    Truth(TruthState),
    Rejected(Rejected),
    /// No accepted frame for longer than the silence timeout: failsafe.
    LinkLost { silent_us: u64 },
    /// Frames flow again after a loss.
    LinkRestored { silent_us: u64 },
    /// The plant started a new session (RESET flag or restarted timeline).
    PlantReset,
    /// Lockstep: the frame of `frame_time_us` has not been answered for `waited_us`.
    ReplyMissing { frame_time_us: u64, waited_us: u64 },
    /// Bytes to write to the link (heartbeat, repeated reply).
    Send(Vec<u8>),
}

/// Counters (SYS_STATUS errors_comm / drop_rate_comm and stderr stats).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct BoardLinkStats {
    pub frames_received: u64,
    pub frames_accepted: u64,
    pub duplicates: u64,
    pub out_of_order: u64,
    pub invalid: u64,
    pub wrong_sysid: u64,
    pub gps_accepted: u64,
    pub gps_rejected: u64,
    /// A pending fix was replaced by a newer one before a sensor frame took it.
    pub gps_overwritten: u64,
    pub truth_received: u64,
    pub replies_sent: u64,
    pub replies_repeated: u64,
    pub replies_missing: u64,
    /// Longest time between a frame's arrival and our reply to it [µs].
    pub max_reply_delay_us: u64,
    /// Frames superseded by a newer frame before we answered them.
    pub frames_unanswered: u64,
    pub link_losses: u64,
    pub reconnects: u64,
    pub plant_resets: u64,
}

/// Daemon-side HIL link state machine.
#[derive(Debug, Clone)]
pub struct HilBoardLink {
    cfg: BoardLinkConfig,
    parser: StreamParser,
    enc: FrameEncoder,
    stats: BoardLinkStats,
    plant_sysid: Option<u8>,
    last_frame_us: Option<u64>,
    last_gps_us: Option<u64>,
    last_truth_us: Option<u64>,
    pending_gps: Option<GpsFix>,
    /// Fix received since the last HIL_SENSOR, judged when the next one arrives.
    bundle_gps: Option<GpsFix>,
    /// Rotor speed reading (RAW_RPM) received since the last HIL_SENSOR: it rides with the next.
    bundle_rpm: Option<f32>,
    last_rx_us: Option<u64>,
    lost: bool,
    /// (frame time, wall time it arrived, reported missing)
    awaiting: Option<(u64, u64, bool)>,
    last_reply: Option<(u64, Vec<u8>)>,
    next_heartbeat_us: u64,
    armed: bool,
}

impl HilBoardLink {
    pub fn new(cfg: BoardLinkConfig) -> Self {
        Self {
            parser: StreamParser::new(),
            enc: FrameEncoder::new(cfg.own_sysid, cfg.own_compid),
            stats: BoardLinkStats::default(),
            plant_sysid: cfg.plant_sysid,
            last_frame_us: None,
            last_gps_us: None,
            last_truth_us: None,
            pending_gps: None,
            bundle_gps: None,
            bundle_rpm: None,
            last_rx_us: None,
            lost: false,
            awaiting: None,
            last_reply: None,
            next_heartbeat_us: 0,
            armed: false,
            cfg,
        }
    }

    pub fn config(&self) -> &BoardLinkConfig {
        &self.cfg
    }

    pub fn stats(&self) -> &BoardLinkStats {
        &self.stats
    }

    pub fn parser_stats(&self) -> &crate::framing::ParserStats {
        self.parser.stats()
    }

    /// True while frames arrive (after the first one, until a silence).
    pub fn is_connected(&self) -> bool {
        self.last_rx_us.is_some() && !self.lost
    }

    /// SYS_STATUS errors_comm: corrupt frames plus rejected messages (saturating).
    pub fn errors_comm(&self) -> u16 {
        let p = self.parser.stats();
        let s = &self.stats;
        let n = p.bad_crc + p.undecodable + s.duplicates + s.out_of_order + s.invalid + s.wrong_sysid + s.gps_rejected;
        n.min(u16::MAX as u64) as u16
    }

    /// SYS_STATUS drop_rate_comm [c%]: share of received sensor frames not passed on.
    pub fn drop_rate_comm(&self) -> u16 {
        let s = &self.stats;
        if s.frames_received == 0 {
            return 0;
        }
        ((s.frames_received - s.frames_accepted) * 10_000 / s.frames_received) as u16
    }

    /// The shell received `bytes` at `now_us`.
    pub fn on_bytes(&mut self, now_us: u64, bytes: &[u8]) -> Vec<BoardEvent> {
        let mut out = Vec::new();
        let mut msgs = Vec::new();
        self.parser.push_with(bytes, |s, m| msgs.push((s, m)));
        for (s, m) in msgs {
            self.handle(now_us, s, &m, &mut out);
        }
        out
    }

    /// A message already parsed by the shell.
    pub fn on_message(&mut self, now_us: u64, sender: Sender, msg: &MavMessage) -> Vec<BoardEvent> {
        let mut out = Vec::new();
        self.handle(now_us, sender, msg, &mut out);
        out
    }

    /// A new connection (serial reopened, TCP reconnected): drop partial bytes.
    pub fn on_reconnect(&mut self) {
        self.parser.reset();
    }

    /// Answer the latest frame with `cmd`; returns the bytes to write. Err when no frame was
    /// received yet or `cmd` is not finite / out of [−1, 1].
    pub fn reply(&mut self, now_us: u64, cmd: &ActuatorCmd, armed: bool) -> Result<Vec<u8>, HilLinkError> {
        let t = self.last_frame_us.ok_or(HilLinkError::NoFrame)?;
        let d = encode_actuators(t, cmd, ActuatorFlags { armed, lockstep: self.cfg.lockstep })?;
        if let Some((ft, at, _)) = self.awaiting.filter(|a| a.0 == t) {
            debug_assert_eq!(ft, t);
            self.stats.max_reply_delay_us = self.stats.max_reply_delay_us.max(now_us.saturating_sub(at));
        }
        let bytes = self.enc.encode(&MavMessage::HIL_ACTUATOR_CONTROLS(d));
        self.awaiting = None;
        self.armed = armed;
        self.stats.replies_sent += 1;
        self.last_reply = Some((t, bytes.clone()));
        Ok(bytes)
    }

    /// Time-driven events: heartbeat, silence, missing reply.
    pub fn poll(&mut self, now_us: u64) -> Vec<BoardEvent> {
        let mut out = Vec::new();
        if now_us >= self.next_heartbeat_us {
            self.next_heartbeat_us = now_us + self.cfg.heartbeat_period_us;
            let mut base = MavModeFlag::MAV_MODE_FLAG_HIL_ENABLED | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
            if self.armed {
                base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
            }
            let hb = HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_HELICOPTER,
                autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
                base_mode: base,
                system_status: if self.armed { MavState::MAV_STATE_ACTIVE } else { MavState::MAV_STATE_STANDBY },
                mavlink_version: 3,
            };
            out.push(BoardEvent::Send(self.enc.encode(&MavMessage::HEARTBEAT(hb))));
        }
        if let Some(rx) = self.last_rx_us {
            let silent = now_us.saturating_sub(rx);
            if !self.lost && silent > self.cfg.silence_timeout_us {
                self.lost = true;
                self.stats.link_losses += 1;
                out.push(BoardEvent::LinkLost { silent_us: silent });
            }
        }
        if self.cfg.lockstep {
            if let Some((t, at, reported)) = &mut self.awaiting {
                let waited = now_us.saturating_sub(*at);
                if !*reported && waited > self.cfg.reply_timeout_us {
                    *reported = true;
                    self.stats.replies_missing += 1;
                    out.push(BoardEvent::ReplyMissing { frame_time_us: *t, waited_us: waited });
                }
            }
        }
        out
    }

    fn accept_sender(&mut self, sender: Sender, out: &mut Vec<BoardEvent>) -> bool {
        match self.plant_sysid {
            Some(id) if id != sender.sysid => {
                self.stats.wrong_sysid += 1;
                out.push(BoardEvent::Rejected(Rejected::WrongSystem { sysid: sender.sysid }));
                false
            }
            Some(_) => true,
            None => {
                self.plant_sysid = Some(sender.sysid);
                true
            }
        }
    }

    fn new_session(&mut self, out: &mut Vec<BoardEvent>) {
        self.last_frame_us = None;
        self.last_gps_us = None;
        self.last_truth_us = None;
        self.pending_gps = None;
        self.awaiting = None;
        self.last_reply = None;
        self.stats.plant_resets += 1;
        out.push(BoardEvent::PlantReset);
    }

    fn take_gps(&mut self, fix: GpsFix, out: &mut Vec<BoardEvent>) {
        if let Some(last) = self.last_gps_us {
            if fix.time_us <= last {
                self.stats.gps_rejected += 1;
                let r = if fix.time_us == last {
                    Rejected::Duplicate { time_us: fix.time_us }
                } else {
                    Rejected::OutOfOrder { time_us: fix.time_us, last_us: last }
                };
                out.push(BoardEvent::Rejected(r));
                return;
            }
        }
        if self.pending_gps.is_some() {
            self.stats.gps_overwritten += 1;
        }
        self.last_gps_us = Some(fix.time_us);
        self.pending_gps = Some(fix);
        self.stats.gps_accepted += 1;
    }

    fn handle(&mut self, now_us: u64, sender: Sender, msg: &MavMessage, out: &mut Vec<BoardEvent>) {
        match msg {
            MavMessage::HIL_SENSOR(d) => {
                self.stats.frames_received += 1;
                if !self.accept_sender(sender, out) {
                    return;
                }
                let dec = match decode_sensor(d) {
                    Ok(dec) => dec,
                    Err(e) => {
                        self.stats.invalid += 1;
                        out.push(BoardEvent::Rejected(Rejected::Invalid(e)));
                        return;
                    }
                };
                let t = dec.frame.time_us;
                let restarted = self.lost && self.last_frame_us.is_some_and(|last| t < last);
                if dec.reset || restarted {
                    self.new_session(out);
                }
                if let Some(last) = self.last_frame_us {
                    if t == last {
                        self.stats.duplicates += 1;
                        self.bundle_gps = None;
                        self.bundle_rpm = None;
                        out.push(BoardEvent::Rejected(Rejected::Duplicate { time_us: t }));
                        if let Some((rt, bytes)) = &self.last_reply {
                            if *rt == t {
                                self.stats.replies_repeated += 1;
                                out.push(BoardEvent::Send(bytes.clone()));
                            }
                        }
                        return;
                    }
                    if t < last {
                        self.stats.out_of_order += 1;
                        self.bundle_gps = None;
                        self.bundle_rpm = None;
                        out.push(BoardEvent::Rejected(Rejected::OutOfOrder { time_us: t, last_us: last }));
                        return;
                    }
                }
                if self.lost {
                    self.lost = false;
                    self.stats.reconnects += 1;
                    out.push(BoardEvent::LinkRestored { silent_us: now_us.saturating_sub(self.last_rx_us.unwrap_or(now_us)) });
                }
                if self.awaiting.is_some() {
                    self.stats.frames_unanswered += 1;
                }
                if let Some(fix) = self.bundle_gps.take() {
                    self.take_gps(fix, out);
                }
                let mut frame = dec.frame;
                frame.rpm = self.bundle_rpm.take();
                if self.pending_gps.is_some_and(|g| g.time_us <= t) {
                    frame.gps = self.pending_gps.take();
                }
                self.last_frame_us = Some(t);
                self.last_rx_us = Some(now_us);
                self.awaiting = Some((t, now_us, false));
                self.stats.frames_accepted += 1;
                out.push(BoardEvent::Frame(frame));
            }
            MavMessage::HIL_GPS(d) => {
                if !self.accept_sender(sender, out) {
                    self.stats.gps_rejected += 1;
                    return;
                }
                let fix = match decode_gps(d) {
                    Ok(f) => f,
                    Err(e) => {
                        self.stats.gps_rejected += 1;
                        out.push(BoardEvent::Rejected(Rejected::Invalid(e)));
                        return;
                    }
                };
                // Judged with the next HIL_SENSOR: a RESET in that frame starts a new session the
                // fix belongs to.
                if self.bundle_gps.replace(fix).is_some() {
                    self.stats.gps_overwritten += 1;
                }
            }
            MavMessage::RAW_RPM(d) => {
                if !self.accept_sender(sender, out) {
                    return;
                }
                match decode_rpm(d) {
                    Ok(Some(rpm)) => self.bundle_rpm = Some(rpm),
                    Ok(None) => {}
                    Err(e) => {
                        self.stats.invalid += 1;
                        out.push(BoardEvent::Rejected(Rejected::Invalid(e)));
                    }
                }
            }
            MavMessage::HIL_STATE_QUATERNION(d) => {
                if !self.accept_sender(sender, out) {
                    return;
                }
                if self.last_truth_us.is_some_and(|last| d.time_usec <= last) {
                    return; // truth is advisory: stale copies are dropped quietly
                }
                match decode_truth(d, &self.cfg.origin) {
                    Ok(t) => {
                        self.last_truth_us = Some(t.time_us);
                        self.stats.truth_received += 1;
                        out.push(BoardEvent::Truth(t));
                    }
                    Err(e) => {
                        self.stats.invalid += 1;
                        out.push(BoardEvent::Rejected(Rejected::Invalid(e)));
                    }
                }
            }
            _ => {}
        }
    }
}

/// Errors of the link API.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HilLinkError {
    #[error("no sensor frame received yet: nothing to answer")]
    NoFrame,
    #[error(transparent)]
    Codec(#[from] CodecError),
}
