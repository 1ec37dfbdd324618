//! akro-fly: fly a QGC WPL mission file in lockstep (plant + flight core, fixed seed) and write
//! a CSV of reference, estimate and truth.
//!
//! Usage: akro-fly MISSION.waypoints [--out trace.csv] [--seed N] [--max-seconds T] [--every N]

use akro_lockstep::{wpl, Sim, SimOptions};
use std::process::ExitCode;

fn usage() -> ExitCode {
    eprintln!("usage: akro-fly MISSION.waypoints [--out trace.csv] [--seed N] [--max-seconds T] [--every N]");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut file, mut out, mut seed, mut max_s, mut every) = (None, "akro-fly.csv".to_string(), 1u64, 900.0f64, 1usize);
    let mut i = 0;
    while i < args.len() {
        let val = |i: usize| args.get(i + 1).cloned();
        match args[i].as_str() {
            "--out" => match val(i) {
                Some(v) => out = v,
                None => return usage(),
            },
            "--seed" => match val(i).and_then(|v| v.parse().ok()) {
                Some(v) => seed = v,
                None => return usage(),
            },
            "--max-seconds" => match val(i).and_then(|v| v.parse().ok()) {
                Some(v) => max_s = v,
                None => return usage(),
            },
            "--every" => match val(i).and_then(|v| v.parse().ok()) {
                Some(v) => every = v,
                None => return usage(),
            },
            "-h" | "--help" => return usage(),
            f if file.is_none() && !f.starts_with("--") => {
                file = Some(f.to_string());
                i += 1;
                continue;
            }
            _ => return usage(),
        }
        i += 2;
    }
    let Some(file) = file else { return usage() };
    let text = match std::fs::read_to_string(&file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("akro-fly: {file}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut opts = SimOptions::new(seed);
    opts.trace_every = every.max(1);
    let items = match wpl::parse(&text, &opts.geo_home()) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("akro-fly: {file}: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut sim = match Sim::with(opts) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("akro-fly: {e}");
            return ExitCode::FAILURE;
        }
    };
    let result = sim.fly_mission(items, max_s);
    // Settle a few seconds in the final hover (or on the ground) so the end state is recorded.
    sim.run_seconds(5.0);
    let write = std::fs::File::create(&out)
        .map(std::io::BufWriter::new)
        .and_then(|w| sim.trace().write_csv(w));
    if let Err(e) = write {
        eprintln!("akro-fly: {out}: {e}");
        return ExitCode::FAILURE;
    }
    for (t, e) in sim.events() {
        eprintln!("{t:8.2} s  {e:?}");
    }
    match result {
        Ok(t) => {
            let f = sim.trace().all().path_figures();
            println!(
                "mission finished at {t:.1} s; path RMS {:.2} m, cross-track RMS {:.2} m; trace: {out}",
                f.path_rms_m, f.xtrack_rms_m
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("akro-fly: {e}; trace: {out}");
            ExitCode::FAILURE
        }
    }
}
