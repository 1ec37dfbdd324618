//! The trajectory generator FSM (Fig. 7.2): CalculateS with c_pos/c_time (eqs. 7.7–7.17),
//! anchoring (eqs. 7.1–7.6), re-anchoring (7.3) and bad inputs.

use super::common;
use akro_traj::*;
use common::*;

/// Takeoff, then one long straight leg at 12 m/s (c̃_pos = 1 there).
fn straight_mission() -> CompiledTrajectory {
    let m = vec![takeoff(0, 10.0), item(1, cmd::DO_CHANGE_SPEED, [0.0, 12.0, 0.0, 0.0]), wp(2, 400.0, 0.0, 10.0)];
    compile(&m, &ground_start(), &params(), &Envelope::default()).unwrap()
}

/// Steps following the reference exactly until the reference speed reaches 12 m/s.
fn advance_to_cruise(g: &mut TrajectoryGenerator) -> Reference {
    let mut r = g.step([0.0; 3], [0.0; 3]);
    while r.u_x_m_s < 11.99 {
        r = g.step(r.pos_ned_m, r.vel_ned_m_s);
    }
    r
}

#[test]
fn c_pos_and_c_time_follow_eq_7_10() {
    let t = straight_mission();
    let mut g = TrajectoryGenerator::new(t, 0.02);
    let mut r = g.step([0.0; 3], [0.0; 3]);
    assert_eq!((r.c_pos, r.c_time), (0.0, 1.0), "on the ground / hover: time only");
    let mut seen_mid = false;
    while r.u_x_m_s < 11.99 {
        r = g.step(r.pos_ned_m, r.vel_ned_m_s);
        assert!((r.c_pos + r.c_time - 1.0).abs() < 1e-12, "eq. 7.12");
        if r.m.kind == MoveKind::Accelerate && r.u_x_m_s > 4.0 && r.u_x_m_s < 9.0 && r.c_pos > 0.0 {
            // eq. 7.10 evaluated with u*_X at node k (slightly behind the reconstructed speed).
            let k_speed = g.nodes()[r.node_k].u_x_m_s;
            assert!((r.c_pos - (k_speed - 2.0) / 8.0).abs() < 1e-9);
            seen_mid = true;
        }
    }
    assert!(seen_mid);
    let r = g.step(r.pos_ned_m, r.vel_ned_m_s);
    assert_eq!(r.c_pos, 1.0, "straight flight above 10 m/s: position only");
}

#[test]
fn s_pos_moves_the_reference_with_the_helicopter_within_eq_7_17() {
    let t = straight_mission();
    let mut ahead = TrajectoryGenerator::new(t.clone(), 0.02);
    let mut behind = TrajectoryGenerator::new(t.clone(), 0.02);
    let mut timed = TrajectoryGenerator::new(t, 0.02);
    let ra = advance_to_cruise(&mut ahead);
    let rb = advance_to_cruise(&mut behind);
    let rt = advance_to_cruise(&mut timed);
    assert_eq!(ra.node_k, rt.node_k);
    let (mut pa, mut pb, mut pt) = (ra.pos_ned_m, rb.pos_ned_m, rt.pos_ned_m);
    for _ in 0..200 {
        // The helicopter flies 3 m ahead of / behind its reference; NaN estimate = time only.
        let a = ahead.step([pa[0] + 3.0, pa[1], pa[2]], [12.0, 0.0, 0.0]);
        let b = behind.step([pb[0] - 3.0, pb[1], pb[2]], [12.0, 0.0, 0.0]);
        let c = timed.step([f64::NAN; 3], [f64::NAN; 3]);
        pa = a.pos_ned_m;
        pb = b.pos_ned_m;
        pt = c.pos_ned_m;
        assert!(a.s >= 0.0 && a.s < 1.0 && b.s >= 0.0 && b.s < 1.0);
    }
    println!("after 4 s: ahead {:.1} m, timed {:.1} m, behind {:.1} m", pa[0], pt[0], pb[0]);
    // The reference follows the helicopter, but at most at twice / half the nominal pace.
    assert!(pa[0] > pt[0] + 2.0 && pb[0] < pt[0] - 2.0);
    let dist_t = pt[0] - rt.pos_ned_m[0];
    assert!(pa[0] - ra.pos_ned_m[0] <= 2.0 * dist_t + 2.5 && pb[0] - rb.pos_ned_m[0] >= 0.5 * dist_t - 2.5);
}

#[test]
fn anchoring_moves_and_rotates_the_trajectory() {
    let m = vec![wp(0, 50.0, 0.0, 10.0)];
    let t = compile(&m, &hover_start(10.0), &params(), &Envelope::default()).unwrap();
    let end = *t.nodes.last().unwrap();
    assert!((end.pos_ned_m[0] - 50.0).abs() < 0.5);
    // eqs. 7.1–7.6: R at the helicopter (100, 50, −30), 1R along its heading (east).
    let mut g = TrajectoryGenerator::new_anchored_at_heli(t, 0.02, std::f64::consts::FRAC_PI_2);
    let mut r = g.step([100.0, 50.0, -30.0], [0.0; 3]);
    assert!((r.pos_ned_m[0] - 100.0).abs() < 1e-9 && (r.pos_ned_m[2] + 30.0).abs() < 1e-9);
    while !g.finished() {
        r = g.step(r.pos_ned_m, r.vel_ned_m_s);
    }
    assert!((r.pos_ned_m[0] - 100.0).abs() < 0.5 && (r.pos_ned_m[1] - 100.0).abs() < 0.5, "{:?}", r.pos_ned_m);
    // Heading rotated with R: the nose points east at the end.
    let q = r.q_eb;
    let yaw = (2.0 * (q[0] * q[3] + q[1] * q[2])).atan2(1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
    assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-6);
}

#[test]
fn reanchor_moves_the_path_to_the_helicopter() {
    let t = compile(&aerobatic_mission(), &hover_start(130.0), &params(), &Envelope::default()).unwrap();
    let mut g = TrajectoryGenerator::new(t, 0.02);
    let mut r = g.step([0.0, 0.0, -60.0], [0.0; 3]);
    while !(r.m.kind == MoveKind::Recovery) {
        r = g.step(r.pos_ned_m, r.vel_ned_m_s);
    }
    // After the loop the estimate is 7 m off (GPS step, 7.3): re-anchor there.
    let est = [r.pos_ned_m[0] + 5.0, r.pos_ned_m[1] - 5.0, r.pos_ned_m[2]];
    g.reanchor(est);
    let r2 = g.step(est, r.vel_ned_m_s);
    let d = ((r2.pos_ned_m[0] - est[0]).powi(2) + (r2.pos_ned_m[1] - est[1]).powi(2)).sqrt();
    assert!(d < 0.5, "{d}");
    g.reanchor([f64::NAN, 0.0, 0.0]); // ignored
    let r3 = g.step(r2.pos_ned_m, r2.vel_ned_m_s);
    assert!(r3.pos_ned_m.iter().all(|v| v.is_finite()));
}

#[test]
fn bad_inputs_never_propagate() {
    let t = straight_mission();
    let mut g = TrajectoryGenerator::new(t, f64::NAN);
    for i in 0..3000 {
        let est = if i % 7 == 0 { [f64::INFINITY, f64::NAN, 0.0] } else { [1e9, -1e9, 0.0] };
        let r = g.step(est, [f64::NAN; 3]);
        assert!(r.pos_ned_m.iter().chain(r.q_eb.iter()).chain(r.u_nom.iter()).all(|v| v.is_finite()));
        assert!(r.s >= 0.0 && r.s < 1.0);
    }
    let h = TrajectoryGenerator::hover_at([f64::NAN; 3], f64::INFINITY, false, &params(), 0.02);
    assert!(h.finished());
}
