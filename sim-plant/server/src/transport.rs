//! The byte link to the daemon: one TCP connection at a time (a new one replaces the old),
//! UDP to the last sender, or a serial line. Blocking reads with a short timeout.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, UdpSocket};
use std::time::{Duration, Instant};

/// What a read produced.
#[derive(Debug, PartialEq, Eq)]
pub enum Input {
    Data(usize),
    Idle,
    /// A peer (re)connected; the first `usize` bytes of the buffer are already data from it.
    Connected(String, usize),
    Disconnected(String),
}

pub enum Transport {
    Tcp { listener: TcpListener, stream: Option<TcpStream>, timeout: Option<Duration>, last_accept: Instant },
    Udp { socket: UdpSocket, peer: Option<SocketAddr>, timeout: Option<Duration> },
    Serial { path: String, baud: u32, port: Option<Box<dyn serialport::SerialPort>>, timeout: Duration, last_open: Instant },
}

impl Transport {
    pub fn tcp(addr: &str) -> std::io::Result<Self> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        Ok(Transport::Tcp { listener, stream: None, timeout: None, last_accept: Instant::now() })
    }

    pub fn udp(addr: &str) -> std::io::Result<Self> {
        Ok(Transport::Udp { socket: UdpSocket::bind(addr)?, peer: None, timeout: None })
    }

    pub fn serial(path: &str, baud: u32) -> Result<Self, serialport::Error> {
        let port = open_serial(path, baud)?;
        Ok(Transport::Serial { path: path.into(), baud, port: Some(port), timeout: Duration::from_millis(1), last_open: Instant::now() })
    }

    /// Where we are, for the startup line.
    pub fn describe(&self) -> String {
        match self {
            Transport::Tcp { listener, .. } => format!("tcp {}", listener.local_addr().map(|a| a.to_string()).unwrap_or_default()),
            Transport::Udp { socket, .. } => format!("udp {}", socket.local_addr().map(|a| a.to_string()).unwrap_or_default()),
            Transport::Serial { path, baud, .. } => format!("serial {path} at {baud} baud"),
        }
    }

    /// Wait up to `timeout` for bytes (or a connection event).
    pub fn read(&mut self, buf: &mut [u8], timeout: Duration) -> Input {
        let timeout = timeout.max(Duration::from_micros(100));
        match self {
            Transport::Tcp { listener, stream, timeout: set, last_accept } => {
                // Accept when idle, and now and then while connected: a peer that died without
                // closing is replaced by its successor.
                if stream.is_none() || last_accept.elapsed() > Duration::from_millis(100) {
                    *last_accept = Instant::now();
                    if let Ok((s, addr)) = listener.accept() {
                        let ok = s.set_nonblocking(false).and_then(|_| s.set_nodelay(true)).is_ok();
                        if ok {
                            *stream = Some(s);
                            *set = None;
                            return Input::Connected(format!("tcp peer {addr}"), 0);
                        }
                    }
                }
                let Some(s) = stream else {
                    std::thread::sleep(timeout.min(Duration::from_millis(1)));
                    return Input::Idle;
                };
                if *set != Some(timeout) && s.set_read_timeout(Some(timeout)).is_ok() {
                    *set = Some(timeout);
                }
                match s.read(buf) {
                    Ok(0) => {
                        *stream = None;
                        Input::Disconnected("tcp peer closed the connection".into())
                    }
                    Ok(n) => Input::Data(n),
                    Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => Input::Idle,
                    Err(e) => {
                        *stream = None;
                        Input::Disconnected(format!("tcp read: {e}"))
                    }
                }
            }
            Transport::Udp { socket, peer, timeout: set } => {
                if *set != Some(timeout) && socket.set_read_timeout(Some(timeout)).is_ok() {
                    *set = Some(timeout);
                }
                match socket.recv_from(buf) {
                    Ok((n, from)) => {
                        if *peer != Some(from) {
                            *peer = Some(from);
                            return Input::Connected(format!("udp peer {from}"), n);
                        }
                        Input::Data(n)
                    }
                    Err(_) => Input::Idle,
                }
            }
            Transport::Serial { path, baud, port, timeout: set, last_open } => {
                let Some(p) = port else {
                    if last_open.elapsed() > Duration::from_secs(1) {
                        *last_open = Instant::now();
                        if let Ok(p) = open_serial(path, *baud) {
                            *port = Some(p);
                            return Input::Connected(format!("serial {path} reopened"), 0);
                        }
                    }
                    std::thread::sleep(timeout.min(Duration::from_millis(10)));
                    return Input::Idle;
                };
                if *set != timeout && p.set_timeout(timeout).is_ok() {
                    *set = timeout;
                }
                match p.read(buf) {
                    Ok(0) => Input::Idle,
                    Ok(n) => Input::Data(n),
                    Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => Input::Idle,
                    Err(e) => {
                        *port = None;
                        *last_open = Instant::now();
                        Input::Disconnected(format!("serial read: {e}"))
                    }
                }
            }
        }
    }

    /// Send bytes to the peer; dropped when there is none. Errors end the connection.
    pub fn write(&mut self, bytes: &[u8]) -> Option<Input> {
        match self {
            Transport::Tcp { stream, .. } => {
                let s = stream.as_mut()?;
                if let Err(e) = s.write_all(bytes) {
                    *stream = None;
                    return Some(Input::Disconnected(format!("tcp write: {e}")));
                }
                None
            }
            Transport::Udp { socket, peer, .. } => {
                if let Some(p) = peer {
                    let _ = socket.send_to(bytes, *p); // datagrams may be lost: lockstep re-sends
                }
                None
            }
            Transport::Serial { port, last_open, .. } => {
                let p = port.as_mut()?;
                if let Err(e) = p.write_all(bytes) {
                    *port = None;
                    *last_open = Instant::now();
                    return Some(Input::Disconnected(format!("serial write: {e}")));
                }
                None
            }
        }
    }
}

fn open_serial(path: &str, baud: u32) -> Result<Box<dyn serialport::SerialPort>, serialport::Error> {
    serialport::new(path, baud).timeout(Duration::from_millis(1)).open()
}
