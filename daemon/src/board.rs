//! `--board`: the external plant (flight board bridge or `sim-plant` process) over the MAVLink
//! HIL link (docs/hil.md). [`BoardDriver`] is the I/O-free part the shell feeds with received
//! bytes and wall time: frames accepted by `akro_hil::HilBoardLink` step the flight core (the
//! HIL_SENSOR timestamp is the core's clock) and are answered with HIL_ACTUATOR_CONTROLS; link
//! events become STATUSTEXTs; a restarted plant gets a fresh core.

use crate::endpoint::Endpoint;
pub use crate::frame_timing::GapStats;
use crate::frame_timing::FrameTiming;
use crate::sim::Helicopter;
use crate::vehicle::Vehicle;
use akro_core::CoreCommand;
use akro_hil::{BoardEvent, BoardLinkConfig, HilBoardLink, Rejected};
use mavlink::dialects::common::MavSeverity;

/// `--board` endpoint: `tcp:HOST:PORT` (connect to a listening plant, reconnect every 1 s),
/// `udp:ADDR:PORT` (send to the plant; it answers to our port), `serial:PATH:BAUD`.
pub fn parse_board(text: &str) -> Result<Endpoint, String> {
    let ep = Endpoint::parse(text).map_err(|e| format!("--board {e}"))?;
    match ep {
        Endpoint::TcpOut(_) | Endpoint::UdpOut(_) | Endpoint::Serial { .. } => Ok(ep),
        _ => Err(format!("--board `{text}`: expected tcp:HOST:PORT, udp:ADDR:PORT or serial:PATH:BAUD")),
    }
}

/// What one call produced.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct BoardOutput {
    /// Bytes for the plant link, in order.
    pub to_plant: Vec<Vec<u8>>,
    /// STATUSTEXTs for the ground stations.
    pub texts: Vec<(MavSeverity, String)>,
    /// Core steps run (the shell runs the services' tick after each batch).
    pub steps: u32,
    /// The plant restarted and the core was rebuilt: the shell reloads the stored mission.
    pub core_restarted: bool,
}

/// The daemon side of `--board`, between the byte stream and the vehicle.
pub struct BoardDriver {
    link: HilBoardLink,
    /// Monotonic telemetry clock (see [`Self::boot_us`]).
    boot_offset_us: u64,
    last_boot_us: u64,
    /// (boot µs, wall µs) when the frames stopped (or before the first): the clock then runs on
    /// wall time so that heartbeats continue.
    silent_since: Option<(u64, u64)>,
    /// Sensor-frame period and gaps (CTL_RATE_HZ check, free-running plants, lost frames).
    timing: FrameTiming,
}

impl BoardDriver {
    pub fn new(cfg: BoardLinkConfig) -> Self {
        Self {
            link: HilBoardLink::new(cfg),
            boot_offset_us: 0,
            last_boot_us: 0,
            silent_since: Some((0, 0)),
            timing: FrameTiming::new(0),
        }
    }

    /// Sensor gaps since start (all plant sessions).
    pub fn gap_stats(&self) -> GapStats {
        self.timing.gaps()
    }

    /// One line for the log at exit: frames, gaps, frames the plant stepped before our reply.
    pub fn summary(&self) -> String {
        let s = self.link.stats();
        format!(
            "plant link: {} frames accepted, {} gaps ({} periods missed), {} frames stepped before our reply (command held), {} replies missing, {} link losses",
            s.frames_accepted,
            self.gap_stats().gaps,
            self.gap_stats().missed_periods,
            s.frames_unanswered,
            s.replies_missing,
            s.link_losses
        )
    }

    /// Check the plant's sensor period against the core's control period: frames at another
    /// rate are still flown (one core step each) but reported, once per plant session.
    pub fn expect_period_us(mut self, period_us: u64) -> Self {
        self.timing = FrameTiming::new(period_us);
        self
    }

    pub fn link(&self) -> &HilBoardLink {
        &self.link
    }

    /// True while sensor frames arrive.
    pub fn connected(&self) -> bool {
        self.link.is_connected()
    }

    /// Telemetry clock [µs]: the sensor clock while frames flow; while the plant is silent it
    /// continues on wall time (the services keep their heartbeat); never goes backwards, also
    /// when the plant restarts its timeline.
    pub fn boot_us(&mut self, v: &Helicopter, wall_us: u64) -> u64 {
        let t = match self.silent_since {
            Some((b, w)) => b + wall_us.saturating_sub(w),
            None => self.boot_offset_us + v.time_us(),
        };
        self.last_boot_us = self.last_boot_us.max(t);
        self.last_boot_us
    }

    /// SYS_STATUS (drop_rate_comm c%, errors_comm) of the plant link alone.
    pub fn comm_status(&self) -> (u16, u16) {
        (self.link.drop_rate_comm(), self.link.errors_comm())
    }

    /// The plant link's part of the SYS_STATUS counts (`link::sys_status_comm`): sensor frames
    /// received, and corrupt frames plus rejected messages.
    pub fn comm_counts(&self) -> crate::link::CommCounts {
        let s = self.link.stats();
        crate::link::CommCounts { frames: s.frames_received, corrupt: self.link.errors_comm() as u64, skipped_bytes: 0 }
    }

    /// Bytes received from the plant at wall time `wall_us`.
    pub fn on_bytes(&mut self, wall_us: u64, bytes: &[u8], v: &mut Helicopter) -> BoardOutput {
        let mut out = BoardOutput::default();
        let events = self.link.on_bytes(wall_us, bytes);
        self.handle(wall_us, events, v, &mut out);
        out
    }

    /// Time-driven: heartbeat to the plant, silence (failsafe text), missing replies.
    pub fn poll(&mut self, wall_us: u64, v: &mut Helicopter) -> BoardOutput {
        let mut out = BoardOutput::default();
        let events = self.link.poll(wall_us);
        self.handle(wall_us, events, v, &mut out);
        out
    }

    fn handle(&mut self, wall_us: u64, events: Vec<BoardEvent>, v: &mut Helicopter, out: &mut BoardOutput) {
        for e in events {
            match e {
                BoardEvent::Frame(f) => {
                    if let Some((b, w)) = self.silent_since.take() {
                        // Resume on the sensor clock from where the wall-time clock got to.
                        let at = b + wall_us.saturating_sub(w);
                        self.boot_offset_us = at.max(self.last_boot_us).saturating_sub(f.time_us).max(self.boot_offset_us);
                    }
                    for w in self.timing.on_frame(f.time_us) {
                        out.texts.push((MavSeverity::MAV_SEVERITY_WARNING, w));
                    }
                    let cmd = v.step_frame(&f);
                    out.steps += 1;
                    let armed = v.status().armed;
                    match self.link.reply(wall_us, &cmd, armed) {
                        Ok(bytes) => out.to_plant.push(bytes),
                        // The core's command is clamped to [−1, 1]; an unencodable one is a core
                        // bug: no reply (the plant re-sends and the link reports it missing).
                        Err(e) => out.texts.push((MavSeverity::MAV_SEVERITY_ERROR, format!("plant link: reply not sent: {e}"))),
                    }
                }
                BoardEvent::Truth(t) => v.set_truth(t),
                BoardEvent::Rejected(r) => {
                    // Counted by the link (SYS_STATUS errors_comm); logged, never fed to the core.
                    match r {
                        Rejected::Invalid(e) => tracing::debug!("plant link: frame rejected: {e}"),
                        r => tracing::debug!("plant link: frame rejected: {r:?}"),
                    }
                }
                BoardEvent::LinkLost { silent_us } => {
                    self.silent_since = Some((self.last_boot_us, wall_us));
                    // The core refuses arming until frames flow again (pre-arm "plant_link").
                    let _ = v.command(CoreCommand::PlantLink { ok: false });
                    out.texts.push((MavSeverity::MAV_SEVERITY_CRITICAL, format!("failsafe: plant link lost (no sensor frame for {} ms)", silent_us / 1000)));
                }
                BoardEvent::LinkRestored { silent_us } => {
                    let _ = v.command(CoreCommand::PlantLink { ok: true });
                    out.texts.push((MavSeverity::MAV_SEVERITY_INFO, format!("plant link restored after {} ms", silent_us / 1000)));
                }
                BoardEvent::PlantReset => {
                    // The first frame of every session carries RESET; only a restart after frames
                    // were flown needs a fresh core (its clock would refuse the earlier times).
                    self.timing.new_session();
                    if v.last_sensors().is_some() {
                        self.boot_offset_us = self.last_boot_us;
                        match v.restart_core() {
                            Ok(()) => {
                                out.core_restarted = true;
                                out.texts.push((MavSeverity::MAV_SEVERITY_WARNING, "plant restarted: flight core reset (on the ground, disarmed)".into()));
                            }
                            Err(e) => out.texts.push((MavSeverity::MAV_SEVERITY_ERROR, format!("plant restarted: core not rebuilt: {e}"))),
                        }
                    }
                }
                BoardEvent::ReplyMissing { frame_time_us, waited_us } => {
                    out.texts.push((MavSeverity::MAV_SEVERITY_WARNING, format!("plant link: frame {frame_time_us} µs not answered for {} ms", waited_us / 1000)));
                }
                BoardEvent::Send(b) => out.to_plant.push(b),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn board_endpoints() {
        assert_eq!(parse_board("tcp:127.0.0.1:4560").unwrap(), Endpoint::TcpOut("127.0.0.1:4560".into()));
        assert_eq!(parse_board("udp:127.0.0.1:14560").unwrap(), Endpoint::UdpOut("127.0.0.1:14560".into()));
        assert_eq!(parse_board("serial:/dev/ttyUSB0:921600").unwrap(), Endpoint::Serial { path: "/dev/ttyUSB0".into(), baud: 921600 });
        for bad in ["udpin:0.0.0.0:1", "tcpin:127.0.0.1:1", "tcp:host", "carrier:pigeon", "serial:/dev/x:fast"] {
            assert!(parse_board(bad).is_err(), "{bad}");
        }
    }
}
