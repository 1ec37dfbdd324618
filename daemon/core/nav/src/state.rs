//! The nominal (full) state and the layout of the 18-element error state.
//!
//! Error convention: δx = x_true − x̂, attitude error δθ in the earth frame (NED),
//! q_true = exp(δθ) ⊗ q̂ ("global" multiplicative error: its dynamics do not depend on ω,
//! which keeps the linearisation good at aerobatic rates).

use nalgebra::{Matrix3, SMatrix, SVector, UnitQuaternion, Vector2, Vector3};

/// Error-state dimension.
pub const N: usize = 18;
pub type Cov = SMatrix<f64, N, N>;
pub type ErrVec = SVector<f64, N>;

/// Offsets of the error-state blocks.
pub const POS: usize = 0;
pub const VEL: usize = 3;
pub const ATT: usize = 6;
pub const BG: usize = 9;
pub const BA: usize = 12;
/// GPS horizontal Gauss-Markov bias (north, east).
pub const GPSB: usize = 15;
/// Barometer offset.
pub const BAROB: usize = 17;

/// The nominal state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_m_s: Vector3<f64>,
    pub q_eb: UnitQuaternion<f64>,
    pub gyro_bias_rad_s: Vector3<f64>,
    pub accel_bias_m_s2: Vector3<f64>,
    pub gps_bias_ne_m: Vector2<f64>,
    /// Barometric altitude minus true altitude MSL [m].
    pub baro_bias_m: f64,
}

impl Default for Nominal {
    fn default() -> Self {
        Self {
            pos_ned_m: Vector3::zeros(),
            vel_ned_m_s: Vector3::zeros(),
            q_eb: UnitQuaternion::identity(),
            gyro_bias_rad_s: Vector3::zeros(),
            accel_bias_m_s2: Vector3::zeros(),
            gps_bias_ne_m: Vector2::zeros(),
            baro_bias_m: 0.0,
        }
    }
}

impl Nominal {
    /// Adds an estimated error to the nominal state (x̂ ← x̂ ⊕ δx).
    pub fn inject(&mut self, dx: &ErrVec) {
        self.pos_ned_m += dx.fixed_rows::<3>(POS);
        self.vel_ned_m_s += dx.fixed_rows::<3>(VEL);
        let dtheta: Vector3<f64> = dx.fixed_rows::<3>(ATT).into_owned();
        self.q_eb = UnitQuaternion::from_scaled_axis(dtheta) * self.q_eb;
        self.q_eb.renormalize();
        self.gyro_bias_rad_s += dx.fixed_rows::<3>(BG);
        self.accel_bias_m_s2 += dx.fixed_rows::<3>(BA);
        self.gps_bias_ne_m += dx.fixed_rows::<2>(GPSB);
        self.baro_bias_m += dx[BAROB];
    }

    pub fn is_finite(&self) -> bool {
        self.pos_ned_m.iter().all(|v| v.is_finite())
            && self.vel_ned_m_s.iter().all(|v| v.is_finite())
            && self.q_eb.coords.iter().all(|v| v.is_finite())
            && self.gyro_bias_rad_s.iter().all(|v| v.is_finite())
            && self.accel_bias_m_s2.iter().all(|v| v.is_finite())
            && self.gps_bias_ne_m.iter().all(|v| v.is_finite())
            && self.baro_bias_m.is_finite()
    }
}

/// Cross-product matrix [v]× (so that [v]× w = v × w).
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}
