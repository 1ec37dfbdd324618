//! Local flat-earth conversion between NED about home and geodetic coordinates (WGS-84 radii of
//! curvature at the home latitude). Exact to centimetres over the few kilometres a mission spans.

use crate::config::Home;

const WGS84_A_M: f64 = 6_378_137.0;
const WGS84_E2: f64 = 6.694_379_990_14e-3;

impl Home {
    /// Meridional and prime-vertical radii of curvature at the home latitude [m].
    fn radii_m(&self) -> (f64, f64) {
        let s = self.lat_deg.to_radians().sin();
        let w = 1.0 - WGS84_E2 * s * s;
        (WGS84_A_M * (1.0 - WGS84_E2) / (w * w.sqrt()), WGS84_A_M / w.sqrt())
    }

    /// NED position relative to home [m] → (latitude [deg], longitude [deg], altitude MSL [m]).
    pub fn ned_to_geodetic(&self, pos_ned_m: [f64; 3]) -> (f64, f64, f64) {
        let (r_n, r_e) = self.radii_m();
        let h = self.alt_msl_m;
        let lat = self.lat_deg + (pos_ned_m[0] / (r_n + h)).to_degrees();
        let lon = self.lon_deg + (pos_ned_m[1] / ((r_e + h) * self.lat_deg.to_radians().cos())).to_degrees();
        (lat, lon, h - pos_ned_m[2])
    }

    /// Inverse of [`Home::ned_to_geodetic`].
    pub fn geodetic_to_ned(&self, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> [f64; 3] {
        let (r_n, r_e) = self.radii_m();
        let h = self.alt_msl_m;
        [
            (lat_deg - self.lat_deg).to_radians() * (r_n + h),
            (lon_deg - self.lon_deg).to_radians() * (r_e + h) * self.lat_deg.to_radians().cos(),
            h - alt_msl_m,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_scale() {
        let home = Home::default();
        let (lat, lon, alt) = home.ned_to_geodetic([1000.0, -500.0, -20.0]);
        // One degree of latitude is ≈ 111.2 km at 47°N.
        assert!(((lat - home.lat_deg) * 111_200.0 - 1000.0).abs() < 5.0);
        assert!(lon < home.lon_deg);
        assert_eq!(alt, 508.0);
        let back = home.geodetic_to_ned(lat, lon, alt);
        for (a, b) in back.iter().zip([1000.0, -500.0, -20.0]) {
            assert!((a - b).abs() < 1e-6);
        }
    }
}
