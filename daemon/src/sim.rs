//! The vehicle: flight core + its plant. The plant is either embedded (`sim_plant::Plant`, stepped
//! in lockstep by [`SimVehicle::step`]) or external (`--board`: frames arrive over the HIL link and
//! are fed with [`SimVehicle::step_frame`]). Either way the sensor timestamp is the core's clock.
//! Implements [`Vehicle`] for the services.

use crate::decode::{frame_is_global, frame_is_local, ItemWire};
use crate::services::mission::{result, MissionRefusal};
use crate::vehicle::{TickSample, Vehicle};
use akro_core::{CommandError, CoreCommand, CoreConfig, CoreEvent, CoreStatus, FlightCore, LandedState};
use akro_frames::{ActuatorCmd, SensorFrame, TruthState};
use akro_nav::geo::GeoHome;
use akro_params::HeliParams;
use akro_traj::{Envelope, MissionItem, StartState};
use sim_plant::{Plant, SimConfig};

pub struct SimVehicle {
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
    env: Envelope,
    cmd: ActuatorCmd,
    last: Option<SensorFrame>,
    dt_s: f64,
    /// Core item index → MAVLink seq of the stored mission (None: an item the daemon inserted).
    /// They differ when the mission starts with a QGC WPL home line (not flown) or without a
    /// takeoff (an implicit takeoff is inserted, as PX4 does).
    seq_map: Vec<Option<u16>>,
    /// Per-tick records for the identification log (see `Vehicle::take_tick_log`).
    tick_log: std::collections::VecDeque<TickSample>,
    tick_log_all: bool,
    /// `--arm-at`: sensor time [µs] of the deterministic start (None: none, or done).
    auto_start_us: Option<u64>,
    /// Why the deterministic start was refused (the shell stops with it).
    auto_start_error: Option<String>,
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

impl SimVehicle {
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
            home: sim_plant::Home { lat_deg: cfg.home.lat_deg, lon_deg: cfg.home.lon_deg, alt_msl_m: cfg.home.alt_msl_m },
            ..SimConfig::default()
        };
        let plant = Plant::new(plant_params, sim_cfg)?;
        let mut v = Self::new_external(cfg, params, controllers)?;
        v.plant = Some(plant);
        Ok(v)
    }

    /// A vehicle whose plant is outside the process (`--board`): fed by [`Self::step_frame`].
    pub fn new_external(cfg: CoreConfig, params: &HeliParams, controllers: akro_core::ControllerSet) -> Result<Self, SimError> {
        let home = GeoHome::new(cfg.home.lat_deg, cfg.home.lon_deg, cfg.home.alt_msl_m).map_err(|e| SimError::Home(e.to_string()))?;
        let core = FlightCore::new(cfg, params, controllers.clone())?;
        Ok(Self {
            core,
            plant: None,
            truth_ext: None,
            cfg,
            controllers,
            params: params.clone(),
            home,
            env: Envelope::default(),
            cmd: ActuatorCmd::default(),
            last: None,
            dt_s: cfg.dt_s,
            seq_map: Vec::new(),
            tick_log: std::collections::VecDeque::new(),
            tick_log_all: false,
            auto_start_us: None,
            auto_start_error: None,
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
        self.auto_start(frame.time_us);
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

    /// `--arm-at`: at the first step at or after `at_s` of sensor time, arm and start the
    /// mission (what a GCS sends: COMPONENT_ARM_DISARM, MISSION_START 0). Run inside the step,
    /// so the embedded and the `--board` vehicle get the commands between the same two steps.
    pub fn set_auto_start(&mut self, at_s: f64) {
        self.auto_start_us = Some((at_s * 1e6).round() as u64);
    }

    /// The reason the deterministic start was refused (once).
    pub fn take_auto_start_error(&mut self) -> Option<String> {
        self.auto_start_error.take()
    }

    fn auto_start(&mut self, now_us: u64) {
        let Some(at) = self.auto_start_us else { return };
        if now_us < at {
            return;
        }
        self.auto_start_us = None;
        let r = self.command(CoreCommand::Arm).and_then(|()| self.command(CoreCommand::MissionStart { first_item: 0 }));
        if let Err(e) = r {
            self.auto_start_error = Some(format!("--arm-at {:.3} s: refused at {:.3} s: {}", at as f64 * 1e-6, now_us as f64 * 1e-6, e.reason));
        }
    }

    /// One control period on a frame from an external plant; returns the command to answer it.
    /// The link (akro-hil) has already rejected invalid, duplicate and out-of-order frames.
    pub fn step_frame(&mut self, frame: &SensorFrame) -> ActuatorCmd {
        self.cmd = self.core.step(frame);
        self.last = Some(*frame);
        self.record_tick(frame);
        self.auto_start(frame.time_us);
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

    /// The home line of a QGC WPL file as MAVProxy/QGC send it (seq 0 = a NAV_WAYPOINT at home,
    /// at ground level, GLOBAL frame): ArduPilot treats it as home, not as a destination; so do we
    /// (it stays in the stored mission so that a download returns what was uploaded).
    pub fn is_home_line(&self, it: &ItemWire) -> bool {
        if it.seq != 0 || it.command != 16 || !frame_is_global(it.frame) {
            return false;
        }
        let ground = match it.frame {
            0 | 5 => (it.z as f64 - self.home.alt_msl_m()).abs() < 5.0,
            _ => (it.z as f64).abs() < 0.5,
        };
        let here = (it.x == 0 && it.y == 0)
            || self.home.try_to_ned(it.x as f64 / 1e7, it.y as f64 / 1e7, self.home.alt_msl_m()).is_ok_and(|n| n[0].hypot(n[1]) < 5.0);
        ground && here
    }

    fn to_mav(&self, core_seq: u16) -> Option<u16> {
        if self.seq_map.is_empty() {
            return Some(core_seq);
        }
        self.seq_map.get(core_seq as usize).copied().flatten()
    }

    /// MAVLink seq → core index: the item itself, or the implicit takeoff before the first one;
    /// a home line (not flown) maps onto the first flown item.
    fn to_core(&self, mav_seq: u16) -> u16 {
        if self.seq_map.is_empty() {
            return mav_seq;
        }
        let i = self
            .seq_map
            .iter()
            .position(|m| *m == Some(mav_seq))
            .or_else(|| self.seq_map.iter().position(|m| m.is_some_and(|s| s > mav_seq)))
            .unwrap_or(0);
        // Starting at the first real item includes the implicit takeoff before it.
        if i == 1 && self.seq_map[0].is_none() {
            0
        } else {
            i as u16
        }
    }

    /// MAVLink item → compiler item (positions converted to local NED about home).
    /// A DO_JUMP's target (param1, a MAVLink seq) is mapped to the compiler's index by
    /// `load_mission`.
    pub fn to_traj_item(&self, it: &ItemWire) -> Result<MissionItem, MissionRefusal> {
        let bad = |code: u8, why: &str| MissionRefusal { code, text: format!("item {}: {why}", it.seq) };
        let mut pos = [f64::NAN; 3];
        if frame_is_global(it.frame) {
            let (lat, lon) = (it.x as f64 / 1e7, it.y as f64 / 1e7);
            let alt = match it.frame {
                0 | 5 => it.z as f64,                       // GLOBAL(_INT): above MSL
                _ => self.home.alt_msl_m() + it.z as f64, // RELATIVE_ALT(_INT)
            };
            if !alt.is_finite() {
                return Err(bad(result::INVALID, "altitude is not a number"));
            }
            // lat = lon = 0 means "here" for NAV items (NOTES §3: LOITER_TIME 0,0).
            if it.x != 0 || it.y != 0 {
                let ned = self.home.try_to_ned(lat, lon, alt).map_err(|e| bad(result::INVALID, &format!("position: {e}")))?;
                pos = ned;
            } else {
                pos[2] = self.home.alt_msl_m() - alt;
            }
            // Altitude 0 on a NAV item means "the current altitude" (ArduPilot's
            // `loc_from_cmd`), in every global frame, MSL included: the compiler reads NaN so.
            if it.z == 0.0 && ALT0_IS_CURRENT.contains(&it.command) {
                pos[2] = f64::NAN;
            }
        } else if frame_is_local(it.frame) {
            pos = [it.x as f64 / 1e4, it.y as f64 / 1e4, it.z as f64];
        } else if it.frame != 2 {
            return Err(bad(result::UNSUPPORTED_FRAME, &format!("frame {} is not supported", it.frame)));
        }
        Ok(MissionItem { seq: it.seq, command: it.command, frame: it.frame, params: it.params, pos_ned_m: pos, autocontinue: it.autocontinue != 0 })
    }
}

/// NAV commands whose altitude 0 means "the current altitude" (ArduPilot Copter): WAYPOINT,
/// LOITER_UNLIM, LOITER_TURNS, LOITER_TIME, LAND, SPLINE_WAYPOINT.
const ALT0_IS_CURRENT: [u16; 6] = [16, 17, 18, 19, 21, 82];

/// MAV_MISSION_INVALID_PARAM1.
const MAV_MISSION_INVALID_PARAM1: u8 = 6;

/// DO_JUMP targets are MAVLink seqs; the compiler wants its own indices (the home line is not
/// flown, an implicit takeoff may come first). A target that is no flown item (the home line,
/// beyond the mission) is refused naming the DO_JUMP. ArduPilot refuses a jump to item 0 (home)
/// the same way.
fn remap_jump_targets(items: &mut [MissionItem], seq_map: &[Option<u16>], first_mav_seq: u16) -> Result<(), MissionRefusal> {
    for i in 0..items.len() {
        if items[i].command != akro_traj::cmd::DO_JUMP {
            continue;
        }
        let mav_seq = seq_map[i].unwrap_or(first_mav_seq);
        let target = items[i].params[0];
        let core = (target.is_finite() && target.fract() == 0.0 && target >= 0.0)
            .then(|| seq_map.iter().position(|m| *m == Some(target as u16)))
            .flatten()
            .ok_or_else(|| MissionRefusal {
                code: MAV_MISSION_INVALID_PARAM1,
                text: format!("item {mav_seq}: DO_JUMP target {target} is not a flown item of the mission"),
            })?;
        items[i].params[0] = core as f32;
    }
    Ok(())
}

impl Vehicle for SimVehicle {
    fn status(&self) -> CoreStatus {
        let mut st = self.core.status();
        // The implicit takeoff shows as the first real item.
        st.mission_current = st.mission_current.map(|c| self.to_mav(c).or_else(|| self.seq_map.iter().flatten().next().copied()).unwrap_or(c));
        st
    }
    fn command(&mut self, cmd: CoreCommand) -> Result<(), CommandError> {
        let cmd = match cmd {
            CoreCommand::MissionStart { first_item } => CoreCommand::MissionStart { first_item: self.to_core(first_item) },
            CoreCommand::SetMissionCurrent(n) => CoreCommand::SetMissionCurrent(self.to_core(n)),
            c => c,
        };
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
        let events = self.core.take_events();
        events
            .into_iter()
            .filter_map(|e| match e {
                CoreEvent::ItemReached(s) => self.to_mav(s).map(CoreEvent::ItemReached),
                CoreEvent::MissionCurrent(s) => self.to_mav(s).map(CoreEvent::MissionCurrent),
                CoreEvent::ManeuverStarted { item_seq } => self.to_mav(item_seq).map(|item_seq| CoreEvent::ManeuverStarted { item_seq }),
                CoreEvent::ManeuverFinished { item_seq } => self.to_mav(item_seq).map(|item_seq| CoreEvent::ManeuverFinished { item_seq }),
                e => Some(e),
            })
            .collect()
    }
    fn load_mission(&mut self, items: &[ItemWire]) -> Result<(), MissionRefusal> {
        let denied = |e: CommandError| MissionRefusal { code: result::DENIED, text: format!("mission refused: {}", e.reason) };
        if items.is_empty() {
            self.core.command(CoreCommand::ClearMission).map_err(denied)?;
            self.seq_map.clear();
            return Ok(());
        }
        let fly = if self.is_home_line(&items[0]) { &items[1..] } else { items };
        if fly.is_empty() {
            return Err(MissionRefusal { code: result::INVALID, text: "mission has only the home line".into() });
        }
        let mut traj_items = fly.iter().map(|i| self.to_traj_item(i)).collect::<Result<Vec<_>, _>>()?;
        let mut seq_map: Vec<Option<u16>> = fly.iter().map(|i| Some(i.seq)).collect();
        let st = self.core.status();
        let on_ground = st.landed == LandedState::OnGround;
        // A mission without a takeoff, uploaded on the ground (MAVSDK, QGC plans): climb
        // vertically to the first navigation item's altitude first.
        let first_nav = traj_items.iter().find(|t| t.command < 100 || t.command >= 31000);
        if on_ground && first_nav.is_some_and(|t| t.command != akro_traj::cmd::NAV_TAKEOFF) {
            let alt = first_nav.map(|t| -t.pos_ned_m[2]).filter(|a| a.is_finite() && *a > 1.0).unwrap_or(crate::autopilot::DEFAULT_TAKEOFF_ALT_M);
            let mut takeoff = MissionItem::new(0, akro_traj::cmd::NAV_TAKEOFF);
            takeoff.pos_ned_m = [f64::NAN, f64::NAN, -alt];
            traj_items.insert(0, takeoff);
            seq_map.insert(0, None);
        }
        for (i, t) in traj_items.iter_mut().enumerate() {
            t.seq = i as u16;
        }
        remap_jump_targets(&mut traj_items, &seq_map, fly[0].seq)?;
        let start = StartState { pos_ned_m: st.nav.pos_ned_m, yaw_rad: st.nav.euler_rad[2], on_ground };
        let traj = akro_traj::compile(&traj_items, &start, &self.params, &self.env).map_err(|e| {
            // Name the item with its MAVLink seq.
            let mut e = e;
            e.item = e.item.and_then(|i| seq_map.get(i as usize).copied().flatten());
            MissionRefusal { code: e.mav_mission_result(), text: e.to_string() }
        })?;
        self.core.command(CoreCommand::LoadMission(Box::new(traj))).map_err(denied)?;
        self.seq_map = seq_map;
        Ok(())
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
    fn set_sensor_noise(&mut self, noise: &sim_plant::sensors::SensorNoise) -> Result<(), String> {
        match &mut self.plant {
            Some(p) => p.set_sensor_noise(noise).map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
    fn set_tick_log(&mut self, all_ticks: bool) {
        self.tick_log_all = all_ticks;
    }
    fn take_tick_log(&mut self) -> Vec<TickSample> {
        self.tick_log.drain(..).collect()
    }
}
