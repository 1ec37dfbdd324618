//! Time and track budget of the demo show (`demo::show_mission`), per item or, with `moves`, per
//! move: duration, track length, altitude in/out, lowest point, end position and speed
//! (development aid: `cargo run --release -p akro-traj --example budget [-- moves]`).
use akro_params::HeliParams;
use akro_traj::*;

fn main() {
    let p = HeliParams::akroheli();
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    let per_move = std::env::args().any(|a| a == "moves");
    let t = compile(&demo::show_mission(), &start, &p, &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    println!("duration {:.1} s, {} nodes", t.duration_s(), t.nodes.len());
    // Group consecutive nodes by item (or by move with `moves`).
    let key = |n: &Node| if per_move { (n.item_seq, Some(n.m.id as u16)) } else { (n.item_seq, None) };
    let mut i = 0;
    let (mut total_track, mut total_t) = (0.0, 0.0);
    while i < t.nodes.len() {
        let k = key(&t.nodes[i]);
        let mut j = i;
        while j + 1 < t.nodes.len() && key(&t.nodes[j + 1]) == k {
            j += 1;
        }
        let seg = &t.nodes[i..=j];
        let prev = if i > 0 { &t.nodes[i - 1] } else { &t.nodes[i] };
        let mut track = 0.0;
        let mut last = prev.pos_ned_m;
        for n in seg {
            track += ((n.pos_ned_m[0] - last[0]).powi(2) + (n.pos_ned_m[1] - last[1]).powi(2) + (n.pos_ned_m[2] - last[2]).powi(2)).sqrt();
            last = n.pos_ned_m;
        }
        let dur = seg.last().unwrap().t_s - prev.t_s;
        let low = seg.iter().map(|n| -n.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
        let e = seg.last().unwrap();
        let v = e.vel_ned_m_s;
        println!(
            "item {:>4} {:<14} {:6.1} s {:6.0} m  alt {:5.1} -> {:5.1} (low {:5.1})  end ({:6.1},{:6.1}) speed {:4.1}",
            k.0.map_or("-".to_string(), |s| s.to_string()),
            if per_move { format!("{:?}", e.m.kind) } else { String::new() },
            dur,
            track,
            -prev.pos_ned_m[2],
            -e.pos_ned_m[2],
            low,
            e.pos_ned_m[0],
            e.pos_ned_m[1],
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        );
        total_track += track;
        total_t += dur;
        i = j + 1;
    }
    println!("total {total_t:.1} s, {total_track:.0} m of track");
}
