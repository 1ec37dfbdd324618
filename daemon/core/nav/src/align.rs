//! Initial alignment, on the ground or in the air: attitude from accelerometer (gravity) and
//! magnetometer by TRIAD, any attitude (inverted included). The averages are transported with
//! the gyro into the current body frame, so a rotating helicopter aligns as well.

use akro_params::G_M_S2;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// Result of an alignment: attitude and the 1σ² of its tilt and heading errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    pub q_eb: UnitQuaternion<f64>,
    pub tilt_var_rad2: f64,
    pub heading_var_rad2: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aligner {
    sum_f_b: Vector3<f64>,
    sum_m_b: Vector3<f64>,
    sum_f2: f64,
    n_f: u32,
    n_m: u32,
    elapsed_s: f64,
}

impl Default for Aligner {
    fn default() -> Self {
        Self { sum_f_b: Vector3::zeros(), sum_m_b: Vector3::zeros(), sum_f2: 0.0, n_f: 0, n_m: 0, elapsed_s: 0.0 }
    }
}

impl Aligner {
    /// Adds one IMU sample (interval mean rate, specific force) and maybe a unit mag vector.
    pub fn add(&mut self, omega_b: &Vector3<f64>, f_b: &Vector3<f64>, mag_unit_b: Option<&Vector3<f64>>, dt: f64) {
        // Vectors fixed in the earth frame appear rotated by −ω dt in the new body frame.
        let c = UnitQuaternion::from_scaled_axis(omega_b * dt).inverse();
        self.sum_f_b = c * self.sum_f_b + f_b;
        self.sum_f2 += f_b.norm_squared();
        self.n_f += 1;
        self.sum_m_b = c * self.sum_m_b;
        if let Some(m) = mag_unit_b {
            self.sum_m_b += m;
            self.n_m += 1;
        }
        self.elapsed_s += dt;
    }

    pub fn ready(&self, align_time_s: f64) -> bool {
        self.elapsed_s >= align_time_s && self.n_f >= 2 && self.n_m >= 1
    }

    /// TRIAD with gravity as the primary vector. `m_e` is the unit earth field in NED.
    /// `accel_sigma`, `mag_sigma` are per-sample noises. None if the vectors are degenerate.
    pub fn solve(&self, m_e: &Vector3<f64>, accel_sigma: f64, mag_sigma: f64) -> Option<Alignment> {
        if self.n_f == 0 || self.n_m == 0 {
            return None;
        }
        let f_mean = self.sum_f_b / self.n_f as f64;
        let f_norm = f_mean.norm();
        let m_b = self.sum_m_b.try_normalize(1e-9)?;
        if f_norm < 0.3 * G_M_S2 {
            return None; // free fall: no gravity reference
        }
        let d_b = -f_mean / f_norm; // NED down seen in the body
        let d_e = Vector3::new(0.0, 0.0, 1.0);
        let t2_b = d_b.cross(&m_b).try_normalize(0.1)?;
        let t2_e = d_e.cross(m_e).try_normalize(0.1)?;
        let t3_b = d_b.cross(&t2_b);
        let t3_e = d_e.cross(&t2_e);
        let b = Matrix3::from_columns(&[d_b, t2_b, t3_b]);
        let e = Matrix3::from_columns(&[d_e, t2_e, t3_e]);
        let r_eb = Rotation3::from_matrix_unchecked(e * b.transpose());
        let q_eb = UnitQuaternion::from_rotation_matrix(&r_eb);
        // Tilt error: accelerometer noise averaged, plus non-gravitational acceleration seen as
        // the mismatch of |f| with g and the sample scatter (motion during the average).
        let n = self.n_f as f64;
        let scatter = (self.sum_f2 / n - f_norm * f_norm).max(0.0);
        let tilt_var = accel_sigma * accel_sigma / (n * G_M_S2 * G_M_S2)
            + ((f_norm - G_M_S2) / G_M_S2).powi(2)
            + scatter / (G_M_S2 * G_M_S2)
            + 1e-6;
        let horiz = d_e.cross(m_e).norm();
        let tan_incl = m_e.z.abs() / horiz;
        let heading_var = mag_sigma * mag_sigma / (self.n_m as f64 * horiz * horiz) + tilt_var * tan_incl * tan_incl + 1e-6;
        Some(Alignment { q_eb, tilt_var_rad2: tilt_var, heading_var_rad2: heading_var })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field() -> Vector3<f64> {
        let (si, ci) = 63.5f64.to_radians().sin_cos();
        Vector3::new(ci, 0.0, si)
    }

    #[test]
    fn aligns_any_attitude_including_inverted() {
        let m_e = field();
        for (r, p, y) in [(0.0, 0.0, 0.0), (0.1, -0.2, 2.0), (3.1, 0.3, -1.0), (0.5, 1.2, 0.7)] {
            let q = UnitQuaternion::from_euler_angles(r, p, y);
            let f_b = q.inverse() * Vector3::new(0.0, 0.0, -G_M_S2);
            let m_b = q.inverse() * m_e;
            let mut a = Aligner::default();
            for _ in 0..10 {
                a.add(&Vector3::zeros(), &f_b, Some(&m_b), 0.02);
            }
            let sol = a.solve(&m_e, 0.05, 0.005).unwrap();
            assert!(sol.q_eb.angle_to(&q) < 1e-9, "{r} {p} {y}");
        }
    }

    #[test]
    fn rotating_during_alignment_is_transported() {
        let m_e = field();
        let omega = Vector3::new(0.0, 0.0, 0.5);
        let mut q = UnitQuaternion::from_euler_angles(0.05, 0.02, 0.3);
        let mut a = Aligner::default();
        for _ in 0..20 {
            q *= UnitQuaternion::from_scaled_axis(omega * 0.02);
            let f_b = q.inverse() * Vector3::new(0.0, 0.0, -G_M_S2);
            a.add(&omega, &f_b, Some(&(q.inverse() * m_e)), 0.02);
        }
        let sol = a.solve(&m_e, 0.05, 0.005).unwrap();
        assert!(sol.q_eb.angle_to(&q) < 1e-9, "{}", sol.q_eb.angle_to(&q));
    }

    #[test]
    fn degenerate_inputs_give_none() {
        let mut a = Aligner::default();
        a.add(&Vector3::zeros(), &Vector3::zeros(), Some(&field()), 0.02);
        assert!(a.solve(&field(), 0.05, 0.005).is_none()); // free fall
        let mut a = Aligner::default();
        let down = Vector3::new(0.0, 0.0, 1.0);
        a.add(&Vector3::zeros(), &Vector3::new(0.0, 0.0, -G_M_S2), Some(&down), 0.02);
        assert!(a.solve(&field(), 0.05, 0.005).is_none()); // field along gravity
    }
}
