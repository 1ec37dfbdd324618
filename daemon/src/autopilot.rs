//! The vehicle side of MAVLink: every service wired to the vehicle, I/O-free. The vehicle task
//! calls `handle` for each received frame and `tick` after each core step; both return messages
//! with their destination. Time is injected: `Clock` (boot time follows the simulated/sensor clock,
//! protocol timeouts use the monotonic wall clock, SYSTEM_TIME the Unix clock).

use crate::decode::{self, CommandWire};
use crate::services::command::{self, DoorContext};
use crate::services::mission::{MissionConfig, MissionServer, Peer, Reply};
use crate::services::modes::{self, ModeRequest};
use crate::services::param_table::ParamValues;
use crate::services::params::ParamStore;
use crate::link::LinkId;
use crate::services::streams::{id, Group, IntervalChange, Streams};
use crate::services::{core_config, fence, ident, reference, status_texts, telemetry as tm};
use crate::vehicle::Vehicle;
use crate::wire::RawFrame;
use akro_core::{CoreCommand, CoreEvent, FlightMode, GcsLossAction, LandedState, Sticks};
use mavlink::dialects::common::*;
use num_traits::FromPrimitive;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Clock {
    /// Sensor/sim clock [µs since boot] (telemetry rates, time_boot_ms).
    pub boot_us: u64,
    /// Monotonic wall clock [µs] (protocol timeouts, GCS link supervision).
    pub wall_us: u64,
    /// Unix time [µs] (SYSTEM_TIME).
    pub unix_us: u64,
}

/// A message to send: to one peer (routed to the link it was last heard on) or to all.
pub type Out = Reply;

pub use crate::services::command::{AMSL_GUESS_MARGIN_M, DEFAULT_TAKEOFF_ALT_M};

pub struct Autopilot {
    pub sysid: u8,
    pub compid: u8,
    pub params: ParamStore,
    pub mission: MissionServer,
    /// The streams of a link not registered with `add_link` (and the template of new links:
    /// the SR_* rates).
    pub streams: Streams,
    /// Per-link streams (ArduPilot: per channel): what one GCS asks changes its link only.
    link_streams: std::collections::BTreeMap<LinkId, Streams>,
    /// The link of the frame being handled (`handle_on`).
    rx_link: Option<LinkId>,
    /// Telemetry addressed to one link, drained by the shell with `take_link_out`.
    link_out: Vec<(LinkId, MavMessage)>,
    /// Last GCS heartbeat [wall µs]; None = never heard.
    last_gcs_us: Option<u64>,
    /// Last SET_POSITION_TARGET_* and MANUAL_CONTROL (sender, wall µs): the context that tells a
    /// PX4-encoded mode request with sub mode 0 from an ArduCopter custom mode (`px4_sub0_mode`).
    setpoints_from: Option<(Peer, u64)>,
    sticks_from: Option<(Peer, u64)>,
    /// Last refusal of a streamed setpoint (text, wall µs): repeated at most every 2 s.
    setpoint_warning: Option<(String, u64)>,
    gcs_lost: bool,
    intended_mode: FlightMode,
    /// Parameter index that changed (the runner persists the store).
    pub params_dirty: bool,
    /// The mission changed (the runner persists it).
    pub mission_dirty: bool,
    /// The fence / rally list changed (the runner persists them).
    pub plans_dirty: bool,
    /// The fence/rally list ids and whether the FENCE_* settings the core has are current
    /// (None/false: hand them over at the next tick; `resync_core` after a core restart).
    fence_sent: Option<u32>,
    rally_sent: Option<u32>,
    fence_cfg_sent: bool,
    pub link_errors: u16,
    /// SYS_STATUS drop_rate_comm [c%] (the plant link with `--board`).
    pub link_drop_rate: u16,
    /// Last GPS fix seen in the sensor frames (GPS_RAW_INT).
    last_fix: Option<akro_frames::GpsFix>,
    last_mode: Option<FlightMode>,
    /// Frames the typed dialect cannot express (COMMAND_ACK of a command id unknown to it):
    /// (destination, msgid, payload), drained by the shell with `take_raw`.
    raw_out: Vec<(Option<Peer>, u32, Vec<u8>)>,
    last_reached: Option<u16>,
    /// The mission ran to its end (MISSION_CURRENT.mission_state COMPLETE) until restarted.
    mission_complete: bool,
    /// Messages for the tlog only (the identification log), drained by the shell with
    /// `take_tlog_only`; never sent to a ground station.
    tlog_out: Vec<MavMessage>,
}

fn ack(cmd: u16, result: u8, to: Peer) -> Out {
    Reply {
        to: Some(to),
        msg: MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
            command: MavCmd::from_u16(cmd).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT),
            result: MavResult::from_u8(result).unwrap_or(MavResult::MAV_RESULT_FAILED),
            progress: 0,
            result_param2: 0,
            target_system: to.0,
            target_component: to.1,
        }),
    }
}

fn text(sev: MavSeverity, t: &str) -> Vec<Out> {
    status_texts(sev, t).into_iter().map(|msg| Reply { to: None, msg }).collect()
}


impl Autopilot {
    pub fn new(sysid: u8, params: ParamStore) -> Self {
        let mut s = Self {
            sysid,
            compid: 1,
            params,
            mission: MissionServer::new(MissionConfig::default()),
            streams: Streams::new(),
            link_streams: Default::default(),
            rx_link: None,
            link_out: Vec::new(),
            last_gcs_us: None,
            setpoints_from: None,
            sticks_from: None,
            setpoint_warning: None,
            gcs_lost: false,
            intended_mode: FlightMode::Stabilize,
            params_dirty: false,
            mission_dirty: false,
            plans_dirty: false,
            fence_sent: None,
            rally_sent: None,
            fence_cfg_sent: false,
            link_errors: 0,
            link_drop_rate: 0,
            last_fix: None,
            last_mode: None,
            raw_out: Vec::new(),
            last_reached: None,
            mission_complete: false,
            tlog_out: Vec::new(),
        };
        s.apply_stream_params();
        s
    }

    /// The SR_* rates: the default of every link (a change applies to every link, replacing
    /// what REQUEST_DATA_STREAM asked for that group, as setting SRn_* does in ArduPilot).
    fn apply_stream_params(&mut self) {
        let v = self.params.values;
        for s in std::iter::once(&mut self.streams).chain(self.link_streams.values_mut()) {
            let g = &mut s.group_hz;
            g.insert(Group::Position, v.sr_position_hz);
            g.insert(Group::Attitude, v.sr_attitude_hz);
            g.insert(Group::ExtStatus, v.sr_ext_stat_hz);
            g.insert(Group::Extra2, v.sr_extra2_hz);
            g.insert(Group::RcChan, v.sr_rc_chan_hz);
            // SIM_STATE only where there is a truth (embedded plant, sim-plant): `build` is None otherwise.
            g.insert(Group::Sim, v.sr_sim_state_hz);
        }
    }

    /// A ground-station link: from now on its telemetry is scheduled on its own (the SR_* rates
    /// to start with) and goes out through `take_link_out`.
    pub fn add_link(&mut self, link: LinkId) {
        let mut s = Streams::new();
        s.group_hz = self.streams.group_hz.clone();
        s.max_hz = self.streams.max_hz;
        self.link_streams.insert(link, s);
    }

    /// The fastest any stream goes (the control rate) [Hz].
    pub fn set_max_stream_hz(&mut self, hz: f32) {
        for s in std::iter::once(&mut self.streams).chain(self.link_streams.values_mut()) {
            s.max_hz = hz;
        }
    }

    /// The streams of one link (None: of the unregistered default).
    pub fn streams_of(&self, link: Option<LinkId>) -> &Streams {
        link.and_then(|l| self.link_streams.get(&l)).unwrap_or(&self.streams)
    }

    /// The streams a stream request applies to: those of the link it came on.
    fn rx_streams(&mut self) -> &mut Streams {
        match self.rx_link.and_then(|l| self.link_streams.get_mut(&l)) {
            Some(s) => s,
            None => &mut self.streams,
        }
    }

    /// Telemetry for one link each (see `link_out`).
    pub fn take_link_out(&mut self) -> Vec<(LinkId, MavMessage)> {
        std::mem::take(&mut self.link_out)
    }

    /// `handle` of a frame that arrived on `link` (stream requests apply to that link).
    pub fn handle_on<V: Vehicle>(&mut self, link: LinkId, now: Clock, f: &RawFrame, v: &mut V) -> Vec<Out> {
        self.rx_link = Some(link);
        let out = self.handle(now, f, v);
        self.rx_link = None;
        out
    }

    pub fn gcs_loss_action(v: &ParamValues) -> GcsLossAction {
        core_config::gcs_loss_action(v)
    }

    fn for_us(&self, ts: u8, tc: u8) -> bool {
        (ts == self.sysid || ts == 0) && (tc == self.compid || tc == 0)
    }

    /// One received frame.
    pub fn handle<V: Vehicle>(&mut self, now: Clock, f: &RawFrame, v: &mut V) -> Vec<Out> {
        let from: Peer = (f.sysid, f.compid);
        let mut out = Vec::new();
        match f.msgid {
            decode::ID_MISSION_COUNT
            | decode::ID_MISSION_ITEM
            | decode::ID_MISSION_ITEM_INT
            | decode::ID_MISSION_REQUEST
            | decode::ID_MISSION_REQUEST_INT
            | decode::ID_MISSION_REQUEST_LIST
            | decode::ID_MISSION_CLEAR_ALL
            | decode::ID_MISSION_ACK => {
                let (ts, tc) = mission_target(f);
                if !self.for_us(ts, tc) {
                    return out;
                }
                // A MISSION_ITEM(_INT) with current = 2 is a GUIDED target, not part of an upload
                // (MAVProxy `guided`, QGC "go to location"; ArduPilot handle_guided_request).
                if matches!(f.msgid, decode::ID_MISSION_ITEM | decode::ID_MISSION_ITEM_INT) {
                    if let Some(it) = decode::mission_item(f).filter(|it| it.current == 2 && it.mission_type == 0) {
                        out.extend(self.guided_item(from, &it, v));
                        return out;
                    }
                }
                let before = self.mission.mission_id;
                let plans_before = (self.mission.fence_id, self.mission.rally_id);
                let mut load = |items: &[decode::ItemWire]| v.load_mission(items);
                out.extend(self.mission.handle(now.wall_us, from, f, &mut load));
                if self.mission.mission_id != before {
                    self.mission_dirty = true;
                    self.mission_complete = false;
                }
                if (self.mission.fence_id, self.mission.rally_id) != plans_before {
                    self.plans_dirty = true;
                    out.extend(self.sync_fence(v));
                }
            }
            decode::ID_MISSION_SET_CURRENT => {
                let (seq, ts, tc) = decode::mission_set_current(f);
                if self.for_us(ts, tc) {
                    // The spec's answer is MISSION_CURRENT (the new item, or the unchanged one).
                    if let Err(e) = v.command(CoreCommand::SetMissionCurrent(seq)) {
                        out.extend(text(MavSeverity::MAV_SEVERITY_WARNING, &format!("MISSION_SET_CURRENT {seq}: {}", e.reason)));
                    }
                    out.extend(self.build(now, id::MISSION_CURRENT, v).map(|msg| Reply { to: None, msg }));
                }
            }
            decode::ID_PARAM_REQUEST_LIST | decode::ID_PARAM_REQUEST_READ | decode::ID_PARAM_SET => {
                // LIM_* / FS_EKF_* / WPNAV_SPEED go to the core at once, SIM_* to the embedded
                // plant's sensors; a refusal refuses the set.
                let our = (self.sysid, self.compid);
                let o = self.params.handle_with(f, our, |values, i| {
                    core_config::apply(values, i, &mut *v).and_then(|()| crate::services::sim_noise::apply(values, i, &mut *v))
                });
                out.extend(o.send.into_iter().map(|msg| Reply { to: None, msg }));
                if o.changed.is_some() {
                    self.params_dirty = true;
                    self.apply_stream_params();
                    let _ = v.command(CoreCommand::SetGcsLossAction(Self::gcs_loss_action(&self.params.values)));
                }
            }
            decode::ID_COMMAND_LONG | decode::ID_COMMAND_INT => {
                let c = decode::command(f);
                if self.for_us(c.target_system, c.target_component) {
                    out.extend(self.command(now, from, &c, v));
                }
            }
            _ => {
                let Some(msg) = f.decode() else { return out };
                out.extend(self.handle_typed(now, from, msg, v));
            }
        }
        out
    }

    fn handle_typed<V: Vehicle>(&mut self, now: Clock, from: Peer, msg: MavMessage, v: &mut V) -> Vec<Out> {
        let mut out = Vec::new();
        match msg {
            MavMessage::HEARTBEAT(h) => {
                if h.mavtype == MavType::MAV_TYPE_GCS || from.0 == self.params.values.sysid_mygcs as u8 {
                    self.last_gcs_us = Some(now.wall_us);
                    if self.gcs_lost {
                        self.gcs_lost = false;
                        let _ = v.command(CoreCommand::GcsLink { connected: true });
                        out.extend(text(MavSeverity::MAV_SEVERITY_INFO, "GCS link regained"));
                    }
                }
            }
            MavMessage::SET_MODE(m) if m.target_system == self.sysid => {
                let base = m.base_mode.bits() as f32;
                out.extend(self.set_mode(modes::from_do_set_mode(base, m.custom_mode as f32, 0.0), v).err().map(|t| text(MavSeverity::MAV_SEVERITY_WARNING, &t)).unwrap_or_default());
            }
            MavMessage::TIMESYNC(t) if t.tc1 == 0 => {
                let now_ns = now.wall_us as i64 * 1000;
                out.push(Reply { to: Some(from), msg: MavMessage::TIMESYNC(TIMESYNC_DATA { tc1: now_ns, ts1: t.ts1, target_system: from.0, target_component: from.1 }) });
            }
            MavMessage::REQUEST_DATA_STREAM(r) if self.for_us(r.target_system, r.target_component) => {
                self.rx_streams().request_stream(r.req_stream_id as u8, r.req_message_rate, r.start_stop != 0);
            }
            MavMessage::MANUAL_CONTROL(m) if m.target == self.sysid => {
                self.sticks_from = Some((from, now.wall_us));
                let s = |x: i16| (x as f32 / 1000.0).clamp(-1.0, 1.0);
                let sticks = Sticks { roll: s(m.y), pitch: -s(m.x), throttle: (m.z as f32 / 1000.0).clamp(0.0, 1.0), yaw: s(m.r) };
                let _ = v.command(CoreCommand::Sticks(sticks));
            }
            MavMessage::RC_CHANNELS_OVERRIDE(r) if self.for_us(r.target_system, r.target_component) => {
                // 0 and 65535 = "no override" for the channel: keep centre.
                let ch = |x: u16| if x == 0 || x == u16::MAX { 1500.0 } else { x as f32 };
                let s = |x: u16| ((ch(x) - 1500.0) / 500.0).clamp(-1.0, 1.0);
                let thr = if r.chan3_raw == 0 || r.chan3_raw == u16::MAX { 0.0 } else { ((r.chan3_raw as f32 - 1000.0) / 1000.0).clamp(0.0, 1.0) };
                let sticks = Sticks { roll: s(r.chan1_raw), pitch: s(r.chan2_raw), throttle: thr, yaw: s(r.chan4_raw) };
                let _ = v.command(CoreCommand::Sticks(sticks));
            }
            MavMessage::SET_POSITION_TARGET_LOCAL_NED(p) if self.for_us(p.target_system, p.target_component) => {
                self.setpoints_from = Some((from, now.wall_us));
                let r = command::check_local_target(&p, &self.door(v)).and_then(|t| self.reposition(t.pos_ned_m, t.yaw_rad, v));
                out.extend(self.setpoint_refusal(now, r));
            }
            MavMessage::SET_POSITION_TARGET_GLOBAL_INT(p) if self.for_us(p.target_system, p.target_component) => {
                self.setpoints_from = Some((from, now.wall_us));
                let to_ned = |la, lo, al| v.to_ned(la, lo, al);
                let t = command::check_global_target(&p, &self.door(v), &to_ned);
                let r = t.and_then(|t| self.reposition(t.pos_ned_m, t.yaw_rad, v));
                out.extend(self.setpoint_refusal(now, r));
            }
            _ => {}
        }
        out
    }

    /// MAVSDK sends PX4's main/sub mode numbers to a generic autopilot (NOTES §3); with sub mode
    /// 0 they collide with ArduCopter's: PX4 OFFBOARD 6 is our RTL, POSCTL 3 our AUTO. PX4 enters
    /// OFFBOARD only while setpoints stream and MAVSDK starts position control only after manual
    /// input, so the stream decides: 6/0 from a sender streaming SET_POSITION_TARGET (last < 1 s)
    /// is OFFBOARD → GUIDED; 3/0 from a sender streaming MANUAL_CONTROL is POSCTL → POSHOLD (the
    /// sticks move the hold point). Otherwise `None`: the ArduCopter number (RTL, AUTO) stands.
    fn px4_sub0_mode(&self, now: Clock, from: Peer, custom: f32, sub: f32) -> Option<FlightMode> {
        let streaming = |s: Option<(Peer, u64)>| s.is_some_and(|(p, t)| p == from && now.wall_us.saturating_sub(t) < 1_000_000);
        match (custom, sub) {
            (c, s) if c == 6.0 && s == 0.0 && streaming(self.setpoints_from) => Some(FlightMode::Guided),
            (c, s) if c == 3.0 && s == 0.0 && streaming(self.sticks_from) => Some(FlightMode::PosHold),
            _ => None,
        }
    }

    /// The STATUSTEXT for a refused setpoint; setpoints stream at 10–50 Hz, so the same refusal
    /// is repeated at most every 2 s (wall time).
    fn setpoint_refusal(&mut self, now: Clock, r: Result<(), String>) -> Vec<Out> {
        let Err(t) = r else {
            self.setpoint_warning = None;
            return Vec::new();
        };
        if self.setpoint_warning.as_ref().is_some_and(|(w, at)| *w == t && now.wall_us.saturating_sub(*at) < 2_000_000) {
            return Vec::new();
        }
        let out = text(MavSeverity::MAV_SEVERITY_WARNING, &t);
        self.setpoint_warning = Some((t, now.wall_us));
        out
    }

    /// A GUIDED target sent as a mission item with current = 2: a NAV_WAYPOINT in a global frame
    /// flown as a reposition (GUIDED only, as ArduPilot Copter's do_guided). The answer is a
    /// MISSION_ACK: ACCEPTED, or ERROR with a STATUSTEXT saying why (ArduPilot sends ERROR too).
    fn guided_item<V: Vehicle>(&mut self, from: Peer, it: &decode::ItemWire, v: &mut V) -> Vec<Out> {
        let res = if it.command != 16 {
            Err(format!("guided target: MAV_CMD {} is not NAV_WAYPOINT", it.command))
        } else if decode::frame_is_local(it.frame) || !matches!(it.frame, 0 | 3 | 5 | 6) {
            Err(format!("guided target: frame {} is not a global frame", it.frame))
        } else {
            // GLOBAL(_INT): above MSL; GLOBAL_RELATIVE_ALT(_INT): above home (the door's reading).
            let to_ned = |la, lo, al| v.to_ned(la, lo, al);
            let ctx = self.door(v);
            // No yaw: ArduPilot's do_guided ignores p4 (MAVProxy sends 0); keep the heading.
            command::global_to_ned("guided target", it.frame, it.x as f64 / 1e7, it.y as f64 / 1e7, it.z as f64, &ctx, &to_ned).and_then(|ned| self.reposition(ned, f64::NAN, v))
        };
        let (code, txt) = match res {
            Ok(()) => (MavMissionResult::MAV_MISSION_ACCEPTED, None),
            Err(t) => (MavMissionResult::MAV_MISSION_ERROR, Some(t)),
        };
        let mut out = vec![Reply {
            to: Some(from),
            msg: MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: from.0,
                target_component: from.1,
                mavtype: code,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                opaque_id: 0,
            }),
        }];
        if let Some(t) = txt {
            out.extend(text(MavSeverity::MAV_SEVERITY_WARNING, &t));
        }
        out
    }

    /// What the door (services::command) checks commands and setpoints against.
    fn door<V: Vehicle>(&self, v: &V) -> DoorContext {
        let st = v.status();
        DoorContext {
            home_alt_msl_m: st.home.alt_msl_m,
            pos_ned_m: st.nav.pos_ned_m,
            yaw_rad: st.nav.euler_rad[2],
            max_alt_m: self.params.values.lim_alt_max_m as f64,
            max_dist_m: self.params.values.lim_dist_max_m as f64,
        }
    }

    fn reposition<V: Vehicle>(&mut self, pos: [f64; 3], yaw: f64, v: &mut V) -> Result<(), String> {
        if !pos.iter().all(|x| x.is_finite()) {
            return Err("reposition: position is not finite".into());
        }
        if v.status().mode != FlightMode::Guided {
            return Err("reposition: only in GUIDED".into());
        }
        // A NaN yaw stays NaN: "the current yaw mode" (MAVLink DO_REPOSITION p4), which for
        // ArduPilot Copter (WP_YAW_BEHAVIOR default) is facing the target along the track. (Holding
        // the current heading instead flew sideways, and the compiler refuses some sideways legs
        // with a small climb for their rates: MAVSDK's goto_location right after a takeoff.)
        v.command(CoreCommand::Reposition { pos_ned_m: pos, yaw_rad: yaw }).map_err(|e| format!("reposition: {}", e.reason))
    }

    fn set_mode<V: Vehicle>(&mut self, req: Result<ModeRequest, String>, v: &mut V) -> Result<(), String> {
        match req? {
            ModeRequest::Mode(m) => {
                self.intended_mode = m;
                v.command(CoreCommand::SetMode(m)).map_err(|e| format!("mode {}: {}", m.name(), e.reason))
            }
            ModeRequest::Takeoff => {
                self.intended_mode = FlightMode::Guided;
                v.command(CoreCommand::SetMode(FlightMode::Guided)).map_err(|e| format!("takeoff: {}", e.reason))?;
                v.command(CoreCommand::Takeoff { alt_m: DEFAULT_TAKEOFF_ALT_M }).map_err(|e| format!("takeoff: {}", e.reason))
            }
        }
    }

    /// COMMAND_LONG / COMMAND_INT → the command service; its answer as COMMAND_ACK to the
    /// sender, with notes before it and the reason of a refusal and the requested messages after.
    fn command<V: Vehicle>(&mut self, now: Clock, from: Peer, c: &CommandWire, v: &mut V) -> Vec<Out> {
        let ctx = self.door(v);
        let a = command::handle(now, from, c, &ctx, self, v);
        if a.unknown_id {
            // A command id the typed dialect cannot express: the ACK goes out raw. COMMAND_ACK
            // wire layout: command u16, result u8, progress u8, result_param2 i32,
            // target_system u8, target_component u8.
            let mut p = Vec::with_capacity(10);
            p.extend_from_slice(&c.command.to_le_bytes());
            p.push(a.result);
            p.push(0);
            p.extend_from_slice(&0i32.to_le_bytes());
            p.push(from.0);
            p.push(from.1);
            self.raw_out.push((Some(from), 77, p));
            return Vec::new();
        }
        let mut out: Vec<Out> = a.notes.iter().flat_map(|t| text(MavSeverity::MAV_SEVERITY_INFO, t)).collect();
        out.push(ack(c.command, a.result, from));
        if !a.reason.is_empty() {
            out.extend(text(MavSeverity::MAV_SEVERITY_WARNING, &a.reason));
        }
        out.extend(a.replies.into_iter().map(|m| Reply { to: Some(from), msg: m }));
        out
    }

    /// REQUEST_MESSAGE answers.
    fn one_shot<V: Vehicle>(&mut self, now: Clock, msgid: u32, p2: f32, v: &mut V) -> Vec<MavMessage> {
        match msgid {
            148 => vec![tm::autopilot_version(self.sysid)],
            435 => {
                // AVAILABLE_MODES: p2 = 0 all modes, else that index.
                if p2 == 0.0 || !p2.is_finite() {
                    (1..=FlightMode::ALL.len() as u8).filter_map(tm::available_mode).collect()
                } else {
                    tm::available_mode(p2 as u8).into_iter().collect()
                }
            }
            _ => self.build(now, msgid, v).into_iter().collect(),
        }
    }

    fn build<V: Vehicle>(&self, now: Clock, msgid: u32, v: &V) -> Option<MavMessage> {
        let st = v.status();
        Some(match msgid {
            id::HEARTBEAT => tm::heartbeat(&st),
            id::SYS_STATUS => tm::sys_status(&st, self.link_drop_rate, self.link_errors),
            id::SYSTEM_TIME => tm::system_time(&st, now.unix_us),
            id::GPS_RAW_INT => {
                let s = v.last_sensors();
                tm::gps_raw_int(s.as_ref(), self.last_fix.as_ref())
            }
            id::ATTITUDE => tm::attitude(&st),
            id::ATTITUDE_QUATERNION => tm::attitude_quaternion(&st),
            id::LOCAL_POSITION_NED => tm::local_position_ned(&st),
            // The reference path R*: only while a trajectory is flown.
            id::POSITION_TARGET_LOCAL_NED => reference::position_target_local_ned(&st)?,
            id::ATTITUDE_TARGET => reference::attitude_target(&st)?,
            id::GLOBAL_POSITION_INT => tm::global_position_int(&st),
            id::WIND_COV => tm::wind_cov(&st),
            id::SERVO_OUTPUT_RAW => tm::servo_output_raw(&st),
            id::MISSION_CURRENT => {
                let n = self.mission.items().len() as u16;
                // After the end: seq = the last item, state COMPLETE (MAVSDK's "finished").
                let mut st = st;
                if self.mission_complete && n > 0 {
                    st.mission_current = Some(n - 1);
                }
                tm::mission_current(&st, n, self.mission.mission_id, self.mission_complete)
            }
            id::NAV_CONTROLLER_OUTPUT => tm::nav_controller_output(&st),
            id::VFR_HUD => tm::vfr_hud(&st),
            id::SIM_STATE => tm::sim_state(&v.truth()?),
            id::HIGHRES_IMU => tm::highres_imu(&v.last_sensors()?),
            id::EXTENDED_SYS_STATE => tm::extended_sys_state(&st),
            id::HOME_POSITION => tm::home_position(&st)?,
            id::CURRENT_MODE => tm::current_mode(&st, self.intended_mode),
            // Only while the fence is enabled (ArduPilot).
            id::FENCE_STATUS if st.fence.enabled => fence::fence_status(&st.fence),
            // Only with a current rotor speed reading.
            id::RAW_RPM => tm::raw_rpm(&st)?,
            _ => return None,
        })
    }
}

impl Autopilot {
    /// Messages for the tlog only (see `tlog_out`).
    pub fn take_tlog_only(&mut self) -> Vec<MavMessage> {
        std::mem::take(&mut self.tlog_out)
    }

    /// Raw frames to send (see `raw_out`).
    pub fn take_raw(&mut self) -> Vec<(Option<Peer>, u32, Vec<u8>)> {
        std::mem::take(&mut self.raw_out)
    }

    /// The core was rebuilt (board link restart): hand it the fence and rally points again.
    pub fn resync_core(&mut self) {
        (self.fence_sent, self.rally_sent, self.fence_cfg_sent) = (None, None, false);
    }

    /// Hand the core what changed of the FENCE_* settings, the fence zones and the rally points
    /// (converted to local NED about home). The lists were validated on upload, so a refusal
    /// here is unexpected: reported, and the core keeps what it had.
    fn sync_fence<V: Vehicle>(&mut self, v: &mut V) -> Vec<Out> {
        let mut out = Vec::new();
        let mut fail = |what: &str, e: String| out.extend(text(MavSeverity::MAV_SEVERITY_ERROR, &format!("{what} not applied: {e}")));
        if !self.fence_cfg_sent {
            self.fence_cfg_sent = true;
            if let Err(e) = v.command(CoreCommand::SetFenceConfig(fence::config(&self.params.values))) {
                fail("fence settings", e.reason);
            }
        }
        let home_alt = v.status().home.alt_msl_m;
        if self.fence_sent != Some(self.mission.fence_id) {
            self.fence_sent = Some(self.mission.fence_id);
            let g = fence::fence_geometry(self.mission.fence(), home_alt, |a, b, c| v.to_ned(a, b, c));
            match g.and_then(|g| v.command(CoreCommand::SetFence(g)).map_err(|e| e.reason)) {
                Ok(()) => {}
                Err(e) => fail("fence", e),
            }
        }
        if self.rally_sent != Some(self.mission.rally_id) {
            self.rally_sent = Some(self.mission.rally_id);
            let r = fence::rally_points(self.mission.rally(), home_alt, |a, b, c| v.to_ned(a, b, c));
            match r.and_then(|r| v.command(CoreCommand::SetRallyPoints(r)).map_err(|e| e.reason)) {
                Ok(()) => {}
                Err(e) => fail("rally points", e),
            }
        }
        out
    }

    /// After each core step: core events, due telemetry, link supervision, fence, protocol timeouts.
    pub fn tick<V: Vehicle>(&mut self, now: Clock, v: &mut V) -> Vec<Out> {
        let mut out = self.sync_fence(v);
        if let Some(g) = v.last_sensors().and_then(|s| s.gps) {
            self.last_fix = Some(g);
        }
        for e in v.take_events() {
            match e {
                CoreEvent::ItemReached(seq) => {
                    self.last_reached = Some(seq);
                    out.push(Reply { to: None, msg: MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq }) })
                }
                CoreEvent::MissionCurrent(_) => {
                    // A current item again (AUTO restarted, a jump): the mission is not complete.
                    self.mission_complete = false;
                    out.extend(self.build(now, id::MISSION_CURRENT, v).map(|msg| Reply { to: None, msg }))
                }
                CoreEvent::ModeChanged(m) => {
                    out.extend(text(MavSeverity::MAV_SEVERITY_INFO, &format!("mode {}", m.name())));
                }
                CoreEvent::LandedChanged(_) => out.extend(self.build(now, id::EXTENDED_SYS_STATE, v).map(|msg| Reply { to: None, msg })),
                CoreEvent::Armed => {
                    self.last_reached = None;
                    self.mission_complete = false;
                    out.extend(text(MavSeverity::MAV_SEVERITY_INFO, "armed"));
                }
                CoreEvent::Disarmed => out.extend(text(MavSeverity::MAV_SEVERITY_INFO, "disarmed")),
                CoreEvent::StatusText { severity, text: t } => {
                    out.extend(text(MavSeverity::from_u8(severity).unwrap_or(MavSeverity::MAV_SEVERITY_INFO), &t))
                }
                CoreEvent::MissionFinished => {
                    // A finished mission has reached its last item: say so if the core did not.
                    let n = self.mission.items().len() as u16;
                    if n > 0 && self.last_reached != Some(n - 1) {
                        self.last_reached = Some(n - 1);
                        out.push(Reply { to: None, msg: MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq: n - 1 }) });
                    }
                    self.mission_complete = true;
                    out.extend(self.build(now, id::MISSION_CURRENT, v).map(|msg| Reply { to: None, msg }));
                    out.extend(text(MavSeverity::MAV_SEVERITY_INFO, "mission finished"))
                }
                CoreEvent::FailsafeTriggered(k) => out.extend(text(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("failsafe: {k:?}"))),
                CoreEvent::FailsafeCleared(k) => out.extend(text(MavSeverity::MAV_SEVERITY_INFO, &format!("failsafe cleared: {k:?}"))),
                CoreEvent::ManeuverStarted { .. } | CoreEvent::ManeuverFinished { .. } => {}
                e @ (CoreEvent::IdentStarted(_) | CoreEvent::IdentFinished { .. } | CoreEvent::IdentAborted { .. }) => {
                    if let Some((sev, t)) = ident::event_text(&e) {
                        out.extend(text(sev, &t));
                    }
                }
            }
        }
        // Identification log: every control tick of a sweep (or all, LOG_IDENT = 1), tlog only.
        v.set_tick_log(self.params.values.log_ident != 0.0);
        for s in v.take_tick_log() {
            self.tlog_out.extend(ident::tick_records(&s.frame, &s.status));
        }
        let st = v.status();
        // A mode change is announced at once (HEARTBEAT + CURRENT_MODE), not at the next 1 Hz slot.
        if self.last_mode != Some(st.mode) {
            self.last_mode = Some(st.mode);
            out.push(Reply { to: None, msg: tm::heartbeat(&st) });
            out.push(Reply { to: None, msg: tm::current_mode(&st, self.intended_mode) });
        }
        if self.link_streams.is_empty() {
            for m in self.streams.due(now.boot_us) {
                if let Some(msg) = self.build(now, m, v) {
                    out.push(Reply { to: None, msg });
                }
            }
        } else {
            // Each link on its own schedule; a message due on several links is built once.
            let due: Vec<(LinkId, Vec<u32>)> = self.link_streams.iter_mut().map(|(&l, s)| (l, s.due(now.boot_us))).collect();
            let mut built: std::collections::HashMap<u32, Option<MavMessage>> = Default::default();
            for (l, msgs) in due {
                for m in msgs {
                    if let Some(msg) = built.entry(m).or_insert_with(|| self.build(now, m, v)) {
                        self.link_out.push((l, msg.clone()));
                    }
                }
            }
        }
        // GCS link supervision (only once a GCS was heard: no failsafe for a silent script).
        if let Some(last) = self.last_gcs_us {
            let timeout = (self.params.values.fs_gcs_timeout_s as f64 * 1e6) as u64;
            // The failsafe is for a vehicle in the air; on the ground a silent GCS changes nothing.
            let airborne = st.armed && st.landed != LandedState::OnGround;
            if !self.gcs_lost && airborne && now.wall_us.saturating_sub(last) > timeout {
                self.gcs_lost = true;
                let _ = v.command(CoreCommand::GcsLink { connected: false });
                out.extend(text(MavSeverity::MAV_SEVERITY_CRITICAL, "GCS link lost"));
            }
        }
        out.extend(self.mission.poll(now.wall_us));
        out
    }
}

/// What the command service changes outside the flight core.
impl command::CommandHost for Autopilot {
    fn set_mode<V: Vehicle>(&mut self, req: Result<ModeRequest, String>, v: &mut V) -> Result<(), String> {
        Autopilot::set_mode(self, req, v)
    }
    fn px4_sub0_mode(&self, now: Clock, from: Peer, custom: f32, sub: f32) -> Option<FlightMode> {
        Autopilot::px4_sub0_mode(self, now, from, custom, sub)
    }
    fn reposition<V: Vehicle>(&mut self, pos_ned_m: [f64; 3], yaw_rad: f64, v: &mut V) -> Result<(), String> {
        Autopilot::reposition(self, pos_ned_m, yaw_rad, v)
    }
    fn set_fence_enable(&mut self, on: bool) -> Result<akro_core::FenceConfig, String> {
        self.params.set("FENCE_ENABLE", if on { 1.0 } else { 0.0 })?;
        self.params_dirty = true;
        Ok(fence::config(&self.params.values))
    }
    fn mission_started(&mut self) {
        self.mission_complete = false;
        self.last_reached = None;
    }
    fn values(&self) -> &ParamValues {
        &self.params.values
    }
    fn set_message_interval(&mut self, msgid: u32, interval_us: f32) -> Result<IntervalChange, String> {
        self.rx_streams().set_interval(msgid, interval_us)
    }
    fn one_shot<V: Vehicle>(&mut self, now: Clock, msgid: u32, p2: f32, v: &mut V) -> Vec<MavMessage> {
        Autopilot::one_shot(self, now, msgid, p2, v)
    }
    fn autopilot_version(&self) -> MavMessage {
        tm::autopilot_version(self.sysid)
    }
    fn home_position<V: Vehicle>(&self, v: &V) -> Option<MavMessage> {
        tm::home_position(&v.status())
    }
}

fn mission_target(f: &RawFrame) -> (u8, u8) {
    match f.msgid {
        decode::ID_MISSION_COUNT => {
            let (_, _, ts, tc) = decode::mission_count(f);
            (ts, tc)
        }
        decode::ID_MISSION_ITEM | decode::ID_MISSION_ITEM_INT => decode::mission_item(f).map(|i| (i.target_system, i.target_component)).unwrap_or((0, 0)),
        decode::ID_MISSION_REQUEST | decode::ID_MISSION_REQUEST_INT => {
            let (_, _, ts, tc) = decode::mission_request(f);
            (ts, tc)
        }
        decode::ID_MISSION_ACK => {
            let (_, _, ts, tc) = decode::mission_ack(f);
            (ts, tc)
        }
        _ => {
            let (_, ts, tc) = decode::mission_list(f);
            (ts, tc)
        }
    }
}
