//! Continuity at joins, attitude vs integrated rates, and the 50 Hz reconstruction error from
//! the 0.2 s nodes, for every segment type (regular and aerobatic missions).

use super::common;
use akro_traj::builder::Sample;
use akro_traj::*;
use common::*;
use nalgebra::{UnitQuaternion, Vector3};
use std::collections::BTreeMap;

type Uq = UnitQuaternion<f64>;
type V3 = Vector3<f64>;

fn q(a: [f64; 4]) -> Uq {
    Uq::new_normalize(nalgebra::Quaternion::new(a[0], a[1], a[2], a[3]))
}

/// Per move kind: worst attitude error of the integrated rates over one move.
fn check_continuity(samples: &[(Sample, V3)]) -> BTreeMap<String, f64> {
    let dt = DT_SAMPLE_S;
    let mut worst: BTreeMap<String, f64> = BTreeMap::new();
    let mut seg_start = 0;
    for i in 1..samples.len() {
        let (a, wa) = &samples[i - 1];
        let (b, wb) = &samples[i];
        // Position: consistent with the velocity (trapezoid) within 2 cm per tick.
        let dp = (b.pos - a.pos - (a.vel + b.vel) * (0.5 * dt)).norm();
        assert!(dp < 0.02, "position jump {dp} at t={} ({:?}→{:?})", b.t, a.m.kind, b.m.kind);
        // Velocity: no step (≤ 4 g per tick).
        let dv = (b.vel - a.vel).norm();
        assert!(dv < 40.0 * dt, "velocity jump {dv} at t={} ({:?}→{:?})", b.t, a.m.kind, b.m.kind);
        // Attitude: no step beyond the rate limit.
        let da = a.q_eb.angle_to(&b.q_eb);
        assert!(da < 2.12 * dt, "attitude jump {da} at t={} ({:?}→{:?})", b.t, a.m.kind, b.m.kind);
        // Rates C1: the change per tick stays below 6 rad/s² · dt.
        let dw = (wb - wa).norm();
        assert!(dw < 6.0 * dt, "rate step {dw} at t={} ({:?}→{:?})", b.t, a.m.kind, b.m.kind);
        if b.m.id != a.m.id || i + 1 == samples.len() {
            let end = if b.m.id != a.m.id { i - 1 } else { i };
            // Integrate the nominal rates over the move from its first attitude.
            let mut qi = samples[seg_start].0.q_eb;
            for j in seg_start..end {
                let w = (samples[j].1 + samples[j + 1].1) * (0.5 * dt);
                qi *= Uq::from_scaled_axis(w);
            }
            let err = qi.angle_to(&samples[end].0.q_eb);
            let e = worst.entry(format!("{:?}", samples[seg_start].0.m.kind)).or_insert(0.0);
            *e = e.max(err);
            seg_start = end;
        }
    }
    worst
}

#[derive(Default, Debug)]
struct Err {
    max: f64,
    sq: f64,
    n: usize,
}
impl Err {
    fn add(&mut self, e: f64) {
        self.max = self.max.max(e);
        self.sq += e * e;
        self.n += 1;
    }
    fn rms(&self) -> f64 {
        (self.sq / self.n.max(1) as f64).sqrt()
    }
}

/// Replays in time (c_pos = 0, NaN estimates) and compares every tick with the 50 Hz synthesis.
fn reconstruction(traj: &CompiledTrajectory, samples: &[(Sample, V3)]) -> BTreeMap<&'static str, (Err, Err)> {
    let mut g = TrajectoryGenerator::new(traj.clone(), DT_SAMPLE_S);
    let mut out: BTreeMap<&'static str, (Err, Err)> = BTreeMap::new();
    for (s, w) in samples.iter() {
        let r = g.step([f64::NAN; 3], [f64::NAN; 3]);
        assert!((r.t_s - s.t).abs() < 1e-6, "{} vs {}", r.t_s, s.t);
        let e = [
            ("pos_m", (V3::from(r.pos_ned_m) - s.pos).norm()),
            ("vel_m_s", (V3::from(r.vel_ned_m_s) - s.vel).norm()),
            ("att_rad", q(r.q_eb).angle_to(&s.q_eb)),
            ("rate_p", (r.omega_b_rad_s[0] - w.x).abs()),
            ("rate_q", (r.omega_b_rad_s[1] - w.y).abs()),
            ("rate_r", (r.omega_b_rad_s[2] - w.z).abs()),
        ];
        for (name, v) in e {
            let slot = out.entry(name).or_default();
            if s.m.kind.is_aerobatic() {
                slot.1.add(v)
            } else {
                slot.0.add(v)
            }
        }
    }
    out
}

fn print(name: &str, rec: &BTreeMap<&'static str, (Err, Err)>) {
    for (sig, (reg, aero)) in rec {
        println!("{name} {sig:8}: regular max {:.4} rms {:.4} | aerobatic max {:.4} rms {:.4}", reg.max, reg.rms(), aero.max, aero.rms());
    }
}

#[test]
fn regular_segments_join_continuously_and_reconstruct() {
    let p = params();
    let (t, s) = compile_detailed(&regular_mission(), &ground_start(), &p, &Envelope::default()).expect("compiles");
    let kinds: std::collections::BTreeSet<String> = s.iter().map(|x| format!("{:?}", x.0.m.kind)).collect();
    for k in ["Takeoff", "Hover", "HoverRotate", "Vertical", "Land", "Straight", "Pirouette", "Accelerate", "Decelerate", "Curve", "Circle", "NoseCircle", "TailCircle", "CircleConstHeading", "Ground"] {
        assert!(kinds.contains(k), "missing segment {k}: {kinds:?}");
    }
    let worst = check_continuity(&s);
    println!("attitude vs integrated rates (rad): {worst:?}");
    for (k, e) in &worst {
        assert!(*e <= 0.01, "{k}: {e}");
    }
    let rec = reconstruction(&t, &s);
    print("regular", &rec);
    assert!(rec["pos_m"].0.max < 0.05 && rec["vel_m_s"].0.max < 0.05);
    // 0.0065 rad at the slow turn through waypoint 1 (≈ 2.6 m/s, the swing-out limit): roll
    // and yaw rate build up within one 0.2 s node interval there; elsewhere < 0.005 rad.
    assert!(rec["att_rad"].0.max < 0.008);
    for r in ["rate_p", "rate_q", "rate_r"] {
        assert!(rec[r].0.rms() < 0.01, "{r}");
    }
}

#[test]
fn aerobatic_segments_join_continuously_and_reconstruct() {
    let p = params();
    let (t, s) = compile_detailed(&aerobatic_mission(), &hover_start(130.0), &p, &Envelope::default()).expect("compiles");
    let kinds: std::collections::BTreeSet<String> = s.iter().map(|x| format!("{:?}", x.0.m.kind)).collect();
    for k in ["Loop", "AileronRoll", "Hammerhead", "ToInverted", "PullOut", "SpeedGain", "FadeIn", "Recovery"] {
        assert!(kinds.contains(k), "missing segment {k}: {kinds:?}");
    }
    assert!(t.nodes.iter().any(|n| n.inverted && n.m.kind == MoveKind::Straight), "inverted straight flight");
    let worst = check_continuity(&s);
    println!("attitude vs integrated rates (rad): {worst:?}");
    for (k, e) in &worst {
        assert!(*e <= 0.01, "{k}: {e}");
    }
    let rec = reconstruction(&t, &s);
    print("aerobatic", &rec);
    for r in ["rate_p", "rate_q", "rate_r"] {
        assert!(rec[r].1.rms() <= 0.05, "{r}: {}", rec[r].1.rms());
    }
    // Peak nominal rates keep the margin below the 2.12 rad/s gyro range.
    let wmax = s.iter().map(|x| x.1.abs().max()).fold(0.0, f64::max);
    println!("peak nominal rate {wmax:.3} rad/s");
    assert!(wmax <= Envelope::default().max_rate_rad_s + 1e-9 && wmax < 2.12);
}
