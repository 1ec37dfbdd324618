//! Command line (NOTES §3).

use crate::endpoint::Endpoint;
use akro_frames::GeoHome;
use clap::Parser;
use std::path::PathBuf;

#[derive(Debug, Clone, Parser)]
#[command(name = "akrod", version, about = "akro autopilot daemon: flies an aerobatic helicopter; MAVLink to ground stations")]
pub struct Cli {
    /// Embedded simulated plant: starts on the ground at home, disarmed.
    #[arg(long)]
    pub sim: bool,
    /// External plant over the MAVLink HIL link (flight board or sim-plant process), lockstep:
    /// serial:PATH:BAUD | udp:ADDR:PORT | tcp:HOST:PORT.
    #[arg(long, value_name = "ENDPOINT")]
    pub board: Option<String>,
    /// Ground-station link, repeatable: udpout:HOST:PORT, udpin:ADDR:PORT, tcpin:ADDR:PORT, tcpout:HOST:PORT, serial:PATH:BAUD.
    #[arg(long, value_name = "ENDPOINT", default_value = "udpout:127.0.0.1:14550")]
    pub gcs: Vec<String>,
    /// Simulated time runs this many times faster than wall time; 0 = as fast as possible
    /// (--sim only: with --board the plant paces).
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// Where changed parameters, the mission and the telemetry logs persist.
    #[arg(long, default_value = "./state")]
    pub state_dir: PathBuf,
    /// Home LAT,LON,ALT (deg, deg, m above MSL).
    #[arg(long, default_value_t = GeoHome::DEFAULT.to_string(), allow_hyphen_values = true)]
    pub home: String,
    /// Noise seed of the embedded simulated plant (--sim).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// MAVLink system id.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..=255))]
    pub sysid: u8,
    /// Controller file (default: the shipped params/controllers_50hz.toml, embedded).
    #[arg(long, value_name = "FILE")]
    pub controllers: Option<PathBuf>,
    /// Embedded plant only (--sim): the simulated helicopter flies the airframe in FILE (format of
    /// params/akroheli.toml), while the flight core keeps the nominal airframe (identification
    /// of a perturbed airframe). The SIM_* sensor-noise parameters still apply.
    #[arg(long, value_name = "FILE")]
    pub plant_airframe: Option<PathBuf>,
    /// Load this mission (QGC WPL, as `wp save` writes it) at start, compiled like an upload;
    /// a refused mission refuses the start (exit code 2, with the reason). Replaces the stored one.
    #[arg(long, value_name = "FILE")]
    pub mission: Option<PathBuf>,
    /// Deterministic start: at the first core step at or after this sensor/sim time [s] the
    /// daemon arms and starts the mission (AUTO), the commands a GCS would send; a refusal
    /// stops the daemon (exit code 1, with the reason). Needs a mission (--mission or stored).
    #[arg(long, value_name = "SECONDS")]
    pub arm_at: Option<f64>,
    /// Stop (exit code 0) at the first core step at or after this sensor/sim time [s].
    #[arg(long, value_name = "SECONDS")]
    pub duration: Option<f64>,
    /// --sim: write the embedded plant's truth of every step to this CSV file
    /// (akro_hil::truth_csv, the format of `sim-plant --truth-csv`).
    #[arg(long, value_name = "FILE")]
    pub truth_csv: Option<PathBuf>,
    /// Print the parameter table as Markdown (docs/params.md) and exit.
    #[arg(long)]
    pub params_md: bool,
    /// --sim: fly N simulated helicopters in this one process (SITL's multi-vehicle
    /// conventions, `docs/akrod.md`): instance i has sysid SYSID+i, state dir STATE_DIR/i, home
    /// i × --instance-spacing m east, `udpin`/`tcpin` ports +10·i; `udpout`/`tcpout` go to the
    /// same ground station for all.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u16).range(1..=250))]
    pub instances: u16,
    /// --instances: metres between two instances' homes, along east.
    #[arg(long, default_value_t = 10.0)]
    pub instance_spacing: f64,
}

pub fn parse_home(s: &str) -> Result<GeoHome, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("--home `{s}`: expected LAT,LON,ALT"));
    }
    let n: Vec<f64> = parts.iter().map(|p| p.parse::<f64>()).collect::<Result<_, _>>().map_err(|_| format!("--home `{s}`: not numbers"))?;
    if !n.iter().all(|x| x.is_finite()) || n[0].abs() > 90.0 || n[1].abs() > 180.0 || n[2].abs() > 10_000.0 {
        return Err(format!("--home `{s}`: out of range (|lat| ≤ 90, |lon| ≤ 180, |alt| ≤ 10000)"));
    }
    Ok(GeoHome { lat_deg: n[0], lon_deg: n[1], alt_msl_m: n[2] })
}

/// Checked options.
#[derive(Debug, Clone)]
pub struct Options {
    pub cli: Cli,
    pub home: GeoHome,
    pub gcs: Vec<Endpoint>,
    /// `--board`: the external plant's endpoint (None: `--sim`).
    pub board: Option<Endpoint>,
}

pub fn check(cli: Cli) -> Result<Options, String> {
    if cli.sim && cli.board.is_some() {
        return Err("choose one plant: --sim or --board, not both".into());
    }
    if !cli.sim && cli.board.is_none() {
        return Err("choose a plant: --sim (embedded simulation) or --board ENDPOINT (HIL link)".into());
    }
    if cli.board.is_some() && cli.plant_airframe.is_some() {
        return Err("--plant-airframe applies to the embedded plant (--sim); an external plant takes its own (sim-plant --airframe FILE)".into());
    }
    let board = cli.board.as_deref().map(crate::board::parse_board).transpose()?;
    if !cli.speedup.is_finite() || cli.speedup < 0.0 {
        return Err(format!("--speedup {}: must be ≥ 0", cli.speedup));
    }
    for (name, v) in [("--arm-at", cli.arm_at), ("--duration", cli.duration)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0 && v <= 1e6) {
                return Err(format!("{name} {v}: must be a time in [0, 1e6] s"));
            }
        }
    }
    if cli.truth_csv.is_some() && cli.board.is_some() {
        return Err("--truth-csv is for --sim: with --board the plant writes the truth (sim-plant --truth-csv)".into());
    }
    if cli.instances > 1 {
        crate::instances::check(&cli)?;
    }
    let home = parse_home(&cli.home)?;
    let gcs = cli.gcs.iter().map(|g| Endpoint::parse(g).map_err(|e| e.to_string())).collect::<Result<Vec<_>, _>>()?;
    Ok(Options { cli, home, gcs, board })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn home_and_options() {
        assert_eq!(parse_home(&GeoHome::DEFAULT.to_string()).unwrap(), GeoHome::DEFAULT);
        assert!(parse_home("-33.9,151.2,10").is_ok());
        for bad in ["1,2", "a,b,c", "91,0,0", "0,181,0", "nan,0,0"] {
            assert!(parse_home(bad).is_err(), "{bad}");
        }
        let c = Cli::try_parse_from(["akrod", "--sim", "--gcs", "udpin:127.0.0.1:1", "--gcs", "tcpin:127.0.0.1:2"]).unwrap();
        assert_eq!(check(c).unwrap().gcs.len(), 2);
        let c = Cli::try_parse_from(["akrod", "--sim"]).unwrap();
        assert_eq!(check(c).unwrap().gcs, vec![Endpoint::UdpOut("127.0.0.1:14550".into())]);
        let c = Cli::try_parse_from(["akrod", "--board", "serial:/dev/ttyS0:57600"]).unwrap();
        assert_eq!(check(c).unwrap().board, Some(Endpoint::Serial { path: "/dev/ttyS0".into(), baud: 57600 }));
        let c = Cli::try_parse_from(["akrod", "--board", "tcp:127.0.0.1:4560"]).unwrap();
        assert_eq!(check(c).unwrap().board, Some(Endpoint::TcpOut("127.0.0.1:4560".into())));
        let c = Cli::try_parse_from(["akrod", "--sim", "--board", "tcp:127.0.0.1:4560"]).unwrap();
        assert!(check(c).unwrap_err().contains("not both"));
        let c = Cli::try_parse_from(["akrod", "--board", "udpin:0.0.0.0:1"]).unwrap();
        assert!(check(c).is_err());
        assert!(check(Cli::try_parse_from(["akrod"]).unwrap()).is_err());
        assert!(Cli::try_parse_from(["akrod", "--sim", "--sysid", "0"]).is_err());
        let c = Cli::try_parse_from(["akrod", "--sim", "--plant-airframe", "x.toml"]).unwrap();
        assert_eq!(check(c).unwrap().cli.plant_airframe, Some(PathBuf::from("x.toml")));
        let c = Cli::try_parse_from(["akrod", "--board", "tcp:127.0.0.1:4560", "--plant-airframe", "x.toml"]).unwrap();
        assert!(check(c).unwrap_err().contains("sim-plant --airframe"));
        let c = Cli::try_parse_from(["akrod", "--sim", "--arm-at", "12.5", "--duration", "400", "--mission", "m.waypoints"]).unwrap();
        let o = check(c).unwrap();
        assert_eq!((o.cli.arm_at, o.cli.duration), (Some(12.5), Some(400.0)));
        for (name, bad) in [("--arm-at", "--arm-at=-1"), ("--arm-at", "--arm-at=nan"), ("--duration", "--duration=inf")] {
            let c = Cli::try_parse_from(["akrod", "--sim", bad]).unwrap();
            assert!(check(c).unwrap_err().contains(name), "{bad}");
        }
        let c = Cli::try_parse_from(["akrod", "--board", "tcp:127.0.0.1:4560", "--truth-csv", "t.csv"]).unwrap();
        assert!(check(c).unwrap_err().contains("sim-plant --truth-csv"));
    }
}
