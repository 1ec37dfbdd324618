//! Strapdown propagation of the nominal state and of the error covariance at the IMU rate.

use crate::state::{skew, Cov, Nominal, ATT, BA, BAROB, BG, GPSB, N, POS, VEL};
use akro_params::G_M_S2;
use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};

/// What one propagation step produced (for the covariance and the delayed-state buffer).
#[derive(Debug, Clone, Copy)]
pub struct Increment {
    pub dp_ned_m: Vector3<f64>,
    pub dv_ned_m_s: Vector3<f64>,
    /// Specific force rotated into NED with the mid-interval attitude [m/s²].
    pub f_ned_m_s2: Vector3<f64>,
    /// R_EB at mid-interval.
    pub r_mid: Matrix3<f64>,
}

/// Integrates one IMU interval. `omega_b` and `f_b` are bias-corrected interval means.
pub fn propagate_nominal(x: &mut Nominal, omega_b: &Vector3<f64>, f_b: &Vector3<f64>, dt: f64) -> Increment {
    let half = UnitQuaternion::from_scaled_axis(omega_b * (0.5 * dt));
    // Mean specific force of the interval, rotated with the mid-interval attitude (2nd order).
    let r_mid = (x.q_eb * half).to_rotation_matrix().into_inner();
    let f_ned = r_mid * f_b;
    let a_ned = f_ned + Vector3::new(0.0, 0.0, G_M_S2);
    let dv = a_ned * dt;
    let dp = x.vel_ned_m_s * dt + a_ned * (0.5 * dt * dt);
    x.pos_ned_m += dp;
    x.vel_ned_m_s += dv;
    x.q_eb = x.q_eb * half * half;
    x.q_eb.renormalize();
    Increment { dp_ned_m: dp, dv_ned_m_s: dv, f_ned_m_s2: f_ned, r_mid }
}

/// Process noise of one step (variances added to P).
#[derive(Debug, Clone, Copy)]
pub struct StepNoise {
    /// Velocity variance per axis [m²/s²] (isotropic).
    pub vel: f64,
    /// Attitude variance per body axis [rad²] (includes clipped-axis inflation).
    pub att_body: Vector3<f64>,
    pub gyro_bias: f64,
    pub accel_bias: f64,
    /// GPS bias Gauss-Markov transition φ = e^(−dt/τ) and its driving variance σ²(1 − φ²).
    pub gps_phi: f64,
    pub gps_q: f64,
    pub baro_q: f64,
}

/// Left-multiplies by the error-state transition F = I + A·dt (block-sparse):
/// δṗ = δv; δv̇ = −[f_E]× δθ − R δb_a; δθ̇ = −R δb_g; GPS bias Gauss-Markov; others constant.
fn apply_f_left(m: &mut Cov, r: &Matrix3<f64>, f_ned: &Vector3<f64>, dt: f64, gps_phi: f64) {
    // Rows are updated in an order that only reads rows not yet modified.
    let v_rows: SMatrix<f64, 3, N> = m.fixed_rows::<3>(VEL).into_owned();
    m.fixed_rows_mut::<3>(POS).add_assign(&(v_rows * dt));
    let att_rows: SMatrix<f64, 3, N> = m.fixed_rows::<3>(ATT).into_owned();
    let ba_rows: SMatrix<f64, 3, N> = m.fixed_rows::<3>(BA).into_owned();
    let dv = skew(f_ned) * att_rows * (-dt) - r * ba_rows * dt;
    m.fixed_rows_mut::<3>(VEL).add_assign(&dv);
    let bg_rows: SMatrix<f64, 3, N> = m.fixed_rows::<3>(BG).into_owned();
    let dth = r * bg_rows * (-dt);
    m.fixed_rows_mut::<3>(ATT).add_assign(&dth);
    m.fixed_rows_mut::<2>(GPSB).scale_mut(gps_phi);
}

use std::ops::AddAssign;

/// P ← F P Fᵀ + Q, computed as F (F P)ᵀ (valid because P is symmetric).
pub fn propagate_covariance(p: &mut Cov, inc: &Increment, dt: f64, q: &StepNoise) {
    apply_f_left(p, &inc.r_mid, &inc.f_ned_m_s2, dt, q.gps_phi);
    p.transpose_mut();
    apply_f_left(p, &inc.r_mid, &inc.f_ned_m_s2, dt, q.gps_phi);
    for i in 0..3 {
        p[(VEL + i, VEL + i)] += q.vel;
        p[(BG + i, BG + i)] += q.gyro_bias;
        p[(BA + i, BA + i)] += q.accel_bias;
    }
    // Body-axis attitude noise rotated into the earth-frame error: R diag(q) Rᵀ.
    let r = &inc.r_mid;
    let q_att = r * Matrix3::from_diagonal(&q.att_body) * r.transpose();
    p.fixed_view_mut::<3, 3>(ATT, ATT).add_assign(&q_att);
    p[(GPSB, GPSB)] += q.gps_q;
    p[(GPSB + 1, GPSB + 1)] += q.gps_q;
    p[(BAROB, BAROB)] += q.baro_q;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_rate_and_rest_integrate_exactly() {
        let mut x = Nominal::default();
        let f_rest = Vector3::new(0.0, 0.0, -G_M_S2);
        for _ in 0..50 {
            propagate_nominal(&mut x, &Vector3::new(0.0, 0.0, 0.5), &f_rest, 0.02);
        }
        let (r, p, y) = x.q_eb.euler_angles();
        assert!(r.abs() < 1e-12 && p.abs() < 1e-12 && (y - 0.5).abs() < 1e-12);
        assert!(x.vel_ned_m_s.norm() < 1e-12 && x.pos_ned_m.norm() < 1e-12);
        // Free fall: zero specific force ⇒ ½ g t².
        let mut x = Nominal::default();
        for _ in 0..100 {
            propagate_nominal(&mut x, &Vector3::zeros(), &Vector3::zeros(), 0.01);
        }
        assert!((x.pos_ned_m.z - 0.5 * G_M_S2).abs() < 1e-9 && (x.vel_ned_m_s.z - G_M_S2).abs() < 1e-9);
    }

    #[test]
    fn sparse_propagation_equals_dense_f_p_ft() {
        // A random-looking SPD P.
        let mut a = Cov::zeros();
        for i in 0..N {
            for j in 0..N {
                a[(i, j)] = ((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.4;
            }
        }
        let p0 = a * a.transpose() + Cov::identity();
        let r = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0).to_rotation_matrix().into_inner();
        let f_ned = Vector3::new(1.0, -2.0, -9.0);
        let dt = 0.02;
        let phi = 0.99;
        let inc = Increment { dp_ned_m: Vector3::zeros(), dv_ned_m_s: Vector3::zeros(), f_ned_m_s2: f_ned, r_mid: r };
        let zero = StepNoise { vel: 0.0, att_body: Vector3::zeros(), gyro_bias: 0.0, accel_bias: 0.0, gps_phi: phi, gps_q: 0.0, baro_q: 0.0 };
        let mut p = p0;
        propagate_covariance(&mut p, &inc, dt, &zero);
        let mut f = Cov::identity();
        f.fixed_view_mut::<3, 3>(POS, VEL).copy_from(&(Matrix3::identity() * dt));
        f.fixed_view_mut::<3, 3>(VEL, ATT).copy_from(&(-skew(&f_ned) * dt));
        f.fixed_view_mut::<3, 3>(VEL, BA).copy_from(&(-r * dt));
        f.fixed_view_mut::<3, 3>(ATT, BG).copy_from(&(-r * dt));
        f[(GPSB, GPSB)] = phi;
        f[(GPSB + 1, GPSB + 1)] = phi;
        let dense = f * p0 * f.transpose();
        assert!((p - dense).abs().max() < 1e-12, "{}", (p - dense).abs().max());
    }

    #[test]
    fn error_dynamics_match_the_nominal_model_numerically() {
        // A small attitude error δθ produces δv = −[f_E]× δθ·dt after one step (first order).
        let dt = 0.02;
        let f_b = Vector3::new(0.5, -0.3, -9.5);
        let w = Vector3::new(0.2, -0.1, 0.4);
        let mut a = Nominal { q_eb: UnitQuaternion::from_euler_angles(0.2, 0.1, -0.7), ..Default::default() };
        let dth = Vector3::new(1e-6, -2e-6, 1.5e-6);
        let mut b = a;
        b.q_eb = UnitQuaternion::from_scaled_axis(dth) * b.q_eb;
        let inc = propagate_nominal(&mut a, &w, &f_b, dt);
        propagate_nominal(&mut b, &w, &f_b, dt);
        let dv = b.vel_ned_m_s - a.vel_ned_m_s;
        let expect = -skew(&inc.f_ned_m_s2) * dth * dt;
        assert!((dv - expect).norm() < 1e-10, "{dv} vs {expect}");
        // and the attitude error is carried unchanged (global error, independent of ω).
        let e = (b.q_eb * a.q_eb.inverse()).scaled_axis();
        assert!((e - dth).norm() < 1e-11);
    }
}
