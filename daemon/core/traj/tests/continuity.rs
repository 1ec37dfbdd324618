//! Closing state of every segment: the nominal controls u* are continuous at segment joins of
//! the show mission (no jump > 0.05 per 50 Hz tick), and the collective keeps its margin.

use super::common;
use akro_traj::*;
use common::*;

#[test]
fn show_mission_nominal_controls_are_continuous_at_joins() {
    let t = compile(&demo::show_mission(), &ground_start(), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(joins_are_continuous(&t) > 20);
}

#[test]
fn dive_speed_gain_joins_are_continuous() {
    // The aileron roll at its thesis entry speed (29 m/s): level speed gain, dive, fade-in,
    // roll, recovery, deceleration.
    let m = vec![item(0, cmd::AILERON_ROLL, [0.0, 1.0, 1.0, 0.0]), wp(1, 900.0, 0.0, 30.0)];
    let t = compile(&m, &hover_start(110.0), &params(), &Envelope::default()).unwrap_or_else(|e| panic!("{e}"));
    assert!(t.nodes.iter().any(|n| n.vel_ned_m_s[2] > 3.0 && n.m.kind == MoveKind::SpeedGain), "no dive");
    assert!(joins_are_continuous(&t) >= 6);
}

/// Largest 50 Hz step of u* around every segment join ≤ 0.05 and |u*_col| ≤ 0.9 everywhere;
/// returns the number of joins.
fn joins_are_continuous(t: &CompiledTrajectory) -> usize {
    let refs = replay(t);
    assert!(refs.len() > 10 * t.nodes.len() - 20, "{}", refs.len());
    let mut joins = 0;
    let mut worst = (0.0f64, 0usize, 0usize);
    for (i, w) in refs.windows(2).enumerate() {
        if w[0].m.id == w[1].m.id {
            continue;
        }
        joins += 1;
        // The join and the ticks around it (the spline spans nodes k−2..k+3).
        for j in i.saturating_sub(25)..(i + 25).min(refs.len() - 1) {
            for ch in 0..4 {
                let du = (refs[j + 1].u_nom[ch] - refs[j].u_nom[ch]).abs();
                if du > worst.0 {
                    worst = (du, j, ch);
                }
            }
        }
    }
    let (du, j, ch) = worst;
    println!("{joins} joins, largest u* step {du:.4} (channel {ch}, {:?} → {:?})", refs[j].m.kind, refs[j + 1].m.kind);
    assert!(du <= 0.05, "u*[{ch}] jumps by {du:.3} at {:?} → {:?}, t = {:.2} s", refs[j].m.kind, refs[j + 1].m.kind, refs[j].t_s);
    // Everywhere: the collective within the ±0.9 margin.
    let col = t.nodes.iter().map(|n| n.u_nom[2].abs()).fold(0.0, f64::max);
    assert!(col <= 0.9 + 1e-9, "max |u*_col| {col}");
    joins
}
