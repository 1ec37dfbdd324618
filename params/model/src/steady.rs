//! Steady straight flight along a path inclined by a descent angle γ (γ = 0 level, γ > 0
//! descending), regular or inverted, in still air: the force balance of thrust along −zB,
//! weight and the fuselage drag of [`crate::drag`], with the collective of [`crate::rotor`].
//!
//! In a dive the weight component m·g·sin γ along the path pays (part of) the drag, so the disc
//! tilts less into the flow, the flow through the disc wB rises and the collective falls: this is
//! why the thesis's speed gains before aerobatics are dives (level flight needs δcol 0.9 at 26.7 m/s
//! and the full servo range at 28.1 m/s; the aileron roll enters at ≈29 m/s).

use crate::error::{finite, ModelError};
use crate::HeliModel;
use akro_params::G_M_S2;

/// A steady straight-flight point (heading along +x, the path in the x–z plane).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyFlight {
    /// Body pitch angle θ [rad] (nose down < 0), before the roll by π when inverted.
    pub pitch_rad: f64,
    /// Angle between the thrust axis and the vertical, toward the flight direction [rad].
    pub tilt_rad: f64,
    /// Thrust along −zB [N] (negative inverted).
    pub thrust_n: f64,
    /// Collective [normalised], not limited to the servo range.
    pub d_col: f64,
    pub inflow_m_s: f64,
    /// Body-axis air velocity (u, v, w) [m/s].
    pub vel_b_m_s: [f64; 3],
}

impl HeliModel {
    /// Steady flight at airspeed `speed_m_s` along a path descending at `gamma_rad`.
    pub fn steady_flight(&self, speed_m_s: f64, gamma_rad: f64, inverted: bool) -> Result<SteadyFlight, ModelError> {
        self.straight_flight(speed_m_s, gamma_rad, 0.0, inverted)
    }

    /// Straight flight as [`Self::steady_flight`], accelerating at `accel_m_s2` along the path
    /// (the speed changes of eqs. 6.18–6.20: the thrust also supplies m·a).
    pub fn straight_flight(&self, speed_m_s: f64, gamma_rad: f64, accel_m_s2: f64, inverted: bool) -> Result<SteadyFlight, ModelError> {
        finite("accel_m_s2", accel_m_s2)?;
        finite("speed_m_s", speed_m_s)?;
        finite("gamma_rad", gamma_rad)?;
        if !(0.0..=60.0).contains(&speed_m_s) {
            return Err(ModelError::OutOfRange { name: "speed_m_s", value: speed_m_s, range: "[0, 60] m/s" });
        }
        if gamma_rad.abs() > 1.2 {
            return Err(ModelError::OutOfRange { name: "gamma_rad", value: gamma_rad, range: "[-1.2, 1.2] rad" });
        }
        let (sg, cg) = gamma_rad.sin_cos();
        let weight = self.mass_kg * G_M_S2;
        let mut theta = 0.0;
        let mut thrust = weight;
        let mut converged = false;
        // Fixed point on θ: the drag direction is fixed (opposite the path), only the blend of
        // its body-axis coefficients depends on θ; it converges in a few iterations.
        for _ in 0..50 {
            let vel_b = body_velocity(speed_m_s, gamma_rad, theta, inverted);
            let d_b = self.drag.force_b(vel_b);
            let mag = (d_b[0] * d_b[0] + d_b[1] * d_b[1] + d_b[2] * d_b[2]).sqrt();
            // Drag in NED is −mag along the path (cos γ, 0, sin γ).
            let (dx, dz) = (-mag * cg, -mag * sg);
            // Thrust force F = m·a − (W + D), W = (0, 0, m g).
            let ma = self.mass_kg * accel_m_s2;
            let (fx, fz) = (ma * cg - dx, ma * sg - (weight + dz));
            let f = fx.hypot(fz);
            let new_theta = (-fx).atan2(-fz);
            thrust = f;
            let done = (new_theta - theta).abs() < 1e-13;
            theta = new_theta;
            if done {
                converged = true;
                break;
            }
        }
        if !converged || !theta.is_finite() {
            return Err(ModelError::NoConvergence { speed_m_s, gamma_rad });
        }
        let vel_b = body_velocity(speed_m_s, gamma_rad, theta, inverted);
        let t = if inverted { -thrust } else { thrust };
        let c = self.rotor.collective_for_thrust(t, vel_b[2], vel_b[0].hypot(vel_b[1]));
        Ok(SteadyFlight { pitch_rad: theta, tilt_rad: -theta, thrust_n: t, d_col: c.d_col, inflow_m_s: c.inflow_m_s, vel_b_m_s: vel_b })
    }

    /// Highest level-flight speed (regular, forward) whose collective stays within `d_col_max`
    /// [m/s], by bisection on [0, 60] m/s (the level collective rises monotonically above its
    /// minimum near 8 m/s).
    pub fn level_speed_limit_m_s(&self, d_col_max: f64) -> Result<f64, ModelError> {
        finite("d_col_max", d_col_max)?;
        let col = |v: f64| self.steady_flight(v, 0.0, false).map(|s| s.d_col);
        if col(0.0)? > d_col_max {
            return Ok(0.0);
        }
        let (mut lo, mut hi) = (8.0, 60.0);
        if col(hi)? <= d_col_max {
            return Ok(hi);
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if col(mid)? <= d_col_max {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(lo)
    }

    /// Smallest descent angle [rad] ≥ 0 at which steady flight at `speed_m_s` needs a collective
    /// within `d_col_max`; None if even a 1.0 rad dive does not suffice.
    pub fn min_descent_angle_rad(&self, speed_m_s: f64, d_col_max: f64) -> Result<Option<f64>, ModelError> {
        finite("d_col_max", d_col_max)?;
        let col = |g: f64| self.steady_flight(speed_m_s, g, false).map(|s| s.d_col);
        if col(0.0)? <= d_col_max {
            return Ok(Some(0.0));
        }
        if col(1.0)? > d_col_max {
            return Ok(None);
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if col(mid)? <= d_col_max {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(Some(hi))
    }
}

/// Body-axis air velocity of flight along the path (cos γ, 0, sin γ)·V at pitch θ.
fn body_velocity(v: f64, gamma: f64, theta: f64, inverted: bool) -> [f64; 3] {
    let u = v * (gamma + theta).cos();
    let w = v * (gamma + theta).sin();
    if inverted {
        [u, 0.0, -w]
    } else {
        [u, 0.0, w]
    }
}

#[cfg(test)]
mod tests {
    use crate::HeliModel;
    use akro_params::HeliParams;

    fn model() -> HeliModel {
        HeliModel::at_params_altitude(&HeliParams::akroheli())
    }

    #[test]
    fn level_flight_reproduces_tilt_law_and_plant_trims() {
        let m = model();
        let hover = m.steady_flight(0.0, 0.0, false).unwrap();
        assert!((hover.d_col - 0.346).abs() < 0.005 && hover.pitch_rad == 0.0, "{hover:?}");
        // Forward 10 m/s: tilt 0.075 rad (eq. 5.16, NOTES §1).
        let s = m.steady_flight(10.0, 0.0, false).unwrap();
        assert!((s.tilt_rad - 0.075).abs() < 1e-3, "{s:?}");
        // Consistent physics (disc tilted into the flow, wB = −V sin α): δcol 0.278 / 0.259 /
        // 0.333 at 5 / 10 / 15 m/s, the plant's trims (NOTES's 0.27 / 0.21 / 0.19 are edge-on).
        for (v, want) in [(5.0, 0.278), (10.0, 0.259), (15.0, 0.333)] {
            let d = m.steady_flight(v, 0.0, false).unwrap().d_col;
            assert!((d - want).abs() < 0.003, "{v} m/s: {d}");
        }
        // Inverted flight mirrors the collective.
        let inv = m.steady_flight(10.0, 0.0, true).unwrap();
        assert!((inv.d_col + s.d_col).abs() < 1e-9, "{inv:?}");
    }

    #[test]
    fn diving_lowers_the_collective_and_the_level_limit_is_found() {
        let m = model();
        let level = m.level_speed_limit_m_s(0.9).unwrap();
        let at = m.steady_flight(level, 0.0, false).unwrap().d_col;
        assert!((at - 0.9).abs() < 1e-6 && level > 15.0 && level < 30.0, "{level} {at}");
        let v = level + 3.0;
        let g = m.min_descent_angle_rad(v, 0.9).unwrap().expect("a dive reaches it");
        assert!(g > 0.0 && g < 0.5, "{g}");
        assert!((m.steady_flight(v, g, false).unwrap().d_col - 0.9).abs() < 1e-6);
        assert!(m.steady_flight(v, g + 0.05, false).unwrap().d_col < 0.9);
        assert_eq!(m.min_descent_angle_rad(10.0, 0.9).unwrap(), Some(0.0));
    }

    #[test]
    fn accelerating_needs_more_collective_and_tilt() {
        let m = model();
        let s = m.steady_flight(20.0, 0.0, false).unwrap();
        let a = m.straight_flight(20.0, 0.0, 1.0, false).unwrap();
        let d = m.straight_flight(20.0, 0.0, -1.0, false).unwrap();
        assert!(a.d_col > s.d_col + 0.05 && d.d_col < s.d_col - 0.05, "{a:?} {s:?} {d:?}");
        assert!(a.tilt_rad > s.tilt_rad && d.tilt_rad < s.tilt_rad);
        // Horizontal balance: T sin θ = m a + D.
        let drag = m.drag.force_b(s.vel_b_m_s);
        let dmag = drag[0].hypot(drag[2]);
        let a_tilt = (m.mass_kg * 1.0 + m.drag.force_b(a.vel_b_m_s)[0].hypot(m.drag.force_b(a.vel_b_m_s)[2])) / a.thrust_n;
        assert!((a.tilt_rad.sin() - a_tilt).abs() < 1e-9 && (s.tilt_rad.sin() - dmag / s.thrust_n).abs() < 1e-9);
    }

    #[test]
    fn bad_requests_are_typed_errors() {
        let m = model();
        assert!(m.steady_flight(f64::NAN, 0.0, false).is_err());
        assert!(m.steady_flight(-1.0, 0.0, false).is_err());
        assert!(m.steady_flight(10.0, 2.0, false).is_err());
    }
}
