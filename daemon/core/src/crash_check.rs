//! Crash detection (ArduPilot Copter's crash check, issue 17): armed, under attitude control,
//! the attitude more than [`ANGLE_ERROR_RAD`] off its reference for [`TRIGGER_S`] while the
//! vehicle is not accelerating (1 Hz low-passed earth-frame acceleration below
//! [`ACCEL_MAX_M_S2`]). Only a helicopter lying tipped over on the ground meets all three: in the
//! air an attitude that far off accelerates it (≥ 5.7 m/s² horizontally at 30°, 9.8 m/s² in a
//! fall). A crash disarms at once and locks arming for [`ARM_LOCKOUT_S`].

use nalgebra::{UnitQuaternion, Vector3};

/// Attitude error that counts as "not under control" [rad] (ArduPilot: 30°).
pub const ANGLE_ERROR_RAD: f64 = 30.0 * std::f64::consts::PI / 180.0;
/// Earth-frame acceleration (gravity removed, 1 Hz low-pass) below which the vehicle is at rest
/// [m/s²] (ArduPilot: 3 m/s²).
pub const ACCEL_MAX_M_S2: f64 = 3.0;
/// How long both must hold [s] (ArduPilot: 2 s).
pub const TRIGGER_S: f64 = 2.0;
/// Arming is refused this long after a crash [s]: the ground station sees why before anyone
/// tries again, and a bounce or a tumbling airframe cannot be re-armed by a script's retry loop.
pub const ARM_LOCKOUT_S: f64 = 10.0;
const ACCEL_TAU_S: f64 = 1.0 / (2.0 * std::f64::consts::PI);

#[derive(Debug, Clone, Default)]
pub struct CrashCheck {
    accel_ef_lp: Vector3<f64>,
    over_s: f64,
}

impl CrashCheck {
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// One step: `checking` (armed, attitude-controlled, not in an aerobatic maneuver),
    /// `q_ref`/`q_eb` reference and estimated attitude, `accel_b` the specific force in B and
    /// `g` the gravity [m/s²]. `true` once the crash is detected.
    pub fn update(&mut self, checking: bool, q_ref: &UnitQuaternion<f64>, q_eb: &UnitQuaternion<f64>, accel_b_m_s2: &Vector3<f64>, g_m_s2: f64, dt_s: f64) -> bool {
        // Earth-frame acceleration: the specific force rotated to E, plus gravity (NED, down +).
        let a = q_eb * accel_b_m_s2 + Vector3::new(0.0, 0.0, g_m_s2);
        if a.iter().all(|x| x.is_finite()) {
            self.accel_ef_lp += (a - self.accel_ef_lp) * (dt_s / ACCEL_TAU_S).min(1.0);
        }
        if !checking {
            self.over_s = 0.0;
            return false;
        }
        let err = q_ref.angle_to(q_eb);
        let still = self.accel_ef_lp.norm() < ACCEL_MAX_M_S2;
        self.over_s = if still && err > ANGLE_ERROR_RAD { self.over_s + dt_s } else { 0.0 };
        self.over_s >= TRIGGER_S
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.80665;
    const DT: f64 = 0.02;

    fn run(c: &mut CrashCheck, q_ref: UnitQuaternion<f64>, q: UnitQuaternion<f64>, f_b: Vector3<f64>, s: f64) -> bool {
        (0..(s / DT).round() as usize).fold(false, |hit, _| c.update(true, &q_ref, &q, &f_b, G, DT) || hit)
    }

    #[test]
    fn tipped_over_at_rest_is_a_crash_after_two_seconds() {
        let level = UnitQuaternion::identity();
        // Lying on its side: 90° roll, the ground carrying 1 g along body y.
        let side = UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        let f_b = side.inverse() * Vector3::new(0.0, 0.0, -G);
        let mut c = CrashCheck::default();
        assert!(!run(&mut c, level, side, f_b, 1.9));
        assert!(run(&mut c, level, side, f_b, 0.2));
    }

    #[test]
    fn an_attitude_error_in_the_air_accelerates_and_is_no_crash() {
        let level = UnitQuaternion::identity();
        // 35° roll holding height: thrust g/cos along −z_B, 6.9 m/s² sideways in E.
        let q = UnitQuaternion::from_euler_angles(35f64.to_radians(), 0.0, 0.0);
        let f_b = Vector3::new(0.0, 0.0, -G / 35f64.to_radians().cos());
        let mut c = CrashCheck::default();
        assert!(!run(&mut c, level, q, f_b, 10.0));
        // Falling (no thrust at all) with any attitude: 1 g in E.
        let mut c = CrashCheck::default();
        assert!(!run(&mut c, level, UnitQuaternion::from_euler_angles(2.0, 0.0, 0.0), Vector3::zeros(), 10.0));
        // Hovering level, on the reference: nothing.
        let mut c = CrashCheck::default();
        assert!(!run(&mut c, level, level, Vector3::new(0.0, 0.0, -G), 10.0));
    }
}
