//! Serial link (`serial:PATH:BAUD`): the port is blocking, so it gets two plain threads (reader,
//! writer) bridged to the async channels.

use super::{Inbound, LinkId, Outbound};
use crate::wire::FrameParser;
use std::io::{Read, Write};
use std::time::Duration;
use tokio::sync::mpsc;

pub fn spawn(id: LinkId, path: &str, baud: u32, inbound: mpsc::Sender<Inbound>, mut rx: mpsc::Receiver<Outbound>) -> std::io::Result<()> {
    let port = serialport::new(path, baud)
        .timeout(Duration::from_millis(50))
        .open()
        .map_err(|e| std::io::Error::other(format!("serial {path}: {e}")))?;
    let mut reader = port.try_clone().map_err(|e| std::io::Error::other(format!("serial {path}: {e}")))?;
    let mut writer = port;
    std::thread::spawn(move || {
        let mut parser = FrameParser::new();
        let mut buf = [0u8; 1024];
        loop {
            match reader.read(&mut buf) {
                Ok(0) => continue,
                Ok(n) => {
                    for frame in parser.push(&buf[..n]) {
                        if inbound.blocking_send(Inbound { link: id, frame }).is_err() {
                            return;
                        }
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                    if inbound.is_closed() {
                        return;
                    }
                }
                Err(_) => return,
            }
        }
    });
    std::thread::spawn(move || {
        while let Some(bytes) = rx.blocking_recv() {
            if writer.write_all(&bytes).is_err() {
                return;
            }
        }
    });
    Ok(())
}
