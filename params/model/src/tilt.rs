//! Tilt-angle law α_BX(β_BX, u_X) of steady flight (eqs. 5.16–5.18, app. B.3).

use crate::drag::Drag;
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

/// Tilt angle [rad] of steady level flight at track speed `u_x_m_s` and sideslip `beta_rad`
/// with the drag of [`Drag`] (the force balance tan α = D/(m g)), signed as
/// [`tilt_angle_rad`]. Equal to eq. 5.17 within the identified range (≤ 15 m/s) for pure
/// forward, backward and sideways flight; beyond it and between the sectors it follows the
/// drag the plant flies, so that the reference attitude is a trim of the plant.
pub fn steady_tilt_rad(drag: &Drag, beta_rad: f64, u_x_m_s: f64) -> f64 {
    let u = u_x_m_s.abs();
    let (s, c) = beta_rad.sin_cos();
    let d = drag.force_b([u * c, u * s, 0.0]);
    let alpha = (d[0].hypot(d[1]) / drag.weight_n).atan();
    if c >= 0.0 {
        -alpha
    } else {
        alpha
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

    #[test]
    fn steady_tilt_equals_the_law_in_its_sectors() {
        let p = HeliParams::akroheli();
        let d = Drag::new(&p);
        for beta in [0.0, std::f64::consts::FRAC_PI_2, std::f64::consts::PI] {
            // The drag blends toward the forward pair below ≈0.5 m/s (vertical-flow fallback):
            // 6 % weight at 2 m/s, 0.4 % at 8 m/s.
            for (u, tol) in [(2.0, 0.1), (8.0, 0.01), (15.0, 0.002)] {
                let (a, b) = (steady_tilt_rad(&d, beta, u), tilt_angle_rad(&p.tilt, beta, u));
                assert!((a - b).abs() < tol * b.abs(), "β {beta} u {u}: {a} vs {b}");
            }
        }
        // Beyond 15 m/s the drag grows with V² from its 15 m/s value (drag.rs).
        let a29 = steady_tilt_rad(&d, 0.0, 29.0);
        assert!((a29 + (0.1575f64.tan() * (29.0f64 / 15.0).powi(2)).atan()).abs() < 1e-9, "{a29}");
        assert_eq!(steady_tilt_rad(&d, 1.0, 0.0), 0.0);
    }
}
