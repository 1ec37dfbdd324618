//! Horizontal acceleration and deceleration: 5th-order velocity law (eqs. 6.18–6.20) with the
//! pitch of X from eq. 6.21 and the tilt from eq. 5.17.

use crate::builder::{Builder, Regular};
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::{quintic_distance, quintic_duration, quintic_velocity};
use crate::quat::V3;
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
