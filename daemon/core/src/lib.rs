//! The akro flight core: pure and deterministic. Everything here is a plain struct stepped with a
//! fixed `dt`; no I/O, no async, no clock. Time arrives with the sensor frame.
//!
//! Layers (one crate each, so that no I/O dependency can reach them):
//! - [`akro_nav`]: navigation (EKF);
//! - [`akro_traj`]: reference trajectories (ch. 6, 7.2);
//! - [`akro_control`]: synthesised controllers (ch. 7.4–7.6) and the one discrete state-space
//!   runner the loops use ([`akro_control::DiscreteSs`]: output before the state commit, for the
//!   conditional anti-windup, and state fading, 7.3);
//! - this crate: guidance, attitude/heave control, mode logic and the ordered `step`.
//!
//! The public API is in [`api`] (re-exported at the crate root) and [`FlightCore`].
//!
//! Where the core goes beyond or reads the thesis (each documented at its code):
//! - calcQuatRef takes the trajectory's whole nominal attitude q* = q_XE·q_β·q_α·q_γ (eq. 6.3)
//!   and applies the velocity loops' (ΔΦ, ΔΘ) as a rotation in frame X on top of it
//!   ([`geometry::corrected_attitude`]); identical to eq. 7.32 for α* = 0, first-order otherwise.
//! - Re-anchoring (7.3) is applied continuously while the guidance fades back in, weighted by
//!   f_akro, and the accumulated shift is bled back once guided — horizontally τ 10 s (3 s once
//!   the trajectory has ended), ≤ 1 m/s, vertically τ 2 s, ≤ 2 m/s (a maneuver that ended low
//!   must not hand its height deficit to the next one) — so absolute mission waypoints and
//!   planned heights are still met.
//! - The open-loop collective of aerobatics (eq. 7.57) is scaled by the thrust-trim ratio the
//!   heave loop needed in guided flight (robustness to thrust-model errors).
//! - Touchdown is detected from physical evidence only ([`land_detector`]): the ground carrying a
//!   collective well below hover with no vertical speed for 0.5 s, or the skid impact (specific
//!   force > 1.25 g) within 3 m of the expected ground; the collective is then cut and the core
//!   disarms. A target's or a trajectory's coordinates never disarm. On the skids
//!   before takeoff the loops are held reset and the collective is slewed, never stepped.

pub mod api;
pub mod attitude;
pub mod autorotation;
mod autorotation_action;
pub mod baro_climb;
mod commands;
pub mod controllers;
pub mod crash_check;
mod fence_action;
mod flight_core;
pub mod geofence;
pub mod geometry;
pub mod guidance;
pub mod heave;
pub mod hold_limit;
pub mod land_detector;
pub mod ident;
pub mod manual;
pub mod maneuver_tracking;
mod nav_view;
pub mod reference;
pub mod rsc;
pub mod weathervane;
pub mod wind_estimate;

pub use api::*;
pub use autorotation::{ArPhase, AutorotationConfig};
pub use controllers::WIRING;
pub use commands::MissionLoadError;
pub use flight_core::FlightCore;
pub use geofence::{FenceAction, FenceCircle, FenceConfig, FenceGeometry, FencePolygon, FenceStatus};
pub use ident::{Chirp, ChirpConfig, ChirpError, IdentChannel};
pub use rsc::{RotorState, RotorStatus, RscConfig, RscMode};

pub use akro_control::ControllerSet;
pub use akro_traj::{CompiledTrajectory, MissionItem};

pub use akro_control as control_data;
pub use akro_frames as frames;
pub use akro_nav as nav;
pub use akro_params as params;
pub use akro_traj as traj;
