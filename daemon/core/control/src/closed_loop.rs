//! The sampled closed loop of a controller with its design plant: e = E·r − y (reference on the
//! first error channel), u = controller(e), plant ZOH-sampled. Used to check stability and to
//! reproduce the step response the synthesis tool predicts.

use nalgebra::{DMatrix, DVector};

use crate::discrete_ss::{spectral_radius, DiscreteSs, SsError};
use crate::plants::DiscretePlant;

/// Closed-loop state matrix on [x_plant, x_ctrl]:
/// [[Ap − Bp·Dc·Cp, Bp·Cc], [−Bc·Cp, Ac]].
pub fn closed_loop_matrix(plant: &DiscretePlant, ctrl: &DiscreteSs) -> DMatrix<f64> {
    let (np, nc) = (plant.a.nrows(), ctrl.order());
    let mut m = DMatrix::zeros(np + nc, np + nc);
    let bd = &plant.b * ctrl.d();
    m.view_mut((0, 0), (np, np)).copy_from(&(&plant.a - &bd * &plant.c));
    m.view_mut((0, np), (np, nc)).copy_from(&(&plant.b * ctrl.c()));
    m.view_mut((np, 0), (nc, np)).copy_from(&(-(ctrl.b() * &plant.c)));
    m.view_mut((np, np), (nc, nc)).copy_from(ctrl.a());
    m
}

/// Largest closed-loop eigenvalue modulus (< 1: stable).
pub fn closed_loop_spectral_radius(plant: &DiscretePlant, ctrl: &DiscreteSs) -> f64 {
    spectral_radius(&closed_loop_matrix(plant, ctrl))
}

/// Response of the first plant output to a unit step of the first reference, sampled before
/// each update, for `n` samples; the controller's state is reset first.
pub fn step_response(plant: &DiscretePlant, ctrl: &mut DiscreteSs, n: usize) -> Result<Vec<f64>, SsError> {
    ctrl.reset();
    let ny = plant.c.nrows();
    let mut x = DVector::zeros(plant.a.nrows());
    let mut e = vec![0.0; ny];
    let mut u = vec![0.0; ctrl.n_outputs()];
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let y = &plant.c * &x;
        out.push(y[0]);
        for i in 0..ny {
            e[i] = if i == 0 { 1.0 } else { 0.0 } - y[i];
        }
        ctrl.step_into(&e, &mut u)?;
        x = &plant.a * &x + &plant.b * DVector::from_column_slice(&u);
    }
    Ok(out)
}

/// Rise time 10–90 % of `y_final` with linear interpolation between samples (NaN if not reached).
pub fn rise_time_s(y: &[f64], y_final: f64, dt_s: f64) -> f64 {
    let crossing = |level: f64| -> f64 {
        for k in 1..y.len() {
            if (y[k] - level) * y_final.signum() >= 0.0 {
                let f = (level - y[k - 1]) / (y[k] - y[k - 1]);
                return (k as f64 - 1.0 + f) * dt_s;
            }
        }
        f64::NAN
    };
    crossing(0.9 * y_final) - crossing(0.1 * y_final)
}

/// Overshoot in % of `y_final` (0 when the response stays below it).
pub fn overshoot_pct(y: &[f64], y_final: f64) -> f64 {
    let max = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    ((max - y_final) / y_final.abs() * 100.0).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plants::ContinuousPlant;

    #[test]
    fn rise_time_of_first_order_lag_is_tau_ln9() {
        let (tau, dt) = (0.5, 0.001);
        let y: Vec<f64> = (0..5000).map(|k| 1.0 - (-(k as f64) * dt / tau).exp()).collect();
        assert!((rise_time_s(&y, 1.0, dt) - tau * 9f64.ln()).abs() < 1e-6);
        assert_eq!(overshoot_pct(&y, 1.0), 0.0);
        assert!((overshoot_pct(&[0.0, 1.2, 1.0], 1.0) - 20.0).abs() < 1e-12);
        assert!(rise_time_s(&[0.0, 0.05], 1.0, dt).is_nan());
    }

    #[test]
    fn proportional_loop_on_an_integrator() {
        // x+ = x + dt·u, u = k·(1 − x): closed-loop pole 1 − k·dt, step y[k] = 1 − (1 − k·dt)^k
        let plant = ContinuousPlant { a: DMatrix::zeros(1, 1), b: DMatrix::from_element(1, 1, 1.0), c: DMatrix::from_element(1, 1, 1.0) }.zoh(0.1);
        let z = |r, c| DMatrix::<f64>::zeros(r, c);
        let mut k = DiscreteSs::new(z(0, 0), z(0, 1), z(1, 0), DMatrix::from_element(1, 1, 2.0)).unwrap();
        assert!((closed_loop_spectral_radius(&plant, &k) - 0.8).abs() < 1e-12);
        let y = step_response(&plant, &mut k, 10).unwrap();
        for (i, yi) in y.iter().enumerate() {
            assert!((yi - (1.0 - 0.8f64.powi(i as i32))).abs() < 1e-12);
        }
    }
}
