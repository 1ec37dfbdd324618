//! Numerical Jacobians of the full nonlinear plant about a trim point (central differences on
//! [`crate::model::Model::derivative`], servo dynamics bypassed: inputs are servo positions).
//!
//! Attitude is perturbed minimally: q = q_trim ⊗ exp(δθ/2) with δθ a body-frame rotation vector,
//! so the linear state has 17 entries and no redundant quaternion norm.

use akro_params::HeliParams;
use nalgebra::{Complex, DMatrix};

use crate::config::ModelSwitches;
use crate::math::{cross, q_from_rotvec, q_mul, V3};
use crate::model::{idx, Model, State, N_STATE};
use crate::trim::Trim;

/// Names of the linear states, in order.
pub const STATE_NAMES: [&str; 17] = [
    "pos_n", "pos_e", "pos_d", "vel_n", "vel_e", "vel_d", "dphi_b", "dtheta_b", "dpsi_b", "p", "q", "r", "beta1s",
    "beta1c", "x_yaw1", "x_yaw2", "thrust",
];
/// Names of the inputs, in order.
pub const INPUT_NAMES: [&str; 4] = ["d_lat", "d_lon", "d_col", "d_yaw"];

/// ẋ = A·x + B·u about a trim.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearisation {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub state_names: Vec<&'static str>,
    pub input_names: Vec<&'static str>,
}

impl Linearisation {
    /// Index of a state by name.
    pub fn state(&self, name: &str) -> Option<usize> {
        self.state_names.iter().position(|n| *n == name)
    }

    /// Index of an input by name.
    pub fn input(&self, name: &str) -> Option<usize> {
        self.input_names.iter().position(|n| *n == name)
    }

    /// Eigenvalues of A.
    pub fn eigenvalues(&self) -> Vec<Complex<f64>> {
        self.a.complex_eigenvalues().iter().copied().collect()
    }

    /// Transfer function from input `u` to state `y` at s = jω.
    pub fn frequency_response(&self, y: usize, u: usize, omega_rad_s: f64) -> Complex<f64> {
        let n = self.a.nrows();
        let s = Complex::new(0.0, omega_rad_s);
        let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            let d = if i == j { s } else { Complex::new(0.0, 0.0) };
            d - Complex::new(self.a[(i, j)], 0.0)
        });
        let rhs = DMatrix::<Complex<f64>>::from_fn(n, 1, |i, _| Complex::new(self.b[(i, u)], 0.0));
        match m.lu().solve(&rhs) {
            Some(x) => x[(y, 0)],
            None => Complex::new(f64::NAN, f64::NAN),
        }
    }

    /// Frequency of the largest |G(jω)| from `u` to `y` within [lo, hi] rad/s: a logarithmic scan
    /// refined by golden-section search. Returns (ω, |G|).
    pub fn peak(&self, y: usize, u: usize, lo: f64, hi: f64) -> (f64, f64) {
        let mag = |w: f64| self.frequency_response(y, u, w).norm();
        let n = 400;
        let ratio = (hi / lo).powf(1.0 / n as f64);
        let (mut best, mut best_w) = (0.0, lo);
        let mut w = lo;
        for _ in 0..=n {
            let m = mag(w);
            if m > best {
                best = m;
                best_w = w;
            }
            w *= ratio;
        }
        let (mut a, mut b) = (best_w / ratio, best_w * ratio);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if mag(c) > mag(d) {
                b = d;
            } else {
                a = c;
            }
        }
        let w = 0.5 * (a + b);
        (w, mag(w))
    }
}

/// Inverse right Jacobian of SO(3): δθ̇ = J_r⁻¹(δθ)·ω for q = q0 ⊗ exp(δθ).
fn jr_inv_times(theta: V3, omega: V3) -> V3 {
    let t2 = theta[0] * theta[0] + theta[1] * theta[1] + theta[2] * theta[2];
    let c = if t2 < 1e-8 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    let tw = cross(theta, omega);
    let ttw = cross(theta, tw);
    std::array::from_fn(|i| omega[i] + 0.5 * tw[i] + c * ttw[i])
}

/// Numerical Jacobians of the full nonlinear plant about a trim point.
pub fn linearise(params: &HeliParams, trim: &Trim) -> Linearisation {
    let model = Model::new(params, trim.rho_kg_m3, ModelSwitches { ground: false, ..Default::default() });
    let q0 = [trim.state[6], trim.state[7], trim.state[8], trim.state[9]];
    let u0 = [trim.cmd.d_lat as f64, trim.cmd.d_lon as f64, trim.d_col, trim.cmd.d_yaw as f64];
    let x0: [f64; 17] = std::array::from_fn(|i| match i {
        0..=5 => trim.state[i],
        6..=8 => 0.0,
        _ => trim.state[i + 1],
    });
    let f = |xl: &[f64; 17], u: &[f64; 4]| -> [f64; 17] {
        let mut x: State = [0.0; N_STATE];
        x[..6].copy_from_slice(&xl[..6]);
        let q = q_mul(q0, q_from_rotvec([xl[6], xl[7], xl[8]]));
        x[idx::Q..idx::Q + 4].copy_from_slice(&q);
        x[idx::OMEGA..=idx::THRUST].copy_from_slice(&xl[9..]);
        // About the trim at the nominal rotor speed, held by the ideal governor.
        x[idx::OMEGA_MR] = trim.state[idx::OMEGA_MR];
        let mut vi = trim.inflow_m_s;
        let (dx, _) = model.derivative(&x, u, crate::rotor_speed::Drive::Ideal, [0.0; 3], &mut vi);
        let dth = jr_inv_times([xl[6], xl[7], xl[8]], [x[10], x[11], x[12]]);
        std::array::from_fn(|i| match i {
            0..=5 => dx[i],
            6..=8 => dth[i - 6],
            _ => dx[i + 1],
        })
    };
    let mut a = DMatrix::zeros(17, 17);
    for j in 0..17 {
        let h = 1e-6 * x0[j].abs().max(1.0);
        let (mut xp, mut xm) = (x0, x0);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp, &u0), f(&xm, &u0));
        for i in 0..17 {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let mut b = DMatrix::zeros(17, 4);
    for j in 0..4 {
        let h = 1e-6;
        let (mut up, mut um) = (u0, u0);
        up[j] += h;
        um[j] -= h;
        let (fp, fm) = (f(&x0, &up), f(&x0, &um));
        for i in 0..17 {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    Linearisation { a, b, state_names: STATE_NAMES.to_vec(), input_names: INPUT_NAMES.to_vec() }
}
