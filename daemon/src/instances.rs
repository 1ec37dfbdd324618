//! `--instances N`: several simulated helicopters in one process, each its own vehicle, services
//! and links (`run::serve` once per instance), with ArduPilot SITL's multi-vehicle conventions
//! (`sim_vehicle.py --count N`, `-I i`): instance i has MAVLink system id SYSID + i, its own state
//! directory (STATE_DIR/i), its home i × `--instance-spacing` metres east of `--home`, and its
//! listening ports (`udpin`, `tcpin`) 10 · i above the given ones; the outgoing links (`udpout`,
//! `tcpout`) of every instance go to the same ground station, which then sees N systems. The
//! embedded plants are seeded SEED + i.

use crate::cli::{Cli, Options};
use akro_frames::GeoHome;
use crate::endpoint::Endpoint;

/// SITL's port step between two instances.
pub const PORT_STEP: u16 = 10;

/// What `--instances N > 1` needs: an embedded plant, room for the system ids and the ports.
pub fn check(cli: &Cli) -> Result<(), String> {
    let n = cli.instances as u32;
    if cli.board.is_some() {
        return Err("--instances: each instance needs its own plant: --sim only".into());
    }
    if cli.sysid as u32 + n - 1 > 255 {
        return Err(format!("--instances {n} from --sysid {}: system ids beyond 255", cli.sysid));
    }
    if !(cli.instance_spacing.is_finite() && cli.instance_spacing.abs() <= 10_000.0) {
        return Err(format!("--instance-spacing {}: must be a distance within ±10 km", cli.instance_spacing));
    }
    if cli.truth_csv.is_some() {
        return Err("--truth-csv with --instances: one file per instance is not supported".into());
    }
    for g in &cli.gcs {
        if g.starts_with("serial:") {
            return Err(format!("--instances: --gcs {g}: a serial port cannot be shared by several vehicles"));
        }
    }
    Ok(())
}

/// The options of instance `i` (0 = the options as given).
pub fn instance(opts: &Options, i: u16) -> Result<Options, String> {
    if i == 0 && opts.cli.instances == 1 {
        return Ok(opts.clone());
    }
    let mut o = opts.clone();
    o.cli.sysid = opts.cli.sysid + i as u8;
    o.cli.seed = opts.cli.seed.wrapping_add(i as u64);
    o.cli.state_dir = opts.cli.state_dir.join(i.to_string());
    o.home = offset_east(&opts.home, i as f64 * opts.cli.instance_spacing);
    o.gcs = opts.gcs.iter().map(|e| shifted(e, i)).collect::<Result<_, _>>()?;
    Ok(o)
}

/// A listening endpoint moved up by 10 · i (port 0 stays 0: the kernel picks).
fn shifted(e: &Endpoint, i: u16) -> Result<Endpoint, String> {
    let up = |a: std::net::SocketAddr| -> Result<std::net::SocketAddr, String> {
        if a.port() == 0 {
            return Ok(a);
        }
        let p = a.port() as u32 + PORT_STEP as u32 * i as u32;
        let p = u16::try_from(p).map_err(|_| format!("--instances: port {} + {PORT_STEP} × {i} is beyond 65535", a.port()))?;
        Ok(std::net::SocketAddr::new(a.ip(), p))
    };
    Ok(match e {
        Endpoint::UdpIn(a) => Endpoint::UdpIn(up(*a)?),
        Endpoint::TcpIn(a) => Endpoint::TcpIn(up(*a)?),
        other => other.clone(),
    })
}

/// `home` moved `east_m` metres east (on the local ellipsoid tangent plane).
fn offset_east(home: &GeoHome, east_m: f64) -> GeoHome {
    let (lat_deg, lon_deg, alt_msl_m) = home.to_geo([0.0, east_m, 0.0]);
    GeoHome { lat_deg, lon_deg, alt_msl_m }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::check as check_cli;
    use clap::Parser;

    fn opts(args: &[&str]) -> Result<Options, String> {
        let mut a = vec!["akrod", "--sim"];
        a.extend_from_slice(args);
        check_cli(Cli::try_parse_from(a).map_err(|e| e.to_string())?)
    }

    #[test]
    fn sitl_conventions_per_instance() {
        let o = opts(&["--instances", "3", "--sysid", "5", "--gcs", "udpin:127.0.0.1:14550", "--gcs", "tcpin:0.0.0.0:5760", "--gcs", "udpout:127.0.0.1:14550", "--state-dir", "/tmp/s", "--seed", "7"]).unwrap();
        let i2 = instance(&o, 2).unwrap();
        assert_eq!((i2.cli.sysid, i2.cli.seed), (7, 9));
        assert_eq!(i2.cli.state_dir, std::path::PathBuf::from("/tmp/s/2"));
        assert_eq!(i2.gcs[0].to_string(), "udpin:127.0.0.1:14570");
        assert_eq!(i2.gcs[1].to_string(), "tcpin:0.0.0.0:5780");
        assert_eq!(i2.gcs[2].to_string(), "udpout:127.0.0.1:14550", "every instance talks to the same GCS");
        // 20 m east of home, same latitude and altitude.
        let ned = o.home.to_ned(i2.home.lat_deg, i2.home.lon_deg, i2.home.alt_msl_m);
        assert!((ned[0].abs(), (ned[1] - 20.0).abs(), ned[2].abs()) < (1e-6, 1e-6, 1e-6), "{ned:?}");
        let i0 = instance(&o, 0).unwrap();
        assert_eq!((i0.cli.sysid, i0.gcs[0].to_string(), i0.cli.state_dir.clone()), (5, "udpin:127.0.0.1:14550".to_string(), std::path::PathBuf::from("/tmp/s/0")));
        // Port 0 stays 0 (each instance's own free port, named in its ready line).
        let o = opts(&["--instances", "2", "--gcs", "udpin:127.0.0.1:0"]).unwrap();
        assert_eq!(instance(&o, 1).unwrap().gcs[0].to_string(), "udpin:127.0.0.1:0");
        // One instance: the options as given (state dir not nested).
        let o = opts(&["--state-dir", "/tmp/s"]).unwrap();
        assert_eq!(instance(&o, 0).unwrap().cli.state_dir, std::path::PathBuf::from("/tmp/s"));
    }

    #[test]
    fn what_instances_refuse() {
        assert!(opts(&["--instances", "0"]).is_err());
        assert!(opts(&["--instances", "251"]).is_err());
        assert!(opts(&["--instances", "10", "--sysid", "250"]).unwrap_err().contains("beyond 255"));
        assert!(opts(&["--instances", "2", "--gcs", "serial:/dev/ttyS0:57600"]).unwrap_err().contains("serial"));
        assert!(opts(&["--instances", "2", "--truth-csv", "t.csv"]).unwrap_err().contains("--truth-csv"));
        assert!(opts(&["--instances", "2", "--instance-spacing", "nan"]).unwrap_err().contains("--instance-spacing"));
        let o = opts(&["--instances", "200", "--gcs", "udpin:127.0.0.1:65000"]).unwrap();
        assert!(instance(&o, 199).unwrap_err().contains("beyond 65535"));
        let a = ["akrod", "--board", "tcp:127.0.0.1:4560", "--instances", "2"];
        assert!(check_cli(Cli::try_parse_from(a).unwrap()).unwrap_err().contains("--sim only"));
    }
}
