//! The navigation solution handed to guidance and control (and to telemetry).

use nalgebra::{UnitQuaternion, Vector3};

/// Which parts of the solution may be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NavValid {
    /// Roll and pitch (attitude aligned and σ below the limit).
    pub attitude: bool,
    /// Heading from the magnetometer.
    pub heading: bool,
    pub velocity: bool,
    pub pos_horiz: bool,
    pub pos_vert: bool,
}

impl NavValid {
    /// Everything guidance needs for autonomous flight.
    pub fn all(&self) -> bool {
        self.attitude && self.heading && self.velocity && self.pos_horiz && self.pos_vert
    }
}

/// The EKF's estimate at the time of the last IMU sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavSolution {
    /// Time of the IMU sample this solution belongs to [µs].
    pub time_us: u64,
    /// Position relative to home, NED [m].
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_m_s: Vector3<f64>,
    /// Attitude q_EB (rotates body vectors into NED).
    pub q_eb: UnitQuaternion<f64>,
    /// Bias-corrected body rate [rad/s]; on a clipped gyro axis the aided or clipped value used.
    pub omega_b_rad_s: Vector3<f64>,
    /// Bias-corrected specific force in the body frame [m/s²].
    pub accel_b_m_s2: Vector3<f64>,
    /// Acceleration in NED (specific force rotated plus gravity) [m/s²].
    pub accel_ned_m_s2: Vector3<f64>,
    /// Roll, pitch, yaw (ZYX Euler) [rad].
    pub euler_rpy_rad: [f64; 3],
    /// Geodetic position (lat, lon deg; alt MSL m) of `pos_ned_m`.
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_msl_m: f64,
    /// 1σ of position and velocity per NED axis, of the attitude error per NED axis.
    pub pos_std_m: [f64; 3],
    pub vel_std_m_s: [f64; 3],
    pub att_std_rad: [f64; 3],
    pub gyro_bias_rad_s: Vector3<f64>,
    pub accel_bias_m_s2: Vector3<f64>,
    pub valid: NavValid,
    /// A gyro axis is clipped at this sample.
    pub gyro_clipped: bool,
}

impl Default for NavSolution {
    fn default() -> Self {
        Self {
            time_us: 0,
            pos_ned_m: Vector3::zeros(),
            vel_ned_m_s: Vector3::zeros(),
            q_eb: UnitQuaternion::identity(),
            omega_b_rad_s: Vector3::zeros(),
            accel_b_m_s2: Vector3::zeros(),
            accel_ned_m_s2: Vector3::zeros(),
            euler_rpy_rad: [0.0; 3],
            lat_deg: 0.0,
            lon_deg: 0.0,
            alt_msl_m: 0.0,
            pos_std_m: [f64::INFINITY; 3],
            vel_std_m_s: [f64::INFINITY; 3],
            att_std_rad: [f64::INFINITY; 3],
            gyro_bias_rad_s: Vector3::zeros(),
            accel_bias_m_s2: Vector3::zeros(),
            valid: NavValid::default(),
            gyro_clipped: false,
        }
    }
}
