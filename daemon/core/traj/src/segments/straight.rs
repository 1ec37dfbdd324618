//! Straight horizontal flight, optionally with a superimposed pirouette (6.3.4, eqs. 6.13–6.15).

use crate::builder::{Builder, Regular};
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::RateProfile;
use crate::quat::V3;

/// Flies `distance_m` straight at the current velocity (constant χ, β).
pub fn straight(b: &mut Builder, kind: MoveKind, distance_m: f64) {
    let u = b.last().u_x;
    if distance_m <= 1e-9 || u <= 1e-9 {
        return;
    }
    b.begin(kind, Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: 0.5 * u });
    b.hold_samples(Builder::n_samples(distance_m / u));
}

/// Straight flight with `turns` full rotations of the heading (sign: + clockwise), yaw rate per
/// eqs. 6.5–6.6 with peak `r_max`; β changes by −2π·turns, the tilt follows eq. 5.17, so p and q
/// follow numerically (Fig. 6.4). Returns the distance covered.
pub fn pirouette(b: &mut Builder, turns: f64, r_max: f64, r_dot_max: f64) -> f64 {
    let l = *b.last();
    let u = l.u_x;
    b.begin(MoveKind::Pirouette, Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: 0.5 * u });
    let prof = RateProfile::for_angle(std::f64::consts::TAU * turns, r_max, r_dot_max, DT_SAMPLE_S);
    let n = Builder::n_samples(prof.duration());
    let (chi, beta0) = (b.chi, b.beta);
    for i in 1..=n {
        let t = i as f64 * DT_SAMPLE_S;
        let r = Regular { vel: l.vel, acc: V3::zeros(), chi, theta_xr: 0.0, phi_xr: 0.0, beta: beta0 - prof.angle(t), u_x: u };
        b.push_regular(&r);
    }
    u * n as f64 * DT_SAMPLE_S
}

/// Duration of a pirouette [s] (for leg planning).
pub fn pirouette_duration(turns: f64, r_max: f64, r_dot_max: f64) -> f64 {
    RateProfile::for_angle(std::f64::consts::TAU * turns, r_max, r_dot_max, DT_SAMPLE_S).duration()
}
