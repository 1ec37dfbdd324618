//! akro-fly: fly a QGC WPL mission file in lockstep (plant + flight core, fixed seed) and write
//! a CSV of reference, estimate and truth, and print how the maneuvers were joined (overshoot
//! past each waypoint, hover stops between maneuvers, height climbed back in hover:
//! `akro_lockstep::joins`).
//!
//! Usage: akro-fly MISSION.waypoints [--out trace.csv] [--seed N] [--max-seconds T] [--every N]
//!        [--guide 0|1] [--plant-run N] [--turbulence]
//! `--guide`: AKRO_GUIDE (0 the thesis's open-loop maneuvers, the default; 1 tracked);
//! `--plant-run N`: the plant perturbed ±20 % as run N of the Monte Carlo (`perturbed_params`);
//! `--turbulence`: light Dryden turbulence (W20 = 7.7 m/s).

use akro_lockstep::{wpl, Sim, SimOptions};
use std::process::ExitCode;

fn usage() -> ExitCode {
    eprintln!("usage: akro-fly MISSION.waypoints [--out trace.csv] [--seed N] [--max-seconds T] [--every N] [--guide 0|1] [--plant-run N] [--turbulence]");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut file, mut out, mut seed, mut max_s, mut every) = (None, "akro-fly.csv".to_string(), 1u64, 900.0f64, 1usize);
    let (mut guide, mut plant_run, mut turbulence) = (false, None::<u64>, false);
    let mut i = 0;
    while i < args.len() {
        let val = |i: usize| args.get(i + 1).cloned();
        match args[i].as_str() {
            "--guide" => match val(i).as_deref() {
                Some("0") => guide = false,
                Some("1") => guide = true,
                _ => return usage(),
            },
            "--plant-run" => match val(i).and_then(|v| v.parse().ok()) {
                Some(v) => plant_run = Some(v),
                None => return usage(),
            },
            "--turbulence" => {
                turbulence = true;
                i += 1;
                continue;
            }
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
    opts.core.limits.maneuver_tracking = guide;
    if let Some(run) = plant_run {
        opts.plant_params = akro_lockstep::perturbed_params(run).0;
    }
    if turbulence {
        opts.wind = sim_plant::WindConfig { steady_ned_m_s: [0.0; 3], turbulence: Some(sim_plant::Turbulence { w20_m_s: 7.7 }) };
    }
    let home = opts.core.home;
    let items = match wpl::parse(&text, &home) {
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
    let result = sim.fly_mission(items.clone(), max_s);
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
    let j = akro_lockstep::joins::figures(&sim, &items);
    let past: Vec<String> = j.overshoot_m.iter().zip(&j.back_m).zip(&j.away_m).map(|(((q, m), (_, b)), (_, a))| format!("{q}: {m:.1} / {b:.1} / {a:.1}")).collect();
    let stops: Vec<String> = j.stops.iter().map(|(t, d)| format!("{d:.1} s at {t:.1} s")).collect();
    println!(
        "joins: {} maneuvers; past / past and back / away from each waypoint before reaching it [m] {{{}}}; hover stops between maneuvers {} [{}]; climbed in hover after the first maneuver {:.1} m",
        j.maneuvers,
        past.join(", "),
        j.stops.len(),
        stops.join(", "),
        j.hover_climb_m
    );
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
