//! The door every command and setpoint passes before it reaches the flight core (issue 17):
//! one place that checks what a link sent, field by field, against what the command uses.
//!
//! - Every value a command uses is finite (NaN only where MAVLink defines it as "unset");
//! - latitudes in ±90°, longitudes in ±180°;
//! - a commanded position within `LIM_DIST_MAX` of home horizontally and between the ground at
//!   home and `LIM_ALT_MAX` above it;
//! - COMMAND_INT / setpoint frames the command can honour (terrain frames need terrain data,
//!   which akro does not have).
//!
//! A refusal names the message, the field and the reason; it is answered MAV_RESULT_DENIED (or
//! MISSION_ACK ERROR for a guided mission item) with that text as STATUSTEXT. Fields a command
//! does not use are not checked (MAVSDK and QGC send NaN or 0 there).
//!
//! Pure: `now`, home and the vehicle's pose are arguments.

use crate::decode::CommandWire;
use mavlink::dialects::common::{PositionTargetTypemask, SET_POSITION_TARGET_GLOBAL_INT_DATA, SET_POSITION_TARGET_LOCAL_NED_DATA};

/// What the door measures against: home, the vehicle's pose and the limits.
#[derive(Debug, Clone, Copy)]
pub struct DoorContext {
    /// Altitude of home (the NED origin) above MSL [m]; latitude/longitude go to NED through the
    /// vehicle's own conversion (`to_ned`).
    pub home_alt_msl_m: f64,
    /// Estimated position (NED about home) [m] and heading [rad] of the vehicle.
    pub pos_ned_m: [f64; 3],
    pub yaw_rad: f64,
    /// LIM_ALT_MAX: highest commanded altitude above home [m].
    pub max_alt_m: f64,
    /// LIM_DIST_MAX: farthest commanded position from home, horizontally [m].
    pub max_dist_m: f64,
}

/// A refusal: the text names the message and field.
pub type Refused = String;

/// Frames whose position is latitude/longitude and an altitude akro can use: GLOBAL(_INT) above
/// MSL, GLOBAL_RELATIVE_ALT(_INT) above home.
fn global_frame_ok(what: &str, frame: u8) -> Result<(), Refused> {
    match frame {
        0 | 3 | 5 | 6 => Ok(()),
        10 | 11 => Err(format!("{what}: frame {frame} (terrain altitude) needs terrain data, which akro does not have: use GLOBAL_RELATIVE_ALT (6)")),
        f => Err(format!("{what}: frame {f} is not a global frame (GLOBAL 0/5, GLOBAL_RELATIVE_ALT 3/6)")),
    }
}

/// A frame's altitude above MSL from the value sent.
fn alt_msl(frame: u8, alt: f64, ctx: &DoorContext) -> f64 {
    match frame {
        0 | 5 => alt,
        _ => ctx.home_alt_msl_m + alt,
    }
}

/// Latitude/longitude in range and finite.
pub fn check_lat_lon(what: &str, lat_deg: f64, lon_deg: f64) -> Result<(), Refused> {
    if !lat_deg.is_finite() || lat_deg.abs() > 90.0 {
        return Err(format!("{what}: latitude {lat_deg} is not in [-90, 90] deg"));
    }
    if !lon_deg.is_finite() || lon_deg.abs() > 180.0 {
        return Err(format!("{what}: longitude {lon_deg} is not in [-180, 180] deg"));
    }
    Ok(())
}

/// A commanded NED position [m] within the distance and altitude limits.
pub fn check_ned(what: &str, ned: [f64; 3], ctx: &DoorContext) -> Result<[f64; 3], Refused> {
    if !ned.iter().all(|x| x.is_finite()) {
        return Err(format!("{what}: position {ned:?} is not finite"));
    }
    check_dist(what, ned, ctx)?;
    check_alt(what, ned[2], ctx)?;
    Ok(ned)
}

/// Horizontally within LIM_DIST_MAX of home.
fn check_dist(what: &str, ned: [f64; 3], ctx: &DoorContext) -> Result<(), Refused> {
    let dist = ned[0].hypot(ned[1]);
    if !(dist <= ctx.max_dist_m) {
        return Err(format!("{what}: target {:.0} m from home is beyond LIM_DIST_MAX {:.0} m", dist, ctx.max_dist_m));
    }
    Ok(())
}

/// NED z between the ground at home and LIM_ALT_MAX above it.
fn check_alt(what: &str, z_ned_m: f64, ctx: &DoorContext) -> Result<(), Refused> {
    let alt = -z_ned_m;
    if !(0.0..=ctx.max_alt_m).contains(&alt) {
        return Err(format!("{what}: altitude {alt:.1} m above home is outside [0, {:.0}] (LIM_ALT_MAX)", ctx.max_alt_m));
    }
    Ok(())
}

/// A global position (deg, deg, altitude in `frame`) → NED about home, checked.
pub fn global_to_ned(what: &str, frame: u8, lat_deg: f64, lon_deg: f64, alt: f64, ctx: &DoorContext, to_ned: &dyn Fn(f64, f64, f64) -> Option<[f64; 3]>) -> Result<[f64; 3], Refused> {
    global_frame_ok(what, frame)?;
    check_lat_lon(what, lat_deg, lon_deg)?;
    if !alt.is_finite() {
        return Err(format!("{what}: altitude {alt} is not finite"));
    }
    let ned = to_ned(lat_deg, lon_deg, alt_msl(frame, alt, ctx)).ok_or_else(|| format!("{what}: position {lat_deg}, {lon_deg}, {alt} m is not valid"))?;
    check_ned(what, ned, ctx)
}

/// The command's name as MAVLink spells it, without the prefix.
fn cmd_name(command: u16) -> String {
    use num_traits::FromPrimitive;
    match mavlink::dialects::common::MavCmd::from_u16(command) {
        Some(c) => format!("{c:?}").trim_start_matches("MAV_CMD_").to_string(),
        None => format!("command {command}"),
    }
}

/// The position a COMMAND_LONG/INT carries, if set: (lat, lon) in degrees. Unset is NaN
/// (COMMAND_LONG), INT32_MAX (COMMAND_INT), or 0/0 (what QGC and MAVProxy send).
pub fn command_lat_lon(c: &CommandWire) -> Option<(f64, f64)> {
    let (lat, lon) = if c.is_int {
        if c.xy_int.contains(&i32::MAX) {
            return None;
        }
        (c.xy_int[0] as f64 / 1e7, c.xy_int[1] as f64 / 1e7)
    } else {
        (c.params[4] as f64, c.params[5] as f64)
    };
    if (lat.is_nan() && lon.is_nan()) || (lat == 0.0 && lon == 0.0) {
        None
    } else {
        Some((lat, lon))
    }
}

/// A parameter the command uses must be finite or NaN ("unset", where `nan_ok`).
fn finite(what: &str, idx: usize, v: f32, nan_ok: bool) -> Result<(), Refused> {
    if v.is_finite() || (nan_ok && v.is_nan()) {
        Ok(())
    } else {
        Err(format!("{what}: param{} {v} is not a finite number", idx + 1))
    }
}

/// COMMAND_LONG / COMMAND_INT at the door: the fields each command uses. Commands that take a
/// position (TAKEOFF, LAND, REPOSITION, ORBIT) have it checked in full — even LAND, which lands
/// where it is (ArduPilot Copter) but must not be sent a landing point it cannot have meant.
/// Returns DO_REPOSITION's target (NED about home; a NaN altitude is the current one).
pub fn check_command(c: &CommandWire, ctx: &DoorContext, to_ned: &dyn Fn(f64, f64, f64) -> Option<[f64; 3]>) -> Result<Option<[f64; 3]>, Refused> {
    let what = cmd_name(c.command);
    let p = c.params;
    // COMMAND_INT's frame; COMMAND_LONG has none and its altitudes are above MSL (PX4's reading,
    // what MAVSDK sends).
    let frame = if c.is_int { c.frame } else { 0 };
    let here_msl = ctx.home_alt_msl_m - ctx.pos_ned_m[2];
    // The commanded position at altitude p[alt_idx] (NaN: the current altitude).
    let target = |lat: f64, lon: f64, alt_idx: usize| -> Result<[f64; 3], Refused> {
        let a = p[alt_idx] as f64;
        let (f, a) = if a.is_nan() { (0, here_msl) } else { (frame, a) };
        global_to_ned(&what, f, lat, lon, a, ctx, to_ned)
    };
    if c.is_int && matches!(c.command, 21 | 22 | 34 | 192) {
        global_frame_ok(&what, c.frame)?;
    }
    match c.command {
        // NAV_TAKEOFF: p7 altitude (NaN/0: the default).
        22 => finite(&what, 6, p[6], true).map(|()| None),
        // NAV_LAND: p4 yaw; p5, p6 a landing point (lands here; checked horizontally).
        21 => {
            finite(&what, 3, p[3], true)?;
            if let Some((lat, lon)) = command_lat_lon(c) {
                check_lat_lon(&what, lat, lon)?;
                let ned = to_ned(lat, lon, here_msl).ok_or_else(|| format!("{what}: landing point {lat}, {lon} is not valid"))?;
                check_dist(&what, ned, ctx)?;
            }
            Ok(None)
        }
        // DO_REPOSITION: p1 speed (−1/NaN: default), p4 yaw (NaN: current yaw mode), p5..p7.
        192 => {
            finite(&what, 0, p[0], true)?;
            finite(&what, 3, p[3], true)?;
            finite(&what, 6, p[6], true)?;
            match command_lat_lon(c) {
                Some((lat, lon)) => target(lat, lon, 6).map(Some),
                // Unset (PX4, MAVLink spec): stay where it is horizontally, change the altitude.
                None => {
                    let a = p[6] as f64;
                    let z = if a.is_nan() { ctx.pos_ned_m[2] } else { ctx.home_alt_msl_m - alt_msl(frame, a, ctx) };
                    check_ned(&what, [ctx.pos_ned_m[0], ctx.pos_ned_m[1], z], ctx).map(Some)
                }
            }
        }
        // DO_ORBIT: p1 radius, p2 speed, p4 angle (NaN: defaults), centre p5..p7 (unset: here).
        34 => {
            for i in [0, 1, 3, 6] {
                finite(&what, i, p[i], true)?;
            }
            if p[0].is_finite() && !(1.0..=1000.0).contains(&p[0].abs()) {
                return Err(format!("{what}: param1 radius {} m is not in [1, 1000] m", p[0]));
            }
            if let Some((lat, lon)) = command_lat_lon(c) {
                // The centre's altitude is above MSL whatever the frame (see Autopilot::orbit).
                let a = if p[6].is_nan() { here_msl } else { p[6] as f64 };
                global_to_ned(&what, 0, lat, lon, a, ctx, to_ned)?;
            } else if !p[6].is_nan() {
                check_alt(&what, ctx.home_alt_msl_m - p[6] as f64, ctx)?;
            }
            Ok(None)
        }
        // DO_CHANGE_SPEED: p2 speed.
        178 => finite(&what, 1, p[1], false).map(|()| None),
        _ => Ok(None),
    }
}

/// What a SET_POSITION_TARGET_* asks for, once checked: a position target (NED about home) and
/// a yaw (NaN: the current yaw mode).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionTarget {
    pub pos_ned_m: [f64; 3],
    pub yaw_rad: f64,
}

/// The type_mask bits of the position (x, y, z ignore).
const POS_IGNORE: u16 = 0b111;
const YAW_IGNORE: u16 = 1 << 10;

fn target_common(what: &str, mask: PositionTargetTypemask, vel_acc: [f32; 6], yaw: f32, yaw_rate: f32) -> Result<f64, Refused> {
    let m = mask.bits();
    if m & POS_IGNORE != 0 {
        return Err(format!("{what}: type_mask 0x{m:04x} ignores the position: akro flies position targets only (no velocity or acceleration control)"));
    }
    // Velocity and acceleration are not flown (feed-forward ignored) but must be numbers if given.
    for (i, name) in ["vx", "vy", "vz", "afx", "afy", "afz"].iter().enumerate() {
        if m & (1 << (3 + i)) == 0 && !vel_acc[i].is_finite() {
            return Err(format!("{what}: {name} {} is not finite", vel_acc[i]));
        }
    }
    if m & (1 << 11) == 0 && !yaw_rate.is_finite() {
        return Err(format!("{what}: yaw_rate {yaw_rate} is not finite"));
    }
    if m & YAW_IGNORE != 0 {
        return Ok(f64::NAN);
    }
    if !yaw.is_finite() {
        return Err(format!("{what}: yaw {yaw} is not finite"));
    }
    Ok((yaw as f64).rem_euclid(std::f64::consts::TAU))
}

/// SET_POSITION_TARGET_LOCAL_NED: LOCAL_NED (1) absolute about home; LOCAL_OFFSET_NED (7) an
/// offset from the vehicle in NED; BODY_NED (8) and BODY_OFFSET_NED (9) an offset from the
/// vehicle rotated by its heading (ArduPilot Copter reads 8 and 9 alike for positions).
pub fn check_local_target(p: &SET_POSITION_TARGET_LOCAL_NED_DATA, ctx: &DoorContext) -> Result<PositionTarget, Refused> {
    let what = "SET_POSITION_TARGET_LOCAL_NED";
    let yaw = target_common(what, p.type_mask, [p.vx, p.vy, p.vz, p.afx, p.afy, p.afz], p.yaw, p.yaw_rate)?;
    let xyz = [p.x as f64, p.y as f64, p.z as f64];
    if !xyz.iter().all(|v| v.is_finite()) {
        return Err(format!("{what}: position {xyz:?} is not finite"));
    }
    let here = ctx.pos_ned_m;
    let ned = match p.coordinate_frame as u8 {
        1 => xyz,
        7 => [here[0] + xyz[0], here[1] + xyz[1], here[2] + xyz[2]],
        8 | 9 => {
            let (s, c) = ctx.yaw_rad.sin_cos();
            [here[0] + c * xyz[0] - s * xyz[1], here[1] + s * xyz[0] + c * xyz[1], here[2] + xyz[2]]
        }
        f => return Err(format!("{what}: frame {f} is not supported (LOCAL_NED 1, LOCAL_OFFSET_NED 7, BODY_NED 8, BODY_OFFSET_NED 9)")),
    };
    // A body-frame yaw is relative to the current heading.
    let yaw = if matches!(p.coordinate_frame as u8, 8 | 9) && yaw.is_finite() { (ctx.yaw_rad + yaw).rem_euclid(std::f64::consts::TAU) } else { yaw };
    Ok(PositionTarget { pos_ned_m: check_ned(what, ned, ctx)?, yaw_rad: yaw })
}

/// SET_POSITION_TARGET_GLOBAL_INT: GLOBAL(_INT) above MSL, GLOBAL_RELATIVE_ALT(_INT) above home.
pub fn check_global_target(p: &SET_POSITION_TARGET_GLOBAL_INT_DATA, ctx: &DoorContext, to_ned: &dyn Fn(f64, f64, f64) -> Option<[f64; 3]>) -> Result<PositionTarget, Refused> {
    let what = "SET_POSITION_TARGET_GLOBAL_INT";
    let yaw = target_common(what, p.type_mask, [p.vx, p.vy, p.vz, p.afx, p.afy, p.afz], p.yaw, p.yaw_rate)?;
    let ned = global_to_ned(what, p.coordinate_frame as u8, p.lat_int as f64 / 1e7, p.lon_int as f64 / 1e7, p.alt as f64, ctx, to_ned)?;
    Ok(PositionTarget { pos_ned_m: ned, yaw_rad: yaw })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{MavFrame, PositionTargetTypemask as M};

    fn ctx() -> DoorContext {
        DoorContext { home_alt_msl_m: 488.0, pos_ned_m: [10.0, 0.0, -50.0], yaw_rad: std::f64::consts::FRAC_PI_2, max_alt_m: 120.0, max_dist_m: 2000.0 }
    }

    const HOME_LAT_DEG: f64 = 47.397742;
    const HOME_LON_DEG: f64 = 8.545594;

    /// Flat-earth NED about the test home (enough for the door's checks).
    fn to_ned(lat: f64, lon: f64, alt: f64) -> Option<[f64; 3]> {
        let n = (lat - HOME_LAT_DEG).to_radians() * 6_371_000.0;
        let e = (lon - HOME_LON_DEG).to_radians() * 6_371_000.0 * HOME_LAT_DEG.to_radians().cos();
        Some([n, e, ctx().home_alt_msl_m - alt])
    }

    fn cmd_int(command: u16, frame: u8, x: i32, y: i32, p: [f32; 7]) -> CommandWire {
        CommandWire { command, params: p, is_int: true, xy_int: [x, y], frame, target_system: 1, target_component: 1, confirmation: 0 }
    }

    fn cmd_long(command: u16, p: [f32; 7]) -> CommandWire {
        CommandWire { command, params: p, is_int: false, xy_int: [0, 0], frame: 0, target_system: 1, target_component: 1, confirmation: 0 }
    }

    #[test]
    fn land_at_the_pole_in_a_terrain_frame_is_refused_naming_the_frame() {
        // The fuzzed COMMAND_INT of issue 17: NAV_LAND, frame 11, x = 90° latitude.
        let e = check_command(&cmd_int(21, 11, 900_000_000, 85_000_000, [0.0; 7]), &ctx(), &to_ned).unwrap_err();
        assert!(e.contains("NAV_LAND") && e.contains("frame 11") && e.contains("terrain"), "{e}");
        // In a global frame: the distance from home.
        let e = check_command(&cmd_int(21, 6, 900_000_000, 85_000_000, [0.0; 7]), &ctx(), &to_ned).unwrap_err();
        assert!(e.contains("LIM_DIST_MAX"), "{e}");
        // What QGC, MAVProxy and MAVSDK send: no position (0/0, NaN, INT32_MAX) in any frame.
        check_command(&cmd_int(21, 6, 0, 0, [0.0; 7]), &ctx(), &to_ned).unwrap();
        check_command(&cmd_int(21, 6, i32::MAX, i32::MAX, [f32::NAN; 7]), &ctx(), &to_ned).unwrap();
        check_command(&cmd_long(21, [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN]), &ctx(), &to_ned).unwrap();
        // A landing point near home: accepted (and landed where the helicopter is).
        check_command(&cmd_int(21, 6, 473_978_000, 85_456_000, [0.0; 7]), &ctx(), &to_ned).unwrap();
    }

    #[test]
    fn reposition_fields_are_checked() {
        let good = cmd_int(192, 6, 473_978_000, 85_456_000, [-1.0, 1.0, 0.0, f32::NAN, 0.0, 0.0, 30.0]);
        let t = check_command(&good, &ctx(), &to_ned).unwrap().unwrap();
        assert!((t[2] + 30.0).abs() < 1e-6, "{t:?}");
        // NaN altitude: the current one (50 m); COMMAND_LONG altitudes are above MSL.
        let t = check_command(&cmd_long(192, [-1.0, 1.0, 0.0, 0.0, 47.3978, 8.5456, f32::NAN]), &ctx(), &to_ned).unwrap().unwrap();
        assert!((t[2] + 50.0).abs() < 1e-6, "{t:?}");
        let t = check_command(&cmd_long(192, [-1.0, 1.0, 0.0, 0.0, 47.3978, 8.5456, 518.0]), &ctx(), &to_ned).unwrap().unwrap();
        assert!((t[2] + 30.0).abs() < 1e-3, "{t:?}");
        let e = check_command(&cmd_int(192, 6, 473_978_000, 85_456_000, [-1.0, 1.0, 0.0, f32::INFINITY, 0.0, 0.0, 30.0]), &ctx(), &to_ned).unwrap_err();
        assert!(e.contains("param4") && e.contains("inf"), "{e}");
        let e = check_command(&cmd_int(192, 6, -1_230_000_000, 85_456_000, [-1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 30.0]), &ctx(), &to_ned).unwrap_err();
        assert!(e.contains("latitude -123"), "{e}");
        let e = check_command(&cmd_long(192, [-1.0, 1.0, 0.0, 0.0, f32::NAN, 8.5, 30.0]), &ctx(), &to_ned).unwrap_err();
        assert!(e.contains("latitude NaN"), "{e}");
        // No position: here, at the new altitude.
        let t = check_command(&cmd_int(192, 6, i32::MAX, i32::MAX, [-1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 30.0]), &ctx(), &to_ned).unwrap();
        assert_eq!(t, Some([10.0, 0.0, -30.0]));
    }

    #[test]
    fn orbit_radius_and_centre_are_checked() {
        // The centre altitude is above MSL (518 m: 30 m above home).
        check_command(&cmd_int(34, 6, 473_978_000, 85_456_000, [20.0, 3.0, 0.0, f32::NAN, 0.0, 0.0, 518.0]), &ctx(), &to_ned).unwrap();
        let e = check_command(&cmd_int(34, 6, 473_978_000, 85_456_000, [1e9, 3.0, 0.0, 0.0, 0.0, 0.0, 30.0]), &ctx(), &to_ned).unwrap_err();
        assert!(e.contains("radius"), "{e}");
        let e = check_command(&cmd_int(34, 6, 473_978_000, 85_456_000, [20.0, 3.0, 0.0, 0.0, 0.0, 0.0, 5488.0]), &ctx(), &to_ned).unwrap_err();
        assert!(e.contains("altitude 5000.0 m above home") && e.contains("LIM_ALT_MAX"), "{e}");
    }

    fn local(frame: MavFrame, mask: M, xyz: [f32; 3], yaw: f32) -> SET_POSITION_TARGET_LOCAL_NED_DATA {
        SET_POSITION_TARGET_LOCAL_NED_DATA { x: xyz[0], y: xyz[1], z: xyz[2], yaw, type_mask: mask, coordinate_frame: frame, target_system: 1, target_component: 1, ..Default::default() }
    }

    #[test]
    fn local_targets_by_frame() {
        // MAVSDK offboard set_position_ned: position and yaw used.
        let mask = M::from_bits_truncate(0b0000_1001_1111_1000);
        let t = check_local_target(&local(MavFrame::MAV_FRAME_LOCAL_NED, mask, [5.0, 6.0, -20.0], 1.0), &ctx()).unwrap();
        assert_eq!(t, PositionTarget { pos_ned_m: [5.0, 6.0, -20.0], yaw_rad: 1.0 });
        // Offsets from the vehicle at (10, 0, −50), heading east.
        let t = check_local_target(&local(MavFrame::MAV_FRAME_LOCAL_OFFSET_NED, mask, [5.0, 0.0, 0.0], 0.0), &ctx()).unwrap();
        assert_eq!(t.pos_ned_m, [15.0, 0.0, -50.0]);
        let t = check_local_target(&local(MavFrame::MAV_FRAME_BODY_OFFSET_NED, mask, [5.0, 0.0, 0.0], 0.0), &ctx()).unwrap();
        assert!((t.pos_ned_m[0] - 10.0).abs() < 1e-9 && (t.pos_ned_m[1] - 5.0).abs() < 1e-9, "{:?}", t.pos_ned_m);
        assert!((t.yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        // Refusals, each naming its field.
        let e = check_local_target(&local(MavFrame::MAV_FRAME_LOCAL_ENU, mask, [5.0, 6.0, -20.0], 0.0), &ctx()).unwrap_err();
        assert!(e.contains("frame 4"), "{e}");
        let e = check_local_target(&local(MavFrame::MAV_FRAME_LOCAL_NED, mask, [5.0, -1e9, -20.0], 0.0), &ctx()).unwrap_err();
        assert!(e.contains("LIM_DIST_MAX"), "{e}");
        let e = check_local_target(&local(MavFrame::MAV_FRAME_LOCAL_NED, mask, [5.0, 6.0, 1.0], 0.0), &ctx()).unwrap_err();
        assert!(e.contains("altitude -1.0 m"), "{e}");
        let e = check_local_target(&local(MavFrame::MAV_FRAME_LOCAL_NED, M::from_bits_truncate(0b111), [0.0; 3], 0.0), &ctx()).unwrap_err();
        assert!(e.contains("ignores the position"), "{e}");
        let mut p = local(MavFrame::MAV_FRAME_LOCAL_NED, M::empty(), [5.0, 6.0, -20.0], 0.0);
        p.afx = f32::INFINITY;
        let e = check_local_target(&p, &ctx()).unwrap_err();
        assert!(e.contains("afx inf"), "{e}");
        // Ignored fields may hold anything; an ignored yaw is NaN (the current yaw mode).
        p.type_mask = M::from_bits_truncate(0b0000_1101_1111_1000);
        assert!(check_local_target(&p, &ctx()).unwrap().yaw_rad.is_nan());
    }

    #[test]
    fn global_targets_by_frame() {
        let mask = M::from_bits_truncate(0b0000_1101_1111_1000);
        let mut p = SET_POSITION_TARGET_GLOBAL_INT_DATA { lat_int: 473_978_000, lon_int: 85_456_000, alt: 30.0, type_mask: mask, coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, target_system: 1, target_component: 1, ..Default::default() };
        let t = check_global_target(&p, &ctx(), &to_ned).unwrap();
        assert!((t.pos_ned_m[2] + 30.0).abs() < 1e-6);
        p.lat_int = -1_230_000_000;
        assert!(check_global_target(&p, &ctx(), &to_ned).unwrap_err().contains("latitude -123"));
        p.lat_int = 473_978_000;
        p.coordinate_frame = MavFrame::MAV_FRAME_BODY_FRD;
        assert!(check_global_target(&p, &ctx(), &to_ned).unwrap_err().contains("not a global frame"));
        p.coordinate_frame = MavFrame::MAV_FRAME_GLOBAL_INT;
        // 30 m above MSL is 458 m below home.
        assert!(check_global_target(&p, &ctx(), &to_ned).unwrap_err().contains("altitude -458.0 m"));
    }
}
