//! Property test: random valid missions compile, end in hover (or on the ground after a
//! landing) and never leave the envelope.

use super::common;
use akro_traj::*;
use common::*;
use proptest::prelude::*;

#[derive(Debug, Clone)]
enum Step {
    Wp(f64, f64, f64, f32),
    Speed(f32),
    Loiter(f32, f32),
    Turns(f32, u8, f32),
    Yaw(f32),
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        4 => (-250.0..250.0f64, -250.0..250.0f64, 5.0..50.0f64, prop_oneof![Just(0.0f32), 0.0..4.0f32]).prop_map(|(n, e, a, h)| Step::Wp(n, e, a, h)),
        1 => (1.0..22.0f32).prop_map(Step::Speed),
        1 => (0.0..5.0f32, prop_oneof![Just(f32::NAN), 0.0..360.0f32]).prop_map(|(t, h)| Step::Loiter(t, h)),
        1 => (0.5..2.0f32, 0..4u8, prop_oneof![-40.0..-3.0f32, 3.0..40.0f32]).prop_map(|(t, m, r)| Step::Turns(t, m, r)),
        1 => (0.0..360.0f32).prop_map(Step::Yaw),
    ]
}

fn mission(alt: f64, steps: &[Step], end_land: bool) -> Vec<MissionItem> {
    let mut v = vec![takeoff(0, alt)];
    let mut last = (0.0, 0.0, alt);
    for s in steps {
        let seq = v.len() as u16;
        match *s {
            Step::Wp(n, e, a, h) => {
                // Keep consecutive points apart (zero-length legs are refused by design).
                let (n, e) = if ((n - last.0).powi(2) + (e - last.1).powi(2)).sqrt() < 5.0 { (n + 10.0, e) } else { (n, e) };
                v.push(MissionItem::new(seq, cmd::NAV_WAYPOINT).with_params([h, 0.0, 0.0, f32::NAN]).at([n, e, -a]));
                last = (n, e, a);
            }
            Step::Speed(u) => v.push(item(seq, cmd::DO_CHANGE_SPEED, [0.0, u, 0.0, 0.0])),
            Step::Loiter(t, h) => v.push(item(seq, cmd::NAV_LOITER_TIME, [t, 0.0, 0.0, h])),
            Step::Turns(t, m, r) => v.push(item(seq, cmd::NAV_LOITER_TURNS, [t, m as f32, r, 0.0])),
            Step::Yaw(a) => v.push(item(seq, cmd::CONDITION_YAW, [a, 0.0, 0.0, 0.0])),
        }
    }
    if end_land {
        let seq = v.len() as u16;
        v.push(land(seq));
    }
    v
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    #[test]
    fn random_valid_missions_compile_and_stay_in_the_envelope(alt in 5.0..40.0f64, steps in prop::collection::vec(step(), 1..7), end_land: bool) {
        let items = mission(alt, &steps, end_land);
        let env = Envelope::default();
        let t = compile(&items, &ground_start(), &params(), &env);
        prop_assert!(t.is_ok(), "{:?}\n{:?}", t.as_ref().err(), items);
        let t = t.unwrap();
        let last = t.nodes.last().unwrap();
        // Ends in hover (or on the ground after a landing): at rest.
        prop_assert!(last.vel_ned_m_s.iter().all(|v| v.abs() < 1e-6), "{:?}", last.vel_ned_m_s);
        prop_assert!(last.omega_b_rad_s.iter().all(|v| v.abs() < 1e-6));
        prop_assert_eq!(t.ends_on_ground, end_land);
        prop_assert_eq!(last.m.kind, if end_land { MoveKind::Ground } else { MoveKind::Hover });
        // Every item reached, in order.
        let seqs: Vec<u16> = t.item_end_node.iter().map(|x| x.0).collect();
        prop_assert_eq!(seqs, (0..items.len() as u16).collect::<Vec<_>>());
        for n in &t.nodes {
            let v = n.vel_ned_m_s;
            let vh = (v[0] * v[0] + v[1] * v[1]).sqrt();
            prop_assert!(vh <= env.max_fwd_speed_m_s + 1e-6);
            prop_assert!(-v[2] <= env.max_climb_m_s + 1e-6 && v[2] <= env.max_descent_m_s + 1e-6);
            prop_assert!(n.omega_b_rad_s.iter().all(|w| w.abs() <= env.max_rate_rad_s));
            prop_assert!(n.u_nom.iter().all(|u| u.abs() <= 1.0));
            let q = n.q_xe;
            let bank = (2.0 * (q[0] * q[1] + q[2] * q[3])).atan2(1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]));
            prop_assert!(bank.abs() <= env.max_bank_rad + 1e-6, "bank {}", bank);
            let flying = !matches!(n.m.kind, MoveKind::Ground | MoveKind::Takeoff | MoveKind::Land);
            if flying {
                prop_assert!(-n.pos_ned_m[2] >= env.floor_agl_m - 0.05, "{:?} at {:?}", n.m.kind, n.pos_ned_m);
            }
        }
    }
}
