//! Discrete state-space controller runner with conditional anti-windup and state fading.
//!
//! The synthesised controllers (akro-control, from tools/synth) are plain (A, B, C, D) at the
//! control rate. This runner evaluates them without allocation and adds what the flight core needs
//! around them: freezing the state while the servo it drives saturates (anti-windup), and scaling
//! the state (fading of the guidance controllers around aerobatics, thesis 7.3).

use nalgebra::{DMatrix, DVector};

/// Why a controller's matrices are unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LtiError {
    #[error("matrix dimensions inconsistent: {0}")]
    Dimensions(String),
    #[error("non-finite coefficient in {0}")]
    NonFinite(&'static str),
    #[error("A has spectral radius {0:.4} >= 1.001: not a usable discrete controller")]
    Unstable(f64),
}

/// x[k+1] = A x[k] + B e[k];  y[k] = C x[k] + D e[k].
#[derive(Debug, Clone)]
pub struct Lti {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    x: DVector<f64>,
    x_next: DVector<f64>,
    e: DVector<f64>,
    y: DVector<f64>,
}

impl Lti {
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> Result<Self, LtiError> {
        let n = a.nrows();
        if a.ncols() != n || b.nrows() != n || c.ncols() != n || d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(LtiError::Dimensions(format!(
                "A {}x{}, B {}x{}, C {}x{}, D {}x{}",
                a.nrows(),
                a.ncols(),
                b.nrows(),
                b.ncols(),
                c.nrows(),
                c.ncols(),
                d.nrows(),
                d.ncols()
            )));
        }
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if m.iter().any(|v| !v.is_finite()) {
                return Err(LtiError::NonFinite(name));
            }
        }
        // Controllers with integral action have a pole at 1 (to rounding); anything clearly outside
        // the unit circle is garbage.
        if n > 0 {
            let rho = a.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
            if rho >= 1.001 {
                return Err(LtiError::Unstable(rho));
            }
        }
        let (ni, no) = (b.ncols(), c.nrows());
        Ok(Self {
            x: DVector::zeros(n),
            x_next: DVector::zeros(n),
            e: DVector::zeros(ni),
            y: DVector::zeros(no),
            a,
            b,
            c,
            d,
        })
    }

    /// A static gain y = D e (order 0).
    pub fn gain(d: DMatrix<f64>) -> Self {
        let (no, ni) = d.shape();
        Self::new(DMatrix::zeros(0, 0), DMatrix::zeros(0, ni), DMatrix::zeros(no, 0), d).expect("static gain is consistent")
    }

    pub fn n_inputs(&self) -> usize {
        self.b.ncols()
    }
    pub fn n_outputs(&self) -> usize {
        self.c.nrows()
    }
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Output for input `e` with the current state; the next state is prepared but not committed.
    /// Call [`Lti::commit`] (normal) or skip it (anti-windup: state frozen this tick).
    pub fn output(&mut self, e: &[f64]) -> &[f64] {
        debug_assert_eq!(e.len(), self.n_inputs());
        self.e.as_mut_slice().copy_from_slice(e);
        self.y.gemv(1.0, &self.c, &self.x, 0.0);
        self.y.gemv(1.0, &self.d, &self.e, 1.0);
        self.x_next.gemv(1.0, &self.a, &self.x, 0.0);
        self.x_next.gemv(1.0, &self.b, &self.e, 1.0);
        self.y.as_slice()
    }

    /// Accept the state update prepared by the last [`Lti::output`].
    pub fn commit(&mut self) {
        std::mem::swap(&mut self.x, &mut self.x_next);
    }

    /// Output and commit in one (no anti-windup).
    pub fn step(&mut self, e: &[f64]) -> &[f64] {
        self.output(e);
        self.commit();
        self.y.as_slice()
    }

    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.x_next.fill(0.0);
    }

    /// Multiply the state by `f` (fading of controller states, thesis 7.3).
    pub fn scale_state(&mut self, f: f64) {
        self.x *= f;
    }

    pub fn state(&self) -> &[f64] {
        self.x.as_slice()
    }

    /// DC gain C (I − A)⁻¹ B + D, when I − A is invertible (no integrator).
    pub fn dc_gain(&self) -> Option<DMatrix<f64>> {
        let n = self.order();
        if n == 0 {
            return Some(self.d.clone());
        }
        let m = DMatrix::identity(n, n) - &self.a;
        m.try_inverse().map(|inv| &self.c * inv * &self.b + &self.d)
    }

    /// Gain at the Nyquist frequency (z = −1): C (−I − A)⁻¹ B + D — sign of the fast response.
    pub fn nyquist_gain(&self) -> Option<DMatrix<f64>> {
        let n = self.order();
        if n == 0 {
            return Some(self.d.clone());
        }
        let m = -DMatrix::identity(n, n) - &self.a;
        m.try_inverse().map(|inv| &self.c * inv * &self.b + &self.d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Discrete integrator y = Ts Σ e (forward Euler) plus proportional part.
    fn pi(kp: f64, ki: f64, ts: f64) -> Lti {
        Lti::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, ts),
            DMatrix::from_element(1, 1, ki),
            DMatrix::from_element(1, 1, kp),
        )
        .unwrap()
    }

    #[test]
    fn pi_controller_integrates() {
        let mut c = pi(2.0, 0.5, 0.02);
        let mut y = 0.0;
        for _ in 0..50 {
            y = c.step(&[1.0])[0];
        }
        // after 50 samples: kp + ki * Ts * 49 (state before the last update)
        assert!((y - (2.0 + 0.5 * 0.02 * 49.0)).abs() < 1e-12, "{y}");
    }

    #[test]
    fn frozen_state_does_not_wind_up() {
        let mut c = pi(0.0, 1.0, 0.02);
        for _ in 0..100 {
            c.output(&[1.0]);
        }
        assert_eq!(c.state()[0], 0.0);
        c.step(&[1.0]);
        assert!((c.state()[0] - 0.02).abs() < 1e-15);
        c.scale_state(0.5);
        assert!((c.state()[0] - 0.01).abs() < 1e-15);
        c.reset();
        assert_eq!(c.state()[0], 0.0);
    }

    #[test]
    fn garbage_is_rejected() {
        let one = || DMatrix::from_element(1, 1, 1.0);
        assert!(matches!(
            Lti::new(DMatrix::from_element(1, 1, 1.5), one(), one(), one()),
            Err(LtiError::Unstable(_))
        ));
        assert!(matches!(
            Lti::new(DMatrix::from_element(1, 1, f64::NAN), one(), one(), one()),
            Err(LtiError::NonFinite("A"))
        ));
        assert!(matches!(
            Lti::new(one(), DMatrix::zeros(2, 1), one(), one()),
            Err(LtiError::Dimensions(_))
        ));
    }

    #[test]
    fn gains() {
        let c = Lti::new(
            DMatrix::from_element(1, 1, 0.5),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.0),
        )
        .unwrap();
        assert!((c.dc_gain().unwrap()[(0, 0)] - 2.0).abs() < 1e-12);
        assert!((c.nyquist_gain().unwrap()[(0, 0)] + 1.0 / 1.5).abs() < 1e-12);
        assert_eq!(Lti::gain(DMatrix::from_element(1, 2, 3.0)).n_inputs(), 2);
    }
}
