//! Lockstep harness: the simulated plant and the flight core stepped together in one process
//! (no I/O in the loop, fixed seed, deterministic), as the closed-loop tests and `akro-fly` use it.
//!
//! ```ignore
//! let mut sim = Sim::new(7)?;
//! sim.wait_nav_ready(60.0)?;
//! sim.command(CoreCommand::Arm)?;
//! sim.takeoff(10.0, 30.0)?;
//! let t0 = sim.time_s();
//! sim.run_seconds(120.0);
//! let f = sim.trace().since(t0).hover_figures(setpoint);
//! ```

pub mod autorotation;
pub mod joins;
pub mod maneuver;
mod perturb;
mod scenario;
mod sim;
mod trace;
pub mod wpl;
pub use trace::uq;

pub use perturb::{perturbed_params, perturbed_params_masked, perturbed_params_spread};
pub use scenario::*;
pub use sim::{Sim, SimError, SimOptions};
pub use trace::{HoverFigures, Sample, Trace, TraceView};
