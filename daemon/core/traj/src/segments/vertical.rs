//! Vertical climb/descent with optional rotation (screwdriver, 6.3.3); takeoff and landing.

use crate::builder::{Builder, Regular};
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::RateProfile;
use crate::quat::V3;

/// Moves vertically by `dz_m` (NED, negative = climb) with w_X following eqs. 6.5–6.6
/// (max rate `w_max`, max acceleration `wd_max`), rotating the heading by `dpsi` meanwhile.
pub fn vertical(b: &mut Builder, kind: MoveKind, dz_m: f64, w_max: f64, wd_max: f64, dpsi: f64) {
    b.begin(kind, Tolerances { pos_m: 3.0, vel_m_s: 1.0, min_speed_m_s: 0.0 });
    let pw = RateProfile::for_angle(dz_m, w_max, wd_max, DT_SAMPLE_S);
    let pr = RateProfile::for_angle(dpsi, b.env.hover_yaw_rate_rad_s, b.env.hover_yaw_accel_rad_s2, DT_SAMPLE_S);
    let n = Builder::n_samples(pw.duration().max(pr.duration()));
    let psi0 = b.heading();
    let beta0 = b.beta;
    let h = 1e-4;
    for i in 1..=n {
        let t = i as f64 * DT_SAMPLE_S;
        let w = pw.rate(t);
        let wd = (pw.rate(t + h) - pw.rate(t - h)) / (2.0 * h);
        let psi = psi0 + pr.angle(t);
        let r = Regular {
            vel: V3::new(0.0, 0.0, w),
            acc: V3::new(0.0, 0.0, if t < pw.duration() { wd } else { 0.0 }),
            chi: psi + beta0,
            theta_xr: 0.0,
            phi_xr: 0.0,
            beta: beta0,
            u_x: 0.0,
        };
        b.push_regular(&r);
    }
}

/// Touchdown: descent by `dz_m` (> 0) — fast part at the descent limit, last metres at the
/// touchdown rate — then `ground_s` on the ground.
pub fn land(b: &mut Builder, dz_m: f64, ground_s: f64) {
    let final_m = dz_m.min(2.0);
    let (wd, w_fast, w_td) = (b.env.max_vert_accel_m_s2, b.env.max_descent_m_s, b.env.touchdown_m_s);
    if dz_m - final_m > 1e-6 {
        vertical(b, MoveKind::Land, dz_m - final_m, w_fast, wd, 0.0);
    }
    vertical(b, MoveKind::Land, final_m, w_td, wd, 0.0);
    b.begin(MoveKind::Ground, Tolerances::default());
    b.hold_samples(Builder::n_samples(ground_s));
}
