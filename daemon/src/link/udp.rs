//! UDP links. Each datagram is parsed on its own (a datagram carries whole frames). Replies go to
//! a table of peers (everyone heard from recently, plus the fixed destination of `udpout`), not to
//! a single last-sender address, so that several GCSs on one port all see the vehicle.

use super::{Inbound, LinkCounters, LinkId, Outbound};
use crate::wire::FrameParser;
use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::net::UdpSocket;
use tokio::sync::mpsc;

/// A peer that has not sent anything for this long is dropped from the table.
const PEER_EXPIRY: Duration = Duration::from_secs(30);

async fn run(id: LinkId, sock: UdpSocket, fixed: Option<SocketAddr>, inbound: mpsc::Sender<Inbound>, mut rx: mpsc::Receiver<Outbound>, counters: Arc<LinkCounters>) {
    let mut peers: HashMap<SocketAddr, Instant> = HashMap::new();
    let mut buf = vec![0u8; 65536];
    loop {
        tokio::select! {
            r = sock.recv_from(&mut buf) => {
                let Ok((n, from)) = r else { continue };
                peers.insert(from, Instant::now());
                let mut parser = FrameParser::new();
                let frames = parser.push(&buf[..n]);
                parser.finish(); // a datagram carries whole frames: what is left was cut off
                counters.add(&Default::default(), parser.stats());
                for frame in frames {
                    if inbound.send(Inbound { link: id, frame }).await.is_err() {
                        return;
                    }
                }
            }
            out = rx.recv() => {
                let Some(bytes) = out else { return };
                let now = Instant::now();
                peers.retain(|_, seen| now.duration_since(*seen) < PEER_EXPIRY);
                if let Some(d) = fixed {
                    if !peers.contains_key(&d) {
                        let _ = sock.send_to(&bytes, d).await;
                    }
                }
                for p in peers.keys() {
                    let _ = sock.send_to(&bytes, p).await;
                }
            }
        }
    }
}

/// `udpout:HOST:PORT`: send to the destination from an ephemeral port.
pub async fn spawn_out(id: LinkId, dest: &str, inbound: mpsc::Sender<Inbound>, rx: mpsc::Receiver<Outbound>, counters: Arc<LinkCounters>) -> std::io::Result<()> {
    let dest: SocketAddr = tokio::net::lookup_host(dest)
        .await?
        .next()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, format!("cannot resolve {dest}")))?;
    let bind: SocketAddr = if dest.is_ipv4() { "0.0.0.0:0".parse().unwrap() } else { "[::]:0".parse().unwrap() };
    let sock = UdpSocket::bind(bind).await?;
    tokio::spawn(run(id, sock, Some(dest), inbound, rx, counters));
    Ok(())
}

/// `udpin:ADDR:PORT`: serve whoever sends to the port. Returns the bound address (port 0: the
/// one the kernel chose).
pub async fn spawn_in(id: LinkId, addr: SocketAddr, inbound: mpsc::Sender<Inbound>, rx: mpsc::Receiver<Outbound>, counters: Arc<LinkCounters>) -> std::io::Result<SocketAddr> {
    let sock = UdpSocket::bind(addr).await?;
    let bound = sock.local_addr()?;
    tokio::spawn(run(id, sock, None, inbound, rx, counters));
    Ok(bound)
}
