//! Navigation layer of the flight core: GPS/INS error-state EKF (pure, deterministic, no I/O).
//!
//! - [`geo`]: WGS-84 ↔ local NED about the home point (`akro_frames::geo`, the conversion the
//!   plant, the HIL codec and the daemon use too; re-exported here for the core's users).
//! - [`Ekf`]: an error-state (multiplicative) EKF with 18 error states
//!   δx = [δp_NED(3), δv_NED(3), δθ_NED(3), δb_gyro(3), δb_accel(3), δb_GPS,NE(2), δb_baro(1)],
//!   predicted at every IMU sample (50 Hz; any rate with the real sample spacing), fusing GPS
//!   position/velocity at their time of validity (delayed-horizon retrodiction), barometer and
//!   3-axis magnetometer; initial alignment by TRIAD from accelerometer + magnetometer (ground or
//!   air, any attitude); 5σ innovation gates, GPS glitch handling (reject, then soft
//!   convergence inside a glitch radius or reset beyond it), dead reckoning during GPS loss,
//!   gyro clipping detection with covariance inflation and optional commanded-rate aid.
//!
//! The GPS horizontal bias and the barometer offset are states because the sensors have them
//! (Gauss-Markov σ 0.7 m / 120 s; random walk drift): without them the filter would average
//! the correlated GPS error as if it were white and be overconfident. Magnetic field and wind
//! states (PX4 EKF2, ArduPilot EKF3) are not estimated: the field is known from the parameters
//! (no calibration errors are simulated) and without airspeed the wind is not observable in a
//! way the helicopter's guidance would use.

// `!(x <= lim)` is used on purpose: it is also true for NaN, which must fail the check.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod config;
pub use akro_frames::geo;
pub mod solution;
pub mod state;
pub mod status;

mod aiding;
mod align;
mod delay;
mod ekf;
mod fusion;
mod gps;
mod group;
mod input;
mod predict;

pub use config::{ConfigError, EkfConfig};
pub use ekf::{Ekf, RateAid};
pub use geo::{GeoError, GeoHome};
pub use solution::{NavSolution, NavValid};
pub use status::{EkfCounters, EkfMode, EkfStatus, Innovations, Outcome, RejectReason, TickReport};
