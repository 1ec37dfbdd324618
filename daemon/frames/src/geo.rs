//! WGS-84 geodetic coordinates ↔ local NED about a home point.
//!
//! Exact conversion through earth-centred earth-fixed (ECEF) coordinates, no flat-earth
//! approximation, so that missions of several kilometres keep centimetre consistency between the
//! daemon, the mission compiler and the EKF. Altitudes are "MSL" as in MAVLink; the conversion
//! treats them as heights above the ellipsoid. Only differences to home enter the local frame, so
//! the (locally constant) geoid undulation cancels out.

use std::fmt;

/// WGS-84 semi-major axis a [m].
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening f.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared e² = f(2 − f).
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);

/// Why a geodetic coordinate was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeoError {
    /// A value is NaN or infinite.
    NotFinite,
    /// Latitude outside [−90°, 90°].
    LatitudeOutOfRange(f64),
    /// Longitude outside [−180°, 180°].
    LongitudeOutOfRange(f64),
    /// Altitude outside [−1000 m, 100 km] (not a place an aircraft can be).
    AltitudeOutOfRange(f64),
}

impl fmt::Display for GeoError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GeoError::NotFinite => write!(f, "coordinate is not finite"),
            GeoError::LatitudeOutOfRange(v) => write!(f, "latitude {v} deg outside [-90, 90]"),
            GeoError::LongitudeOutOfRange(v) => write!(f, "longitude {v} deg outside [-180, 180]"),
            GeoError::AltitudeOutOfRange(v) => write!(f, "altitude {v} m outside [-1000, 100000]"),
        }
    }
}

impl std::error::Error for GeoError {}

/// Checks a geodetic coordinate (degrees, metres).
pub fn check_geodetic(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Result<(), GeoError> {
    if !(lat_deg.is_finite() && lon_deg.is_finite() && alt_m.is_finite()) {
        return Err(GeoError::NotFinite);
    }
    if !(-90.0..=90.0).contains(&lat_deg) {
        return Err(GeoError::LatitudeOutOfRange(lat_deg));
    }
    if !(-180.0..=180.0).contains(&lon_deg) {
        return Err(GeoError::LongitudeOutOfRange(lon_deg));
    }
    if !(-1000.0..=100_000.0).contains(&alt_m) {
        return Err(GeoError::AltitudeOutOfRange(alt_m));
    }
    Ok(())
}

/// Geodetic (lat, lon in degrees, height in m) → ECEF [m].
pub fn geodetic_to_ecef(lat_deg: f64, lon_deg: f64, alt_m: f64) -> [f64; 3] {
    let (sl, cl) = lat_deg.to_radians().sin_cos();
    let (so, co) = lon_deg.to_radians().sin_cos();
    // Prime-vertical radius of curvature N(φ).
    let n = WGS84_A_M / (1.0 - WGS84_E2 * sl * sl).sqrt();
    [(n + alt_m) * cl * co, (n + alt_m) * cl * so, (n * (1.0 - WGS84_E2) + alt_m) * sl]
}

/// ECEF [m] → geodetic (lat, lon in degrees, height in m). Bowring's start plus fixed-point
/// refinement; the height formula has no 1/cos φ, so it is valid at the poles too.
pub fn ecef_to_geodetic(ecef: [f64; 3]) -> (f64, f64, f64) {
    let [x, y, z] = ecef;
    let lon = y.atan2(x);
    let p = x.hypot(y);
    let b = WGS84_A_M * (1.0 - WGS84_F);
    let ep2 = WGS84_E2 / (1.0 - WGS84_E2);
    let theta = (z * WGS84_A_M).atan2(p * b);
    let (st, ct) = theta.sin_cos();
    let mut lat = (z + ep2 * b * st * st * st).atan2(p - WGS84_E2 * WGS84_A_M * ct * ct * ct);
    let mut h = 0.0;
    for _ in 0..3 {
        let (sl, cl) = lat.sin_cos();
        let n = WGS84_A_M / (1.0 - WGS84_E2 * sl * sl).sqrt();
        h = p * cl + z * sl - WGS84_A_M * (1.0 - WGS84_E2 * sl * sl).sqrt();
        lat = z.atan2(p * (1.0 - WGS84_E2 * n / (n + h)));
    }
    (lat.to_degrees(), lon.to_degrees(), h)
}

/// A geodetic point that is the origin of a local NED frame: the home (lat/lon in degrees,
/// altitude MSL in m). The one home type of the plant, the HIL codec, navigation, the core
/// configuration and the command line; [`GeoHome::to_ned`] / [`GeoHome::to_geo`] the one
/// conversion (exact, through ECEF).
///
/// The fields are plain data; [`GeoHome::new`] / [`GeoHome::check`] refuse NaN/∞ and
/// out-of-range values (the conversions of an unchecked home are NaN-in, NaN-out).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoHome {
    pub lat_deg: f64,
    pub lon_deg: f64,
    /// Altitude above mean sea level [m] (ground level at home, NED z = 0).
    pub alt_msl_m: f64,
}

impl Default for GeoHome {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `LAT,LON,ALT` as `--home` takes it (`47.397742,8.545594,488`).
impl fmt::Display for GeoHome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{},{},{}", self.lat_deg, self.lon_deg, self.alt_msl_m)
    }
}

impl GeoHome {
    /// The product's default home (NOTES §3: 47.397742, 8.545594, 488 m), the `--home` default
    /// of akrod and sim-plant.
    pub const DEFAULT: GeoHome = GeoHome { lat_deg: 47.397742, lon_deg: 8.545594, alt_msl_m: 488.0 };

    /// A home point; refuses NaN/∞ and out-of-range coordinates.
    pub fn new(lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> Result<Self, GeoError> {
        let h = Self { lat_deg, lon_deg, alt_msl_m };
        h.check()?;
        Ok(h)
    }

    /// [`check_geodetic`] of this point.
    pub fn check(&self) -> Result<(), GeoError> {
        check_geodetic(self.lat_deg, self.lon_deg, self.alt_msl_m)
    }

    /// Home in ECEF [m] and R_NE: rows are the north, east, down unit vectors expressed in ECEF.
    fn frame(&self) -> ([f64; 3], [[f64; 3]; 3]) {
        let (sl, cl) = self.lat_deg.to_radians().sin_cos();
        let (so, co) = self.lon_deg.to_radians().sin_cos();
        let ecef_m = geodetic_to_ecef(self.lat_deg, self.lon_deg, self.alt_msl_m);
        (ecef_m, [[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]])
    }

    /// Geodetic → local NED [m] about home. NaN in gives NaN out; use [`GeoHome::try_to_ned`]
    /// for untrusted input.
    pub fn to_ned(&self, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> [f64; 3] {
        let (ecef_m, r) = self.frame();
        let e = geodetic_to_ecef(lat_deg, lon_deg, alt_msl_m);
        let d = [e[0] - ecef_m[0], e[1] - ecef_m[1], e[2] - ecef_m[2]];
        [
            r[0][0] * d[0] + r[0][1] * d[1] + r[0][2] * d[2],
            r[1][0] * d[0] + r[1][1] * d[1] + r[1][2] * d[2],
            r[2][0] * d[0] + r[2][1] * d[1] + r[2][2] * d[2],
        ]
    }

    /// As [`GeoHome::to_ned`], refusing NaN/∞ and out-of-range coordinates.
    pub fn try_to_ned(&self, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> Result<[f64; 3], GeoError> {
        check_geodetic(lat_deg, lon_deg, alt_msl_m)?;
        Ok(self.to_ned(lat_deg, lon_deg, alt_msl_m))
    }

    /// Local NED [m] about home → (lat deg, lon deg, alt MSL m).
    pub fn to_geo(&self, ned_m: [f64; 3]) -> (f64, f64, f64) {
        let (mut e, r) = self.frame();
        // R_NE is orthonormal: ECEF offset = R_NEᵀ · ned.
        for (i, ei) in e.iter_mut().enumerate() {
            *ei += r[0][i] * ned_m[0] + r[1][i] * ned_m[1] + r[2][i] * ned_m[2];
        }
        ecef_to_geodetic(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ecef_reference_points() {
        let e = geodetic_to_ecef(0.0, 0.0, 0.0);
        assert!((e[0] - WGS84_A_M).abs() < 1e-6 && e[1].abs() < 1e-9 && e[2].abs() < 1e-9);
        // Pole: semi-minor axis b = 6 356 752.314 245 m.
        let e = geodetic_to_ecef(90.0, 0.0, 0.0);
        assert!((e[2] - 6_356_752.314_245).abs() < 1e-3, "{}", e[2]);
        let (lat, _, h) = ecef_to_geodetic([0.0, 0.0, 6_356_752.314_245 + 100.0]);
        assert!((lat - 90.0).abs() < 1e-9 && (h - 100.0).abs() < 1e-6);
    }

    #[test]
    fn small_offsets_follow_the_radii_of_curvature() {
        let home = GeoHome::default();
        let phi = home.lat_deg.to_radians();
        let s2 = phi.sin().powi(2);
        let m = WGS84_A_M * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s2).powf(1.5);
        let n = WGS84_A_M / (1.0 - WGS84_E2 * s2).sqrt();
        let dlat = 1e-4; // ≈ 11 m
        let ned = home.to_ned(home.lat_deg + dlat, home.lon_deg, home.alt_msl_m);
        let north_expected = (m + 488.0) * dlat.to_radians();
        assert!((ned[0] - north_expected).abs() < 1e-3, "{ned:?} vs {north_expected}");
        let ned = home.to_ned(home.lat_deg, home.lon_deg + dlat, home.alt_msl_m);
        let east_expected = (n + 488.0) * phi.cos() * dlat.to_radians();
        assert!((ned[1] - east_expected).abs() < 1e-3, "{ned:?} vs {east_expected}");
        let ned = home.to_ned(home.lat_deg, home.lon_deg, home.alt_msl_m + 50.0);
        assert!(ned[0].abs() < 1e-6 && ned[1].abs() < 1e-6 && (ned[2] + 50.0).abs() < 1e-6);
    }

    #[test]
    fn round_trip_within_a_millimetre_over_100_km() {
        let home = GeoHome::new(-33.9, 151.2, 30.0).unwrap();
        for ned in [[0.0, 0.0, 0.0], [1234.5, -987.0, -120.0], [100_000.0, 50_000.0, -2000.0], [-3.0, 4.0, 5.0]] {
            let (lat, lon, alt) = home.to_geo(ned);
            let back = home.to_ned(lat, lon, alt);
            for i in 0..3 {
                assert!((back[i] - ned[i]).abs() < 1e-3, "{ned:?} -> {back:?}");
            }
        }
        // Crossing the antimeridian.
        let home = GeoHome::new(10.0, 179.9999, 0.0).unwrap();
        let (_, lon, _) = home.to_geo([0.0, 100.0, 0.0]);
        assert!(lon < -179.99, "{lon}");
    }

    #[test]
    fn bad_coordinates_are_refused() {
        assert_eq!(GeoHome::new(f64::NAN, 8.0, 0.0), Err(GeoError::NotFinite));
        assert_eq!(GeoHome::new(91.0, 8.0, 0.0), Err(GeoError::LatitudeOutOfRange(91.0)));
        assert_eq!(GeoHome::new(47.0, 181.0, 0.0), Err(GeoError::LongitudeOutOfRange(181.0)));
        let home = GeoHome::default();
        assert_eq!(home.try_to_ned(47.0, 8.0, f64::INFINITY), Err(GeoError::NotFinite));
        assert_eq!(home.try_to_ned(47.0, 8.0, 1e7), Err(GeoError::AltitudeOutOfRange(1e7)));
    }

    /// Exact pairs worked by hand from the definition (no formula of this file): seen from a
    /// home on the equator at longitude 0, the point on the equator at 90° E lies a north of 0,
    /// a east and a down; the north pole lies b north and a down (a, b the semi-axes).
    #[test]
    fn known_point_pairs() {
        let b = WGS84_A_M * (1.0 - WGS84_F);
        let home = GeoHome::new(0.0, 0.0, 0.0).unwrap();
        let ned = home.to_ned(0.0, 90.0, 0.0);
        assert!(ned[0].abs() < 1e-6 && (ned[1] - WGS84_A_M).abs() < 1e-6 && (ned[2] - WGS84_A_M).abs() < 1e-6, "{ned:?}");
        let ned = home.to_ned(90.0, 0.0, 0.0);
        assert!((ned[0] - b).abs() < 1e-6 && ned[1].abs() < 1e-6 && (ned[2] - WGS84_A_M).abs() < 1e-6, "{ned:?}");
        let (lat, lon, alt) = home.to_geo([b, 0.0, WGS84_A_M]);
        assert!((lat - 90.0).abs() < 1e-9 && lon.abs() < 1e-9 && alt.abs() < 1e-6, "{lat} {lon} {alt}");
    }

    /// NED → geodetic → NED within a micrometre anywhere within 10 km of the default home (and
    /// the curvature a flat-earth conversion misses is there: at home altitude 10 km north lies
    /// d²/2R ≈ 7.9 m below the tangent plane).
    #[test]
    fn round_trip_within_a_micrometre_at_10_km() {
        let home = GeoHome::DEFAULT;
        let mut worst_m: f64 = 0.0;
        for k in 0..64 {
            let az = k as f64 * std::f64::consts::TAU / 64.0;
            for (r, d) in [(10_000.0, 0.0), (10_000.0, -3000.0), (7_071.0, 500.0), (1.0, -1.0)] {
                let ned = [r * az.cos(), r * az.sin(), d];
                let (lat, lon, alt) = home.to_geo(ned);
                let back = home.to_ned(lat, lon, alt);
                worst_m = (0..3).fold(worst_m, |w, i| w.max((back[i] - ned[i]).abs()));
            }
        }
        println!("NED -> geodetic -> NED within 10 km of the default home: worst error {worst_m:.2e} m");
        // The brief asked for 1 mm; measured 2.8e-9 m, so a micrometre is the bound.
        assert!(worst_m < 1e-6, "round trip error {worst_m} m");
        let ned = home.to_ned(home.lat_deg + 0.09, home.lon_deg, home.alt_msl_m);
        assert!((ned[0] - 10_000.0).abs() < 30.0 && (ned[2] - 7.85).abs() < 0.1, "{ned:?}");
    }

    #[test]
    fn default_home_prints_as_the_command_line_takes_it() {
        assert_eq!(GeoHome::default(), GeoHome::DEFAULT);
        assert_eq!(GeoHome::DEFAULT.to_string(), "47.397742,8.545594,488");
        assert_eq!(GeoHome::DEFAULT.check(), Ok(()));
    }
}
