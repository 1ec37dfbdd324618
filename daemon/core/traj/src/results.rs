//! MAVLink's result codes, declared once for the whole vehicle: MAV_MISSION_RESULT (MISSION_ACK)
//! and MAV_RESULT (COMMAND_ACK). The compiler's refusals (`CompileError::mav_mission_result`)
//! and the core's (`akro_core::Refusal::mav_result`) map onto them where they are defined; the
//! daemon's services answer with these constants. (The compiler speaks MAVLink's mission
//! language already: MAV_CMD numbers, `cmd`.)

/// MAV_MISSION_RESULT.
pub mod mission {
    pub const ACCEPTED: u8 = 0;
    pub const ERROR: u8 = 1;
    pub const UNSUPPORTED_FRAME: u8 = 2;
    pub const UNSUPPORTED: u8 = 3;
    pub const NO_SPACE: u8 = 4;
    pub const INVALID: u8 = 5;
    /// INVALID_PARAM1 … INVALID_PARAM7 are 6 … 12 (`invalid_param`).
    pub const INVALID_PARAM1: u8 = 6;
    pub const INVALID_PARAM5_X: u8 = 10;
    pub const INVALID_PARAM6_Y: u8 = 11;
    pub const INVALID_PARAM7: u8 = 12;
    pub const INVALID_SEQUENCE: u8 = 13;
    pub const DENIED: u8 = 14;
    pub const OPERATION_CANCELLED: u8 = 15;

    /// MAV_MISSION_INVALID_PARAMi for the 1-based parameter index i (1..=7).
    pub const fn invalid_param(i: u8) -> u8 {
        INVALID_PARAM1 + i - 1
    }
}

/// MAV_RESULT.
pub mod command {
    pub const ACCEPTED: u8 = 0;
    pub const TEMPORARILY_REJECTED: u8 = 1;
    pub const DENIED: u8 = 2;
    pub const UNSUPPORTED: u8 = 3;
    pub const FAILED: u8 = 4;
}
