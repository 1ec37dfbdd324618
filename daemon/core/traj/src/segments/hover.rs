//! Hover, with optional rotation about the vertical axis (6.3.2, eqs. 6.5–6.12).

use crate::builder::{Builder, Regular};
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::RateProfile;
use crate::quat::V3;
use crate::segments::wrap_pi;

/// Hover in place for `duration_s` (eqs. 6.7–6.8, 6.11 with r* = 0).
pub fn hover(b: &mut Builder, duration_s: f64) {
    b.begin(MoveKind::Hover, Tolerances { pos_m: 3.0, vel_m_s: 1.0, min_speed_m_s: 0.0 });
    b.hold_samples(Builder::n_samples(duration_s));
}

/// Rotates the heading by `dpsi` (signed, any size) while the track angle of X turns the short
/// way to `chi_end` (the track of the next segment); β = χ − ψ (eqs. 6.9, 6.12).
/// The yaw rate follows eqs. 6.5–6.6.
pub fn hover_rotate(b: &mut Builder, dpsi: f64, chi_end: f64) {
    let r_max = b.env.hover_yaw_rate_rad_s;
    hover_rotate_rate(b, dpsi, chi_end, r_max);
}

/// As [`hover_rotate`] with peak yaw rate `r_max`.
pub fn hover_rotate_rate(b: &mut Builder, dpsi: f64, chi_end: f64, r_max: f64) {
    let chi0 = b.chi;
    let psi0 = b.heading();
    let dchi = wrap_pi(chi_end - chi0);
    if dpsi.abs() < 1e-9 && dchi.abs() < 1e-9 {
        return;
    }
    b.begin(MoveKind::HoverRotate, Tolerances { pos_m: 3.0, vel_m_s: 1.0, min_speed_m_s: 0.0 });
    let prof = RateProfile::for_angle(dpsi, r_max, b.env.hover_yaw_accel_rad_s2, DT_SAMPLE_S);
    // Without a heading change the X frame alone turns, over one second with a smooth step.
    let dur = if dpsi.abs() < 1e-9 { 1.0 } else { prof.duration() };
    let n = Builder::n_samples(dur);
    for i in 1..=n {
        let t = i as f64 * DT_SAMPLE_S;
        let (psi, frac) = if dpsi.abs() < 1e-9 {
            let x = (t / dur).min(1.0);
            (psi0, x * x * (3.0 - 2.0 * x))
        } else {
            let a = prof.angle(t);
            (psi0 + a, a / dpsi)
        };
        let chi = chi0 + dchi * frac;
        let r = Regular { vel: V3::zeros(), acc: V3::zeros(), chi, theta_xr: 0.0, phi_xr: 0.0, beta: chi - psi, u_x: 0.0 };
        b.push_regular(&r);
    }
}
