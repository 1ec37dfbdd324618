//! Acceptance: loop, aileron roll and hammerhead at thesis rates (gyro clipping included), with
//! the plant's GPS stepping 5–10 m after the aerobatics; with and without the commanded-rate aid.
use super::common;
use common::*;

struct Figures {
    /// Attitude NEES (3 dof) at the sample instants of `NEES_AT`.
    att_nees: Vec<f64>,
    max_att: f64,
    max_att_by_maneuver: [f64; 3],
    /// Largest error in [end + 3 s, next segment group) per maneuver.
    after3_by_maneuver: [f64; 3],
    max_pos_step: f64,
    max_pos_err: f64,
    max_gps_offset: f64,
    clipped_ticks: u64,
}

/// (segment, fraction of it): mid-loop, mid-roll (clipped), mid yaw turn (clipped), after.
const NEES_AT: [(usize, f64); 5] = [(3, 0.5), (7, 0.5), (13, 0.5), (16, 0.9), (18, 0.5)];

fn show(name: &str, f: &Figures) {
    println!(
        "{name}: max att err {:.4} rad (loop {:.4}, roll {:.4}, hammerhead {:.4}); 3 s after: {:.4} / {:.4} / {:.4} rad",
        f.max_att, f.max_att_by_maneuver[0], f.max_att_by_maneuver[1], f.max_att_by_maneuver[2],
        f.after3_by_maneuver[0], f.after3_by_maneuver[1], f.after3_by_maneuver[2]
    );
    println!(
        "  max pos step {:.3} m/tick, max pos err {:.2} m, max GPS aero offset {:.2} m, clipped ticks {}",
        f.max_pos_step, f.max_pos_err, f.max_gps_offset, f.clipped_ticks
    );
}

fn fly(aid: Option<AidModel>, seed: u64, mag_denied: bool) -> Figures {
    let (segs, man) = aero_script();
    let mut run = Run::new(segs, hover_at(40.0, 0.0), 50.0, seed);
    run.aid = aid;
    let starts = run.script.seg_start_s.clone();
    let total = run.script.total_s();
    let end_of = |i: usize| starts.get(i + 1).copied().unwrap_or(total);
    let mut f = Figures {
        att_nees: vec![],
        max_att: 0.0,
        max_att_by_maneuver: [0.0; 3],
        after3_by_maneuver: [0.0; 3],
        max_pos_step: 0.0,
        max_pos_err: 0.0,
        max_gps_offset: 0.0,
        clipped_ticks: 0,
    };
    let mut prev_err: Option<V3> = None;
    let windows: Vec<(f64, f64)> = man.iter().map(|&(a, b)| (starts[a], end_of(b))).collect();
    while (run.script.t_us as f64) * 1e-6 < total - 0.05 {
        let (tick, _, sol) = run.step(&mut |t, fr| {
            if mag_denied && windows.iter().any(|&(a, b)| t >= a && t <= b) {
                fr.mag_b_gauss = None;
            }
        });
        let t = tick.truth.time_us as f64 * 1e-6;
        let e = error(&sol, &tick.truth);
        let off = run.sensors.gps_aero_offset_m();
        f.max_gps_offset = f.max_gps_offset.max(off[0].hypot(off[1]));
        if t < 30.0 {
            continue; // initial convergence (the rotation about the field axis needs motion)
        }
        for &(seg, frac) in NEES_AT.iter() {
            let ts = starts[seg] + frac * (end_of(seg) - starts[seg]);
            if (t - ts).abs() < 0.0099 {
                let p = run.ekf.covariance().fixed_view::<3, 3>(akro_nav::state::ATT, akro_nav::state::ATT).into_owned();
                f.att_nees.push((e.att.transpose() * p.try_inverse().unwrap() * e.att)[0]);
            }
        }
        let v = sol.valid;
        // Without the magnetometer the attitude σ may honestly exceed the validity limit.
        assert!(mag_denied || v.all(), "invalid at {t:.2}: {v:?}");
        let a = e.att.norm();
        f.max_att = f.max_att.max(a);
        f.max_pos_err = f.max_pos_err.max(e.pos.norm());
        if let Some(pe) = prev_err {
            f.max_pos_step = f.max_pos_step.max((e.pos - pe).norm());
        }
        prev_err = Some(e.pos);
        for (k, &(first, last)) in man.iter().enumerate() {
            let (t0, t1) = (starts[first], end_of(last));
            // The next maneuver's entry (or the end) bounds the "after" window.
            let next = if k < 2 { starts[man[k + 1].0] } else { total };
            if t >= t0 && t < t1 {
                f.max_att_by_maneuver[k] = f.max_att_by_maneuver[k].max(a);
            } else if t >= t1 + 3.0 && t < next {
                f.after3_by_maneuver[k] = f.after3_by_maneuver[k].max(a);
            }
        }
    }
    f.clipped_ticks = run.ekf.status().counters.gyro_clipped;
    f
}

#[test]
fn aerobatic_sequence_keeps_attitude_and_position() {
    let aid = Some(AidModel { lead_s: 0.04, scale: 1.05 });
    let aided = fly(aid, 3, false);
    let raw = fly(None, 3, false);
    show("with rate aid", &aided);
    show("without aid", &raw);
    for f in [&aided, &raw] {
        assert!(f.clipped_ticks > 50, "the script must clip the gyro: {}", f.clipped_ticks);
        assert!(f.max_gps_offset >= 5.0, "the plant GPS must step after the aerobatics");
        assert!(f.max_pos_step < 2.0, "position step {} m", f.max_pos_step);
        assert!(f.after3_by_maneuver.iter().all(|&a| a < 0.02), "{:?}", f.after3_by_maneuver);
    }
    assert!(aided.max_att <= 0.1, "aided attitude error {}", aided.max_att);
    assert!(aided.max_att_by_maneuver[1] <= raw.max_att_by_maneuver[1], "aid must help in the roll");
}

/// The aid matters most when nothing else observes the attitude during the clipped interval:
/// the same sequence with the magnetometer unavailable during the maneuvers.
#[test]
fn rate_aid_bounds_the_attitude_error_without_magnetometer() {
    let aided = fly(Some(AidModel { lead_s: 0.04, scale: 1.05 }), 3, true);
    let raw = fly(None, 3, true);
    show("no mag in maneuvers, with rate aid", &aided);
    show("no mag in maneuvers, without aid", &raw);
    assert!(aided.max_att_by_maneuver[1] < 0.7 * raw.max_att_by_maneuver[1], "roll: aid {} vs none {}", aided.max_att_by_maneuver[1], raw.max_att_by_maneuver[1]);
    assert!(aided.max_att < 0.5 * raw.max_att, "aid {} vs none {}", aided.max_att, raw.max_att);
    assert!(aided.max_pos_step < 2.0, "aided position step {}", aided.max_pos_step);
    assert!(aided.after3_by_maneuver.iter().all(|&a| a < 0.02), "{:?}", aided.after3_by_maneuver);
}

/// The acceptance over 20 seeds, and the attitude consistency through the clipped maneuvers.
#[test]
fn aerobatics_over_twenty_seeds() {
    let seeds = 20;
    let (mut worst_att, mut worst_after, mut worst_step) = (0.0f64, 0.0f64, 0.0f64);
    let mut nees = [0.0; NEES_AT.len()];
    for seed in 100..100 + seeds {
        let f = fly(Some(AidModel { lead_s: 0.04, scale: 1.05 }), seed, false);
        worst_att = worst_att.max(f.max_att);
        worst_after = worst_after.max(f.after3_by_maneuver.iter().cloned().fold(0.0, f64::max));
        worst_step = worst_step.max(f.max_pos_step);
        assert_eq!(f.att_nees.len(), NEES_AT.len());
        for (s, v) in nees.iter_mut().zip(&f.att_nees) {
            *s += v / seeds as f64;
        }
    }
    let n = seeds as f64;
    let (lo, hi) = (chi2_quantile(3.0 * n, -1.959964) / n, chi2_quantile(3.0 * n, 1.959964) / n);
    println!("20 seeds: worst att err {worst_att:.4} rad, worst 3 s after {worst_after:.4} rad, worst pos step {worst_step:.3} m");
    println!("attitude NEES (mid-loop, mid-roll, mid-yaw-turn, after, hover) {nees:.2?}, 95 % bounds [{lo:.2}, {hi:.2}]");
    assert!(worst_att <= 0.1 && worst_after < 0.02 && worst_step < 2.0);
    // Never overconfident; the clipping inflation may make it conservative (below the bound).
    assert!(nees.iter().all(|&v| v < hi && v > 0.5 * lo), "attitude NEES {nees:?}");
}
