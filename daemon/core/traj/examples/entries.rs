//! Figures of the aerobatic entries (report aid): entry speed, max |u*| per channel, altitude
//! used from the start of the speed gain to the end of the recovery, loop size.
use akro_params::HeliParams;
use akro_traj::*;

fn main() {
    let p = HeliParams::akroheli();
    let start = StartState { pos_ned_m: [0.0, 0.0, -60.0], yaw_rad: 0.0, on_ground: false };
    let speeds: Vec<f32> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let sp = |i: usize, d: f32| speeds.get(i).copied().unwrap_or(d);
    for (name, items) in [
        ("loop", vec![MissionItem::new(0, cmd::LOOP).with_params([sp(0, 0.0), 1.0, 0.0, 0.0])]),
        ("aileron roll", vec![MissionItem::new(0, cmd::AILERON_ROLL).with_params([sp(1, 0.0), 1.0, 1.0, 0.0])]),
        ("hammerhead", vec![MissionItem::new(0, cmd::HAMMERHEAD).with_params([sp(2, 0.0), 1.0, 0.0, 0.0])]),
        ("to inverted", vec![MissionItem::new(0, cmd::TO_INVERTED), MissionItem::new(1, cmd::TO_REGULAR)]),
    ] {
        let env = Envelope { aerobatic_floor_agl_m: -1000.0, floor_agl_m: -1000.0, ..Default::default() };
        let t = match compile(&items, &start, &p, &env) {
            Ok(t) => t,
            Err(e) => {
                println!("{name}: refused: {e}");
                continue;
            }
        };
        let first = t.nodes.iter().position(|n| n.aerobatic && n.f_akro >= 0.999).unwrap();
        let speed = |n: &Node| n.vel_ned_m_s.iter().map(|v| v * v).sum::<f64>().sqrt();
        let used: Vec<&Node> = t.nodes.iter().filter(|n| n.m.kind != MoveKind::Hover).collect();
        let zmin = used.iter().map(|n| n.pos_ned_m[2]).fold(f64::MAX, f64::min);
        let zmax = used.iter().map(|n| n.pos_ned_m[2]).fold(f64::MIN, f64::max);
        let man: Vec<&Node> = t.nodes.iter().filter(|n| n.aerobatic && n.f_akro >= 0.999 && n.m.kind != MoveKind::Recovery).collect();
        let mz = (man.iter().map(|n| n.pos_ned_m[2]).fold(f64::MAX, f64::min), man.iter().map(|n| n.pos_ned_m[2]).fold(f64::MIN, f64::max));
        let mx = (man.iter().map(|n| n.pos_ned_m[0]).fold(f64::MAX, f64::min), man.iter().map(|n| n.pos_ned_m[0]).fold(f64::MIN, f64::max));
        let umax: Vec<String> = (0..4).map(|c| format!("{:.2}", t.nodes.iter().map(|n| n.u_nom[c].abs()).fold(0.0, f64::max))).collect();
        let gamma = (t.nodes[first].vel_ned_m_s[2] / speed(&t.nodes[first])).asin();
        println!(
            "{name}: entry {:.1} m/s (path {:.1}° down) | max |u*| lat/lon/col/yaw {} | altitude used {:.1} m (lowest {:.1} m below start) | maneuver height {:.1} m, length {:.1} m",
            speed(&t.nodes[first]), gamma.to_degrees(), umax.join("/"), zmax - zmin, zmax + 60.0, mz.1 - mz.0, mx.1 - mx.0
        );
    }
}
