//! Attitude geometry of the guidance and attitude loops: the reference attitude from the error
//! frame X and the guidance corrections (calcQuatRef, eqs. 7.24–7.32) and the quaternion attitude
//! error split into body-axis correction angles (eqs. 7.45–7.47).
//!
//! Quaternions are nalgebra `UnitQuaternion<f64>`; `q_ab` rotates vectors of frame B into frame A
//! (so `q_eb` maps body vectors to NED), matching the thesis's `q^{BE}` usage.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Rotation about a body axis by `angle` [rad] (axis 0: 1-axis, 1: 2-axis, 2: 3-axis).
pub fn axis_rotation(axis: usize, angle: f64) -> UnitQuaternion<f64> {
    let (s, c) = (0.5 * angle).sin_cos();
    let mut v = [0.0; 3];
    v[axis] = s;
    UnitQuaternion::new_unchecked(Quaternion::new(c, v[0], v[1], v[2]))
}

/// Heading-only attitude (eq. 7.2 form): rotation by ψ about the down axis.
pub fn yaw_quat(psi_rad: f64) -> UnitQuaternion<f64> {
    axis_rotation(2, psi_rad)
}

/// ZYX Euler angles (roll Φ, pitch Θ, yaw Ψ) of `q_eb`.
pub fn euler_zyx(q_eb: &UnitQuaternion<f64>) -> [f64; 3] {
    let (r, p, y) = q_eb.euler_angles();
    [r, p, y]
}

/// Heading of the body 1-axis projected on the horizontal plane; for a nose pointing straight up
/// or down, the heading of the body 3-axis (its "belly") is used instead.
pub fn heading_rad(q_eb: &UnitQuaternion<f64>) -> f64 {
    let x = q_eb * Vector3::x();
    if x.x.hypot(x.y) > 1e-3 {
        x.y.atan2(x.x)
    } else {
        let z = q_eb * Vector3::z();
        z.y.atan2(z.x)
    }
}

/// Inputs of calcQuatRef (Fig. 7.6): the error frame attitude from the trajectory, the nominal
/// relative attitude α* = (α^BX, β^BX, γ^BX), and the velocity controllers' correction angles.
#[derive(Debug, Clone, Copy)]
pub struct QuatRefInputs {
    /// q^XE: attitude of the tracking error frame X (eq. 7.23).
    pub q_xe: UnitQuaternion<f64>,
    /// Nominal relative tilt angle α^BX* [rad] (negative = nose down for forward flight, eq. 5.17).
    pub alpha_rad: f64,
    /// Nominal sideslip β^BX* [rad] (positive: sideslip to the right, i.e. nose left of track).
    pub beta_rad: f64,
    /// Nominal relative roll γ^BX* [rad]: π inverted, free during an aileron roll (eq. 7.31).
    pub gamma_rad: f64,
    /// Velocity-loop pitch correction ΔΘ^YX [rad].
    pub d_theta_rad: f64,
    /// Velocity-loop roll correction ΔΦ^YX [rad].
    pub d_phi_rad: f64,
}

/// calcQuatRef: q_ref = q^XE · q^ỸX · q^Ỹ̃Ỹ · q^YỸ̃ (eq. 7.32).
pub fn calc_quat_ref(i: &QuatRefInputs) -> UnitQuaternion<f64> {
    // Simultaneous pitch and roll relative to X (eqs. 7.24–7.27): a rotation vector (Φ, Θ, 0).
    let theta_yx = i.alpha_rad + i.d_theta_rad; // (7.24)
    let phi_yx = i.d_phi_rad; // (7.25)
    let zeta = theta_yx.hypot(phi_yx);
    let q_tilt = if zeta == 0.0 {
        UnitQuaternion::identity()
    } else {
        let (s, c) = (0.5 * zeta).sin_cos();
        UnitQuaternion::new_unchecked(Quaternion::new(c, phi_yx / zeta * s, theta_yx / zeta * s, 0.0))
        // (7.26, 7.27)
    };
    // Yaw by −β about the 3-axis (eq. 7.29: positive sideslip puts the nose left of the track).
    let q_beta = axis_rotation(2, -i.beta_rad);
    // Relative roll γ about the 1-axis (eq. 7.30).
    let q_gamma = axis_rotation(0, i.gamma_rad);
    i.q_xe * q_tilt * q_beta * q_gamma
}

/// calcQuatRef with the nominal attitude given as a whole (the trajectory stores
/// q* = q^XE·q_β·q_α·q_γ, eq. 6.3): the velocity loops' corrections ΔΘ, ΔΦ are a rotation
/// vector (ΔΦ, ΔΘ, 0) in frame X (eqs. 7.26, 7.27) applied on top of q*:
/// q_ref = q^XE · q_corr · (q^XE)⁻¹ · q*. This equals eq. 7.32 exactly when α* = 0 and to first
/// order otherwise, and keeps the property that matters — the thrust is tilted along the track
/// axes 1X/2X whatever the sideslip or inversion.
pub fn corrected_attitude(
    q_xe: &UnitQuaternion<f64>,
    q_nom_eb: &UnitQuaternion<f64>,
    d_theta_rad: f64,
    d_phi_rad: f64,
) -> UnitQuaternion<f64> {
    let q_corr = UnitQuaternion::from_scaled_axis(Vector3::new(d_phi_rad, d_theta_rad, 0.0));
    q_xe * q_corr * q_xe.inverse() * q_nom_eb
}

/// Body-axis correction angles [ΔΦ, ΔΘ, ΔΨ] from the estimate `q_eb_hat` to `q_ref`
/// (eqs. 7.45–7.47). The shorter of the two equivalent rotations is taken (q and −q are the same
/// attitude; the thesis's 2·arccos(q0) would otherwise ask for up to 2π).
pub fn correction_angles(q_eb_hat: &UnitQuaternion<f64>, q_ref: &UnitQuaternion<f64>) -> [f64; 3] {
    let mut q = (q_eb_hat.inverse() * q_ref).into_inner(); // (7.45)
    if q.w < 0.0 {
        q = -q;
    }
    let q0 = q.w.min(1.0);
    let s = (1.0 - q0 * q0).max(0.0).sqrt();
    // (7.47): c = α_corr / sqrt(1 − q0²); near zero use the limit c → 2 (small-angle form).
    let c = if s < 1e-9 { 2.0 } else { 2.0 * q0.acos() / s };
    [c * q.i, c * q.j, c * q.k] // (7.46)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn correction_angles_of_single_axis_errors() {
        let q = yaw_quat(0.3);
        for axis in 0..3 {
            let r = q * axis_rotation(axis, 0.4);
            let c = correction_angles(&q, &r);
            for k in 0..3 {
                let want = if k == axis { 0.4 } else { 0.0 };
                assert!(close(c[k], want, 1e-12), "axis {axis}: {c:?}");
            }
        }
        assert_eq!(correction_angles(&q, &q), [0.0; 3]);
    }

    #[test]
    fn correction_angle_magnitude_is_rotation_angle_and_shortest() {
        let q = UnitQuaternion::from_euler_angles(0.2, -0.1, 1.0);
        let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
        let r = q * UnitQuaternion::from_scaled_axis(axis * 2.5);
        let c = correction_angles(&q, &r);
        let v = Vector3::new(c[0], c[1], c[2]);
        assert!(close(v.norm(), 2.5, 1e-12));
        assert!((v.normalize() - axis).norm() < 1e-12);
        // a rotation by 3.5 rad about axis is 2π−3.5 about −axis: the short way
        let r = q * UnitQuaternion::from_scaled_axis(axis * 3.5);
        let c = correction_angles(&q, &r);
        assert!(close(Vector3::new(c[0], c[1], c[2]).norm(), 2.0 * PI - 3.5, 1e-12));
    }

    fn inputs(q_xe: UnitQuaternion<f64>) -> QuatRefInputs {
        QuatRefInputs {
            q_xe,
            alpha_rad: 0.0,
            beta_rad: 0.0,
            gamma_rad: 0.0,
            d_theta_rad: 0.0,
            d_phi_rad: 0.0,
        }
    }

    #[test]
    fn quat_ref_hover_is_error_frame() {
        let q_xe = yaw_quat(1.2);
        assert!(calc_quat_ref(&inputs(q_xe)).angle_to(&q_xe) < 1e-14);
        // inverted hover: γ = π (eq. 7.31): body z points up, heading kept
        let q = calc_quat_ref(&QuatRefInputs {
            gamma_rad: PI,
            ..inputs(q_xe)
        });
        assert!(((q * Vector3::z()) + Vector3::z()).norm() < 1e-12);
        assert!(close(heading_rad(&q), 1.2, 1e-12));
    }

    #[test]
    fn quat_ref_tilts_along_track_at_any_sideslip() {
        // Track north, α = −0.2 (nose down when β = 0), ΔΦ = 0.1.
        for beta in [0.0, FRAC_PI_2, PI, -FRAC_PI_2, 0.7] {
            let q = calc_quat_ref(&QuatRefInputs {
                alpha_rad: -0.2,
                beta_rad: beta,
                d_phi_rad: 0.1,
                ..inputs(yaw_quat(0.0))
            });
            // Thrust axis −z_B must lean forward along the track (north) by 0.2 and right (east) by 0.1,
            // independent of the sideslip (the point of the X/Y frame construction, 7.4.2).
            let thrust = q * -Vector3::z();
            let zeta = 0.2f64.hypot(0.1);
            assert!(close(thrust.z, -zeta.cos(), 1e-12), "beta {beta}: {thrust:?}");
            assert!(close(thrust.y / thrust.x, 0.1 / 0.2, 1e-12), "beta {beta}: {thrust:?}");
            assert!(thrust.x > 0.0);
            // Nose heading = track − β (Fig. 3.2), to first order.
            let want = (-beta + PI).rem_euclid(2.0 * PI) - PI;
            let got = heading_rad(&q);
            let d = (got - want + PI).rem_euclid(2.0 * PI) - PI;
            assert!(d.abs() < 0.02, "beta {beta}: heading {got} vs {want}");
        }
    }

    #[test]
    fn corrected_attitude_matches_eq_7_32() {
        let q_xe = yaw_quat(0.4) * axis_rotation(1, -0.1);
        for (beta, gamma) in [(0.0, 0.0), (FRAC_PI_2, 0.0), (PI, PI), (-0.6, PI)] {
            let nominal = calc_quat_ref(&QuatRefInputs {
                beta_rad: beta,
                gamma_rad: gamma,
                ..inputs(q_xe)
            });
            let full = calc_quat_ref(&QuatRefInputs {
                beta_rad: beta,
                gamma_rad: gamma,
                d_theta_rad: 0.15,
                d_phi_rad: -0.2,
                ..inputs(q_xe)
            });
            let ours = corrected_attitude(&q_xe, &nominal, 0.15, -0.2);
            assert!(ours.angle_to(&full) < 1e-12, "beta {beta} gamma {gamma}");
        }
        // with a nominal tilt the two agree to first order
        let nominal = calc_quat_ref(&QuatRefInputs {
            alpha_rad: -0.1,
            ..inputs(q_xe)
        });
        let full = calc_quat_ref(&QuatRefInputs {
            alpha_rad: -0.1,
            d_theta_rad: 0.05,
            d_phi_rad: 0.05,
            ..inputs(q_xe)
        });
        assert!(corrected_attitude(&q_xe, &nominal, 0.05, 0.05).angle_to(&full) < 0.005);
    }

    #[test]
    fn heading_of_vertical_nose_uses_belly() {
        let q = yaw_quat(0.5) * axis_rotation(1, FRAC_PI_2);
        assert!(close(heading_rad(&q), 0.5, 1e-9) || close(heading_rad(&q), 0.5 - PI, 1e-9) || close(heading_rad(&q), 0.5 + PI, 1e-9));
        assert!(close(euler_zyx(&yaw_quat(0.5))[2], 0.5, 1e-12));
    }
}
