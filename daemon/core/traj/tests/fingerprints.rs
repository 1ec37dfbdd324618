//! The compiler's speed-ups (issue 16) must not change any result. When they were made, the
//! compiled demo shows and the lockstep show were compared bit for bit before and after
//! (`CompiledTrajectory::fingerprint` on the development machine: demo 0x503a1cbc292bb071,
//! roll-29 0x6065e3fcb046fea3, lockstep show 0xa43c1973b94edd35). Those values are not pinned
//! here: the compiler uses libm (sin, cos, sqrt…), and the suite must pass on any x86-64 machine.
//! What is checked in every run, on one machine: a compile is reproduced bit for bit, with the
//! cruise speed limit handed in by the envelope as with the compile computing it, and the trial
//! shortcuts decide as the full syntheses.

use super::common;
use akro_traj::*;
use common::*;

fn fingerprint(items: &[MissionItem], env: &Envelope) -> u64 {
    compile(items, &ground_start(), &params(), env).expect("compiles").fingerprint()
}

#[test]
fn demo_shows_compile_bit_identical_twice_with_and_without_the_cruise_limit_handed_in() {
    let p = params();
    let env = Envelope::default().with_cruise_limit(&p);
    let limit = env.cruise_speed_limit_m_s.unwrap();
    assert_eq!(limit.to_bits(), cruise_speed_limit_m_s(&p, &Envelope::default()).to_bits());
    assert!((25.0..26.5).contains(&limit), "{limit}");
    for items in [demo::show_mission(), demo::show_mission_roll_29()] {
        let (a, b) = (fingerprint(&items, &Envelope::default()), fingerprint(&items, &env));
        println!("fingerprint {a:#018x}");
        assert_eq!(a, b, "a compile is reproduced bit for bit");
    }
    // The limit handed in is the one checked against (a DO_CHANGE_SPEED above it is refused).
    let fast = vec![MissionItem::new(0, cmd::DO_CHANGE_SPEED).with_params([0.0, 20.0, 0.0, 0.0])];
    assert!(compile(&fast, &ground_start(), &p, &env).is_ok());
    let low = Envelope { cruise_speed_limit_m_s: Some(15.0), ..env };
    let e = compile(&fast, &ground_start(), &p, &low).unwrap_err();
    assert!(e.rule == Rule::ControlLimit && e.detail.contains("cruise limit is 15.0 m/s"), "{e}");
}

/// The shortcuts of the trial syntheses against the full ones: `within_margin` decides as
/// `finish_checked`, a path-only synthesis has the same positions, and the nodes' rates are
/// those of the whole-sequence differencing (`samples_with_rates`).
#[test]
fn trial_shortcuts_match_the_full_synthesis() {
    use akro_traj::builder::{Builder, SAMPLES_PER_NODE};
    use akro_traj::segments::{accel, curve, straight};
    use nalgebra::Vector3;
    let p = params();
    let env = Envelope::default();
    let flown = |path_only: bool, v: f64, dchi: f64| {
        let start = Vector3::new(0.0, 0.0, -100.0);
        let mut b = if path_only { Builder::path_only(&p, &env, start, 0.3, MoveKind::Hover) } else { Builder::new(&p, &env, start, 0.3, MoveKind::Hover) };
        accel::change_speed(&mut b, v, 0.0, MoveKind::Accelerate);
        straight::straight(&mut b, MoveKind::Straight, v);
        curve::curve(&mut b, dchi, 0.5);
        b.hold_samples(SAMPLES_PER_NODE);
        b
    };
    let (mut ok, mut over) = (0, 0);
    for v in [5.0, 12.0, 20.0, 24.0, 26.0, 27.0, 29.0] {
        for dchi in [0.4, -1.2, 2.5] {
            let full = flown(false, v, dchi);
            let path = flown(true, v, dchi);
            assert!(full.samples.iter().zip(&path.samples).all(|(a, b)| a.pos == b.pos), "{v} {dchi}");
            let rates = full.samples_with_rates();
            let within = flown(false, v, dchi).within_margin();
            let (nodes, worst) = full.finish_checked();
            assert_eq!(within, worst.is_none(), "{v} {dchi}");
            if within { ok += 1 } else { over += 1 }
            for (k, n) in nodes.iter().enumerate() {
                let i = k * SAMPLES_PER_NODE;
                if i < rates.len() {
                    assert_eq!(n.omega_b_rad_s, <[f64; 3]>::from(rates[i].1), "{v} {dchi} node {k}");
                }
            }
        }
    }
    // Both outcomes are exercised.
    assert!(ok > 0 && over > 0, "{ok} within, {over} beyond");
}
