//! Plant side of the HIL link (the `sim-plant` process, or a test double of a board): decides
//! when the plant steps, with which command, and what to send. Pure: the shell passes its
//! monotonic time and the received bytes, steps its plant when told, and writes the bytes.
//!
//! - Lockstep (default): after frame k is sent the plant waits for the HIL_ACTUATOR_CONTROLS
//!   whose time_usec equals frame k's time, then steps to k+1 with that command. With
//!   `speedup` > 0 the steps are paced to `speedup` × real time, with 0 as fast as replies come.
//!   A frame without a reply for `resend_after_us` is sent again (UDP may lose datagrams).
//! - Free-running: the plant steps every `frame_period_us / speedup` of wall time holding the
//!   last command received; a step without a new reply since the previous one is a gap
//!   (counted and flagged).
//! - The very first step (to the first frame) uses the neutral command, as the embedded loop.

use akro_frames::{ActuatorCmd, SensorFrame, TruthState};
use mavlink::dialects::common::{MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA};

use crate::codec::{decode_actuators, encode_sensor, encode_truth, CodecError};
use crate::framing::{FrameEncoder, Sender, StreamParser};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantMode {
    Lockstep,
    FreeRun,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlantServerConfig {
    pub mode: PlantMode,
    /// One IMU period [µs] (50 Hz: 20 000).
    pub frame_period_us: u64,
    /// Simulated time per wall time; 0 (lockstep only) = as fast as the daemon answers.
    pub speedup: f64,
    /// Only replies from this system id are used (None: any).
    pub daemon_sysid: Option<u8>,
    pub own_sysid: u8,
    pub own_compid: u8,
    /// Lockstep: re-send the current frame when its reply is this late [µs].
    pub resend_after_us: u64,
    pub heartbeat_period_us: u64,
    /// Send HIL_STATE_QUATERNION (truth) with every frame.
    pub send_truth: bool,
}

impl Default for PlantServerConfig {
    fn default() -> Self {
        Self {
            mode: PlantMode::Lockstep,
            frame_period_us: 20_000,
            speedup: 1.0,
            daemon_sysid: None,
            own_sysid: crate::board_link::DEFAULT_PLANT_SYSID,
            own_compid: crate::board_link::DEFAULT_PLANT_COMPID,
            resend_after_us: 500_000,
            heartbeat_period_us: 1_000_000,
            send_truth: true,
        }
    }
}

/// What the shell does next.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantAction {
    /// Step the plant by one frame period holding `cmd`, then hand the frame to
    /// [`HilPlantServer::frame_bytes`]. `gap`: free-running and no new command since last step.
    Step { cmd: ActuatorCmd, gap: bool },
    /// Write these bytes (heartbeat, re-sent frame).
    Send(Vec<u8>),
    /// Nothing to do before `until_us` unless bytes arrive.
    Wait { until_us: u64 },
}

#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct PlantServerStats {
    pub frames_sent: u64,
    pub replies_accepted: u64,
    /// Replies to an older frame than the current one (late or repeated).
    pub replies_stale: u64,
    /// Replies with a time_usec no frame had, wrong sysid, or bad values.
    pub replies_rejected: u64,
    pub resends: u64,
    /// Free-running steps without a new command.
    pub gaps: u64,
    /// Free-running: steps skipped because the shell fell behind real time.
    pub overruns: u64,
    pub connects: u64,
    pub disconnects: u64,
}

/// Plant-side HIL link state machine.
#[derive(Debug, Clone)]
pub struct HilPlantServer {
    cfg: PlantServerConfig,
    parser: StreamParser,
    enc: FrameEncoder,
    stats: PlantServerStats,
    /// Time of the last frame sent, and when it was (last) sent.
    current: Option<(u64, u64)>,
    last_frame_bytes: Vec<u8>,
    /// Lockstep: the reply to the current frame.
    ready: Option<ActuatorCmd>,
    last_cmd: ActuatorCmd,
    last_reply_us: Option<u64>,
    fresh: bool,
    armed: bool,
    next_step_us: Option<u64>,
    next_heartbeat_us: u64,
    resend_pending: bool,
    first_reset: bool,
    /// Latency samples (frame sent → its reply) [µs] since the last take.
    latencies_us: Vec<u32>,
}

impl HilPlantServer {
    pub fn new(cfg: PlantServerConfig) -> Result<Self, CodecError> {
        let speed_ok = cfg.speedup.is_finite() && cfg.speedup >= 0.0 && !(cfg.mode == PlantMode::FreeRun && cfg.speedup == 0.0);
        if !speed_ok {
            return Err(CodecError::OutOfRange { field: "speedup", value: cfg.speedup, min: 0.0, max: f64::MAX });
        }
        if cfg.frame_period_us == 0 {
            return Err(CodecError::OutOfRange { field: "frame_period_us", value: 0.0, min: 1.0, max: f64::MAX });
        }
        Ok(Self {
            parser: StreamParser::new(),
            enc: FrameEncoder::new(cfg.own_sysid, cfg.own_compid),
            stats: PlantServerStats::default(),
            current: None,
            last_frame_bytes: Vec::new(),
            ready: None,
            last_cmd: ActuatorCmd::POWER_UP,
            last_reply_us: None,
            fresh: false,
            armed: false,
            next_step_us: None,
            next_heartbeat_us: 0,
            resend_pending: false,
            first_reset: true,
            latencies_us: Vec::new(),
            cfg,
        })
    }

    pub fn config(&self) -> &PlantServerConfig {
        &self.cfg
    }

    pub fn stats(&self) -> &PlantServerStats {
        &self.stats
    }

    pub fn parser_stats(&self) -> &crate::framing::ParserStats {
        self.parser.stats()
    }

    /// Armed flag of the last accepted reply.
    pub fn armed(&self) -> bool {
        self.armed
    }

    /// Frame → reply latencies [µs] collected since the previous call.
    pub fn take_latencies_us(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.latencies_us)
    }

    /// A peer connected: partial bytes are dropped and the current frame is sent again so that
    /// it can answer it (the plant continues where it was).
    pub fn on_connect(&mut self, _now_us: u64) {
        self.stats.connects += 1;
        self.parser.reset();
        if self.current.is_some() {
            self.resend_pending = true;
        }
    }

    pub fn on_disconnect(&mut self, _now_us: u64) {
        self.stats.disconnects += 1;
        self.parser.reset();
    }

    /// Bytes received at `now_us`.
    pub fn on_bytes(&mut self, now_us: u64, bytes: &[u8]) {
        let mut msgs = Vec::new();
        self.parser.push_with(bytes, |s, m| msgs.push((s, m)));
        for (s, m) in msgs {
            self.on_message(now_us, s, &m);
        }
    }

    /// One parsed message. Only HIL_ACTUATOR_CONTROLS matters here.
    pub fn on_message(&mut self, now_us: u64, sender: Sender, msg: &MavMessage) {
        let MavMessage::HIL_ACTUATOR_CONTROLS(d) = msg else { return };
        if self.cfg.daemon_sysid.is_some_and(|id| id != sender.sysid) {
            self.stats.replies_rejected += 1;
            return;
        }
        let Ok(reply) = decode_actuators(d) else {
            self.stats.replies_rejected += 1;
            return;
        };
        let Some((t, sent_at)) = self.current else {
            self.stats.replies_rejected += 1;
            return;
        };
        if reply.frame_time_us > t {
            self.stats.replies_rejected += 1;
            return;
        }
        let stale = reply.frame_time_us < t || self.last_reply_us == Some(t);
        if stale {
            self.stats.replies_stale += 1;
            if self.cfg.mode == PlantMode::Lockstep || self.last_reply_us.is_some_and(|r| reply.frame_time_us <= r) {
                return;
            }
        }
        // Free-running accepts a late reply newer than the last one used (a late command is
        // better than none); lockstep needs exactly the reply to the current frame.
        if reply.frame_time_us == t {
            self.latencies_us.push(now_us.saturating_sub(sent_at).min(u32::MAX as u64) as u32);
        }
        self.stats.replies_accepted += 1;
        self.last_reply_us = Some(reply.frame_time_us);
        self.last_cmd = reply.cmd;
        self.armed = reply.flags.armed;
        self.fresh = true;
        if self.cfg.mode == PlantMode::Lockstep {
            self.ready = Some(reply.cmd);
        }
    }

    /// What to do now. Call until it returns `Wait`.
    pub fn poll(&mut self, now_us: u64) -> PlantAction {
        if now_us >= self.next_heartbeat_us {
            self.next_heartbeat_us = now_us + self.cfg.heartbeat_period_us;
            return PlantAction::Send(self.heartbeat());
        }
        if self.resend_pending {
            self.resend_pending = false;
            return self.resend(now_us);
        }
        let Some((_, sent_at)) = self.current else {
            // First frame: neutral command, motor off (as the embedded plant), no reply to wait for.
            self.next_step_us = Some(now_us);
            return PlantAction::Step { cmd: ActuatorCmd::POWER_UP, gap: false };
        };
        let wall_period = if self.cfg.speedup > 0.0 { (self.cfg.frame_period_us as f64 / self.cfg.speedup) as u64 } else { 0 };
        match self.cfg.mode {
            PlantMode::Lockstep => {
                if let Some(cmd) = self.ready {
                    let due = self.next_step_us.map_or(now_us, |n| n + wall_period);
                    if now_us < due {
                        return PlantAction::Wait { until_us: due };
                    }
                    self.ready = None;
                    // Pacing never accumulates debt: a slow daemon does not cause a burst later.
                    self.next_step_us = Some(due.max(now_us.saturating_sub(wall_period)));
                    return PlantAction::Step { cmd, gap: false };
                }
                let resend_at = sent_at + self.cfg.resend_after_us;
                if now_us >= resend_at {
                    return self.resend(now_us);
                }
                PlantAction::Wait { until_us: resend_at }
            }
            PlantMode::FreeRun => {
                let mut due = self.next_step_us.map_or(now_us, |n| n + wall_period);
                if now_us < due {
                    return PlantAction::Wait { until_us: due };
                }
                if now_us - due > 5 * wall_period {
                    let skipped = (now_us - due) / wall_period.max(1);
                    self.stats.overruns += skipped;
                    due = now_us;
                }
                self.next_step_us = Some(due);
                let gap = !self.fresh;
                if gap {
                    self.stats.gaps += 1;
                }
                self.fresh = false;
                PlantAction::Step { cmd: self.last_cmd, gap }
            }
        }
    }

    fn resend(&mut self, now_us: u64) -> PlantAction {
        if let Some((t, _)) = self.current {
            self.current = Some((t, now_us));
            self.stats.resends += 1;
        }
        PlantAction::Send(self.last_frame_bytes.clone())
    }

    /// The plant stepped to `frame` (`truth` its true state): the bytes to send, in order
    /// HIL_GPS (if a fix came), RAW_RPM (if a rotor speed reading came), HIL_SENSOR,
    /// HIL_STATE_QUATERNION. The first frame carries the
    /// RESET flag (a new plant session).
    pub fn frame_bytes(&mut self, now_us: u64, frame: &SensorFrame, truth: Option<&TruthState>) -> Result<Vec<u8>, CodecError> {
        let msgs = encode_sensor(frame, self.first_reset)?;
        let truth_msg = match (self.cfg.send_truth, truth) {
            (true, Some(t)) => Some(encode_truth(t)?),
            _ => None,
        };
        self.first_reset = false;
        let mut out = Vec::with_capacity(200);
        if let Some(g) = msgs.gps {
            self.enc.encode_into(&MavMessage::HIL_GPS(g), &mut out);
        }
        if let Some(r) = msgs.rpm {
            self.enc.encode_into(&MavMessage::RAW_RPM(r), &mut out);
        }
        self.enc.encode_into(&MavMessage::HIL_SENSOR(msgs.sensor), &mut out);
        if let Some(t) = truth_msg {
            self.enc.encode_into(&MavMessage::HIL_STATE_QUATERNION(t), &mut out);
        }
        self.current = Some((frame.time_us, now_us));
        self.ready = None;
        self.stats.frames_sent += 1;
        self.last_frame_bytes.clone_from(&out);
        Ok(out)
    }

    fn heartbeat(&mut self) -> Vec<u8> {
        let mut base = MavModeFlag::MAV_MODE_FLAG_HIL_ENABLED;
        if self.armed {
            base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        let hb = HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_HELICOPTER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: base,
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        };
        self.enc.encode(&MavMessage::HEARTBEAT(hb))
    }
}
