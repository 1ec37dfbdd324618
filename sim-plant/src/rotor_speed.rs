//! Rotor speed Ω: the shaft's torque balance J·Ω̇ = Q_engine − Q_main − Q_tail.
//!
//! Not in the thesis model (its rotor turns at the governed 1650 rpm, sec. 2.2.2); added so that
//! a governor droop, a spool-up and an engine failure can be simulated.
//!
//! Main rotor torque from blade-element/momentum theory (the power over Ω):
//!   P_main = T·(κ·vi − wB) + σ·Cd0/8·ρA·(ΩR)³·(1 + 4.65·μ²)
//! induced power (κ: non-uniform inflow and tip losses) with the climb term; when the air comes
//! up through the disc faster than κ·vi (autorotative descent, wB > κ·vi) the induced term is
//! negative: the rotor takes energy from the air (windmill state). The profile term is the
//! standard blade-element result with Leishman's forward-flight factor 4.65·μ², μ = V/(ΩR).
//! vi and T are the rotor model's (eqs. 4.59, 4.64): uniform inflow, no descent-rate term.
//!
//! Tail rotor: its thrust reacts the engine torque at the tail arm (what the yaw stabiliser makes
//! it do in steady flight), T_tr = Q_engine / l_tr (bounded ∝ Ω²); its power κ·|T_tr|^1.5/√(2ρA_tr) +
//! profile power at Ω_tr = ratio·Ω, taken from the main shaft.
//!
//! Engine: a governor in governor mode (the AkroHeli's electronic governor, thesis 2.2.2, or a
//! heli ESC's): the throttle sets the speed Ω_ref = Ω_nom·throttle/gov_throttle, a PI loop on Ω
//! commands torque, limited to [0, P_max/max(Ω, Ω_nom/2)] (full power above half speed, a
//! constant torque below, where a clutch slips), with anti-windup. An engine failure gives no
//! torque. Thrust and the flapping derivatives scale with the speed ratio n = Ω/Ω_nom (model.rs).

use akro_params::HeliParams;

/// Leishman's forward-flight factor of the profile power, 1 + K·μ² with K = 4.65.
const PROFILE_MU_K: f64 = 4.65;

/// Constant data of the shaft, engine and tail rotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorSpeedModel {
    /// Nominal main-rotor speed Ω_nom [rad/s] (app. B.1).
    pub omega_nom_rad_s: f64,
    pub inertia_kg_m2: f64,
    radius_m: f64,
    /// σ·Cd0/8·ρ·A·R³: profile power = k·Ω³.
    profile_main_k: f64,
    profile_tail_k: f64,
    kappa: f64,
    /// 2ρA of the tail rotor [kg/m].
    tail_two_rho_a: f64,
    tail_arm_m: f64,
    tail_ratio: f64,
    pub power_max_w: f64,
    /// C_T/σ_max·σρA·R²: the stall limit of the thrust is this × Ω².
    thrust_max_k: f64,
    gov_kp: f64,
    gov_ki: f64,
    gov_throttle: f64,
}

/// What drives the shaft during one integration step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// No motor channel: an ideal governor holds Ω at its nominal value (the thesis model).
    Ideal,
    /// The engine with its governor at `throttle` ∈ [0, 1]; `failed`: the engine gives no torque.
    Engine { throttle: f64, failed: bool },
}

/// Torques and powers at one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShaftBalance {
    /// Aerodynamic torque of the main rotor on the shaft [N m] (negative when windmilling).
    pub q_main_nm: f64,
    /// Tail rotor torque reflected to the main shaft [N m].
    pub q_tail_nm: f64,
    /// Engine torque [N m] (≥ 0).
    pub q_engine_nm: f64,
    /// Ω̇ [rad/s²] and the governor integrator's derivative [N m/s].
    pub omega_dot: f64,
    pub gov_i_dot: f64,
}

impl RotorSpeedModel {
    pub fn new(p: &HeliParams, rho_kg_m3: f64) -> Self {
        let (r, e) = (&p.rotor, &p.engine);
        let profile = |sigma: f64, area: f64, radius: f64| sigma * e.cd0 / 8.0 * rho_kg_m3 * area * radius.powi(3);
        Self {
            omega_nom_rad_s: r.omega_rad_s,
            inertia_kg_m2: e.rotor_inertia_kg_m2,
            radius_m: r.radius_m,
            profile_main_k: profile(r.solidity, r.disc_area_m2, r.radius_m),
            profile_tail_k: profile(e.tail_solidity, r.tail_disc_area_m2, r.tail_radius_m),
            kappa: e.kappa_induced,
            tail_two_rho_a: 2.0 * rho_kg_m3 * r.tail_disc_area_m2,
            tail_arm_m: e.tail_arm_m,
            tail_ratio: e.tail_gear_ratio,
            power_max_w: e.power_max_w,
            thrust_max_k: e.ct_sigma_max * r.solidity * rho_kg_m3 * r.disc_area_m2 * r.radius_m * r.radius_m,
            gov_kp: e.gov_kp_nm_s,
            gov_ki: e.gov_kp_nm_s / e.gov_ti_s,
            gov_throttle: e.gov_throttle,
        }
    }

    /// Main rotor shaft power [W] at thrust `thrust_n` (along −zB), induced velocity `vi`, shaft
    /// velocity `w_b` along +zB relative to the air, in-plane airspeed `v_inplane` and speed Ω.
    #[inline]
    pub fn main_power_w(&self, thrust_n: f64, vi_m_s: f64, w_b_m_s: f64, v_inplane_m_s: f64, omega: f64) -> f64 {
        let tip = omega * self.radius_m;
        let mu2 = if tip > 1e-6 { (v_inplane_m_s / tip).powi(2) } else { 0.0 };
        thrust_n * (self.kappa * vi_m_s - w_b_m_s) + self.profile_main_k * omega.powi(3) * (1.0 + PROFILE_MU_K * mu2.min(1.0))
    }

    /// Tail rotor power [W] when it reacts `q_react_nm` at the tail arm, main rotor at Ω. Its
    /// thrust is bounded by what it can give at its speed: 1.5 × the thrust reacting the engine's
    /// full torque at the nominal speed, × n² (a slow tail rotor cannot react a spool-up's
    /// torque; the skids on the ground, a yawing fuselage in the air take the rest).
    #[inline]
    pub fn tail_power_w(&self, q_react_nm: f64, omega: f64) -> f64 {
        let n = omega / self.omega_nom_rad_s;
        let t_max = 1.5 * self.power_max_w / self.omega_nom_rad_s / self.tail_arm_m * n * n;
        let t_tr = (q_react_nm / self.tail_arm_m).abs().min(t_max);
        self.kappa * t_tr * (t_tr / self.tail_two_rho_a).sqrt() + self.profile_tail_k * (self.tail_ratio * omega).powi(3)
    }

    /// The blade-loading (stall) limit of the thrust at speed Ω [N]: a slowed rotor cannot give
    /// the thrust its collective asks for (the linear lift of eq. 4.59 knows no stall).
    #[inline]
    pub fn thrust_max_n(&self, omega: f64) -> f64 {
        self.thrust_max_k * omega * omega
    }

    /// Largest engine torque at speed Ω [N m].
    #[inline]
    pub fn engine_torque_max_nm(&self, omega: f64) -> f64 {
        self.power_max_w / omega.max(0.5 * self.omega_nom_rad_s)
    }

    /// Governor set speed for a throttle [rad/s].
    #[inline]
    pub fn set_speed_rad_s(&self, throttle: f64) -> f64 {
        self.omega_nom_rad_s * throttle.clamp(0.0, 1.0) / self.gov_throttle
    }

    /// The torque balance at speed `omega`, governor integrator `gov_i`, main rotor power
    /// `p_main_w`; `Drive::Ideal` gives zero derivatives.
    #[inline]
    pub fn balance(&self, drive: Drive, omega: f64, gov_i: f64, p_main_w: f64) -> ShaftBalance {
        let w_safe = omega.max(1e-3 * self.omega_nom_rad_s);
        let q_main = p_main_w / w_safe;
        let (throttle, failed) = match drive {
            Drive::Ideal => {
                // The ideal governor gives exactly what the rotors take.
                let q_tail = self.tail_power_w(q_main, omega) / w_safe;
                return ShaftBalance { q_main_nm: q_main, q_tail_nm: q_tail, q_engine_nm: q_main + q_tail, omega_dot: 0.0, gov_i_dot: 0.0 };
            }
            Drive::Engine { throttle, failed } => (throttle, failed),
        };
        let err = self.set_speed_rad_s(throttle) - omega;
        let q_cmd = self.gov_kp * err + gov_i;
        let q_max = self.engine_torque_max_nm(omega);
        let q_engine = if failed { 0.0 } else { q_cmd.clamp(0.0, q_max) };
        // Anti-windup: the integrator holds while the torque is saturated in the error's direction.
        let saturated = (q_cmd >= q_max && err > 0.0) || (q_cmd <= 0.0 && err < 0.0);
        let gov_i_dot = if failed || saturated { 0.0 } else { self.gov_ki * err };
        let q_tail = self.tail_power_w(q_engine, omega) / w_safe;
        let mut omega_dot = (q_engine - q_main - q_tail) / self.inertia_kg_m2;
        // The rotor does not turn backwards (a stopped rotor stays stopped).
        if omega <= 0.0 && omega_dot < 0.0 {
            omega_dot = 0.0;
        }
        ShaftBalance { q_main_nm: q_main, q_tail_nm: q_tail, q_engine_nm: q_engine, omega_dot, gov_i_dot }
    }

    /// The throttle at which the governor holds the nominal speed.
    pub fn set_speed_throttle_nominal(&self) -> f64 {
        self.gov_throttle
    }

    /// Kinetic energy of the rotating parts at speed Ω [J].
    pub fn energy_j(&self, omega: f64) -> f64 {
        0.5 * self.inertia_kg_m2 * omega * omega
    }
}
