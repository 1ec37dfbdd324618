//! akro-verify: verification campaigns (issue 19). N lockstep runs of a mission, each a seed,
//! over a declared distribution of airframes (±x % per parameter group), steady wind and its
//! direction, turbulence, GPS receiver class, GPS faults at random times and the control rate;
//! per run a verdict (finished, above the floor, inside the fence, no crash) and figures (lowest
//! point, path deviation, exit errors per maneuver). Runs are independent and deterministic, so
//! they spread over a thread pool (`campaign`) or a Ray cluster (`ray_verify.py`) with the same
//! bits per seed. See docs/verify.md.

pub mod campaign;
pub mod dist;
pub mod mission;
pub mod plan;
pub mod run;
pub mod stats;

pub use campaign::{run_campaign, thinned_track, TrackLine};
pub use dist::{Distribution, Draw, GpsClass, Span, TurbulenceLevel};
pub use mission::Mission;
pub use run::{fly, AutorotationLanding, FailKind, Flown, ManeuverExit, RunRecord};
