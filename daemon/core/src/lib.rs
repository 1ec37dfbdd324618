//! The akro flight core: pure and deterministic. Everything here is a plain struct stepped with a
//! fixed `dt`; no I/O, no async, no clock. Time arrives with the sensor frame.
//!
//! Layers (one crate each, so that no I/O dependency can reach them):
//! - [`akro_nav`]: navigation (EKF);
//! - [`akro_traj`]: reference trajectories (ch. 6, 7.2);
//! - [`akro_control`]: synthesised controllers (ch. 7.4–7.6);
//! - this crate: guidance, attitude/heave control, mode logic and the ordered `step`.

pub use akro_control as control_data;
pub use akro_frames as frames;
pub use akro_nav as nav;
pub use akro_params as params;
pub use akro_traj as traj;
