//! Telemetry stream scheduler: which message is due when. Rates come from the SR_* parameters
//! (grouped as ArduPilot's streams, so REQUEST_DATA_STREAM maps onto them) and can be overridden
//! per message by SET_MESSAGE_INTERVAL. Time (µs since boot) is injected.
//!
//! One `Streams` per ground-station link (ArduPilot: per channel): SET_MESSAGE_INTERVAL and
//! REQUEST_DATA_STREAM change the link they arrived on only. HEARTBEAT is always 1 Hz (a GCS
//! must not silence it for the others, nor flood a link with it), and no message streams faster
//! than the control rate (`max_hz`): streams are due on core steps, so a faster request could not
//! be honoured anyway; it is clamped (ArduPilot clamps to 80 % of its loop rate) and said so.

use std::collections::HashMap;

/// Message ids the scheduler knows.
pub mod id {
    pub const HEARTBEAT: u32 = 0;
    pub const SYS_STATUS: u32 = 1;
    pub const SYSTEM_TIME: u32 = 2;
    pub const GPS_RAW_INT: u32 = 24;
    pub const ATTITUDE: u32 = 30;
    pub const ATTITUDE_QUATERNION: u32 = 31;
    pub const LOCAL_POSITION_NED: u32 = 32;
    pub const GLOBAL_POSITION_INT: u32 = 33;
    pub const SERVO_OUTPUT_RAW: u32 = 36;
    pub const MISSION_CURRENT: u32 = 42;
    pub const NAV_CONTROLLER_OUTPUT: u32 = 62;
    pub const ATTITUDE_TARGET: u32 = 83;
    pub const POSITION_TARGET_LOCAL_NED: u32 = 85;
    pub const VFR_HUD: u32 = 74;
    pub const WIND_COV: u32 = 231;
    pub const SIM_STATE: u32 = 108;
    pub const HIGHRES_IMU: u32 = 105;
    pub const EXTENDED_SYS_STATE: u32 = 245;
    pub const HOME_POSITION: u32 = 242;
    pub const CURRENT_MODE: u32 = 436;
    pub const FENCE_STATUS: u32 = 162;
    pub const RAW_RPM: u32 = 339;
}

/// Stream groups (MAV_DATA_STREAM numbering for REQUEST_DATA_STREAM).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Group {
    /// Always 1 Hz: HEARTBEAT, SYSTEM_TIME, HOME_POSITION, CURRENT_MODE.
    Fixed,
    ExtStatus,
    Position,
    Attitude,
    Extra2,
    RcChan,
    Sim,
    /// Off unless requested (HIGHRES_IMU).
    OnRequest,
}

pub fn group_of(msg: u32) -> Option<Group> {
    use id::*;
    Some(match msg {
        HEARTBEAT | SYSTEM_TIME | HOME_POSITION | CURRENT_MODE => Group::Fixed,
        SYS_STATUS | GPS_RAW_INT | MISSION_CURRENT | NAV_CONTROLLER_OUTPUT | EXTENDED_SYS_STATE | FENCE_STATUS | RAW_RPM => Group::ExtStatus,
        GLOBAL_POSITION_INT | LOCAL_POSITION_NED | POSITION_TARGET_LOCAL_NED => Group::Position,
        ATTITUDE | ATTITUDE_QUATERNION | ATTITUDE_TARGET => Group::Attitude,
        VFR_HUD | WIND_COV => Group::Extra2,
        SERVO_OUTPUT_RAW => Group::RcChan,
        SIM_STATE => Group::Sim,
        HIGHRES_IMU => Group::OnRequest,
        _ => return None,
    })
}

/// Every scheduled message in send order.
pub const ALL: &[u32] = &[
    id::HEARTBEAT,
    id::SYS_STATUS,
    id::SYSTEM_TIME,
    id::EXTENDED_SYS_STATE,
    id::GPS_RAW_INT,
    id::MISSION_CURRENT,
    id::NAV_CONTROLLER_OUTPUT,
    id::ATTITUDE,
    id::ATTITUDE_QUATERNION,
    id::GLOBAL_POSITION_INT,
    id::LOCAL_POSITION_NED,
    id::ATTITUDE_TARGET,
    id::POSITION_TARGET_LOCAL_NED,
    id::VFR_HUD,
    id::WIND_COV,
    id::SERVO_OUTPUT_RAW,
    id::SIM_STATE,
    id::HIGHRES_IMU,
    id::HOME_POSITION,
    id::CURRENT_MODE,
    id::FENCE_STATUS,
    id::RAW_RPM,
];

/// MAV_DATA_STREAM id → group (REQUEST_DATA_STREAM). 0 = ALL.
pub fn groups_of_stream(stream: u8) -> Vec<Group> {
    match stream {
        0 => vec![Group::ExtStatus, Group::Position, Group::Attitude, Group::Extra2, Group::RcChan],
        2 => vec![Group::ExtStatus],
        3 => vec![Group::RcChan],
        6 => vec![Group::Position],
        10 => vec![Group::Attitude],
        11 => vec![Group::Extra2],
        _ => vec![],
    }
}

/// The fastest any stream goes unless told otherwise: the lowest control rate [Hz].
pub const DEFAULT_MAX_HZ: f32 = 50.0;
/// HEARTBEAT interval, fixed [µs].
pub const HEARTBEAT_INTERVAL_US: u64 = 1_000_000;

/// What SET_MESSAGE_INTERVAL did.
#[derive(Debug, Clone, PartialEq)]
pub enum IntervalChange {
    /// Set (or disabled / back to default) as asked.
    Set,
    /// Faster than the maximum: set to the maximum [µs].
    Clamped(u64),
}

#[derive(Debug, Clone)]
pub struct Streams {
    /// Group rates [Hz] (from parameters or REQUEST_DATA_STREAM).
    pub group_hz: HashMap<Group, f32>,
    /// The fastest rate of any stream [Hz] (the control rate).
    pub max_hz: f32,
    /// Per-message override interval [µs]; negative = disabled.
    overrides: HashMap<u32, i64>,
    next_due_us: HashMap<u32, u64>,
}

impl Default for Streams {
    fn default() -> Self {
        Self { group_hz: HashMap::new(), max_hz: DEFAULT_MAX_HZ, overrides: HashMap::new(), next_due_us: HashMap::new() }
    }
}

impl Streams {
    pub fn new() -> Self {
        let mut s = Self::default();
        s.group_hz.insert(Group::Fixed, 1.0);
        s.group_hz.insert(Group::OnRequest, 0.0);
        s
    }

    /// The shortest interval of any stream [µs].
    pub fn min_interval_us(&self) -> u64 {
        (1e6 / self.max_hz.max(1.0) as f64).round() as u64
    }

    /// Interval of a message now [µs] (None = not sent).
    pub fn interval_us(&self, msg: u32) -> Option<u64> {
        if msg == id::HEARTBEAT {
            return Some(HEARTBEAT_INTERVAL_US);
        }
        if let Some(&o) = self.overrides.get(&msg) {
            return (o > 0).then_some(o as u64);
        }
        let hz = *self.group_hz.get(&group_of(msg)?).unwrap_or(&0.0);
        (hz > 0.0 && hz.is_finite()).then(|| ((1e6 / hz as f64).round() as u64).max(self.min_interval_us()))
    }

    /// SET_MESSAGE_INTERVAL: interval_us −1 disables, 0 restores the default, > 0 sets (clamped
    /// to the maximum rate). Refused (the reason, for a STATUSTEXT): messages we cannot stream,
    /// HEARTBEAT other than its 1 Hz, intervals below −1 or not finite (MAVLink: −1 and 0 are
    /// the only special values).
    pub fn set_interval(&mut self, msg: u32, interval_us: f32) -> Result<IntervalChange, String> {
        if group_of(msg).is_none() {
            return Err(format!("message {msg} cannot be streamed"));
        }
        if !interval_us.is_finite() || (interval_us < 0.0 && interval_us != -1.0) {
            return Err(format!("message {msg}: interval {interval_us} us is invalid (-1 disables, 0 is the default)"));
        }
        if msg == id::HEARTBEAT {
            // 0 (default) and exactly 1 Hz change nothing; anything else is refused.
            return if interval_us == 0.0 || interval_us as u64 == HEARTBEAT_INTERVAL_US {
                Ok(IntervalChange::Set)
            } else {
                Err(format!("HEARTBEAT is always sent at 1 Hz: interval {interval_us} us refused"))
            };
        }
        let mut change = IntervalChange::Set;
        if interval_us == 0.0 {
            self.overrides.remove(&msg);
        } else if interval_us < 0.0 {
            self.overrides.insert(msg, -1);
        } else {
            let min = self.min_interval_us();
            let iv = (interval_us as f64).round().min(i64::MAX as f64) as u64;
            if iv < min {
                change = IntervalChange::Clamped(min);
            }
            self.overrides.insert(msg, iv.max(min) as i64);
        }
        self.next_due_us.remove(&msg);
        Ok(change)
    }

    /// REQUEST_DATA_STREAM (start_stop 0 stops); the rate is clamped to the maximum.
    pub fn request_stream(&mut self, stream: u8, rate_hz: u16, start: bool) {
        for g in groups_of_stream(stream) {
            self.group_hz.insert(g, if start { (rate_hz as f32).min(self.max_hz) } else { 0.0 });
        }
    }

    /// Messages due at `now_us`, each scheduled for its next slot (no burst catch-up).
    pub fn due(&mut self, now_us: u64) -> Vec<u32> {
        let mut out = Vec::new();
        for &m in ALL {
            let Some(iv) = self.interval_us(m) else { continue };
            let next = self.next_due_us.entry(m).or_insert(now_us);
            if now_us >= *next {
                out.push(m);
                *next = (*next + iv).max(now_us + iv / 2);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_overrides_and_requests_with_fake_clock() {
        let mut s = Streams::new();
        s.group_hz.insert(Group::Sim, 10.0);
        s.group_hz.insert(Group::Attitude, 4.0);
        let mut counts: HashMap<u32, u32> = HashMap::new();
        for t in (0..10_000_000u64).step_by(20_000) {
            for m in s.due(t) {
                *counts.entry(m).or_default() += 1;
            }
        }
        assert_eq!(counts[&id::SIM_STATE], 100);
        assert_eq!(counts[&id::HEARTBEAT], 10);
        assert_eq!(counts[&id::ATTITUDE], 40);
        assert_eq!(counts[&id::ATTITUDE_TARGET], 40, "the reference attitude streams with the Attitude group");
        assert_eq!(group_of(id::POSITION_TARGET_LOCAL_NED), Some(Group::Position));
        assert!(!counts.contains_key(&id::HIGHRES_IMU));
        assert_eq!(s.set_interval(id::HIGHRES_IMU, 50_000.0), Ok(IntervalChange::Set));
        assert_eq!(s.set_interval(id::ATTITUDE, -1.0), Ok(IntervalChange::Set));
        assert!(s.set_interval(9999, 1000.0).is_err());
        let mut c2: HashMap<u32, u32> = HashMap::new();
        for t in (10_000_000..11_000_000u64).step_by(20_000) {
            for m in s.due(t) {
                *c2.entry(m).or_default() += 1;
            }
        }
        assert_eq!(c2[&id::HIGHRES_IMU], 20);
        assert!(!c2.contains_key(&id::ATTITUDE));
        s.set_interval(id::ATTITUDE, 0.0).unwrap();
        assert_eq!(s.interval_us(id::ATTITUDE), Some(250_000));
        s.request_stream(10, 20, true);
        assert_eq!(s.interval_us(id::ATTITUDE), Some(50_000));
        s.request_stream(0, 0, false);
        assert_eq!(s.interval_us(id::ATTITUDE), None);
    }

    fn count(s: &mut Streams, from_us: u64, to_us: u64, step_us: usize) -> HashMap<u32, u32> {
        let mut c: HashMap<u32, u32> = HashMap::new();
        for t in (from_us..to_us).step_by(step_us) {
            for m in s.due(t) {
                *c.entry(m).or_default() += 1;
            }
        }
        c
    }

    #[test]
    fn heartbeat_cannot_be_disabled_or_sped_up() {
        let mut s = Streams::new();
        for bad in [-1.0, 1.0, 999_999.0, 2_000_000.0, 10_000.0] {
            let e = s.set_interval(id::HEARTBEAT, bad).unwrap_err();
            assert!(e.contains("HEARTBEAT is always sent at 1 Hz"), "{e}");
        }
        assert_eq!(s.set_interval(id::HEARTBEAT, 0.0), Ok(IntervalChange::Set));
        assert_eq!(s.set_interval(id::HEARTBEAT, 1e6), Ok(IntervalChange::Set));
        // REQUEST_DATA_STREAM "all" off and at 100 Hz leaves it alone too.
        s.request_stream(0, 0, false);
        s.request_stream(0, 100, true);
        // 20 s at the 50 Hz control rate: exactly 20 heartbeats.
        assert_eq!(count(&mut s, 0, 20_000_000, 20_000)[&id::HEARTBEAT], 20);
    }

    #[test]
    fn intervals_are_clamped_to_the_control_rate_and_bad_ones_refused() {
        let mut s = Streams::new();
        s.max_hz = 100.0;
        assert_eq!(s.set_interval(id::ATTITUDE, 1.0), Ok(IntervalChange::Clamped(10_000)));
        assert_eq!(s.interval_us(id::ATTITUDE), Some(10_000));
        assert_eq!(s.set_interval(id::HIGHRES_IMU, 10_000.0), Ok(IntervalChange::Set), "the control rate itself is allowed");
        for bad in [-2.0, -1000.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert!(s.set_interval(id::ATTITUDE, bad).unwrap_err().contains("invalid"), "{bad}");
        }
        assert_eq!(s.interval_us(id::ATTITUDE), Some(10_000), "a refusal changes nothing");
        // 1 s stepped at 100 Hz: 100 ATTITUDE, not the 1 MHz asked for.
        assert_eq!(count(&mut s, 0, 1_000_000, 10_000)[&id::ATTITUDE], 100);
        // REQUEST_DATA_STREAM above the maximum is clamped too; SR_* rates above it as well.
        s.request_stream(10, 400, true);
        assert_eq!(s.group_hz[&Group::Attitude], 100.0);
        s.group_hz.insert(Group::Position, 1000.0);
        assert_eq!(s.interval_us(id::GLOBAL_POSITION_INT), Some(10_000));
    }
}
