//! Sensor models of the AkroHeli avionics (thesis ch. 2, noise levels of NOTES §1), usable
//! standalone: give them a truth state and the interval means of rate and specific force, get the
//! `SensorFrame` a board would send (f32 / integer HIL units).

mod baro;
mod gps;
mod imu;
mod mag;
pub(crate) mod noise;

use akro_frames::{SensorFrame, TruthState};
use akro_params::HeliParams;

use crate::config::Home;
use crate::math::norm;
use noise::{rng_for, stream};

/// All sensors of the helicopter. Every `sample` call yields one IMU sample plus magnetometer and
/// barometer (HIL_SENSOR carries all three); a GPS fix is attached when one is delivered.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorSuite {
    imu: imu::Imu,
    gps: gps::Gps,
    baro: baro::Baro,
    mag: mag::Mag,
    default_dt_s: f64,
    last_time_us: Option<u64>,
}

impl SensorSuite {
    /// Sensors with the noise levels of `params.sensors`, GPS at `params.sensors.gps_rate_hz`.
    pub fn new(params: &HeliParams, seed: u64, home: Home) -> Self {
        Self::with_gps_rate(params, seed, home, params.sensors.gps_rate_hz)
    }

    /// As [`SensorSuite::new`] with another GPS fix rate [Hz] (clamped to 0.01 … 1000 Hz).
    pub fn with_gps_rate(params: &HeliParams, seed: u64, home: Home, gps_rate_hz: f64) -> Self {
        let p = &params.sensors;
        let gps_rate_hz = if gps_rate_hz.is_finite() { gps_rate_hz.clamp(0.01, 1000.0) } else { p.gps_rate_hz };
        Self {
            imu: imu::Imu::new(p, rng_for(seed, stream::IMU)),
            gps: gps::Gps::new(p, gps_rate_hz, home, rng_for(seed, stream::GPS)),
            baro: baro::Baro::new(p, rng_for(seed, stream::BARO)),
            mag: mag::Mag::new(p, rng_for(seed, stream::MAG)),
            default_dt_s: 1.0 / p.imu_rate_hz,
            last_time_us: None,
        }
    }

    /// `truth` at time `truth.time_us`; `mean_omega_b`, `mean_accel_b` = the interval means
    /// (pass the instantaneous values if you have nothing better). Returns the frame.
    ///
    /// The time since the previous call drives the random walks; the first call assumes one IMU
    /// period. Calls must come with non-decreasing times (a repeated time adds no drift).
    pub fn sample(&mut self, truth: &TruthState, mean_omega_b: [f64; 3], mean_accel_b: [f64; 3]) -> SensorFrame {
        let t = truth.time_us;
        let dt_s = match self.last_time_us {
            Some(prev) => t.saturating_sub(prev) as f64 * 1e-6,
            None => self.default_dt_s,
        };
        self.last_time_us = Some(t);
        let rate = norm(mean_omega_b).max(norm(truth.omega_b_rad_s));
        SensorFrame {
            time_us: t,
            imu: self.imu.sample(mean_omega_b, mean_accel_b, dt_s),
            mag_b_gauss: Some(self.mag.sample(truth.q_eb)),
            baro: Some(self.baro.sample(truth.alt_msl_m, dt_s)),
            gps: self.gps.sample(truth, rate, dt_s),
        }
    }

    /// True current gyro bias [rad/s] (for estimator tests).
    pub fn gyro_bias_rad_s(&self) -> [f64; 3] {
        self.imu.gyro_bias_rad_s
    }

    /// True current accelerometer bias [m/s²].
    pub fn accel_bias_m_s2(&self) -> [f64; 3] {
        self.imu.accel_bias_m_s2
    }

    /// True current GPS horizontal error from the post-aerobatic step (north, east) [m].
    pub fn gps_aero_offset_m(&self) -> [f64; 2] {
        self.gps.aero_offset_m
    }

    /// True current barometric drift [m].
    pub fn baro_drift_m(&self) -> f64 {
        self.baro.drift_m
    }

    /// Earth magnetic field in NED [gauss] used by the magnetometer.
    pub fn mag_field_ned_gauss(&self) -> [f64; 3] {
        self.mag.field_ned_gauss
    }
}
