//! What the core's integration tests share: the flight core at the default home, closed around the
//! simulated plant at the same home (no wind, seed 1), with the shipped 50 Hz controllers.

use akro_core::{ControllerSet, CoreConfig, FlightCore};
use akro_params::HeliParams;
use sim_plant::{Plant, SimConfig};

/// Control period of the shipped 50 Hz controllers [s].
pub const DT_S: f64 = 0.02;

pub fn core_and_plant() -> (FlightCore, Plant) {
    let p = HeliParams::akroheli();
    let controllers = ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap();
    let cfg = CoreConfig::default();
    let sim = SimConfig {
        home: cfg.home,
        ..SimConfig::default()
    };
    (FlightCore::new(cfg, &p, controllers).unwrap(), Plant::new(&p, sim).unwrap())
}
