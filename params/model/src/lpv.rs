//! Speed-dependent cyclic input gains of the LPV roll and pitch models (eqs. 4.84, 4.88).

use akro_params::{PitchParams, RollParams};

/// Aδlat(u, v) = A*δlat(1 + kup|uB| + kvp|vB|) (eq. 4.84) [rad/s per unit].
#[inline]
pub fn a_dlat(roll: &RollParams, u_b_m_s: f64, v_b_m_s: f64) -> f64 {
    roll.a_dlat_star * (1.0 + roll.k_up * u_b_m_s.abs() + roll.k_vp * v_b_m_s.abs())
}

/// Bδlon(u, v) = B*δlon(1 + kuq|uB| + kvq|vB|) (eq. 4.88) [rad/s per unit].
#[inline]
pub fn b_dlon(pitch: &PitchParams, u_b_m_s: f64, v_b_m_s: f64) -> f64 {
    pitch.b_dlon_star * (1.0 + pitch.k_uq * u_b_m_s.abs() + pitch.k_vq * v_b_m_s.abs())
}

/// Precomputed gains of both axes: (A*δlat, kup, kvp, B*δlon, kuq, kvq), for hot loops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputGains {
    lat: [f64; 3],
    lon: [f64; 3],
}

impl InputGains {
    pub fn new(roll: &RollParams, pitch: &PitchParams) -> Self {
        Self { lat: [roll.a_dlat_star, roll.k_up, roll.k_vp], lon: [pitch.b_dlon_star, pitch.k_uq, pitch.k_vq] }
    }

    /// (Aδlat, Bδlon) at body air velocity (u, v) (eqs. 4.84, 4.88).
    #[inline]
    pub fn at(&self, u_b_m_s: f64, v_b_m_s: f64) -> (f64, f64) {
        let (l, m) = (&self.lat, &self.lon);
        let (u, v) = (u_b_m_s.abs(), v_b_m_s.abs());
        (l[0] * (1.0 + l[1] * u + l[2] * v), m[0] * (1.0 + m[1] * u + m[2] * v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    #[test]
    fn app_b2_gains() {
        let p = HeliParams::akroheli();
        // Hover: the starred values; 10 m/s forward: ×(1 + 0.05·10) roll, ×(1 + 0.02·10) pitch.
        assert!((a_dlat(&p.roll, 0.0, 0.0) - 1.0616).abs() < 1e-12);
        assert!((a_dlat(&p.roll, 10.0, 0.0) - 1.0616 * 1.5).abs() < 1e-12);
        assert!((b_dlon(&p.pitch, -10.0, 5.0) - 0.9815 * (1.0 + 0.2 + 0.25)).abs() < 1e-12);
        let g = InputGains::new(&p.roll, &p.pitch);
        assert_eq!(g.at(3.0, -4.0), (a_dlat(&p.roll, 3.0, -4.0), b_dlon(&p.pitch, 3.0, -4.0)));
    }
}
