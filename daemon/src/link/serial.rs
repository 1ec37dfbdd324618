//! Serial link (`serial:PATH:BAUD`, typically a telemetry radio). The port is blocking, so it gets
//! plain threads bridged to the async channels. Two things a radio needs that a socket does not:
//! - a byte budget: an 8N1 line carries baud/10 B/s, far less than the telemetry streams offer at
//!   `--speedup`; periodic telemetry beyond the budget is dropped here instead of queued, so that
//!   command acks, parameters and mission items never wait behind seconds of stale telemetry
//!   ([`LineBudget`]);
//! - unplug/replug: a read/write error (hangup, EIO) closes the port, which is then reopened at the
//!   same path every [`REOPEN_PERIOD`] until it is back; meanwhile outbound bytes are discarded. A
//!   write that merely times out (a stalled line) drops that frame and keeps the port.

use super::{Inbound, LinkCounters, LinkId, Outbound};
use crate::services::streams;
use crate::wire::FrameParser;
use serialport::SerialPort;
use std::collections::HashMap;
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use tokio::sync::mpsc::error::TryRecvError;

/// Share of the line rate the link fills: headroom for a radio's own framing and clock mismatch.
pub const USABLE_SHARE: f64 = 0.8;
/// Telemetry is dropped once the bytes already on the line would take longer than this to drain:
/// the most a command ack waits behind telemetry.
pub const MAX_BACKLOG_S: f64 = 0.1;
/// Retry period of reopening an unplugged port.
pub const REOPEN_PERIOD: Duration = Duration::from_millis(250);
/// A partial frame the line has been quiet for this long is noise (a real frame comes in one
/// burst: 280 B take 49 ms at 57600 baud; a radio's air packets are ~20 ms apart).
pub const STALL: Duration = Duration::from_millis(200);
/// Read/write timeout of the port (the reader polls for shutdown at this period).
const IO_TIMEOUT: Duration = Duration::from_millis(50);

/// Time constant of the offered-rate estimates (s).
const RATE_TAU_S: f64 = 1.0;

/// What goes on the line (time injected, s). The bytes waiting on the line are estimated, drained
/// at the usable line rate; frames that may not be dropped always go. Periodic telemetry gets the
/// share of the rate the rest leaves, spread evenly over the message ids (each id sends that
/// fraction of its frames; first come, first served would starve the ids a tick sends last), and
/// never more than MAX_BACKLOG_S of backlog.
#[derive(Debug, Clone)]
pub struct LineBudget {
    bytes_per_s: f64,
    backlog_b: f64,
    last_s: f64,
    /// Offered telemetry and sent non-droppable bytes per second (moving averages over RATE_TAU_S).
    offered_b_s: f64,
    fixed_b_s: f64,
    /// Per message id: credit of the telemetry share; a frame goes when it has 1.
    credit: HashMap<u32, f64>,
}

impl LineBudget {
    /// 8N1: ten bits a byte.
    pub fn new(baud: u32) -> Self {
        LineBudget { bytes_per_s: baud as f64 / 10.0 * USABLE_SHARE, backlog_b: 0.0, last_s: 0.0, offered_b_s: 0.0, fixed_b_s: 0.0, credit: HashMap::new() }
    }

    /// Whether a frame of `len` bytes goes out at `now_s`; `telemetry` is the message id of a
    /// droppable periodic frame, None for a frame that must go.
    pub fn admit(&mut self, now_s: f64, len: usize, telemetry: Option<u32>) -> bool {
        let dt_s = (now_s - self.last_s).max(0.0);
        self.last_s = self.last_s.max(now_s);
        self.backlog_b = (self.backlog_b - dt_s * self.bytes_per_s).max(0.0);
        let decay = (-dt_s / RATE_TAU_S).exp();
        self.offered_b_s *= decay;
        self.fixed_b_s *= decay;
        let len_f = len as f64;
        let Some(id) = telemetry else {
            self.fixed_b_s += len_f / RATE_TAU_S;
            self.backlog_b += len_f;
            return true;
        };
        self.offered_b_s += len_f / RATE_TAU_S;
        let share = ((self.bytes_per_s - self.fixed_b_s) / self.offered_b_s).clamp(0.0, 1.0);
        let credit = self.credit.entry(id).or_insert(1.0);
        *credit = (*credit + share).min(2.0);
        if *credit < 1.0 || self.backlog_b + len_f > MAX_BACKLOG_S * self.bytes_per_s {
            return false; // a frame refused for the backlog keeps its credit: it goes first next time
        }
        *credit -= 1.0;
        self.backlog_b += len_f;
        true
    }
}

/// Message id of an encoded MAVLink v1/v2 frame, if it is one.
pub fn frame_msgid(bytes: &[u8]) -> Option<u32> {
    match bytes.first()? {
        0xFD if bytes.len() >= 10 => Some(u32::from(bytes[7]) | u32::from(bytes[8]) << 8 | u32::from(bytes[9]) << 16),
        0xFE if bytes.len() >= 6 => Some(u32::from(bytes[5])),
        _ => None,
    }
}

/// The message id of a frame of periodic telemetry, which may be dropped (the next sample replaces
/// it); None for HEARTBEAT, replies, parameters, mission items and anything unknown.
pub fn telemetry_id(bytes: &[u8]) -> Option<u32> {
    frame_msgid(bytes).filter(|id| *id != streams::id::HEARTBEAT && streams::ALL.contains(id))
}

fn open(path: &str, baud: u32) -> std::io::Result<Box<dyn SerialPort>> {
    serialport::new(path, baud).timeout(IO_TIMEOUT).open().map_err(|e| std::io::Error::other(format!("serial {path}: {e}")))
}

/// Open the port (an error refuses the start) and run the link on its own threads.
pub fn spawn(id: LinkId, path: &str, baud: u32, inbound: mpsc::Sender<Inbound>, rx: mpsc::Receiver<Outbound>, counters: Arc<LinkCounters>) -> std::io::Result<()> {
    let port = open(path, baud)?;
    let path = path.to_string();
    std::thread::Builder::new().name(format!("serial-{id}")).spawn(move || run(id, &path, baud, port, inbound, rx, counters))?;
    Ok(())
}

/// Writer loop plus supervision: one reader thread per opened port; reopen after an unplug.
fn run(id: LinkId, path: &str, baud: u32, mut port: Box<dyn SerialPort>, inbound: mpsc::Sender<Inbound>, mut rx: mpsc::Receiver<Outbound>, counters: Arc<LinkCounters>) {
    let t0 = Instant::now();
    let mut budget = LineBudget::new(baud);
    loop {
        let up = Arc::new(AtomicBool::new(true));
        let reader = match port.try_clone() {
            Ok(r) => Some(std::thread::spawn({
                let (up, inbound, counters) = (up.clone(), inbound.clone(), counters.clone());
                move || read_loop(id, r, inbound, up, &counters)
            })),
            Err(e) => {
                tracing::warn!("serial {path}: {e}");
                None
            }
        };
        if reader.is_some() {
            while up.load(Ordering::Relaxed) {
                let Some(bytes) = rx.blocking_recv() else { return };
                if !budget.admit(t0.elapsed().as_secs_f64(), bytes.len(), telemetry_id(&bytes)) {
                    continue;
                }
                match port.write_all(&bytes) {
                    Ok(()) => {}
                    Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                    Err(e) => {
                        tracing::warn!("serial {path}: write: {e}; reopening");
                        break;
                    }
                }
            }
        }
        up.store(false, Ordering::Relaxed);
        drop(port);
        if let Some(r) = reader {
            let _ = r.join();
        }
        port = loop {
            std::thread::sleep(REOPEN_PERIOD);
            loop {
                match rx.try_recv() {
                    Ok(_) => {}
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => return,
                }
            }
            if inbound.is_closed() {
                return;
            }
            if let Ok(p) = open(path, baud) {
                tracing::warn!("serial {path}: reopened");
                break p;
            }
        };
    }
}

/// Parse what arrives until the port fails or the writer gives it up (`up` false).
fn read_loop(id: LinkId, mut reader: Box<dyn SerialPort>, inbound: mpsc::Sender<Inbound>, up: Arc<AtomicBool>, counters: &LinkCounters) {
    let mut parser = FrameParser::new();
    let mut counted = *parser.stats();
    let mut buf = [0u8; 1024];
    let mut last_rx = Instant::now();
    let (mut reported, mut last_report) = (0u64, Instant::now());
    let report = |st: &crate::wire::ParserStats| {
        tracing::warn!("serial link {id}: line noise: {} bytes skipped, {} corrupt frames, {} frames good so far", st.skipped_bytes, st.bad_crc, st.frames);
    };
    let deliver = |frames: Vec<crate::wire::RawFrame>| frames.into_iter().all(|frame| inbound.blocking_send(Inbound { link: id, frame }).is_ok());
    while up.load(Ordering::Relaxed) {
        let delivered = match reader.read(&mut buf) {
            Ok(n) if n > 0 => {
                last_rx = Instant::now();
                deliver(parser.push(&buf[..n]))
            }
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                // Noise with a start byte and a long "length" would hold back the real frames
                // behind it until the rest of the bogus frame arrived; a quiet line says it never will.
                let mut ok = !inbound.is_closed();
                if ok && parser.pending() > 0 && last_rx.elapsed() >= STALL {
                    while ok && parser.pending() > 0 {
                        ok = deliver(parser.resync());
                    }
                }
                ok
            }
            // 0 bytes after poll said readable, or an error: the line hung up.
            Ok(_) => {
                tracing::warn!("serial link {id}: hangup; reopening");
                false
            }
            Err(e) => {
                tracing::warn!("serial link {id}: read: {e}; reopening");
                false
            }
        };
        counters.add(&counted, parser.stats());
        counted = *parser.stats();
        if !delivered {
            break;
        }
        // Noise counts for the operator, at most once a second.
        if parser.stats().skipped_bytes > reported && last_report.elapsed() >= Duration::from_secs(1) {
            report(parser.stats());
            (reported, last_report) = (parser.stats().skipped_bytes, Instant::now());
        }
    }
    if parser.stats().skipped_bytes > reported {
        report(parser.stats());
    }
    up.store(false, Ordering::Relaxed);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::Encoder;
    use mavlink::dialects::common::{MavMessage, COMMAND_ACK_DATA, HEARTBEAT_DATA, SIM_STATE_DATA};

    #[test]
    fn budget_passes_the_usable_line_rate_of_telemetry_and_every_ack() {
        // 57600 baud: 5760 B/s on the line, 4608 B/s usable; offer 60-byte telemetry at 1000/s.
        let mut b = LineBudget::new(57600);
        let (mut sent_b, mut acks) = (0usize, 0);
        for k in 0..10_000 {
            let t = k as f64 * 1e-3;
            if b.admit(t, 60, Some(30)) {
                sent_b += 60;
            }
            if k % 100 == 0 && b.admit(t, 12, None) {
                acks += 1;
                sent_b += 12;
            }
        }
        let rate = sent_b as f64 / 10.0;
        assert!((rate - 4608.0).abs() < 0.02 * 4608.0, "{rate} B/s");
        assert_eq!(acks, 100);
        // The backlog an ack can find is bounded by MAX_BACKLOG_S (+ one frame).
        assert!(b.backlog_b <= MAX_BACKLOG_S * 4608.0 + 60.0 + 12.0, "{}", b.backlog_b);
    }

    #[test]
    fn budget_shares_the_line_evenly_between_message_ids() {
        // Each 2 ms tick offers ATTITUDE, then SIM_STATE every 5th tick (the order a tick sends in):
        // 30 kB/s offered. First come, first served would never let SIM_STATE through.
        let mut b = LineBudget::new(57600);
        let (mut att, mut sim, mut bytes) = (0, 0, 0usize);
        let ticks = 10_000;
        for k in 0..ticks {
            let t = k as f64 * 2e-3;
            if b.admit(t, 40, Some(30)) {
                att += 1;
                bytes += 40;
            }
            if k % 5 == 0 && b.admit(t, 100, Some(108)) {
                sim += 1;
                bytes += 100;
            }
        }
        let rate = bytes as f64 / (ticks as f64 * 2e-3);
        let (att_share, sim_share) = (att as f64 / ticks as f64, sim as f64 / (ticks / 5) as f64);
        assert!(rate <= 4608.0 * 1.02 && rate > 4608.0 * 0.9, "{rate} B/s");
        assert!((att_share - sim_share).abs() < 0.2 * att_share, "ATTITUDE {att_share:.3} SIM_STATE {sim_share:.3}");
    }

    #[test]
    fn budget_drains_over_time_and_ignores_time_going_backwards() {
        let mut b = LineBudget::new(57600);
        assert!(b.admit(0.0, 400, Some(30)));
        assert!(!b.admit(0.0, 400, Some(31)), "800 B > 0.1 s of 4608 B/s");
        assert!(b.admit(0.0, 400, None), "non-droppable always goes");
        assert!(!b.admit(-5.0, 10, Some(32)));
        assert!(b.admit(0.2, 400, Some(31)), "after 0.2 s the 800 B of backlog are gone (921.6 B drained)");
    }

    #[test]
    fn msgid_and_droppable_from_encoded_frames() {
        let mut enc = Encoder::new(1, 1);
        let hb = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        let ss = enc.encode(&MavMessage::SIM_STATE(SIM_STATE_DATA::default()));
        let ack = enc.encode(&MavMessage::COMMAND_ACK(COMMAND_ACK_DATA::default()));
        assert_eq!(frame_msgid(&hb), Some(0));
        assert_eq!(frame_msgid(&ss), Some(108));
        assert_eq!(frame_msgid(&ack), Some(77));
        assert_eq!((telemetry_id(&hb), telemetry_id(&ss), telemetry_id(&ack)), (None, Some(108), None));
        assert_eq!(frame_msgid(&[0xFE, 9, 0, 1, 1, 30]), Some(30));
        assert_eq!(frame_msgid(&[0xFD, 9, 0]), None);
        assert_eq!(telemetry_id(&[0x00, 1, 2, 3, 4, 5, 6, 7, 8, 9]), None);
    }

    #[test]
    fn unplugged_port_is_reopened_at_the_same_path() {
        // A pty pair whose slave path stands in for the radio; a second pair replaces it.
        let dir = std::env::temp_dir().join(format!("akrod-serial-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let link = dir.join("tty");
        let pair = || {
            let (master, slave) = serialport::TTYPort::pair().unwrap();
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(slave.name().unwrap(), &link).unwrap();
            (master, slave)
        };
        let (mut m1, s1) = pair();
        let (in_tx, mut in_rx) = mpsc::channel(16);
        let (out_tx, out_rx) = mpsc::channel(16);
        let counters = Arc::new(LinkCounters::default());
        spawn(3, link.to_str().unwrap(), 57600, in_tx, out_rx, counters.clone()).unwrap();
        let mut enc = Encoder::new(255, 190);
        let hb = enc.encode(&MavMessage::HEARTBEAT(HEARTBEAT_DATA::default()));
        m1.set_timeout(Duration::from_secs(2)).unwrap();
        m1.write_all(&hb).unwrap();
        let got = in_rx.blocking_recv().unwrap();
        assert_eq!((got.link, got.frame.bytes.clone()), (3, hb.clone()));
        // Unplug: the master side goes away; the daemon's writer sees the error and reopens.
        drop(m1);
        drop(s1);
        let (mut m2, _s2) = pair();
        m2.set_timeout(Duration::from_millis(100)).unwrap();
        let mut seen = Vec::new();
        let end = Instant::now() + Duration::from_secs(5);
        while Instant::now() < end && seen.len() < hb.len() {
            let _ = out_tx.try_send(Arc::new(hb.clone()));
            let mut buf = [0u8; 256];
            if let Ok(n) = m2.read(&mut buf) {
                seen.extend_from_slice(&buf[..n]);
            }
        }
        assert!(seen.windows(hb.len()).any(|w| w == hb.as_slice()), "no heartbeat after the replug: {seen:?}");
        m2.write_all(&hb).unwrap();
        let got = loop {
            let g = in_rx.blocking_recv().unwrap();
            if g.frame.bytes == hb {
                break g;
            }
        };
        assert_eq!(got.link, 3);
        // Both ports' frames are counted on the link's counters (the vehicle task reads them); the
        // reader adds a read's counts after delivering its frames, so wait for them briefly.
        let end = Instant::now() + Duration::from_secs(2);
        while counters.get().frames < 2 && Instant::now() < end {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(counters.get().frames >= 2 && counters.get().corrupt == 0, "{:?}", counters.get());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
