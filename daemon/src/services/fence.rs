//! Geofence and rally points on the wire (MAV_MISSION_TYPE_FENCE / _RALLY items): validation of
//! an uploaded list (refusal names the item and the reason), conversion to the core's local NED
//! zones, the FENCE_* parameters → `FenceConfig`, and FENCE_STATUS.
//!
//! Items (MAVLink common, as ArduPilot Copter reads them):
//! - 5000 NAV_FENCE_RETURN_POINT: accepted and kept (Plane's breach target; Copter ignores it);
//! - 5001 / 5002 POLYGON_VERTEX_INCLUSION / _EXCLUSION: param1 = vertex count of the polygon,
//!   the vertices of one polygon are consecutive items with the same command and count;
//! - 5003 / 5004 CIRCLE_INCLUSION / _EXCLUSION: param1 = radius [m];
//! - 5100 NAV_RALLY_POINT (rally list only): an RTL destination.

use super::mission::{result, MissionRefusal};
use super::param_table::ParamValues;
use crate::decode::{frame_is_global, ItemWire};
use akro_core::geofence::{breach, self_intersection, FenceStatus};
use akro_core::{FenceAction, FenceCircle, FenceConfig, FenceGeometry, FencePolygon};
use mavlink::dialects::common::*;

pub const CMD_FENCE_RETURN_POINT: u16 = 5000;
pub const CMD_FENCE_POLYGON_INCLUSION: u16 = 5001;
pub const CMD_FENCE_POLYGON_EXCLUSION: u16 = 5002;
pub const CMD_FENCE_CIRCLE_INCLUSION: u16 = 5003;
pub const CMD_FENCE_CIRCLE_EXCLUSION: u16 = 5004;
pub const CMD_RALLY_POINT: u16 = 5100;

/// Largest polygon (ArduPilot's AC_PolyFence_loader limit is memory; this keeps the per-step
/// check cheap).
pub const MAX_VERTICES: usize = 100;

/// Largest rally point altitude (relative or MSL) that is taken as meant [m].
pub const MAX_RALLY_ALT_M: f32 = 10_000.0;

fn refuse(code: u8, text: String) -> MissionRefusal {
    MissionRefusal { code, text }
}

fn lat_lon(it: &ItemWire) -> (f64, f64) {
    (it.x as f64 / 1e7, it.y as f64 / 1e7)
}

/// Global frame and a plausible latitude/longitude (not the 0/0 of an unset item).
fn check_position(kind: &str, i: usize, it: &ItemWire) -> Result<(), MissionRefusal> {
    if !frame_is_global(it.frame) {
        return Err(refuse(result::UNSUPPORTED_FRAME, format!("{kind} item {i}: frame {} is not a global frame", it.frame)));
    }
    let (lat, lon) = lat_lon(it);
    // Out of range: the result names the field (x / y), as ArduPilot's mission item conversion.
    if !(-90.0..=90.0).contains(&lat) {
        return Err(refuse(result::INVALID_PARAM5_X, format!("{kind} item {i}: latitude {lat:.7} is not within ±90°")));
    }
    if !(-180.0..=180.0).contains(&lon) {
        return Err(refuse(result::INVALID_PARAM6_Y, format!("{kind} item {i}: longitude {lon:.7} is not within ±180°")));
    }
    if it.x == 0 && it.y == 0 {
        return Err(refuse(result::INVALID, format!("{kind} item {i}: position {lat:.7}, {lon:.7} is not valid")));
    }
    Ok(())
}

/// A local equirectangular projection about `origin` (for the self-intersection check) [m].
fn project(origin: (f64, f64), p: (f64, f64)) -> [f64; 2] {
    const R: f64 = 6_371_000.0;
    [(p.0 - origin.0).to_radians() * R, (p.1 - origin.1).to_radians() * R * origin.0.to_radians().cos()]
}

/// Validate a whole fence list; Ok means every item will convert.
pub fn validate_fence(items: &[ItemWire]) -> Result<(), MissionRefusal> {
    let mut i = 0;
    let mut return_points = 0;
    while i < items.len() {
        let it = &items[i];
        check_position("fence", i, it)?;
        match it.command {
            CMD_FENCE_RETURN_POINT => {
                return_points += 1;
                if return_points > 1 {
                    return Err(refuse(result::INVALID, format!("fence item {i}: a second return point")));
                }
                i += 1;
            }
            CMD_FENCE_POLYGON_INCLUSION | CMD_FENCE_POLYGON_EXCLUSION => {
                let n = it.params[0];
                if !(n.is_finite() && n.fract() == 0.0 && n >= 3.0 && n as usize <= MAX_VERTICES) {
                    return Err(refuse(result::INVALID_PARAM1, format!("fence item {i}: vertex count (param1) {n} is not 3..{MAX_VERTICES}")));
                }
                let n = n as usize;
                if i + n > items.len() {
                    return Err(refuse(result::INVALID_PARAM1, format!("fence item {i}: polygon of {n} vertices but only {} items left", items.len() - i)));
                }
                for (k, v) in items[i..i + n].iter().enumerate() {
                    if v.command != it.command || v.params[0] != it.params[0] {
                        return Err(refuse(result::INVALID, format!("fence item {}: vertex {k} of the polygon at item {i} has command {} count {} (expected {} count {n})", i + k, v.command, v.params[0], it.command)));
                    }
                    check_position("fence", i + k, v)?;
                }
                let o = lat_lon(it);
                let ring: Vec<[f64; 2]> = items[i..i + n].iter().map(|v| project(o, lat_lon(v))).collect();
                if let Some((a, b)) = self_intersection(&ring) {
                    return Err(refuse(result::INVALID, format!("fence item {i}: polygon edges {a} and {b} cross (self-intersecting)")));
                }
                i += n;
            }
            CMD_FENCE_CIRCLE_INCLUSION | CMD_FENCE_CIRCLE_EXCLUSION => {
                let r = it.params[0];
                if !(r.is_finite() && r > 0.0) {
                    return Err(refuse(result::INVALID_PARAM1, format!("fence item {i}: circle radius (param1) {r} m is not positive")));
                }
                i += 1;
            }
            c => return Err(refuse(result::UNSUPPORTED, format!("fence item {i}: command {c} is not a fence item"))),
        }
    }
    Ok(())
}

/// Validate a rally list.
pub fn validate_rally(items: &[ItemWire]) -> Result<(), MissionRefusal> {
    for (i, it) in items.iter().enumerate() {
        if it.command != CMD_RALLY_POINT {
            return Err(refuse(result::UNSUPPORTED, format!("rally item {i}: command {} is not NAV_RALLY_POINT (5100)", it.command)));
        }
        check_position("rally", i, it)?;
        // (pymavlink's loader of the legacy "RALLY" file sends the altitude ×1000: refused.)
        if !(it.z.is_finite() && it.z.abs() <= MAX_RALLY_ALT_M) {
            return Err(refuse(result::INVALID_PARAM7, format!("rally item {i}: altitude {} m is not within ±{MAX_RALLY_ALT_M} m", it.z)));
        }
    }
    Ok(())
}

/// Altitude MSL of an item (relative frames are above home).
fn alt_msl(it: &ItemWire, home_alt_msl_m: f64) -> f64 {
    match it.frame {
        0 | 5 => it.z as f64,
        _ => home_alt_msl_m + it.z as f64,
    }
}

/// A validated fence list → zones in local NED (`to_ned` = the vehicle's geodetic → NED).
pub fn fence_geometry(items: &[ItemWire], home_alt_msl_m: f64, to_ned: impl Fn(f64, f64, f64) -> Option<[f64; 3]>) -> Result<FenceGeometry, String> {
    let ne = |i: usize, it: &ItemWire| {
        let (lat, lon) = lat_lon(it);
        to_ned(lat, lon, home_alt_msl_m).map(|p| [p[0], p[1]]).ok_or_else(|| format!("fence item {i}: position too far from home"))
    };
    let mut g = FenceGeometry::default();
    let mut i = 0;
    while i < items.len() {
        let it = &items[i];
        match it.command {
            CMD_FENCE_POLYGON_INCLUSION | CMD_FENCE_POLYGON_EXCLUSION => {
                let n = (it.params[0] as usize).max(1).min(items.len() - i);
                let vertices_ne_m = (i..i + n).map(|k| ne(k, &items[k])).collect::<Result<_, _>>()?;
                g.polygons.push(FencePolygon { inclusion: it.command == CMD_FENCE_POLYGON_INCLUSION, vertices_ne_m });
                i += n;
            }
            CMD_FENCE_CIRCLE_INCLUSION | CMD_FENCE_CIRCLE_EXCLUSION => {
                g.circles.push(FenceCircle { inclusion: it.command == CMD_FENCE_CIRCLE_INCLUSION, center_ne_m: ne(i, it)?, radius_m: it.params[0] as f64 });
                i += 1;
            }
            _ => i += 1,
        }
    }
    Ok(g)
}

/// A validated rally list → local NED points.
pub fn rally_points(items: &[ItemWire], home_alt_msl_m: f64, to_ned: impl Fn(f64, f64, f64) -> Option<[f64; 3]>) -> Result<Vec<[f64; 3]>, String> {
    items
        .iter()
        .enumerate()
        .map(|(i, it)| {
            let (lat, lon) = lat_lon(it);
            to_ned(lat, lon, alt_msl(it, home_alt_msl_m)).ok_or_else(|| format!("rally item {i}: position too far from home"))
        })
        .collect()
}

/// The FENCE_* parameters as the core's fence settings.
pub fn config(v: &ParamValues) -> FenceConfig {
    FenceConfig {
        enabled: v.fence_enable != 0.0,
        action: FenceAction::from_param(v.fence_action).unwrap_or(FenceAction::RtlOrLand),
        types: v.fence_type as u8,
        alt_max_m: v.fence_alt_max_m as f64,
        radius_m: v.fence_radius_m as f64,
        margin_m: v.fence_margin_m as f64,
        alt_min_m: v.fence_alt_min_m as f64,
    }
}

/// FENCE_STATUS (#162) from the core's fence state.
pub fn fence_status(s: &FenceStatus) -> MavMessage {
    let breach_type = match s.last_breach {
        0 => FenceBreach::FENCE_BREACH_NONE,
        b if b == breach::ALT_MAX => FenceBreach::FENCE_BREACH_MAXALT,
        _ => FenceBreach::FENCE_BREACH_BOUNDARY,
    };
    MavMessage::FENCE_STATUS(FENCE_STATUS_DATA {
        breach_time: (s.breach_time_us / 1000) as u32,
        breach_count: s.breach_count,
        breach_status: (s.breaches != 0) as u8,
        breach_type,
        breach_mitigation: FenceMitigate::FENCE_MITIGATE_NONE,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(command: u16, p1: f32, lat: f64, lon: f64) -> ItemWire {
        ItemWire {
            seq: 0,
            frame: 6,
            command,
            current: 0,
            autocontinue: 1,
            params: [p1, 0.0, 0.0, 0.0],
            x: (lat * 1e7) as i32,
            y: (lon * 1e7) as i32,
            z: 0.0,
            mission_type: 1,
            target_system: 1,
            target_component: 1,
        }
    }
    fn square(cmd: u16) -> Vec<ItemWire> {
        [(47.397, 8.545), (47.398, 8.545), (47.398, 8.546), (47.397, 8.546)].iter().map(|&(a, b)| item(cmd, 4.0, a, b)).collect()
    }

    #[test]
    fn good_fence_converts_to_zones() {
        let mut f = square(CMD_FENCE_POLYGON_INCLUSION);
        f.push(item(CMD_FENCE_CIRCLE_EXCLUSION, 15.0, 47.3975, 8.5455));
        f.push(item(CMD_FENCE_RETURN_POINT, 0.0, 47.3975, 8.5455));
        validate_fence(&f).unwrap();
        let flat = |lat: f64, lon: f64, _alt: f64| Some([(lat - 47.397) * 111_000.0, (lon - 8.545) * 75_000.0, 0.0]);
        let g = fence_geometry(&f, 488.0, flat).unwrap();
        assert_eq!((g.polygons.len(), g.circles.len()), (1, 1));
        assert!(g.polygons[0].inclusion && !g.circles[0].inclusion);
        assert!((g.polygons[0].vertices_ne_m[1][0] - 111.0).abs() < 0.5);
        assert_eq!(g.circles[0].radius_m, 15.0);
    }

    #[test]
    fn bad_fences_are_refused_naming_the_item() {
        let mut short = square(CMD_FENCE_POLYGON_INCLUSION);
        short.pop();
        let e = validate_fence(&short).unwrap_err();
        assert_eq!(e.code, result::INVALID_PARAM1);
        assert!(e.text.contains("fence item 0") && e.text.contains("only 3 items left"), "{}", e.text);
        let mut mixed = square(CMD_FENCE_POLYGON_INCLUSION);
        mixed[2].command = CMD_FENCE_POLYGON_EXCLUSION;
        assert!(validate_fence(&mixed).unwrap_err().text.starts_with("fence item 2"));
        let mut bow = square(CMD_FENCE_POLYGON_EXCLUSION);
        bow.swap(1, 2);
        assert!(validate_fence(&bow).unwrap_err().text.contains("self-intersecting"));
        let two = vec![item(CMD_FENCE_POLYGON_INCLUSION, 2.0, 47.0, 8.0), item(CMD_FENCE_POLYGON_INCLUSION, 2.0, 47.1, 8.0)];
        assert_eq!(validate_fence(&two).unwrap_err().code, result::INVALID_PARAM1);
        let e = validate_fence(&[item(CMD_FENCE_CIRCLE_INCLUSION, -5.0, 47.0, 8.0)]).unwrap_err();
        assert!(e.text.contains("radius"), "{}", e.text);
        let mut local = item(CMD_FENCE_CIRCLE_INCLUSION, 5.0, 47.0, 8.0);
        local.frame = 1;
        assert_eq!(validate_fence(&[local]).unwrap_err().code, result::UNSUPPORTED_FRAME);
        assert_eq!(validate_fence(&[item(16, 0.0, 47.0, 8.0)]).unwrap_err().code, result::UNSUPPORTED);
        assert_eq!(validate_fence(&[item(CMD_FENCE_CIRCLE_INCLUSION, 5.0, 0.0, 0.0)]).unwrap_err().code, result::INVALID);
    }

    #[test]
    fn rally_points_validate_and_convert() {
        let mut r = item(CMD_RALLY_POINT, 0.0, 47.398, 8.546);
        r.z = 30.0;
        validate_rally(&[r]).unwrap();
        let p = rally_points(&[r], 488.0, |_, _, alt| Some([1.0, 2.0, 488.0 - alt])).unwrap();
        assert_eq!(p, vec![[1.0, 2.0, -30.0]]);
        let e = validate_rally(&[r, item(CMD_FENCE_RETURN_POINT, 0.0, 47.0, 8.0)]).unwrap_err();
        assert!(e.text.starts_with("rally item 1"), "{}", e.text);
        let high = ItemWire { z: 15_000.0, ..r };
        assert_eq!(validate_rally(&[high]).unwrap_err().code, result::INVALID_PARAM7);
        // Latitude / longitude out of range: the result names x / y, the text the item.
        let e = validate_rally(&[r, ItemWire { x: 910_000_000, ..r }]).unwrap_err();
        assert_eq!(e.code, result::INVALID_PARAM5_X);
        assert!(e.text.starts_with("rally item 1: latitude"), "{}", e.text);
        assert_eq!(validate_rally(&[ItemWire { y: 1_810_000_000, ..r }]).unwrap_err().code, result::INVALID_PARAM6_Y);
        assert_eq!(validate_fence(&[item(CMD_FENCE_CIRCLE_INCLUSION, 5.0, -91.0, 8.0)]).unwrap_err().code, result::INVALID_PARAM5_X);
    }

    #[test]
    fn fence_status_reports_breach() {
        let s = FenceStatus { enabled: true, present: 5, breaches: breach::POLYGON, breach_count: 2, last_breach: breach::POLYGON, breach_time_us: 12_345_000 };
        let MavMessage::FENCE_STATUS(d) = fence_status(&s) else { panic!() };
        assert_eq!((d.breach_status, d.breach_count, d.breach_time, d.breach_type), (1, 2, 12_345, FenceBreach::FENCE_BREACH_BOUNDARY));
    }
}
