//! Geofence (not in the thesis; ArduPilot Copter's AC_Fence semantics, see docs/akrod.md):
//! inclusion and exclusion polygons and circles, a maximum altitude and a circle of FENCE_RADIUS
//! about home, checked on the EKF position every step. The fence is shrunk by the margin: the
//! helicopter counts as in breach once it is closer than `margin_m` to a boundary (or past it),
//! so the action starts before the boundary is crossed.
//!
//! The vehicle must be inside every inclusion zone and outside every exclusion zone (ArduPilot
//! without FENCE_OPTIONS bit 1, "union of inclusion areas"). Pure geometry and a breach state
//! machine: the flight core decides what to do about a new breach.

/// FENCE_TYPE bits (ArduPilot numbering).
pub mod fence_type {
    /// Maximum altitude (FENCE_ALT_MAX).
    pub const ALT_MAX: u8 = 1;
    /// Circle of FENCE_RADIUS about home.
    pub const CIRCLE: u8 = 2;
    /// The uploaded polygons and circles.
    pub const POLYGON: u8 = 4;
    /// Minimum altitude (accepted; the floor is `FenceConfig::alt_min_m`'s own check).
    pub const ALT_MIN: u8 = 8;
}

/// Breach bits of [`FenceStatus::breaches`] (FENCE_TYPE numbering).
pub mod breach {
    pub const ALT_MAX: u8 = super::fence_type::ALT_MAX;
    pub const CIRCLE: u8 = super::fence_type::CIRCLE;
    pub const POLYGON: u8 = super::fence_type::POLYGON;
}

/// What a new breach does (FENCE_ACTION, ArduPilot numbering 0–2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FenceAction {
    /// 0: report only (STATUSTEXT, FENCE_STATUS).
    Report = 0,
    /// 1: RTL (to the nearest rally point or home); LAND if RTL is refused.
    RtlOrLand = 1,
    /// 2: land here.
    Land = 2,
}

impl FenceAction {
    /// FENCE_ACTION value → action; other ArduPilot actions (3 SmartRTL, 4 brake, 5 SmartRTL or
    /// land, 6 guided…) are not implemented: None.
    pub fn from_param(v: f32) -> Option<Self> {
        match v {
            x if x == 0.0 => Some(Self::Report),
            x if x == 1.0 => Some(Self::RtlOrLand),
            x if x == 2.0 => Some(Self::Land),
            _ => None,
        }
    }
}

/// The fence settings (FENCE_* parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenceConfig {
    /// FENCE_ENABLE (or MAV_CMD_DO_FENCE_ENABLE).
    pub enabled: bool,
    pub action: FenceAction,
    /// FENCE_TYPE bitmask ([`fence_type`]).
    pub types: u8,
    /// Maximum altitude above home [m].
    pub alt_max_m: f64,
    /// Radius of the circle about home [m].
    pub radius_m: f64,
    /// Distance from a boundary that already counts as a breach [m].
    pub margin_m: f64,
    /// FENCE_ALT_MIN: the altitude floor above home of AUTO/GUIDED flight [m] (0: off). Checked
    /// whether or not the fence is `enabled` (`FlightCore::supervise_alt_floor`).
    pub alt_min_m: f64,
}

impl Default for FenceConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl FenceConfig {
    /// The defaults: the one declaration, also of the daemon's FENCE_ENABLE, FENCE_ACTION,
    /// FENCE_TYPE, FENCE_ALT_MAX, FENCE_RADIUS and FENCE_MARGIN defaults (param_table.rs reads them).
    pub const DEFAULT: FenceConfig = FenceConfig {
        enabled: false,
        action: FenceAction::RtlOrLand,
        types: fence_type::ALT_MAX | fence_type::CIRCLE | fence_type::POLYGON,
        alt_max_m: 100.0,
        radius_m: 300.0,
        margin_m: 2.0,
        alt_min_m: 0.0,
    };

    /// Every field finite and in range, else the field and why.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.alt_max_m.is_finite() && self.alt_max_m > 0.0) {
            return Err(format!("alt_max_m {} is not a positive altitude", self.alt_max_m));
        }
        if !(self.radius_m.is_finite() && self.radius_m > 0.0) {
            return Err(format!("radius_m {} is not a positive radius", self.radius_m));
        }
        if !(self.margin_m.is_finite() && self.margin_m >= 0.0) {
            return Err(format!("margin_m {} is negative or not finite", self.margin_m));
        }
        if !(self.alt_min_m.is_finite() && self.alt_min_m >= 0.0) {
            return Err(format!("alt_min_m {} is negative or not finite", self.alt_min_m));
        }
        Ok(())
    }
}

/// A polygon zone in local NED (north, east) [m]; vertices in order, closed implicitly.
#[derive(Debug, Clone, PartialEq)]
pub struct FencePolygon {
    pub inclusion: bool,
    pub vertices_ne_m: Vec<[f64; 2]>,
}

/// A circular zone in local NED [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FenceCircle {
    pub inclusion: bool,
    pub center_ne_m: [f64; 2],
    pub radius_m: f64,
}

/// The uploaded fence zones (MAV_MISSION_TYPE_FENCE) in local NED about home.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FenceGeometry {
    pub polygons: Vec<FencePolygon>,
    pub circles: Vec<FenceCircle>,
}

impl FenceGeometry {
    pub fn is_empty(&self) -> bool {
        self.polygons.is_empty() && self.circles.is_empty()
    }
    /// Every coordinate finite, polygons of ≥ 3 vertices, positive radii.
    pub fn validate(&self) -> Result<(), String> {
        for (i, p) in self.polygons.iter().enumerate() {
            if p.vertices_ne_m.len() < 3 {
                return Err(format!("polygon {i}: {} vertices, at least 3 needed", p.vertices_ne_m.len()));
            }
            if p.vertices_ne_m.iter().flatten().any(|v| !v.is_finite()) {
                return Err(format!("polygon {i}: vertex not finite"));
            }
        }
        for (i, c) in self.circles.iter().enumerate() {
            if !(c.center_ne_m.iter().all(|v| v.is_finite()) && c.radius_m.is_finite() && c.radius_m > 0.0) {
                return Err(format!("circle {i}: centre or radius {} m invalid", c.radius_m));
            }
        }
        Ok(())
    }
}

/// What FENCE_STATUS / SYS_STATUS report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FenceStatus {
    pub enabled: bool,
    /// Enabled types that have something to check (altitude/circle always, polygons when uploaded).
    pub present: u8,
    /// Breaches now ([`breach`] bits; 0 = inside).
    pub breaches: u8,
    /// New breaches since boot (armed).
    pub breach_count: u16,
    /// The last breach's kind ([`breach`] bit; 0 none yet).
    pub last_breach: u8,
    /// Time of the last new breach [µs sensor clock].
    pub breach_time_us: u64,
}

/// Signed distance to the boundary of the zone, positive inside [m].
fn circle_depth(c: &FenceCircle, p: [f64; 2]) -> f64 {
    c.radius_m - (p[0] - c.center_ne_m[0]).hypot(p[1] - c.center_ne_m[1])
}

fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
    (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
}

/// Signed distance to the polygon boundary, positive inside (even-odd rule) [m].
pub fn polygon_depth(v: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let n = v.len();
    let mut inside = false;
    let mut d = f64::INFINITY;
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let n_cross = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < n_cross {
                inside = !inside;
            }
        }
        d = d.min(segment_distance(p, a, b));
    }
    if inside {
        d
    } else {
        -d
    }
}

/// Do two segments cross (proper intersection or touching)?
fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    (o1 * o2 < 0.0) && (o3 * o4 < 0.0)
}

/// The first pair of non-adjacent edges that cross (a self-intersecting polygon), if any.
pub fn self_intersection(v: &[[f64; 2]]) -> Option<(usize, usize)> {
    let n = v.len();
    for i in 0..n {
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // adjacent through the closing edge
            }
            if segments_cross(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]) {
                return Some((i, j));
            }
        }
    }
    None
}

/// Where the helicopter is against a zone's edge (`depth` positive inside the zone).
fn edge_text(inclusion: bool, depth: f64) -> String {
    let past = if inclusion { -depth } else { depth };
    if past >= 0.0 {
        format!("{past:.1} m past its edge")
    } else {
        format!("{:.1} m from its edge", -past)
    }
}

/// The fence and its breach state.
#[derive(Debug, Clone, Default)]
pub struct Geofence {
    pub config: FenceConfig,
    pub geometry: FenceGeometry,
    status: FenceStatus,
}

/// A breach that just began: which kinds, and a description for the STATUSTEXT.
#[derive(Debug, Clone, PartialEq)]
pub struct NewBreach {
    pub kinds: u8,
    pub text: String,
}

impl Geofence {
    pub fn status(&self) -> FenceStatus {
        let mut s = self.status;
        s.enabled = self.config.enabled;
        s.present = self.present();
        s
    }

    fn present(&self) -> u8 {
        let t = self.config.types;
        let mut p = t & (fence_type::ALT_MAX | fence_type::CIRCLE);
        if t & fence_type::POLYGON != 0 && !self.geometry.is_empty() {
            p |= fence_type::POLYGON;
        }
        p
    }

    /// The breaches at `pos_ned_m` (independent of the state): kinds and the worst description.
    pub fn check(&self, pos_ned_m: [f64; 3]) -> (u8, Option<String>) {
        if !self.config.enabled {
            return (0, None);
        }
        let m = self.config.margin_m;
        let present = self.present();
        let ne = [pos_ned_m[0], pos_ned_m[1]];
        let mut kinds = 0;
        let mut text = None;
        let alt = -pos_ned_m[2];
        if present & fence_type::ALT_MAX != 0 && alt > self.config.alt_max_m - m {
            kinds |= breach::ALT_MAX;
            text.get_or_insert(format!("altitude {alt:.1} m, maximum {:.1} m", self.config.alt_max_m));
        }
        if present & fence_type::CIRCLE != 0 {
            let r = ne[0].hypot(ne[1]);
            if r > self.config.radius_m - m {
                kinds |= breach::CIRCLE;
                text.get_or_insert(format!("{r:.1} m from home, radius {:.1} m", self.config.radius_m));
            }
        }
        if present & fence_type::POLYGON != 0 {
            for (i, p) in self.geometry.polygons.iter().enumerate() {
                let depth = polygon_depth(&p.vertices_ne_m, ne);
                let (bad, what) = if p.inclusion { (depth < m, "inclusion") } else { (-depth < m, "exclusion") };
                if bad {
                    kinds |= breach::POLYGON;
                    text.get_or_insert(format!("{what} polygon {i}, {}", edge_text(p.inclusion, depth)));
                }
            }
            for (i, c) in self.geometry.circles.iter().enumerate() {
                let depth = circle_depth(c, ne);
                let (bad, what) = if c.inclusion { (depth < m, "inclusion") } else { (-depth < m, "exclusion") };
                if bad {
                    kinds |= breach::POLYGON;
                    text.get_or_insert(format!("{what} circle {i}, {}", edge_text(c.inclusion, depth)));
                }
            }
        }
        (kinds, text)
    }

    /// One step: update the breach state; `Some` for kinds that were not breached before
    /// (counted only while `armed`: the state on the ground is the pre-arm check's).
    pub fn update(&mut self, time_us: u64, pos_ned_m: [f64; 3], armed: bool) -> Option<NewBreach> {
        let (kinds, text) = self.check(pos_ned_m);
        let new = kinds & !self.status.breaches;
        self.status.breaches = kinds;
        if new == 0 || !armed {
            return None;
        }
        self.status.breach_count = self.status.breach_count.saturating_add(1);
        self.status.last_breach = new & new.wrapping_neg();
        self.status.breach_time_us = time_us;
        Some(NewBreach { kinds: new, text: text.unwrap_or_default() })
    }

    /// Pre-arm: outside an inclusion zone (or in an exclusion zone) arming is refused.
    pub fn prearm(&self, pos_ned_m: [f64; 3]) -> Result<(), String> {
        match self.check(pos_ned_m) {
            (0, _) => Ok(()),
            (_, t) => Err(format!("vehicle outside the fence ({})", t.unwrap_or_default())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(inclusion: bool, half: f64, c: [f64; 2]) -> FencePolygon {
        FencePolygon {
            inclusion,
            vertices_ne_m: vec![[c[0] - half, c[1] - half], [c[0] + half, c[1] - half], [c[0] + half, c[1] + half], [c[0] - half, c[1] + half]],
        }
    }

    fn fence(geometry: FenceGeometry, types: u8) -> Geofence {
        Geofence { config: FenceConfig { enabled: true, types, margin_m: 2.0, ..Default::default() }, geometry, status: FenceStatus::default() }
    }

    #[test]
    fn polygon_depth_signs_and_distances() {
        let sq = square(true, 10.0, [0.0, 0.0]).vertices_ne_m;
        assert!((polygon_depth(&sq, [0.0, 0.0]) - 10.0).abs() < 1e-9);
        assert!((polygon_depth(&sq, [7.0, 0.0]) - 3.0).abs() < 1e-9);
        assert!((polygon_depth(&sq, [15.0, 0.0]) + 5.0).abs() < 1e-9);
        assert!((polygon_depth(&sq, [13.0, 14.0]) + 5.0).abs() < 1e-9, "corner distance");
    }

    #[test]
    fn self_intersecting_bow_tie_is_found() {
        let bow = [[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]];
        assert!(self_intersection(&bow).is_some());
        assert!(self_intersection(&square(true, 5.0, [0.0, 0.0]).vertices_ne_m).is_none());
    }

    #[test]
    fn inclusion_exclusion_margin_and_altitude() {
        let g = FenceGeometry {
            polygons: vec![square(true, 50.0, [0.0, 0.0])],
            circles: vec![FenceCircle { inclusion: false, center_ne_m: [20.0, 0.0], radius_m: 5.0 }],
        };
        let f = fence(g, fence_type::POLYGON | fence_type::ALT_MAX);
        assert_eq!(f.check([0.0, 0.0, -10.0]).0, 0);
        // within the 2 m margin of the inclusion edge: breach already
        assert_eq!(f.check([49.0, 0.0, -10.0]).0, breach::POLYGON);
        assert_eq!(f.check([47.0, 0.0, -10.0]).0, 0);
        // inside the exclusion circle (and its margin)
        let (k, t) = f.check([20.0, 6.5, -10.0]);
        assert_eq!(k, breach::POLYGON);
        assert!(t.unwrap().contains("exclusion circle 0"));
        assert_eq!(f.check([0.0, 0.0, -99.0]).0, breach::ALT_MAX);
        // circle about home not enabled: far away only the polygon counts
        assert_eq!(f.check([0.0, 400.0, -10.0]).0, breach::POLYGON);
        let f = fence(FenceGeometry::default(), fence_type::CIRCLE);
        assert_eq!(f.check([0.0, 299.0, -10.0]).0, breach::CIRCLE);
        assert_eq!(f.status().present, fence_type::CIRCLE);
    }

    #[test]
    fn a_breach_is_new_once_until_back_inside() {
        let mut f = fence(FenceGeometry { polygons: vec![square(true, 50.0, [0.0, 0.0])], circles: vec![] }, fence_type::POLYGON);
        assert!(f.update(1, [60.0, 0.0, -5.0], false).is_none(), "not counted disarmed");
        assert!(f.prearm([60.0, 0.0, -5.0]).unwrap_err().contains("inclusion polygon 0"));
        f.update(2, [0.0, 0.0, -5.0], true);
        let b = f.update(3, [60.0, 0.0, -5.0], true).expect("new breach");
        assert_eq!(b.kinds, breach::POLYGON);
        assert!(f.update(4, [70.0, 0.0, -5.0], true).is_none(), "same breach");
        f.update(5, [0.0, 0.0, -5.0], true);
        assert!(f.update(6, [60.0, 0.0, -5.0], true).is_some());
        let s = f.status();
        assert_eq!((s.breach_count, s.last_breach, s.breach_time_us, s.breaches), (2, breach::POLYGON, 6, breach::POLYGON));
        f.config.enabled = false;
        assert_eq!(f.check([60.0, 0.0, -5.0]).0, 0, "disabled: nothing");
    }
}
