//! A mission item as MAVLink carries it → the compiler's item, in local NED about home: the one
//! reading of frames and positions. The daemon uses it for uploads and `--mission`, the lockstep
//! tools for WPL and `.plan` files, so that a simulated campaign flies what akrod flies.
//!
//! - Global frames: latitude/longitude in degrees; altitude above MSL (GLOBAL, GLOBAL_INT) or
//!   above home (the relative and terrain frames: the compiler refuses terrain frames by rule).
//!   Latitude = longitude = 0 is "here" (NOTES §3: LOITER_TIME 0,0). Altitude 0 on a NAV item
//!   (not item 0, where a QGC WPL home line sits) is "the current altitude", as ArduPilot's
//!   `loc_from_cmd` reads it, in every global frame: NaN for the compiler.
//! - Local frames: north, east, down in metres.
//! - Frames without a position pass x/y/z as they are: whether the command needs one is the
//!   compiler's rule (`Rule::UnsupportedFrame`).

use crate::mission::{cmd, MissionItem};
use akro_frames::geo::{GeoError, GeoHome};
use std::fmt;

/// A mission item's MAVLink fields, x/y in their units: degrees in the global frames, metres in
/// the local ones (MISSION_ITEM_INT's integers × 1e-7 resp. × 1e-4), as sent otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireItem {
    pub seq: u16,
    pub frame: u8,
    pub command: u16,
    pub params: [f32; 4],
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub autocontinue: bool,
}

/// Why an item's position cannot be used.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PositionError {
    /// The altitude is NaN or infinite.
    AltitudeNotANumber,
    /// Latitude, longitude or altitude out of range (the field is in the error).
    Geo(GeoError),
}

impl fmt::Display for PositionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PositionError::AltitudeNotANumber => write!(f, "altitude is not a number"),
            PositionError::Geo(e) => write!(f, "position: {e}"),
        }
    }
}

impl std::error::Error for PositionError {}

/// Frames whose x/y are latitude/longitude.
pub fn is_global_frame(frame: u8) -> bool {
    matches!(frame, 0 | 3 | 5 | 6 | 10 | 11)
}

/// Frames whose x/y/z are metres (LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED,
/// LOCAL_FRD, LOCAL_FLU).
pub fn is_local_frame(frame: u8) -> bool {
    matches!(frame, 1 | 7 | 8 | 9 | 20 | 21)
}

/// NAV commands whose altitude 0 means "the current altitude" (ArduPilot Copter): WAYPOINT,
/// LOITER_UNLIM, LOITER_TURNS, LOITER_TIME, LAND, SPLINE_WAYPOINT; and akro's FUNNEL (a circle
/// like LOITER_TURNS).
const ALT0_IS_CURRENT: [u16; 7] = [cmd::NAV_WAYPOINT, cmd::NAV_LOITER_UNLIM, cmd::NAV_LOITER_TURNS, cmd::NAV_LOITER_TIME, cmd::NAV_LAND, cmd::NAV_SPLINE_WAYPOINT, cmd::FUNNEL];

/// The compiler's item for `it` about `home`.
pub fn from_wire(it: &WireItem, home: &GeoHome) -> Result<MissionItem, PositionError> {
    let pos = if is_global_frame(it.frame) {
        let alt_msl_m = match it.frame {
            0 | 5 => it.z,
            _ => home.alt_msl_m + it.z,
        };
        if !alt_msl_m.is_finite() {
            return Err(PositionError::AltitudeNotANumber);
        }
        let mut pos = if it.x != 0.0 || it.y != 0.0 {
            home.try_to_ned(it.x, it.y, alt_msl_m).map_err(PositionError::Geo)?
        } else {
            [f64::NAN, f64::NAN, home.alt_msl_m - alt_msl_m]
        };
        if it.z == 0.0 && it.seq != 0 && ALT0_IS_CURRENT.contains(&it.command) {
            pos[2] = f64::NAN;
        }
        pos
    } else {
        [it.x, it.y, it.z]
    };
    Ok(MissionItem { seq: it.seq, command: it.command, frame: it.frame, params: it.params, pos_ned_m: pos, autocontinue: it.autocontinue })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wire(seq: u16, frame: u8, command: u16, x: f64, y: f64, z: f64) -> WireItem {
        WireItem { seq, frame, command, params: [0.0; 4], x, y, z, autocontinue: true }
    }

    #[test]
    fn frames_here_and_the_current_altitude() {
        let home = GeoHome::DEFAULT;
        // 0.0009° north of home, 10 m above it (relative) = 10 m + home above MSL (MSL frame).
        let rel = from_wire(&wire(1, 6, cmd::NAV_WAYPOINT, home.lat_deg + 0.0009, home.lon_deg, 10.0), &home).unwrap();
        let msl = from_wire(&wire(1, 5, cmd::NAV_WAYPOINT, home.lat_deg + 0.0009, home.lon_deg, home.alt_msl_m + 10.0), &home).unwrap();
        assert!((rel.pos_ned_m[0] - 100.1).abs() < 0.2 && (rel.pos_ned_m[2] + 10.0).abs() < 0.01, "{:?}", rel.pos_ned_m);
        for i in 0..3 {
            assert!((rel.pos_ned_m[i] - msl.pos_ned_m[i]).abs() < 1e-9);
        }
        // 0,0: here, at the altitude given (in either altitude frame).
        let here = from_wire(&wire(2, 3, cmd::NAV_LOITER_TIME, 0.0, 0.0, 15.0), &home).unwrap();
        assert!(here.pos_ned_m[0].is_nan() && here.pos_ned_m[1].is_nan() && here.pos_ned_m[2] == -15.0);
        let here = from_wire(&wire(2, 0, cmd::NAV_LOITER_TIME, 0.0, 0.0, home.alt_msl_m + 15.0), &home).unwrap();
        assert!(here.pos_ned_m[0].is_nan() && (here.pos_ned_m[2] + 15.0).abs() < 1e-9);
        // Altitude 0 on a NAV item: the current altitude; not on item 0 (a home line), not on a
        // takeoff.
        assert!(from_wire(&wire(3, 6, cmd::NAV_WAYPOINT, home.lat_deg + 0.0009, home.lon_deg, 0.0), &home).unwrap().pos_ned_m[2].is_nan());
        let home_line = from_wire(&wire(0, 0, cmd::NAV_WAYPOINT, home.lat_deg, home.lon_deg, 0.0), &home).unwrap();
        assert!((home_line.pos_ned_m[2] - home.alt_msl_m).abs() < 1e-6, "{:?}", home_line.pos_ned_m);
        assert_eq!(from_wire(&wire(1, 3, cmd::NAV_TAKEOFF, 0.0, 0.0, 0.0), &home).unwrap().pos_ned_m[2], 0.0);
        // A FUNNEL reads its centre as NAV_LOITER_TURNS: 0/0 at altitude 0, here at this altitude.
        assert!(from_wire(&wire(2, 6, cmd::FUNNEL, 0.0, 0.0, 0.0), &home).unwrap().pos_ned_m.iter().all(|v| v.is_nan()));
        // Local frames are metres; a frame without a position passes its fields on.
        assert_eq!(from_wire(&wire(4, 1, cmd::NAV_WAYPOINT, 5.0, -3.0, -20.0), &home).unwrap().pos_ned_m, [5.0, -3.0, -20.0]);
        assert_eq!(from_wire(&wire(5, 2, 178, 1.0, 2.0, 3.0), &home).unwrap().pos_ned_m, [1.0, 2.0, 3.0]);
    }

    #[test]
    fn positions_that_cannot_be_used() {
        let home = GeoHome::DEFAULT;
        assert_eq!(from_wire(&wire(1, 6, cmd::NAV_WAYPOINT, 47.0, 8.0, f64::NAN), &home), Err(PositionError::AltitudeNotANumber));
        assert!(matches!(from_wire(&wire(1, 6, cmd::NAV_WAYPOINT, 95.0, 8.0, 10.0), &home), Err(PositionError::Geo(GeoError::LatitudeOutOfRange(_)))));
        assert!(matches!(from_wire(&wire(1, 5, cmd::NAV_WAYPOINT, 47.0, 190.0, 10.0), &home), Err(PositionError::Geo(GeoError::LongitudeOutOfRange(_)))));
        assert_eq!(PositionError::AltitudeNotANumber.to_string(), "altitude is not a number");
    }
}
