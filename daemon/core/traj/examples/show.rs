//! Compiles the show mission and prints its item timeline (development aid).
use akro_params::HeliParams;
use akro_traj::*;

fn main() {
    let p = HeliParams::akroheli();
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    match compile(&demo::show_mission(), &start, &p, &Envelope::default()) {
        Ok(t) => {
            println!("nodes {} duration {:.1} s ends_on_ground {}", t.nodes.len(), t.duration_s(), t.ends_on_ground);
            for (seq, k) in &t.item_end_node {
                let n = &t.nodes[*k];
                println!("item {seq:2} reached at t={:6.1} s pos=({:7.1},{:7.1},{:6.1}) inverted={}", n.t_s, n.pos_ned_m[0], n.pos_ned_m[1], n.pos_ned_m[2], n.inverted);
            }
            let r = t.nodes.iter().map(|n| (n.pos_ned_m[0].powi(2) + n.pos_ned_m[1].powi(2)).sqrt()).fold(0.0, f64::max);
            let umax = t.nodes.iter().map(|n| n.u_nom.iter().fold(0.0f64, |a, u| a.max(u.abs()))).fold(0.0, f64::max);
            println!("max range {r:.0} m, min altitude after takeoff {:.1}, max |u*| {umax:.2}", t.nodes.iter().filter(|n| n.t_s > 40.0).map(|n| -n.pos_ned_m[2]).fold(f64::MAX, f64::min));
            let mut sat = std::collections::BTreeMap::new();
            for n in &t.nodes {
                for (i, u) in n.u_nom.iter().enumerate() {
                    if u.abs() > 0.95 {
                        *sat.entry((format!("{:?}", n.m.kind), i)).or_insert(0) += 1;
                    }
                }
            }
            println!("nodes with |u*| > 0.95 (kind, channel): {sat:?}");
        }
        Err(e) => println!("refused: {e}"),
    }
}
