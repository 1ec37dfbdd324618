//! Test harness: the real `sim-plant` binary, a daemon stand-in built on `HilBoardLink`, and the
//! embedded reference plant the received frames must equal bit for bit.
#![allow(dead_code)]

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use akro_frames::{ActuatorCmd, SensorFrame};
use akro_hil::codec::encode_truth;
use akro_hil::mavlink::dialects::common::{MavMessage, HIL_STATE_QUATERNION_DATA};
use akro_hil::{BoardEvent, BoardLinkConfig, HilBoardLink, StreamParser};
use akro_params::HeliParams;
use sim_plant::{Plant, SimConfig};

pub const DT_S: f64 = 0.02;

/// The `sim-plant` process; killed on drop.
pub struct Server {
    child: Child,
    pub addr: String,
    pub stderr: mpsc::Receiver<String>,
}

impl Server {
    /// Start with `args`; waits for the "listening on KIND ADDR" line and returns ADDR.
    pub fn start(args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sim-plant"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start sim-plant");
        let (tx, rx) = mpsc::channel();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let line = rx.recv_timeout(Duration::from_secs(20)).expect("sim-plant startup line");
        assert!(line.contains("listening on"), "{line}");
        let addr = line.split_whitespace().nth(4).unwrap().to_string();
        Server { child, addr, stderr: rx }
    }

    /// stderr lines so far.
    pub fn drain_stderr(&self) -> Vec<String> {
        self.stderr.try_iter().collect()
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A daemon stand-in: frames come out of the real board link, truth out of a raw parser.
pub struct Daemon<S: Read + Write> {
    pub io: S,
    pub link: HilBoardLink,
    raw: StreamParser,
    frames: std::collections::VecDeque<SensorFrame>,
    truths: std::collections::VecDeque<HIL_STATE_QUATERNION_DATA>,
    t0: Instant,
    pub events: Vec<BoardEvent>,
}

impl<S: Read + Write> Daemon<S> {
    pub fn new(io: S) -> Self {
        Self {
            io,
            link: HilBoardLink::new(BoardLinkConfig::default()),
            raw: StreamParser::new(),
            frames: Default::default(),
            truths: Default::default(),
            t0: Instant::now(),
            events: Vec::new(),
        }
    }

    fn now(&self) -> u64 {
        self.t0.elapsed().as_micros() as u64
    }

    /// Send what the link wants sent (heartbeats).
    pub fn poll(&mut self) {
        for e in self.link.poll(self.now()) {
            if let BoardEvent::Send(b) = e {
                self.io.write_all(&b).unwrap();
            }
        }
    }

    /// The next frame and the truth of the same instant.
    pub fn next(&mut self) -> (SensorFrame, HIL_STATE_QUATERNION_DATA) {
        let deadline = Instant::now() + Duration::from_secs(10);
        let mut buf = [0u8; 4096];
        loop {
            if let (Some(f), Some(t)) = (self.frames.front(), self.truths.front()) {
                assert_eq!(f.time_us, t.time_usec, "truth goes with its frame");
                return (self.frames.pop_front().unwrap(), self.truths.pop_front().unwrap());
            }
            assert!(Instant::now() < deadline, "no frame from sim-plant for 10 s");
            let n = match self.io.read(&mut buf) {
                Ok(0) => panic!("sim-plant closed the link"),
                Ok(n) => n,
                Err(e) if matches!(e.kind(), std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut) => {
                    self.poll();
                    continue;
                }
                Err(e) => panic!("read: {e}"),
            };
            let now = self.now();
            for e in self.link.on_bytes(now, &buf[..n]) {
                match e {
                    BoardEvent::Frame(f) => self.frames.push_back(f),
                    BoardEvent::Send(b) => self.io.write_all(&b).unwrap(),
                    other => self.events.push(other),
                }
            }
            for (_, m) in self.raw.push(&buf[..n]) {
                if let MavMessage::HIL_STATE_QUATERNION(t) = m {
                    self.truths.push_back(t);
                }
            }
        }
    }

    pub fn reply(&mut self, cmd: &ActuatorCmd) {
        let b = self.link.reply(self.now(), cmd, true).unwrap();
        self.io.write_all(&b).unwrap();
    }
}

/// The embedded path: the same plant, stepped in-process.
pub struct Reference {
    pub plant: Plant,
}

impl Reference {
    pub fn new(seed: u64) -> Self {
        Self::with_config(SimConfig { seed, ..Default::default() })
    }
    pub fn with_config(cfg: SimConfig) -> Self {
        Self { plant: Plant::new(&HeliParams::akroheli(), cfg).unwrap() }
    }
    pub fn step(&mut self, cmd: &ActuatorCmd) -> (SensorFrame, HIL_STATE_QUATERNION_DATA) {
        let f = self.plant.step(cmd, DT_S).unwrap();
        (f, encode_truth(&self.plant.truth()).unwrap())
    }
}

/// Hover trim collective of the default plant.
pub fn trim_col() -> f32 {
    Reference::new(1).plant.hover_trim(false).unwrap().cmd.d_col
}

/// The fixed actuator sequence: the reply to frame k (k ≥ 1). Collective ramps to 4 % above
/// hover trim in 3 s (lift-off, a climb), pedal sine; after 4 s in the air small cyclic sines
/// (open loop: any larger cyclic tips the helicopter over).
pub fn cmd(k: u64, trim: f32) -> ActuatorCmd {
    let t = k as f32 * DT_S as f32;
    let cyc = if t > 4.0 { 0.002 } else { 0.0 };
    ActuatorCmd {
        d_lat: cyc * (0.7 * t).sin(),
        d_lon: cyc * (0.4 * t).sin(),
        d_col: (trim + 0.04) * (t / 3.0).min(1.0),
        d_yaw: cyc * (0.25 * t).sin(),
        motor: None,
    }
}

/// Debug text of floats is their shortest round-trip form: equal text ⇔ equal bits.
pub fn same_bits<T: std::fmt::Debug>(a: &T, b: &T) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Fly `n` frames in lockstep against the reference; returns the number of frames with a GPS
/// fix and the highest truth altitude [mm]. `before_reply(k, daemon)` runs before answering frame k.
pub fn fly<S: Read + Write>(
    d: &mut Daemon<S>,
    r: &mut Reference,
    first_k: u64,
    n: u64,
    trim: f32,
    mut before_reply: impl FnMut(u64, &mut Daemon<S>),
) -> (u64, i32) {
    let mut gps = 0;
    let mut max_alt_mm = i32::MIN;
    for k in first_k..first_k + n {
        let (f, t) = d.next();
        let (rf, rt) = r.step(&if k == 1 { ActuatorCmd::POWER_UP } else { cmd(k - 1, trim) });
        assert!(same_bits(&f, &rf), "frame {k} differs:\n hil {f:?}\n emb {rf:?}");
        assert!(same_bits(&t, &rt), "truth {k} differs:\n hil {t:?}\n emb {rt:?}");
        gps += f.gps.is_some() as u64;
        before_reply(k, d);
        d.reply(&cmd(k, trim));
        max_alt_mm = max_alt_mm.max(t.alt);
    }
    (gps, max_alt_mm)
}
