//! akro-autorotation-table: issue 20's acceptance campaign. An engine failure in a 100 m AGL
//! hover and in a 10 m/s cruise at 60 m AGL (`akro_lockstep::autorotation`), and in hovers at
//! 40, 20, 10 and 5 m AGL (below the height a glide needs), each over N runs of
//! ±20 % plants (`perturbed_params(run)`) in light turbulence (Dryden W20 = 7.7 m/s), seeds
//! 1000 + run. Prints one Markdown table (docs/akrod.md "Autorotation"): per case the worst and
//! the median over the runs, and how many runs meet the figures (touchdown ≤ 1.0 m/s
//! vertical, ≤ 2 m/s horizontal, upright; rotor ≥ 85 % and ≤ 110 % through the glide).
//!
//! Usage: akro-autorotation-table [--runs N] [--calm] [--nominal] [--each] (--each: every run's
//! figures on stderr)

use akro_lockstep::autorotation::{cruise_case, hover_at_case, hover_case, rally_case, turnback_case, ArFigures};
use akro_lockstep::{perturbed_params, SimOptions};
use sim_plant::{Turbulence, WindConfig};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut runs, mut turbulence, mut perturb, mut each) = (50u64, true, true, false);
    let mut i = 0;
    while i < args.len() {
        match (args[i].as_str(), args.get(i + 1).and_then(|v| v.parse::<u64>().ok())) {
            ("--runs", Some(n)) if n >= 1 => {
                runs = n;
                i += 1;
            }
            ("--calm", _) => turbulence = false,
            ("--nominal", _) => perturb = false,
            ("--each", _) => each = true,
            _ => {
                eprintln!("usage: akro-autorotation-table [--runs N] [--calm] [--nominal] [--each]");
                return ExitCode::from(2);
            }
        }
        i += 1;
    }
    println!("| case | runs down and disarmed | within the issue's figures | touchdown vertical worst / median [m/s] | horizontal worst / median [m/s] | tilt worst [deg] | rotor in the glide lowest / highest [%] | rotor lowest before the flare (entry, glide) [%] | rotor lowest to the disarm [%] | detected worst [s] | flare height median [m] | landing error median / worst [m] |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    // Below the height a glide needs: how low a failure is survivable.
    let cases: [(&str, fn(SimOptions) -> Result<ArFigures, akro_lockstep::SimError>); 8] = [
        ("hover 100 m AGL", hover_case),
        ("cruise 10 m/s, 60 m AGL", cruise_case),
        ("cruise 10 m/s, 100 m AGL, home 60 m behind", turnback_case),
        ("hover 100 m AGL, rally point 70 m away", rally_case),
        ("hover 40 m AGL", |o| hover_at_case(o, 40.0)),
        ("hover 20 m AGL", |o| hover_at_case(o, 20.0)),
        ("hover 10 m AGL", |o| hover_at_case(o, 10.0)),
        ("hover 5 m AGL", |o| hover_at_case(o, 5.0)),
    ];
    for (name, case) in cases {
        let mut f: Vec<ArFigures> = Vec::new();
        let mut failed = Vec::new();
        for run in 0..runs {
            let mut o = SimOptions::new(1000 + run);
            o.trace_every = 0;
            if perturb {
                o.plant_params = perturbed_params(run).0;
            }
            if turbulence {
                o.wind = WindConfig { steady_ned_m_s: [0.0; 3], turbulence: Some(Turbulence { w20_m_s: 7.7 }) };
            }
            match case(o) {
                Ok(x) => {
                    if each {
                        eprintln!("{name} run {run}: {x:?}");
                    }
                    f.push(x)
                }
                Err(e) => failed.push(format!("run {run}: {e}")),
            }
        }
        let ok = |x: &ArFigures| {
            x.disarmed
                && x.touchdown_vz_m_s <= 1.0
                && x.touchdown_vh_m_s <= 2.0
                && x.touchdown_tilt_deg < 15.0
                && (x.glide_n_min.is_nan() || (x.glide_n_min >= 0.85 && x.glide_n_max <= 1.1))
        };
        let col = |g: fn(&ArFigures) -> f64| -> Vec<f64> {
            let mut v: Vec<f64> = f.iter().map(g).filter(|x| x.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            v
        };
        let worst = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
        let least = |v: &[f64]| v.first().copied().unwrap_or(f64::NAN);
        let median = |v: &[f64]| if v.is_empty() { f64::NAN } else { v[v.len() / 2] };
        let (vz, vh, tilt) = (col(|x| x.touchdown_vz_m_s), col(|x| x.touchdown_vh_m_s), col(|x| x.touchdown_tilt_deg));
        let (gmin, gmax, nmin) = (col(|x| x.glide_n_min), col(|x| x.glide_n_max), col(|x| x.n_min));
        let pre = col(|x| if x.glide_n_min.is_nan() { x.entry_n_min } else { x.entry_n_min.min(x.glide_n_min) });
        let (det, flare, err) = (col(|x| x.detected_after_s), col(|x| x.flare_height_m), col(|x| x.landing_error_m));
        let down = f.iter().filter(|x| x.disarmed).count();
        println!(
            "| {name} | {down}/{runs} | {}/{runs} | {:.2} / {:.2} | {:.2} / {:.2} | {:.1} | {:.1} / {:.1} | {:.1} | {:.1} | {:.2} | {:.1} | {:.0} / {:.0} |",
            f.iter().filter(|x| ok(x)).count(),
            worst(&vz),
            median(&vz),
            worst(&vh),
            median(&vh),
            worst(&tilt),
            100.0 * least(&gmin),
            100.0 * worst(&gmax),
            100.0 * least(&pre),
            100.0 * least(&nmin),
            worst(&det),
            median(&flare),
            median(&err),
            worst(&err),
        );
        for e in failed {
            eprintln!("{name}: {e}");
        }
    }
    ExitCode::SUCCESS
}
