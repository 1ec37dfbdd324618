//! Links to ground stations: one tokio task per `--gcs` endpoint. A link parses what it receives
//! into frames (per peer, so that two TCP clients' bytes never interleave) and sends them to the
//! vehicle task over one shared channel; the vehicle task sends encoded frames back over the
//! link's own channel. No shared mutable state between tasks.

pub mod serial;
pub mod tcp;
pub mod udp;

use crate::endpoint::Endpoint;
use crate::wire::RawFrame;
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

/// The vehicle task's side of a link.
#[derive(Debug, Clone)]
pub struct LinkHandle {
    pub id: LinkId,
    pub endpoint: Endpoint,
    pub tx: mpsc::Sender<Outbound>,
}

impl LinkHandle {
    /// Queue bytes; a slow link drops telemetry rather than stalling the vehicle task.
    pub fn send(&self, bytes: Outbound) -> bool {
        self.tx.try_send(bytes).is_ok()
    }
}

/// Queue depth per link (frames).
pub const LINK_QUEUE: usize = 4096;

/// Start the task(s) of one endpoint. Binding errors are returned (the daemon refuses to start).
pub async fn spawn(id: LinkId, ep: Endpoint, inbound: mpsc::Sender<Inbound>) -> std::io::Result<LinkHandle> {
    let (tx, rx) = mpsc::channel::<Outbound>(LINK_QUEUE);
    match &ep {
        Endpoint::UdpOut(dest) => udp::spawn_out(id, dest, inbound, rx).await?,
        Endpoint::UdpIn(addr) => udp::spawn_in(id, *addr, inbound, rx).await?,
        Endpoint::TcpIn(addr) => tcp::spawn_in(id, *addr, inbound, rx).await?,
        Endpoint::TcpOut(dest) => tcp::spawn_out(id, dest.clone(), inbound, rx),
        Endpoint::Serial { path, baud } => serial::spawn(id, path, *baud, inbound, rx)?,
    }
    Ok(LinkHandle { id, endpoint: ep, tx })
}
