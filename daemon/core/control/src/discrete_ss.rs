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
}

/// Discrete state-space system with its state.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteSs {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    x: DVector<f64>,
    x_next: DVector<f64>,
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
        Ok(Self { a, b, c, d, x: DVector::zeros(n), x_next: DVector::zeros(n) })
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
        let (p, m, n) = (self.n_outputs(), self.n_inputs(), self.order());
        if u.len() != m {
            return Err(SsError::InputLength { expected: m, got: u.len() });
        }
        if y.len() != p {
            return Err(SsError::Dimension(format!("output slice has {} entries, expected {p}", y.len())));
        }
        if let Some((index, &value)) = u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SsError::NonFiniteInput { index, value });
        }
        for (i, yi) in y.iter_mut().enumerate() {
            let mut acc = 0.0;
            for j in 0..n {
                acc += self.c[(i, j)] * self.x[j];
            }
            for (j, uj) in u.iter().enumerate() {
                acc += self.d[(i, j)] * uj;
            }
            *yi = acc;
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
        std::mem::swap(&mut self.x, &mut self.x_next);
        Ok(())
    }

    /// Zeroes the state.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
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
}
