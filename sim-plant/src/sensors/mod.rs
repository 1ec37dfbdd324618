//! Sensor models of the AkroHeli avionics (thesis ch. 2, noise levels of NOTES §1), usable
//! standalone: give them a truth state and the interval means of rate and specific force, get the
//! `SensorFrame` a board would send (f32 / integer HIL units).

mod baro;
mod gps;
mod imu;
mod mag;
mod rpm;
pub(crate) mod noise;

use akro_frames::{SensorFrame, TruthState};
use akro_params::{GpsType, HeliParams};

use crate::config::PlantError;
use akro_frames::GeoHome;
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
    rpm: rpm::Rpm,
    default_dt_s: f64,
    last_time_us: Option<u64>,
}

/// The white-noise and bias levels a running simulation may change (akrod's SIM_* parameters).
/// Every draw is scaled by its level, so a change alters no random stream: the same changes at
/// the same sample times give the same frames.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// GPS horizontal white noise σ per axis [m].
    pub gps_h_noise_m: f64,
    /// GPS horizontal Gauss-Markov bias σ per axis [m].
    pub gps_h_bias_m: f64,
    /// Gyro white noise σ per sample [rad/s].
    pub gyro_noise_rad_s: f64,
    /// Accelerometer white noise σ per sample [m/s²].
    pub accel_noise_m_s2: f64,
    /// Barometric altitude white noise σ [m].
    pub baro_noise_m: f64,
    /// GPS receiver class (SIM_GPS_TYPE): its preset replaces the GPS levels above while it is
    /// not the default class.
    pub gps_type: GpsType,
}

impl SensorNoise {
    /// Every level finite and ≥ 0, or the name of the first that is not.
    pub fn validate(&self) -> Result<(), String> {
        let all = [
            ("gps_h_noise_m", self.gps_h_noise_m),
            ("gps_h_bias_m", self.gps_h_bias_m),
            ("gyro_noise_rad_s", self.gyro_noise_rad_s),
            ("accel_noise_m_s2", self.accel_noise_m_s2),
            ("baro_noise_m", self.baro_noise_m),
        ];
        match all.iter().find(|(_, x)| !(x.is_finite() && *x >= 0.0)) {
            Some((name, x)) => Err(format!("sensor noise {name} = {x} is not a finite value >= 0")),
            None => Ok(()),
        }
    }
}

impl SensorSuite {
    /// Sensors with the noise levels of `params.sensors`, GPS at `params.sensors.gps_rate_hz`.
    pub fn new(params: &HeliParams, seed: u64, home: GeoHome) -> Self {
        Self::with_gps_rate(params, seed, home, params.sensors.gps_rate_hz)
    }

    /// As [`SensorSuite::new`] with another GPS fix rate [Hz] (clamped to 0.01 … 1000 Hz).
    pub fn with_gps_rate(params: &HeliParams, seed: u64, home: GeoHome, gps_rate_hz: f64) -> Self {
        let p = &params.sensors;
        let gps_rate_hz = if gps_rate_hz.is_finite() { gps_rate_hz.clamp(0.01, 1000.0) } else { p.gps_rate_hz };
        Self {
            imu: imu::Imu::new(p, rng_for(seed, stream::IMU)),
            gps: gps::Gps::new(p, gps_rate_hz, home, rng_for(seed, stream::GPS)),
            baro: baro::Baro::new(p, rng_for(seed, stream::BARO)),
            mag: mag::Mag::new(p, rng_for(seed, stream::MAG)),
            rpm: rpm::Rpm::new(&params.engine, rng_for(seed, stream::RPM)),
            default_dt_s: 1.0 / p.imu_rate_hz,
            last_time_us: None,
        }
    }

    /// The same sensors with scheduled GPS faults ([`crate::GpsFault`]).
    pub fn with_gps_faults(mut self, faults: Vec<crate::GpsFault>) -> Self {
        self.gps.faults = faults;
        self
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
            rpm: None,
        }
    }

    /// A rotor speed reading [rpm] when one is due at `time_us` (the plant adds it to the frame
    /// of that instant); its own random stream, so the other sensors' noise does not change.
    pub fn sample_rpm(&mut self, time_us: u64, omega_rad_s: f64) -> Option<f32> {
        self.rpm.sample(time_us, omega_rad_s)
    }

    /// The noise levels in use (the GPS levels: those of the default receiver class, which the
    /// RTK classes replace while selected).
    pub fn noise(&self) -> SensorNoise {
        let base = self.gps.presets[0];
        SensorNoise {
            gps_h_noise_m: base.h_noise_m,
            gps_h_bias_m: base.h_bias_m,
            gyro_noise_rad_s: self.imu.gyro_noise,
            accel_noise_m_s2: self.imu.accel_noise,
            baro_noise_m: self.baro.noise_m,
            gps_type: self.gps.gps_type,
        }
    }

    /// Change the noise levels from the next sample on (a bad level changes nothing).
    /// The GPS bias keeps its current value scaled to the new σ (it stays in the stationary
    /// distribution of the new process); from σ = 0 it grows with its correlation time.
    pub fn set_noise(&mut self, n: &SensorNoise) -> Result<(), PlantError> {
        n.validate().map_err(PlantError::BadConfig)?;
        let base = &mut self.gps.presets[0];
        base.h_noise_m = n.gps_h_noise_m;
        base.h_bias_m = n.gps_h_bias_m;
        self.gps.set_type(n.gps_type);
        self.imu.gyro_noise = n.gyro_noise_rad_s;
        self.imu.accel_noise = n.accel_noise_m_s2;
        self.baro.noise_m = n.baro_noise_m;
        Ok(())
    }

    /// The GPS receiver class in use.
    pub fn gps_type(&self) -> GpsType {
        self.gps.gps_type
    }

    /// Switch the GPS receiver class (SIM_GPS_TYPE) from the next fix on: fix type, white noise,
    /// bias, latency and rate of its preset (`akro_params::GpsType::preset`).
    pub fn set_gps_type(&mut self, t: GpsType) {
        self.gps.set_type(t);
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
