//! Wind from the attitude needed to hold the reference (WIND_COV). The nominal attitude of the
//! reference is the steady-flight trim in still air at the reference velocity (tilt-angle law,
//! eqs. 5.16–5.18); the tilt the loops add on top is what the air's motion costs. Inverting the
//! law for the total tilt gives the velocity relative to the air, v_air; the wind is
//! v_ref − v_air. First order, low-passed: only meaningful in steady guided flight, and weak at
//! low airspeed, where the law is flat (1.5 mrad per m/s at hover): an attitude error of 5 mrad
//! there is ≈ 3 m/s of wind. The variance reported is the scatter of the raw estimate about the
//! filtered one (a conservative figure: the filter averages over its time constant).

use akro_params::TiltParams;
use nalgebra::{UnitQuaternion, Vector3};

/// Low-pass time constant of the estimate [s].
pub const TAU_S: f64 = 5.0;
/// Airspeeds searched [m/s].
const MAX_AIRSPEED_M_S: f64 = 40.0;

/// Magnitude of the law's tilt [rad] at airspeed `u` in body direction `beta_rad` (0 forward,
/// π/2 right), sectors combined in quadrature as eq. 5.17.
pub fn law_tilt_rad(t: &TiltParams, beta_rad: f64, u: f64) -> f64 {
    let f = |c1: f64, c2: f64| -(c1 * u + c2 * u * u);
    let (s, c) = beta_rad.sin_cos();
    let long = if c >= 0.0 { f(t.c1_fwd, t.c2_fwd) } else { f(t.c1_bwd, t.c2_bwd) };
    (c * long).hypot(s * f(t.c1_swd, t.c2_swd))
}

/// The airspeed whose law tilt is `alpha_rad` in direction `beta_rad` (bisection; the law is
/// monotonic in u for the identified coefficients), clamped to the searched range.
pub fn law_airspeed_m_s(t: &TiltParams, beta_rad: f64, alpha_rad: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, MAX_AIRSPEED_M_S);
    if law_tilt_rad(t, beta_rad, hi) <= alpha_rad {
        return hi;
    }
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if law_tilt_rad(t, beta_rad, mid) < alpha_rad {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WindEstimate {
    /// Wind (velocity of the air) north, east [m/s].
    pub wind_ne_m_s: [f64; 2],
    /// Variance of the horizontal estimate per axis [m²/s²].
    pub var_horiz_m2_s2: f64,
    /// An estimate has been formed (guided steady flight seen).
    pub valid: bool,
}

impl WindEstimate {
    /// One tick in steady guided flight: `q_nom_eb` the reference's nominal attitude, `q_cmd_eb`
    /// the attitude the loops command, `vel_ref_ned_m_s` the reference velocity.
    pub fn update(&mut self, t: &TiltParams, q_nom_eb: &UnitQuaternion<f64>, q_cmd_eb: &UnitQuaternion<f64>, vel_ref_ned_m_s: [f64; 3], dt_s: f64) {
        // Thrust axis (−z body) in earth axes: its horizontal lean is the tilt vector.
        let up = Vector3::new(0.0, 0.0, -1.0);
        let lean = |q: &UnitQuaternion<f64>| {
            let a = q * up;
            Vector3::new(a.x, a.y, 0.0) / (-a.z).max(0.2)
        };
        let heading = {
            let x = q_nom_eb * Vector3::x();
            x.y.atan2(x.x)
        };
        // The law's lean at the reference velocity (still air; the hover trim's own lean, e.g.
        // against the tail rotor, is in q_nom and cancels below) plus what the loops add.
        let (vn, ve) = (vel_ref_ned_m_s[0], vel_ref_ned_m_s[1]);
        let v_ref = vn.hypot(ve);
        let l_law = if v_ref > 1e-6 {
            let d = ve.atan2(vn);
            Vector3::new(d.cos(), d.sin(), 0.0) * law_tilt_rad(t, d - heading, v_ref).tan()
        } else {
            Vector3::zeros()
        };
        let l = l_law + (lean(q_cmd_eb) - lean(q_nom_eb));
        let alpha = l.norm().atan();
        // The air flows against the lean: v_air points where the thrust leans (forward flight
        // leans forward).
        let dir = if l.norm() > 1e-9 { l.y.atan2(l.x) } else { heading };
        let u = law_airspeed_m_s(t, dir - heading, alpha);
        let v_air = [u * dir.cos(), u * dir.sin()];
        let raw = [vel_ref_ned_m_s[0] - v_air[0], vel_ref_ned_m_s[1] - v_air[1]];
        if !self.valid {
            self.wind_ne_m_s = raw;
            self.var_horiz_m2_s2 = 0.0;
            self.valid = true;
            return;
        }
        let k = (dt_s / TAU_S).clamp(0.0, 1.0);
        let mut d2 = 0.0;
        for i in 0..2 {
            let e = raw[i] - self.wind_ne_m_s[i];
            self.wind_ne_m_s[i] += k * e;
            d2 += 0.5 * e * e;
        }
        self.var_horiz_m2_s2 += k * (d2 - self.var_horiz_m2_s2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    #[test]
    fn the_law_inverts_in_every_sector() {
        let t = HeliParams::akroheli().tilt;
        for beta in [0.0, 0.7, std::f64::consts::FRAC_PI_2, 2.5, std::f64::consts::PI, -1.2] {
            for u in [0.5, 5.0, 10.0, 15.0] {
                let a = law_tilt_rad(&t, beta, u);
                assert!((law_airspeed_m_s(&t, beta, a) - u).abs() < 1e-6, "beta {beta} u {u}");
            }
        }
    }

    #[test]
    fn a_lean_to_the_east_while_holding_is_a_wind_from_the_east() {
        let t = HeliParams::akroheli().tilt;
        let alpha = law_tilt_rad(&t, std::f64::consts::FRAC_PI_2, 8.0);
        let q_nom = UnitQuaternion::identity();
        // Roll right by α: the thrust leans east.
        let q_cmd = UnitQuaternion::from_euler_angles(alpha, 0.0, 0.0);
        let mut w = WindEstimate::default();
        for _ in 0..10 {
            w.update(&t, &q_nom, &q_cmd, [0.0; 3], 0.02);
        }
        assert!(w.wind_ne_m_s[0].abs() < 1e-6 && (w.wind_ne_m_s[1] + 8.0).abs() < 1e-3, "{:?}", w.wind_ne_m_s);
    }
}
