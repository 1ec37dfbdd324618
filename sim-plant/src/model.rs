//! The continuous-time plant: state vector and derivative ẋ = f(x, u, wind).
//!
//! State (20): position NED, velocity NED, q_EB (scalar first), body rates ω_B = (p, q, r),
//! flapping β1s, β1c, yaw-stabiliser states x_yaw1, x_yaw2, main-rotor thrust T (along −zB),
//! rotor speed Ω and the governor's integrator ([`crate::rotor_speed`]).
//!
//! Translation (eq. 4.38 in NED): m·v̇ = R_EB·(F_rotor + F_drag) + m·g·e_z + F_ground.
//! Attitude (eq. 4.25): q̇ = ½·q ⊗ (0, ω_B).
//! Rotation: the body accelerations of the identified models (NOTES §1) plus the gyroscopic
//! terms of the rigid body (eqs. 4.81, 4.85, 4.89) and the ground moment / inertia:
//!   ṗ = Lp·p + Lβ1s·β1s + (Iyy−Izz)/Ixx·q·r + M_x/Ixx
//!   q̇ = Mq·q + Mβ1c·β1c + (Izz−Ixx)/Iyy·r·p + M_y/Iyy
//!   ṙ = a11·r + a12·x1 + a13·x2 + b1·δyaw + (Ixx−Iyy)/Izz·p·q + M_z/Izz      (eq. 4.91)
//!   β̇1s = −p + Aβ1s·β1s + Aδlat(u, v)·δlat,  Aδlat = A*δlat(1 + kup|u| + kvp|v|)  (eqs. 4.83, 4.84)
//!   β̇1c = −q + Bβ1c·β1c + Bδlon(u, v)·δlon,  Bδlon = B*δlon(1 + kuq|u| + kvq|v|)  (eqs. 4.87, 4.88)
//!   ẋ1 = a21·r + a22·x1 + a23·x2 + b2·δyaw,  ẋ2 = a31·r + a32·x1 + a33·x2 + b3·δyaw
//! Thrust: Ṫ = (T_qs − T)/τ with T_qs from [`crate::rotor`] (θ0 = K_col·δcol).
//! As in the thesis (sec. 4.5.2) the thrust acts along the shaft: the small horizontal
//! components from disc tilt are neglected.
//!
//! Rotor speed (not in the thesis, whose rotor is governed at Ω_nom): with n = Ω/Ω_nom the
//! blade-element thrust takes Ω R and the ½ρ c a0 Nb Ω R² factor at Ω (T ∝ Ω² at a given
//! inflow ratio, eq. 4.59); the flap-to-moment derivatives Lβ1s, Mβ1c (hub stiffness from the
//! centrifugal force and the thrust offset, both ∝ Ω², sec. 4.6) scale with n²; the flapping
//! rates Aβ1s, Bβ1c and input gains Aδlat, Bδlon (the inverse flapping time constant
//! 1/τ_f = γΩ/16, eqs. 4.83, 4.87) and the rotor's damping Lp, Mq with n — so the roll and pitch
//! eigenvalues scale with n and stay stable at any speed (with Lp, Mq held, the identified
//! Aβ1s > 0 would give a real unstable root below n = 0.58); the tail rotor's share of the yaw model (the ṙ row of
//! eq. 4.91, geared to the main rotor) with n². At n = 1 every factor is exactly 1.

use akro_params::{HeliParams, G_M_S2};

use crate::config::ModelSwitches;
use crate::drag::Drag;
use crate::ground::Ground;
use crate::math::{mat_t_vec, mat_vec, q_mul, q_to_dcm, Quat, V3};
use crate::rotor::Rotor;
use crate::rotor_speed::{Drive, RotorSpeedModel};
use akro_model::InputGains;

pub const N_STATE: usize = 20;
pub type State = [f64; N_STATE];

/// Indices into [`State`].
pub mod idx {
    pub const POS: usize = 0;
    pub const VEL: usize = 3;
    pub const Q: usize = 6;
    pub const OMEGA: usize = 10;
    pub const BETA1S: usize = 13;
    pub const BETA1C: usize = 14;
    pub const XYAW1: usize = 15;
    pub const XYAW2: usize = 16;
    pub const THRUST: usize = 17;
    /// Main rotor speed Ω [rad/s].
    pub const OMEGA_MR: usize = 18;
    /// Governor integrator (torque) [N m].
    pub const GOV_I: usize = 19;
}

/// Everything the derivative needs besides the state, precomputed.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub mass_kg: f64,
    pub inertia: V3,
    inv_mass: f64,
    inv_inertia: V3,
    inv_thrust_lag: f64,
    gyro: V3,
    roll: [f64; 6],
    pitch: [f64; 6],
    pub yaw_a: [[f64; 3]; 3],
    pub yaw_b: [f64; 3],
    pub rotor: Rotor,
    pub rotor_speed: RotorSpeedModel,
    pub thrust_lag_s: f64,
    pub drag: Drag,
    gains: InputGains,
    ground: Ground,
    pub switches: ModelSwitches,
}

/// Side outputs of one derivative evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Aux {
    /// Specific force in B [m/s²] (ideal accelerometer).
    pub specific_force_b: V3,
    /// Quasi-static thrust and induced velocity of the rotor.
    pub thrust_qs_n: f64,
    pub inflow_m_s: f64,
    pub touching: bool,
    /// Torques on the rotor shaft (engine, main and tail rotor).
    pub shaft: crate::rotor_speed::ShaftBalance,
}

impl Model {
    pub fn new(p: &HeliParams, rho_kg_m3: f64, switches: ModelSwitches) -> Self {
        let b = &p.body;
        let (r, pi, y) = (&p.roll, &p.pitch, &p.yaw);
        Self {
            mass_kg: b.mass_kg,
            inertia: [b.ixx_kg_m2, b.iyy_kg_m2, b.izz_kg_m2],
            inv_mass: 1.0 / b.mass_kg,
            inv_inertia: [1.0 / b.ixx_kg_m2, 1.0 / b.iyy_kg_m2, 1.0 / b.izz_kg_m2],
            inv_thrust_lag: if p.rotor.thrust_lag_s > 0.0 { 1.0 / p.rotor.thrust_lag_s } else { 0.0 },
            gyro: [
                (b.iyy_kg_m2 - b.izz_kg_m2) / b.ixx_kg_m2,
                (b.izz_kg_m2 - b.ixx_kg_m2) / b.iyy_kg_m2,
                (b.ixx_kg_m2 - b.iyy_kg_m2) / b.izz_kg_m2,
            ],
            roll: [r.lp, r.l_beta1s, r.a_beta1s, r.a_dlat_star, r.k_up, r.k_vp],
            pitch: [pi.mq, pi.m_beta1c, pi.b_beta1c, pi.b_dlon_star, pi.k_uq, pi.k_vq],
            yaw_a: [[y.a11, y.a12, y.a13], [y.a21, y.a22, y.a23], [y.a31, y.a32, y.a33]],
            yaw_b: [y.b1, y.b2, y.b3],
            rotor: Rotor::new(&p.rotor, rho_kg_m3),
            rotor_speed: RotorSpeedModel::new(p, rho_kg_m3),
            thrust_lag_s: p.rotor.thrust_lag_s,
            drag: Drag::new(p),
            gains: InputGains::new(&p.roll, &p.pitch),
            ground: Ground::new(&p.ground, b.mass_kg),
            switches,
        }
    }

    /// (Lp, Lβ1s, Aβ1s) of the roll model (eq. 4.83).
    pub fn roll_coefficients(&self) -> (f64, f64, f64) {
        (self.roll[0], self.roll[1], self.roll[2])
    }

    /// (Mq, Mβ1c, Bβ1c) of the pitch model (eq. 4.87).
    pub fn pitch_coefficients(&self) -> (f64, f64, f64) {
        (self.pitch[0], self.pitch[1], self.pitch[2])
    }

    /// Lateral and longitudinal input gains Aδlat(u, v), Bδlon(u, v) (eqs. 4.84, 4.88).
    #[inline]
    pub fn input_gains(&self, u_b: f64, v_b: f64) -> (f64, f64) {
        self.gains.at(u_b, v_b)
    }

    /// Fraction of the weight carried by the ground, in [0, 1], from the NED z component of the
    /// contact force (negative = pushing up).
    #[inline]
    fn weight_on_skids(&self, ground_force_down_n: f64) -> f64 {
        (-ground_force_down_n * self.inv_mass / G_M_S2).clamp(0.0, 1.0)
    }

    /// ẋ = f(x, u, wind). `servo` = (δlat, δlon, δcol, δyaw) positions; `drive` what turns the
    /// rotor; `vi` warm-starts the inflow solution and receives the new one.
    #[inline]
    pub fn derivative(&self, x: &State, servo: &[f64; 4], drive: Drive, wind_ned: V3, vi: &mut f64) -> (State, Aux) {
        let mut dx = [0.0; N_STATE];
        let vel: V3 = [x[3], x[4], x[5]];
        let q: Quat = [x[6], x[7], x[8], x[9]];
        let (p, qr, r) = (x[10], x[11], x[12]);
        let r_eb = q_to_dcm(q);
        let v_air_b = mat_t_vec(&r_eb, [vel[0] - wind_ned[0], vel[1] - wind_ned[1], vel[2] - wind_ned[2]]);
        let sw = self.switches;
        let mut aux = Aux::default();
        // Rotor speed ratio n (exactly 1 with the ideal governor).
        let omega_mr = match drive {
            Drive::Ideal => self.rotor_speed.omega_nom_rad_s,
            Drive::Engine { .. } => x[idx::OMEGA_MR].max(0.0),
        };
        let n = match drive {
            Drive::Ideal => 1.0,
            Drive::Engine { .. } => omega_mr / self.rotor_speed.omega_nom_rad_s,
        };
        let n2 = n * n;
        let v_inplane = (v_air_b[0] * v_air_b[0] + v_air_b[1] * v_air_b[1]).sqrt();

        // Main rotor thrust with its first-order lag.
        let thrust = if sw.rotor {
            let rotor = Rotor { k_bet: self.rotor.k_bet * n, tip_speed_m_s: self.rotor.tip_speed_m_s * n, ..self.rotor };
            let sol = rotor.solve(servo[2], v_air_b[2], v_inplane, *vi);
            *vi = sol.inflow_m_s;
            // With the rotor speed modelled the blades stall at C_T/σ_max (the thesis model,
            // the ideal governor, keeps its linear lift: every figure of it unchanged).
            let thrust_qs = match drive {
                Drive::Ideal => sol.thrust_n,
                Drive::Engine { .. } => {
                    let t_max = self.rotor_speed.thrust_max_n(omega_mr);
                    sol.thrust_n.clamp(-t_max, t_max)
                }
            };
            aux.thrust_qs_n = thrust_qs;
            aux.inflow_m_s = sol.inflow_m_s;
            if self.thrust_lag_s > 0.0 {
                dx[idx::THRUST] = (thrust_qs - x[idx::THRUST]) * self.inv_thrust_lag;
                x[idx::THRUST]
            } else {
                thrust_qs
            }
        } else {
            dx[idx::THRUST] = -x[idx::THRUST] * self.inv_thrust_lag;
            0.0
        };
        // Rotor speed: the shaft's torque balance.
        let p_main = if sw.rotor { self.rotor_speed.main_power_w(thrust, aux.inflow_m_s, v_air_b[2], v_inplane, omega_mr) } else { 0.0 };
        aux.shaft = self.rotor_speed.balance(drive, omega_mr, x[idx::GOV_I], p_main);
        dx[idx::OMEGA_MR] = aux.shaft.omega_dot;
        dx[idx::GOV_I] = aux.shaft.gov_i_dot;
        let mut f_b = [0.0, 0.0, -thrust];
        if sw.drag {
            let d = self.drag.force_b(v_air_b);
            f_b = [f_b[0] + d[0], f_b[1] + d[1], f_b[2] + d[2]];
        }
        let contact = if sw.ground {
            self.ground.contact([x[0], x[1], x[2]], vel, &r_eb, [p, qr, r])
        } else {
            Default::default()
        };
        aux.touching = contact.touching;

        // Translation.
        let inv_m = self.inv_mass;
        let f_e = mat_vec(&r_eb, f_b);
        dx[0] = vel[0];
        dx[1] = vel[1];
        dx[2] = vel[2];
        dx[3] = (f_e[0] + contact.force_ned_n[0]) * inv_m;
        dx[4] = (f_e[1] + contact.force_ned_n[1]) * inv_m;
        dx[5] = (f_e[2] + contact.force_ned_n[2]) * inv_m + G_M_S2;
        let g_b = mat_t_vec(&r_eb, contact.force_ned_n);
        aux.specific_force_b = [(f_b[0] + g_b[0]) * inv_m, (f_b[1] + g_b[1]) * inv_m, (f_b[2] + g_b[2]) * inv_m];

        // Attitude kinematics (eq. 4.25).
        let qd = q_mul(q, [0.0, p, qr, r]);
        for i in 0..4 {
            dx[idx::Q + i] = 0.5 * qd[i];
        }

        // Rotation.
        let m = contact.moment_b_nm;
        let ii = self.inv_inertia;
        let mut acc = [m[0] * ii[0], m[1] * ii[1], m[2] * ii[2]];
        if sw.gyroscopic {
            acc[0] += self.gyro[0] * qr * r;
            acc[1] += self.gyro[1] * r * p;
            acc[2] += self.gyro[2] * p * qr;
        }
        let (b1s, b1c, x1, x2) = (x[idx::BETA1S], x[idx::BETA1C], x[idx::XYAW1], x[idx::XYAW2]);
        let (rl, pt, a, b) = (&self.roll, &self.pitch, &self.yaw_a, &self.yaw_b);
        let d_yaw = servo[3];
        if sw.rotor {
            acc[0] += n * rl[0] * p + n2 * rl[1] * b1s;
            acc[1] += n * pt[0] * qr + n2 * pt[1] * b1c;
            acc[2] += n2 * (a[0][0] * r + a[0][1] * x1 + a[0][2] * x2 + b[0] * d_yaw);
        }
        dx[10] = acc[0];
        dx[11] = acc[1];
        dx[12] = acc[2];
        // Without the rotor there is no flapping: the states are held (alone, Aβ1s, Bβ1c > 0 are
        // unstable; only the Lβ1s/Mβ1c moments close the loop, and β overflowed in 16 s).
        if sw.rotor {
            let (a_lat, b_lon) = self.input_gains(v_air_b[0], v_air_b[1]);
            let (a_lat, b_lon) = (n * a_lat, n * b_lon);
            // Weight on the skids: the identified flapping coefficients (Aβ1s, Bβ1c > 0, NOTES §1)
            // are valid in flight only, where the fuselage is free; against any restoring moment
            // (the skids on the ground) they make the roll and pitch axes diverge (a real root at
            // ≈ +Aβ1s). On the skids the flapping takes the printed, stable sign of eq. 4.75,
            // blended by the fraction of the weight the ground carries, so lift-off is continuous
            // and free flight is unchanged.
            let flap_sign = 1.0 - 2.0 * self.weight_on_skids(contact.force_ned_n[2]);
            dx[idx::BETA1S] = -p + flap_sign * n * rl[2] * b1s + a_lat * servo[0];
            dx[idx::BETA1C] = -qr + flap_sign * n * pt[2] * b1c + b_lon * servo[1];
        }
        dx[idx::XYAW1] = a[1][0] * r + a[1][1] * x1 + a[1][2] * x2 + b[1] * d_yaw;
        dx[idx::XYAW2] = a[2][0] * r + a[2][1] * x1 + a[2][2] * x2 + b[2] * d_yaw;
        (dx, aux)
    }

    /// One classical RK4 step of length `h` with servos and wind held; returns the new state and
    /// the RK4-weighted interval means of ω_B and specific force (delta-angle / delta-velocity
    /// over h), and the side outputs of the first stage.
    #[inline]
    pub fn rk4(&self, x: &State, servo: &[f64; 4], drive: Drive, wind_ned: V3, vi: &mut f64, h: f64) -> (State, V3, V3) {
        let (k1, a1) = self.derivative(x, servo, drive, wind_ned, vi);
        let x2 = axpy(x, &k1, 0.5 * h);
        let (k2, a2) = self.derivative(&x2, servo, drive, wind_ned, vi);
        let x3 = axpy(x, &k2, 0.5 * h);
        let (k3, a3) = self.derivative(&x3, servo, drive, wind_ned, vi);
        let x4 = axpy(x, &k3, h);
        let (k4, a4) = self.derivative(&x4, servo, drive, wind_ned, vi);
        let mut out = *x;
        for i in 0..N_STATE {
            out[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        let w = |a: V3, b: V3, c: V3, d: V3| -> V3 { std::array::from_fn(|i| (a[i] + 2.0 * (b[i] + c[i]) + d[i]) / 6.0) };
        let om = |s: &State| -> V3 { [s[10], s[11], s[12]] };
        let mean_omega = w(om(x), om(&x2), om(&x3), om(&x4));
        let mean_f = w(a1.specific_force_b, a2.specific_force_b, a3.specific_force_b, a4.specific_force_b);
        // RK4 does not keep |q| = 1; renormalising each step keeps it to machine precision.
        let inv_n = 1.0 / (out[6] * out[6] + out[7] * out[7] + out[8] * out[8] + out[9] * out[9]).sqrt();
        out[6..10].iter_mut().for_each(|v| *v *= inv_n);
        (out, mean_omega, mean_f)
    }
}

#[inline]
fn axpy(x: &State, k: &State, h: f64) -> State {
    std::array::from_fn(|i| x[i] + h * k[i])
}
