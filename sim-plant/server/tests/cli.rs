//! Command-line options reach the plant exactly (home, wind, turbulence, seed), bad ones are
//! refused with exit code 2.

mod common;

use std::net::TcpStream;
use std::process::Command;
use std::time::Duration;

use common::*;
use akro_frames::GeoHome;
use sim_plant::{SimConfig, Turbulence, WindConfig};

#[test]
fn home_wind_and_turbulence_options_match_the_embedded_plant() {
    let server = Server::start(&[
        "--tcp", "127.0.0.1:0", "--speedup", "0", "--seed", "9", "--home", "46.5,-7.25,1000", "--wind", "2,-1,0.5",
        "--turbulence", "3", "--stats-period", "0",
    ]);
    let s = TcpStream::connect(&server.addr).unwrap();
    s.set_nodelay(true).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    let mut d = Daemon::new(s);
    let mut r = Reference::with_config(SimConfig {
        seed: 9,
        home: GeoHome { lat_deg: 46.5, lon_deg: -7.25, alt_msl_m: 1000.0 },
        wind: WindConfig { steady_ned_m_s: [2.0, -1.0, 0.5], turbulence: Some(Turbulence { w20_m_s: 3.0 }) },
        ..Default::default()
    });
    let (_, max_alt_mm) = fly(&mut d, &mut r, 1, 400, trim_col(), |_, _| {});
    assert!(max_alt_mm > 1_000_000, "home altitude 1000 m: {max_alt_mm}");
}

#[test]
fn bad_options_are_refused() {
    for args in [
        &["--tcp", "127.0.0.1:0", "--speedup", "-1"][..],
        &["--tcp", "127.0.0.1:0", "--free-run", "--speedup", "0"],
        &["--tcp", "127.0.0.1:0", "--home", "95,0,0"],
        &["--tcp", "127.0.0.1:0", "--wind", "1,2"],
        &["--tcp", "127.0.0.1:0", "--turbulence", "-2"],
        &["--serial", "/dev/ttyUSB0"],
        &["--tcp", "not-an-address"],
        &["--tcp", "127.0.0.1:0", "--imu-rate", "0"],
        &["--tcp", "127.0.0.1:0", "--imu-rate", "nan"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_sim-plant")).args(args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(!out.stderr.is_empty());
    }
}
