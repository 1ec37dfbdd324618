//! The LPV design plants of the controllers, from the airframe parameters (NOTES §1 signs; the
//! same equations as tools/synth/plants.py): roll (eq. 4.83), pitch (4.87), yaw with the RC
//! stabiliser (4.91), heave (4.92), the position integrator (7.33) and the velocity plants
//! (7.42, 7.43). Plus their exact zero-order-hold discretisation.

use akro_params::{HeliParams, G_M_S2};
use nalgebra::DMatrix;

/// Continuous linear plant ẋ = a x + b u, y = c x (no feed-through).
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousPlant {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
}

/// Sampled plant x[k+1] = a x[k] + b u[k], y[k] = c x[k].
#[derive(Debug, Clone, PartialEq)]
pub struct DiscretePlant {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
}

/// Which design plant a loop uses (the `design_plant.kind` of the controller file).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantKind {
    Position,
    Velocity1x,
    Velocity2x,
    Roll,
    Pitch,
    Yaw,
    Heave,
}

impl PlantKind {
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "position" => Self::Position,
            "velocity_1x" => Self::Velocity1x,
            "velocity_2x" => Self::Velocity2x,
            "roll" => Self::Roll,
            "pitch" => Self::Pitch,
            "yaw" => Self::Yaw,
            "heave" => Self::Heave,
            _ => return None,
        })
    }
}

/// Aδlat(u,v)/A*δlat = 1 + kup|uB| + kvp|vB| (eq. 4.84); the roll gain schedule is its inverse (eq. 7.54).
pub fn roll_input_gain_factor(p: &HeliParams, u_b_m_s: f64, v_b_m_s: f64) -> f64 {
    1.0 + p.roll.k_up * u_b_m_s.abs() + p.roll.k_vp * v_b_m_s.abs()
}

/// Bδlon(u,v)/B*δlon = 1 + kuq|uB| + kvq|vB| (eq. 4.88); the pitch gain schedule is its inverse (eq. 7.55).
pub fn pitch_input_gain_factor(p: &HeliParams, u_b_m_s: f64, v_b_m_s: f64) -> f64 {
    1.0 + p.pitch.k_uq * u_b_m_s.abs() + p.pitch.k_vq * v_b_m_s.abs()
}

fn angle_rate_c(n: usize) -> DMatrix<f64> {
    let mut c = DMatrix::zeros(2, n);
    c[(0, 0)] = 1.0;
    c[(1, 1)] = 1.0;
    c
}

/// Roll, x = [Φ, p, β1s], u = δlat, y = [Φ, p] (eq. 4.83) at body speeds (u_b, v_b).
pub fn roll(p: &HeliParams, u_b_m_s: f64, v_b_m_s: f64) -> ContinuousPlant {
    let r = &p.roll;
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, r.lp, r.l_beta1s, 0.0, -1.0, r.a_beta1s]);
    let b = DMatrix::from_column_slice(3, 1, &[0.0, 0.0, r.a_dlat_star * roll_input_gain_factor(p, u_b_m_s, v_b_m_s)]);
    ContinuousPlant { a, b, c: angle_rate_c(3) }
}

/// Pitch, x = [Θ, q, β1c], u = δlon, y = [Θ, q] (eq. 4.87) at body speeds (u_b, v_b).
pub fn pitch(p: &HeliParams, u_b_m_s: f64, v_b_m_s: f64) -> ContinuousPlant {
    let q = &p.pitch;
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, q.mq, q.m_beta1c, 0.0, -1.0, q.b_beta1c]);
    let b = DMatrix::from_column_slice(3, 1, &[0.0, 0.0, q.b_dlon_star * pitch_input_gain_factor(p, u_b_m_s, v_b_m_s)]);
    ContinuousPlant { a, b, c: angle_rate_c(3) }
}

/// Yaw with the RC stabiliser, x = [Ψ, r, xyaw1, xyaw2], u = δyaw, y = [Ψ, r] (eq. 4.91).
pub fn yaw(p: &HeliParams) -> ContinuousPlant {
    let y = &p.yaw;
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        0.0, 1.0, 0.0, 0.0,
        0.0, y.a11, y.a12, y.a13,
        0.0, y.a21, y.a22, y.a23,
        0.0, y.a31, y.a32, y.a33,
    ]);
    let b = DMatrix::from_column_slice(4, 1, &[0.0, y.b1, y.b2, y.b3]);
    ContinuousPlant { a, b, c: angle_rate_c(4) }
}

/// Heave, x = [wB, az], u = δcol, y = wB (positive down) (eq. 4.92).
pub fn heave(p: &HeliParams) -> ContinuousPlant {
    let h = &p.heave;
    ContinuousPlant {
        a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, h.zw, h.zaz]),
        b: DMatrix::from_column_slice(2, 1, &[0.0, h.zdcol]),
        c: DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
    }
}

fn integrator(gain: f64) -> ContinuousPlant {
    ContinuousPlant {
        a: DMatrix::zeros(1, 1),
        b: DMatrix::from_element(1, 1, gain),
        c: DMatrix::from_element(1, 1, 1.0),
    }
}

/// Position error integrates the commanded velocity (eq. 7.33).
pub fn position() -> ContinuousPlant {
    integrator(1.0)
}

/// u̇X ≈ −g ΔΘYX (eq. 7.42, T/m = g).
pub fn velocity_1x() -> ContinuousPlant {
    integrator(-G_M_S2)
}

/// v̇X ≈ +g ΔΦYX (eq. 7.43).
pub fn velocity_2x() -> ContinuousPlant {
    integrator(G_M_S2)
}

/// The design plant of a loop at body speeds (u_b, v_b) (only roll and pitch depend on them).
pub fn design_plant(kind: PlantKind, p: &HeliParams, u_b_m_s: f64, v_b_m_s: f64) -> ContinuousPlant {
    match kind {
        PlantKind::Position => position(),
        PlantKind::Velocity1x => velocity_1x(),
        PlantKind::Velocity2x => velocity_2x(),
        PlantKind::Roll => roll(p, u_b_m_s, v_b_m_s),
        PlantKind::Pitch => pitch(p, u_b_m_s, v_b_m_s),
        PlantKind::Yaw => yaw(p),
        PlantKind::Heave => heave(p),
    }
}

impl ContinuousPlant {
    /// Exact zero-order-hold discretisation: exp([[a, b], [0, 0]]·dt) = [[Φ, Γ], [0, I]].
    pub fn zoh(&self, dt_s: f64) -> DiscretePlant {
        let (n, m) = self.b.shape();
        let mut big = DMatrix::zeros(n + m, n + m);
        big.view_mut((0, 0), (n, n)).copy_from(&(&self.a * dt_s));
        big.view_mut((0, n), (n, m)).copy_from(&(&self.b * dt_s));
        let e = big.exp();
        DiscretePlant { a: e.view((0, 0), (n, n)).into_owned(), b: e.view((0, n), (n, m)).into_owned(), c: self.c.clone() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eig(a: &DMatrix<f64>) -> Vec<(f64, f64)> {
        let mut v: Vec<_> = a.clone().complex_eigenvalues().iter().map(|l| (l.re, l.im)).collect();
        v.sort_by(|x, y| x.partial_cmp(y).unwrap());
        v
    }

    /// DC gain of the rate output with the angle integrator removed: −c A⁻¹ b on the rate subsystem.
    fn rate_dc_gain(g: &ContinuousPlant) -> f64 {
        let n = g.a.nrows();
        let a = g.a.view((1, 1), (n - 1, n - 1)).into_owned();
        let b = g.b.rows(1, n - 1).into_owned();
        let x = a.lu().solve(&b).unwrap();
        -x[(0, 0)]
    }

    #[test]
    fn notes_checks_hold() {
        // NOTES §1 table: eigenvalues and DC rate gains.
        let p = HeliParams::akroheli();
        let r = eig(&roll(&p, 0.0, 0.0).a);
        assert!((r[0].0 + 3.835).abs() < 2e-3 && (r[0].1.abs() - 41.69).abs() < 1e-2, "{r:?}");
        assert!((rate_dc_gain(&roll(&p, 0.0, 0.0)) - 2.514).abs() < 2e-3);
        let q = eig(&pitch(&p, 0.0, 0.0).a);
        assert!((q[0].0 + 3.156).abs() < 2e-3 && (q[0].1.abs() - 13.83).abs() < 1e-2, "{q:?}");
        assert!((rate_dc_gain(&pitch(&p, 0.0, 0.0)) - 2.572).abs() < 2e-3);
        let y = eig(&yaw(&p).a);
        assert!(y.iter().any(|l| (l.0 + 9.720).abs() < 2e-3), "{y:?}");
        assert!((rate_dc_gain(&yaw(&p)) - 6.838).abs() < 2e-3);
        let h = heave(&p);
        let dc = -(h.c.clone() * h.a.clone().lu().solve(&h.b).unwrap())[(0, 0)];
        assert!((dc + 17.0).abs() < 0.02, "{dc}");
    }

    #[test]
    fn lpv_gain_grows_with_speed() {
        let p = HeliParams::akroheli();
        assert!((roll_input_gain_factor(&p, 10.0, -5.0) - 1.6).abs() < 1e-12);
        assert!((pitch_input_gain_factor(&p, -10.0, 2.0) - 1.3).abs() < 1e-12);
        assert_eq!(roll(&p, 20.0, 0.0).b[(2, 0)], p.roll.a_dlat_star * 2.0);
    }

    #[test]
    fn zoh_of_integrator_and_first_order() {
        let d = position().zoh(0.02);
        assert!((d.a[(0, 0)] - 1.0).abs() < 1e-15 && (d.b[(0, 0)] - 0.02).abs() < 1e-15);
        let g = ContinuousPlant { a: DMatrix::from_element(1, 1, -2.0), b: DMatrix::from_element(1, 1, 3.0), c: DMatrix::from_element(1, 1, 1.0) };
        let d = g.zoh(0.1);
        assert!((d.a[(0, 0)] - (-0.2f64).exp()).abs() < 1e-14);
        assert!((d.b[(0, 0)] - 1.5 * (1.0 - (-0.2f64).exp())).abs() < 1e-14);
    }
}
