//! Cubic smoothing spline over the six nodes k−2..k+3 (eq. 6.22), evaluated on [k, k+1].
//!
//! For unit node spacing the smoothing spline (minimise Σ(y_i − g_i)² + λ∫g''², Reinsch's
//! formulation with natural ends) is linear in the node values, so the coefficients
//! a_k, b_k, c_k, d_k of y_k(s) = a + b s + c s² + d s³ are a fixed 4×6 matrix times the six
//! node values; the matrix is computed once.

use nalgebra::{DMatrix, SMatrix};

/// Number of nodes in the window (k−2..k+3).
pub const WINDOW: usize = 6;

/// Precomputed smoothing-spline operator for the middle interval of a 6-node window.
#[derive(Debug, Clone)]
pub struct SmoothingSpline {
    /// Rows: a, b, c, d; columns: nodes k−2..k+3.
    coef: SMatrix<f64, 4, WINDOW>,
    pub lambda: f64,
}

impl SmoothingSpline {
    /// Operator with smoothing weight λ ≥ 0 (λ = 0: natural interpolating spline).
    pub fn new(lambda: f64) -> Self {
        let n = WINDOW;
        let m = n - 2;
        let mut q = DMatrix::<f64>::zeros(n, m);
        let mut r = DMatrix::<f64>::zeros(m, m);
        for j in 0..m {
            // Interior knot j+1 (unit spacing).
            q[(j, j)] = 1.0;
            q[(j + 1, j)] = -2.0;
            q[(j + 2, j)] = 1.0;
            r[(j, j)] = 2.0 / 3.0;
            if j + 1 < m {
                r[(j, j + 1)] = 1.0 / 6.0;
                r[(j + 1, j)] = 1.0 / 6.0;
            }
        }
        let r_inv = r.try_inverse().expect("R is diagonally dominant");
        let k = &q * &r_inv * q.transpose();
        let s = (DMatrix::<f64>::identity(n, n) + k * lambda).try_inverse().expect("SPD");
        // Second derivatives at the interior knots: γ = R⁻¹ Qᵀ g.
        let gam_int = &r_inv * q.transpose() * &s;
        let mut gam = DMatrix::<f64>::zeros(n, n);
        for j in 0..m {
            for c in 0..n {
                gam[(j + 1, c)] = gam_int[(j, c)];
            }
        }
        let mut coef = SMatrix::<f64, 4, WINDOW>::zeros();
        for c in 0..n {
            let (g2, g3) = (s[(2, c)], s[(3, c)]);
            let (y2, y3) = (gam[(2, c)], gam[(3, c)]);
            coef[(0, c)] = g2;
            coef[(1, c)] = g3 - g2 - y3 / 6.0 - y2 / 3.0;
            coef[(2, c)] = y2 / 2.0;
            coef[(3, c)] = (y3 - y2) / 6.0;
        }
        Self { coef, lambda }
    }

    /// Coefficients [a, b, c, d] from the six node values.
    #[inline]
    pub fn coefficients(&self, y: &[f64; WINDOW]) -> [f64; 4] {
        let mut out = [0.0; 4];
        for (r, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (c, yc) in y.iter().enumerate() {
                acc += self.coef[(r, c)] * yc;
            }
            *o = acc;
        }
        out
    }
}

/// y(s) of eq. 6.22.
#[inline]
pub fn eval(c: &[f64; 4], s: f64) -> f64 {
    c[0] + s * (c[1] + s * (c[2] + s * c[3]))
}

/// dy/ds.
#[cfg(test)]
#[inline]
pub fn eval_ds(c: &[f64; 4], s: f64) -> f64 {
    c[1] + s * (2.0 * c[2] + 3.0 * s * c[3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_lines_and_interpolates_without_smoothing() {
        for &lam in &[0.0, 0.05, 1.0] {
            let sp = SmoothingSpline::new(lam);
            let y = [1.0, 3.0, 5.0, 7.0, 9.0, 11.0];
            let c = sp.coefficients(&y);
            assert!((eval(&c, 0.0) - 5.0).abs() < 1e-12 && (eval(&c, 0.5) - 6.0).abs() < 1e-12);
            assert!((eval_ds(&c, 0.3) - 2.0).abs() < 1e-12);
        }
        let sp = SmoothingSpline::new(0.0);
        let y = [0.0, 1.0, -1.0, 2.0, 0.5, 0.0];
        let c = sp.coefficients(&y);
        assert!((eval(&c, 0.0) + 1.0).abs() < 1e-12 && (eval(&c, 1.0) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn smoothing_shrinks_a_spike() {
        let y = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let a0 = eval(&SmoothingSpline::new(0.0).coefficients(&y), 0.0);
        let a1 = eval(&SmoothingSpline::new(0.2).coefficients(&y), 0.0);
        assert!(a0 > a1 && a1 > 0.0, "{a0} {a1}");
    }
}
