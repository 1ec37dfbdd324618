//! Height and speed at the end of every move of one aerobatic item (development aid).
use akro_params::HeliParams;
use akro_traj::*;

fn main() {
    let p = HeliParams::akroheli();
    let args: Vec<f32> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let c = args.first().copied().unwrap_or(31001.0) as u16;
    let mut items = vec![MissionItem::new(0, c).with_params([args.get(1).copied().unwrap_or(0.0), 1.0, 1.0, 0.0])];
    if let Some(&c2) = args.get(2) {
        items.push(MissionItem::new(1, c2 as u16).with_params([0.0, 1.0, 1.0, 0.0]));
    }
    let start = StartState { pos_ned_m: [0.0, 0.0, -60.0], yaw_rad: 0.0, on_ground: false };
    let env = Envelope { aerobatic_floor_agl_m: -1000.0, floor_agl_m: -1000.0, ..Default::default() };
    let t = compile(&items, &start, &p, &env).unwrap_or_else(|e| panic!("{e}"));
    for w in t.nodes.windows(2).filter(|w| w[0].m.id != w[1].m.id).map(|w| &w[0]).chain(t.nodes.last()) {
        let v = w.vel_ned_m_s;
        println!("{:6.1} s {:?}: end x {:.1} z {:.1}, v ({:.1}, {:.1}, {:.1}) u* {:?}", w.t_s, w.m.kind, w.pos_ned_m[0], w.pos_ned_m[2], v[0], v[1], v[2], w.u_nom.map(|u| (u * 100.0).round() / 100.0));
    }
}
