//! Plausibility checks of raw sensor samples: NaN/∞ and absurd values become typed rejections.

use crate::config::EkfConfig;
use crate::status::RejectReason;
use akro_frames::{BaroSample, ImuSample};
use nalgebra::Vector3;

/// (gyro rad/s, specific force m/s²) of a plausible IMU sample. The sensors clip at their range,
/// so anything beyond 1.5 × range (+ a margin) cannot come from a working IMU.
pub fn check_imu(imu: &ImuSample, cfg: &EkfConfig) -> Result<(Vector3<f64>, Vector3<f64>), RejectReason> {
    let g = Vector3::new(imu.gyro_b_rad_s[0] as f64, imu.gyro_b_rad_s[1] as f64, imu.gyro_b_rad_s[2] as f64);
    let a = Vector3::new(imu.accel_b_m_s2[0] as f64, imu.accel_b_m_s2[1] as f64, imu.accel_b_m_s2[2] as f64);
    if !(g.iter().all(|v| v.is_finite()) && a.iter().all(|v| v.is_finite())) {
        return Err(RejectReason::NotFinite);
    }
    let g_lim = 1.5 * cfg.gyro_range_rad_s + 0.1;
    let a_lim = 1.5 * cfg.accel_range_m_s2 + 1.0;
    if g.iter().any(|v| v.abs() > g_lim) || a.iter().any(|v| v.abs() > a_lim) {
        return Err(RejectReason::OutOfRange);
    }
    Ok((g, a))
}

/// Barometric altitude MSL [m] of a plausible sample.
pub fn check_baro(b: &BaroSample) -> Result<f64, RejectReason> {
    let alt = b.pressure_alt_m as f64;
    if !alt.is_finite() {
        return Err(RejectReason::NotFinite);
    }
    if !(-1000.0..=20_000.0).contains(&alt) {
        return Err(RejectReason::OutOfRange);
    }
    Ok(alt)
}

/// Unit field vector in the body frame of a plausible magnetometer sample: finite and of a
/// strength near the expected earth field (otherwise disturbed or broken).
pub fn check_mag(m: &[f32; 3], cfg: &EkfConfig) -> Result<Vector3<f64>, RejectReason> {
    let v = Vector3::new(m[0] as f64, m[1] as f64, m[2] as f64);
    if !v.iter().all(|c| c.is_finite()) {
        return Err(RejectReason::NotFinite);
    }
    let ratio = v.norm() / cfg.mag_field_gauss;
    if !(ratio >= cfg.mag_strength_ratio_min && ratio <= cfg.mag_strength_ratio_max) {
        return Err(RejectReason::OutOfRange);
    }
    Ok(v / v.norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    #[test]
    fn absurd_and_non_finite_samples_are_typed() {
        let cfg = EkfConfig::from_params(&HeliParams::akroheli());
        let good = ImuSample { accel_b_m_s2: [0.0, 0.0, -9.8], gyro_b_rad_s: [2.12, 0.0, 0.0] };
        assert!(check_imu(&good, &cfg).is_ok());
        let mut bad = good;
        bad.gyro_b_rad_s[1] = f32::NAN;
        assert_eq!(check_imu(&bad, &cfg), Err(RejectReason::NotFinite));
        let mut bad = good;
        bad.accel_b_m_s2[2] = 1e6;
        assert_eq!(check_imu(&bad, &cfg), Err(RejectReason::OutOfRange));
        let b = BaroSample { pressure_alt_m: f32::INFINITY, ..Default::default() };
        assert_eq!(check_baro(&b), Err(RejectReason::NotFinite));
        let b = BaroSample { pressure_alt_m: -5000.0, ..Default::default() };
        assert_eq!(check_baro(&b), Err(RejectReason::OutOfRange));
        assert_eq!(check_mag(&[0.0, 0.0, 0.0], &cfg), Err(RejectReason::OutOfRange));
        assert_eq!(check_mag(&[0.2, 0.0, 5.0], &cfg), Err(RejectReason::OutOfRange));
        let m = check_mag(&[0.2, 0.05, 0.43], &cfg).unwrap();
        assert!((m.norm() - 1.0).abs() < 1e-12);
    }
}
