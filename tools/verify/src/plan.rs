//! QGroundControl `.plan` files (JSON, `"fileType": "Plan"`): the mission's SimpleItems
//! (`command`, `frame`, `params[7]`, `autoContinue`), `mission.plannedHomePosition` and the
//! `geoFence` polygons and circles. ComplexItems (survey, corridor and structure scans) are
//! refused with the item's index and type: QGC expands them into waypoints only when it uploads,
//! and that expansion is QGC's, not ours to guess.

use akro_core::nav::geo::GeoHome;
use akro_core::{FenceCircle, FenceGeometry, FencePolygon, MissionItem};
use serde_json::Value;

/// A parsed plan: home (latitude, longitude [deg], altitude MSL [m]), the items (item 0 is the
/// home position, as QGC uploads a plan over MAVLink: the mission path does not fly it) and the
/// fence in local NED about home.
#[derive(Debug, Clone)]
pub struct Plan {
    pub home: [f64; 3],
    pub items: Vec<MissionItem>,
    pub fence: FenceGeometry,
}

fn num(v: &Value, what: &str) -> Result<f64, String> {
    match v {
        // QGC writes NaN parameters as null.
        Value::Null => Ok(f64::NAN),
        Value::Number(n) => n.as_f64().ok_or_else(|| format!("{what}: {n} is not a number")),
        other => Err(format!("{what}: {other} is not a number")),
    }
}

fn lat_lon(v: &Value, what: &str) -> Result<[f64; 2], String> {
    let a = v.as_array().filter(|a| a.len() >= 2).ok_or_else(|| format!("{what}: want [latitude, longitude]"))?;
    let (lat, lon) = (num(&a[0], what)?, num(&a[1], what)?);
    if !(lat.is_finite() && lon.is_finite()) {
        return Err(format!("{what}: latitude/longitude must be finite"));
    }
    Ok([lat, lon])
}

/// Parse a `.plan` text.
pub fn parse(text: &str) -> Result<Plan, String> {
    let root: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    if root.get("fileType").and_then(Value::as_str) != Some("Plan") {
        return Err("not a QGC plan: \"fileType\" is not \"Plan\"".into());
    }
    let mission = root.get("mission").ok_or("no \"mission\" section")?;
    let h = mission
        .get("plannedHomePosition")
        .and_then(Value::as_array)
        .filter(|a| a.len() == 3)
        .ok_or("mission.plannedHomePosition: want [latitude, longitude, altitude]")?;
    let home = [num(&h[0], "plannedHomePosition")?, num(&h[1], "plannedHomePosition")?, num(&h[2], "plannedHomePosition")?];
    let geo = GeoHome::new(home[0], home[1], home[2]).map_err(|e| format!("mission.plannedHomePosition {home:?}: {e}"))?;
    let list = mission.get("items").and_then(Value::as_array).ok_or("mission.items: want a list")?;
    // Item 0: the home position, as QGC sends it first when it uploads the plan.
    let mut items = vec![akro_lockstep::wpl::item(0, akro_core::traj::frame::GLOBAL, akro_core::traj::cmd::NAV_WAYPOINT, [0.0; 4], home, true, &geo)?];
    for (i, it) in list.iter().enumerate() {
        let what = format!("mission item {i}");
        match it.get("type").and_then(Value::as_str) {
            Some("SimpleItem") => {}
            Some("ComplexItem") => {
                let kind = it.get("complexItemType").and_then(Value::as_str).unwrap_or("unknown");
                return Err(format!(
                    "{what}: ComplexItem \"{kind}\" is not supported (QGC expands surveys and scans into waypoints when it uploads: \
                     upload the plan and download the mission, or export it as a .waypoints file)"
                ));
            }
            other => return Err(format!("{what}: unknown item type {other:?}")),
        }
        let command = it.get("command").and_then(Value::as_u64).filter(|c| *c <= u16::MAX as u64).ok_or(format!("{what}: \"command\" is not a MAV_CMD number"))?;
        let frame = it.get("frame").and_then(Value::as_u64).filter(|f| *f <= u8::MAX as u64).ok_or(format!("{what}: \"frame\" is not a MAV_FRAME number"))?;
        let p = it.get("params").and_then(Value::as_array).filter(|p| p.len() == 7).ok_or(format!("{what}: \"params\" must hold 7 values"))?;
        let p: Vec<f64> = p.iter().enumerate().map(|(k, v)| num(v, &format!("{what} param {}", k + 1))).collect::<Result<_, _>>()?;
        let auto = it.get("autoContinue").and_then(Value::as_bool).unwrap_or(true);
        let params = [p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32];
        let seq = items.len() as u16;
        items.push(akro_lockstep::wpl::item(seq, frame as u8, command as u16, params, [p[4], p[5], p[6]], auto, &geo).map_err(|e| format!("{what}: {e}"))?);
    }
    let mut fence = FenceGeometry::default();
    if let Some(f) = root.get("geoFence") {
        let to_ne = |ll: [f64; 2], what: &str| -> Result<[f64; 2], String> {
            let p = geo.try_to_ned(ll[0], ll[1], home[2]).map_err(|e| format!("{what}: {e}"))?;
            Ok([p[0], p[1]])
        };
        for (i, poly) in f.get("polygons").and_then(Value::as_array).map_or(&[][..], |v| v).iter().enumerate() {
            let what = format!("geoFence polygon {i}");
            let pts = poly.get("polygon").and_then(Value::as_array).ok_or(format!("{what}: no \"polygon\" list"))?;
            let vertices_ne_m = pts.iter().map(|v| to_ne(lat_lon(v, &what)?, &what)).collect::<Result<Vec<_>, _>>()?;
            let inclusion = poly.get("inclusion").and_then(Value::as_bool).unwrap_or(true);
            fence.polygons.push(FencePolygon { inclusion, vertices_ne_m });
        }
        for (i, c) in f.get("circles").and_then(Value::as_array).map_or(&[][..], |v| v).iter().enumerate() {
            let what = format!("geoFence circle {i}");
            let circle = c.get("circle").ok_or(format!("{what}: no \"circle\""))?;
            let center = to_ne(lat_lon(circle.get("center").unwrap_or(&Value::Null), &what)?, &what)?;
            let radius_m = num(circle.get("radius").unwrap_or(&Value::Null), &what)?;
            let inclusion = c.get("inclusion").and_then(Value::as_bool).unwrap_or(true);
            fence.circles.push(FenceCircle { inclusion, center_ne_m: center, radius_m });
        }
        fence.validate().map_err(|e| format!("geoFence: {e}"))?;
    }
    Ok(Plan { home, items, fence })
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_core::traj::cmd;

    const PLAN: &str = include_str!("../tests/data/short.plan");

    #[test]
    fn parses_items_home_and_fence() {
        let p = parse(PLAN).unwrap();
        assert_eq!(p.home, [47.397742, 8.545594, 488.0]);
        // Home first, then the plan's four items.
        let cmds: Vec<u16> = p.items.iter().map(|i| i.command).collect();
        assert_eq!(cmds, [cmd::NAV_WAYPOINT, cmd::NAV_TAKEOFF, cmd::DO_CHANGE_SPEED, cmd::NAV_WAYPOINT, cmd::NAV_WAYPOINT]);
        assert!(akro_core::traj::is_home_line(&p.items[0], &akro_core::traj::Envelope::default()));
        assert_eq!(p.items.iter().map(|i| i.seq).collect::<Vec<_>>(), [0, 1, 2, 3, 4]);
        // Takeoff "here" at 10 m (relative frame at 0, 0); the waypoint 40 m north.
        assert!(p.items[1].pos_ned_m[0].is_nan() && p.items[1].pos_ned_m[2] == -10.0);
        let w = p.items[3].pos_ned_m;
        assert!((w[0] - 40.0).abs() < 0.5 && w[1].abs() < 0.5 && (w[2] + 10.0).abs() < 0.01, "{w:?}");
        assert_eq!(p.items[2].params[1], 5.0);
        // null parameters are NaN (yaw: along the track).
        assert!(p.items[3].params[3].is_nan());
        assert_eq!(p.fence.polygons.len(), 1);
        assert!(p.fence.polygons[0].inclusion && p.fence.polygons[0].vertices_ne_m.len() == 4);
        let v = p.fence.polygons[0].vertices_ne_m[0];
        assert!((v[0] + 50.0).abs() < 0.5 && (v[1] + 50.0).abs() < 0.5, "{v:?}");
        assert_eq!(p.fence.circles.len(), 1);
        assert!(!p.fence.circles[0].inclusion && p.fence.circles[0].radius_m == 5.0);
    }

    #[test]
    fn refuses_complex_items_and_broken_plans() {
        // The second item (index 1) made a survey.
        let survey = PLAN.replacen(
            "\"params\": [0, 5, -1, 0, 0, 0, 0], \"type\": \"SimpleItem\"",
            "\"params\": [0, 5, -1, 0, 0, 0, 0], \"type\": \"ComplexItem\", \"complexItemType\": \"survey\"",
            1,
        );
        assert_ne!(survey, PLAN);
        let e = parse(&survey).unwrap_err();
        assert!(e.contains("mission item 1") && e.contains("ComplexItem \"survey\""), "{e}");
        let cases = [
            ("{", "not JSON"),
            ("{\"fileType\": \"Mission\"}", "not a QGC plan"),
            ("{\"fileType\": \"Plan\"}", "no \"mission\""),
            ("{\"fileType\": \"Plan\", \"mission\": {\"items\": []}}", "plannedHomePosition"),
            ("{\"fileType\": \"Plan\", \"mission\": {\"plannedHomePosition\": [95, 8, 488], \"items\": []}}", "plannedHomePosition"),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
        let bad_params = PLAN.replacen("\"params\": [0, 5, -1, 0, 0, 0, 0]", "\"params\": [0, 5, -1]", 1);
        let e = parse(&bad_params).unwrap_err();
        assert!(e.contains("mission item 1") && e.contains("7 values"), "{e}");
        let bad_fence = PLAN.replacen("\"radius\": 5", "\"radius\": -5", 1);
        assert!(parse(&bad_fence).unwrap_err().contains("geoFence"));
    }
}
