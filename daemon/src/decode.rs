//! Decoders of the incoming protocol messages whose enum fields may carry values the dialect's
//! typed structs reject (unknown MAV_CMD, MAV_FRAME, mission_type): the daemon must still answer
//! them per spec (MAV_RESULT_UNSUPPORTED, MAV_MISSION_UNSUPPORTED…), so they are read from the raw
//! payload here. Layouts are the MAVLink wire order (fields sorted by size, extensions last).

use crate::wire::RawFrame;

pub const ID_PARAM_REQUEST_READ: u32 = 20;
pub const ID_PARAM_REQUEST_LIST: u32 = 21;
pub const ID_PARAM_SET: u32 = 23;
pub const ID_MISSION_ITEM: u32 = 39;
pub const ID_MISSION_REQUEST: u32 = 40;
pub const ID_MISSION_SET_CURRENT: u32 = 41;
pub const ID_MISSION_REQUEST_LIST: u32 = 43;
pub const ID_MISSION_COUNT: u32 = 44;
pub const ID_MISSION_CLEAR_ALL: u32 = 45;
pub const ID_MISSION_ACK: u32 = 47;
pub const ID_MISSION_REQUEST_INT: u32 = 51;
pub const ID_MISSION_ITEM_INT: u32 = 73;
pub const ID_COMMAND_INT: u32 = 75;
pub const ID_COMMAND_LONG: u32 = 76;

/// Mission types (MAV_MISSION_TYPE).
pub const MISSION_TYPE_MISSION: u8 = 0;
pub const MISSION_TYPE_FENCE: u8 = 1;
pub const MISSION_TYPE_RALLY: u8 = 2;
pub const MISSION_TYPE_ALL: u8 = 255;

struct Rd<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Rd<'a> {
    fn new(b: &'a [u8]) -> Self {
        Self { b, at: 0 }
    }
    fn take<const N: usize>(&mut self) -> [u8; N] {
        let mut a = [0u8; N];
        a.copy_from_slice(&self.b[self.at..self.at + N]);
        self.at += N;
        a
    }
    fn f32(&mut self) -> f32 {
        f32::from_le_bytes(self.take())
    }
    fn i32(&mut self) -> i32 {
        i32::from_le_bytes(self.take())
    }
    fn u16(&mut self) -> u16 {
        u16::from_le_bytes(self.take())
    }
    fn i16(&mut self) -> i16 {
        i16::from_le_bytes(self.take())
    }
    fn u8(&mut self) -> u8 {
        self.take::<1>()[0]
    }
}

/// A mission item in its INT representation (MISSION_ITEM floats are converted on the way in).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ItemWire {
    pub seq: u16,
    pub frame: u8,
    pub command: u16,
    pub current: u8,
    pub autocontinue: u8,
    pub params: [f32; 4],
    /// Latitude ×1e7 (global frames) or x in m ×1e4 (local frames), as MISSION_ITEM_INT.
    pub x: i32,
    pub y: i32,
    pub z: f32,
    pub mission_type: u8,
    pub target_system: u8,
    pub target_component: u8,
}

// The frame sets are the compiler's (one reading of frames: `akro_traj::from_wire`).
pub use akro_traj::{is_global_frame as frame_is_global, is_local_frame as frame_is_local};

fn float_to_int(frame: u8, v: f32) -> Option<i32> {
    let scaled = if frame_is_local(frame) { v as f64 * 1e4 } else { v as f64 * 1e7 };
    if !scaled.is_finite() || scaled.abs() > i32::MAX as f64 {
        return None;
    }
    Some(scaled.round() as i32)
}

/// x/y back to the float representation of MISSION_ITEM.
pub fn int_to_float(frame: u8, v: i32) -> f32 {
    if frame_is_local(frame) {
        (v as f64 / 1e4) as f32
    } else {
        (v as f64 / 1e7) as f32
    }
}

/// Decode MISSION_ITEM (39) or MISSION_ITEM_INT (73). `None` if x/y of a float item are not
/// representable (NaN position in a global frame is kept as 0 with the params intact).
pub fn mission_item(f: &RawFrame) -> Option<ItemWire> {
    let p = f.padded(38);
    let mut r = Rd::new(&p);
    let params = [r.f32(), r.f32(), r.f32(), r.f32()];
    let (x, y) = if f.msgid == ID_MISSION_ITEM_INT {
        (r.i32(), r.i32())
    } else {
        let (xf, yf) = (r.f32(), r.f32());
        // DO/CONDITION items carry NaN or 0 here: keep 0 (their x/y have no meaning).
        (float_to_int(p[34], xf).unwrap_or(0), float_to_int(p[34], yf).unwrap_or(0))
    };
    let z = r.f32();
    let seq = r.u16();
    let command = r.u16();
    let target_system = r.u8();
    let target_component = r.u8();
    let frame = r.u8();
    let current = r.u8();
    let autocontinue = r.u8();
    let mission_type = r.u8();
    Some(ItemWire { seq, frame, command, current, autocontinue, params, x, y, z, mission_type, target_system, target_component })
}

/// MISSION_COUNT: (count, mission_type, target sys, target comp).
pub fn mission_count(f: &RawFrame) -> (u16, u8, u8, u8) {
    let p = f.padded(5);
    (u16::from_le_bytes([p[0], p[1]]), p[4], p[2], p[3])
}

/// MISSION_REQUEST / MISSION_REQUEST_INT: (seq, mission_type, target sys, target comp).
pub fn mission_request(f: &RawFrame) -> (u16, u8, u8, u8) {
    let p = f.padded(5);
    (u16::from_le_bytes([p[0], p[1]]), p[4], p[2], p[3])
}

/// MISSION_REQUEST_LIST / MISSION_CLEAR_ALL: (mission_type, target sys, target comp).
pub fn mission_list(f: &RawFrame) -> (u8, u8, u8) {
    let p = f.padded(3);
    (p[2], p[0], p[1])
}

/// MISSION_ACK: (result, mission_type, target sys, target comp).
pub fn mission_ack(f: &RawFrame) -> (u8, u8, u8, u8) {
    let p = f.padded(4);
    (p[2], p[3], p[0], p[1])
}

/// MISSION_SET_CURRENT: (seq, target sys, target comp).
pub fn mission_set_current(f: &RawFrame) -> (u16, u8, u8) {
    let p = f.padded(4);
    (u16::from_le_bytes([p[0], p[1]]), p[2], p[3])
}

/// COMMAND_LONG or COMMAND_INT, unified (COMMAND_INT x/y kept as integers in `xy_int`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandWire {
    pub command: u16,
    /// p1..p7; for COMMAND_INT p5/p6 are x/y as f32 of the integers and p7 = z.
    pub params: [f32; 7],
    pub is_int: bool,
    pub xy_int: [i32; 2],
    pub frame: u8,
    pub target_system: u8,
    pub target_component: u8,
    pub confirmation: u8,
}

pub fn command(f: &RawFrame) -> CommandWire {
    let p = f.padded(35);
    let mut r = Rd::new(&p);
    if f.msgid == ID_COMMAND_LONG {
        let params = [r.f32(), r.f32(), r.f32(), r.f32(), r.f32(), r.f32(), r.f32()];
        let command = r.u16();
        let (ts, tc, conf) = (r.u8(), r.u8(), r.u8());
        CommandWire { command, params, is_int: false, xy_int: [0, 0], frame: 0, target_system: ts, target_component: tc, confirmation: conf }
    } else {
        let (p1, p2, p3, p4) = (r.f32(), r.f32(), r.f32(), r.f32());
        let (x, y) = (r.i32(), r.i32());
        let z = r.f32();
        let command = r.u16();
        let (ts, tc, frame) = (r.u8(), r.u8(), r.u8());
        CommandWire {
            command,
            params: [p1, p2, p3, p4, x as f32, y as f32, z],
            is_int: true,
            xy_int: [x, y],
            frame,
            target_system: ts,
            target_component: tc,
            confirmation: 0,
        }
    }
}

/// PARAM_SET: (name, value, type, target sys, target comp).
pub fn param_set(f: &RawFrame) -> (String, f32, u8, u8, u8) {
    let p = f.padded(23);
    let v = f32::from_le_bytes([p[0], p[1], p[2], p[3]]);
    (param_name(&p[6..22]), v, p[22], p[4], p[5])
}

/// PARAM_REQUEST_READ: (name, index, target sys, target comp).
pub fn param_request_read(f: &RawFrame) -> (String, i16, u8, u8) {
    let p = f.padded(20);
    let mut r = Rd::new(&p);
    let idx = r.i16();
    (param_name(&p[4..20]), idx, p[2], p[3])
}

/// PARAM_REQUEST_LIST: (target sys, target comp).
pub fn param_request_list(f: &RawFrame) -> (u8, u8) {
    let p = f.padded(2);
    (p[0], p[1])
}

fn param_name(b: &[u8]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{encode_v2, FrameParser};
    use mavlink::dialects::common::*;
    use mavlink::Message;

    fn frame(msg: &MavMessage) -> RawFrame {
        FrameParser::new().push(&encode_v2(255, 190, 0, msg)).remove(0)
    }

    #[test]
    fn mission_item_int_and_float_agree() {
        let int = MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: 2.0,
            param4: f32::NAN,
            x: 473977420,
            y: 85455940,
            z: 30.0,
            seq: 5,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            target_system: 1,
            target_component: 1,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            autocontinue: 1,
            ..Default::default()
        });
        let a = mission_item(&frame(&int)).unwrap();
        assert_eq!((a.seq, a.command, a.frame, a.x, a.y, a.z), (5, 16, 6, 473977420, 85455940, 30.0));
        assert!(a.params[3].is_nan());
        let fl = MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
            x: 47.397742,
            y: 8.545594,
            z: 30.0,
            seq: 5,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            ..Default::default()
        });
        let b = mission_item(&frame(&fl)).unwrap();
        // f32 degrees carry ~7 digits: within 1e-5 deg (~1 m).
        assert!((b.x - 473977420).abs() < 100, "{}", b.x);
        assert_eq!(b.frame, 3);
    }

    #[test]
    fn unknown_command_id_is_decoded() {
        let mut bytes = encode_v2(
            255,
            190,
            0,
            &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA { command: MavCmd::MAV_CMD_NAV_WAYPOINT, param1: 1.5, target_system: 1, ..Default::default() }),
        );
        // Patch the command to 9999 (not in the dialect) and fix the CRC.
        let n = bytes.len();
        bytes[10 + 28] = (9999u16 & 0xff) as u8;
        bytes[10 + 29] = (9999u16 >> 8) as u8;
        let crc = mavlink::calculate_crc(&bytes[1..n - 2], MavMessage::extra_crc(76));
        bytes[n - 2..].copy_from_slice(&crc.to_le_bytes());
        let f = FrameParser::new().push(&bytes).remove(0);
        assert!(f.decode().is_none(), "the typed decoder rejects it");
        let c = command(&f);
        assert_eq!((c.command, c.params[0], c.target_system), (9999, 1.5, 1));
    }

    #[test]
    fn param_set_fields() {
        let m = MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 2.5,
            target_system: 1,
            target_component: 1,
            param_id: crate::wire::char_array("AKRO_TKOFF_SPD"),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        });
        assert_eq!(param_set(&frame(&m)), ("AKRO_TKOFF_SPD".to_string(), 2.5, 9, 1, 1));
    }
}
