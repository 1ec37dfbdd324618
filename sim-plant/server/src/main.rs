//! `sim-plant`: the simulated AkroHeli as a separate process, speaking MAVLink HIL like a
//! flight board (docs/hil.md). The daemon flies it with `akrod --board tcp:HOST:PORT`.

mod cli;
mod run;
mod transport;

use std::io::Write;
use std::process::ExitCode;
use std::time::Duration;

use akro_hil::{HilPlantServer, PlantMode, PlantServerConfig};
use akro_params::HeliParams;
use clap::Parser;
use akro_frames::GeoHome;
use sim_plant::{Plant, SimConfig, Turbulence, WindConfig};

use cli::Cli;
use transport::Transport;

fn setup(cli: &Cli) -> Result<run::Runner, String> {
    let mut params = match &cli.airframe {
        Some(path) => HeliParams::from_file(path).map_err(|e| format!("--airframe {e}"))?,
        None => HeliParams::akroheli(),
    };
    if let Some(hz) = cli.imu_rate {
        if !(hz.is_finite() && (1.0..=1000.0).contains(&hz)) {
            return Err(format!("--imu-rate {hz}: must be in [1, 1000] Hz"));
        }
        params.sensors.imu_rate_hz = hz;
        // A whole number of RK4 steps per IMU sample, at least the configured integration rate.
        params.sim.rate_hz = hz * (params.sim.rate_hz / hz).ceil();
    }
    let mut cfg = SimConfig { seed: cli.seed, ..Default::default() };
    if let Some(h) = &cli.home {
        let [lat, lon, alt] = cli::triple(h, "--home")?;
        cfg.home = GeoHome { lat_deg: lat, lon_deg: lon, alt_msl_m: alt };
    }
    let steady = match &cli.wind {
        Some(w) => cli::triple(w, "--wind")?,
        None => [0.0; 3],
    };
    cfg.wind = WindConfig { steady_ned_m_s: steady, turbulence: cli.turbulence.map(|w20_m_s| Turbulence { w20_m_s }) };
    let mut plant = Plant::new(&params, cfg).map_err(|e| e.to_string())?;
    let gps_type = akro_params::GpsType::from_name(&cli.gps_type)
        .ok_or_else(|| format!("--gps-type {}: not one of sbas, rtk_float, rtk_fixed", cli.gps_type))?;
    plant.set_gps_type(gps_type);
    let dt_s = 1.0 / params.sensors.imu_rate_hz;
    let mode = if cli.free_run { PlantMode::FreeRun } else { PlantMode::Lockstep };
    let server = HilPlantServer::new(PlantServerConfig {
        mode,
        frame_period_us: (dt_s * 1e6).round() as u64,
        speedup: cli.speedup,
        daemon_sysid: cli.daemon_sysid,
        own_sysid: cli.sysid,
        send_truth: !cli.no_truth,
        ..Default::default()
    })
    .map_err(|e| format!("--speedup {}: {e} (free-running needs a speedup > 0)", cli.speedup))?;
    let link = if let Some(a) = &cli.tcp {
        Transport::tcp(a).map_err(|e| format!("--tcp {a}: {e}"))?
    } else if let Some(a) = &cli.udp {
        Transport::udp(a).map_err(|e| format!("--udp {a}: {e}"))?
    } else {
        let (p, b) = cli::path_baud(cli.serial.as_deref().unwrap_or_default())?;
        Transport::serial(&p, b).map_err(|e| format!("--serial {p}: {e}"))?
    };
    if !(cli.stats_period.is_finite() && cli.stats_period >= 0.0) {
        return Err(format!("--stats-period {} must be >= 0", cli.stats_period));
    }
    if let Some(d) = cli.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(format!("--duration {d} must be > 0"));
        }
    }
    let truth_csv = match &cli.truth_csv {
        Some(p) => {
            let mut w = std::io::BufWriter::new(std::fs::File::create(p).map_err(|e| format!("--truth-csv {}: {e}", p.display()))?);
            writeln!(w, "{}", akro_hil::truth_csv::HEADER).map_err(|e| format!("--truth-csv {}: {e}", p.display()))?;
            Some(w)
        }
        None => None,
    };
    eprintln!(
        "sim-plant: listening on {} ({}, speedup {}, imu {} Hz, seed {}, sysid {})",
        link.describe(),
        if cli.free_run { "free-running" } else { "lockstep" },
        cli.speedup,
        params.sensors.imu_rate_hz,
        cli.seed,
        cli.sysid
    );
    Ok(run::Runner {
        plant,
        server,
        link,
        dt_s,
        stats_period: (cli.stats_period > 0.0).then(|| Duration::from_secs_f64(cli.stats_period)),
        duration_s: cli.duration,
        truth_csv,
    })
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let runner = match setup(&cli) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("sim-plant: {e}");
            return ExitCode::from(2);
        }
    };
    match runner.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sim-plant: {e}");
            ExitCode::FAILURE
        }
    }
}
