//! MAVLink mission items as the compiler receives them (NOTES §3 "Mission items").

/// One mission item, positions already converted to local NED by the caller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionItem {
    /// MAVLink sequence number (seq 0 is the first item).
    pub seq: u16,
    /// MAV_CMD.
    pub command: u16,
    /// MAV_FRAME.
    pub frame: u8,
    /// param1..param4.
    pub params: [f32; 4],
    /// x/y/z (param5..7) in local NED [m]; NaN where unused.
    pub pos_ned_m: [f64; 3],
    /// MAVLink autocontinue (the compiled trajectory always continues; kept for the caller).
    pub autocontinue: bool,
}

impl MissionItem {
    /// An item with the given command, NaN position and zero parameters (test and tool helper).
    pub fn new(seq: u16, command: u16) -> Self {
        let frame = if (100..300).contains(&command) { frame::MISSION } else { frame::GLOBAL_RELATIVE_ALT_INT };
        Self { seq, command, frame, params: [0.0; 4], pos_ned_m: [f64::NAN; 3], autocontinue: true }
    }
    /// Builder: sets the parameters.
    pub fn with_params(mut self, params: [f32; 4]) -> Self {
        self.params = params;
        self
    }
    /// Builder: sets the NED position.
    pub fn at(mut self, pos_ned_m: [f64; 3]) -> Self {
        self.pos_ned_m = pos_ned_m;
        self
    }
}

/// Pose of the helicopter when the mission starts (the reference point R, eqs. 7.1–7.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartState {
    pub pos_ned_m: [f64; 3],
    pub yaw_rad: f64,
    pub on_ground: bool,
}

/// MAV_CMD numbers understood by the compiler (NOTES §3).
pub mod cmd {
    pub const NAV_WAYPOINT: u16 = 16;
    pub const NAV_LOITER_UNLIM: u16 = 17;
    pub const NAV_LOITER_TURNS: u16 = 18;
    pub const NAV_LOITER_TIME: u16 = 19;
    pub const NAV_RETURN_TO_LAUNCH: u16 = 20;
    pub const NAV_LAND: u16 = 21;
    pub const NAV_TAKEOFF: u16 = 22;
    pub const NAV_SPLINE_WAYPOINT: u16 = 82;
    pub const NAV_DELAY: u16 = 93;
    pub const CONDITION_DELAY: u16 = 112;
    pub const CONDITION_DISTANCE: u16 = 114;
    pub const CONDITION_YAW: u16 = 115;
    pub const DO_JUMP: u16 = 177;
    pub const DO_CHANGE_SPEED: u16 = 178;
    pub const DO_SET_HOME: u16 = 179;
    pub const DO_LAND_START: u16 = 189;
    pub const DO_SET_ROI_LOCATION: u16 = 195;
    pub const DO_SET_ROI_NONE: u16 = 197;
    pub const DO_SET_ROI: u16 = 201;
    pub const LOOP: u16 = 31000;
    pub const AILERON_ROLL: u16 = 31001;
    pub const HAMMERHEAD: u16 = 31002;
    pub const TO_INVERTED: u16 = 31003;
    pub const TO_REGULAR: u16 = 31004;
    pub const PIROUETTE: u16 = 31005;
    pub const FLIP: u16 = 31006;
    pub const FUNNEL: u16 = 31007;
}

/// MAV_FRAME numbers.
pub mod frame {
    pub const GLOBAL: u8 = 0;
    pub const LOCAL_NED: u8 = 1;
    pub const MISSION: u8 = 2;
    pub const GLOBAL_RELATIVE_ALT: u8 = 3;
    pub const GLOBAL_INT: u8 = 5;
    pub const GLOBAL_RELATIVE_ALT_INT: u8 = 6;

    /// Frames that carry a position the caller converted to local NED.
    pub fn is_position_frame(f: u8) -> bool {
        matches!(f, GLOBAL | LOCAL_NED | GLOBAL_RELATIVE_ALT | GLOBAL_INT | GLOBAL_RELATIVE_ALT_INT)
    }
}
