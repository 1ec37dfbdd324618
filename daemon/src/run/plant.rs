//! Where the core's sensor frames come from: the embedded simulated plant, stepped on the loop's
//! clock × speedup, or a board over the HIL link, whose frames step the core (lockstep: the
//! HIL_SENSOR time is the clock). The loop (`serve`) is the same for both; this file holds what
//! differs: how the core advances, what the services' clock is, and what the loop waits for.

use super::shell::{texts, Shell};
use super::{unix_us, RunError};
use crate::autopilot::{Autopilot, Clock};
use crate::board::BoardDriver;
use crate::cli::Options;
use crate::endpoint::Endpoint;
use crate::hil_log;
use crate::link::{self, CommCounts, Inbound, LinkHandle, LinkId};
use crate::sim::Helicopter;
use crate::vehicle::Vehicle;
use mavlink::dialects::common::MavSeverity;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::mpsc;
use tokio::time::Instant;

/// Link id of the plant link (not a ground-station link: never routed to).
const PLANT_LINK: LinkId = usize::MAX;
/// At most this many embedded steps between two looks at the links (4 s at 50 Hz).
const MAX_STEPS_PER_TURN: u64 = 200;
/// Board: poll period of the link supervision (silence 100 ms, reply 50 ms).
const BOARD_POLL: Duration = Duration::from_millis(5);
/// Board: the services tick at 50 Hz of wall time while no frames come (heartbeat, timeouts).
const BOARD_IDLE_TICK: Duration = Duration::from_millis(20);

/// The plant the loop drives.
pub enum PlantSource {
    Embedded(Embedded),
    Board(Board),
}

/// The simulated plant inside the vehicle (`Helicopter::step`).
pub struct Embedded {
    /// Sim time per wall time; 0: as fast as possible.
    speedup: f64,
    wall0: Instant,
    sim0_us: u64,
    dt_us: u64,
    truth_csv: Option<TruthCsv>,
}

/// A flight board (or `sim-plant`) over the HIL link.
pub struct Board {
    endpoint: Endpoint,
    driver: BoardDriver,
    link: LinkHandle,
    rx: mpsc::Receiver<Inbound>,
    /// The plant frame that ended the last wait (handled first in the next turn).
    woke_by: Option<Inbound>,
    idle_tick_at: Instant,
    wall0: Instant,
}

/// What a turn of the plant did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Advanced {
    Running,
    /// `--duration` reached.
    Done,
}

/// The services after a core step: core events, due telemetry (per link), the tlog-only records.
fn services_tick(sh: &mut Shell, ap: &mut Autopilot, v: &mut Helicopter, now: Clock, plant_comm: CommCounts) {
    (ap.link_drop_rate, ap.link_errors) = link::sys_status_comm(sh.gcs_comm() + plant_comm);
    let outs = ap.tick(now, v);
    sh.send(outs);
    sh.send_links(ap.take_link_out());
    sh.log_only(ap.take_tlog_only());
}

/// `--arm-at` refused at its time: said to every link, and the run ends with it.
fn auto_start_failed(sh: &mut Shell, v: &mut Helicopter) -> Result<(), RunError> {
    match v.take_auto_start_error() {
        Some(e) => {
            sh.send(texts(MavSeverity::MAV_SEVERITY_CRITICAL, &e));
            Err(RunError::Failed(e))
        }
        None => Ok(()),
    }
}

fn wall_us(wall0: Instant) -> u64 {
    wall0.elapsed().as_micros() as u64
}

impl Embedded {
    /// Boot time is the embedded plant's sim time.
    fn clock(&self, v: &Helicopter) -> Clock {
        Clock { boot_us: v.time_us(), wall_us: wall_us(self.wall0), unix_us: unix_us() }
    }
}

impl Board {
    /// Boot time follows the board's sensor clock, extrapolated on wall time while it is silent
    /// (`BoardDriver::boot_us`, monotonic: hence `&mut`).
    fn clock(&mut self, v: &Helicopter) -> Clock {
        let w = wall_us(self.wall0);
        Clock { boot_us: self.driver.boot_us(v, w), wall_us: w, unix_us: unix_us() }
    }
}

impl PlantSource {
    /// The embedded plant of `v`, starting now.
    pub fn embedded(opts: &Options, v: &Helicopter) -> Result<Self, RunError> {
        let truth_csv = match &opts.cli.truth_csv {
            Some(path) => Some(TruthCsv::create(path).map_err(RunError::Refused)?),
            None => None,
        };
        Ok(PlantSource::Embedded(Embedded {
            speedup: opts.cli.speedup,
            wall0: Instant::now(),
            sim0_us: v.time_us(),
            dt_us: (v.dt_s() * 1e6).round() as u64,
            truth_csv,
        }))
    }

    /// The board at `ep` (its link is opened now: an error refuses the start).
    pub async fn board(opts: &Options, ep: Endpoint, v: &Helicopter) -> Result<Self, RunError> {
        let (tx, rx) = mpsc::channel::<Inbound>(8192);
        let link = link::spawn(PLANT_LINK, ep.clone(), tx).await.map_err(|e| RunError::Refused(format!("--board {ep}: {e}")))?;
        let cfg = akro_hil::BoardLinkConfig {
            own_sysid: opts.cli.sysid,
            origin: opts.home,
            ..Default::default()
        };
        let driver = BoardDriver::new(cfg).expect_period_us((v.dt_s() * 1e6).round() as u64);
        Ok(PlantSource::Board(Board { endpoint: ep, driver, link, rx, woke_by: None, idle_tick_at: Instant::now(), wall0: Instant::now() }))
    }

    /// The loop starts now: the embedded plant's sim time follows the wall clock from here.
    pub(super) fn start(&mut self, v: &Helicopter) {
        match self {
            PlantSource::Embedded(e) => (e.wall0, e.sim0_us) = (Instant::now(), v.time_us()),
            PlantSource::Board(b) => (b.wall0, b.idle_tick_at) = (Instant::now(), Instant::now()),
        }
    }

    /// The ready line's first words: "sim ready (sysid 1, speedup 1" / "board ready (sysid 1, plant tcpout:…".
    pub(super) fn ready(&self, sysid: u8) -> String {
        match self {
            PlantSource::Embedded(e) => format!("sim ready (sysid {sysid}, speedup {}", e.speedup),
            PlantSource::Board(b) => format!("board ready (sysid {sysid}, plant {}", b.endpoint),
        }
    }

    /// The services' clock: boot time follows the sensor clock (the board's, extrapolated on
    /// wall time while it is silent).
    pub(super) fn clock(&mut self, v: &Helicopter) -> Clock {
        match self {
            PlantSource::Embedded(e) => e.clock(v),
            PlantSource::Board(b) => b.clock(v),
        }
    }

    /// Advance the core to now, the services ticking after each step.
    pub(super) fn advance(&mut self, sh: &mut Shell, ap: &mut Autopilot, v: &mut Helicopter, stop_at_us: Option<u64>) -> Result<Advanced, RunError> {
        let done = |v: &Helicopter| stop_at_us.is_some_and(|t| v.time_us() >= t);
        match self {
            PlantSource::Embedded(e) => {
                let steps = if e.speedup == 0.0 {
                    10
                } else {
                    let target = e.sim0_us + (e.wall0.elapsed().as_secs_f64() * e.speedup * 1e6) as u64;
                    (target.saturating_sub(v.time_us()) / e.dt_us).min(MAX_STEPS_PER_TURN)
                };
                for _ in 0..steps {
                    v.step().map_err(|err| RunError::Failed(err.to_string()))?;
                    if let (Some(w), Some(t)) = (&mut e.truth_csv, v.truth()) {
                        w.write(&t)?;
                    }
                    auto_start_failed(sh, v)?;
                    let now = e.clock(v);
                    services_tick(sh, ap, v, now, CommCounts::default());
                    if done(v) {
                        return Ok(Advanced::Done);
                    }
                }
                Ok(Advanced::Running)
            }
            PlantSource::Board(b) => {
                // Every frame that arrived: each steps the core once and is answered.
                let log_hil = ap.params.values.log_hil != 0.0;
                let mut outs = Vec::new();
                for inb in b.woke_by.take().into_iter().chain(std::iter::from_fn(|| b.rx.try_recv().ok())) {
                    if log_hil && hil_log::logged_from_plant(inb.frame.msgid) {
                        sh.log_plant(&inb.frame.bytes);
                    }
                    outs.push(b.driver.on_bytes(wall_us(b.wall0), &inb.frame.bytes, v));
                }
                outs.push(b.driver.poll(wall_us(b.wall0), v));
                auto_start_failed(sh, v)?;
                let finished = done(v);
                for o in outs {
                    for bytes in o.to_plant {
                        if log_hil && hil_log::logged_to_plant(&bytes) {
                            sh.log_plant(&bytes);
                        }
                        b.link.send(Arc::new(bytes));
                    }
                    if o.core_restarted {
                        ap.resync_core();
                        if !ap.mission.items().is_empty() {
                            if let Err(r) = v.load_mission(ap.mission.items()) {
                                sh.send(texts(MavSeverity::MAV_SEVERITY_WARNING, &format!("stored mission not reloaded: {}", r.text)));
                            }
                        }
                    }
                    for (sev, t) in o.texts {
                        sh.send(texts(sev, &t));
                    }
                    // Services after each step (telemetry runs on the sensor clock), or on wall
                    // time while no frames come.
                    let idle = !b.driver.connected() && b.idle_tick_at.elapsed() >= BOARD_IDLE_TICK;
                    if o.steps > 0 || idle {
                        b.idle_tick_at = Instant::now();
                        let now = b.clock(v);
                        services_tick(sh, ap, v, now, b.driver.comm_counts());
                    }
                }
                Ok(if finished { Advanced::Done } else { Advanced::Running })
            }
        }
    }

    /// Wait until the plant needs the loop: the next embedded step is due, or a plant frame
    /// arrived (kept for the next `advance`), or the board's poll period passed.
    pub(super) async fn wait(&mut self, sim_time_us: u64) -> Result<(), RunError> {
        match self {
            PlantSource::Embedded(e) => {
                let wait = if e.speedup == 0.0 {
                    Duration::ZERO
                } else {
                    let next_sim = sim_time_us + e.dt_us - e.sim0_us;
                    let next_wall = Duration::from_secs_f64(next_sim as f64 / 1e6 / e.speedup);
                    next_wall.saturating_sub(e.wall0.elapsed()).max(Duration::from_micros(200))
                };
                tokio::time::sleep(wait).await;
                Ok(())
            }
            PlantSource::Board(b) => {
                tokio::select! {
                    r = b.rx.recv() => {
                        let Some(inb) = r else { return Err("plant link closed".into()) };
                        b.woke_by = Some(inb);
                    }
                    _ = tokio::time::sleep(BOARD_POLL) => {}
                }
                Ok(())
            }
        }
    }

    /// At the end of the run: the truth file flushed, the board's summary said.
    pub(super) fn finish(&mut self) -> Result<(), RunError> {
        match self {
            PlantSource::Embedded(e) => e.truth_csv.as_mut().map_or(Ok(()), |w| w.flush()),
            PlantSource::Board(b) => {
                eprintln!("akrod: {}", b.driver.summary());
                Ok(())
            }
        }
    }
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
