//! Links to ground stations: one tokio task per `--gcs` endpoint. A link parses what it receives
//! into frames (per peer, so that two TCP clients' bytes never interleave) and sends them to the
//! vehicle task over one shared channel; the vehicle task sends encoded frames back over the
//! link's own channel. No shared mutable state between tasks.

pub mod serial;
pub mod tcp;
pub mod udp;

use crate::endpoint::Endpoint;
use crate::wire::{ParserStats, RawFrame};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use tokio::sync::mpsc;

pub type LinkId = usize;

/// A frame that arrived on a link.
#[derive(Debug, Clone)]
pub struct Inbound {
    pub link: LinkId,
    pub frame: RawFrame,
}

/// Bytes to send to every peer of a link.
pub type Outbound = Arc<Vec<u8>>;

/// What a link's parsers (all its peers) passed on and threw away: written by the link task,
/// read by the vehicle task for SYS_STATUS (plain counters, no lock: each only grows).
#[derive(Debug, Default)]
pub struct LinkCounters {
    frames: AtomicU64,
    corrupt: AtomicU64,
    skipped_bytes: AtomicU64,
}

/// A snapshot of [`LinkCounters`].
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct CommCounts {
    /// CRC-valid frames received.
    pub frames: u64,
    /// Packets lost to corruption: stretches of bytes that were no valid frame (bad CRC,
    /// unknown message id, noise, a frame cut off at the end of a datagram), each counted once.
    pub corrupt: u64,
    /// Bytes in those stretches.
    pub skipped_bytes: u64,
}

impl std::ops::Add for CommCounts {
    type Output = CommCounts;
    fn add(self, o: CommCounts) -> CommCounts {
        CommCounts { frames: self.frames + o.frames, corrupt: self.corrupt + o.corrupt, skipped_bytes: self.skipped_bytes + o.skipped_bytes }
    }
}

/// SYS_STATUS (`drop_rate_comm` [c%], `errors_comm`) from the counts of every link: corrupt
/// packets, and their share of all packets received (MAVLink: "dropped packets on all links
/// (packets that were corrupted on reception on the MAV)"). Both saturate.
pub fn sys_status_comm(c: CommCounts) -> (u16, u16) {
    let total = c.frames + c.corrupt;
    let drop = c.corrupt.saturating_mul(10_000).checked_div(total).unwrap_or(0).min(10_000);
    (drop as u16, c.corrupt.min(u16::MAX as u64) as u16)
}

impl LinkCounters {
    /// Add what a parser counted between two snapshots of its stats.
    pub fn add(&self, before: &ParserStats, after: &ParserStats) {
        self.frames.fetch_add(after.frames.saturating_sub(before.frames), Ordering::Relaxed);
        self.corrupt.fetch_add(after.corrupt_runs.saturating_sub(before.corrupt_runs), Ordering::Relaxed);
        self.skipped_bytes.fetch_add(after.skipped_bytes.saturating_sub(before.skipped_bytes), Ordering::Relaxed);
    }

    pub fn get(&self) -> CommCounts {
        CommCounts {
            frames: self.frames.load(Ordering::Relaxed),
            corrupt: self.corrupt.load(Ordering::Relaxed),
            skipped_bytes: self.skipped_bytes.load(Ordering::Relaxed),
        }
    }
}

/// The vehicle task's side of a link.
#[derive(Debug, Clone)]
pub struct LinkHandle {
    pub id: LinkId,
    pub endpoint: Endpoint,
    pub tx: mpsc::Sender<Outbound>,
    /// Parser counts of everything received on the link.
    pub counters: Arc<LinkCounters>,
}

impl LinkHandle {
    /// Queue bytes; a slow link drops telemetry rather than stalling the vehicle task.
    pub fn send(&self, bytes: Outbound) -> bool {
        self.tx.try_send(bytes).is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_add_parser_deltas() {
        let c = LinkCounters::default();
        let a = ParserStats { frames: 3, corrupt_runs: 1, skipped_bytes: 10, ..Default::default() };
        let b = ParserStats { frames: 5, corrupt_runs: 4, skipped_bytes: 90, ..Default::default() };
        c.add(&ParserStats::default(), &a);
        c.add(&a, &b);
        assert_eq!(c.get(), CommCounts { frames: 5, corrupt: 4, skipped_bytes: 90 });
        assert_eq!(c.get() + c.get(), CommCounts { frames: 10, corrupt: 8, skipped_bytes: 180 });
        // 4 corrupt of 5 + 4 packets: 44.44 % = 4444 c%.
        assert_eq!(sys_status_comm(c.get()), (4444, 4));
        assert_eq!(sys_status_comm(CommCounts::default()), (0, 0), "nothing received: no drops");
        assert_eq!(sys_status_comm(CommCounts { frames: 0, corrupt: 70_000, skipped_bytes: 0 }), (10_000, u16::MAX), "saturates");
    }
}

/// Queue depth per link (frames).
pub const LINK_QUEUE: usize = 4096;

/// Start the task(s) of one endpoint. Binding errors are returned (the daemon refuses to start).
/// The handle's endpoint is the bound one: `udpin:127.0.0.1:0` comes back with the port the
/// kernel chose (the ready line reports it, so a test never picks a port for akrod to bind).
pub async fn spawn(id: LinkId, ep: Endpoint, inbound: mpsc::Sender<Inbound>) -> std::io::Result<LinkHandle> {
    let (tx, rx) = mpsc::channel::<Outbound>(LINK_QUEUE);
    let counters = Arc::new(LinkCounters::default());
    let c = counters.clone();
    let endpoint = match ep {
        Endpoint::UdpOut(dest) => {
            udp::spawn_out(id, &dest, inbound, rx, c).await?;
            Endpoint::UdpOut(dest)
        }
        Endpoint::UdpIn(addr) => Endpoint::UdpIn(udp::spawn_in(id, addr, inbound, rx, c).await?),
        Endpoint::TcpIn(addr) => Endpoint::TcpIn(tcp::spawn_in(id, addr, inbound, rx, c).await?),
        Endpoint::TcpOut(dest) => {
            tcp::spawn_out(id, dest.clone(), inbound, rx, c);
            Endpoint::TcpOut(dest)
        }
        Endpoint::Serial { path, baud } => {
            serial::spawn(id, &path, baud, inbound, rx, c)?;
            Endpoint::Serial { path, baud }
        }
    };
    Ok(LinkHandle { id, endpoint, tx, counters })
}
