//! The real `sim-plant` binary over a serial line (a socat pseudo-terminal pair at 921600 baud)
//! and over UDP, in lockstep, against the embedded plant; garbage on the line is survived.

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::UdpSocket;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::*;

/// `socat -d -d pty,raw,echo=0 pty,raw,echo=0`; killed on drop.
struct PtyPair {
    child: Child,
    a: String,
    b: String,
}

impl PtyPair {
    fn start() -> Option<PtyPair> {
        let mut child = match Command::new("socat")
            .args(["-d", "-d", "pty,raw,echo=0", "pty,raw,echo=0"])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
        {
            Ok(c) => c,
            Err(e) => {
                eprintln!("SKIPPED serial lockstep test: socat not available ({e}); install it with `apt-get install -y socat`");
                return None;
            }
        };
        let mut names = Vec::new();
        let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
        while names.len() < 2 {
            let line = lines.next().expect("socat output").unwrap();
            if let Some(i) = line.find("PTY is ") {
                names.push(line[i + 7..].trim().to_string());
            }
        }
        // Keep draining socat's stderr so that it never blocks on a full pipe.
        std::thread::spawn(move || for _ in lines {});
        Some(PtyPair { child, a: names[0].clone(), b: names[1].clone() })
    }
}

impl Drop for PtyPair {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[test]
fn serial_lockstep_equals_the_embedded_plant_and_survives_garbage() {
    let Some(pty) = PtyPair::start() else { return };
    let server = Server::start(&["--serial", &format!("{}:921600", pty.a), "--speedup", "0", "--seed", "11", "--stats-period", "0"]);
    let port = serialport::new(&pty.b, 921_600).timeout(Duration::from_millis(20)).open().expect("open pty");
    let mut d = Daemon::new(port);
    let mut r = Reference::new(11);
    let trim = trim_col();
    // Line noise (no valid frame) before every 50th reply, and a truncated frame.
    let noise: Vec<u8> = (0..500u32).map(|i| (i.wrapping_mul(2_246_822_519) >> 11) as u8).collect();
    let start = Instant::now();
    let (gps, max_alt_mm) = fly(&mut d, &mut r, 1, 500, trim, |k, d| {
        if k % 50 == 0 {
            d.io.write_all(&noise).unwrap();
            d.io.write_all(&[0xFD, 0x28, 0x00, 0x00, 0x01, 0xFF, 0x01, 0x5D]).unwrap();
        }
    });
    let secs = start.elapsed().as_secs_f64();
    eprintln!("lockstep over serial pty: 500 frames in {secs:.3} s = {:.0} frames/s", 500.0 / secs);
    assert!(gps >= 9 && max_alt_mm > 488_000 + 500, "gps {gps}, alt {max_alt_mm}");
    assert_eq!(d.link.stats().frames_accepted, 500);
    // No reply was swallowed by the noise: the plant never had to send a frame again.
    assert_eq!(d.link.stats().duplicates, 0);
    drop(server);
}

/// A connected UDP socket as a byte stream.
struct Udp(UdpSocket);

impl Read for Udp {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.0.recv(buf)
    }
}

impl Write for Udp {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.send(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn udp_lockstep_equals_the_embedded_plant() {
    let server = Server::start(&["--udp", "127.0.0.1:0", "--speedup", "0", "--seed", "5", "--stats-period", "0"]);
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.connect(&server.addr).unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    let mut d = Daemon::new(Udp(sock));
    // The plant learns our address from our first datagram (the link's heartbeat).
    d.poll();
    let mut r = Reference::new(5);
    let (gps, _) = fly(&mut d, &mut r, 1, 500, trim_col(), |_, _| {});
    assert!(gps >= 9);
    assert_eq!(d.link.errors_comm(), 0);
}
