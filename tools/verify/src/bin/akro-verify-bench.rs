//! Benchmark (not a timed test): a campaign of the demo show (`akro_traj::demo::show_mission`)
//! with ±20 % plants and light turbulence, on 1 thread and on every thread in the same run;
//! prints runs/s of each and their ratio (issue 19: ≥ 1.8× on 2 cores).
//!
//! Usage: akro-verify-bench [RUNS (all threads), default 50] [SINGLE (1 thread), default RUNS/5 ≥ 4] [--mission SPEC]

use akro_verify::{run_campaign, stats, Distribution, Mission, TurbulenceLevel};

/// CPU time of this process so far (user + system) [s], from /proc/self/stat (Linux; None
/// elsewhere). On a machine shared with other work the wall-time ratio measures the sharing
/// too; CPU seconds per run tell whether the pool itself loses anything.
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (in parentheses, which may hold spaces): utime is the 12th, stime the 13th.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg").map_or("?".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut spec = "@demo-show".to_string();
    if let Some(i) = args.iter().position(|a| a == "--mission") {
        spec = args.get(i + 1).cloned().expect("--mission SPEC");
        args.drain(i..i + 2);
    }
    let runs: u64 = args.first().map_or(50, |v| v.parse().expect("RUNS: a number"));
    let single: u64 = args.get(1).map_or((runs / 5).max(4), |v| v.parse().expect("SINGLE: a number"));
    let mission = Mission::load(&spec).expect("mission");
    let d = Distribution { plant_spread: 0.2, turbulence: TurbulenceLevel::Light, ..Default::default() };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    // The single-thread reference over its own seeds (the first ones), then the campaign.
    let seeds1: Vec<u64> = (0..single).collect();
    let (load0, c0) = (loadavg(), cpu_s());
    let w1 = run_campaign(&mission, &d, &seeds1, 1, |_| {}).expect("pool");
    let c1 = cpu_s();
    let seeds: Vec<u64> = (0..runs).collect();
    let mut records = Vec::new();
    let wn = run_campaign(&mission, &d, &seeds, threads, |f| records.push(f.record)).expect("pool");
    let (c2, load1) = (cpu_s(), loadavg());
    records.sort_by_key(|r| r.seed);
    let (r1, rn) = (single as f64 / w1, runs as f64 / wn);
    println!("{spec}, ±20 % plants, light turbulence:");
    println!("  1 thread: {single} runs in {w1:.1} s, {r1:.3} runs/s");
    println!("  {threads} threads: {runs} runs in {wn:.1} s, {rn:.3} runs/s");
    println!("  ratio {:.2}x (load average before {load0}, after {load1})", rn / r1);
    if let (Some(c0), Some(c1), Some(c2)) = (c0, c1, c2) {
        let (p1, pn) = ((c1 - c0) / single as f64, (c2 - c1) / runs as f64);
        println!("  CPU per run: {p1:.3} s on 1 thread, {pn:.3} s on {threads}; {:.2} of the {threads} cores were ours in the parallel part", (c2 - c1) / wn);
    }
    print!("{}", stats::summary(&records, d.floor_m));
    for r in records.iter().filter(|r| !r.ok) {
        println!("  FAIL seed {}: {}", r.seed, r.reason.as_deref().unwrap_or(""));
    }
}
