//! Guidance through the aerobatic maneuvers (issue 16; beyond the thesis, which flies them open
//! loop, 8.3.4, and re-anchors the path afterwards; as the Stanford autonomous helicopter did).
//!
//! While f_akro > 0 the thesis's guidance (7.4) is faded out; this loop is faded in with f_akro
//! (full weight from f_akro = 1/3 on, see `TrackingConfig::w_full`). It tracks the whole
//! reference R*: from the position and velocity errors s* − ŝ, v* − v̂ (NED, where they are
//! smooth however fast the body turns) a PD + I law gives the acceleration wanted, which is
//! resolved in the reference body axes B* (q*_EB of the sample), where a helicopter's means of
//! acceleration do not depend on how it is oriented in the world:
//! - along 3B* (the rotor axis), the thrust: the collective for f* − a₃ minus the one for f*
//!   (the rotor model, eq. 4.59, at the flow through the corrected disc). In body axes the
//!   collective always pushes along −3B; upside down that is towards the ground, so the sign
//!   change of inverted flight (7.57) is in the frame, not in a switch;
//! - along 1B* and 2B*, by tilting the thrust vector: a small rotation of q* about 2B* (ΔΘ) and
//!   1B* (ΔΦ) with ΔΘ = −a₁/f*, ΔΦ = a₂/f* for the reference specific thrust f* (negative when the
//!   rotor pulls the other way). Near zero thrust (knife edge, the top of a hammerhead) tilting
//!   achieves nothing: the inverse is regularised, f*/(f*² + f₀²), so the corrections fade there;
//!   they are also weighted down while the body turns fast.
//!
//! The rate feed-forward ω* and the nominal controls stay as planned; the tilt is shaped by a
//! second-order filter (size, rate and acceleration limits: gyro range, servo steps) and its rate
//! is fed forward as body rate and cyclic; the collective correction is limited in size and rate;
//! the integral holds while the collective is at the servo limit (anti-windup). Correcting
//! position and velocity along all three axes of the plan is the energy management: a helicopter
//! low and slow at the top of a loop gets more thrust and less pitch-back, so that the exit point
//! and speed are the planned ones.

use akro_traj::{NominalControls, Reference};
use nalgebra::{UnitQuaternion, Vector3};

/// Gains and limits of the maneuver tracking.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingConfig {
    /// Position / velocity gains of the acceleration correction [1/s², 1/s] (ω_n = 1.5 rad/s,
    /// ζ = 0.9: well below the attitude loop's bandwidth; chosen on `akro-maneuver-table`, where
    /// higher gains no longer shrink the path deviation and raise the exit attitude error).
    pub kp: f64,
    pub kd: f64,
    /// Integral gain [1/s³] (a thrust-model error of the plant).
    pub ki: f64,
    /// Largest acceleration correction (norm) [m/s²].
    pub max_acc_m_s2: f64,
    /// Largest attitude correction ΔΘ, ΔΦ [rad] and its rate [rad/s] (the gyros clip at
    /// 2.12 rad/s and the maneuvers use up to 2.0: the correction is also weighted down with the
    /// body rate, see `att_rate_scale_rad_s`).
    pub max_att_rad: f64,
    pub max_att_rate_rad_s: f64,
    /// Largest angular acceleration of the attitude correction [rad/s²] and the natural
    /// frequency of its shaping filter [rad/s].
    pub max_att_acc_rad_s2: f64,
    pub shape_omega_rad_s: f64,
    /// Largest collective correction and its rate [1/s].
    pub max_col: f64,
    pub max_col_rate_per_s: f64,
    /// Regularisation of the thrust-vector inverse [m/s²].
    pub f0_m_s2: f64,
    /// The tracking has full weight from f_akro = 1/w_full on.
    pub w_full: f64,
    /// Body rate at which the attitude corrections are halved [rad/s] (in a 2 rad/s roll).
    pub att_rate_scale_rad_s: f64,
}

impl Default for TrackingConfig {
    fn default() -> Self {
        Self {
            kp: 2.25,
            kd: 2.7,
            ki: 0.5,
            max_acc_m_s2: 12.0,
            max_att_rad: 0.35,
            max_att_rate_rad_s: 0.6,
            max_att_acc_rad_s2: 3.0,
            shape_omega_rad_s: 6.0,
            max_col: 0.5,
            max_col_rate_per_s: 4.0,
            f0_m_s2: 4.0,
            att_rate_scale_rad_s: 2.0,
            w_full: 3.0,
        }
    }
}

/// What the tracking adds this tick (already weighted by f_akro).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingOutput {
    /// Rotation to apply on the right of q_ref (about the reference body axes).
    pub dq: UnitQuaternion<f64>,
    /// Rate of that rotation (feed-forward for the attitude loop) [rad/s].
    pub omega_b_rad_s: [f64; 3],
    /// Cyclic feed-forward of that rate [δlat, δlon] (the inverse roll/pitch models, eqs. 4.83,
    /// 4.87: without it the attitude loop lags a 0.5 rad/s correction by ≈ 0.15 rad).
    pub d_cyclic: [f64; 2],
    /// Collective correction.
    pub d_col: f64,
}

impl TrackingOutput {
    pub const NONE: TrackingOutput = TrackingOutput { dq: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)), omega_b_rad_s: [0.0; 3], d_cyclic: [0.0; 2], d_col: 0.0 };
}

/// A correction angle shaped by a critically damped second-order filter with rate and
/// acceleration limits: continuous rate (the cyclic feed-forward of the rate is continuous, no
/// servo steps), bounded acceleration.
#[derive(Debug, Clone, Copy, Default)]
struct Shaped {
    angle: f64,
    rate: f64,
}

impl Shaped {
    /// One step towards `target`; returns the angular acceleration used.
    fn step(&mut self, target: f64, c: &TrackingConfig, dt_s: f64) -> f64 {
        let w = c.shape_omega_rad_s;
        let acc = (w * w * (target - self.angle) - 2.0 * w * self.rate).clamp(-c.max_att_acc_rad_s2, c.max_att_acc_rad_s2);
        let rate = (self.rate + acc * dt_s).clamp(-c.max_att_rate_rad_s, c.max_att_rate_rad_s);
        let acc = (rate - self.rate) / dt_s;
        self.rate = rate;
        self.angle += rate * dt_s;
        acc
    }
}

/// The tracking loop's state: the shaped attitude corrections, the collective correction and
/// the integral of the position error.
#[derive(Debug, Clone)]
pub struct ManeuverTracking {
    cfg: TrackingConfig,
    ctl: NominalControls,
    servo_limit: f64,
    d_theta: Shaped,
    d_phi: Shaped,
    d_col: f64,
    /// ∫(s* − ŝ) dt in NED [m·s].
    int_ned: Vector3<f64>,
}

fn step_towards(cur: f64, target: f64, max_step: f64) -> f64 {
    cur + (target - cur).clamp(-max_step, max_step)
}

impl ManeuverTracking {
    pub fn new(cfg: TrackingConfig, params: &akro_params::HeliParams) -> Self {
        Self { cfg, ctl: NominalControls::new(params), servo_limit: params.servo.limit, d_theta: Shaped::default(), d_phi: Shaped::default(), d_col: 0.0, int_ned: Vector3::zeros() }
    }

    /// One tick on the reference `r` with the estimate (NED), period `dt_s`; `u_col_nom` is the
    /// open-loop collective the correction is added to (for the saturation check).
    pub fn update(&mut self, r: &Reference, pos_hat_ned_m: [f64; 3], vel_hat_ned_m_s: [f64; 3], u_col_nom: f64, dt_s: f64) -> TrackingOutput {
        let f = r.f_akro.clamp(0.0, 1.0);
        let est_ok = pos_hat_ned_m.iter().chain(vel_hat_ned_m_s.iter()).all(|v| v.is_finite());
        let c = self.cfg;
        if !(dt_s > 0.0) {
            return TrackingOutput::NONE;
        }
        let q_be = crate::reference::q_nom_eb(r).inverse();
        let vel_b = q_be * Vector3::from(r.vel_ned_m_s);
        if f == 0.0 || !est_ok {
            // Outside the maneuvers (or no estimate): what is left of the attitude correction
            // decays through its filter (no step), the rest starts from zero next time.
            self.d_col = 0.0;
            self.int_ned = Vector3::zeros();
            if self.d_theta.angle.abs() + self.d_phi.angle.abs() < 1e-4 && self.d_theta.rate.abs() + self.d_phi.rate.abs() < 1e-3 {
                self.reset();
                return TrackingOutput::NONE;
            }
            let acc = [self.d_phi.step(0.0, &c, dt_s), self.d_theta.step(0.0, &c, dt_s)];
            return self.output(acc, 0.0, &vel_b);
        }
        // Weight of the tracking: full from f_akro = 1/w_full on. The thesis's loops fade out as
        // (1 − f)², states and errors (7.3): weighting this one by f alone left a gap in the
        // middle of the fade-in (a weak plant sank at 3 m/s into the maneuver).
        let w = (f * c.w_full).min(1.0);
        // The acceleration wanted, in NED: the errors are smooth there (the body axes turn at up
        // to 2 rad/s in a roll, the error does not).
        let e_p = Vector3::from(r.pos_ned_m) - Vector3::from(pos_hat_ned_m);
        let e_v = Vector3::from(r.vel_ned_m_s) - Vector3::from(vel_hat_ned_m_s);
        let a_raw = c.kp * e_p + c.kd * e_v + c.ki * self.int_ned;
        let a_ned = if a_raw.norm() > c.max_acc_m_s2 { a_raw * (c.max_acc_m_s2 / a_raw.norm()) } else { a_raw };
        let a_b = q_be * a_ned;
        // Specific thrust of the plan (eq. 4.59, at the reference flow).
        let f_star = self.ctl.specific_thrust(r.u_nom[2], vel_b.into());
        // Tilting the thrust: ΔΘ = −a₁/f*, ΔΦ = a₂/f*, regularised near f* = 0, and weighted down
        // while the body turns fast (the target turns with it: a 0.3 rad correction in a 2 rad/s
        // roll would ask 0.6 rad/s on top of the gyros' range; there the collective sweeping
        // through every direction does the work).
        let w_rate = Vector3::from(r.omega_b_rad_s).norm() / c.att_rate_scale_rad_s;
        let w_att = 1.0 / (1.0 + w_rate * w_rate);
        let inv = w_att * f_star / (f_star * f_star + c.f0_m_s2 * c.f0_m_s2);
        // The weight is applied before the filter, so that the fading is shaped too.
        let th_target = w * (-a_b.x * inv).clamp(-c.max_att_rad, c.max_att_rad);
        let ph_target = w * (a_b.y * inv).clamp(-c.max_att_rad, c.max_att_rad);
        let acc = [self.d_phi.step(ph_target, &c, dt_s), self.d_theta.step(th_target, &c, dt_s)];
        // Thrust along −3B: accelerating along +3B needs less of it. The collective for it is
        // taken at the flow through the corrected disc: at 20 m/s a 0.1 rad nose-down correction
        // is 2 m/s of body-axis w, which the open-loop collective would lose as thrust.
        let dq = UnitQuaternion::from_euler_angles(self.d_phi.angle, self.d_theta.angle, 0.0);
        let vel_b_corr = dq.inverse() * vel_b;
        let col_target = (self.ctl.delta_col(f_star - a_b.z, vel_b_corr.into()) - self.ctl.delta_col(f_star, vel_b.into())).clamp(-c.max_col, c.max_col);
        let col_target = if col_target.is_finite() { col_target } else { 0.0 };
        self.d_col = step_towards(self.d_col, col_target, c.max_col_rate_per_s * dt_s);
        // Anti-windup: the integral holds while the collective is at the servo limit, or the
        // acceleration at its own.
        let raw = u_col_nom + w * self.d_col;
        if raw.abs() < self.servo_limit && a_raw.norm() <= c.max_acc_m_s2 {
            self.int_ned += e_p * dt_s;
        }
        self.output(acc, w * self.d_col, &vel_b)
    }

    /// The output of this tick: the shaped corrections with their rates, and the cyclic for
    /// those rates and accelerations `acc` [roll, pitch].
    fn output(&self, acc: [f64; 2], d_col: f64, vel_b: &Vector3<f64>) -> TrackingOutput {
        let (p, q) = (self.d_phi.rate, self.d_theta.rate);
        TrackingOutput {
            dq: UnitQuaternion::from_euler_angles(self.d_phi.angle, self.d_theta.angle, 0.0),
            omega_b_rad_s: [p, q, 0.0],
            d_cyclic: [self.ctl.delta_lat(p, acc[0], 0.0, vel_b.x, vel_b.y), self.ctl.delta_lon(q, acc[1], 0.0, vel_b.x, vel_b.y)],
            d_col,
        }
    }

    pub fn reset(&mut self) {
        self.d_theta = Shaped::default();
        self.d_phi = Shaped::default();
        self.d_col = 0.0;
        self.int_ned = Vector3::zeros();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::quat_array;
    use akro_params::HeliParams;

    /// A hover reference at the origin, upright or upside down (rolled by π), f_akro = `f`.
    fn hover(inverted: bool, f: f64) -> Reference {
        let p = HeliParams::akroheli();
        let col = NominalControls::new(&p).hover_col(inverted);
        let mut r = crate::flight_core::hover_sample([0.0; 3], 0.0, col, [0.0; 3], akro_traj::MoveKind::Loop);
        if inverted {
            r.node.q_eb = quat_array(&UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0));
            r.node.inverted = true;
        }
        r.node.f_akro = f;
        r.node.aerobatic = true;
        r
    }

    fn tracking() -> ManeuverTracking {
        ManeuverTracking::new(TrackingConfig::default(), &HeliParams::akroheli())
    }

    /// Specific force of the corrected thrust in NED (direction of the thrust times its sign).
    fn thrust_ned(r: &Reference, o: &TrackingOutput) -> Vector3<f64> {
        let p = HeliParams::akroheli();
        let f = NominalControls::new(&p).specific_thrust(r.u_nom[2] + o.d_col, [0.0; 3]);
        (crate::reference::q_nom_eb(r) * o.dq) * Vector3::new(0.0, 0.0, -f)
    }

    #[test]
    fn below_the_plan_more_thrust_upright_and_inverted() {
        for inverted in [false, true] {
            let r = hover(inverted, 1.0);
            let mut t = tracking();
            // 1 m below the reference (NED z + 1), at rest.
            let o = t.update(&r, [0.0, 0.0, 1.0], [0.0; 3], r.u_nom[2], 0.02);
            // Upright more collective, inverted less (more negative): up in both cases.
            assert!(if inverted { o.d_col < 0.0 } else { o.d_col > 0.0 }, "inverted {inverted}: {o:?}");
            let up = -(thrust_ned(&r, &o).z + akro_params::G_M_S2);
            assert!(up > 0.5, "inverted {inverted}: net upward specific force {up}");
        }
    }

    #[test]
    fn behind_the_plan_the_thrust_leans_towards_it_upright_and_inverted() {
        for inverted in [false, true] {
            let r = hover(inverted, 1.0);
            let mut t = tracking();
            let mut o = TrackingOutput::NONE;
            // 2 m south of the reference: the correction leans the thrust north (built up through
            // the shaping filter).
            for _ in 0..50 {
                o = t.update(&r, [-2.0, 0.0, 0.0], [0.0; 3], r.u_nom[2], 0.02);
            }
            let f = thrust_ned(&r, &o);
            assert!(f.x > 1.0 && f.y.abs() < 1e-9, "inverted {inverted}: {f:?}");
            assert!(o.dq.angle() <= TrackingConfig::default().max_att_rad + 1e-9);
        }
    }

    #[test]
    fn outside_the_maneuvers_nothing_and_the_correction_decays_without_a_step() {
        let mut t = tracking();
        let r0 = hover(false, 0.0);
        assert_eq!(t.update(&r0, [-2.0, 0.0, 1.0], [0.0; 3], 0.5, 0.02), TrackingOutput::NONE);
        let r1 = hover(false, 1.0);
        let mut last = TrackingOutput::NONE;
        for _ in 0..100 {
            last = t.update(&r1, [-2.0, 0.0, 0.0], [0.0; 3], 0.5, 0.02);
        }
        assert!(last.dq.angle() > 0.05);
        // f_akro back to 0: the attitude correction decays through the filter, its rate bounded.
        let mut prev = last.dq;
        for k in 0..200 {
            let o = t.update(&r0, [-2.0, 0.0, 0.0], [0.0; 3], 0.5, 0.02);
            assert_eq!(o.d_col, 0.0);
            assert!(o.dq.angle_to(&prev) <= TrackingConfig::default().max_att_rate_rad_s * 0.02 + 1e-9, "tick {k}");
            prev = o.dq;
        }
        assert_eq!(t.update(&r0, [-2.0, 0.0, 0.0], [0.0; 3], 0.5, 0.02), TrackingOutput::NONE);
    }

    #[test]
    fn a_non_finite_estimate_adds_nothing() {
        let mut t = tracking();
        let r = hover(false, 1.0);
        let o = t.update(&r, [f64::NAN, 0.0, 0.0], [0.0; 3], 0.5, 0.02);
        assert_eq!(o, TrackingOutput::NONE);
    }

    #[test]
    fn the_collective_correction_is_bounded_and_the_integral_holds_at_the_servo_limit() {
        let mut t = tracking();
        let r = hover(false, 1.0);
        for _ in 0..500 {
            let o = t.update(&r, [0.0, 0.0, 50.0], [0.0; 3], 1.0, 0.02);
            assert!(o.d_col.abs() <= TrackingConfig::default().max_col + 1e-12);
        }
        // At the servo limit the whole time: no integral built up.
        assert_eq!(t.int_ned, Vector3::zeros());
    }
}
