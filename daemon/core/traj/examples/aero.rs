//! Prints the key figures of each aerobatic maneuver (development aid).
use akro_params::HeliParams;
use akro_traj::*;

fn main() {
    let p = HeliParams::akroheli();
    let start = StartState { pos_ned_m: [0.0, 0.0, -40.0], yaw_rad: 0.0, on_ground: false };
    for (name, items) in [
        ("loop", vec![MissionItem::new(0, cmd::LOOP)]),
        ("roll", vec![MissionItem::new(0, cmd::AILERON_ROLL).with_params([0.0, 1.0, 1.0, 0.0])]),
        ("hammerhead", vec![MissionItem::new(0, cmd::HAMMERHEAD).with_params([0.0, -1.0, 0.0, 0.0])]),
        ("inverted", vec![MissionItem::new(0, cmd::TO_INVERTED), MissionItem::new(1, cmd::NAV_LOITER_TIME).with_params([3.0, 0.0, 0.0, f32::NAN]), MissionItem::new(2, cmd::TO_REGULAR)]),
    ] {
        let env = Envelope { aerobatic_floor_agl_m: -1000.0, floor_agl_m: -1000.0, ..Default::default() };
        let t = match compile(&items, &start, &p, &env) {
            Ok(t) => t,
            Err(e) => {
                println!("{name}: {e}");
                continue;
            }
        };
        let aero: Vec<&Node> = t.nodes.iter().filter(|n| n.aerobatic).collect();
        let first = aero.first().unwrap();
        let last = aero.last().unwrap();
        let sp = |n: &Node| (n.vel_ned_m_s[0].powi(2) + n.vel_ned_m_s[1].powi(2) + n.vel_ned_m_s[2].powi(2)).sqrt();
        let zmin = aero.iter().map(|n| n.pos_ned_m[2]).fold(f64::MAX, f64::min);
        let zmax = aero.iter().map(|n| n.pos_ned_m[2]).fold(f64::MIN, f64::max);
        let xmin = aero.iter().map(|n| n.pos_ned_m[0]).fold(f64::MAX, f64::min);
        let xmax = aero.iter().map(|n| n.pos_ned_m[0]).fold(f64::MIN, f64::max);
        let wmax: Vec<f64> = (0..3).map(|i| t.nodes.iter().map(|n| n.omega_b_rad_s[i].abs()).fold(0.0, f64::max)).collect();
        let ucol = (t.nodes.iter().map(|n| n.u_nom[2]).fold(f64::MAX, f64::min), t.nodes.iter().map(|n| n.u_nom[2]).fold(f64::MIN, f64::max));
        let ulat = t.nodes.iter().map(|n| n.u_nom[0].abs()).fold(0.0, f64::max);
        let ulon = t.nodes.iter().map(|n| n.u_nom[1].abs()).fold(0.0, f64::max);
        println!(
            "{name}: dur {:.1}s entry {:.1} m/s exit {:.1} m/s ({:?}) aero {:.1}s height {:.1} m (z {:.1}..{:.1}) x-extent {:.1} wmax {:?} col {:?} |lat| {:.2} |lon| {:.2} end {:?} {:?}",
            t.duration_s(), sp(first), sp(last), last.vel_ned_m_s.map(|x| (x * 10.0).round() / 10.0), aero.len() as f64 * 0.2,
            zmax - zmin, zmin, zmax, xmax - xmin, wmax, ucol, ulat, ulon,
            t.nodes.last().unwrap().pos_ned_m.map(|x| x.round()), t.nodes.last().unwrap().inverted
        );
        for n in t.nodes.iter().step_by(5).filter(|n| n.aerobatic || n.m.kind == MoveKind::Recovery) {
            println!("   t={:5.1} {:?} p=({:6.1},{:6.1},{:6.1}) v=({:5.1},{:5.1},{:5.1}) w=({:5.2},{:5.2},{:5.2}) u=({:5.2},{:5.2},{:5.2},{:5.2}) f={:.2}",
                n.t_s, n.m.kind, n.pos_ned_m[0], n.pos_ned_m[1], n.pos_ned_m[2], n.vel_ned_m_s[0], n.vel_ned_m_s[1], n.vel_ned_m_s[2],
                n.omega_b_rad_s[0], n.omega_b_rad_s[1], n.omega_b_rad_s[2], n.u_nom[0], n.u_nom[1], n.u_nom[2], n.u_nom[3], n.f_akro);
        }
    }
}
