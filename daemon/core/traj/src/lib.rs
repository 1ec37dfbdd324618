//! Trajectory layer of the flight core (thesis ch. 6, 7.2): segment library, mission compiler,
//! storage as nodes every dT = 0.2 s, and the on-board reconstruction (trajectory generator FSM).
//!
//! Pure code: no I/O, no clocks. Frames: NED earth frame `e`, body `b` (x nose, y right, z down),
//! error frame `X` (1X along the track, eq. 6.10/6.14). Quaternions are `[w, x, y, z]`,
//! Hamilton convention, `q_eb` maps body vectors to NED (`v_ned = q_eb ⊗ v_b ⊗ q_eb*`).
//!
//! Flow: [`compile`] turns MAVLink mission items into a [`CompiledTrajectory`] (50 Hz synthesis
//! of every segment, stored as [`Node`]s), and the [`TrajectoryGenerator`] replays it (Fig. 7.2).
//!
//! Layout: `segments/` the segment library (hover, vertical, straight/pirouette, acceleration,
//! climb in forward flight, curves/circles, aerobatics), `builder` the 50 Hz synthesis buffer (nominal rates by
//! differentiation of the attitude, u* from `controls`), `compiler/` the mission compiler,
//! `spline` + `generator` the on-board reconstruction.
//!
//! Choices where the thesis is silent or its equations do not fit (documented at the code):
//! - The drag tilt α_BX (eq. 5.17) is applied about the 2X axis (the thrust leans along the
//!   track for every sideslip); this equals q_β q_α of eq. 6.4 at β = 0 and β = π.
//! - Aerobatic maneuvers are body-rate profiles (cubic ramps of eq. 6.5 on one axis at a time)
//!   flown through a point-mass model (gravity, thrust along −zB, tilt-law drag) with a
//!   collective law; the thrust is bounded by what the collective range gives (eq. 4.59).
//! - Physics: rotor thrust and its inversion, drag, tilt law, input gains and atmosphere are
//!   the shared `akro-model` crate that the simulated plant flies, so u* is the plant's trim.
//!   With the disc tilted into the flow (wB = −V·sin α) level flight needs δcol 0.278 / 0.259 /
//!   0.333 at 5 / 10 / 15 m/s (NOTES §1's 0.27 / 0.21 / 0.19 assume the disc edge-on).
//! - The nominal collective keeps a margin: |u*_col| ≤ 0.9 (`builder::COL_MARGIN`) on every
//!   node, else the mission is refused ([`Rule::ControlLimit`]). Steady level flight reaches
//!   0.9 at 26.7 m/s, the acceleration to it earlier: DO_CHANGE_SPEED above the cruise limit
//!   (25.6 m/s) is refused. The envelope's 35 m/s is reachable only in a dive (≈32°).
//! - Aerobatic entries at the thesis speeds: hammerhead 19 m/s and loop 18 m/s (≈27 m tall) from
//!   level flight; the aileron roll's 29 m/s lies beyond the level-flight limit, so its speed
//!   gain is a shallow dive (≈10°, `segments::accel::dive_speed_gain`; ≈48 m of height).
//! - Shows in line (issue 16; the thesis flies its maneuvers one by one, its aileron roll taking
//!   its speed from the hammerhead before it, 8.3.4): a loop, roll, hammerhead or half loop after
//!   a plain waypoint is entered in line: the leg passes its waypoint at speed, straight on, and
//!   the maneuver's speed gain goes on from there. After a maneuver the next leg is joined in
//!   flight: a curve onto its track (at the exit speed when a maneuver follows and the turn is
//!   gentle, else after slowing to cruise; up to a turn-around), the height the maneuver lost
//!   climbed back at the envelope's climb rate from the slow-down on (`segments::climb`), the
//!   waypoint before a maneuver passed at speed (what of the climb does not fit is carried into
//!   that maneuver, whose floor check counts it, else the leg stops there: the height does not
//!   allow the join), one whose corner and stop do not fit flown over; a stop only where the plan
//!   needs one (a set heading, a pirouette, a hold, FLIP/FUNNEL, hover items, the end), the rest
//!   of a climb then at the stop.
//! - ArduPilot mission semantics where NOTES §3 is silent (docs/akrod.md has the table): a
//!   waypoint's param3 = 0 passes through the point (the turn starts at it and rejoins the next
//!   leg from the outside), > 0 a fly-by within that distance; altitude changes between legs are
//!   flown along the legs (`segments::climb`), the corner slower where the next leg needs it;
//!   DO_JUMP is unrolled before synthesis (`compiler::jumps`), the ROI items set the sideslip of
//!   each sample after synthesis (`compiler::roi`).

pub mod builder;
mod compiler;
mod controls;
pub mod demo;
mod envelope;
mod error;
mod generator;
mod glide_reach;
mod mission;
mod node;
mod profiles;
mod quat;
pub mod results;
pub mod segments;
mod spline;
mod start;
mod tilt;
mod wire_item;

pub use compiler::{compile, compile_detailed, compile_from, cruise_speed_limit_m_s};
pub use controls::NominalControls;
pub use envelope::Envelope;
pub use error::{CompileError, Rule};
pub use generator::{GenState, TrajectoryGenerator};
pub use glide_reach::{glide_reach, glide_reach_m, GlideReachReport, ReachGap, GLIDE_RATIO_ASSUMED, OVER_SITE_M, RESERVE_HEIGHT_M};
pub use mission::{cmd, frame, MissionItem, StartState};
pub use node::{CompiledTrajectory, ManeuverId, MoveKind, Node, Reference, Tolerances, DT_NODE_S, DT_SAMPLE_S};
pub use profiles::{quintic_velocity, RateProfile};
pub use spline::SmoothingSpline;
pub use start::{compile_mission, compile_mission_in_flight, first_flown_seq, is_home_line, raised_takeoffs, DEFAULT_TAKEOFF_ALT_M};
pub use tilt::tilt_angle_rad;
pub use wire_item::{from_wire, is_global_frame, is_local_frame, PositionError, WireItem};
