//! Before the loop: the state directory read (parameters, mission, fence, rally; damaged files
//! named and kept aside), the vehicle built from the parameters and the options. Errors refuse the
//! start (exit code 2).

use super::unix_us;
use crate::autopilot::Autopilot;
use crate::cli::Options;
use crate::services::core_config;
use crate::services::param_table::ParamValues;
use crate::services::params::ParamStore;
use crate::sim::Helicopter;
use crate::vehicle::Vehicle;
use akro_core::CoreConfig;
use mavlink::dialects::common::MavSeverity;
use std::path::PathBuf;

pub const PARAMS_FILE: &str = "params.toml";
pub const MISSION_FILE: &str = "mission.waypoints";
/// The geofence and rally lists (QGC WPL like the mission, mission type implied by the file).
pub const FENCE_FILE: &str = "fence.waypoints";
pub const RALLY_FILE: &str = "rally.waypoints";

/// Everything built before the loop starts; errors refuse the start (exit code 2).
pub struct Prepared {
    pub vehicle: Helicopter,
    pub autopilot: Autopilot,
    pub state_dir: PathBuf,
    /// What the start found wrong in the state dir (damaged files, refused values): already on
    /// stderr, sent as STATUSTEXT once the links are up.
    pub notices: Vec<(MavSeverity, String)>,
}

/// Problems of the state dir found by `prepare`: each said on stderr at once (at the default
/// log level), kept for the STATUSTEXT.
#[derive(Default)]
struct Notices(Vec<(MavSeverity, String)>);

impl Notices {
    fn say(&mut self, sev: MavSeverity, text: String) {
        match sev {
            MavSeverity::MAV_SEVERITY_WARNING => tracing::warn!("{text}"),
            _ => tracing::error!("{text}"),
        }
        self.0.push((sev, text));
    }

    /// A damaged state file: named with the reason, moved aside, the start goes on without it.
    fn damaged(&mut self, path: &std::path::Path, why: &str, without: &str) {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("state file");
        let aside = match crate::persist::keep_aside(path, unix_us() / 1_000_000) {
            Ok(to) => format!("kept as {}", to.file_name().and_then(|n| n.to_str()).unwrap_or("?")),
            Err(e) => format!("could not be moved aside: {e}"),
        };
        self.say(MavSeverity::MAV_SEVERITY_ERROR, format!("{name} damaged: {why}; {aside}; starting with {without}"));
    }

    /// Read one of the daemon's state files: its verified body, or None (missing, or damaged:
    /// then named and moved aside). An unchecked file (no integrity line) is taken with a warning.
    fn read(&mut self, path: &std::path::Path, without: &str) -> Option<String> {
        match crate::persist::read_state(path) {
            Ok(None) => None,
            Ok(Some((body, integrity))) => {
                if integrity == crate::persist::Integrity::Unchecked {
                    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("state file");
                    self.say(MavSeverity::MAV_SEVERITY_WARNING, format!("{name}: no integrity line (hand-written or older akrod): loaded unchecked"));
                }
                Some(body)
            }
            Err(why) => {
                self.damaged(path, &why, without);
                None
            }
        }
    }
}

/// The vehicle (core + plant) the parameter values `v` describe, with the options' controllers,
/// home and plant airframe.
fn build_vehicle(opts: &Options, v: &ParamValues) -> Result<Helicopter, String> {
    let cli = &opts.cli;
    // Controllers: the shipped file of CTL_RATE_HZ or --controllers (named file, key and reason
    // on error); the file's rate is the core's step and the embedded plant's IMU rate.
    let rate_hz = v.ctl_rate_hz as u32;
    let (cname, ctext) = match &cli.controllers {
        Some(p) => (p.display().to_string(), std::fs::read_to_string(p).map_err(|e| format!("--controllers {}: {e}", p.display()))?),
        None => {
            let text = match rate_hz {
                100 => akro_core::ControllerSet::SHIPPED_100HZ,
                200 => akro_core::ControllerSet::SHIPPED_200HZ,
                // (the parameter table allows only 50, 100, 200)
                _ => akro_core::ControllerSet::SHIPPED_50HZ,
            };
            (format!("params/controllers_{rate_hz}hz.toml (embedded)"), text.to_string())
        }
    };
    let controllers = akro_core::ControllerSet::from_toml_str(&ctext).map_err(|e| format!("controller file {cname}: {e}"))?;
    if cli.controllers.is_some() && controllers.rate_hz != rate_hz as f64 {
        tracing::warn!("--controllers {cname} is designed for {} Hz: that rate is used, not CTL_RATE_HZ {rate_hz}", controllers.rate_hz);
    }
    let mut params = akro_params::HeliParams::akroheli();
    // The SIM_* parameters at start set the simulated sensor noise (of the core's EKF tuning and
    // of the plant, whichever airframe it flies; a PARAM_SET later changes only the plant's), and
    // the control rate sets the plant's IMU rate. The EKF assumes at least its noise floors
    // (`EkfConfig::MIN_*`): a SIM_* level of 0 is a perfect simulated sensor.
    // The decimal the parameter was set to, not the f32's binary neighbour: SIM_GPS_NOISE 0.8
    // is the 0.8 of akroheli.toml, so the embedded plant draws the same noise as `sim-plant`.
    let sim_plant = |params: &mut akro_params::HeliParams| {
        params.sensors.imu_rate_hz = controllers.rate_hz;
        // The plant integrates a whole number of RK4 steps per IMU sample, at 500 Hz or more.
        params.sim.rate_hz = controllers.rate_hz * (params.sim.rate_hz / controllers.rate_hz).ceil();
        let n = crate::services::sim_noise::noise(v);
        params.sensors.gps_h_noise_m = n.gps_h_noise_m;
        params.sensors.gps_h_bias_m = n.gps_h_bias_m;
        params.sensors.gyro_noise_rad_s = n.gyro_noise_rad_s;
        params.sensors.accel_noise_m_s2 = n.accel_noise_m_s2;
        params.sensors.baro_noise_m = n.baro_noise_m;
    };
    sim_plant(&mut params);
    let mut cfg = CoreConfig::default();
    cfg.dt_s = 1.0 / controllers.rate_hz;
    cfg.home = opts.home;
    cfg.failsafe = core_config::failsafe(v);
    cfg.limits = core_config::limits(v);
    cfg.rsc = core_config::rsc(v);
    cfg.autorotation = core_config::autorotation(v);
    // --plant-airframe: the embedded plant flies that airframe (with the SIM_* sensor noise),
    // the core keeps the nominal one.
    let plant_params = match &cli.plant_airframe {
        Some(path) => {
            let mut p = akro_params::HeliParams::from_file(path).map_err(|e| format!("--plant-airframe {e}"))?;
            sim_plant(&mut p);
            p
        }
        None => params.clone(),
    };
    match &opts.board {
        Some(_) => Helicopter::new_external(cfg, &params, controllers).map_err(|e| e.to_string()),
        None => {
            let mut h = Helicopter::with_plant_airframe(cfg, &params, &plant_params, controllers, cli.seed).map_err(|e| e.to_string())?;
            if v.sim_engine_fail != 0.0 {
                // A stored SIM_ENGINE_FAIL 1: the engine is failed from the start.
                crate::vehicle::Vehicle::set_sim_noise(&mut h, v)?;
            }
            Ok(h)
        }
    }
}

pub fn prepare(opts: &Options) -> Result<Prepared, String> {
    let cli = &opts.cli;
    let state_dir = cli.state_dir.clone();
    std::fs::create_dir_all(&state_dir).map_err(|e| format!("--state-dir {}: {e}", state_dir.display()))?;
    let mut notices = Notices::default();
    // Parameters: defaults, then the persisted changes. A damaged file is moved aside (defaults);
    // a value the table or the core refuses falls back to its default: never a refused start.
    let mut store = ParamStore::new();
    let pfile = state_dir.join(PARAMS_FILE);
    if let Some(text) = notices.read(&pfile, "default parameters") {
        match store.load_toml_keys(PARAMS_FILE, &text) {
            Ok(bad) => {
                for e in bad {
                    notices.say(MavSeverity::MAV_SEVERITY_CRITICAL, format!("{e}: default used"));
                }
            }
            Err(e) => notices.damaged(&pfile, &e.to_string(), "default parameters"),
        }
    }
    let (values, refused) = core_config::start_values(&store.values);
    for r in refused {
        notices.say(MavSeverity::MAV_SEVERITY_CRITICAL, r);
    }
    store.values = values;
    let mut vehicle = match build_vehicle(opts, &store.values) {
        Ok(v) => v,
        // Last resort (values each accepted, refused together): all defaults, if they build.
        Err(e) if store.values != ParamValues::default() => {
            let v = build_vehicle(opts, &ParamValues::default())?;
            notices.say(MavSeverity::MAV_SEVERITY_CRITICAL, format!("{PARAMS_FILE}: the stored parameters are refused ({e}): all defaults used"));
            store.values = ParamValues::default();
            v
        }
        Err(e) => return Err(e),
    };
    let mut autopilot = Autopilot::new(cli.sysid, store);
    // The persisted mission: damaged → named, moved aside, no mission; refused now (e.g.
    // compiled against a changed envelope) → named, not loaded.
    let mfile = state_dir.join(MISSION_FILE);
    if let Some(text) = notices.read(&mfile, "no mission") {
        match crate::mission_file::from_wpl(&text) {
            Ok(items) => match vehicle.load_mission(&items) {
                Ok(()) => autopilot.mission.set_items(items),
                Err(r) => notices.say(MavSeverity::MAV_SEVERITY_ERROR, format!("{MISSION_FILE}: stored mission not loaded: {}", r.text)),
            },
            Err(e) => notices.damaged(&mfile, &e, "no mission"),
        }
    }
    // The persisted fence and rally points, like the mission.
    for (name, mt, without) in [(FENCE_FILE, crate::decode::MISSION_TYPE_FENCE, "no fence"), (RALLY_FILE, crate::decode::MISSION_TYPE_RALLY, "no rally points")] {
        let f = state_dir.join(name);
        if let Some(text) = notices.read(&f, without) {
            match crate::mission_file::from_wpl(&text) {
                // The daemon saves only lists it accepted: a refused one is damaged too.
                Ok(items) => {
                    if let Err(r) = autopilot.mission.set_plan(mt, items) {
                        notices.damaged(&f, &format!("refused: {}", r.text), without);
                    }
                }
                Err(e) => notices.damaged(&f, &e, without),
            }
        }
    }
    // --mission: like an upload (compiled now, stored, persisted); a refusal refuses the start.
    if let Some(path) = &cli.mission {
        let text = std::fs::read_to_string(path).map_err(|e| format!("--mission {}: {e}", path.display()))?;
        let items = crate::mission_file::from_wpl(&text).map_err(|e| format!("--mission {}: {e}", path.display()))?;
        vehicle.load_mission(&items).map_err(|r| format!("--mission {}: refused: {}", path.display(), r.text))?;
        autopilot.mission.set_items(items);
        autopilot.mission_dirty = true;
    }
    if let Some(t) = cli.arm_at {
        if autopilot.mission.items().is_empty() {
            return Err("--arm-at: no mission to start (give --mission FILE or upload one first)".into());
        }
        vehicle.set_auto_start(t);
    }
    Ok(Prepared { vehicle, autopilot, state_dir, notices: notices.0 })
}
