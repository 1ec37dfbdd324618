//! Simulation configuration (what is not an airframe parameter) and the plant's error type.

use crate::wind::WindConfig;
use akro_frames::GeoHome;

/// Checks that the home (the origin of the NED frame, on flat ground: NED z = 0 is the ground
/// at `home.alt_msl_m`) is finite and inside the plant's envelope: |lat| <= 89 deg, altitude
/// -500..9000 m MSL (the ISA air and the fixed magnetic field are for such places).
pub fn validate_home(home: &GeoHome) -> Result<(), PlantError> {
    let ok = home.check().is_ok() && home.lat_deg.abs() <= 89.0 && (-500.0..=9000.0).contains(&home.alt_msl_m);
    if ok {
        Ok(())
    } else {
        Err(PlantError::BadConfig(format!("home {home:?} is not a finite position with |lat| <= 89 deg")))
    }
}

/// Test and analysis switches of the physical model. Everything on by default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelSwitches {
    /// Main rotor thrust and flapping moments (off: the rotor produces no force, no moment).
    pub rotor: bool,
    /// Fuselage drag.
    pub drag: bool,
    /// Ground contact at NED z = 0.
    pub ground: bool,
    /// Gyroscopic coupling terms (Iyy−Izz)/Ixx·q·r … of eqs. 4.81/4.85/4.89.
    pub gyroscopic: bool,
}

impl Default for ModelSwitches {
    fn default() -> Self {
        Self { rotor: true, drag: true, ground: true, gyroscopic: true }
    }
}

/// Everything about a simulation run that is not an airframe parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Seed of every random process (sensor noise, GPS steps, turbulence).
    pub seed: u64,
    /// Home (akro_frames::geo: the conversion of truth and GPS fixes to geodetic).
    pub home: GeoHome,
    pub wind: WindConfig,
    /// Integration rate [Hz]; `None` takes `params.sim.rate_hz`. Must be an integer multiple of
    /// the IMU rate.
    pub rate_hz: Option<f64>,
    /// GPS fix rate [Hz]; `None` takes `params.sensors.gps_rate_hz`.
    pub gps_rate_hz: Option<f64>,
    pub switches: ModelSwitches,
    /// Scheduled GPS faults (dropouts, position glitches) in simulated time; empty by default.
    pub gps_faults: Vec<GpsFault>,
    /// Simulated time [s] at which the engine fails (no torque from then on); `None`: never.
    pub engine_failure_at_s: Option<f64>,
}

/// A GPS fault over `[start_s, start_s + duration_s)` of simulated time (the plant's clock).
/// Not in the thesis: verification campaigns (`akro-verify --gps-glitch-rate`) place them at
/// random times to see whether a mission survives the receiver losing or corrupting its solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFault {
    pub start_s: f64,
    pub duration_s: f64,
    pub kind: GpsFaultKind,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GpsFaultKind {
    /// No fix is delivered while the fault lasts (the receiver lost its solution); the receiver's
    /// random streams go on as without the fault, so the fixes after it are the unfaulted run's.
    Dropout,
    /// Every fix computed while the fault lasts is offset by this horizontal error (north, east)
    /// [m] (a multipath jump or a wrong solution the receiver still reports as a 3D fix).
    Glitch { offset_ne_m: [f64; 2] },
}

impl GpsFault {
    /// Start ≥ 0 and duration ≥ 0, finite, a glitch offset finite and below 10 km.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.start_s.is_finite() && self.start_s >= 0.0 && self.duration_s.is_finite() && self.duration_s >= 0.0) {
            return Err(format!("GPS fault at {} s for {} s: start and duration must be finite and >= 0", self.start_s, self.duration_s));
        }
        if let GpsFaultKind::Glitch { offset_ne_m } = self.kind {
            if !offset_ne_m.iter().all(|v| v.is_finite() && v.abs() < 10_000.0) {
                return Err(format!("GPS glitch offset {offset_ne_m:?} m must be finite and below 10 km"));
            }
        }
        Ok(())
    }

    /// Whether the fault is in force at `time_us`.
    pub fn active_at(&self, time_us: u64) -> bool {
        let t = time_us as f64 * 1e-6;
        t >= self.start_s && t < self.start_s + self.duration_s
    }
}

impl Default for SimConfig {
    /// Seed 1, the contract's home, no wind, rates from the parameters, full model.
    fn default() -> Self {
        Self {
            seed: 1,
            home: GeoHome::DEFAULT,
            wind: WindConfig::default(),
            rate_hz: None,
            gps_rate_hz: None,
            switches: ModelSwitches::default(),
            gps_faults: Vec::new(),
            engine_failure_at_s: None,
        }
    }
}

/// Why the plant refused a request. The plant state is never modified when an error is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error("actuator command is not finite: {0:?}")]
    BadActuator([f32; 4]),
    #[error("step of {dt_s} s is not a positive integer multiple of the integration step {h_s} s")]
    BadStep { dt_s: f64, h_s: f64 },
    #[error("bad simulation configuration: {0}")]
    BadConfig(String),
    #[error("bad initial state: {0}")]
    BadState(String),
    #[error("integration became non-finite at t = {time_us} us; the last finite state is kept")]
    NonFinite { time_us: u64 },
    #[error("no trim for the requested state: {0}")]
    Trim(#[from] crate::trim::TrimError),
}
