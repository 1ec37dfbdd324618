//! Typed refusals of the mission compiler, mapped to MAV_MISSION_RESULT for MISSION_ACK.

use std::fmt;

/// The rule a refused mission breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// MAV_CMD the compiler does not know.
    UnknownCommand,
    /// MAV_FRAME not usable for this command.
    UnsupportedFrame,
    /// A parameter (1-based index: 1..4 params, 5..7 x/y/z) is NaN, infinite or out of range.
    InvalidParam(u8),
    /// The mission is empty.
    EmptyMission,
    /// Sequence numbers are not 0, 1, 2, …
    BadSequence,
    /// A flight item while the helicopter is still on the ground (no takeoff first).
    NotAirborne,
    /// Two consecutive points coincide.
    ZeroLengthLeg,
    /// A leg too short for the segments it needs (speed gain, pirouette …).
    LegTooShort,
    /// Speed above the envelope for the direction of flight.
    SpeedOverEnvelope,
    /// A point or maneuver below the altitude floor above ground.
    BelowFloor,
    /// Beyond the allowed horizontal range from the start.
    OutOfRange,
    /// A nominal body rate above the gyro limit with margin.
    RateLimit,
    /// A bank angle above the limit.
    BankLimit,
    /// A nominal control beyond the servo range: the airframe cannot fly this (6.3.7).
    ControlLimit,
    /// Segment compatibility of Fig. 6.1 (regular vs inverted, transitions).
    Compatibility,
    /// An aerobatic maneuver without room or state to gain its entry speed.
    NoRoomForSpeedGain,
    /// Internal synthesis failure (non-finite result): never expected.
    Synthesis,
}

impl Rule {
    fn name(&self) -> String {
        match self {
            Rule::UnknownCommand => "unknown command".into(),
            Rule::UnsupportedFrame => "unsupported frame".into(),
            Rule::InvalidParam(i) => format!("invalid param{i}"),
            Rule::EmptyMission => "empty mission".into(),
            Rule::BadSequence => "bad sequence".into(),
            Rule::NotAirborne => "not airborne".into(),
            Rule::ZeroLengthLeg => "zero-length leg".into(),
            Rule::LegTooShort => "leg too short".into(),
            Rule::SpeedOverEnvelope => "speed over envelope".into(),
            Rule::BelowFloor => "below altitude floor".into(),
            Rule::OutOfRange => "out of range".into(),
            Rule::RateLimit => "rate limit".into(),
            Rule::BankLimit => "bank limit".into(),
            Rule::ControlLimit => "control limit".into(),
            Rule::Compatibility => "segment compatibility".into(),
            Rule::NoRoomForSpeedGain => "no room to gain speed".into(),
            Rule::Synthesis => "synthesis error".into(),
        }
    }
}

/// A refused mission: which item, which rule, and the limit or detail.
#[derive(Debug, Clone, PartialEq)]
pub struct CompileError {
    /// `seq` of the offending item (None: the mission as a whole).
    pub item: Option<u16>,
    pub rule: Rule,
    pub detail: String,
}

impl CompileError {
    pub(crate) fn new(item: Option<u16>, rule: Rule, detail: impl Into<String>) -> Self {
        Self { item, rule, detail: detail.into() }
    }

    /// MAV_MISSION_RESULT code for MISSION_ACK.
    pub fn mav_mission_result(&self) -> u8 {
        use crate::results::mission::*;
        match self.rule {
            Rule::UnknownCommand => UNSUPPORTED,
            Rule::UnsupportedFrame => UNSUPPORTED_FRAME,
            Rule::InvalidParam(i) if (1..=7).contains(&i) => invalid_param(i),
            Rule::InvalidParam(_) => ERROR,
            Rule::BadSequence => INVALID_SEQUENCE,
            Rule::Compatibility | Rule::NotAirborne | Rule::EmptyMission => INVALID_SEQUENCE,
            Rule::Synthesis => ERROR,
            Rule::ZeroLengthLeg
            | Rule::LegTooShort
            | Rule::SpeedOverEnvelope
            | Rule::BelowFloor
            | Rule::OutOfRange
            | Rule::RateLimit
            | Rule::BankLimit
            | Rule::ControlLimit
            | Rule::NoRoomForSpeedGain => DENIED,
        }
    }
}

impl fmt::Display for CompileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.item {
            Some(seq) => write!(f, "item {seq}: {}: {}", self.rule.name(), self.detail),
            None => write!(f, "mission: {}: {}", self.rule.name(), self.detail),
        }
    }
}

impl std::error::Error for CompileError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mav_mission_result_codes() {
        let code = |r| CompileError::new(Some(4), r, "x").mav_mission_result();
        assert_eq!(code(Rule::UnknownCommand), 3);
        assert_eq!(code(Rule::UnsupportedFrame), 2);
        for i in 1..=7u8 {
            assert_eq!(code(Rule::InvalidParam(i)), 5 + i);
        }
        assert_eq!(code(Rule::InvalidParam(9)), 1);
        assert_eq!(code(Rule::BadSequence), 13);
        assert_eq!(code(Rule::Compatibility), 13);
        assert_eq!(code(Rule::Synthesis), 1);
        for r in [Rule::ZeroLengthLeg, Rule::LegTooShort, Rule::SpeedOverEnvelope, Rule::BelowFloor, Rule::OutOfRange, Rule::RateLimit, Rule::BankLimit, Rule::ControlLimit, Rule::NoRoomForSpeedGain] {
            assert_eq!(code(r), 14, "{r:?}");
        }
        let e = CompileError::new(Some(4), Rule::BelowFloor, "1.0 m above ground < floor 3.0 m");
        assert_eq!(e.to_string(), "item 4: below altitude floor: 1.0 m above ground < floor 3.0 m");
        assert_eq!(CompileError::new(None, Rule::EmptyMission, "no items").to_string(), "mission: empty mission: no items");
    }
}
