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
