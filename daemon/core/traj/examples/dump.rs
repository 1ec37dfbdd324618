//! Prints a compiled mission (development aid): `cargo run --example dump -p akro-traj`.
use akro_params::HeliParams;
use akro_traj::*;

fn main() {
    let p = HeliParams::akroheli();
    let n = f64::NAN;
    let items = vec![
        MissionItem::new(0, cmd::NAV_TAKEOFF).at([n, n, -10.0]),
        MissionItem::new(1, cmd::NAV_WAYPOINT).with_params([0.0, 0.0, 0.0, f32::NAN]).at([60.0, 0.0, -10.0]),
        MissionItem::new(2, cmd::NAV_WAYPOINT).with_params([0.0, 0.0, 0.0, f32::NAN]).at([60.0, 50.0, -10.0]),
        MissionItem::new(3, cmd::NAV_WAYPOINT).with_params([0.0, 0.0, 0.0, f32::NAN]).at([0.0, 50.0, -12.0]),
        MissionItem::new(4, cmd::NAV_LOITER_TIME).with_params([3.0, 0.0, 0.0, 90.0]),
        MissionItem::new(5, cmd::NAV_LAND),
    ];
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    let t = compile(&items, &start, &p, &Envelope::default()).unwrap();
    println!("nodes {} duration {:.1} s items {:?}", t.nodes.len(), t.duration_s(), t.item_end_node);
    let mut last = None;
    for (i, nd) in t.nodes.iter().enumerate() {
        if last != Some(nd.m.id) || i % 25 == 0 {
            println!(
                "{i:4} t={:6.1} {:?}#{} pos=({:6.1},{:6.1},{:6.1}) v=({:5.1},{:5.1},{:5.1}) w=({:6.3},{:6.3},{:6.3}) u=({:6.3},{:6.3},{:6.3},{:6.3}) a={:?} item={:?}",
                nd.t_s, nd.m.kind, nd.m.id, nd.pos_ned_m[0], nd.pos_ned_m[1], nd.pos_ned_m[2], nd.vel_ned_m_s[0], nd.vel_ned_m_s[1], nd.vel_ned_m_s[2],
                nd.omega_b_rad_s[0], nd.omega_b_rad_s[1], nd.omega_b_rad_s[2], nd.u_nom[0], nd.u_nom[1], nd.u_nom[2], nd.u_nom[3],
                nd.alpha_bx.map(|x| (x * 1000.0).round() / 1000.0), nd.item_seq
            );
            last = Some(nd.m.id);
        }
    }
}
