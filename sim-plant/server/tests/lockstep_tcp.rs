//! The real `sim-plant` binary over TCP loopback, in lockstep, against the embedded plant.

mod common;

use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};

use common::*;

fn connect(addr: &str) -> TcpStream {
    let s = TcpStream::connect(addr).unwrap();
    s.set_nodelay(true).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    s
}

#[test]
fn thirty_seconds_in_lockstep_equal_the_embedded_plant_bit_for_bit() {
    let server = Server::start(&["--tcp", "127.0.0.1:0", "--speedup", "0", "--seed", "7", "--stats-period", "0"]);
    let mut d = Daemon::new(connect(&server.addr));
    let mut r = Reference::new(7);
    let trim = trim_col();
    let start = Instant::now();
    let (gps, max_alt_mm) = fly(&mut d, &mut r, 1, 1500, trim, |_, _| {});
    let secs = start.elapsed().as_secs_f64();
    let rate = 1500.0 / secs;
    eprintln!("lockstep over TCP: 1500 frames (30 s simulated) in {secs:.3} s = {rate:.0} frames/s = {:.0}x real time", rate / 50.0);
    // The flight is not trivial: lifted off, GPS fixes came through the link.
    assert!(max_alt_mm > 488_000 + 2_000, "climbed: max alt {max_alt_mm} mm");
    assert!(gps >= 29, "{gps} fixes");
    assert!(d.events.contains(&akro_hil::BoardEvent::PlantReset), "first frame carries RESET");
    assert_eq!(d.link.stats().frames_accepted, 1500);
    assert_eq!(d.link.errors_comm(), 0);
    // A shared 2-core machine: ask for 20× here; the figure is reported above and by the bench.
    assert!(rate > 1000.0, "{rate:.0} frames/s");
}

#[test]
fn reconnection_continues_the_plant_and_garbage_is_survived() {
    let server = Server::start(&["--tcp", "127.0.0.1:0", "--speedup", "0", "--seed", "3", "--stats-period", "0"]);
    let mut r = Reference::new(3);
    let trim = trim_col();
    let mut d = Daemon::new(connect(&server.addr));
    // Garbage (no valid frames) before every 20th reply.
    let noise: Vec<u8> = (0..3000u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8).collect();
    fly(&mut d, &mut r, 1, 200, trim, |k, d| {
        if k % 20 == 0 {
            d.io.write_all(&noise).unwrap();
        }
    });
    // Frame 201 arrives, then the daemon vanishes without answering it.
    let _ = d.next();
    drop(d);
    // A new daemon connects: frame 201 is sent again and the flight continues where it was.
    let mut d = Daemon::new(connect(&server.addr));
    let (f, t) = d.next();
    let (rf, rt) = r.step(&cmd(200, trim));
    assert!(same_bits(&f, &rf) && same_bits(&t, &rt), "re-sent frame 201 equals the embedded one");
    d.reply(&cmd(201, trim));
    fly(&mut d, &mut r, 202, 100, trim, |_, _| {});
    assert_eq!(d.link.stats().duplicates, 0, "no reply lost to the noise");
    std::thread::sleep(Duration::from_millis(50));
    let log = server.drain_stderr().join("\n");
    assert_eq!(log.matches("sim-plant: connected: tcp peer").count(), 2, "{log}");
    assert!(log.contains("disconnected"), "{log}");
}

#[test]
fn free_running_plant_steps_at_real_time_times_speedup_holding_the_last_command() {
    let server = Server::start(&["--tcp", "127.0.0.1:0", "--free-run", "--speedup", "5", "--seed", "2", "--stats-period", "0.3"]);
    let mut d = Daemon::new(connect(&server.addr));
    let (first, _) = d.next();
    let wall = Instant::now();
    let mut last = first;
    let mut n = 0;
    // Answer only every 10th frame: the plant keeps stepping without waiting.
    while wall.elapsed() < Duration::from_millis(800) {
        let (f, _) = d.next();
        n += 1;
        if n % 10 == 0 {
            d.reply(&akro_frames::ActuatorCmd::default());
        }
        last = f;
    }
    let ratio = (last.time_us - first.time_us) as f64 * 1e-6 / wall.elapsed().as_secs_f64();
    eprintln!("free-run: {n} frames, simulated/wall = {ratio:.2} (speedup 5)");
    assert!((3.5..=6.0).contains(&ratio), "simulated/wall {ratio}");
    std::thread::sleep(Duration::from_millis(400));
    let log = server.drain_stderr().join("\n");
    let gaps: u64 = log.lines().filter_map(|l| l.split("gaps=").nth(1)).filter_map(|g| g.split_whitespace().next()?.parse().ok()).max().unwrap_or(0);
    assert!(gaps as f64 >= 0.8 * n as f64, "gaps {gaps} of {n} frames flagged:\n{log}");
}
