//! Trim points of the nonlinear plant: hover and steady level flight, regular or inverted.
//!
//! In straight steady flight the LPV rate models need p = q = r = 0, hence β1s = β1c = 0 and
//! x_yaw = 0, so the cyclic and pedal trims are zero; the unknowns are the tilt angle α of the
//! thrust axis toward the flight direction and the collective. They are solved by Newton's method
//! on the full nonlinear derivative (horizontal and vertical acceleration = 0).

use akro_frames::ActuatorCmd;
use akro_params::HeliParams;

use crate::atmosphere::isa;
use crate::config::ModelSwitches;
use crate::math::{mat_vec, q_mul, q_to_dcm, Quat, V3};
use crate::model::{idx, Model, State, N_STATE};
use crate::rotor_speed::Drive;

/// Why no trim was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrimError {
    #[error("bad trim request: {0}")]
    BadRequest(String),
    #[error("trim did not converge (residual {residual:e} m/s²)")]
    NoConvergence { residual: f64 },
    #[error("trim collective {d_col} is outside the servo range")]
    OutOfRange { d_col: f64 },
}

/// A trim point.
#[derive(Debug, Clone, PartialEq)]
pub struct Trim {
    /// Servo commands holding the trim (δlat = δlon = δyaw = 0 here, see module docs).
    pub cmd: ActuatorCmd,
    /// Attitude q_EB, heading north.
    pub q_eb: [f64; 4],
    /// Main-rotor thrust along −zB [N] (negative inverted).
    pub thrust_n: f64,
    /// Collective in full precision (cmd.d_col is its f32 copy).
    pub d_col: f64,
    pub vel_ned_m_s: [f64; 3],
    /// Angle between the thrust axis and the vertical [rad] (eqs. 5.16–5.18: α(u)).
    pub tilt_rad: f64,
    /// Induced velocity of the rotor [m/s].
    pub inflow_m_s: f64,
    pub inverted: bool,
    /// Air density the trim was computed for [kg/m³].
    pub rho_kg_m3: f64,
    /// Full plant state at the trim (position at 100 m height, clear of the ground).
    pub state: [f64; N_STATE],
}

/// Hover at the density of `params.atmosphere.altitude_m`.
pub fn hover_trim(params: &HeliParams, inverted: bool) -> Result<Trim, TrimError> {
    level_flight_trim(params, 0.0, [1.0, 0.0], inverted)
}

/// Steady level flight at `speed_m_s` along body direction `dir_b` (unit vector in the
/// horizontal body plane: forward (1,0), backward (-1,0), right (0,1)…), heading north.
pub fn level_flight_trim(params: &HeliParams, speed_m_s: f64, dir_b: [f64; 2], inverted: bool) -> Result<Trim, TrimError> {
    let rho = isa(params.atmosphere.altitude_m).density_kg_m3;
    let model = Model::new(params, rho, ModelSwitches { ground: false, ..Default::default() });
    solve_level(&model, rho, speed_m_s, dir_b, inverted)
}

/// Base attitude: level, or rolled by π when inverted.
fn base_attitude(inverted: bool) -> Quat {
    if inverted {
        [0.0, 1.0, 0.0, 0.0]
    } else {
        [1.0, 0.0, 0.0, 0.0]
    }
}

pub(crate) fn solve_level(model: &Model, rho: f64, speed_m_s: f64, dir_b: [f64; 2], inverted: bool) -> Result<Trim, TrimError> {
    if !(speed_m_s.is_finite() && (0.0..=40.0).contains(&speed_m_s)) {
        return Err(TrimError::BadRequest(format!("speed {speed_m_s} m/s must be in [0, 40]")));
    }
    let n = dir_b[0].hypot(dir_b[1]);
    if !(n.is_finite() && (n - 1.0).abs() < 1e-6) {
        return Err(TrimError::BadRequest(format!("direction {dir_b:?} is not a unit vector")));
    }
    let q_base = base_attitude(inverted);
    let e = mat_vec(&q_to_dcm(q_base), [dir_b[0], dir_b[1], 0.0]);
    let vel = [speed_m_s * e[0], speed_m_s * e[1], 0.0];
    // Rotating the up-pointing lift axis toward e is a rotation about (e_y, −e_x, 0).
    let axis = [e[1], -e[0], 0.0];
    let attitude = |alpha: f64| -> Quat {
        let (s, c) = (0.5 * alpha).sin_cos();
        q_mul([c, s * axis[0], s * axis[1], s * axis[2]], q_base)
    };
    let mut vi = 0.0;
    let mut eval = |alpha: f64, d_col: f64| -> (State, f64, [f64; 2]) {
        let mut x = [0.0; N_STATE];
        x[idx::POS + 2] = -100.0;
        x[idx::VEL..idx::VEL + 3].copy_from_slice(&vel);
        x[idx::Q..idx::Q + 4].copy_from_slice(&attitude(alpha));
        let servo = [0.0, 0.0, d_col, 0.0];
        // Trim at the nominal rotor speed (the ideal governor).
        x[idx::OMEGA_MR] = model.rotor_speed.omega_nom_rad_s;
        let (_, aux) = model.derivative(&x, &servo, Drive::Ideal, [0.0; 3], &mut vi);
        x[idx::THRUST] = aux.thrust_qs_n;
        let (dx, aux) = model.derivative(&x, &servo, Drive::Ideal, [0.0; 3], &mut vi);
        x[idx::GOV_I] = aux.shaft.q_engine_nm;
        let acc: V3 = [dx[3], dx[4], dx[5]];
        (x, aux.inflow_m_s, [acc[0] * e[0] + acc[1] * e[1], acc[2]])
    };
    let sign = if inverted { -1.0 } else { 1.0 };
    let (mut alpha, mut d_col) = (0.0, sign * 0.3);
    let mut residual = f64::INFINITY;
    for _ in 0..50 {
        let (_, _, r) = eval(alpha, d_col);
        residual = r[0].hypot(r[1]);
        if residual < 1e-11 {
            break;
        }
        let (ha, hc) = (1e-7, 1e-7);
        let (_, _, ra) = eval(alpha + ha, d_col);
        let (_, _, rc) = eval(alpha, d_col + hc);
        let j = [[(ra[0] - r[0]) / ha, (rc[0] - r[0]) / hc], [(ra[1] - r[1]) / ha, (rc[1] - r[1]) / hc]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det.is_nan() || det.abs() <= 1e-300 {
            break;
        }
        let da = (j[1][1] * r[0] - j[0][1] * r[1]) / det;
        let dc = (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
        alpha -= da.clamp(-0.3, 0.3);
        d_col -= dc.clamp(-0.3, 0.3);
    }
    if residual.is_nan() || residual >= 1e-8 {
        return Err(TrimError::NoConvergence { residual });
    }
    if d_col.abs() > 1.0 {
        return Err(TrimError::OutOfRange { d_col });
    }
    let (state, inflow, _) = eval(alpha, d_col);
    Ok(Trim {
        cmd: ActuatorCmd { d_lat: 0.0, d_lon: 0.0, d_col: d_col as f32, d_yaw: 0.0, motor: None },
        q_eb: attitude(alpha),
        thrust_n: state[idx::THRUST],
        d_col,
        vel_ned_m_s: vel,
        tilt_rad: alpha,
        inflow_m_s: inflow,
        inverted,
        rho_kg_m3: rho,
        state,
    })
}
