//! The tokio shell: one task owns the vehicle (core + plant) and the services; link tasks exchange
//! frames with it over channels. The sim clock drives the core: `speedup` × wall time, or as fast
//! as possible (0).

use crate::autopilot::{Autopilot, Clock, Out};
use crate::cli::Options;
use crate::hil_log;
use crate::link::{self, Inbound, LinkHandle, LinkId};
use crate::persist::{write_atomic, write_atomic_private};
use crate::services::core_config;
use crate::services::param_table::ParamValues;
use crate::services::params::ParamStore;
use crate::signing::{self, Signing, Verdict};
use crate::sim::SimVehicle;
use crate::tlog::Tlog;
use crate::vehicle::Vehicle;
use crate::wire::Encoder;
use akro_core::{CoreCommand, CoreConfig};
use mavlink::dialects::common::MavSeverity;
use mavlink::Message;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};
use tokio::sync::mpsc;

pub const PARAMS_FILE: &str = "params.toml";
pub const MISSION_FILE: &str = "mission.waypoints";
/// The geofence and rally lists (QGC WPL like the mission, mission type implied by the file).
pub const FENCE_FILE: &str = "fence.waypoints";
pub const RALLY_FILE: &str = "rally.waypoints";

fn unix_us() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0)
}

/// Everything built before the loop starts; errors refuse the start (exit code 2).
pub struct Prepared {
    pub vehicle: SimVehicle,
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
fn build_vehicle(opts: &Options, v: &ParamValues) -> Result<SimVehicle, String> {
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
        Some(_) => SimVehicle::new_external(cfg, &params, controllers),
        None => SimVehicle::with_plant_airframe(cfg, &params, &plant_params, controllers, cli.seed),
    }
    .map_err(|e| e.to_string())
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
    let mut autopilot = Autopilot::new(cli.sysid, store, true);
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

fn v_rate_hz(v: &SimVehicle) -> f64 {
    (1.0 / v.dt_s() * 1e3).round() / 1e3
}

/// `--duration`: the sensor time [µs] to stop at.
fn stop_at_us(opts: &Options) -> Option<u64> {
    opts.cli.duration.map(|d| (d * 1e6).round() as u64)
}

struct Shell {
    links: Vec<LinkHandle>,
    /// (sysid, compid) → link it was last heard on.
    routes: HashMap<(u8, u8), LinkId>,
    enc: Encoder,
    /// Encoder of the tlog-only records (own sequence numbers: the GCS links see no gaps).
    tlog_enc: Encoder,
    tlog: Option<Tlog>,
    /// MAVLink 2 signing of the ground-station links (`signing.key` in the state directory).
    signing: Signing,
    state_dir: PathBuf,
    signing_saved_at: Instant,
}

impl Shell {
    /// The shell of the ground-station links; a key file that cannot be read refuses the start
    /// (running unsigned after a damaged key file would silently drop the protection).
    fn new(links: Vec<LinkHandle>, sysid: u8, tlog: Tlog, state_dir: &std::path::Path) -> Result<Self, RunError> {
        let kfile = state_dir.join(signing::KEY_FILE);
        let signing = match std::fs::read_to_string(&kfile) {
            Ok(text) => Signing::from_text(&text).map_err(|e| RunError::Refused(format!("{}: {e} (delete it to start without signing)", kfile.display())))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Signing::disabled(),
            Err(e) => return Err(RunError::Refused(format!("{}: {e}", kfile.display()))),
        };
        let mut sh = Shell {
            links,
            routes: HashMap::new(),
            enc: Encoder::new(sysid, 1),
            tlog_enc: Encoder::new(sysid, 1),
            tlog: Some(tlog),
            signing,
            state_dir: state_dir.to_path_buf(),
            signing_saved_at: Instant::now(),
        };
        // The timestamp advanced on start is saved at once (a second restart advances again).
        sh.signing_upkeep(true);
        Ok(sh)
    }

    /// After the ready line: whether signing is on.
    fn say_signing(&self) {
        if self.signing.enabled() {
            eprintln!("akrod: MAVLink 2 signing on ({}): unsigned frames other than RADIO_STATUS are dropped", self.state_dir.join(signing::KEY_FILE).display());
        }
    }

    /// Bytes to one link or all (signed per link when signing is on), and to the tlog (unsigned).
    fn deliver(&mut self, to: Option<LinkId>, bytes: Vec<u8>) {
        if let Some(t) = &mut self.tlog {
            let _ = t.write(unix_us(), &bytes);
        }
        let targets = match to {
            Some(l) => l.min(self.links.len())..(l + 1).min(self.links.len()),
            None => 0..self.links.len(),
        };
        if !self.signing.enabled() {
            let bytes = Arc::new(bytes);
            for l in &self.links[targets] {
                l.send(bytes.clone());
            }
            return;
        }
        for l in &self.links[targets] {
            l.send(Arc::new(self.signing.sign(l.id, &bytes, unix_us())));
        }
    }

    /// Telemetry for one link each (the per-link streams).
    fn send_links(&mut self, outs: Vec<(LinkId, mavlink::dialects::common::MavMessage)>) {
        for (l, msg) in outs {
            let bytes = self.enc.encode(&msg);
            self.deliver(Some(l), bytes);
        }
    }

    /// A received frame: signing (unsigned / badly signed / replayed frames are dropped when a
    /// key is set), SETUP_SIGNING (handled here: never logged, forwarded or given to the
    /// services, it carries the key), then routing. True: for the services.
    fn accept(&mut self, inb: &Inbound, our_sysid: u8) -> bool {
        let verdict = self.signing.check(inb.link, &inb.frame);
        if verdict != Verdict::Accept {
            let n = self.signing.rejected.total();
            if n.is_power_of_two() {
                tracing::warn!("signing: dropped a frame (msg {}, from {}/{}, link {}): {verdict:?}; {n} dropped so far", inb.frame.msgid, inb.frame.sysid, inb.frame.compid, inb.link);
            }
            return false;
        }
        if inb.frame.msgid == signing::ID_SETUP_SIGNING {
            self.setup_signing(&inb.frame, our_sysid);
            return false;
        }
        self.route(inb, our_sysid)
    }

    /// SETUP_SIGNING for us: the key (all zero: off) is saved first and used only once saved.
    /// "signing off" still goes out signed with the old key (the GCS that cleared it may still
    /// be checking signatures), "signing on" with the new one.
    fn setup_signing(&mut self, f: &crate::wire::RawFrame, our_sysid: u8) {
        let Some(mavlink::dialects::common::MavMessage::SETUP_SIGNING(s)) = f.decode() else { return };
        if s.target_system != our_sysid {
            return;
        }
        let mut next = self.signing.clone();
        next.advance(unix_us());
        next.setup(s.secret_key, s.initial_timestamp);
        let kfile = self.state_dir.join(signing::KEY_FILE);
        if let Err(e) = write_atomic_private(&kfile, next.to_text().as_bytes()) {
            self.send(texts(MavSeverity::MAV_SEVERITY_ERROR, &format!("SETUP_SIGNING: key not saved ({e}): signing unchanged")));
            return;
        }
        let t = if next.enabled() {
            format!("signing on: key from {}/{} saved; unsigned frames are now dropped", f.sysid, f.compid)
        } else {
            format!("signing off (all-zero key from {}/{})", f.sysid, f.compid)
        };
        eprintln!("akrod: {t}");
        if !next.enabled() {
            self.send(texts(MavSeverity::MAV_SEVERITY_NOTICE, &t));
        }
        self.signing.advance(unix_us());
        self.signing.setup(s.secret_key, s.initial_timestamp);
        self.signing_saved_at = Instant::now();
        if self.signing.enabled() {
            self.signing.saved_now();
            self.send(texts(MavSeverity::MAV_SEVERITY_NOTICE, &t));
        }
    }

    /// The signing timestamp follows the clock and is saved every 30 s (and when `force`d) while
    /// signing is on.
    fn signing_upkeep(&mut self, force: bool) {
        if !self.signing.enabled() {
            return;
        }
        self.signing.advance(unix_us());
        let due = force || self.signing_saved_at.elapsed() >= Duration::from_micros(signing::SAVE_PERIOD_US);
        if due && self.signing.needs_save() {
            self.signing_saved_at = Instant::now();
            match write_atomic_private(&self.state_dir.join(signing::KEY_FILE), self.signing.to_text().as_bytes()) {
                Ok(()) => self.signing.saved_now(),
                Err(e) => tracing::error!("saving the signing timestamp: {e}"),
            }
        }
    }

    /// What every ground-station link's parsers counted.
    fn gcs_comm(&self) -> link::CommCounts {
        self.links.iter().fold(link::CommCounts::default(), |a, l| a + l.counters.get())
    }

    fn send(&mut self, outs: Vec<Out>) {
        for o in outs {
            if let mavlink::dialects::common::MavMessage::STATUSTEXT(t) = &o.msg {
                tracing::info!(severity = t.severity as u8, "{}", crate::wire::from_char_array(&t.text));
            }
            let bytes = self.enc.encode(&o.msg);
            let to = o.to.and_then(|p| self.routes.get(&p)).copied();
            self.deliver(to, bytes);
        }
    }

    /// A plant-link frame for the tlog (LOG_HIL), as it went over the link.
    fn log_plant(&mut self, bytes: &[u8]) {
        if let Some(t) = &mut self.tlog {
            let _ = t.write(unix_us(), bytes);
        }
    }

    /// Messages for the tlog only (the identification log), never sent to a link.
    fn log_only(&mut self, msgs: Vec<mavlink::dialects::common::MavMessage>) {
        if let Some(t) = &mut self.tlog {
            for m in msgs {
                let _ = t.write(unix_us(), &self.tlog_enc.encode(&m));
            }
        }
    }

    fn send_raw(&mut self, raw: Vec<(Option<(u8, u8)>, u32, Vec<u8>)>) {
        for (to, id, payload) in raw {
            let bytes = self.enc.encode_raw(id, &payload);
            let to = to.and_then(|p| self.routes.get(&p)).copied();
            self.deliver(to, bytes);
        }
    }

    /// MAVLink routing: learn where systems are; forward what is not (only) for us.
    fn route(&mut self, inb: &Inbound, our_sysid: u8) -> bool {
        let f = &inb.frame;
        self.routes.insert((f.sysid, f.compid), inb.link);
        if let Some(t) = &mut self.tlog {
            let _ = t.write(unix_us(), &f.bytes);
        }
        let target = f.decode().and_then(|m| m.target_system_id()).unwrap_or(0);
        if target != our_sysid && self.links.len() > 1 {
            let bytes = Arc::new(f.bytes.clone());
            let dest = self.routes.iter().find(|(k, _)| k.0 == target && target != 0).map(|(_, &l)| l);
            for l in &self.links {
                if l.id != inb.link && dest.is_none_or(|d| d == l.id) {
                    l.send(bytes.clone());
                }
            }
        }
        target == our_sysid || target == 0
    }
}

/// Why the loop ended with an error.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RunError {
    /// The start was refused (a link cannot be bound/opened, no tlog): exit code 2.
    #[error("{0}")]
    Refused(String),
    /// A failure while running: exit code 1.
    #[error("{0}")]
    Failed(String),
}

impl From<String> for RunError {
    fn from(s: String) -> Self {
        RunError::Failed(s)
    }
}

impl From<&str> for RunError {
    fn from(s: &str) -> Self {
        RunError::Failed(s.to_string())
    }
}

pub async fn run(opts: Options, p: Prepared) -> Result<(), RunError> {
    match opts.board.clone() {
        Some(ep) => run_board(opts, p, ep).await,
        None => run_sim(opts, p).await,
    }
}

async fn run_sim(opts: Options, mut p: Prepared) -> Result<(), RunError> {
    let (in_tx, mut in_rx) = mpsc::channel::<Inbound>(8192);
    let mut links = Vec::new();
    for (i, ep) in opts.gcs.iter().enumerate() {
        links.push(link::spawn(i, ep.clone(), in_tx.clone()).await.map_err(|e| RunError::Refused(format!("--gcs {ep}: {e}")))?);
    }
    drop(in_tx);
    let tlog = Tlog::create(&p.state_dir, unix_us()).map_err(|e| RunError::Refused(format!("tlog in {}: {e}", p.state_dir.display())))?;
    let tlog_path = tlog.path.clone();
    let mut sh = Shell::new(links, opts.cli.sysid, tlog, &p.state_dir)?;
    eprintln!("akrod: sim ready (sysid {}, speedup {}, control {} Hz), tlog {}, links: {}", opts.cli.sysid, opts.cli.speedup, v_rate_hz(&p.vehicle), tlog_path.display(), opts.gcs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(" "));
    sh.say_signing();
    let mut notices = StartNotices::new(std::mem::take(&mut p.notices));
    notices.broadcast(&mut sh);
    let ap = &mut p.autopilot;
    let v = &mut p.vehicle;
    // Streams per link, at most at the control rate.
    for l in &sh.links {
        ap.add_link(l.id);
    }
    ap.set_max_stream_hz(v_rate_hz(v) as f32);
    let _ = v.command(CoreCommand::SetGcsLossAction(Autopilot::gcs_loss_action(&ap.params.values)));
    // What the start changed (--mission) is saved before anything is acknowledged.
    let outs = persist(ap, &p.state_dir);
    sh.send(outs);
    let speedup = opts.cli.speedup;
    let wall0 = Instant::now();
    let sim0 = v.time_us();
    let dt_us = (v.dt_s() * 1e6).round() as u64;
    let clock = |v: &SimVehicle| Clock { boot_us: v.time_us(), wall_us: wall0.elapsed().as_micros() as u64, unix_us: unix_us() };
    let mut flush_at = Instant::now();
    let mut ctrl_c = Box::pin(tokio::signal::ctrl_c());
    let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).map_err(|e| e.to_string())?;
    let stop_at = stop_at_us(&opts);
    let mut truth_csv = match &opts.cli.truth_csv {
        Some(path) => Some(TruthCsv::create(path).map_err(RunError::Refused)?),
        None => None,
    };
    'run: loop {
        // 1. Everything that arrived.
        while let Ok(inb) = in_rx.try_recv() {
            let now = clock(v);
            handle_frame(&mut sh, ap, v, now, &inb, &p.state_dir, &mut notices);
        }
        // 2. Advance the simulation to where the wall clock says it should be.
        let steps = if speedup == 0.0 {
            10
        } else {
            let target = sim0 + (wall0.elapsed().as_secs_f64() * speedup * 1e6) as u64;
            (target.saturating_sub(v.time_us()) / dt_us).min(200)
        };
        for _ in 0..steps {
            if let Err(e) = v.step() {
                return Err(RunError::Failed(e.to_string()));
            }
            if let (Some(w), Some(t)) = (&mut truth_csv, v.truth()) {
                w.write(&t)?;
            }
            if let Some(e) = v.take_auto_start_error() {
                sh.send(texts(MavSeverity::MAV_SEVERITY_CRITICAL, &e));
                return Err(RunError::Failed(e));
            }
            (ap.link_drop_rate, ap.link_errors) = link::sys_status_comm(sh.gcs_comm());
            let outs = ap.tick(clock(v), v);
            sh.send(outs);
            sh.send_links(ap.take_link_out());
            sh.log_only(ap.take_tlog_only());
            if stop_at.is_some_and(|t| v.time_us() >= t) {
                break 'run;
            }
        }
        if flush_at.elapsed() > Duration::from_millis(500) {
            if let Some(t) = &mut sh.tlog {
                let _ = t.flush();
            }
            sh.signing_upkeep(false);
            flush_at = Instant::now();
        }
        // 3. Wait for input or the next step.
        let wait = if speedup == 0.0 {
            Duration::ZERO
        } else {
            let next_sim = v.time_us() + dt_us - sim0;
            let next_wall = Duration::from_secs_f64(next_sim as f64 / 1e6 / speedup);
            next_wall.saturating_sub(wall0.elapsed()).max(Duration::from_micros(200))
        };
        tokio::select! {
            r = in_rx.recv() => {
                let Some(inb) = r else { return Err("all links closed".into()) };
                let now = clock(v);
                handle_frame(&mut sh, ap, v, now, &inb, &p.state_dir, &mut notices);
            }
            _ = tokio::time::sleep(wait) => {}
            _ = &mut ctrl_c => break,
            _ = sigterm.recv() => break,
        }
    }
    let outs = persist(ap, &p.state_dir);
    sh.send(outs);
    sh.signing_upkeep(true);
    if sh.signing.rejected.total() > 0 {
        eprintln!("akrod: signing dropped {:?}", sh.signing.rejected);
    }
    if let Some(t) = &mut sh.tlog {
        let _ = t.flush();
    }
    if let Some(w) = &mut truth_csv {
        w.flush()?;
    }
    Ok(())
}

/// `--truth-csv` (akro_hil::truth_csv lines).
struct TruthCsv {
    path: PathBuf,
    w: std::io::BufWriter<std::fs::File>,
}

impl TruthCsv {
    fn create(path: &std::path::Path) -> Result<Self, String> {
        use std::io::Write;
        let f = std::fs::File::create(path).map_err(|e| format!("--truth-csv {}: {e}", path.display()))?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", akro_hil::truth_csv::HEADER).map_err(|e| format!("--truth-csv {}: {e}", path.display()))?;
        Ok(Self { path: path.to_path_buf(), w })
    }
    fn write(&mut self, t: &akro_frames::TruthState) -> Result<(), RunError> {
        use std::io::Write;
        writeln!(self.w, "{}", akro_hil::truth_csv::row(t)).map_err(|e| RunError::Failed(format!("--truth-csv {}: {e}", self.path.display())))
    }
    fn flush(&mut self) -> Result<(), RunError> {
        use std::io::Write;
        self.w.flush().map_err(|e| RunError::Failed(format!("--truth-csv {}: {e}", self.path.display())))
    }
}

fn texts(sev: MavSeverity, t: &str) -> Vec<Out> {
    crate::services::status_texts(sev, t).into_iter().map(|msg| Out { to: None, msg }).collect()
}

/// Link id of the plant link (not a ground-station link: never routed to).
const PLANT_LINK: LinkId = usize::MAX;

/// `--board`: the plant's frames drive the core (lockstep; the HIL_SENSOR time is the clock);
/// the services tick after each batch of frames, and on wall time while the plant is silent.
async fn run_board(opts: Options, mut p: Prepared, ep: crate::endpoint::Endpoint) -> Result<(), RunError> {
    use crate::board::BoardDriver;
    let (in_tx, mut in_rx) = mpsc::channel::<Inbound>(8192);
    let mut links = Vec::new();
    for (i, ep) in opts.gcs.iter().enumerate() {
        links.push(link::spawn(i, ep.clone(), in_tx.clone()).await.map_err(|e| RunError::Refused(format!("--gcs {ep}: {e}")))?);
    }
    drop(in_tx);
    let (plant_tx, mut plant_rx) = mpsc::channel::<Inbound>(8192);
    let plant = link::spawn(PLANT_LINK, ep.clone(), plant_tx).await.map_err(|e| RunError::Refused(format!("--board {ep}: {e}")))?;
    let tlog = Tlog::create(&p.state_dir, unix_us()).map_err(|e| RunError::Refused(format!("tlog in {}: {e}", p.state_dir.display())))?;
    let tlog_path = tlog.path.clone();
    let mut sh = Shell::new(links, opts.cli.sysid, tlog, &p.state_dir)?;
    eprintln!("akrod: board ready (sysid {}, plant {ep}, control {} Hz), tlog {}, links: {}", opts.cli.sysid, v_rate_hz(&p.vehicle), tlog_path.display(), opts.gcs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join(" "));
    sh.say_signing();
    let mut notices = StartNotices::new(std::mem::take(&mut p.notices));
    notices.broadcast(&mut sh);
    let ap = &mut p.autopilot;
    let v = &mut p.vehicle;
    // Streams per link, at most at the control rate.
    for l in &sh.links {
        ap.add_link(l.id);
    }
    ap.set_max_stream_hz(v_rate_hz(v) as f32);
    let _ = v.command(CoreCommand::SetGcsLossAction(Autopilot::gcs_loss_action(&ap.params.values)));
    // What the start changed (--mission) is saved before anything is acknowledged.
    let outs = persist(ap, &p.state_dir);
    sh.send(outs);
    let hil_cfg = akro_hil::BoardLinkConfig {
        own_sysid: opts.cli.sysid,
        origin: opts.home,
        ..Default::default()
    };
    let mut board = BoardDriver::new(hil_cfg).expect_period_us((v.dt_s() * 1e6).round() as u64);
    let wall0 = Instant::now();
    let wall_us = move || wall0.elapsed().as_micros() as u64;
    let mut flush_at = Instant::now();
    let mut idle_tick_at = Instant::now();
    let mut ctrl_c = Box::pin(tokio::signal::ctrl_c());
    let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).map_err(|e| e.to_string())?;
    // Poll period of the link supervision (silence 100 ms, reply 50 ms).
    let poll = Duration::from_millis(5);
    let mut woke_by: Option<Inbound> = None;
    let stop_at = stop_at_us(&opts);
    loop {
        // Ground stations.
        while let Ok(inb) = in_rx.try_recv() {
            let clock = Clock { boot_us: board.boot_us(v, wall_us()), wall_us: wall_us(), unix_us: unix_us() };
            handle_frame(&mut sh, ap, v, clock, &inb, &p.state_dir, &mut notices);
        }
        // The plant: every frame that arrived (each steps the core once and is answered).
        let log_hil = ap.params.values.log_hil != 0.0;
        let mut outs = Vec::new();
        for inb in woke_by.take().into_iter().chain(std::iter::from_fn(|| plant_rx.try_recv().ok())) {
            if log_hil && hil_log::logged_from_plant(inb.frame.msgid) {
                sh.log_plant(&inb.frame.bytes);
            }
            outs.push(board.on_bytes(wall_us(), &inb.frame.bytes, v));
        }
        outs.push(board.poll(wall_us(), v));
        if let Some(e) = v.take_auto_start_error() {
            sh.send(texts(MavSeverity::MAV_SEVERITY_CRITICAL, &e));
            return Err(RunError::Failed(e));
        }
        let done = stop_at.is_some_and(|t| v.time_us() >= t);
        for o in outs {
            for b in o.to_plant {
                if log_hil && hil_log::logged_to_plant(&b) {
                    sh.log_plant(&b);
                }
                plant.send(Arc::new(b));
            }
            if o.core_restarted {
                ap.resync_core();
            }
            if o.core_restarted && !ap.mission.items().is_empty() {
                if let Err(r) = v.load_mission(ap.mission.items()) {
                    sh.send(texts(MavSeverity::MAV_SEVERITY_WARNING, &format!("stored mission not reloaded: {}", r.text)));
                }
            }
            for (sev, t) in o.texts {
                sh.send(texts(sev, &t));
            }
            (ap.link_drop_rate, ap.link_errors) = link::sys_status_comm(sh.gcs_comm() + board.comm_counts());
            // Services after each step (telemetry runs on the sensor clock), or at 50 Hz of
            // wall time while no frames come (heartbeat, protocol timeouts).
            let idle = !board.connected() && idle_tick_at.elapsed() >= Duration::from_millis(20);
            if o.steps > 0 || idle {
                idle_tick_at = Instant::now();
                let clock = Clock { boot_us: board.boot_us(v, wall_us()), wall_us: wall_us(), unix_us: unix_us() };
                let outs = ap.tick(clock, v);
                sh.send(outs);
                sh.send_links(ap.take_link_out());
                sh.log_only(ap.take_tlog_only());
            }
        }
        if done {
            break;
        }
        if flush_at.elapsed() > Duration::from_millis(500) {
            if let Some(t) = &mut sh.tlog {
                let _ = t.flush();
            }
            sh.signing_upkeep(false);
            flush_at = Instant::now();
        }
        tokio::select! {
            r = in_rx.recv() => {
                let Some(inb) = r else { return Err("all links closed".into()) };
                let clock = Clock { boot_us: board.boot_us(v, wall_us()), wall_us: wall_us(), unix_us: unix_us() };
                handle_frame(&mut sh, ap, v, clock, &inb, &p.state_dir, &mut notices);
            }
            r = plant_rx.recv() => {
                let Some(inb) = r else { return Err("plant link closed".into()) };
                woke_by = Some(inb);
            }
            _ = tokio::time::sleep(poll) => {}
            _ = &mut ctrl_c => break,
            _ = sigterm.recv() => break,
        }
    }
    let outs = persist(ap, &p.state_dir);
    sh.send(outs);
    sh.signing_upkeep(true);
    if sh.signing.rejected.total() > 0 {
        eprintln!("akrod: signing dropped {:?}", sh.signing.rejected);
    }
    if let Some(t) = &mut sh.tlog {
        let _ = t.flush();
    }
    eprintln!("akrod: {}", board.summary());
    Ok(())
}

/// A frame from a ground-station link: routed, handled if it is for us, and — before any answer
/// leaves — whatever it changed made durable (`persist`): a PARAM_VALUE or MISSION_ACK then
/// acknowledges a change that survives kill -9 or a power cut. Both run loops use this.
#[allow(clippy::too_many_arguments)]
fn handle_frame(sh: &mut Shell, ap: &mut Autopilot, v: &mut SimVehicle, clock: Clock, inb: &Inbound, dir: &std::path::Path, notices: &mut StartNotices) {
    if sh.accept(inb, ap.sysid) {
        notices.tell(sh, inb);
        let mut outs = ap.handle_on(inb.link, clock, &inb.frame, v);
        outs.extend(persist(ap, dir));
        sh.send(outs);
        sh.send_raw(ap.take_raw());
    }
}

/// The start's notices (`Prepared::notices`) as STATUSTEXT: broadcast once the links are up,
/// then once more to each ground station the first time it is heard (one connecting later, e.g.
/// to a `udpin` link that had no peer yet, sees them too).
struct StartNotices {
    msgs: Vec<mavlink::dialects::common::MavMessage>,
    told: std::collections::HashSet<(u8, u8)>,
}

impl StartNotices {
    fn new(notices: Vec<(MavSeverity, String)>) -> Self {
        let msgs = notices.iter().flat_map(|(sev, t)| crate::services::status_texts(*sev, t)).collect();
        Self { msgs, told: Default::default() }
    }

    fn broadcast(&self, sh: &mut Shell) {
        sh.send(self.msgs.iter().map(|msg| Out { to: None, msg: msg.clone() }).collect());
    }

    fn tell(&mut self, sh: &mut Shell, inb: &Inbound) {
        let peer = (inb.frame.sysid, inb.frame.compid);
        if !self.msgs.is_empty() && self.told.insert(peer) {
            sh.send(self.msgs.iter().map(|msg| Out { to: Some(peer), msg: msg.clone() }).collect());
        }
    }
}

/// Write what changed (parameters, mission, fence/rally) durably (`write_atomic`: fsync of the
/// file and of the directory), with the integrity line. A failed write is reported (stderr and
/// the returned STATUSTEXT) and retried at the next change.
fn persist(ap: &mut Autopilot, dir: &std::path::Path) -> Vec<Out> {
    let mut out = Vec::new();
    let mut save = |name: &str, body: String| {
        if let Err(e) = write_atomic(&dir.join(name), crate::persist::seal(&body).as_bytes()) {
            tracing::error!("saving {name}: {e}");
            out.extend(texts(MavSeverity::MAV_SEVERITY_CRITICAL, &format!("{name} NOT saved: {e}")));
        }
    };
    if ap.params_dirty {
        ap.params_dirty = false;
        save(PARAMS_FILE, ap.params.to_toml());
    }
    if ap.mission_dirty {
        ap.mission_dirty = false;
        save(MISSION_FILE, crate::mission_file::to_wpl(ap.mission.items()));
    }
    if ap.plans_dirty {
        ap.plans_dirty = false;
        for (name, items) in [(FENCE_FILE, ap.mission.fence()), (RALLY_FILE, ap.mission.rally())] {
            save(name, crate::mission_file::to_wpl(items));
        }
    }
    out
}
