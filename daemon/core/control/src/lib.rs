//! Control layer of the flight core: synthesised discrete controllers and the LPV plant models they were designed for.
//!
//! The controllers come from `tools/synth` (H∞ mixed-sensitivity synthesis per thesis ch. 7,
//! Hankel reduction, Tustin discretisation) as `params/controllers_<rate>hz.toml`; this crate
//! loads and validates them ([`ControllerSet`]) and runs them ([`DiscreteSs`]: `step`, or
//! `output` + `commit` for the flight core's conditional anti-windup, `scale_state` for the
//! fading of 7.3). Pure: no I/O.
//!
//! Wiring: every controller input is an error `reference − measurement` named with its unit
//! (`e_phi_rad`, `e_p_rad_s`, …), every output a command (`d_lat`, `d_theta_rad`, `y_u_m_s`, …);
//! see `LoopController::{inputs, outputs, frame}` and tools/synth/README.md.

pub mod closed_loop;
mod controller_file;
mod discrete_ss;
pub mod plants;

pub use controller_file::{
    ControllerFileError, ControllerSet, DesignPlantRecord, LoopController, Margins, StepPrediction, FORMAT_VERSION, LOOP_NAMES,
};
pub use discrete_ss::{spectral_radius, DiscreteSs, SsError, MAX_CONTROLLER_SPECTRAL_RADIUS};
