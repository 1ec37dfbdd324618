//! QGC WPL 110 mission files ("QGC WPL 110" header, then tab-separated
//! `seq current frame command p1 p2 p3 p4 x y z autocontinue`), converted to local NED.

use akro_core::nav::geo::GeoHome;
use akro_core::traj::{frame, MissionItem};

/// Parse a WPL text. Positions in GLOBAL frames are converted about `home` (relative-altitude
/// frames add the home altitude). A first line that is the home position (seq 0 at home, as QGC
/// and MAVProxy write it) stays item 0, as the daemon stores it: the mission path
/// (`akro_traj::compile_mission`) does not fly it, so the seqs are the file's.
pub fn parse(text: &str, home: &GeoHome) -> Result<Vec<MissionItem>, String> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let head = lines.next().ok_or("empty file")?;
    if !head.trim().starts_with("QGC WPL") {
        return Err(format!("not a QGC WPL file: first line {head:?}"));
    }
    let mut out = Vec::new();
    for (n, l) in lines.enumerate() {
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() != 12 {
            return Err(format!("line {}: {} fields, want 12", n + 2, f.len()));
        }
        let num = |i: usize| f[i].parse::<f64>().map_err(|e| format!("line {} field {}: {e}", n + 2, i + 1));
        let (fr, command) = (num(2)? as u8, num(3)? as u16);
        let p = [num(4)? as f32, num(5)? as f32, num(6)? as f32, num(7)? as f32];
        let (x, y, z) = (num(8)?, num(9)?, num(10)?);
        let it = item(out.len() as u16, fr, command, p, [x, y, z], num(11)? != 0.0, home).map_err(|e| format!("line {}: {e}", n + 2))?;
        out.push(it);
    }
    Ok(out)
}

/// The home position a WPL file carries on its first line (seq 0, GLOBAL frame, NAV_WAYPOINT at
/// a non-zero latitude/longitude, as QGC and MAVProxy write it): (latitude, longitude [deg],
/// altitude MSL [m]); None for a file without one.
pub fn home_line(text: &str) -> Option<[f64; 3]> {
    let l = text.lines().filter(|l| !l.trim().is_empty()).nth(1)?;
    let f: Vec<f64> = l.split_whitespace().map(|v| v.parse().ok()).collect::<Option<_>>()?;
    (f.len() == 12 && f[0] == 0.0 && f[2] == frame::GLOBAL as f64 && f[3] == akro_core::traj::cmd::NAV_WAYPOINT as f64 && (f[8] != 0.0 || f[9] != 0.0))
        .then(|| [f[8], f[9], f[10]])
}

/// One mission item from its MAVLink fields (a WPL line, a QGC `.plan` SimpleItem): `xyz` is
/// latitude, longitude, altitude in the global frames, metres in the local ones. The daemon's
/// reading (`akro_traj::from_wire`: 0,0 is here, altitude 0 on a NAV item the current one), so a
/// lockstep run flies what akrod flies.
pub fn item(seq: u16, fr: u8, command: u16, params: [f32; 4], xyz: [f64; 3], autocontinue: bool, home: &GeoHome) -> Result<MissionItem, String> {
    let [x, y, z] = xyz;
    akro_core::traj::from_wire(&akro_core::traj::WireItem { seq, frame: fr, command, params, x, y, z, autocontinue }, home).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_qgc_file_keeping_the_home_line() {
        let home = GeoHome::DEFAULT;
        let text = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n\
                    1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t10\t1\n\
                    2\t0\t3\t16\t0\t0\t0\t0\t47.398642\t8.545594\t10\t1\n\
                    3\t0\t2\t178\t0\t8\t-1\t0\t0\t0\t0\t1\n";
        let m = parse(text, &home).unwrap();
        assert_eq!(m.len(), 4);
        assert!(akro_core::traj::is_home_line(&m[0], &akro_core::traj::Envelope::default()), "{:?}", m[0]);
        let m = &m[1..];
        assert_eq!((m[0].seq, m[0].command, m[0].pos_ned_m[2]), (1, 22, -10.0));
        assert!((m[1].pos_ned_m[0] - 100.1).abs() < 0.5, "{:?}", m[1].pos_ned_m);
        assert!((m[1].pos_ned_m[2] + 10.0).abs() < 0.01);
        // A frame without a position (MISSION) passes its fields on, as the daemon does.
        assert!(m[2].pos_ned_m == [0.0, 0.0, 0.0] && m[2].params[1] == 8.0);
        assert_eq!(home_line(text), Some([47.397742, 8.545594, 488.0]));
        assert_eq!(home_line("QGC WPL 110\n0\t1\t3\t22\t0\t0\t0\t0\t0\t0\t10\t1\n"), None);
        assert!(parse("hello", &home).is_err());
        assert!(parse("QGC WPL 110\n1 2 3\n", &home).is_err());
    }
}
