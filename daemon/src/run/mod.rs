//! The tokio shell: one loop owns the vehicle (core + plant) and the services; link tasks
//! exchange frames with it over channels. The plant is embedded (stepped at `speedup` × wall
//! time, or as fast as possible) or a board over the HIL link (`plant.rs`); the loop is the same.
//! Links and shutdown are injected (`serve`), so that a test drives the whole shell on tokio's
//! paused clock.
//!
//! - `prepare.rs`: the state directory and the vehicle, before the loop.
//! - `shell.rs`: links, routing, signing, tlog.
//! - `plant.rs`: embedded plant or board.
//! - here: the loop, and what every received frame goes through.

mod plant;
mod prepare;
mod shell;

pub use plant::PlantSource;
pub use prepare::{prepare, Prepared, FENCE_FILE, MISSION_FILE, PARAMS_FILE, RALLY_FILE};

use crate::autopilot::{Autopilot, Clock, Out};
use crate::cli::Options;
use crate::link::{self, Inbound, LinkHandle};
use crate::persist::write_atomic;
use crate::sim::Helicopter;
use crate::tlog::Tlog;
use crate::vehicle::Vehicle;
use akro_core::CoreCommand;
use mavlink::dialects::common::MavSeverity;
use plant::Advanced;
use shell::{texts, Shell};
use std::future::Future;
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use tokio::sync::mpsc;
use tokio::time::Instant;

fn unix_us() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_micros() as u64).unwrap_or(0)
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

/// The ground-station links of a run and the channel their frames arrive on.
pub struct Links {
    pub handles: Vec<LinkHandle>,
    pub inbound: mpsc::Receiver<Inbound>,
}

impl Links {
    /// Bind/open every `--gcs` endpoint (an error refuses the start).
    pub async fn open(opts: &Options) -> Result<Self, RunError> {
        let (tx, inbound) = mpsc::channel::<Inbound>(8192);
        let mut handles = Vec::new();
        for (i, ep) in opts.gcs.iter().enumerate() {
            handles.push(link::spawn(i, ep.clone(), tx.clone()).await.map_err(|e| RunError::Refused(format!("--gcs {ep}: {e}")))?);
        }
        Ok(Links { handles, inbound })
    }
}

/// `akrod`: the links and the plant the options name, until SIGINT/SIGTERM or `--duration`; one
/// loop per instance (`--instances`, `crate::instances`), side by side on the runtime, all
/// ended by the one SIGINT/SIGTERM; the first that fails ends the others (its error is the
/// result). Every instance's links and plant are opened before any loop starts: a port that
/// cannot be bound refuses the whole start.
pub async fn run_instances(list: Vec<(Options, Prepared)>) -> Result<(), RunError> {
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let mut ready = Vec::new();
    for (opts, p) in list {
        let links = Links::open(&opts).await?;
        let plant = match opts.board.clone() {
            Some(ep) => PlantSource::board(&opts, ep, &p.vehicle).await?,
            None => PlantSource::embedded(&opts, &p.vehicle)?,
        };
        ready.push((opts, p, links, plant));
    }
    let mut loops = tokio::task::JoinSet::new();
    for (opts, p, links, plant) in ready {
        let mut stop = stop_rx.clone();
        loops.spawn(async move {
            let shutdown = async move {
                let _ = stop.wait_for(|s| *s).await;
            };
            serve(&opts, p, links, plant, shutdown).await
        });
    }
    let mut sigterm = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).map_err(|e| e.to_string())?;
    let mut ctrl_c = std::pin::pin!(tokio::signal::ctrl_c());
    let mut stopping = false;
    let mut result = Ok(());
    loop {
        tokio::select! {
            _ = &mut ctrl_c, if !stopping => stopping = true,
            _ = sigterm.recv(), if !stopping => stopping = true,
            r = loops.join_next() => {
                let Some(ended) = r else { break };
                let ended = ended.unwrap_or_else(|e| Err(RunError::Failed(format!("a vehicle loop ended abnormally: {e}"))));
                if let Err(e) = ended {
                    if result.is_ok() {
                        result = Err(e);
                    }
                    stopping = true;
                }
            }
        }
        if stopping {
            let _ = stop_tx.send(true);
        }
    }
    result
}

/// What woke the loop.
enum Wake {
    Gcs(Option<Inbound>),
    Plant(Result<(), RunError>),
    Shutdown,
}

/// The loop: every received frame handled (and what it changed saved before its answer leaves),
/// the plant advanced to now with the services after each step, then a wait for the next frame,
/// the plant, or `shutdown`. At the end the state is saved once more.
pub async fn serve(opts: &Options, mut p: Prepared, links: Links, mut plant: PlantSource, shutdown: impl Future<Output = ()>) -> Result<(), RunError> {
    let Links { handles, inbound: mut gcs_rx } = links;
    let tlog = Tlog::create(&p.state_dir, unix_us()).map_err(|e| RunError::Refused(format!("tlog in {}: {e}", p.state_dir.display())))?;
    let tlog_path = tlog.path.clone();
    let link_names = handles.iter().map(|l| l.endpoint.to_string()).collect::<Vec<_>>().join(" ");
    let mut sh = Shell::new(handles, opts.cli.sysid, tlog, &p.state_dir)?;
    let rate_hz = (1.0 / p.vehicle.dt_s() * 1e3).round() / 1e3;
    eprintln!("akrod: {}, control {rate_hz} Hz), tlog {}, links: {link_names}", plant.ready(opts.cli.sysid), tlog_path.display());
    sh.say_signing();
    let mut notices = StartNotices::new(std::mem::take(&mut p.notices));
    notices.broadcast(&mut sh);
    let ap = &mut p.autopilot;
    let v = &mut p.vehicle;
    // Streams per link, at most at the control rate.
    for l in &sh.links {
        ap.add_link(l.id);
    }
    ap.set_max_stream_hz(rate_hz as f32);
    let _ = v.command(CoreCommand::SetGcsLossAction(Autopilot::gcs_loss_action(&ap.params.values)));
    // What the start changed (--mission) is saved before anything is acknowledged.
    let outs = persist(ap, &p.state_dir);
    sh.send(outs);
    let stop_at_us = opts.cli.duration.map(|d| (d * 1e6).round() as u64);
    let mut shutdown = std::pin::pin!(shutdown);
    let mut upkeep_at = Instant::now();
    plant.start(v);
    loop {
        // 1. Everything that arrived.
        while let Ok(inb) = gcs_rx.try_recv() {
            handle_frame(&mut sh, ap, v, plant.clock(v), &inb, &p.state_dir, &mut notices);
        }
        // 2. The plant up to now.
        if plant.advance(&mut sh, ap, v, stop_at_us)? == Advanced::Done {
            break;
        }
        if upkeep_at.elapsed() > Duration::from_millis(500) {
            sh.upkeep(false);
            upkeep_at = Instant::now();
        }
        // 3. Wait for a frame, the plant, or the end.
        let woke = tokio::select! {
            r = gcs_rx.recv() => Wake::Gcs(r),
            r = plant.wait(v.time_us()) => Wake::Plant(r),
            _ = &mut shutdown => Wake::Shutdown,
        };
        match woke {
            Wake::Gcs(Some(inb)) => handle_frame(&mut sh, ap, v, plant.clock(v), &inb, &p.state_dir, &mut notices),
            Wake::Gcs(None) => return Err("all links closed".into()),
            Wake::Plant(r) => r?,
            Wake::Shutdown => break,
        }
    }
    let outs = persist(ap, &p.state_dir);
    sh.send(outs);
    sh.upkeep(true);
    if sh.signing.rejected.total() > 0 {
        eprintln!("akrod: signing dropped {:?}", sh.signing.rejected);
    }
    plant.finish()
}

/// A frame from a ground-station link: routed, handled if it is for us, and — before any answer
/// leaves — whatever it changed made durable (`persist`): a PARAM_VALUE or MISSION_ACK then
/// acknowledges a change that survives kill -9 or a power cut.
#[allow(clippy::too_many_arguments)]
fn handle_frame(sh: &mut Shell, ap: &mut Autopilot, v: &mut Helicopter, clock: Clock, inb: &Inbound, dir: &std::path::Path, notices: &mut StartNotices) {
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
