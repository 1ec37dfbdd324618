//! `Sim`: one plant and one flight core in lockstep (the plant's sensor timestamp is the core's
//! clock, the core's servo command drives the plant over the next tick).

use crate::trace::{Sample, Trace};
use akro_core::{CommandError, ControllerSet, CoreCommand, CoreConfig, CoreError, CoreEvent, CoreStatus, FlightCore};
use akro_frames::{ActuatorCmd, SensorFrame, TruthState};
use akro_params::HeliParams;
use akro_frames::GeoHome;
use sim_plant::{Plant, PlantError, SimConfig, WindConfig};

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("plant: {0:?}")]
    Plant(PlantError),
    #[error("core: {0}")]
    Core(#[from] CoreError),
    #[error("controllers: {0}")]
    Controllers(String),
    #[error("command refused: {0}")]
    Command(#[from] CommandError),
    #[error("timeout after {0:.1} s: {1}")]
    Timeout(f64, String),
}

/// Everything a run can vary.
#[derive(Debug, Clone)]
pub struct SimOptions {
    pub seed: u64,
    /// Parameters of the simulated airframe (perturb these for robustness runs).
    pub plant_params: HeliParams,
    /// Parameters the flight core believes (the nominal airframe).
    pub core_params: HeliParams,
    pub wind: WindConfig,
    pub core: CoreConfig,
    /// Controller file (TOML text); default: the shipped 50 Hz set.
    pub controllers_toml: String,
    /// Record every n-th tick in the trace (1 = every tick, 0 = no trace).
    pub trace_every: usize,
    /// GPS receiver class of the plant from the start (SIM_GPS_TYPE).
    pub gps_type: akro_params::GpsType,
    /// Scheduled GPS dropouts and glitches of the plant's receiver (`SimConfig::gps_faults`).
    pub gps_faults: Vec<sim_plant::GpsFault>,
    /// Simulated time [s] at which the plant's engine fails (`SimConfig::engine_failure_at_s`).
    pub engine_failure_at_s: Option<f64>,
}

impl SimOptions {
    pub fn new(seed: u64) -> Self {
        let p = HeliParams::akroheli();
        Self {
            seed,
            plant_params: p.clone(),
            core_params: p,
            wind: WindConfig::default(),
            core: CoreConfig::default(),
            controllers_toml: ControllerSet::SHIPPED_50HZ.to_string(),
            trace_every: 1,
            gps_type: akro_params::GpsType::Sbas,
            gps_faults: Vec::new(),
            engine_failure_at_s: None,
        }
    }

    /// Fly at `rate_hz` (50, 100 or 200): the shipped controller file of that rate, the core's
    /// dt = 1/rate, the IMU at the same rate and the plant integrating an integer number of RK4
    /// steps per IMU sample (≥ 500 Hz). Other rates: an error naming the rates there are.
    pub fn set_control_rate(&mut self, rate_hz: u32) -> Result<(), String> {
        self.controllers_toml = match rate_hz {
            50 => ControllerSet::SHIPPED_50HZ,
            100 => ControllerSet::SHIPPED_100HZ,
            200 => ControllerSet::SHIPPED_200HZ,
            r => return Err(format!("control rate {r} Hz: the shipped controller files are for 50, 100 and 200 Hz")),
        }
        .to_string();
        self.core.dt_s = 1.0 / rate_hz as f64;
        for p in [&mut self.plant_params, &mut self.core_params] {
            p.sensors.imu_rate_hz = rate_hz as f64;
            p.sim.rate_hz = rate_hz as f64 * (500.0 / rate_hz as f64).ceil();
        }
        Ok(())
    }

    /// The geodetic home of the run (the core's home; the plant's NED origin), as the mission
    /// file parsers want it.
    pub fn geo_home(&self) -> akro_core::nav::geo::GeoHome {
        self.core.home
    }
}

pub struct Sim {
    plant: Plant,
    core: FlightCore,
    dt_s: f64,
    cmd: ActuatorCmd,
    frame: SensorFrame,
    ticks: u64,
    trace_every: usize,
    trace: Trace,
    events: Vec<(f64, CoreEvent)>,
    truth_nav: bool,
    gps_outage: bool,
    /// The first error the plant returned (a non-finite state, say): the run is then frozen.
    plant_fault: Option<(f64, PlantError)>,
}

impl Sim {
    /// Default run: nominal airframe, default sensor noise, no wind, on the ground at home.
    pub fn new(seed: u64) -> Result<Self, SimError> {
        Self::with(SimOptions::new(seed))
    }

    pub fn with(o: SimOptions) -> Result<Self, SimError> {
        let cfg = SimConfig {
            seed: o.seed,
            home: o.core.home,
            wind: o.wind.clone(),
            gps_faults: o.gps_faults.clone(),
            engine_failure_at_s: o.engine_failure_at_s,
            ..SimConfig::default()
        };
        let mut plant = Plant::new(&o.plant_params, cfg).map_err(SimError::Plant)?;
        plant.set_gps_type(o.gps_type);
        let controllers = ControllerSet::from_toml_str(&o.controllers_toml).map_err(|e| SimError::Controllers(e.to_string()))?;
        let core = FlightCore::new(o.core, &o.core_params, controllers)?;
        let dt_s = o.core.dt_s;
        // Before the core's first step the motor output is off (H_RSC_MODE 0 then sends none:
        // the plant's ideal governor turns the rotor from the next step).
        let cmd = ActuatorCmd::POWER_UP;
        let frame = plant.step(&cmd, dt_s).map_err(SimError::Plant)?;
        Ok(Self {
            plant,
            core,
            dt_s,
            cmd,
            frame,
            ticks: 0,
            trace_every: o.trace_every,
            trace: Trace::default(),
            events: Vec::new(),
            truth_nav: false,
            gps_outage: false,
            plant_fault: None,
        })
    }

    /// DEBUGGING AID: feed the core the true state instead of the EKF solution.
    #[doc(hidden)]
    pub fn debug_truth_nav(&mut self, on: bool) {
        self.truth_nav = on;
    }

    /// Withhold GPS fixes from the core (a GPS outage) while `on`.
    pub fn set_gps_outage(&mut self, on: bool) {
        self.gps_outage = on;
    }

    /// One control tick: core.step(latest frame) → servo command → plant over dt.
    pub fn tick(&mut self) {
        if self.gps_outage {
            self.frame.gps = None;
        }
        if self.truth_nav {
            let t = self.plant.truth();
            let mut n = akro_core::nav::NavSolution::default();
            n.time_us = t.time_us;
            n.pos_ned_m = t.pos_ned_m.into();
            n.vel_ned_m_s = t.vel_ned_m_s.into();
            n.q_eb = crate::trace::uq(t.q_eb);
            n.omega_b_rad_s = t.omega_b_rad_s.into();
            n.accel_b_m_s2 = t.accel_b_m_s2.into();
            n.valid = akro_core::nav::NavValid {
                attitude: true,
                heading: true,
                velocity: true,
                pos_horiz: true,
                pos_vert: true,
            };
            self.core.debug_override_nav(n);
        }
        self.cmd = self.core.step(&self.frame);
        for e in self.core.take_events() {
            self.events.push((self.time_s(), e));
        }
        if self.trace_every > 0 && self.ticks % self.trace_every as u64 == 0 {
            let st = self.core.status();
            self.trace.push(Sample::new(self.time_s(), self.plant.truth(), &st, self.cmd));
        }
        self.ticks += 1;
        // The core clips and sanitises its output; a plant error (a non-finite state) freezes the
        // plant, is recorded, and fails whatever the scenario waits for, instead of a panic.
        if self.plant_fault.is_some() {
            return;
        }
        match self.plant.step(&self.cmd, self.dt_s) {
            Ok(f) => self.frame = f,
            Err(e) => self.plant_fault = Some((self.time_s(), e)),
        }
    }

    /// The first plant error of this run, with its time [s].
    pub fn plant_fault(&self) -> Option<&(f64, PlantError)> {
        self.plant_fault.as_ref()
    }

    pub fn run_seconds(&mut self, t_s: f64) {
        let n = (t_s / self.dt_s).round() as u64;
        for _ in 0..n {
            self.tick();
        }
    }

    /// Run until `done` holds (checked every tick) or `max_s` elapses; true if it held.
    pub fn run_until(&mut self, max_s: f64, mut done: impl FnMut(&Sim) -> bool) -> bool {
        let n = (max_s / self.dt_s).round() as u64;
        for _ in 0..n {
            if done(self) {
                return true;
            }
            self.tick();
        }
        done(self)
    }

    pub fn command(&mut self, c: CoreCommand) -> Result<(), CommandError> {
        let r = self.core.command(c);
        for e in self.core.take_events() {
            self.events.push((self.time_s(), e));
        }
        r
    }

    /// Simulated time [s] (sensor clock).
    pub fn time_s(&self) -> f64 {
        self.frame.time_us as f64 * 1e-6
    }
    pub fn truth(&self) -> TruthState {
        self.plant.truth()
    }
    pub fn status(&self) -> CoreStatus {
        self.core.status()
    }
    pub fn last_cmd(&self) -> ActuatorCmd {
        self.cmd
    }
    pub fn core(&self) -> &FlightCore {
        &self.core
    }
    pub fn core_mut(&mut self) -> &mut FlightCore {
        &mut self.core
    }
    pub fn plant(&self) -> &Plant {
        &self.plant
    }
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }
    pub fn trace(&self) -> &Trace {
        &self.trace
    }
    /// All events so far with their times.
    pub fn events(&self) -> &[(f64, CoreEvent)] {
        &self.events
    }
    /// The sensor frame the core will see at the next tick (tests may corrupt it).
    pub fn next_frame_mut(&mut self) -> &mut SensorFrame {
        &mut self.frame
    }
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }
    pub fn home(&self) -> GeoHome {
        self.core.status().home
    }
}
