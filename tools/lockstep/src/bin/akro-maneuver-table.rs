//! akro-maneuver-table: each aerobatic maneuver (loop, aileron roll entered at 22 and 29 m/s,
//! hammerhead both ways, flip in place both ways, funnel) flown over N runs of ±20 % plants (`perturbed_params`) in light
//! turbulence (Dryden W20 = 7.7 m/s), with the thesis's open-loop maneuvers (AKRO_GUIDE 0) and
//! with the reference tracked through the maneuver (AKRO_GUIDE 1), side by side. Prints one
//! Markdown table (docs/akrod.md "Maneuver tracking figures"): per maneuver and mode the worst
//! over the runs of the path deviation from R* inside the maneuver (RMS, max), the height lost
//! beyond the plan, the exit attitude error, the largest servo step per tick, the lowest point
//! and the completion count (worst over the runs), and how many runs meet the figures
//! (path deviation RMS ≤ 2 m, max ≤ 5 m, loss ≤ 3 m, exit attitude error ≤ 0.1 rad, step ≤ 0.2).
//!
//! Usage: akro-maneuver-table [--runs N] [--calm] [--nominal] [--mode 0|1|both] [--only NAME]

use akro_lockstep::maneuver::{fly, options, McArgs, Worst, CASES};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut mc = McArgs::new(50);
    let mut only: Option<String> = None;
    let mut i = 0;
    let usage = || {
        eprintln!("usage: akro-maneuver-table [--runs N] [--calm] [--nominal] [--mode 0|1|both] [--only NAME]");
        ExitCode::from(2)
    };
    while i < args.len() {
        match mc.take(&args, i) {
            Some(Ok(n)) => i += n,
            Some(Err(())) => return usage(),
            None => match (args[i].as_str(), args.get(i + 1)) {
                ("--only", Some(n)) => {
                    only = Some(n.to_string());
                    i += 2;
                }
                _ => return usage(),
            },
        }
    }
    let McArgs { runs, modes, turbulence, perturb } = mc.clone();
    println!("{}", mc.describe());
    println!("| maneuver | AKRO_GUIDE | completed | path dev. RMS [m] | path dev. max [m] | height lost beyond plan [m] | exit att. err. [rad] | servo step max | lowest [m AGL] (entry) | overshoot past last WP [m] | runs within issue 16's figures |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for case in CASES.iter().filter(|c| only.as_ref().is_none_or(|o| c.name.contains(o.as_str()))) {
        for &tracking in &modes {
            let mut w = Worst::new();
            let mut fails = Vec::new();
            for run in 0..runs {
                let r = fly(case, options(run, perturb, turbulence, tracking));
                if let Err(e) = &r {
                    fails.push(format!("run {run}: {e}"));
                }
                w.add(&r);
            }
            println!(
                "| {} | {} | {}/{} | {:.2} | {:.2} | {:.1} | {:.3} | {:.3} | {:.1} ({:.0}) | {:.0} | {} |",
                case.name,
                tracking as u8,
                w.completed,
                w.runs,
                w.path_rms_m,
                w.path_max_m,
                w.loss_beyond_plan_m,
                w.exit_att_err_rad,
                w.max_servo_step,
                w.lowest_agl_m,
                case.alt_m,
                w.overshoot_m,
                w.within
            );
            eprintln!("  {} AKRO_GUIDE {}: largest path deviation in run {}", case.name, tracking as u8, w.worst_path_run);
            for f in fails {
                eprintln!("  {}: {f}", case.name);
            }
        }
    }
    ExitCode::SUCCESS
}
