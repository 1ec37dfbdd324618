//! TCP links: `tcpin` serves any number of clients (each with its own frame parser), `tcpout`
//! connects to a server and reconnects every second while it is away.

use super::{Inbound, LinkCounters, LinkId, Outbound};
use crate::wire::FrameParser;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{broadcast, mpsc};

/// Per-client fan-out depth; a client that lags this far behind loses frames (telemetry).
const CLIENT_QUEUE: usize = 4096;

async fn serve_stream(id: LinkId, stream: TcpStream, inbound: mpsc::Sender<Inbound>, mut out: broadcast::Receiver<Outbound>, counters: Arc<LinkCounters>) {
    let _ = stream.set_nodelay(true);
    let (mut rd, mut wr) = stream.into_split();
    let mut parser = FrameParser::new();
    let mut buf = vec![0u8; 8192];
    loop {
        tokio::select! {
            r = rd.read(&mut buf) => {
                match r {
                    Ok(0) | Err(_) => return,
                    Ok(n) => {
                        let before = *parser.stats();
                        let frames = parser.push(&buf[..n]);
                        counters.add(&before, parser.stats());
                        for frame in frames {
                            if inbound.send(Inbound { link: id, frame }).await.is_err() {
                                return;
                            }
                        }
                    }
                }
            }
            o = out.recv() => {
                match o {
                    Ok(bytes) => if wr.write_all(&bytes).await.is_err() { return },
                    Err(broadcast::error::RecvError::Lagged(_)) => continue,
                    Err(broadcast::error::RecvError::Closed) => return,
                }
            }
        }
    }
}

/// Forward the link's outbound queue to every connected client.
fn fan_out(mut rx: mpsc::Receiver<Outbound>) -> broadcast::Sender<Outbound> {
    let (btx, _) = broadcast::channel::<Outbound>(CLIENT_QUEUE);
    let b = btx.clone();
    tokio::spawn(async move {
        while let Some(bytes) = rx.recv().await {
            let _ = b.send(bytes); // no client connected: dropped
        }
    });
    btx
}

/// `tcpin:ADDR:PORT`: serve every client that connects. Returns the bound address (port 0: the
/// one the kernel chose).
pub async fn spawn_in(id: LinkId, addr: SocketAddr, inbound: mpsc::Sender<Inbound>, rx: mpsc::Receiver<Outbound>, counters: Arc<LinkCounters>) -> std::io::Result<SocketAddr> {
    let listener = TcpListener::bind(addr).await?;
    let bound = listener.local_addr()?;
    let btx = fan_out(rx);
    tokio::spawn(async move {
        loop {
            let Ok((stream, _)) = listener.accept().await else { continue };
            tokio::spawn(serve_stream(id, stream, inbound.clone(), btx.subscribe(), counters.clone()));
        }
    });
    Ok(bound)
}

pub fn spawn_out(id: LinkId, dest: String, inbound: mpsc::Sender<Inbound>, rx: mpsc::Receiver<Outbound>, counters: Arc<LinkCounters>) {
    let btx = Arc::new(fan_out(rx));
    tokio::spawn(async move {
        loop {
            if let Ok(stream) = TcpStream::connect(&dest).await {
                serve_stream(id, stream, inbound.clone(), btx.subscribe(), counters.clone()).await;
            }
            if inbound.is_closed() {
                return;
            }
            tokio::time::sleep(Duration::from_secs(1)).await;
        }
    });
}
