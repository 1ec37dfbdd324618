//! Climb in forward flight: straight along the current track at constant horizontal speed while
//! the climb rate follows eqs. 6.5–6.6 (ramp at the vertical acceleration limit, hold, ramp
//! down), as the vertical segment does in hover (6.3.3). Used after an aerobatic maneuver that
//! exits below the mission altitude: the height is won back on the way instead of in hover.
//!
//! The body pitch puts the thrust along the required specific force (acceleration, gravity and
//! the plant's drag along the inclined path), expressed as θ_XR on top of the steady tilt α*
//! (eq. 6.3), as in the dive of [`crate::segments::accel::dive_speed_gain`].

use crate::builder::{drag_acc_ned, gravity, Builder, Regular};
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::{quintic_distance, quintic_velocity, RateProfile};
use crate::quat::{Uq, V3};
use akro_model::tilt::steady_tilt_rad;
use akro_model::Drag;

/// Duration [s] and horizontal distance [m] of a climb by `dh_up_m` (> 0) at horizontal speed
/// `u_m_s` with climb rate `w_max` and vertical acceleration `wd_max` (for leg planning).
pub fn plan(dh_up_m: f64, u_m_s: f64, w_max: f64, wd_max: f64) -> (f64, f64) {
    let t = Builder::n_samples(RateProfile::for_angle(dh_up_m, w_max, wd_max, DT_SAMPLE_S).duration()) as f64 * DT_SAMPLE_S;
    (t, u_m_s * t)
}

/// Climbs by `dh_up_m` (metres up; negative: descends) along the current track at the current
/// horizontal speed u_X, climb (descent) rate peak `w_max` [m/s], vertical acceleration
/// `wd_max` [m/s²]. Returns the horizontal distance covered [m].
pub fn climb_along_track(b: &mut Builder, dh_up_m: f64, w_max: f64, wd_max: f64) -> f64 {
    let u = b.last().u_x;
    if dh_up_m.abs() <= 1e-9 || u <= 1e-9 {
        return 0.0;
    }
    let n = climb_samples(b, dh_up_m, u, 0.0, w_max, wd_max, MoveKind::Straight);
    u * n as f64 * DT_SAMPLE_S
}

/// The samples of a climb by `dh_up_m` (rate profile of eqs. 6.5–6.6 at `w_max`, `wd_max`)
/// along the current track while the horizontal speed goes from the current u_X to `u1_m_s` in
/// `t_u_s` (5th-order law; 0: constant speed), as move `kind`; the rest at `u1_m_s`. The body
/// pitch puts the thrust along the required specific force. Returns the number of samples.
fn climb_samples(b: &mut Builder, dh_up_m: f64, u1_m_s: f64, t_u_s: f64, w_max: f64, wd_max: f64, kind: MoveKind) -> usize {
    let u0 = b.last().u_x;
    b.begin(kind, Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: 0.5 * u1_m_s.min(u0) });
    let pw = RateProfile::for_angle(dh_up_m, w_max, wd_max, DT_SAMPLE_S);
    let n = Builder::n_samples(t_u_s.max(pw.duration()));
    let (chi, beta) = (b.chi, b.beta);
    let dir = V3::new(chi.cos(), chi.sin(), 0.0);
    let drag = Drag::new(b.params);
    let mut theta_b = b.theta_xr - steady_tilt_rad(&drag, beta, u0).abs();
    // Central difference of the rate profile for the vertical acceleration (as in 6.3.3).
    let h = 1e-4;
    for i in 1..=n {
        let t = i as f64 * DT_SAMPLE_S;
        let (u, ud) = if t < t_u_s { quintic_velocity(u0, u1_m_s, t_u_s, t) } else { (u1_m_s, 0.0) };
        let w_up = pw.rate(t);
        let wd_up = if t < pw.duration() { (pw.rate(t + h) - pw.rate(t - h)) / (2.0 * h) } else { 0.0 };
        // NED: down is +z.
        let vel = dir * u - V3::z() * w_up;
        let acc = dir * ud - V3::z() * wd_up;
        // Pitch of −zB along F = a − g − D/m; the drag depends weakly on the pitch: iterate.
        for _ in 0..4 {
            let q = Uq::from_euler_angles(0.0, theta_b, chi);
            let f = acc - gravity() - drag_acc_ned(b.params, &q, &vel);
            theta_b = (-f.dot(&dir)).atan2(-f.z);
        }
        let u_x = vel.norm();
        let alpha = steady_tilt_rad(&drag, beta, u_x).abs();
        let r = Regular { vel, acc, chi, theta_xr: theta_b + alpha, phi_xr: 0.0, beta, u_x };
        b.push_regular(&r);
    }
    n
}

/// Duration [s] and horizontal distance [m] of [`climb_changing_speed`]: a climb by `dh_up_m`
/// (> 0) while the horizontal speed changes from `u0_m_s` to `u1_m_s` at the acceleration limit
/// `a_max` (5th-order law), whichever takes longer; the rest at `u1_m_s`.
pub fn plan_changing_speed(dh_up_m: f64, u0_m_s: f64, u1_m_s: f64, w_max: f64, wd_max: f64, a_max: f64) -> (f64, f64) {
    let t_u = if (u1_m_s - u0_m_s).abs() < 1e-9 { 0.0 } else { crate::segments::accel::plan(u0_m_s, u1_m_s, a_max).0 };
    let t_w = plan(dh_up_m, 0.0, w_max, wd_max).0;
    let t = Builder::n_samples(t_u.max(t_w)) as f64 * DT_SAMPLE_S;
    let d_u = if t_u > 0.0 { quintic_distance(u0_m_s, u1_m_s, t_u) } else { 0.0 };
    (t, d_u + u1_m_s * (t - t_u))
}

/// Climbs by `dh_up_m` along the current track while the horizontal speed changes from the
/// current u_X to `u1_m_s` (5th-order law at the envelope's acceleration limit, eqs.
/// 6.18–6.20; the climb rate as in [`climb_along_track`], eqs. 6.5–6.6): after a maneuver that
/// left fast and low, the height is won back while slowing down instead of after it (the
/// slow-down of a 22 m/s exit to cruise takes ≈ 130 m, in which the envelope's climb rate
/// wins back ≈ 15 m). The body pitch puts the thrust along the required specific force, as in
/// [`climb_along_track`]. Returns the horizontal distance covered [m] (that of
/// [`plan_changing_speed`] to the builder's integration).
pub fn climb_changing_speed(b: &mut Builder, dh_up_m: f64, u1_m_s: f64, w_max: f64, wd_max: f64) -> f64 {
    let u0 = b.last().u_x;
    if dh_up_m.abs() <= 1e-9 {
        return crate::segments::accel::change_speed(b, u1_m_s, 0.0, MoveKind::Accelerate);
    }
    let t_u = if (u1_m_s - u0).abs() < 1e-9 { 0.0 } else { crate::segments::accel::plan(u0, u1_m_s, b.env.max_accel_m_s2).0 };
    let kind = if u1_m_s < u0 { MoveKind::Decelerate } else { MoveKind::Straight };
    let x0 = b.pos();
    let dir = V3::new(b.chi.cos(), b.chi.sin(), 0.0);
    climb_samples(b, dh_up_m, u1_m_s, t_u, w_max, wd_max, kind);
    (b.pos() - x0).dot(&dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::Envelope;
    use crate::segments::accel;
    use akro_params::HeliParams;

    /// Nodes, the first saturated control (node, channel, value), the distance returned by the
    /// segment and its displacement.
    type Climbed = (Vec<crate::node::Node>, Option<(usize, usize, f64)>, f64, V3);

    fn climb(u: f64, dh: f64) -> Climbed {
        let p = HeliParams::akroheli();
        let env = Envelope::default();
        let mut b = Builder::new(&p, &env, V3::new(0.0, 0.0, -60.0), 0.0, MoveKind::Hover);
        accel::change_speed(&mut b, u, 0.0, MoveKind::Accelerate);
        let x0 = b.pos();
        let d = climb_along_track(&mut b, dh, env.max_climb_m_s, env.max_vert_accel_m_s2);
        let end = b.pos() - x0;
        b.hold_samples(10);
        let (nodes, sat) = b.finish_checked();
        (nodes, sat, d, end)
    }

    #[test]
    fn climbs_the_height_at_the_planned_distance_and_ends_level() {
        let env = Envelope::default();
        let (nodes, sat, d, end) = climb(10.0, 60.0);
        assert!(sat.is_none(), "{sat:?}");
        // 60 m at 2 m/s with 1 m/s² ramps: ≥ 30 s + 2 s (the profile's quantisation adds ≤ 1 s),
        // ≈ 330 m at 10 m/s.
        let (t, d_plan) = plan(60.0, 10.0, env.max_climb_m_s, env.max_vert_accel_m_s2);
        assert!((32.0..=33.5).contains(&t), "{t}");
        assert!((d - d_plan).abs() < 1e-9 && (end.x - d).abs() < 0.2, "{d} {end}");
        assert!((-end.z - 60.0).abs() < 0.05, "{end}");
        let last = nodes.last().unwrap();
        assert!(last.vel_ned_m_s[2].abs() < 1e-6);
        // The climb rate never exceeds the envelope's, the collective keeps its margin.
        let w_up = nodes.iter().map(|n| -n.vel_ned_m_s[2]).fold(0.0, f64::max);
        assert!(w_up <= env.max_climb_m_s + 1e-9 && w_up > 1.99, "{w_up}");
        let col = nodes.iter().map(|n| n.u_nom[2]).fold(0.0, f64::max);
        assert!(col < 0.9, "{col}");
        let mid = &nodes[nodes.len() / 2];
        assert!(mid.vel_ned_m_s[2] < -1.99);
    }

    #[test]
    fn needs_more_collective_than_level_flight() {
        let (nodes, _, _, _) = climb(10.0, 60.0);
        let n0 = nodes.iter().rfind(|n| n.m.kind == MoveKind::Accelerate).unwrap().u_nom[2];
        let mid = nodes[nodes.len() / 2].u_nom[2];
        assert!(mid > n0 + 0.02, "climb δcol {mid} vs level {n0}");
    }

    #[test]
    fn climbs_while_slowing_down_and_ends_level_at_the_new_speed() {
        let p = HeliParams::akroheli();
        let env = Envelope::default();
        let fly = |dh: f64| {
            let mut b = Builder::new(&p, &env, V3::new(0.0, 0.0, -60.0), 0.0, MoveKind::Hover);
            accel::change_speed(&mut b, 22.0, 0.0, MoveKind::Accelerate);
            let (x0, n0) = (b.pos(), b.samples.len());
            let d = climb_changing_speed(&mut b, dh, 8.0, env.max_climb_m_s, env.max_vert_accel_m_s2);
            let s: Vec<_> = b.samples[n0..].to_vec();
            let end = b.pos() - x0;
            b.hold_samples(10);
            let (nodes, sat) = b.finish_checked();
            (s, d, end, nodes, sat)
        };
        // 10 m: the slow-down (8.75 s) is the longer: level at 8 m/s when it ends.
        let (s, d, end, nodes, sat) = fly(10.0);
        assert!(sat.is_none(), "{sat:?}");
        let (t, d_plan) = plan_changing_speed(10.0, 22.0, 8.0, env.max_climb_m_s, env.max_vert_accel_m_s2, env.max_accel_m_s2);
        assert!((t - s.len() as f64 * DT_SAMPLE_S).abs() < 1e-9, "{t}");
        assert!((d - end.x).abs() < 1e-9 && (d - d_plan).abs() < 0.5, "{d} {d_plan}");
        assert!((-end.z - 10.0).abs() < 0.05 && end.y.abs() < 1e-9, "{end}");
        let last = s.last().unwrap();
        assert!((last.vel.x - 8.0).abs() < 1e-9 && last.vel.z.abs() < 1e-9, "{:?}", last.vel);
        // Slowing down all along, never climbing faster than the envelope.
        assert!(s.windows(2).all(|w| w[1].vel.x <= w[0].vel.x + 1e-9));
        assert!(s.iter().all(|x| -x.vel.z <= env.max_climb_m_s + 1e-9));
        // No more collective than the level flight at 22 m/s it starts from.
        let col_start = nodes.iter().find(|n| n.m.kind == MoveKind::Decelerate).unwrap().u_nom[2];
        assert!(nodes.iter().skip_while(|n| n.m.kind != MoveKind::Decelerate).all(|n| n.u_nom[2] <= col_start + 0.01), "{col_start}");
        // 30 m: the climb is the longer; it goes on at 8 m/s after the slow-down.
        let (s, _, end, _, sat) = fly(30.0);
        assert!(sat.is_none() && (-end.z - 30.0).abs() < 0.05, "{end}");
        assert!(s.len() as f64 * DT_SAMPLE_S > 16.0 && (s.last().unwrap().vel.x - 8.0).abs() < 1e-9);
    }

    #[test]
    fn nothing_to_climb_adds_nothing() {
        let p = HeliParams::akroheli();
        let env = Envelope::default();
        let mut b = Builder::new(&p, &env, V3::new(0.0, 0.0, -60.0), 0.0, MoveKind::Hover);
        let n = b.samples.len();
        assert_eq!(climb_along_track(&mut b, 10.0, 2.0, 1.0), 0.0);
        assert_eq!(climb_along_track(&mut b, 0.0, 2.0, 1.0), 0.0);
        assert_eq!(b.samples.len(), n);
    }
}
