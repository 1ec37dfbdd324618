//! EKF configuration: sensor noise (from `params.sensors`), gates, timeouts, latency, IMU rate.

use akro_params::{GpsType, HeliParams};
use std::fmt;

/// Every tuning value of the EKF. Noise values are σ per sample as in `params.sensors`.
#[derive(Debug, Clone, PartialEq)]
pub struct EkfConfig {
    // --- IMU ---
    /// Nominal IMU rate [Hz] (the filter uses the real sample spacing; this sizes buffers).
    pub imu_rate_hz: f64,
    /// Gyro white noise σ per sample [rad/s].
    pub gyro_noise_rad_s: f64,
    /// Gyro bias random walk [rad/s/√s].
    pub gyro_bias_rw_rad_s_sqrt_s: f64,
    /// Initial gyro bias σ [rad/s].
    pub gyro_bias_init_rad_s: f64,
    /// Accelerometer white noise σ per sample [m/s²].
    pub accel_noise_m_s2: f64,
    pub accel_bias_rw_m_s2_sqrt_s: f64,
    pub accel_bias_init_m_s2: f64,
    /// Extra attitude process noise for integration (coning) error [rad/√s].
    pub att_model_noise_rad_sqrt_s: f64,
    /// Extra velocity process noise for integration (sculling) error [m/s/√s].
    pub vel_model_noise_m_s_sqrt_s: f64,
    /// Gyro saturation ± [rad/s] and the margin ε: |ω_i| ≥ range − ε counts as clipped.
    pub gyro_range_rad_s: f64,
    pub gyro_clip_margin_rad_s: f64,
    pub accel_range_m_s2: f64,
    /// σ of the unknown excess rate of a clipped, un-aided gyro axis [rad/s].
    pub clip_rate_sigma_rad_s: f64,
    /// σ of the commanded-rate aid used on a clipped axis (reference tracking error) [rad/s].
    pub aid_rate_sigma_rad_s: f64,
    /// Largest IMU sample spacing propagated in one step [s]; a longer gap re-aligns.
    pub max_imu_gap_s: f64,

    // --- GPS ---
    /// Nominal latency [s]: used when a fix carries no usable time of validity.
    pub gps_latency_s: f64,
    /// Oldest fix that can still be fused at its delayed horizon [s].
    pub gps_max_delay_s: f64,
    pub gps_h_noise_m: f64,
    /// GPS horizontal Gauss-Markov bias σ [m] and correlation time [s] (estimated as states).
    pub gps_h_bias_m: f64,
    pub gps_bias_tau_s: f64,
    pub gps_v_noise_m: f64,
    pub gps_vel_noise_m_s: f64,
    /// The error models of the RTK classes, chosen by the fix type each fix reports (5 float,
    /// 6 fixed; any other 3D fix uses the `gps_*` levels above), so that a board with a real
    /// RTK receiver is fused with the receiver's class, not the airframe file's default.
    pub gps_rtk_float: GpsNoise,
    pub gps_rtk_fixed: GpsNoise,
    /// Dilution of precision ×100 (HIL_GPS eph/epv) of a healthy solution: a fix reporting a
    /// larger one has its position noise scaled by eph/eph_ref (never below the nominal).
    pub gps_eph_ref_cm: f64,
    pub gps_epv_ref_cm: f64,
    /// Innovation gate in σ (test ratio = ν²/(gate²·S) must be ≤ 1).
    pub gps_pos_gate_sigma: f64,
    pub gps_vel_gate_sigma: f64,
    /// A GPS position that has failed the gate this long is accepted again, softly (glitch
    /// timeout) …
    pub gps_glitch_timeout_s: f64,
    /// … or this long while the GPS velocity passes its gate (then the inertial position is
    /// known not to have drifted and the offset is the receiver's).
    pub gps_glitch_timeout_vel_ok_s: f64,
    /// After the timeout: an offset within this radius is converged softly, beyond it the
    /// position is reset to the GPS (ArduPilot's glitch radius) [m].
    pub gps_glitch_radius_m: f64,
    /// Largest horizontal position correction per GPS fix while the position is valid [m]
    /// (the measurement noise is inflated to honour it: no steps in the estimate).
    pub gps_max_pos_step_m: f64,
    /// Without GPS position fusion for this long the filter is dead reckoning [s] …
    pub gps_timeout_s: f64,
    /// … and after this long (or when σ_h exceeds `pos_invalid_std_m`) the position is invalid.
    pub dead_reckoning_max_s: f64,
    pub pos_invalid_std_m: f64,
    /// Fixes farther from home than this are absurd [m].
    pub gps_max_range_m: f64,
    /// Ground speeds above this are absurd [m/s].
    pub gps_max_speed_m_s: f64,

    // --- barometer ---
    pub baro_noise_m: f64,
    /// Baro offset random walk [m/√s] (estimated as a state).
    pub baro_drift_m_sqrt_s: f64,
    /// σ of the baro's offset against the home-referenced altitude when it is first fused [m]
    /// (the reference error of the pressure altitude: QNH / home altitude). A first sample
    /// beyond the gate falls back to taking the offset from the GPS height.
    pub baro_offset_init_m: f64,
    pub baro_gate_sigma: f64,
    pub baro_timeout_s: f64,

    // --- magnetometer ---
    /// Normalised field noise σ.
    pub mag_noise: f64,
    pub mag_field_gauss: f64,
    pub mag_inclination_deg: f64,
    pub mag_declination_deg: f64,
    pub mag_gate_sigma: f64,
    /// Accepted measured/expected field strength ratio; outside it the sample is disturbed.
    pub mag_strength_ratio_min: f64,
    pub mag_strength_ratio_max: f64,
    pub mag_timeout_s: f64,

    // --- alignment ---
    /// Accelerometer/magnetometer averaging time of the initial alignment [s].
    pub align_time_s: f64,
    /// Attitude σ above which the attitude is invalid [rad].
    pub att_invalid_std_rad: f64,
    pub vel_invalid_std_m_s: f64,
}

/// An inconsistent configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    pub field: &'static str,
    pub value: f64,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "EKF config: {} = {} is not valid", self.field, self.value)
    }
}

impl std::error::Error for ConfigError {}

/// The GPS error model the filter assumes for one receiver class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsNoise {
    pub h_noise_m: f64,
    pub v_noise_m: f64,
    /// Horizontal Gauss-Markov bias σ [m] and correlation time [s].
    pub h_bias_m: f64,
    pub bias_tau_s: f64,
    pub vel_noise_m_s: f64,
}

impl GpsNoise {
    pub fn of(p: &akro_params::GpsPreset) -> Self {
        Self {
            h_noise_m: p.h_noise_m,
            v_noise_m: p.v_noise_m,
            h_bias_m: p.h_bias_m,
            bias_tau_s: p.bias_tau_s,
            vel_noise_m_s: p.vel_noise_m_s,
        }
    }
}

impl EkfConfig {
    /// The error model for the receiver class `t` (the default class: the `gps_*` levels).
    pub fn gps_noise(&self, t: GpsType) -> GpsNoise {
        match t {
            GpsType::Sbas => GpsNoise {
                h_noise_m: self.gps_h_noise_m,
                v_noise_m: self.gps_v_noise_m,
                h_bias_m: self.gps_h_bias_m,
                bias_tau_s: self.gps_bias_tau_s,
                vel_noise_m_s: self.gps_vel_noise_m_s,
            },
            GpsType::RtkFloat => self.gps_rtk_float,
            GpsType::RtkFixed => self.gps_rtk_fixed,
        }
    }

    /// Floors of the assumed white-noise σ taken from `params.sensors`: a perfect (σ 0)
    /// simulated sensor is a legitimate plant setting (akrod's SIM_* parameters start at 0), but
    /// the filter's noise must stay > 0 (its innovation covariance would become singular). Chosen
    /// well below the nominal levels (0.003 rad/s, 0.05 m/s², 0.8 m, 0.3 m): a floor never
    /// changes the tuning of a real sensor. The GPS floor is the RTK-fixed preset's 1.5 cm, the
    /// best receiver modelled.
    pub const MIN_GYRO_NOISE_RAD_S: f64 = 1e-4;
    pub const MIN_ACCEL_NOISE_M_S2: f64 = 1e-3;
    pub const MIN_GPS_H_NOISE_M: f64 = 0.015;
    pub const MIN_BARO_NOISE_M: f64 = 0.01;

    /// Sensor noise and ranges from `params.sensors` (white noise at least the `MIN_*` floors);
    /// gates and timeouts chosen here.
    pub fn from_params(p: &HeliParams) -> Self {
        let s = &p.sensors;
        Self {
            imu_rate_hz: s.imu_rate_hz,
            gyro_noise_rad_s: s.gyro_noise_rad_s.max(Self::MIN_GYRO_NOISE_RAD_S),
            gyro_bias_rw_rad_s_sqrt_s: s.gyro_bias_rw_rad_s_sqrt_s,
            gyro_bias_init_rad_s: s.gyro_bias_init_rad_s,
            accel_noise_m_s2: s.accel_noise_m_s2.max(Self::MIN_ACCEL_NOISE_M_S2),
            accel_bias_rw_m_s2_sqrt_s: s.accel_bias_rw_m_s2_sqrt_s,
            accel_bias_init_m_s2: s.accel_bias_init_m_s2,
            att_model_noise_rad_sqrt_s: 2e-4,
            vel_model_noise_m_s_sqrt_s: 2e-3,
            gyro_range_rad_s: s.gyro_range_rad_s,
            // f32 quantisation of the clipped value plus the bias: 10 mrad/s.
            gyro_clip_margin_rad_s: 0.01,
            accel_range_m_s2: s.accel_range_m_s2,
            // Thesis maneuvers reach ≈3 rad/s: up to 0.9 rad/s above the 2.12 rad/s range.
            clip_rate_sigma_rad_s: 0.6,
            // Reference-tracking error of the attitude loop (≈10 % of the rate).
            aid_rate_sigma_rad_s: 0.25,
            max_imu_gap_s: 0.25,
            gps_latency_s: s.gps_latency_s,
            gps_max_delay_s: (3.0 * s.gps_latency_s).max(0.5),
            gps_h_noise_m: s.gps_h_noise_m.max(Self::MIN_GPS_H_NOISE_M),
            gps_h_bias_m: s.gps_h_bias_m,
            gps_bias_tau_s: s.gps_bias_tau_s,
            gps_v_noise_m: s.gps_v_noise_m,
            gps_vel_noise_m_s: s.gps_vel_noise_m_s,
            gps_rtk_float: GpsNoise::of(&GpsType::RtkFloat.preset(s)),
            gps_rtk_fixed: GpsNoise::of(&GpsType::RtkFixed.preset(s)),
            // Typical HDOP 1.2 / VDOP 1.8 of an open-sky single-frequency receiver.
            gps_eph_ref_cm: 120.0,
            gps_epv_ref_cm: 180.0,
            gps_pos_gate_sigma: 5.0,
            gps_vel_gate_sigma: 5.0,
            gps_glitch_timeout_s: 5.0,
            gps_glitch_timeout_vel_ok_s: 30.0,
            gps_glitch_radius_m: 25.0,
            gps_max_pos_step_m: 0.5,
            gps_timeout_s: 2.5,
            dead_reckoning_max_s: 15.0,
            pos_invalid_std_m: 10.0,
            gps_max_range_m: 100_000.0,
            gps_max_speed_m_s: 150.0,
            baro_noise_m: s.baro_noise_m.max(Self::MIN_BARO_NOISE_M),
            baro_drift_m_sqrt_s: s.baro_drift_m_sqrt_s,
            // Chosen: the barometer of the spec (NOTES §1: σ 0.3 m white plus a slow drift
            // from zero) is referenced to the home altitude, its offset only drifts; 2 cm keeps
            // the state's variance positive. A real board must reference the pressure altitude
            // to the home altitude (QNH) or set this larger.
            baro_offset_init_m: 0.02,
            baro_gate_sigma: 5.0,
            baro_timeout_s: 5.0,
            mag_noise: s.mag_noise,
            mag_field_gauss: s.mag_field_gauss,
            mag_inclination_deg: s.mag_inclination_deg,
            mag_declination_deg: s.mag_declination_deg,
            mag_gate_sigma: 5.0,
            mag_strength_ratio_min: 0.6,
            mag_strength_ratio_max: 1.4,
            mag_timeout_s: 5.0,
            align_time_s: 0.2,
            att_invalid_std_rad: 0.2,
            vel_invalid_std_m_s: 3.0,
        }
    }

    /// Every value finite and in its domain.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos: [(&'static str, f64); 29] = [
            ("baro_offset_init_m", self.baro_offset_init_m),
            ("imu_rate_hz", self.imu_rate_hz),
            ("gyro_noise_rad_s", self.gyro_noise_rad_s),
            ("gyro_bias_init_rad_s", self.gyro_bias_init_rad_s),
            ("accel_noise_m_s2", self.accel_noise_m_s2),
            ("accel_bias_init_m_s2", self.accel_bias_init_m_s2),
            ("gyro_range_rad_s", self.gyro_range_rad_s),
            ("accel_range_m_s2", self.accel_range_m_s2),
            ("clip_rate_sigma_rad_s", self.clip_rate_sigma_rad_s),
            ("aid_rate_sigma_rad_s", self.aid_rate_sigma_rad_s),
            ("max_imu_gap_s", self.max_imu_gap_s),
            ("gps_max_delay_s", self.gps_max_delay_s),
            ("gps_h_noise_m", self.gps_h_noise_m),
            ("gps_bias_tau_s", self.gps_bias_tau_s),
            ("gps_v_noise_m", self.gps_v_noise_m),
            ("gps_vel_noise_m_s", self.gps_vel_noise_m_s),
            ("gps_eph_ref_cm", self.gps_eph_ref_cm),
            ("gps_epv_ref_cm", self.gps_epv_ref_cm),
            ("gps_pos_gate_sigma", self.gps_pos_gate_sigma),
            ("gps_vel_gate_sigma", self.gps_vel_gate_sigma),
            ("gps_max_pos_step_m", self.gps_max_pos_step_m),
            ("gps_timeout_s", self.gps_timeout_s),
            ("pos_invalid_std_m", self.pos_invalid_std_m),
            ("baro_noise_m", self.baro_noise_m),
            ("baro_gate_sigma", self.baro_gate_sigma),
            ("mag_noise", self.mag_noise),
            ("mag_field_gauss", self.mag_field_gauss),
            ("mag_gate_sigma", self.mag_gate_sigma),
            ("align_time_s", self.align_time_s),
        ];
        for (field, value) in pos {
            if !(value.is_finite() && value > 0.0) {
                return Err(ConfigError { field, value });
            }
        }
        let non_neg: [(&'static str, f64); 14] = [
            ("gyro_bias_rw_rad_s_sqrt_s", self.gyro_bias_rw_rad_s_sqrt_s),
            ("accel_bias_rw_m_s2_sqrt_s", self.accel_bias_rw_m_s2_sqrt_s),
            ("att_model_noise_rad_sqrt_s", self.att_model_noise_rad_sqrt_s),
            ("vel_model_noise_m_s_sqrt_s", self.vel_model_noise_m_s_sqrt_s),
            ("gyro_clip_margin_rad_s", self.gyro_clip_margin_rad_s),
            ("gps_latency_s", self.gps_latency_s),
            ("gps_h_bias_m", self.gps_h_bias_m),
            ("gps_glitch_timeout_s", self.gps_glitch_timeout_s),
            ("gps_glitch_timeout_vel_ok_s", self.gps_glitch_timeout_vel_ok_s),
            ("gps_glitch_radius_m", self.gps_glitch_radius_m),
            ("baro_drift_m_sqrt_s", self.baro_drift_m_sqrt_s),
            ("dead_reckoning_max_s", self.dead_reckoning_max_s),
            ("baro_timeout_s", self.baro_timeout_s),
            ("mag_timeout_s", self.mag_timeout_s),
        ];
        for (field, value) in non_neg {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ConfigError { field, value });
            }
        }
        for (field, g) in [("gps_rtk_float", &self.gps_rtk_float), ("gps_rtk_fixed", &self.gps_rtk_fixed)] {
            let ok = [g.h_noise_m, g.v_noise_m, g.bias_tau_s, g.vel_noise_m_s].iter().all(|v| v.is_finite() && *v > 0.0)
                && g.h_bias_m.is_finite()
                && g.h_bias_m >= 0.0;
            if !ok {
                return Err(ConfigError { field, value: g.h_noise_m });
            }
        }
        if self.gps_latency_s > self.gps_max_delay_s {
            return Err(ConfigError { field: "gps_latency_s", value: self.gps_latency_s });
        }
        if !(self.mag_inclination_deg.abs() < 89.0) {
            // Alignment needs a horizontal field component.
            return Err(ConfigError { field: "mag_inclination_deg", value: self.mag_inclination_deg });
        }
        if !self.mag_declination_deg.is_finite() {
            return Err(ConfigError { field: "mag_declination_deg", value: self.mag_declination_deg });
        }
        if !(self.mag_strength_ratio_min > 0.0 && self.mag_strength_ratio_max > self.mag_strength_ratio_min) {
            return Err(ConfigError { field: "mag_strength_ratio_max", value: self.mag_strength_ratio_max });
        }
        if !(self.gps_max_range_m > 0.0 && self.gps_max_speed_m_s > 0.0) {
            return Err(ConfigError { field: "gps_max_range_m", value: self.gps_max_range_m });
        }
        if !(self.att_invalid_std_rad > 0.0 && self.vel_invalid_std_m_s > 0.0) {
            return Err(ConfigError { field: "att_invalid_std_rad", value: self.att_invalid_std_rad });
        }
        Ok(())
    }

    /// The earth magnetic field direction in NED (unit vector) from inclination/declination.
    pub fn mag_field_unit_ned(&self) -> [f64; 3] {
        let (si, ci) = self.mag_inclination_deg.to_radians().sin_cos();
        let (sd, cd) = self.mag_declination_deg.to_radians().sin_cos();
        [ci * cd, ci * sd, si]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_params_takes_sensor_noise_and_validates() {
        let p = HeliParams::akroheli();
        let c = EkfConfig::from_params(&p);
        assert_eq!(c.gyro_noise_rad_s, 0.003);
        assert_eq!(c.gps_h_noise_m, 0.8);
        assert_eq!(c.gps_h_bias_m, 0.7);
        assert_eq!(c.gyro_range_rad_s, 2.12);
        assert_eq!(c.gps_latency_s, 0.1);
        assert!(c.validate().is_ok());
        let m = c.mag_field_unit_ned();
        assert!(((m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) - 1.0).abs() < 1e-12);
        assert!((m[2] - 63.5f64.to_radians().sin()).abs() < 1e-12);
    }

    #[test]
    fn perfect_sensors_get_the_noise_floors() {
        let mut p = HeliParams::akroheli();
        p.sensors.gyro_noise_rad_s = 0.0;
        p.sensors.accel_noise_m_s2 = 0.0;
        p.sensors.gps_h_noise_m = 0.0;
        p.sensors.gps_h_bias_m = 0.0;
        p.sensors.baro_noise_m = 0.0;
        let c = EkfConfig::from_params(&p);
        assert!(c.validate().is_ok(), "{:?}", c.validate());
        assert_eq!(c.gyro_noise_rad_s, EkfConfig::MIN_GYRO_NOISE_RAD_S);
        assert_eq!(c.accel_noise_m_s2, EkfConfig::MIN_ACCEL_NOISE_M_S2);
        assert_eq!(c.gps_h_noise_m, EkfConfig::MIN_GPS_H_NOISE_M);
        assert_eq!(c.baro_noise_m, EkfConfig::MIN_BARO_NOISE_M);
        // Above the floors the levels are taken as they are.
        let d = EkfConfig::from_params(&HeliParams::akroheli());
        assert_eq!((d.accel_noise_m_s2, d.baro_noise_m), (0.05, 0.3));
    }

    #[test]
    fn bad_values_are_named() {
        let mut c = EkfConfig::from_params(&HeliParams::akroheli());
        c.gps_h_noise_m = f64::NAN;
        assert_eq!(c.validate().unwrap_err().field, "gps_h_noise_m");
        let mut c = EkfConfig::from_params(&HeliParams::akroheli());
        c.gyro_bias_rw_rad_s_sqrt_s = -1.0;
        assert_eq!(c.validate().unwrap_err().field, "gyro_bias_rw_rad_s_sqrt_s");
    }
}
