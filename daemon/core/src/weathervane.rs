//! Weathervane: in a position hold, turn the nose into the wind (ArduPilot's AC_WeatherVane,
//! PX4's WeatherVane: a yaw rate from the roll the position loop needs). A helicopter holding
//! position in a crosswind must bank into it; yawing towards the bank turns the wind into a
//! headwind, the axis the loops hold best (docs/akrod.md "Position hold figures": at 10 m/s
//! crosswind 3.2 m RMS nose north, 1.2 m nose into the wind).
//!
//! The offset is a rotation of the hold's reference about the earth's vertical: position, trim
//! (body-axis u_nom) and the heave reference are heading independent in a hover, so only the
//! nominal attitude, the guidance frame X and the yaw rate change. It starts at 0 with every new
//! trajectory (they are compiled from the current heading).

use crate::reference::{phase, q_nom_eb, q_xe, quat_array, Phase};
use akro_traj::Reference;
use nalgebra::{UnitQuaternion, Vector3};

/// Roll the loops add beyond which the vane turns [rad] (PX4 WV_ROLL_MIN: 1°).
pub const ROLL_DEADZONE_RAD: f64 = 0.0175;
/// Largest weathervane yaw rate [rad/s] (≈ 30°/s, half the pilot's stick rate as ArduPilot).
pub const MAX_RATE_RAD_S: f64 = 0.5;
/// A hold: reference horizontal speed below this [m/s].
pub const HOLD_SPEED_M_S: f64 = 0.3;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WeatherVane {
    /// Heading added to the hold's reference [rad], in (−π, π].
    pub yaw_offset_rad: f64,
    /// Its rate this tick [rad/s].
    pub rate_rad_s: f64,
}

impl WeatherVane {
    /// A hold the vane may turn: guided flight, not aerobatic or inverted, standing still.
    pub fn holding(r: &Reference) -> bool {
        phase(r) == Phase::Flight && !r.aerobatic && !r.inverted && r.f_akro == 0.0 && r.vel_ned_m_s[0].hypot(r.vel_ned_m_s[1]) < HOLD_SPEED_M_S
    }

    /// One tick of `dt_s`: `feedback_roll_rad` = roll of the commanded attitude relative to the
    /// nominal one at the previous tick (positive = banked right = wind from the right).
    pub fn update(&mut self, gain: f64, holding: bool, feedback_roll_rad: f64, dt_s: f64) {
        use std::f64::consts::PI;
        let excess = (feedback_roll_rad.abs() - ROLL_DEADZONE_RAD).max(0.0) * feedback_roll_rad.signum();
        self.rate_rad_s = if holding && gain > 0.0 && excess.is_finite() {
            (gain * excess).clamp(-MAX_RATE_RAD_S, MAX_RATE_RAD_S)
        } else {
            // Out of the hold (the mission goes on along its own heading): the offset is turned
            // back the short way at the vane's rate limit.
            let back = -(self.yaw_offset_rad + PI).rem_euclid(2.0 * PI) + PI;
            (back / dt_s.max(1e-6)).clamp(-MAX_RATE_RAD_S, MAX_RATE_RAD_S)
        };
        let y = (self.yaw_offset_rad + self.rate_rad_s * dt_s + PI).rem_euclid(2.0 * PI) - PI;
        self.yaw_offset_rad = if y.abs() < 1e-12 { 0.0 } else { y };
    }

    /// `r` turned by the offset about the earth's vertical, with the vane's yaw rate added.
    pub fn apply(&self, r: &Reference) -> Reference {
        if self.yaw_offset_rad == 0.0 && self.rate_rad_s == 0.0 {
            return *r;
        }
        let q_z = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), self.yaw_offset_rad);
        let mut out = *r;
        let q_nom = q_z * q_nom_eb(r);
        out.node.q_eb = quat_array(&q_nom);
        out.node.q_xe = quat_array(&(q_z * q_xe(r)));
        let w_b = q_nom.inverse() * Vector3::new(0.0, 0.0, self.rate_rad_s);
        for k in 0..3 {
            out.node.omega_b_rad_s[k] += w_b[k];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turns_towards_the_bank_beyond_the_deadzone_only_in_a_hold() {
        let mut w = WeatherVane::default();
        w.update(1.0, true, 0.01, 0.02);
        assert_eq!(w.rate_rad_s, 0.0, "inside the deadzone");
        w.update(1.0, true, 0.1, 0.02);
        assert!((w.rate_rad_s - (0.1 - ROLL_DEADZONE_RAD)).abs() < 1e-12);
        w.update(1.0, true, -2.0, 0.02);
        assert_eq!(w.rate_rad_s, -MAX_RATE_RAD_S);
        let y = w.yaw_offset_rad;
        assert!(y < 0.0);
        w.update(1.0, false, 0.3, 0.02);
        assert!(w.rate_rad_s > 0.0 && w.rate_rad_s <= MAX_RATE_RAD_S, "out of a hold: turned back");
        for _ in 0..200 {
            w.update(1.0, false, 0.3, 0.02);
        }
        assert_eq!((w.yaw_offset_rad, w.rate_rad_s), (0.0, 0.0), "back to the trajectory's heading");
        w.update(0.0, true, 0.3, 0.02);
        assert_eq!(w.rate_rad_s, 0.0, "gain 0 = off");
    }
}
