//! What the MAVLink services need from the vehicle: the flight core's command/status/events
//! interface plus mission loading and, in simulation, the truth. The embedded simulation
//! (`sim::Helicopter`) implements it; tests use a scripted fake.

use crate::decode::ItemWire;
use crate::services::mission::MissionRefusal;
use akro_core::{CommandError, CoreCommand, CoreEvent, CoreStatus};
use akro_frames::{SensorFrame, TruthState};

/// One control tick as the identification log records it: the sensor frame the core stepped on
/// and its status right after that step.
#[derive(Debug, Clone)]
pub struct TickSample {
    pub frame: SensorFrame,
    pub status: CoreStatus,
}

/// What flies: the embedded simulation, or a board (a flight board or a `sim-plant` process
/// over the HIL link: the daemon cannot change its sensors).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleKind {
    Simulated,
    Board,
}

pub trait Vehicle {
    fn kind(&self) -> VehicleKind;
    fn status(&self) -> CoreStatus;
    fn command(&mut self, cmd: CoreCommand) -> Result<(), CommandError>;
    fn take_events(&mut self) -> Vec<CoreEvent>;
    /// Compile `items` (MAVLink representation) and load them into the core; an empty list
    /// clears the mission. On refusal nothing changes.
    fn load_mission(&mut self, items: &[ItemWire]) -> Result<(), MissionRefusal>;
    /// Geodetic → local NED about home (DO_REPOSITION, SET_POSITION_TARGET_GLOBAL_INT).
    fn to_ned(&self, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> Option<[f64; 3]>;
    /// The simulated truth (None with a real board).
    fn truth(&self) -> Option<TruthState>;
    /// The last sensor frame (HIGHRES_IMU, GPS_RAW_INT).
    fn last_sensors(&self) -> Option<SensorFrame>;
    /// The SIM_* parameter values for the simulated plant's sensors, from the next frame on (only
    /// asked of a `VehicleKind::Simulated` vehicle; the levels: `services::sim_noise::noise`).
    fn set_sim_noise(&mut self, _values: &crate::services::param_table::ParamValues) -> Result<(), String> {
        Err("no simulated sensors".into())
    }
    /// Record every control tick (not only those of an identification sweep) from now on.
    fn set_tick_log(&mut self, _all_ticks: bool) {}
    /// The ticks recorded since the last call: every tick while an identification sweep runs,
    /// or every tick after `set_tick_log(true)`.
    fn take_tick_log(&mut self) -> Vec<TickSample> {
        Vec::new()
    }
}
