//! Attitude control (thesis 7.5, Fig. 7.13): correction angles from the quaternion error
//! (eqs. 7.45–7.47), the synthesised roll/pitch/yaw controllers on (angle error, rate error),
//! gain scheduling of the roll and pitch outputs from the reference velocities (eqs. 7.54–7.55),
//! added to the nominal controls u*; conditional anti-windup at servo saturation.

use crate::geometry::correction_angles;
use akro_control::DiscreteSs;
use nalgebra::{UnitQuaternion, Vector3};

/// Gain-scheduling coefficients (eqs. 4.84, 4.88) and the servo range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeConfig {
    pub k_up: f64,
    pub k_vp: f64,
    pub k_uq: f64,
    pub k_vq: f64,
    /// Servo range: commands are clipped to ±servo_limit.
    pub servo_limit: f64,
}

impl AttitudeConfig {
    pub fn from_params(p: &akro_params::HeliParams) -> Self {
        Self {
            k_up: p.roll.k_up,
            k_vp: p.roll.k_vp,
            k_uq: p.pitch.k_uq,
            k_vq: p.pitch.k_vq,
            servo_limit: p.servo.limit,
        }
    }
}

/// One tick's inputs.
#[derive(Debug, Clone, Copy)]
pub struct AttitudeInput {
    /// Reference attitude q_ref (from calcQuatRef, or the trajectory during aerobatics).
    pub q_ref: UnitQuaternion<f64>,
    /// Reference body rates ω* [rad/s].
    pub omega_ref_b_rad_s: [f64; 3],
    /// Estimated attitude q̂^BE and body rates.
    pub q_eb_hat: UnitQuaternion<f64>,
    pub omega_b_hat_rad_s: [f64; 3],
    /// Reference velocity in body axes (u_B, v_B) for scheduling — from the reference, not the
    /// estimate, so navigation steps never step the servos (7.5.3).
    pub vel_ref_b_m_s: [f64; 2],
    /// Nominal controls u* for δlat, δlon, δyaw.
    pub u_nom: [f64; 3],
}

/// One tick's outputs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AttitudeOutput {
    /// Servo commands δlat, δlon, δyaw (clipped).
    pub cmd: [f64; 3],
    /// Correction angles ΔΦ, ΔΘ, ΔΨ [rad] (eq. 7.46).
    pub err_rad: [f64; 3],
    /// Controller contributions u_c (after scheduling).
    pub u_c: [f64; 3],
    /// Which servo saturated this tick.
    pub saturated: [bool; 3],
}

/// Roll, pitch and yaw controllers: each takes [angle error, rate error] and gives one servo
/// correction.
#[derive(Debug, Clone)]
pub struct AttitudeController {
    cfg: AttitudeConfig,
    axes: [DiscreteSs; 3],
}

impl AttitudeController {
    /// `roll`, `pitch`, `yaw`: 2 inputs (e_angle, e_rate), 1 output each.
    pub fn new(cfg: AttitudeConfig, roll: DiscreteSs, pitch: DiscreteSs, yaw: DiscreteSs) -> Result<Self, String> {
        for (name, c) in [("roll", &roll), ("pitch", &pitch), ("yaw", &yaw)] {
            if c.n_inputs() != 2 || c.n_outputs() != 1 {
                return Err(format!(
                    "{name}: need 2 inputs (angle, rate error) and 1 output, got {}x{}",
                    c.n_inputs(),
                    c.n_outputs()
                ));
            }
        }
        Ok(Self {
            cfg,
            axes: [roll, pitch, yaw],
        })
    }

    /// Gain-scheduling factors S(u_B, v_B) of roll and pitch (eqs. 7.54, 7.55).
    pub fn schedule(&self, vel_b: [f64; 2]) -> [f64; 2] {
        let (u, v) = (vel_b[0].abs(), vel_b[1].abs());
        [
            1.0 / (1.0 + self.cfg.k_up * u + self.cfg.k_vp * v),
            1.0 / (1.0 + self.cfg.k_uq * u + self.cfg.k_vq * v),
        ]
    }

    pub fn update(&mut self, i: &AttitudeInput) -> AttitudeOutput {
        let err = correction_angles(&i.q_eb_hat, &i.q_ref);
        let s = self.schedule(i.vel_ref_b_m_s);
        let gains = [s[0], s[1], 1.0];
        let lim = self.cfg.servo_limit;
        let mut out = AttitudeOutput {
            err_rad: err,
            ..Default::default()
        };
        for k in 0..3 {
            let e = [err[k], i.omega_ref_b_rad_s[k] - i.omega_b_hat_rad_s[k]];
            // A non-finite error is refused: no correction, state untouched this tick.
            let u_c = gains[k] * self.axes[k].output(&e).map_or(0.0, |y| y[0]);
            let raw = i.u_nom[k] + u_c;
            let cmd = raw.clamp(-lim, lim);
            // Anti-windup: while the servo is saturated and the controller pushes further into the
            // stop, its state is held (conditional integration).
            let winding = (raw > lim && u_c > 0.0) || (raw < -lim && u_c < 0.0);
            if !winding {
                self.axes[k].commit();
            }
            out.cmd[k] = cmd;
            out.u_c[k] = u_c;
            out.saturated[k] = raw != cmd;
        }
        out
    }

    pub fn reset(&mut self) {
        for a in &mut self.axes {
            a.reset();
        }
    }
}

/// Body-axis velocity of a NED velocity under attitude `q_eb`.
pub fn ned_to_body(q_eb: &UnitQuaternion<f64>, v_ned: [f64; 3]) -> [f64; 3] {
    let v = q_eb.inverse() * Vector3::from(v_ned);
    [v.x, v.y, v.z]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geometry::axis_rotation;
    use akro_params::HeliParams;
    use nalgebra::{DMatrix, Matrix3, Vector3 as V3};

    /// A hand-tuned PD on (angle, rate) error, order 0: enough to exercise the wiring.
    pub fn pd(kp: f64, kd: f64) -> DiscreteSs {
        DiscreteSs::gain(DMatrix::from_row_slice(1, 2, &[kp, kd])).expect("static gain is consistent")
    }

    /// Roll LPV model of NOTES §1 (x = [Φ, p, β1s]) integrated with RK4.
    fn roll_step(p: &HeliParams, x: &mut V3<f64>, d_lat: f64, u_b: f64, dt: f64) {
        let r = &p.roll;
        let a = Matrix3::new(0.0, 1.0, 0.0, 0.0, r.lp, r.l_beta1s, 0.0, -1.0, r.a_beta1s);
        let b = V3::new(0.0, 0.0, r.a_dlat_star * (1.0 + r.k_up * u_b.abs()));
        let n = 20;
        let h = dt / n as f64;
        for _ in 0..n {
            let f = |x: &V3<f64>| a * x + b * d_lat;
            let k1 = f(x);
            let k2 = f(&(*x + k1 * (h / 2.0)));
            let k3 = f(&(*x + k2 * (h / 2.0)));
            let k4 = f(&(*x + k3 * h));
            *x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
    }

    fn roll_response(sched_u: f64, plant_u: f64, steps: usize) -> Vec<f64> {
        let p = HeliParams::akroheli();
        let mut c = AttitudeController::new(AttitudeConfig::from_params(&p), pd(0.8, 0.12), pd(1.0, 0.2), pd(0.5, 0.1)).unwrap();
        let mut x = V3::zeros();
        let q_ref = axis_rotation(0, 0.2);
        let mut phi = Vec::new();
        for _ in 0..steps {
            let inp = AttitudeInput {
                q_ref,
                omega_ref_b_rad_s: [0.0; 3],
                q_eb_hat: axis_rotation(0, x[0]),
                omega_b_hat_rad_s: [x[1], 0.0, 0.0],
                vel_ref_b_m_s: [sched_u, 0.0],
                u_nom: [0.0; 3],
            };
            let o = c.update(&inp);
            roll_step(&p, &mut x, o.cmd[0], plant_u, 0.02);
            phi.push(x[0]);
        }
        phi
    }

    #[test]
    fn roll_loop_tracks_a_step_on_the_lpv_model() {
        let phi = roll_response(0.0, 0.0, 150);
        assert!((phi[149] - 0.2).abs() < 0.01, "final {}", phi[149]);
        assert!(phi.iter().all(|v| *v < 0.2 * 1.3), "overshoot");
    }

    #[test]
    fn gain_scheduling_makes_the_loop_speed_independent() {
        // (eq. 7.56): B(u)·S(u) ≡ 1, so the response at 20 m/s with scheduling equals hover.
        let hover = roll_response(0.0, 0.0, 100);
        let fast = roll_response(20.0, 20.0, 100);
        let unscheduled = roll_response(0.0, 20.0, 100);
        let d_sched = hover.iter().zip(&fast).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let d_unsched = hover.iter().zip(&unscheduled).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(d_sched < 1e-9, "{d_sched}");
        assert!(d_unsched > 0.01, "{d_unsched}");
    }

    #[test]
    fn saturation_clips_and_holds_state() {
        let p = HeliParams::akroheli();
        let integ = || {
            DiscreteSs::new(
                DMatrix::from_element(1, 1, 1.0),
                DMatrix::from_row_slice(1, 2, &[0.02, 0.0]),
                DMatrix::from_element(1, 1, 1.0),
                DMatrix::from_row_slice(1, 2, &[5.0, 0.0]),
            )
            .unwrap()
        };
        let mut c = AttitudeController::new(AttitudeConfig::from_params(&p), integ(), integ(), integ()).unwrap();
        let inp = AttitudeInput {
            q_ref: axis_rotation(0, 1.0),
            omega_ref_b_rad_s: [0.0; 3],
            q_eb_hat: UnitQuaternion::identity(),
            omega_b_hat_rad_s: [0.0; 3],
            vel_ref_b_m_s: [0.0; 2],
            u_nom: [0.0; 3],
        };
        for _ in 0..100 {
            let o = c.update(&inp);
            assert_eq!(o.cmd[0], 1.0);
            assert!(o.saturated[0]);
        }
        assert_eq!(c.axes[0].state()[0], 0.0, "integrator wound up");
        assert!(AttitudeController::new(
            AttitudeConfig::from_params(&p),
            pd(1.0, 1.0),
            DiscreteSs::gain(DMatrix::zeros(1, 1)).unwrap(),
            pd(1.0, 1.0)
        )
        .is_err());
    }
}
