//! Scalar measurement update in Joseph form, innovation gating, covariance hygiene.

use crate::state::{Cov, ErrVec, N};

/// Smallest variance kept on the diagonal (guards against numerical collapse).
pub const MIN_VAR: f64 = 1e-14;

/// One scalar measurement: z = h·δx + noise, with innovation ν (measurement − prediction).
#[derive(Debug, Clone, Copy)]
pub struct Scalar {
    pub h: ErrVec,
    pub innov: f64,
    pub r: f64,
}

impl Scalar {
    /// Innovation variance S = h P hᵀ + R.
    pub fn innov_var(&self, p: &Cov) -> f64 {
        mul_sparse(p, &self.h).dot(&self.h) + self.r
    }
}

/// M·h for a measurement row h with few non-zeros (the Jacobians touch 1–7 states).
fn mul_sparse(m: &Cov, h: &ErrVec) -> ErrVec {
    let mut out = ErrVec::zeros();
    for j in 0..N {
        if h[j] != 0.0 {
            out.axpy(h[j], &m.column(j), 1.0);
        }
    }
    out
}

/// Gate test of a measurement vector: all components must satisfy ν²/(gate²·S) ≤ 1.
/// Returns (max test ratio, max |ν|/√S, the S of each component).
pub fn gate<const M: usize>(p: &Cov, meas: &[Scalar; M], gate_sigma: f64) -> (f64, f64, [f64; M]) {
    let mut s = [0.0; M];
    let mut test = 0.0f64;
    let mut ratio = 0.0f64;
    for (i, m) in meas.iter().enumerate() {
        s[i] = m.innov_var(p);
        let t = m.innov * m.innov / (gate_sigma * gate_sigma * s[i]);
        // NaN compares false: make it fail the gate explicitly.
        test = if t.is_finite() { test.max(t) } else { f64::INFINITY };
        ratio = ratio.max(m.innov.abs() / s[i].sqrt());
    }
    (test, ratio, s)
}

/// Sequential scalar update. `dx` accumulates the error estimate of the current measurement
/// group (injected by the caller afterwards); the residual is ν − h·δx.
///
/// Joseph form P⁺ = (I − K h) P (I − K h)ᵀ + K R Kᵀ, evaluated in O(n²) by associativity:
/// M = P − K (hP), P⁺ = M − (M hᵀ) Kᵀ + R K Kᵀ. It stays symmetric positive semi-definite
/// for any gain, not just the optimal one.
pub fn joseph_update(p: &mut Cov, dx: &mut ErrVec, m: &Scalar) -> Result<(), ()> {
    let u = mul_sparse(p, &m.h);
    let s = u.dot(&m.h) + m.r;
    if !(s.is_finite() && s > 0.0 && m.r >= 0.0) {
        return Err(());
    }
    let k = u / s;
    let residual = m.innov - m.h.dot(dx);
    if !residual.is_finite() {
        return Err(());
    }
    // M = (I − K h) P = P − K uᵀ (in place) ...
    let mut pn = *p;
    for j in 0..N {
        for i in 0..N {
            pn[(i, j)] -= k[i] * u[j];
        }
    }
    // ... P⁺ = M (I − K h)ᵀ + K R Kᵀ = M + (R K − M hᵀ) Kᵀ.
    let c = k * m.r - mul_sparse(&pn, &m.h);
    if !(c.iter().all(|v| v.is_finite()) && k.iter().all(|v| v.is_finite())) {
        return Err(());
    }
    for j in 0..N {
        for i in 0..N {
            pn[(i, j)] += c[i] * k[j];
        }
    }
    symmetrise(&mut pn);
    *p = pn;
    *dx += k * residual;
    Ok(())
}

/// P ← (P + Pᵀ)/2.
pub fn symmetrise(p: &mut Cov) {
    for i in 0..N {
        for j in (i + 1)..N {
            let a = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = a;
            p[(j, i)] = a;
        }
    }
}

/// Repairs a covariance that lost positivity on its diagonal or has |ρ| > 1 correlations:
/// returns true if a repair was needed.
pub fn repair(p: &mut Cov, max_var: &ErrVec) -> bool {
    let mut repaired = false;
    for i in 0..N {
        let v = p[(i, i)];
        if !v.is_finite() || v < MIN_VAR {
            // Decouple the state and give it a small positive variance.
            for j in 0..N {
                p[(i, j)] = 0.0;
                p[(j, i)] = 0.0;
            }
            p[(i, i)] = if v.is_finite() { MIN_VAR.max(v.abs()) } else { max_var[i] };
            repaired = true;
        } else if v > max_var[i] {
            // Cap runaway variances (e.g. long dead reckoning) by scaling the row/column.
            let f = (max_var[i] / v).sqrt();
            for j in 0..N {
                p[(i, j)] *= f;
                p[(j, i)] *= f;
            }
        }
    }
    for i in 0..N {
        for j in (i + 1)..N {
            // |ρ| ≤ 1 ⇔ P_ij² ≤ P_ii·P_jj (no square root in the common case).
            if !(p[(i, j)] * p[(i, j)] <= p[(i, i)] * p[(j, j)]) {
                let lim = (p[(i, i)] * p[(j, j)]).sqrt();
                let c = p[(i, j)].clamp(-lim, lim);
                let c = if c.is_finite() { c } else { 0.0 };
                p[(i, j)] = c;
                p[(j, i)] = c;
                repaired = true;
            }
        }
    }
    repaired
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::POS;

    fn meas(i: usize, innov: f64, r: f64) -> Scalar {
        let mut h = ErrVec::zeros();
        h[i] = 1.0;
        Scalar { h, innov, r }
    }

    #[test]
    fn scalar_update_matches_the_textbook_kalman_gain() {
        // Prior σ² = 4, measurement σ² = 1, innovation 5: K = 0.8, δx = 4, P⁺ = 0.8.
        let mut p = Cov::identity() * 4.0;
        let mut dx = ErrVec::zeros();
        joseph_update(&mut p, &mut dx, &meas(POS, 5.0, 1.0)).unwrap();
        assert!((dx[POS] - 4.0).abs() < 1e-12);
        assert!((p[(POS, POS)] - 0.8).abs() < 1e-12);
        assert!((p[(1, 1)] - 4.0).abs() < 1e-12);
    }

    #[test]
    fn correlated_states_are_corrected_through_the_cross_covariance() {
        let mut p = Cov::identity();
        p[(0, 1)] = 0.5;
        p[(1, 0)] = 0.5;
        let mut dx = ErrVec::zeros();
        joseph_update(&mut p, &mut dx, &meas(0, 2.0, 1.0)).unwrap();
        // K = [0.5, 0.25]: δx1 = 0.5, P11 = 1 − 0.25·0.5 = 0.875.
        assert!((dx[1] - 0.5).abs() < 1e-12 && (p[(1, 1)] - 0.875).abs() < 1e-12);
        assert_eq!(p[(0, 1)], p[(1, 0)]);
    }

    #[test]
    fn gate_rejects_five_sigma_and_nan() {
        let p = Cov::identity() * 0.5;
        let (t, r, s) = gate(&p, &[meas(0, 4.9, 0.5)], 5.0);
        assert!(t < 1.0 && (r - 4.9).abs() < 1e-12 && (s[0] - 1.0).abs() < 1e-12);
        let (t, _, _) = gate(&p, &[meas(0, 5.1, 0.5)], 5.0);
        assert!(t > 1.0);
        let (t, _, _) = gate(&p, &[meas(0, f64::NAN, 0.5)], 5.0);
        assert!(t.is_infinite());
    }

    #[test]
    fn bad_updates_are_refused_and_leave_p_untouched() {
        let mut p = Cov::identity();
        let mut dx = ErrVec::zeros();
        assert!(joseph_update(&mut p, &mut dx, &meas(0, f64::INFINITY, 1.0)).is_err());
        assert!(joseph_update(&mut p, &mut dx, &meas(0, 1.0, -2.0)).is_err());
        assert_eq!(p, Cov::identity());
        assert_eq!(dx, ErrVec::zeros());
    }

    #[test]
    fn repair_fixes_negative_variances_and_bad_correlations() {
        let mut p = Cov::identity();
        p[(3, 3)] = -1.0;
        p[(0, 1)] = 2.0;
        p[(1, 0)] = 2.0;
        let max = ErrVec::repeat(100.0);
        assert!(repair(&mut p, &max));
        assert!(p[(3, 3)] > 0.0 && p[(0, 1)] <= 1.0);
        assert!(p.symmetric_eigenvalues().iter().all(|&e| e >= -1e-12));
    }
}
