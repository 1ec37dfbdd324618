//! Round-trip latency of the HIL link over TCP loopback against the real `sim-plant` binary in
//! lockstep: daemon-side cycle (reply k written → frame k+1 parsed, i.e. the plant's turnaround
//! including one plant step and two loopback hops), and the plant-side frame → reply latency
//! that sim-plant reports itself. Prints p50/p99 and frames per second.
//! Run: `cargo bench -p sim-plant-server --bench roundtrip`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::net::TcpStream;
use std::time::{Duration, Instant};

use common::*;

fn pct(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn main() {
    const WARMUP: u64 = 500;
    const N: u64 = 20_000;
    let total_s = ((WARMUP + N + 1) as f64 * DT_S).to_string();
    let server = Server::start(&["--tcp", "127.0.0.1:0", "--speedup", "0", "--seed", "1", "--stats-period", "0", "--duration", &total_s]);
    let s = TcpStream::connect(&server.addr).unwrap();
    s.set_nodelay(true).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    let mut d = Daemon::new(s);
    let trim = trim_col();
    let mut cycles_us = Vec::with_capacity(N as usize);
    let mut t_start = Instant::now();
    for k in 1..=WARMUP + N {
        let sent = Instant::now();
        let _ = d.next();
        if k > WARMUP + 1 {
            cycles_us.push(sent.elapsed().as_secs_f64() * 1e6);
        }
        if k == WARMUP + 1 {
            t_start = Instant::now();
        }
        d.reply(&cmd(k, trim));
    }
    let secs = t_start.elapsed().as_secs_f64();
    cycles_us.sort_by(f64::total_cmp);
    println!(
        "roundtrip/tcp_loopback_lockstep: {} frames in {secs:.3} s = {:.0} frames/s ({:.0}x real time at 50 Hz)",
        N - 1,
        (N - 1) as f64 / secs,
        (N - 1) as f64 / secs * DT_S
    );
    println!(
        "roundtrip/daemon_side reply->next frame [us]: p50 {:.1}  p99 {:.1}  max {:.1}",
        pct(&cycles_us, 0.5),
        pct(&cycles_us, 0.99),
        cycles_us.last().unwrap()
    );
    // sim-plant's own figure (frame sent → its reply received) from its final stats line.
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        if let Ok(line) = server.stderr.recv_timeout(Duration::from_millis(200)) {
            if line.contains(": done:") {
                let lat = line.split("latency_us").nth(1).unwrap_or("").trim();
                println!("roundtrip/plant_side frame->reply [us]: {lat}");
                break;
            }
        }
    }
}
