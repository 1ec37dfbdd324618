//! Telemetry stream scheduler: which message is due when. Rates come from the SR_* parameters
//! (grouped as ArduPilot's streams, so REQUEST_DATA_STREAM maps onto them) and can be overridden
//! per message by SET_MESSAGE_INTERVAL. Time (µs since boot) is injected.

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
        SYS_STATUS | GPS_RAW_INT | MISSION_CURRENT | NAV_CONTROLLER_OUTPUT | EXTENDED_SYS_STATE | FENCE_STATUS => Group::ExtStatus,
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

#[derive(Debug, Clone, Default)]
pub struct Streams {
    /// Group rates [Hz] (from parameters or REQUEST_DATA_STREAM).
    pub group_hz: HashMap<Group, f32>,
    /// Per-message override interval [µs]; negative = disabled.
    overrides: HashMap<u32, i64>,
    next_due_us: HashMap<u32, u64>,
}

impl Streams {
    pub fn new() -> Self {
        let mut s = Self::default();
        s.group_hz.insert(Group::Fixed, 1.0);
        s.group_hz.insert(Group::OnRequest, 0.0);
        s
    }

    /// Interval of a message now [µs] (None = not sent).
    pub fn interval_us(&self, msg: u32) -> Option<u64> {
        if let Some(&o) = self.overrides.get(&msg) {
            return (o > 0).then_some(o as u64);
        }
        let hz = *self.group_hz.get(&group_of(msg)?).unwrap_or(&0.0);
        (hz > 0.0 && hz.is_finite()).then(|| (1e6 / hz as f64).round() as u64)
    }

    /// SET_MESSAGE_INTERVAL: interval_us −1 disables, 0 restores the default, > 0 sets.
    /// Returns false for messages we cannot stream.
    pub fn set_interval(&mut self, msg: u32, interval_us: f32) -> bool {
        if group_of(msg).is_none() || !interval_us.is_finite() {
            return false;
        }
        if interval_us == 0.0 {
            self.overrides.remove(&msg);
        } else if interval_us < 0.0 {
            self.overrides.insert(msg, -1);
        } else {
            self.overrides.insert(msg, (interval_us as i64).max(1000));
        }
        self.next_due_us.remove(&msg);
        true
    }

    /// REQUEST_DATA_STREAM (start_stop 0 stops).
    pub fn request_stream(&mut self, stream: u8, rate_hz: u16, start: bool) {
        for g in groups_of_stream(stream) {
            self.group_hz.insert(g, if start { rate_hz as f32 } else { 0.0 });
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
        assert!(s.set_interval(id::HIGHRES_IMU, 50_000.0));
        assert!(s.set_interval(id::ATTITUDE, -1.0));
        assert!(!s.set_interval(9999, 1000.0));
        let mut c2: HashMap<u32, u32> = HashMap::new();
        for t in (10_000_000..11_000_000u64).step_by(20_000) {
            for m in s.due(t) {
                *c2.entry(m).or_default() += 1;
            }
        }
        assert_eq!(c2[&id::HIGHRES_IMU], 20);
        assert!(!c2.contains_key(&id::ATTITUDE));
        s.set_interval(id::ATTITUDE, 0.0);
        assert_eq!(s.interval_us(id::ATTITUDE), Some(250_000));
        s.request_stream(10, 20, true);
        assert_eq!(s.interval_us(id::ATTITUDE), Some(50_000));
        s.request_stream(0, 0, false);
        assert_eq!(s.interval_us(id::ATTITUDE), None);
    }
}
