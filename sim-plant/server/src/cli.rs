//! Command line of the `sim-plant` process.

use clap::{ArgGroup, Parser};

/// The simulated AkroHeli behind a MAVLink HIL link (HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION
/// out; HIL_ACTUATOR_CONTROLS in). See docs/hil.md.
#[derive(Debug, Clone, Parser)]
#[command(name = "sim-plant", version)]
#[command(group(ArgGroup::new("link").required(true).args(["tcp", "udp", "serial"])))]
pub struct Cli {
    /// Listen for one TCP connection at ADDR:PORT (like PX4's simulators on 4560; port 0 picks one).
    #[arg(long, value_name = "ADDR:PORT")]
    pub tcp: Option<String>,
    /// Bind UDP at ADDR:PORT; frames go to the address the last datagram came from.
    #[arg(long, value_name = "ADDR:PORT")]
    pub udp: Option<String>,
    /// Serial line PATH:BAUD (e.g. /dev/ttyUSB0:921600).
    #[arg(long, value_name = "PATH:BAUD")]
    pub serial: Option<String>,
    /// Simulated time per wall time; in lockstep 0 = as fast as the daemon answers.
    #[arg(long, default_value_t = 1.0)]
    pub speedup: f64,
    /// Seed of every random process of the plant.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Home LAT,LON,ALT [deg, deg, m MSL] (default 47.397742,8.545594,488).
    #[arg(long, value_name = "LAT,LON,ALT", allow_hyphen_values = true)]
    pub home: Option<String>,
    /// Airframe file (format of params/akroheli.toml) the plant flies instead of the shipped
    /// AkroHeli (e.g. a perturbed airframe to identify); errors name the file and the key.
    #[arg(long, value_name = "FILE")]
    pub airframe: Option<std::path::PathBuf>,
    /// Steady wind N,E,D [m/s].
    #[arg(long, value_name = "N,E,D", allow_hyphen_values = true)]
    pub wind: Option<String>,
    /// Dryden turbulence with wind speed at 20 ft W20 [m/s] (MIL-F-8785C).
    #[arg(long, value_name = "W20")]
    pub turbulence: Option<f64>,
    /// IMU (frame) rate [Hz]: one HIL_SENSOR per sample; 50 (akroheli.toml), 100 or 200 to
    /// match the daemon's CTL_RATE_HZ. The plant integrates at the next multiple ≥ 500 Hz.
    #[arg(long, value_name = "HZ")]
    pub imu_rate: Option<f64>,
    /// GPS receiver class: sbas (3D fix, the airframe file's levels), rtk_float (fix type 5) or
    /// rtk_fixed (fix type 6), each with its preset noise, bias, latency and rate (HIL_GPS
    /// fix_type says which).
    #[arg(long, value_name = "TYPE", default_value = "sbas")]
    pub gps_type: String,
    /// Free-running: step at real time × speedup holding the last command (default: lockstep).
    #[arg(long)]
    pub free_run: bool,
    /// Our MAVLink system id.
    #[arg(long, default_value_t = akro_hil::board_link::DEFAULT_PLANT_SYSID)]
    pub sysid: u8,
    /// Accept actuator replies only from this system id (default: any).
    #[arg(long)]
    pub daemon_sysid: Option<u8>,
    /// Do not send HIL_STATE_QUATERNION (a board bridge does not know the truth either).
    #[arg(long)]
    pub no_truth: bool,
    /// Seconds of wall time between stats lines on stderr (0: only at exit).
    #[arg(long, default_value_t = 5.0)]
    pub stats_period: f64,
    /// Stop after this much simulated time [s].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write the truth of every step to this CSV file (akro_hil::truth_csv; compare runs bit for bit).
    #[arg(long, value_name = "FILE")]
    pub truth_csv: Option<std::path::PathBuf>,
}

/// "a,b,c" → three finite numbers.
pub fn triple(s: &str, what: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s.split(',').map(|p| p.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|e| format!("{what} {s:?}: {e}"))?;
    match v.as_slice() {
        [a, b, c] if v.iter().all(|x| x.is_finite()) => Ok([*a, *b, *c]),
        _ => Err(format!("{what} {s:?}: expected three finite numbers separated by commas")),
    }
}

/// "PATH:BAUD" → (path, baud).
pub fn path_baud(s: &str) -> Result<(String, u32), String> {
    let (p, b) = s.rsplit_once(':').ok_or_else(|| format!("serial {s:?}: expected PATH:BAUD"))?;
    let baud = b.parse::<u32>().map_err(|e| format!("serial {s:?}: baud: {e}"))?;
    if p.is_empty() || baud == 0 {
        return Err(format!("serial {s:?}: expected PATH:BAUD"));
    }
    Ok((p.to_string(), baud))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_triples_and_serial() {
        assert_eq!(triple("47.1,-8.5,488", "home"), Ok([47.1, -8.5, 488.0]));
        assert!(triple("1,2", "wind").is_err());
        assert!(triple("1,nan,2", "wind").is_err());
        assert_eq!(path_baud("/dev/pts/3:921600"), Ok(("/dev/pts/3".into(), 921600)));
        assert!(path_baud("/dev/ttyUSB0").is_err());
        let c = Cli::try_parse_from(["sim-plant", "--tcp", "127.0.0.1:4560", "--wind", "-3,2,0"]).unwrap();
        assert_eq!(c.wind.as_deref(), Some("-3,2,0"));
        let c = Cli::try_parse_from(["sim-plant", "--tcp", "127.0.0.1:0", "--airframe", "a.toml"]).unwrap();
        assert_eq!(c.airframe, Some(std::path::PathBuf::from("a.toml")));
        assert!(Cli::try_parse_from(["sim-plant"]).is_err(), "a link is required");
        assert!(Cli::try_parse_from(["sim-plant", "--tcp", "a:1", "--udp", "b:2"]).is_err(), "one link");
    }
}
