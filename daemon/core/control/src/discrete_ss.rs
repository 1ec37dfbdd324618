//! A discrete linear state-space system x[k+1] = a x[k] + b u[k], y[k] = c x[k] + d u[k]:
//! the form every synthesised controller is shipped in.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Errors of building or stepping a [`DiscreteSs`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SsError {
    /// Matrix sizes do not fit together.
    #[error("dimension mismatch: {0}")]
    Dimension(String),
    /// A matrix entry is NaN or infinite.
    #[error("matrix {matrix} has a non-finite entry at ({row}, {col})")]
    NonFinite { matrix: &'static str, row: usize, col: usize },
    /// `step` got the wrong number of inputs.
    #[error("expected {expected} inputs, got {got}")]
    InputLength { expected: usize, got: usize },
    /// `step` got a NaN or infinite input; the state is left unchanged.
    #[error("input {index} is not finite ({value})")]
    NonFiniteInput { index: usize, value: f64 },
    /// The fading factor of `scale_state` is outside [0, 1] or not finite.
    #[error("state scale factor {0} is outside [0, 1]")]
    BadScale(f64),
    /// `a` has a pole clearly outside the unit circle: not a usable controller (integral action
    /// puts a pole at 1, to rounding).
    #[error("a has spectral radius {0:.4} >= 1.001: not a usable discrete controller")]
    Unstable(f64),
}

/// Largest spectral radius accepted by [`DiscreteSs::check_usable`].
pub const MAX_CONTROLLER_SPECTRAL_RADIUS: f64 = 1.001;

/// Discrete state-space system with its state.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteSs {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    x: DVector<f64>,
    /// x[k+1] prepared by [`output`](DiscreteSs::output), committed by [`commit`](DiscreteSs::commit).
    x_next: DVector<f64>,
    /// y[k] of the last [`output`](DiscreteSs::output).
    y: DVector<f64>,
}

fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), SsError> {
    for (j, col) in m.column_iter().enumerate() {
        if let Some(i) = col.iter().position(|v| !v.is_finite()) {
            return Err(SsError::NonFinite { matrix: name, row: i, col: j });
        }
    }
    Ok(())
}

impl DiscreteSs {
    /// Builds the system with zero state; `a` is n×n, `b` n×m, `c` p×n, `d` p×m (n may be 0).
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self, SsError> {
        let n = a.nrows();
        let (p, m) = d.shape();
        if a.ncols() != n {
            return Err(SsError::Dimension(format!("a is {}x{}, must be square", n, a.ncols())));
        }
        if b.shape() != (n, m) {
            return Err(SsError::Dimension(format!("b is {}x{}, expected {n}x{m}", b.nrows(), b.ncols())));
        }
        if c.shape() != (p, n) {
            return Err(SsError::Dimension(format!("c is {}x{}, expected {p}x{n}", c.nrows(), c.ncols())));
        }
        for (name, mat) in [("a", &a), ("b", &b), ("c", &c), ("d", &d)] {
            check_finite(name, mat)?;
        }
        Ok(Self { a, b, c, d, x: DVector::zeros(n), x_next: DVector::zeros(n), y: DVector::zeros(p) })
    }

    /// A static gain y = d u (order 0).
    pub fn gain(d: DMatrix<f64>) -> Result<Self, SsError> {
        let (p, m) = d.shape();
        Self::new(DMatrix::zeros(0, 0), DMatrix::zeros(0, m), DMatrix::zeros(p, 0), d)
    }

    /// Refuses a system whose `a` has a pole clearly outside the unit circle.
    pub fn check_usable(&self) -> Result<(), SsError> {
        let rho = self.spectral_radius();
        if rho >= MAX_CONTROLLER_SPECTRAL_RADIUS {
            return Err(SsError::Unstable(rho));
        }
        Ok(())
    }

    /// y[k] = c x[k] + d u[k] with the current state; x[k+1] is prepared but NOT committed: call
    /// [`commit`](Self::commit) to accept it, or skip it to freeze the state this sample
    /// (conditional anti-windup while the driven servo saturates). Rejects bad inputs without
    /// touching the state; a `commit` after a refused input keeps the state as it is.
    pub fn output(&mut self, u: &[f64]) -> Result<&[f64], SsError> {
        let (p, m, n) = (self.n_outputs(), self.n_inputs(), self.order());
        let bad = if u.len() != m {
            Some(SsError::InputLength { expected: m, got: u.len() })
        } else {
            u.iter().enumerate().find(|(_, v)| !v.is_finite()).map(|(index, &value)| SsError::NonFiniteInput { index, value })
        };
        if let Some(e) = bad {
            self.x_next.copy_from(&self.x);
            return Err(e);
        }
        for i in 0..p {
            let mut acc = 0.0;
            for j in 0..n {
                acc += self.c[(i, j)] * self.x[j];
            }
            for (j, uj) in u.iter().enumerate() {
                acc += self.d[(i, j)] * uj;
            }
            self.y[i] = acc;
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += self.a[(i, j)] * self.x[j];
            }
            for (j, uj) in u.iter().enumerate() {
                acc += self.b[(i, j)] * uj;
            }
            self.x_next[i] = acc;
        }
        Ok(self.y.as_slice())
    }

    /// Accepts the state update prepared by the last [`output`](Self::output).
    pub fn commit(&mut self) {
        std::mem::swap(&mut self.x, &mut self.x_next);
    }

    /// One sample: returns y[k] = c x[k] + d u[k] and advances x. Rejects bad inputs without
    /// touching the state.
    pub fn step(&mut self, u: &[f64]) -> Result<Vec<f64>, SsError> {
        let mut y = vec![0.0; self.n_outputs()];
        self.step_into(u, &mut y)?;
        Ok(y)
    }

    /// As [`step`](Self::step), writing the outputs into `y` (no allocation).
    pub fn step_into(&mut self, u: &[f64], y: &mut [f64]) -> Result<(), SsError> {
        let p = self.n_outputs();
        if y.len() != p {
            return Err(SsError::Dimension(format!("output slice has {} entries, expected {p}", y.len())));
        }
        y.copy_from_slice(self.output(u)?);
        self.commit();
        Ok(())
    }

    /// Zeroes the state.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.x_next.fill(0.0);
    }

    /// Multiplies the state by `f` ∈ [0, 1]: fading of controller states before and after
    /// aerobatic maneuvers (thesis 7.3).
    pub fn scale_state(&mut self, f: f64) -> Result<(), SsError> {
        if !(0.0..=1.0).contains(&f) {
            return Err(SsError::BadScale(f));
        }
        self.x *= f;
        Ok(())
    }

    pub fn n_inputs(&self) -> usize {
        self.d.ncols()
    }
    pub fn n_outputs(&self) -> usize {
        self.d.nrows()
    }
    pub fn order(&self) -> usize {
        self.a.nrows()
    }
    pub fn state(&self) -> &DVector<f64> {
        &self.x
    }
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }

    /// DC gain c (I − a)⁻¹ b + d, when I − a is invertible (no integrator).
    pub fn dc_gain(&self) -> Option<DMatrix<f64>> {
        self.gain_at(1.0)
    }

    /// Gain at the Nyquist frequency (z = −1): c (−I − a)⁻¹ b + d — the sign of the fast response.
    pub fn nyquist_gain(&self) -> Option<DMatrix<f64>> {
        self.gain_at(-1.0)
    }

    /// c (z I − a)⁻¹ b + d at a real z.
    fn gain_at(&self, z: f64) -> Option<DMatrix<f64>> {
        let n = self.order();
        if n == 0 {
            return Some(self.d.clone());
        }
        let m = DMatrix::identity(n, n) * z - &self.a;
        m.try_inverse().map(|inv| &self.c * inv * &self.b + &self.d)
    }

    /// Largest eigenvalue modulus of `a` (0 for a static gain).
    pub fn spectral_radius(&self) -> f64 {
        spectral_radius(&self.a)
    }
}

/// Largest eigenvalue modulus of a square matrix (0 for an empty one).
pub fn spectral_radius(a: &DMatrix<f64>) -> f64 {
    if a.nrows() == 0 {
        return 0.0;
    }
    a.clone().complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first_order() -> DiscreteSs {
        // x+ = 0.5 x + u, y = 2 x + 0.1 u
        DiscreteSs::new(
            DMatrix::from_element(1, 1, 0.5),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 2.0),
            DMatrix::from_element(1, 1, 0.1),
        )
        .unwrap()
    }

    #[test]
    fn steps_the_recursion() {
        let mut s = first_order();
        assert_eq!(s.step(&[1.0]).unwrap(), vec![0.1]); // x0 = 0
        assert_eq!(s.step(&[1.0]).unwrap(), vec![2.1]); // x1 = 1
        assert_eq!(s.step(&[0.0]).unwrap(), vec![3.0]); // x2 = 1.5
        assert_eq!(s.state()[0], 0.75);
    }

    #[test]
    fn fading_and_reset() {
        let mut s = first_order();
        s.step(&[1.0]).unwrap();
        s.scale_state(0.5).unwrap();
        assert_eq!(s.state()[0], 0.5);
        assert_eq!(s.scale_state(1.5), Err(SsError::BadScale(1.5)));
        assert!(s.scale_state(f64::NAN).is_err());
        s.reset();
        assert_eq!(s.state()[0], 0.0);
    }

    #[test]
    fn bad_inputs_leave_state_alone() {
        let mut s = first_order();
        s.step(&[1.0]).unwrap();
        assert!(matches!(s.step(&[f64::NAN]), Err(SsError::NonFiniteInput { index: 0, .. })));
        assert!(matches!(s.step(&[1.0, 2.0]), Err(SsError::InputLength { expected: 1, got: 2 })));
        assert!(matches!(s.step(&[f64::INFINITY]), Err(SsError::NonFiniteInput { index: 0, .. })));
        assert_eq!(s.state()[0], 1.0);
    }

    #[test]
    fn rejects_bad_matrices() {
        let z = |r, c| DMatrix::<f64>::zeros(r, c);
        assert!(matches!(DiscreteSs::new(z(2, 2), z(2, 1), z(1, 3), z(1, 1)), Err(SsError::Dimension(_))));
        let mut a = z(2, 2);
        a[(1, 0)] = f64::NAN;
        assert_eq!(DiscreteSs::new(a, z(2, 1), z(1, 2), z(1, 1)), Err(SsError::NonFinite { matrix: "a", row: 1, col: 0 }));
        // static gain (order 0)
        let mut g = DiscreteSs::new(z(0, 0), z(0, 2), z(1, 0), DMatrix::from_row_slice(1, 2, &[1.0, -2.0])).unwrap();
        assert_eq!(g.step(&[1.0, 1.0]).unwrap(), vec![-1.0]);
        assert_eq!(g.spectral_radius(), 0.0);
    }

    #[test]
    fn spectral_radius_of_rotation() {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, -0.9, 0.9, 0.0]);
        assert!((spectral_radius(&a) - 0.9).abs() < 1e-12);
    }

    /// y = kp e + ki Ts Σ e (forward Euler integrator).
    fn pi(kp: f64, ki: f64, ts: f64) -> DiscreteSs {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        DiscreteSs::new(one(1.0), one(ts), one(ki), one(kp)).unwrap()
    }

    #[test]
    fn output_then_commit_is_step_and_skipping_commit_freezes_the_state() {
        let (mut a, mut b) = (pi(2.0, 0.5, 0.02), pi(2.0, 0.5, 0.02));
        for k in 0..50 {
            let e = [1.0 + 0.01 * k as f64];
            let ya = a.step(&e).unwrap()[0];
            let yb = b.output(&e).unwrap()[0];
            b.commit();
            assert_eq!(ya.to_bits(), yb.to_bits());
        }
        // after 50 samples of 1: kp + ki Ts 49 (the state before the last update)
        let mut c = pi(2.0, 0.5, 0.02);
        let y = (0..50).map(|_| c.step(&[1.0]).unwrap()[0]).last().unwrap();
        assert!((y - (2.0 + 0.5 * 0.02 * 49.0)).abs() < 1e-12, "{y}");
        // anti-windup: outputs without commits leave the integrator where it was
        let mut c = pi(0.0, 1.0, 0.02);
        for _ in 0..100 {
            c.output(&[1.0]).unwrap();
        }
        assert_eq!(c.state()[0], 0.0);
        c.output(&[1.0]).unwrap();
        c.commit();
        assert!((c.state()[0] - 0.02).abs() < 1e-15);
        assert!(c.output(&[f64::NAN]).is_err());
        assert!((c.state()[0] - 0.02).abs() < 1e-15, "a refused input leaves the state alone");
        c.commit();
        assert!((c.state()[0] - 0.02).abs() < 1e-15, "nor does a commit after it");
    }

    #[test]
    fn static_gain_dc_and_nyquist_gains_and_stability_check() {
        let one = |v: f64| DMatrix::from_element(1, 1, v);
        let c = DiscreteSs::new(one(0.5), one(1.0), one(1.0), one(0.0)).unwrap();
        assert!((c.dc_gain().unwrap()[(0, 0)] - 2.0).abs() < 1e-12);
        assert!((c.nyquist_gain().unwrap()[(0, 0)] + 1.0 / 1.5).abs() < 1e-12);
        assert!(c.check_usable().is_ok());
        let mut g = DiscreteSs::gain(DMatrix::from_row_slice(1, 2, &[3.0, -1.0])).unwrap();
        assert_eq!((g.n_inputs(), g.order()), (2, 0));
        assert_eq!(g.output(&[1.0, 2.0]).unwrap(), &[1.0]);
        assert!(pi(1.0, 1.0, 0.02).check_usable().is_ok(), "an integrator (pole at 1) is usable");
        let bad = DiscreteSs::new(one(1.5), one(1.0), one(1.0), one(0.0)).unwrap();
        assert!(matches!(bad.check_usable(), Err(SsError::Unstable(r)) if (r - 1.5).abs() < 1e-12));
    }
}
