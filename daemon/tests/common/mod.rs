//! Frames a ground station would send, for the daemon's integration tests.
#![allow(dead_code)]

use akrod::wire::{char_array, encode_v2, FrameParser, RawFrame};
use mavlink::dialects::common::*;

/// `msg` as a parsed MAVLink 2 frame from a GCS (sysid 255, compid 190).
pub fn frame(msg: MavMessage) -> RawFrame {
    FrameParser::new().push(&encode_v2(255, 190, 0, &msg)).remove(0)
}

/// COMMAND_LONG to the vehicle (1, 1).
pub fn cmd(command: MavCmd, p: [f32; 7]) -> RawFrame {
    frame(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: 1,
        target_component: 1,
        confirmation: 0,
    }))
}

/// PARAM_SET of a REAL32 parameter on the vehicle (1, 1).
pub fn param_set(name: &str, v: f32) -> RawFrame {
    frame(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: v,
        target_system: 1,
        target_component: 1,
        param_id: char_array(name),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }))
}
