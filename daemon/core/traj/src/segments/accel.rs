//! Horizontal acceleration and deceleration: 5th-order velocity law (eqs. 6.18–6.20) with the
//! pitch of X from eq. 6.21 and the tilt from eq. 5.17.

use crate::builder::{drag_acc_ned, gravity, Builder, Regular};
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::{quintic_distance, quintic_duration, quintic_velocity};
use crate::quat::{Uq, V3};
use akro_model::tilt::steady_tilt_rad;
use akro_model::Drag;
use akro_params::G_M_S2;

/// Jerk limit of speed changes [m/s³]: the pitch rate of X is about jerk/g (eq. 6.21); the
/// thesis example of Fig. 6.6 (0 → 10 m/s in 5 s) has 4.8 m/s³.
pub const MAX_JERK_M_S3: f64 = 5.0;

/// Duration [s] and distance [m] of a speed change at the envelope's acceleration and jerk limits.
pub fn plan(u0: f64, u1: f64, a_max: f64) -> (f64, f64) {
    let t = quintic_duration(u0, u1, a_max, MAX_JERK_M_S3, DT_SAMPLE_S);
    (t, quintic_distance(u0, u1, t))
}

/// Changes the speed along the current track from the current u_X to `u1` in `duration_s`
/// (0: at the envelope's acceleration limit). Returns the distance covered.
pub fn change_speed(b: &mut Builder, u1: f64, duration_s: f64, kind: MoveKind) -> f64 {
    let u0 = b.last().u_x;
    if (u1 - u0).abs() < 1e-9 {
        return 0.0;
    }
    let big_t = if duration_s > 0.0 { duration_s } else { plan(u0, u1, b.env.max_accel_m_s2).0 };
    let kind = if kind == MoveKind::Accelerate && u1 < u0 { MoveKind::Decelerate } else { kind };
    // m_h of a deceleration: the end speed is the lowest tolerated (6.1, footnote 1).
    b.begin(kind, Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: u1.min(u0) });
    let (chi, beta) = (b.chi, b.beta);
    let dir = V3::new(chi.cos(), chi.sin(), 0.0);
    let n = Builder::n_samples(big_t);
    for i in 1..=n {
        let t = i as f64 * DT_SAMPLE_S;
        let (u, ud) = quintic_velocity(u0, u1, big_t, t);
        let r = Regular { vel: dir * u, acc: dir * ud, chi, theta_xr: -(ud / G_M_S2).atan(), phi_xr: 0.0, beta, u_x: u };
        b.push_regular(&r);
    }
    quintic_distance(u0, u1, big_t)
}

/// Speed gain as a shallow dive (the thesis's speed gains before aerobatics are dives): the
/// speed changes level to `u_dive_m_s` (5th-order law at the envelope's limits, eqs.
/// 6.18–6.20), then with the 5th-order law at acceleration `a_dive_m_s2` to `u1` while the path
/// angle blends smoothly from level to `gamma_end_rad` descending (smooth step in speed over
/// the first 70 % of the span, so the path curvature and with it the nominal controls start
/// and end continuously). The weight
/// component along the path pays part of the drag: the collective stays lower than in level
/// flight. The body pitch puts the thrust along the required specific force (acceleration,
/// gravity and the plant's drag), expressed as θ_XR on top of the steady tilt α* (eq. 6.3).
/// Flown at sideslip β = 0 (the aerobatic entries). Ends in a steady dive at `u1`; returns the
/// horizontal distance covered.
pub fn dive_speed_gain(b: &mut Builder, u1: f64, gamma_end_rad: f64, u_dive_m_s: f64, a_dive_m_s2: f64, kind: MoveKind) -> f64 {
    let x_start = b.pos();
    // Level to the dive's start speed first (also slowing down to it when faster: the dive's
    // shape is fixed in speed, and a shorter dive would need more collective).
    let u_a = u_dive_m_s.clamp(0.0, u1 - 0.5);
    change_speed(b, u_a, 0.0, kind);
    let u0 = b.last().u_x;
    let big_t = plan(u0, u1, a_dive_m_s2.min(b.env.max_accel_m_s2)).0.max(DT_SAMPLE_S);
    b.begin(kind, Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: u1.min(u0) });
    let (chi, beta) = (b.chi, b.beta);
    let dir = V3::new(chi.cos(), chi.sin(), 0.0);
    let drag = Drag::new(b.params);
    let u_a = u0;
    let n = Builder::n_samples(big_t);
    let mut theta_b = b.theta_xr - steady_tilt_rad(&drag, beta, u0).abs();
    for i in 1..=n {
        let t = i as f64 * DT_SAMPLE_S;
        let (u, ud) = quintic_velocity(u0, u1, big_t, t);
        // The dive is fully established at 70 % of the speed span: the collective need rises
        // fastest near the end speed.
        let span = 0.7 * (u1 - u_a);
        let (sm, dsm) = crate::segments::aerobatic::smooth((u - u_a) / span);
        let (gamma, gamma_dot) = (gamma_end_rad * sm, gamma_end_rad * dsm * ud / span);
        let (sg, cg) = gamma.sin_cos();
        let e_path = dir * cg + V3::z() * sg;
        let e_norm = -dir * sg + V3::z() * cg;
        let vel = e_path * u;
        let acc = e_path * ud + e_norm * (u * gamma_dot);
        // Pitch of −zB along F = a − g − D/m; the drag depends weakly on the pitch: iterate.
        for _ in 0..4 {
            let q = Uq::from_euler_angles(0.0, theta_b, chi);
            let f = acc - gravity() - drag_acc_ned(b.params, &q, &vel);
            theta_b = (-f.dot(&dir)).atan2(-f.z);
        }
        let alpha = steady_tilt_rad(&drag, beta, u).abs();
        let r = Regular { vel, acc, chi, theta_xr: theta_b + alpha, phi_xr: 0.0, beta, u_x: u };
        b.push_regular(&r);
    }
    let d = b.pos() - x_start;
    d.x.hypot(d.y)
}
