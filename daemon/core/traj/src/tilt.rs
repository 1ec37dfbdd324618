//! Tilt-angle law α_BX(β_BX, u_X) of steady flight (eqs. 5.16–5.18, app. B.3).

use akro_params::TiltParams;

/// Relative tilt angle [rad]: negative (nose down) when the sector is forward, positive in the
/// backward sector, sideways contributions added in quadrature (eq. 5.17).
pub fn tilt_angle_rad(tilt: &TiltParams, beta_rad: f64, u_x_m_s: f64) -> f64 {
    let u = u_x_m_s.abs();
    let fwd = tilt.c1_fwd * u + tilt.c2_fwd * u * u;
    let bwd = tilt.c1_bwd * u + tilt.c2_bwd * u * u;
    let swy = tilt.c1_swd * u + tilt.c2_swd * u * u;
    let (s, c) = beta_rad.sin_cos();
    let e_swy = s * swy;
    if c >= 0.0 {
        -((c * fwd).powi(2) + e_swy * e_swy).sqrt()
    } else {
        ((c * bwd).powi(2) + e_swy * e_swy).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    #[test]
    fn app_b3_values() {
        let p = HeliParams::akroheli();
        // Forward 10 m/s: −0.0015·10 − 0.0006·100 = −0.075 rad (NOTES §1).
        assert!((tilt_angle_rad(&p.tilt, 0.0, 10.0) + 0.075).abs() < 1e-12);
        // Sideways 10 m/s: magnitude 0.35 rad (NOTES §1).
        assert!((tilt_angle_rad(&p.tilt, std::f64::consts::FRAC_PI_2, 10.0).abs() - 0.35).abs() < 1e-9);
        // Backward: positive (nose up relative to X after the β = π yaw).
        assert!((tilt_angle_rad(&p.tilt, std::f64::consts::PI, 10.0) - 0.115).abs() < 1e-9);
        assert_eq!(tilt_angle_rad(&p.tilt, 0.3, 0.0), 0.0);
    }
}
