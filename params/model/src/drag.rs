//! Fuselage drag reproducing the identified tilt-angle law (eqs. 5.16–5.18, app. B.3).
//!
//! In steady level flight T·sin α = D and T·cos α = m·g, so a drag D = m·g·tan α(V) opposite to
//! the air velocity gives exactly the identified tilt α(V) = −(c1·V + c2·V²) (NOTES §1). The
//! coefficients are blended by the direction of the air velocity in the body x–y plane
//! (cos² forward/backward, sin² sideways); when that projection vanishes (pure vertical flow) the
//! forward pair is used, smoothly over |(u, v)| ≈ 0.5 m/s. Above the identified range (15 m/s)
//! the drag grows with V² from its 15 m/s value instead of following tan α to its pole.

/// Identified range of the tilt law [m/s].
pub const V_FIT_M_S: f64 = 15.0;
/// Blending speed of the vertical-flow fallback [m/s].
const V_BLEND_M_S: f64 = 0.5;

/// Body-axis drag model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drag {
    /// m·g [N].
    pub weight_n: f64,
    pub fwd: (f64, f64),
    pub bwd: (f64, f64),
    pub swd: (f64, f64),
}

impl Drag {
    pub fn new(p: &akro_params::HeliParams) -> Self {
        let t = &p.tilt;
        Self {
            weight_n: p.body.mass_kg * akro_params::G_M_S2,
            fwd: (t.c1_fwd, t.c2_fwd),
            bwd: (t.c1_bwd, t.c2_bwd),
            swd: (t.c1_swd, t.c2_swd),
        }
    }

    /// Tilt angle of the law for speed `v` with coefficients `c` [rad] (≥ 0).
    #[inline]
    pub fn tilt_law_rad(c: (f64, f64), v: f64) -> f64 {
        (-(c.0 * v + c.1 * v * v)).max(0.0)
    }

    /// Drag force in B [N] for the body's velocity relative to the air `v_air_b` [m/s].
    #[inline]
    pub fn force_b(&self, v_air_b: [f64; 3]) -> [f64; 3] {
        let (u, v, w) = (v_air_b[0], v_air_b[1], v_air_b[2]);
        let uv2 = u * u + v * v;
        let speed2 = uv2 + w * w;
        if speed2 < 1e-18 {
            return [0.0; 3];
        }
        let speed = speed2.sqrt();
        let den = uv2 + V_BLEND_M_S * V_BLEND_M_S;
        let (wx, wy) = (u * u / den, v * v / den);
        let w0 = 1.0 - wx - wy;
        let fb = if u >= 0.0 { self.fwd } else { self.bwd };
        let c = (
            wx * fb.0 + wy * self.swd.0 + w0 * self.fwd.0,
            wx * fb.1 + wy * self.swd.1 + w0 * self.fwd.1,
        );
        let mag = if speed <= V_FIT_M_S {
            self.weight_n * Self::tilt_law_rad(c, speed).tan()
        } else {
            let r = speed / V_FIT_M_S;
            self.weight_n * Self::tilt_law_rad(c, V_FIT_M_S).tan() * r * r
        };
        let k = -mag / speed;
        [k * u, k * v, k * w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    #[test]
    fn drag_is_weight_times_tan_of_the_tilt_law() {
        let p = HeliParams::akroheli();
        let d = Drag::new(&p);
        let f = d.force_b([10.0, 0.0, 0.0]);
        // Forward 10 m/s: α = 0.015 + 0.06 = 0.075 rad (NOTES §1).
        assert!((f[0] + d.weight_n * 0.075f64.tan()).abs() < 1e-9 * d.weight_n / 0.01);
        let f = d.force_b([0.0, -10.0, 0.0]);
        assert!((f[1] - d.weight_n * 0.35f64.tan()).abs() < 0.01 * d.weight_n * 0.35);
        let f = d.force_b([-10.0, 0.0, 0.0]);
        assert!((f[0] - d.weight_n * 0.115f64.tan()).abs() < 0.001 * d.weight_n);
        // Continuous beyond the identified range, opposing the flow, finite everywhere.
        let a = d.force_b([0.0, 14.999, 0.0]);
        let b = d.force_b([0.0, 15.001, 0.0]);
        assert!((a[1] - b[1]).abs() < 0.01 * a[1].abs());
        let f = d.force_b([0.0, 0.0, 5.0]);
        assert!(f[2] < 0.0 && f[2].is_finite());
        assert_eq!(d.force_b([0.0; 3]), [0.0; 3]);
    }
}
