//! The vehicle: flight core + its plant. The plant is either embedded (`sim_plant::Plant`, stepped
//! in lockstep by [`Helicopter::step`]) or external (`--board`: frames arrive over the HIL link and
//! are fed with [`Helicopter::step_frame`]). Either way the sensor timestamp is the core's clock.
//! Implements [`Vehicle`] for the services.

use crate::decode::{frame_is_global, frame_is_local, ItemWire};
use crate::services::mission::{result, MissionRefusal};
use crate::vehicle::{TickSample, Vehicle, VehicleKind};
use akro_core::{CommandError, CoreCommand, CoreConfig, CoreEvent, CoreStatus, FlightCore, MissionLoadError};
use akro_frames::{ActuatorCmd, SensorFrame, TruthState};
use akro_nav::geo::GeoHome;
use akro_params::HeliParams;
use akro_traj::MissionItem;
use sim_plant::{Plant, SimConfig};

pub struct Helicopter {
    pub core: FlightCore,
    /// The embedded plant; None with an external plant (`--board`).
    pub plant: Option<Plant>,
    /// Truth reported by an external simulated plant (HIL_STATE_QUATERNION).
    truth_ext: Option<TruthState>,
    /// What rebuilds the core after an external plant restarts (new session).
    cfg: CoreConfig,
    controllers: akro_core::ControllerSet,
    params: HeliParams,
    home: GeoHome,
    cmd: ActuatorCmd,
    last: Option<SensorFrame>,
    dt_s: f64,
    /// Per-tick records for the identification log (see `Vehicle::take_tick_log`).
    tick_log: std::collections::VecDeque<TickSample>,
    tick_log_all: bool,
}

/// Ticks kept when nobody drains the log (10 s at 50 Hz); older ones are dropped.
const TICK_LOG_MAX: usize = 500;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("flight core: {0}")]
    Core(#[from] akro_core::CoreError),
    #[error("plant: {0}")]
    Plant(#[from] sim_plant::PlantError),
    #[error("home: {0}")]
    Home(String),
    #[error("no embedded plant (the plant is external: --board)")]
    NoEmbeddedPlant,
}

impl Helicopter {
    pub fn new(cfg: CoreConfig, params: &HeliParams, controllers: akro_core::ControllerSet, seed: u64) -> Result<Self, SimError> {
        Self::with_plant_airframe(cfg, params, params, controllers, seed)
    }

    /// The embedded plant flies `plant_params` while the flight core keeps its nominal
    /// `params` (`--plant-airframe`: how an identification proves it measures the airframe).
    pub fn with_plant_airframe(
        cfg: CoreConfig,
        params: &HeliParams,
        plant_params: &HeliParams,
        controllers: akro_core::ControllerSet,
        seed: u64,
    ) -> Result<Self, SimError> {
        let sim_cfg = SimConfig {
            seed,
            home: cfg.home,
            ..SimConfig::default()
        };
        let plant = Plant::new(plant_params, sim_cfg)?;
        let mut v = Self::new_external(cfg, params, controllers)?;
        v.plant = Some(plant);
        Ok(v)
    }

    /// A vehicle whose plant is outside the process (`--board`): fed by [`Self::step_frame`].
    pub fn new_external(cfg: CoreConfig, params: &HeliParams, controllers: akro_core::ControllerSet) -> Result<Self, SimError> {
        // The core refuses a home out of range (`FlightCore::new`): checked here first for the reason.
        let home = cfg.home;
        home.check().map_err(|e| SimError::Home(e.to_string()))?;
        let core = FlightCore::new(cfg, params, controllers.clone())?;
        Ok(Self {
            core,
            plant: None,
            truth_ext: None,
            cfg,
            controllers,
            params: params.clone(),
            home,
            // Before the core's first step the motor output is off.
            cmd: ActuatorCmd::POWER_UP,
            last: None,
            dt_s: cfg.dt_s,
            tick_log: std::collections::VecDeque::new(),
            tick_log_all: false,
        })
    }

    /// One control period of the embedded plant: plant → sensors → core → actuators (held for
    /// the next period).
    pub fn step(&mut self) -> Result<(), SimError> {
        let plant = self.plant.as_mut().ok_or(SimError::NoEmbeddedPlant)?;
        let frame = plant.step(&self.cmd, self.dt_s)?;
        self.cmd = self.core.step(&frame);
        self.last = Some(frame);
        self.record_tick(&frame);
        Ok(())
    }

    fn record_tick(&mut self, frame: &SensorFrame) {
        if self.tick_log_all || self.core.ident_status().is_some() {
            if self.tick_log.len() >= TICK_LOG_MAX {
                self.tick_log.pop_front();
            }
            self.tick_log.push_back(TickSample { frame: *frame, status: self.core.status() });
        }
    }

    /// `--arm-at`: the core's deterministic start (`CoreCommand::StartAt`) at `at_s` of sensor time.
    pub fn set_auto_start(&mut self, at_s: f64) {
        let _ = self.core.command(CoreCommand::StartAt { time_us: (at_s * 1e6).round() as u64 });
    }

    /// The reason the deterministic start was refused (once): the shell stops with it.
    pub fn take_auto_start_error(&mut self) -> Option<String> {
        self.core.take_start_refusal()
    }

    /// One control period on a frame from an external plant; returns the command to answer it.
    /// The link (akro-hil) has already rejected invalid, duplicate and out-of-order frames.
    pub fn step_frame(&mut self, frame: &SensorFrame) -> ActuatorCmd {
        self.cmd = self.core.step(frame);
        self.last = Some(*frame);
        self.record_tick(frame);
        self.cmd
    }

    /// Truth from an external simulated plant (SIM_STATE).
    pub fn set_truth(&mut self, t: TruthState) {
        self.truth_ext = Some(t);
    }

    /// An external plant started a new session (its clock restarted): a fresh core on the
    /// ground at home, the last command forgotten. The caller reloads the mission.
    pub fn restart_core(&mut self) -> Result<(), SimError> {
        self.core = FlightCore::new(self.cfg, &self.params, self.controllers.clone())?;
        self.cmd = ActuatorCmd::default();
        self.last = None;
        self.truth_ext = None;
        Ok(())
    }

    /// Control period [s] (1 / the controllers' rate, CTL_RATE_HZ).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Sensor clock [µs]: the embedded plant's time, or the last external frame's.
    pub fn time_us(&self) -> u64 {
        match &self.plant {
            Some(p) => p.time_us(),
            None => self.last.map_or(0, |f| f.time_us),
        }
    }

    /// MAVLink item → compiler item: the integers scaled to degrees / metres, then the one
    /// reading of frames and positions (`akro_traj::from_wire`); a position that cannot be used
    /// names its field (MAV_MISSION_INVALID_PARAM5_X / 6_Y / 7, as ArduPilot answers).
    pub fn to_traj_item(&self, it: &ItemWire) -> Result<MissionItem, MissionRefusal> {
        // (Divided, not multiplied by 1e-7: the same bits as the degrees a GCS meant.)
        let per_unit = if frame_is_global(it.frame) {
            1e7
        } else if frame_is_local(it.frame) {
            1e4
        } else {
            1.0
        };
        let w = akro_traj::WireItem {
            seq: it.seq,
            frame: it.frame,
            command: it.command,
            params: it.params,
            x: it.x as f64 / per_unit,
            y: it.y as f64 / per_unit,
            z: it.z as f64,
            autocontinue: it.autocontinue != 0,
        };
        akro_traj::from_wire(&w, &self.home).map_err(|e| {
            let code = match &e {
                akro_traj::PositionError::AltitudeNotANumber => result::INVALID,
                akro_traj::PositionError::Geo(g) => result::for_geo(g),
            };
            MissionRefusal { code, text: format!("item {}: {e}", it.seq) }
        })
    }
}

impl Vehicle for Helicopter {
    fn kind(&self) -> VehicleKind {
        if self.plant.is_some() {
            VehicleKind::Simulated
        } else {
            VehicleKind::Board
        }
    }
    fn status(&self) -> CoreStatus {
        self.core.status()
    }
    fn command(&mut self, cmd: CoreCommand) -> Result<(), CommandError> {
        // Run-time configuration is remembered for `restart_core` (a new plant session keeps it).
        let (limits, failsafe) = match &cmd {
            CoreCommand::SetLimits(l) => (Some(*l), None),
            CoreCommand::SetFailsafe(f) => (None, Some(*f)),
            _ => (None, None),
        };
        self.core.command(cmd)?;
        if let Some(l) = limits {
            self.cfg.limits = l;
        }
        if let Some(f) = failsafe {
            self.cfg.failsafe = f;
        }
        Ok(())
    }
    fn take_events(&mut self) -> Vec<CoreEvent> {
        self.core.take_events()
    }
    /// The stored mission goes to the core as items (seqs as uploaded, a home line included):
    /// the core compiles it now (refusals at upload) and again from wherever it is when AUTO
    /// starts (`akro_traj::compile_mission`, the path the closed-loop tests fly).
    fn load_mission(&mut self, items: &[ItemWire]) -> Result<(), MissionRefusal> {
        let denied = |e: CommandError| MissionRefusal { code: result::DENIED, text: format!("mission refused: {}", e.reason) };
        if items.is_empty() {
            return self.core.command(CoreCommand::ClearMission).map_err(denied);
        }
        let traj_items = items.iter().map(|i| self.to_traj_item(i)).collect::<Result<Vec<_>, _>>()?;
        self.core.load_mission_items(traj_items).map_err(|e| match e {
            MissionLoadError::Busy(e) => denied(e),
            MissionLoadError::Compile(e) => MissionRefusal { code: e.mav_mission_result(), text: e.to_string() },
        })
    }
    fn to_ned(&self, lat_deg: f64, lon_deg: f64, alt_msl_m: f64) -> Option<[f64; 3]> {
        self.home.try_to_ned(lat_deg, lon_deg, alt_msl_m).ok()
    }
    fn truth(&self) -> Option<TruthState> {
        match &self.plant {
            Some(p) => Some(p.truth()),
            None => self.truth_ext,
        }
    }
    fn last_sensors(&self) -> Option<SensorFrame> {
        self.last
    }
    fn set_sim_noise(&mut self, values: &crate::services::param_table::ParamValues) -> Result<(), String> {
        match &mut self.plant {
            Some(p) => {
                p.set_sensor_noise(&crate::services::sim_noise::noise(values)).map_err(|e| e.to_string())?;
                // SIM_ENGINE_FAIL: from the next step.
                p.set_engine_failed(values.sim_engine_fail != 0.0);
                Ok(())
            }
            None => Err("no embedded plant".into()),
        }
    }
    fn set_tick_log(&mut self, all_ticks: bool) {
        self.tick_log_all = all_ticks;
    }
    fn take_tick_log(&mut self) -> Vec<TickSample> {
        self.tick_log.drain(..).collect()
    }
}
