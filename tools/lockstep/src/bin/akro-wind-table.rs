//! akro-wind-table: hover and straight-flight figures in steady wind and Dryden turbulence
//! (MIL-F-8785C light W20 7.7 m/s, moderate 15.4 m/s), with the default GPS and with RTK fixed,
//! over several seeds; truth from the plant. Prints one Markdown table (docs/akrod.md
//! "Position hold figures").
//!
//! Usage: akro-wind-table [--seeds N] [--settle-seconds S] [--hold-seconds T]
//!
//! Hover: 10 m, settle S s (default 40: the position loops' transient after a takeoff into a
//! crosswind lasts tens of seconds), hold T s (default 120): truth RMS about the mean horizontal and
//! vertical, mean horizontal offset from the setpoint, attitude error RMS. Straight: 400 m north
//! at 10 m/s, nose along the track: cross-track RMS about its mean and altitude RMS on the
//! constant-speed part. Each figure is the mean over the seeds, with the worst seed in brackets;
//! a run that fails (no takeoff, mission not finished) is counted and shown as "fail".
//! For a steady wind the hover is flown twice: nose north (the heading held after the takeoff)
//! and with the weathervane on (WVANE_GAIN 1: the nose turns into the wind), the latter in the
//! last column.

use akro_lockstep::{Sim, SimOptions};
use akro_params::GpsType;
use sim_plant::{Turbulence, WindConfig};
use std::process::ExitCode;

const TURBULENCE: [(&str, Option<f64>); 3] = [("calm", None), ("light", Some(7.7)), ("moderate", Some(15.4))];

fn options(seed: u64, gps: GpsType, speed_m_s: f64, from_deg: f64, w20: Option<f64>) -> SimOptions {
    let mut o = SimOptions::new(seed);
    o.gps_type = gps;
    // Air velocity: a wind from `from_deg` blows towards the opposite direction.
    let (s, c) = from_deg.to_radians().sin_cos();
    o.wind = WindConfig { steady_ned_m_s: [-speed_m_s * c, -speed_m_s * s, 0.0], turbulence: w20.map(|w20_m_s| Turbulence { w20_m_s }) };
    o.trace_every = 1;
    o
}

/// Mean over the runs that worked and the worst of them ("fail" when none did).
fn cell(v: &[Option<f64>], digits: usize) -> String {
    let ok: Vec<f64> = v.iter().flatten().copied().collect();
    if ok.is_empty() {
        return "fail".into();
    }
    let mean = ok.iter().sum::<f64>() / ok.len() as f64;
    let worst = ok.iter().copied().fold(0.0, f64::max);
    let fails = v.len() - ok.len();
    let f = if fails > 0 { format!(" {fails}×fail") } else { String::new() };
    format!("{mean:.digits$} ({worst:.digits$}){f}")
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut seeds, mut settle_s, mut hold_s) = (3u64, 40.0f64, 120.0f64);
    let mut i = 0;
    while i < args.len() {
        let v = args.get(i + 1).and_then(|v| v.parse::<f64>().ok());
        match (args[i].as_str(), v) {
            ("--seeds", Some(n)) if n >= 1.0 => seeds = n as u64,
            ("--hold-seconds", Some(t)) if t > 0.0 => hold_s = t,
            ("--settle-seconds", Some(t)) if t >= 0.0 => settle_s = t,
            _ => {
                eprintln!("usage: akro-wind-table [--seeds N] [--settle-seconds S] [--hold-seconds T]");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    println!("| GPS | wind [m/s] from | turbulence | hover RMS h [m] | hover RMS v [m] | hover mean offset h [m] | hover att. RMS [rad] | straight 10 m/s cross-track RMS [m] | straight alt. RMS [m] | hover RMS h, weathervane on [m] |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for gps in [GpsType::Sbas, GpsType::RtkFixed] {
        for speed in [0.0, 5.0, 10.0] {
            let dirs: &[f64] = if speed == 0.0 { &[0.0] } else { &[0.0, 90.0, 180.0, 270.0] };
            for &from in dirs {
                for (tname, w20) in TURBULENCE {
                    let (mut h, mut v, mut off, mut att, mut xt, mut alt, mut hw) = (vec![], vec![], vec![], vec![], vec![], vec![], vec![]);
                    for seed in 1..=seeds {
                        let hov = Sim::with(options(seed, gps, speed, from, w20)).ok().and_then(|mut s| s.hover_hold(10.0, settle_s, hold_s).ok());
                        h.push(hov.map(|f| f.rms_h_m));
                        v.push(hov.map(|f| f.rms_v_m));
                        off.push(hov.map(|f| f.mean_offset_m[0].hypot(f.mean_offset_m[1])));
                        att.push(hov.map(|f| f.att_rms_rad));
                        let leg = Sim::with(options(seed, gps, speed, from, w20)).ok().and_then(|mut s| s.straight_leg(10.0, 400.0, 10.0, f32::NAN, 240.0).ok());
                        xt.push(leg.map(|(f, _)| f.xtrack_rms_m));
                        if speed > 0.0 {
                            let mut o = options(seed, gps, speed, from, w20);
                            o.core.limits.weathervane_gain = 1.0;
                            let vane = Sim::with(o).ok().and_then(|mut s| s.hover_hold(10.0, settle_s, hold_s).ok());
                            hw.push(vane.map(|f| f.rms_h_m));
                        }
                        alt.push(leg.map(|(f, _)| f.alt_rms_m));
                    }
                    let wind = if speed == 0.0 { "0".to_string() } else { format!("{speed:.0} from {from:03.0}°") };
                    println!(
                        "| {} | {wind} | {tname} | {} | {} | {} | {} | {} | {} | {} |",
                        gps.name(),
                        cell(&h, 3),
                        cell(&v, 3),
                        cell(&off, 3),
                        cell(&att, 4),
                        cell(&xt, 3),
                        cell(&alt, 3),
                        if hw.is_empty() { "–".to_string() } else { cell(&hw, 3) }
                    );
                }
            }
        }
    }
    ExitCode::SUCCESS
}
