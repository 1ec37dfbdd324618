//! Guidance controller (thesis 7.4, Fig. 7.6): position error in the tracking error frame X
//! (eqs. 7.18–7.20), position controllers K_Xis giving the adjusted reference velocity (7.21),
//! velocity controllers K_Xiv giving the attitude corrections (7.22), and calcQuatRef
//! (7.24–7.32). Everything is faded by (1 − f_akro) around aerobatics, states included (7.3).

use crate::geometry::corrected_attitude;
use crate::reference::{q_nom_eb, q_xe};
use akro_control::DiscreteSs;
use akro_traj::Reference;
use nalgebra::{UnitQuaternion, Vector3};

/// Output limits of the guidance loops (the H∞ loops are linear; these keep a large offset — a
/// re-anchoring miss, a GPS step — from commanding an unflyable attitude).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuidanceConfig {
    /// Largest horizontal / vertical velocity correction from the position loops [m/s].
    pub max_vel_corr_h_m_s: f64,
    pub max_vel_corr_v_m_s: f64,
    /// Largest attitude correction ΔΘ, ΔΦ from the velocity loops [rad].
    pub max_att_corr_rad: f64,
}

impl Default for GuidanceConfig {
    fn default() -> Self {
        Self {
            max_vel_corr_h_m_s: 4.0,
            max_vel_corr_v_m_s: 2.0,
            max_att_corr_rad: 0.45,
        }
    }
}

/// Guidance outputs for the attitude and heave controllers (and telemetry).
#[derive(Debug, Clone, Copy)]
pub struct GuidanceOutput {
    pub q_ref: UnitQuaternion<f64>,
    /// w_ref along 3X [m/s] (eq. 7.21, third component).
    pub w_ref_m_s: f64,
    /// Estimated velocity along 3X [m/s] (the heave loop's measurement).
    pub w_hat_m_s: f64,
    /// Position error [s_BX]_X (eq. 7.19) and adjusted reference velocity in X (7.21).
    pub pos_err_x_m: [f64; 3],
    pub vel_ref_x_m_s: [f64; 3],
    /// ΔΘ^YX, ΔΦ^YX [rad].
    pub d_theta_rad: f64,
    pub d_phi_rad: f64,
    /// ΔΘ or ΔΦ held at `max_att_corr_rad` this tick (the loops want more attitude than allowed).
    pub att_corr_saturated: bool,
}

/// Position loops 1X, 2X, 3X (1 in, 1 out each) and velocity loops 1X, 2X (1 in, 1 out).
#[derive(Debug, Clone)]
pub struct Guidance {
    cfg: GuidanceConfig,
    pos: [DiscreteSs; 3],
    vel: [DiscreteSs; 2],
    f_akro_prev: f64,
    /// Gain on the velocity loops' error this tick, slewed toward `vel_gain_target`
    /// (`LimitsConfig::hold_vel_gain` in a position hold, 1 elsewhere).
    vel_gain: f64,
    vel_gain_target: f64,
    /// Largest change of `vel_gain` per tick.
    vel_gain_step: f64,
}

fn clamp_commit(k: &mut DiscreteSs, e: f64, lim: f64) -> f64 {
    // A non-finite error is refused: no output, state untouched this tick.
    let y = k.output(&[e]).map_or(0.0, |y| y[0]);
    let c = y.clamp(-lim, lim);
    // Anti-windup: hold the state while the output is limited and the error pushes further.
    if c == y || (y > lim && e < 0.0) || (y < -lim && e > 0.0) {
        k.commit();
    }
    c
}

impl Guidance {
    pub fn new(cfg: GuidanceConfig, pos: [DiscreteSs; 3], vel: [DiscreteSs; 2]) -> Result<Self, String> {
        for (i, k) in pos.iter().chain(vel.iter()).enumerate() {
            if k.n_inputs() != 1 || k.n_outputs() != 1 {
                return Err(format!(
                    "guidance loop {i}: need 1 input and 1 output, got {}x{}",
                    k.n_inputs(),
                    k.n_outputs()
                ));
            }
        }
        Ok(Self {
            cfg,
            pos,
            vel,
            f_akro_prev: 0.0,
            vel_gain: 1.0,
            vel_gain_target: 1.0,
            vel_gain_step: f64::INFINITY,
        })
    }

    /// The velocity loops' gain to reach (1 = the synthesised loops), approached by at most
    /// `step` per tick so that the attitude command does not jump when a hold begins or ends.
    pub fn set_vel_gain(&mut self, target: f64, step: f64) {
        if target.is_finite() && target > 0.0 && step > 0.0 {
            self.vel_gain_target = target;
            self.vel_gain_step = step;
        }
    }

    /// The velocity loops' gain of the last tick.
    pub fn vel_gain(&self) -> f64 {
        self.vel_gain
    }

    /// One tick on the reference point of this tick: s* and v* (eq. 7.3) in NED, q^XE (eq. 7.23),
    /// the nominal attitude q* = q^XE·q(α*, β*, γ*) (eq. 6.3) and f_akro (eq. 7.9).
    pub fn update(&mut self, r: &Reference, pos_hat_ned_m: [f64; 3], vel_hat_ned_m_s: [f64; 3]) -> GuidanceOutput {
        let f = r.f_akro.clamp(0.0, 1.0);
        // Fade the controller states with the error signals (7.3): state ∝ (1 − f_akro) while the
        // guidance is faded out; it rebuilds from zero while fading back in.
        if f > self.f_akro_prev {
            let ratio = if self.f_akro_prev < 1.0 {
                (1.0 - f) / (1.0 - self.f_akro_prev)
            } else {
                0.0
            };
            self.scale_states(ratio);
        }
        self.f_akro_prev = f;
        let fade = 1.0 - f;
        let q_xe = q_xe(r);
        let q_ex = q_xe.inverse();
        // (7.18, 7.19): s_BX = s* − ŝ, in X axes.
        let s_bx = q_ex * (Vector3::from(r.pos_ned_m) - Vector3::from(pos_hat_ned_m));
        // (7.20, 7.21): position loops on the faded errors, corrections added to v*_X.
        let v_star_x = q_ex * Vector3::from(r.vel_ned_m_s);
        let lims = [
            self.cfg.max_vel_corr_h_m_s,
            self.cfg.max_vel_corr_h_m_s,
            self.cfg.max_vel_corr_v_m_s,
        ];
        let mut v_ref_x = [0.0; 3];
        for k in 0..3 {
            let y = clamp_commit(&mut self.pos[k], fade * s_bx[k], lims[k]);
            // v*_X2 ≡ 0 on thesis trajectories (3.3); it is kept so a frame X that is not aligned
            // with the track (hover with rotation, vertical flight) still feeds its velocity forward.
            v_ref_x[k] = v_star_x[k] + y;
        }
        // (7.22): velocity loops in the (1X, 2X) plane.
        let v_hat_x = q_ex * Vector3::from(vel_hat_ned_m_s);
        let lim = self.cfg.max_att_corr_rad;
        let dk = (self.vel_gain_target - self.vel_gain).clamp(-self.vel_gain_step, self.vel_gain_step);
        self.vel_gain += dk;
        let kv = self.vel_gain * fade;
        let d_theta = clamp_commit(&mut self.vel[0], kv * (v_ref_x[0] - v_hat_x[0]), lim);
        let d_phi = clamp_commit(&mut self.vel[1], kv * (v_ref_x[1] - v_hat_x[1]), lim);
        let q_ref = corrected_attitude(&q_xe, &q_nom_eb(r), d_theta, d_phi);
        GuidanceOutput {
            q_ref,
            w_ref_m_s: v_ref_x[2],
            w_hat_m_s: v_hat_x[2],
            pos_err_x_m: [s_bx.x, s_bx.y, s_bx.z],
            vel_ref_x_m_s: v_ref_x,
            d_theta_rad: d_theta,
            d_phi_rad: d_phi,
            att_corr_saturated: fade > 0.0 && (d_theta.abs() >= lim || d_phi.abs() >= lim),
        }
    }

    fn scale_states(&mut self, f: f64) {
        for k in self.pos.iter_mut().chain(self.vel.iter_mut()) {
            // f ∈ [0, 1] by construction (a ratio of fading weights).
            k.scale_state(f).ok();
        }
    }

    pub fn reset(&mut self) {
        for k in self.pos.iter_mut().chain(self.vel.iter_mut()) {
            k.reset();
        }
        self.f_akro_prev = 0.0;
        self.vel_gain = 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::yaw_quat;
    use nalgebra::DMatrix;

    fn p(k: f64) -> DiscreteSs {
        DiscreteSs::gain(DMatrix::from_element(1, 1, k)).expect("static gain is consistent")
    }
    fn pi(kp: f64, ki: f64) -> DiscreteSs {
        DiscreteSs::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.02),
            DMatrix::from_element(1, 1, ki),
            DMatrix::from_element(1, 1, kp),
        )
        .unwrap()
    }
    fn guidance() -> Guidance {
        // Position: velocity = 0.5·error. Velocity 1X: ΔΘ = −0.05·e (nose up decelerates, eq. 7.42);
        // 2X: ΔΦ = +0.05·e (7.43).
        Guidance::new(
            GuidanceConfig::default(),
            [p(0.5), p(0.5), p(0.8)],
            [pi(-0.05, -0.01), pi(0.05, 0.01)],
        )
        .unwrap()
    }
    fn hover_ref(psi: f64, f_akro: f64) -> Reference {
        let mut r = crate::flight_core::hover_sample([0.0; 3], psi, 0.0, [0.0; 3], akro_traj::MoveKind::Hover);
        r.node.f_akro = f_akro;
        r
    }

    #[test]
    fn position_error_is_resolved_in_frame_x() {
        let mut g = guidance();
        // Helicopter 2 m south of the point, X frame heading east: the error is 2 m along −2X
        // (north = −2X when 1X points east).
        let o = g.update(&hover_ref(std::f64::consts::FRAC_PI_2, 0.0), [-2.0, 0.0, 0.0], [0.0; 3]);
        assert!(
            o.pos_err_x_m[0].abs() < 1e-12 && (o.pos_err_x_m[1] + 2.0).abs() < 1e-12,
            "{:?}",
            o.pos_err_x_m
        );
        // v_ref = 0.5·(−2) along 2X, so the roll correction banks left (toward north).
        assert!((o.vel_ref_x_m_s[1] + 1.0).abs() < 1e-12);
        assert!(o.d_phi_rad < 0.0);
        // the thrust vector leans north
        let thrust = o.q_ref * -Vector3::z();
        assert!(thrust.x > 0.0 && thrust.y.abs() < 1e-12, "{thrust:?}");
    }

    #[test]
    fn below_reference_commands_climb() {
        let mut g = guidance();
        let o = g.update(&hover_ref(0.0, 0.0), [0.0, 0.0, 1.0], [0.0; 3]);
        assert!((o.w_ref_m_s + 0.8).abs() < 1e-12);
        let o = g.update(&hover_ref(0.0, 0.0), [0.0, 0.0, 100.0], [0.0; 3]);
        assert_eq!(o.w_ref_m_s, -2.0, "vertical correction limit");
    }

    #[test]
    fn velocity_gain_ramps_and_scales_the_attitude_correction() {
        let (mut g1, mut g2) = (guidance(), guidance());
        // 0.5 per tick from 1 to 2: two ticks to reach it, never a step.
        g2.set_vel_gain(2.0, 0.5);
        let r = hover_ref(0.0, 0.0);
        let a = g1.update(&r, [0.0; 3], [0.4, 0.0, 0.0]);
        let b = g2.update(&r, [0.0; 3], [0.4, 0.0, 0.0]);
        assert_eq!(g2.vel_gain(), 1.5);
        assert!((b.d_theta_rad / a.d_theta_rad - 1.5).abs() < 1e-12, "{} vs {}", b.d_theta_rad, a.d_theta_rad);
        g2.update(&r, [0.0; 3], [0.4, 0.0, 0.0]);
        g2.update(&r, [0.0; 3], [0.4, 0.0, 0.0]);
        assert_eq!(g2.vel_gain(), 2.0);
        // Refused targets change nothing; a reset returns to the synthesised loops.
        g2.set_vel_gain(f64::NAN, 0.5);
        g2.set_vel_gain(-1.0, 0.5);
        g2.update(&r, [0.0; 3], [0.0; 3]);
        assert_eq!(g2.vel_gain(), 2.0);
        g2.reset();
        assert_eq!(g2.vel_gain(), 1.0);
    }

    #[test]
    fn fading_opens_the_loop_and_states_follow() {
        let mut g = guidance();
        for _ in 0..100 {
            g.update(&hover_ref(0.0, 0.0), [-3.0, 0.0, 0.0], [0.0; 3]);
        }
        assert!(g.vel[0].state()[0].abs() > 0.0);
        let o = g.update(&hover_ref(0.0, 0.5), [-3.0, 0.0, 0.0], [0.0; 3]);
        assert!(o.d_theta_rad.abs() > 0.0);
        let o = g.update(&hover_ref(0.0, 1.0), [-30.0, 0.0, 0.0], [5.0, 0.0, 0.0]);
        assert_eq!((o.d_theta_rad, o.d_phi_rad, o.w_ref_m_s), (0.0, 0.0, 0.0));
        assert_eq!(g.vel[0].state()[0], 0.0, "states faded out with the errors");
        // q_ref is then the nominal attitude alone
        assert!(o.q_ref.angle_to(&yaw_quat(0.0)) < 1e-15);
    }
}
