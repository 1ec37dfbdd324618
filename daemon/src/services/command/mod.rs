//! The command service: COMMAND_LONG / COMMAND_INT, I/O-free. `handle(now, from, cmd, host, v)`
//! passes the command through the door (`door.rs`: every field it uses checked), dispatches it
//! by name (`MavCmd`) to the flight core or to the services that own what it changes (`host`),
//! and returns the answer: the MAV_RESULT for COMMAND_ACK (the one table:
//! `akro_traj::results::command`), the reason of a refusal for STATUSTEXT, notes and the
//! messages the command asked for. The autopilot turns that into frames.

mod door;
#[cfg(test)]
mod tests;

pub use door::*;

use super::modes::{self, ModeRequest};
use super::param_table::ParamValues;
use super::streams::IntervalChange;
use crate::autopilot::Clock;
use crate::decode::CommandWire;
use crate::services::mission::Peer;
use crate::vehicle::Vehicle;
use akro_core::{CommandError, CoreCommand, FenceConfig, FlightMode};
use akro_traj::results::command::{ACCEPTED, DENIED, FAILED, UNSUPPORTED};
use mavlink::dialects::common::{MavCmd, MavMessage};
use num_traits::FromPrimitive;

/// Default takeoff altitude when a takeoff command carries none (NaN p7, PX4 mode Takeoff) [m].
pub const DEFAULT_TAKEOFF_ALT_M: f64 = akro_traj::DEFAULT_TAKEOFF_ALT_M;
/// A COMMAND_LONG NAV_TAKEOFF altitude within this margin of the home elevation or above it is
/// read as above MSL (PX4/MAVSDK), below it as above home (ArduCopter/MAVProxy) [m].
pub const AMSL_GUESS_MARGIN_M: f64 = 50.0;
/// ArduPilot's magic p2 of COMPONENT_ARM_DISARM: disarm even in the air.
pub const FORCE_DISARM_MAGIC: f32 = 21196.0;
/// Why HOME_POSITION is refused before home is set (ArduPilot answers FAILED too).
pub const HOME_NOT_SET: &str = "home position not set yet: EKF still settling";

/// What a command changes outside the flight core: the services that own it (the autopilot
/// implements this; the unit tests a recording fake).
pub trait CommandHost {
    /// DO_SET_MODE / DO_SET_STANDARD_MODE (the intended mode is the host's to remember).
    fn set_mode<V: Vehicle>(&mut self, req: Result<ModeRequest, String>, v: &mut V) -> Result<(), String>;
    /// PX4's main/sub mode 6/0 or 3/0, read from what `from` is streaming (see the autopilot).
    fn px4_sub0_mode(&self, now: Clock, from: Peer, custom: f32, sub: f32) -> Option<FlightMode>;
    /// A GUIDED target (DO_REPOSITION), as the setpoints fly it.
    fn reposition<V: Vehicle>(&mut self, pos_ned_m: [f64; 3], yaw_rad: f64, v: &mut V) -> Result<(), String>;
    /// FENCE_ENABLE set and persisted; the FENCE_* configuration that results.
    fn set_fence_enable(&mut self, on: bool) -> Result<FenceConfig, String>;
    /// MISSION_START accepted: the mission is running again from its first item.
    fn mission_started(&mut self);
    /// The parameter values (the identification sweep's IDENT_*).
    fn values(&self) -> &ParamValues;
    /// SET_MESSAGE_INTERVAL on the link the command came on.
    fn set_message_interval(&mut self, msgid: u32, interval_us: f32) -> Result<IntervalChange, String>;
    /// The messages REQUEST_MESSAGE asks for (empty: it cannot be requested).
    fn one_shot<V: Vehicle>(&mut self, now: Clock, msgid: u32, p2: f32, v: &mut V) -> Vec<MavMessage>;
    /// AUTOPILOT_VERSION.
    fn autopilot_version(&self) -> MavMessage;
    /// HOME_POSITION (None while home is not set).
    fn home_position<V: Vehicle>(&self, v: &V) -> Option<MavMessage>;
}

/// The answer to one command.
#[derive(Debug, Clone, PartialEq)]
pub struct Answer {
    /// MAV_RESULT for COMMAND_ACK.
    pub result: u8,
    /// Why it was refused (STATUSTEXT WARNING after the ACK); empty when there is nothing to say.
    pub reason: String,
    /// What the operator should know of an accepted command (STATUSTEXT INFO before the ACK).
    pub notes: Vec<String>,
    /// Messages the command asked for, to the sender after the ACK (REQUEST_MESSAGE …).
    pub replies: Vec<MavMessage>,
    /// The command id is not in MAVLink's common set: the ACK goes out raw (UNSUPPORTED).
    pub unknown_id: bool,
}

impl Answer {
    fn of(r: Result<(), (u8, String)>) -> Self {
        let (result, reason) = match r {
            Ok(()) => (ACCEPTED, String::new()),
            Err(e) => e,
        };
        Answer { result, reason, notes: Vec::new(), replies: Vec::new(), unknown_id: false }
    }

    fn replies(replies: Vec<MavMessage>) -> Self {
        Answer { replies, ..Answer::of(Ok(())) }
    }
}

/// A core refusal as (MAV_RESULT, reason).
fn core(r: Result<(), CommandError>) -> Result<(), (u8, String)> {
    r.map_err(|e| (e.kind.mav_result(), e.reason))
}

fn denied(t: impl Into<String>) -> (u8, String) {
    (DENIED, t.into())
}

/// One COMMAND_LONG / COMMAND_INT for us from `from`.
pub fn handle<H: CommandHost, V: Vehicle>(now: Clock, from: Peer, c: &CommandWire, ctx: &DoorContext, host: &mut H, v: &mut V) -> Answer {
    let Some(name) = MavCmd::from_u16(c.command) else {
        return Answer { unknown_id: true, ..Answer::of(Err((UNSUPPORTED, String::new()))) };
    };
    // The door: every field the command uses, checked before anything acts on it; DO_REPOSITION's
    // target comes resolved from it.
    let target = {
        let to_ned = |la, lo, al| v.to_ned(la, lo, al);
        match check_command(c, ctx, &to_ned) {
            Ok(t) => t,
            Err(t) => return Answer::of(Err(denied(t))),
        }
    };
    let p = c.params;
    use MavCmd::*;
    let r = match name {
        MAV_CMD_COMPONENT_ARM_DISARM => arm_disarm(&p, v),
        MAV_CMD_NAV_TAKEOFF => takeoff(c, v),
        MAV_CMD_NAV_LAND => core(v.command(CoreCommand::Land)),
        MAV_CMD_NAV_RETURN_TO_LAUNCH => core(v.command(CoreCommand::Rtl)),
        // Both encodings: ArduCopter's custom mode, or PX4's main/sub mode (NOTES §3).
        MAV_CMD_DO_SET_MODE => {
            let req = host.px4_sub0_mode(now, from, p[1], p[2]).map_or_else(|| modes::from_do_set_mode(p[0], p[1], p[2]), |m| Ok(ModeRequest::Mode(m)));
            host.set_mode(req, v).map_err(denied)
        }
        MAV_CMD_DO_SET_STANDARD_MODE => host.set_mode(modes::from_standard_mode(p[0]), v).map_err(denied),
        MAV_CMD_MISSION_START => {
            let first = if p[0].is_finite() && p[0] >= 0.0 { p[0] as u16 } else { 0 };
            let r = core(v.command(CoreCommand::MissionStart { first_item: first }));
            if r.is_ok() {
                host.mission_started();
            }
            r
        }
        MAV_CMD_DO_SET_MISSION_CURRENT => {
            if p[0].is_finite() && p[0] >= 0.0 && p[0].fract() == 0.0 {
                core(v.command(CoreCommand::SetMissionCurrent(p[0] as u16)))
            } else {
                Err(denied(format!("set mission current: {} is not an item", p[0])))
            }
        }
        MAV_CMD_DO_CHANGE_SPEED => {
            if p[1].is_finite() && p[1] > 0.0 {
                core(v.command(CoreCommand::ChangeSpeed { speed_m_s: p[1] as f64 }))
            } else {
                Err(denied(format!("change speed: {} m/s", p[1])))
            }
        }
        // p4 yaw [deg]; the position as the door resolved it (frames, NaN altitude, unset position).
        MAV_CMD_DO_REPOSITION => {
            // MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: switch to GUIDED first.
            if (p[1] as u32) & 1 == 1 && v.status().mode != FlightMode::Guided {
                let _ = v.command(CoreCommand::SetMode(FlightMode::Guided));
            }
            let ned = target.expect("the door resolves DO_REPOSITION's target");
            host.reposition(ned, (p[3] as f64).to_radians(), v).map_err(denied)
        }
        MAV_CMD_DO_FENCE_ENABLE => fence_enable(p[0], host, v),
        MAV_CMD_DO_ORBIT => orbit(c, v),
        // AKRO_IDENT: the identification sweep (services::ident).
        MAV_CMD_USER_1 => super::ident::command(&p, host.values(), v),
        // Of the link it came on; HEARTBEAT stays 1 Hz, faster than the control rate is clamped
        // (services::streams).
        MAV_CMD_SET_MESSAGE_INTERVAL => {
            let msgid = if p[0].is_finite() && p[0] >= 0.0 && p[0] < 16_777_216.0 { p[0] as u32 } else { u32::MAX };
            match host.set_message_interval(msgid, p[1]) {
                Ok(IntervalChange::Set) => Ok(()),
                Ok(IntervalChange::Clamped(us)) => {
                    let mut a = Answer::of(Ok(()));
                    a.notes.push(format!("message {msgid}: interval {} us clamped to {us} us (the control rate)", p[1]));
                    return a;
                }
                Err(_) if msgid == u32::MAX => Err(denied(format!("message {} cannot be streamed", p[0]))),
                Err(reason) => Err(denied(reason)),
            }
        }
        MAV_CMD_REQUEST_MESSAGE => {
            let msgs = host.one_shot(now, p[0] as u32, p[1], v);
            if !msgs.is_empty() {
                return Answer::replies(msgs);
            }
            if p[0] as u32 == crate::services::streams::id::HOME_POSITION {
                Err((FAILED, HOME_NOT_SET.into()))
            } else {
                Err((UNSUPPORTED, format!("message {} cannot be requested", p[0])))
            }
        }
        #[allow(deprecated)]
        MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => return Answer::replies(vec![host.autopilot_version()]),
        #[allow(deprecated)]
        MAV_CMD_GET_HOME_POSITION => match host.home_position(v) {
            Some(home) => return Answer::replies(vec![home]),
            // ArduPilot answers FAILED while home is not set.
            None => Err((FAILED, HOME_NOT_SET.into())),
        },
        _ => Err((UNSUPPORTED, String::new())),
    };
    Answer::of(r)
}

/// COMPONENT_ARM_DISARM: p1 1 arm, 0 disarm (p2 21196: even in the air).
fn arm_disarm<V: Vehicle>(p: &[f32; 7], v: &mut V) -> Result<(), (u8, String)> {
    match p[0] {
        1.0 => core(v.command(CoreCommand::Arm)),
        0.0 if p[1] == FORCE_DISARM_MAGIC => core(v.command(CoreCommand::ForceDisarm)),
        0.0 => core(v.command(CoreCommand::Disarm)),
        x => Err(denied(format!("arm: p1 {x} is neither 0 nor 1"))),
    }
}

/// NAV_TAKEOFF: p7 above home (COMMAND_LONG, the ArduCopter convention) or above MSL (COMMAND_INT
/// in a GLOBAL frame; COMMAND_LONG with a value near the home's elevation: PX4/MAVSDK); switches
/// to GUIDED first.
fn takeoff<V: Vehicle>(c: &CommandWire, v: &mut V) -> Result<(), (u8, String)> {
    let p7 = c.params[6];
    let home = v.status().home.alt_msl_m;
    let alt = if !p7.is_finite() || p7 == 0.0 {
        DEFAULT_TAKEOFF_ALT_M
    } else if c.is_int && matches!(c.frame, 0 | 5) {
        p7 as f64 - home
    } else if home > AMSL_GUESS_MARGIN_M && p7 as f64 >= home - AMSL_GUESS_MARGIN_M {
        // A height above home this close to the home's own elevation would be far outside every
        // altitude limit, so the reading is unambiguous.
        p7 as f64 - home
    } else {
        p7 as f64
    };
    if alt <= 0.0 {
        return Err(denied(format!("takeoff: altitude {alt:.1} m is not above home")));
    }
    if v.status().mode != FlightMode::Guided {
        let _ = v.command(CoreCommand::SetMode(FlightMode::Guided));
    }
    core(v.command(CoreCommand::Takeoff { alt_m: alt }))
}

/// DO_FENCE_ENABLE: p1 0 disable, 1 enable (FENCE_ENABLE, persisted); ArduPilot's 2 "disable the
/// floor only" is refused.
fn fence_enable<H: CommandHost, V: Vehicle>(p1: f32, host: &mut H, v: &mut V) -> Result<(), (u8, String)> {
    if p1 == 1.0 && v.status().fence.present == 0 {
        // ArduPilot: enabling with nothing to check fails.
        return Err((FAILED, "fence enable: no fence present (FENCE_TYPE selects nothing uploaded)".into()));
    }
    if p1 != 0.0 && p1 != 1.0 {
        return Err(denied(format!("fence enable: p1 {p1} is neither 0 nor 1")));
    }
    let cfg = host.set_fence_enable(p1 == 1.0).map_err(denied)?;
    core(v.command(CoreCommand::SetFenceConfig(cfg)))
}

/// DO_ORBIT → [`CoreCommand::Orbit`] (GUIDED). The yaw behaviour maps onto the circle heading
/// modes: 0 front to the centre → nose in; 1 initial heading → constant; 2 uncontrolled, 3 front
/// tangent, 5 unchanged, NaN → nose forward; 4 (RC) → DENIED. Radius NaN → 20 m; turns p4/2π,
/// 0 or NaN → the compiler's maximum (100 circles). Centre NaN or 0,0: here; altitude NaN: current.
fn orbit<V: Vehicle>(c: &CommandWire, v: &mut V) -> Result<(), (u8, String)> {
    let p = c.params;
    let heading_mode = match p[2] {
        y if y.is_nan() || y == 2.0 || y == 3.0 || y == 5.0 => 0,
        0.0 => 1,
        1.0 => 3,
        y => return Err(denied(format!("orbit: yaw behaviour {y} not supported (0, 1, 2, 3, 5)"))),
    };
    let radius = if p[0].is_nan() { 20.0 } else { p[0] as f64 };
    let turns = if p[3].is_nan() || p[3] == 0.0 { 100.0 } else { p[3] as f64 / std::f64::consts::TAU };
    let (lat, lon) = if c.is_int { (c.xy_int[0] as f64 / 1e7, c.xy_int[1] as f64 / 1e7) } else { (p[4] as f64, p[5] as f64) };
    let st = v.status();
    let here = st.nav.pos_ned_m;
    // The centre altitude is above MSL whatever COMMAND_INT's frame says, as PX4 reads DO_ORBIT:
    // MAVSDK's `action.do_orbit(.., absolute_altitude_m)` sends the MSL altitude in its default
    // GLOBAL_RELATIVE_ALT frame, and adding home to it would put the circle hundreds of metres up.
    let alt = if p[6].is_nan() { None } else { Some(p[6] as f64) };
    // COMMAND_INT marks an unset position with INT32_MAX.
    let unset = c.is_int && c.xy_int.contains(&i32::MAX);
    let center = if unset || lat.is_nan() || lon.is_nan() || (lat == 0.0 && lon == 0.0) {
        [f64::NAN, f64::NAN, alt.map_or(f64::NAN, |a| st.home.alt_msl_m - a)]
    } else {
        match v.to_ned(lat, lon, alt.unwrap_or(st.home.alt_msl_m - here[2])) {
            Some(ned) => [ned[0], ned[1], if alt.is_some() { ned[2] } else { f64::NAN }],
            None => return Err(denied("orbit: centre position invalid")),
        }
    };
    core(v.command(CoreCommand::Orbit { center_ned_m: center, radius_m: radius, speed_m_s: p[1] as f64, turns, heading_mode }))
}
