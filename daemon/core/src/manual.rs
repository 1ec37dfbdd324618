//! Pilot references: attitude mode with external stick references (thesis 8.1.1, STABILIZE),
//! rate mode (ACRO), the manual bypass (sticks straight to servos), and the collective stick map.

use crate::api::Sticks;
use crate::geometry::{axis_rotation, heading_rad, yaw_quat};
use nalgebra::{UnitQuaternion, Vector3};

/// Sticks sanitised: NaN/∞ → centred (throttle → 0), values clipped to their ranges.
pub fn sanitize(s: Sticks) -> [f64; 4] {
    let c = |v: f32, lo: f64, hi: f64, nan: f64| if v.is_finite() { (v as f64).clamp(lo, hi) } else { nan };
    [
        c(s.roll, -1.0, 1.0, 0.0),
        c(s.pitch, -1.0, 1.0, 0.0),
        c(s.throttle, 0.0, 1.0, 0.0),
        c(s.yaw, -1.0, 1.0, 0.0),
    ]
}

/// Collective from the throttle stick: 0 → zero pitch (no thrust), ½ → hover trim, 1 → full
/// (piecewise linear, so the stick centre hovers in STABILIZE and ACRO).
pub fn collective_from_throttle(throttle: f64, hover_col: f64) -> f64 {
    let t = throttle.clamp(0.0, 1.0);
    if t <= 0.5 {
        2.0 * t * hover_col
    } else {
        hover_col + (t - 0.5) * 2.0 * (1.0 - hover_col)
    }
}

/// Manual bypass (safety-pilot switch): δlat = roll, δlon = pitch, δyaw = yaw, δcol = 2·throttle − 1.
pub fn bypass(s: [f64; 4]) -> [f64; 4] {
    [s[0], s[1], 2.0 * s[2] - 1.0, s[3]]
}

/// Attitude and rate reference generator of the stick modes.
#[derive(Debug, Clone, Copy)]
pub struct StickReference {
    max_tilt_rad: f64,
    max_rate_rad_s: f64,
    dt_s: f64,
    /// Held heading (STABILIZE) / held attitude (ACRO).
    psi_rad: f64,
    q_acro: UnitQuaternion<f64>,
}

/// Reference attitude and body rates from the sticks.
#[derive(Debug, Clone, Copy)]
pub struct StickOutput {
    pub q_ref: UnitQuaternion<f64>,
    pub omega_ref_b_rad_s: [f64; 3],
}

impl StickReference {
    pub fn new(max_tilt_rad: f64, max_rate_rad_s: f64, dt_s: f64) -> Self {
        Self {
            max_tilt_rad,
            max_rate_rad_s,
            dt_s,
            psi_rad: 0.0,
            q_acro: UnitQuaternion::identity(),
        }
    }

    /// Start from the current attitude (mode entry): heading held, ACRO attitude = current.
    pub fn reset(&mut self, q_eb_hat: &UnitQuaternion<f64>) {
        self.psi_rad = heading_rad(q_eb_hat);
        self.q_acro = *q_eb_hat;
    }

    /// STABILIZE: roll/pitch angles proportional to the sticks, yaw stick = yaw rate about the held
    /// heading; the reference rates are the rates of that reference (zero for fixed sticks).
    pub fn stabilize(&mut self, s: [f64; 4]) -> StickOutput {
        let r = self.max_rate_rad_s * s[3];
        self.psi_rad = wrap_pi(self.psi_rad + r * self.dt_s);
        let phi = self.max_tilt_rad * s[0];
        let theta = self.max_tilt_rad * s[1];
        let q_ref = yaw_quat(self.psi_rad) * axis_rotation(1, theta) * axis_rotation(0, phi);
        // body rates of a pure heading change: ω_b = R_be^T (0, 0, ψ̇)
        let w = q_ref.inverse() * Vector3::new(0.0, 0.0, r);
        StickOutput {
            q_ref,
            omega_ref_b_rad_s: [w.x, w.y, w.z],
        }
    }

    /// ACRO: sticks command body rates; the reference attitude integrates them, so centred
    /// sticks hold the attitude reached.
    pub fn acro(&mut self, s: [f64; 4]) -> StickOutput {
        let w = Vector3::new(s[0], s[1], s[3]) * self.max_rate_rad_s;
        self.q_acro = self.q_acro * UnitQuaternion::from_scaled_axis(w * self.dt_s);
        self.q_acro.renormalize();
        self.psi_rad = heading_rad(&self.q_acro);
        StickOutput {
            q_ref: self.q_acro,
            omega_ref_b_rad_s: [w.x, w.y, w.z],
        }
    }
}

pub fn wrap_pi(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::euler_zyx;

    #[test]
    fn stick_sanitising_and_maps() {
        let s = sanitize(Sticks {
            roll: f32::NAN,
            pitch: 3.0,
            throttle: -1.0,
            yaw: f32::INFINITY,
        });
        assert_eq!(s, [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(collective_from_throttle(0.0, 0.35), 0.0);
        assert!((collective_from_throttle(0.5, 0.35) - 0.35).abs() < 1e-15);
        assert!((collective_from_throttle(1.0, 0.35) - 1.0).abs() < 1e-15);
        assert_eq!(bypass([0.1, -0.2, 0.75, 0.3]), [0.1, -0.2, 0.5, 0.3]);
    }

    #[test]
    fn stabilize_angles_and_heading_rate() {
        let mut r = StickReference::new(0.5, 1.0, 0.02);
        r.reset(&yaw_quat(0.3));
        let o = r.stabilize([0.5, -0.4, 0.5, 0.0]);
        let e = euler_zyx(&o.q_ref);
        assert!(
            (e[0] - 0.25).abs() < 1e-12 && (e[1] + 0.2).abs() < 1e-12 && (e[2] - 0.3).abs() < 1e-12,
            "{e:?}"
        );
        for _ in 0..50 {
            r.stabilize([0.0, 0.0, 0.5, 1.0]);
        }
        let e = euler_zyx(&r.stabilize([0.0, 0.0, 0.5, 0.0]).q_ref);
        assert!((e[2] - 1.3).abs() < 1e-9, "{e:?}");
    }

    #[test]
    fn acro_integrates_rates_and_holds() {
        let mut r = StickReference::new(0.5, 1.5, 0.02);
        r.reset(&UnitQuaternion::identity());
        for _ in 0..50 {
            r.acro([0.5, 0.0, 0.5, 0.0]);
        }
        let held = r.acro([0.0; 4]).q_ref;
        assert!((euler_zyx(&held)[0] - 0.75).abs() < 1e-9);
        assert!(r.acro([0.0; 4]).q_ref.angle_to(&held) < 1e-12);
        assert!((wrap_pi(3.5) - (3.5 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
