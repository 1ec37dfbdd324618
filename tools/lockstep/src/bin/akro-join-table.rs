//! akro-join-table: issue 16's show in line (`joins::loop_roll_hammerhead_350`: loop → aileron
//! roll → hammerhead, each at the waypoint before it, 350 m legs) flown over N runs of ±20 %
//! plants (`perturbed_params`, seeds 1000 + run) in light turbulence (Dryden W20 = 7.7 m/s), with
//! the thesis's open-loop maneuvers (AKRO_GUIDE 0) and with the reference tracked (AKRO_GUIDE 1).
//! Prints one Markdown table (docs/akrod.md "Maneuver tracking figures", shows in line): per mode
//! the runs completed, the hover stops between the first maneuver and the last (count over all
//! runs, longest), the most climbed back in hover, the farthest past a waypoint, past one and back,
//! and away from one before reaching it, the lowest point and the mission time (worst over the
//! runs).
//!
//! Usage: akro-join-table [--runs N] [--alt M] [--calm] [--nominal] [--mode 0|1|both]

use akro_lockstep::joins::fly_in_line;
use akro_lockstep::maneuver::{options, McArgs};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut mc = McArgs::new(20);
    let mut alt_m = 110.0f64;
    let usage = || {
        eprintln!("usage: akro-join-table [--runs N] [--alt M] [--calm] [--nominal] [--mode 0|1|both]");
        ExitCode::from(2)
    };
    let mut i = 0;
    while i < args.len() {
        match mc.take(&args, i) {
            Some(Ok(n)) => i += n,
            Some(Err(())) => return usage(),
            None => match (args[i].as_str(), args.get(i + 1).and_then(|a| a.parse::<f64>().ok())) {
                ("--alt", Some(a)) if a > 0.0 => {
                    alt_m = a;
                    i += 2;
                }
                _ => return usage(),
            },
        }
    }
    let McArgs { runs, modes, turbulence, perturb } = mc.clone();
    println!("loop → roll → hammerhead, 350 m legs, {alt_m} m; {}", mc.describe());
    println!("| AKRO_GUIDE | completed | hover stops between maneuvers (longest [s]) | climbed in hover [m] | past a waypoint [m] | past and back [m] | away from a waypoint [m] | lowest [m AGL] | mission [s] |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for &tracking in &modes {
        let (mut done, mut stops, mut longest, mut climb, mut past, mut back, mut away, mut low, mut t_max) = (0, 0, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, f64::INFINITY, 0.0f64);
        for run in 0..runs {
            match fly_in_line(alt_m, options(run, perturb, turbulence, tracking)) {
                Ok(r) => {
                    done += 1;
                    let j = &r.joins;
                    stops += j.stops.len();
                    longest = j.stops.iter().map(|s| s.1).fold(longest, f64::max);
                    climb = climb.max(j.hover_climb_m);
                    past = past.max(j.worst_overshoot_m());
                    back = back.max(j.worst_back_m());
                    away = away.max(j.worst_away_m());
                    low = low.min(r.lowest_agl_m);
                    t_max = t_max.max(r.finished_s);
                    eprintln!(
                        "  AKRO_GUIDE {} run {run}: {} stops, climbed in hover {:.1} m, past {:.1} m, back {:.1} m, away {:.1} m, lowest {:.1} m, finished {:.1} s",
                        tracking as u8,
                        j.stops.len(),
                        j.hover_climb_m,
                        j.worst_overshoot_m(),
                        j.worst_back_m(),
                        j.worst_away_m(),
                        r.lowest_agl_m,
                        r.finished_s
                    );
                }
                Err(e) => eprintln!("  AKRO_GUIDE {} run {run}: {e}", tracking as u8),
            }
        }
        println!("| {} | {done}/{runs} | {stops} ({longest:.1}) | {climb:.1} | {past:.1} | {back:.1} | {away:.1} | {low:.1} | {t_max:.0} |", tracking as u8);
    }
    ExitCode::SUCCESS
}
