//! Horizontal curve with bank law (6.3.5, eqs. 6.16–6.17) and circles: nose forward, nose
//! circle, tail circle and constant heading (coordinated at any constant sideslip).

use crate::builder::{Builder, Regular};
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::{quintic_duration, quintic_velocity, RateProfile};
use crate::quat::V3;
use akro_params::G_M_S2;

/// Heading change over the two bank ramps of a curve with peak bank `phi` at speed `u`.
fn ramp_dchi(phi: f64, p_dot: f64, u: f64) -> (f64, RateProfile) {
    // Bank follows the law of 6.3.1 with the bank rate as its "derivative" limit.
    let prof = RateProfile::new(phi, p_dot, 0.0);
    // Simpson's rule over the smooth ramp (error ≪ 1e-6 rad for any bank below 60°).
    let n = 32;
    let h = prof.t_ramp / n as f64;
    let s: f64 = (0..=n)
        .map(|i| {
            let w = if i == 0 || i == n { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 };
            w * prof.rate(i as f64 * h).tan()
        })
        .sum::<f64>()
        * h
        / 3.0;
    (2.0 * G_M_S2 * s / u, prof)
}

/// Peak bank and its duration for a heading change `dchi` at speed `u` within `phi_max`.
pub fn plan(dchi: f64, u: f64, phi_max: f64, p_dot: f64) -> (f64, f64) {
    let a = dchi.abs();
    let (full, _) = ramp_dchi(phi_max, p_dot, u);
    let phi = if full <= a {
        phi_max
    } else {
        let (mut lo, mut hi) = (0.0, phi_max);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if ramp_dchi(mid, p_dot, u).0 > a { hi = mid } else { lo = mid }
        }
        lo
    };
    let (ramps, _) = ramp_dchi(phi, p_dot, u);
    let t_const = if phi > 0.0 { (a - ramps).max(0.0) / (G_M_S2 * phi.tan() / u) } else { 0.0 };
    (phi, t_const)
}

/// Curve changing the track by `dchi` (signed, + right) at the current speed and constant β;
/// the constant-bank time is chosen so the roll-out ends at the new track (6.3.5).
pub fn curve(b: &mut Builder, dchi: f64, phi_max: f64) {
    let u = b.last().u_x;
    if dchi.abs() < 1e-6 || u < 0.1 {
        return;
    }
    let p_dot = b.env.bank_rate_rad_s;
    let (phi, t_const) = plan(dchi, u, phi_max, p_dot);
    let t_const_q = (t_const / DT_SAMPLE_S).round() * DT_SAMPLE_S;
    let prof = RateProfile::new(phi, p_dot, t_const_q);
    let n = Builder::n_samples(prof.duration());
    // Trapezoidal heading increments; the tan(bank) law is scaled so the sum hits dchi exactly.
    let tb: Vec<f64> = (0..=n).map(|i| prof.rate(i as f64 * DT_SAMPLE_S).tan()).collect();
    let sum: f64 = (1..=n).map(|i| 0.5 * (tb[i - 1] + tb[i]) * DT_SAMPLE_S * G_M_S2 / u).sum();
    let k = if sum > 0.0 { dchi.abs() / sum } else { 1.0 };
    let sgn = dchi.signum();
    b.begin(MoveKind::Curve, Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: 0.5 * u });
    let (mut chi, beta) = (b.chi, b.beta);
    for i in 1..=n {
        chi += sgn * 0.5 * (tb[i - 1] + tb[i]) * k * DT_SAMPLE_S * G_M_S2 / u;
        let tan_phi = k * tb[i];
        let chi_dot = sgn * G_M_S2 * tan_phi / u; // eq. 6.17
        let dir = V3::new(chi.cos(), chi.sin(), 0.0);
        let nrm = V3::new(-chi.sin(), chi.cos(), 0.0);
        let r = Regular {
            vel: dir * u,
            acc: nrm * (u * chi_dot),
            chi,
            theta_xr: 0.0,
            phi_xr: sgn * tan_phi.atan(),
            beta,
            u_x: u,
        };
        b.push_regular(&r);
    }
}

/// Heading mode of a circle (NOTES §3, NAV_LOITER_TURNS p2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CircleMode {
    NoseForward,
    NoseIn,
    TailIn,
    ConstHeading,
}

impl CircleMode {
    /// Sideslip at the entry for a circle turning `dir` (+1 clockwise); None: keep the heading.
    pub fn beta(self, dir: f64) -> Option<f64> {
        match self {
            CircleMode::NoseForward => Some(0.0),
            CircleMode::NoseIn => Some(-dir * std::f64::consts::FRAC_PI_2),
            CircleMode::TailIn => Some(dir * std::f64::consts::FRAC_PI_2),
            CircleMode::ConstHeading => None,
        }
    }
    fn kind(self) -> MoveKind {
        match self {
            CircleMode::NoseForward => MoveKind::Circle,
            CircleMode::NoseIn => MoveKind::NoseCircle,
            CircleMode::TailIn => MoveKind::TailCircle,
            CircleMode::ConstHeading => MoveKind::CircleConstHeading,
        }
    }
}

/// Track angle at a point of a circle about `center` turning `dir` (+1 clockwise).
pub fn circle_track(center: V3, pos: V3, dir: f64) -> f64 {
    let th = (pos.y - center.y).atan2(pos.x - center.x);
    th + dir * std::f64::consts::FRAC_PI_2
}

/// Circle from hover at a point of the circle about `center` (radius from the current position),
/// over `angle_rad` of arc, accelerating to `u_c` with the 5th-order law and back to hover; bank
/// Φ = atan(u²/(r g)) (eq. 6.16), pitch of X from u̇ (eq. 6.21). Returns the peak speed used.
pub fn circle(b: &mut Builder, center: V3, dir: f64, angle_rad: f64, u_c: f64, mode: CircleMode) -> f64 {
    let p0 = b.pos();
    let r = ((p0.x - center.x).powi(2) + (p0.y - center.y).powi(2)).sqrt();
    let len = r * angle_rad;
    let a_max = b.env.max_accel_m_s2;
    // Peak speed limited so that acceleration and deceleration fit in the arc.
    let mut u = u_c;
    let mut t_a = quintic_duration(0.0, u, a_max, crate::segments::accel::MAX_JERK_M_S3, DT_SAMPLE_S);
    if u * t_a > len {
        u = (len * a_max / 1.875).sqrt();
        t_a = quintic_duration(0.0, u, a_max, crate::segments::accel::MAX_JERK_M_S3, DT_SAMPLE_S);
        u = len / t_a;
    }
    let t_c = ((len - u * t_a) / u).max(0.0);
    let n_a = Builder::n_samples(t_a);
    let n_c = (t_c / DT_SAMPLE_S).round() as usize;
    // Trapezoidal arc length; the constant speed is scaled so the arc ends exactly.
    let speed = |i: usize, uc: f64| -> (f64, f64) {
        let t = i as f64 * DT_SAMPLE_S;
        if i <= n_a {
            quintic_velocity(0.0, uc, t_a, t)
        } else if i <= n_a + n_c {
            (uc, 0.0)
        } else {
            quintic_velocity(uc, 0.0, t_a, t - (n_a + n_c) as f64 * DT_SAMPLE_S)
        }
    };
    let n = 2 * n_a + n_c;
    let arc = |uc: f64| -> f64 { (1..=n).map(|i| 0.5 * (speed(i - 1, uc).0 + speed(i, uc).0) * DT_SAMPLE_S).sum() };
    let uc = u * len / arc(u).max(1e-9);
    b.begin(mode.kind(), Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: 0.0 });
    let mut arc = Arc::start(b, center, dir, mode);
    let mut prev_u = 0.0;
    for i in 1..=n {
        let (ui, udi) = speed(i, uc);
        arc.push(b, prev_u, ui, udi);
        prev_u = ui;
    }
    uc
}

/// A circle being flown from the builder's position: its centre, radius, sense and the angles at
/// its start (shared by [`circle`] and [`funnel`]).
struct Arc {
    center: V3,
    r: f64,
    dir: f64,
    z: f64,
    th0: f64,
    th: f64,
    chi0: f64,
    beta0: f64,
    mode: CircleMode,
}

impl Arc {
    fn start(b: &Builder, center: V3, dir: f64, mode: CircleMode) -> Self {
        let p0 = b.pos();
        let r = ((p0.x - center.x).powi(2) + (p0.y - center.y).powi(2)).sqrt();
        let th0 = (p0.y - center.y).atan2(p0.x - center.x);
        let chi0 = th0 + dir * std::f64::consts::FRAC_PI_2;
        // Keep χ unwrapped relative to the builder's track.
        let chi0 = b.chi + crate::segments::wrap_pi(chi0 - b.chi);
        Self { center, r, dir, z: p0.z, th0, th: th0, chi0, beta0: b.beta, mode }
    }

    /// Appends the next sample at speed `ui` (the previous sample's `prev_u`, trapezoidal arc)
    /// and acceleration along the path `udi`: bank Φ = atan(u²/(r g)) (eq. 6.16), pitch of X
    /// from u̇ (eq. 6.21).
    fn push(&mut self, b: &mut Builder, prev_u: f64, ui: f64, udi: f64) {
        let (r, dir) = (self.r, self.dir);
        self.th += dir * 0.5 * (prev_u + ui) * DT_SAMPLE_S / r;
        let th = self.th;
        let chi = self.chi0 + (th - self.th0);
        let dirv = V3::new(chi.cos(), chi.sin(), 0.0);
        let inward = V3::new(-th.cos(), -th.sin(), 0.0);
        let beta = match self.mode {
            CircleMode::ConstHeading => self.beta0 + (chi - self.chi0),
            _ => self.beta0,
        };
        let reg = Regular {
            vel: dirv * ui,
            acc: dirv * udi + inward * (ui * ui / r),
            chi,
            theta_xr: -(udi / G_M_S2).atan(),
            phi_xr: dir * (ui * ui / (r * G_M_S2)).atan(),
            beta,
            u_x: ui,
        };
        let pos = V3::new(self.center.x + r * th.cos(), self.center.y + r * th.sin(), self.z);
        b.push_regular_at(pos, &reg);
    }
}

/// Samples of one part of a [`funnel`]: move kind and tolerances, count, and per sample the
/// speed and acceleration along the path and f_akro.
fn funnel_part(b: &mut Builder, arc: &mut Arc, prev_u: &mut f64, kind: MoveKind, n: usize, law: impl Fn(usize) -> (f64, f64, f64)) {
    let tol = if kind == MoveKind::Funnel { Tolerances { pos_m: 10.0, vel_m_s: 5.0, min_speed_m_s: 0.0 } } else { Tolerances { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: 0.0 } };
    b.begin(kind, tol);
    for i in 1..=n {
        let (ui, udi, f) = law(i);
        b.f_akro = f;
        arc.push(b, *prev_u, ui, udi);
        *prev_u = ui;
    }
}

/// Funnel (tail up): a nose-in circle about `center` turning `dir` (+1 clockwise) from hover
/// at a point of it, with the nose on the centre. Accelerates along the circle to the speed
/// `u_m_s` of its bank (5th-order law, guided), fades f_akro in over `fade_s` at that speed,
/// flies `turns` full turns at constant bank as the aerobatic [`MoveKind::Funnel`] (the speed
/// adjusted by < 1 sample so that they are whole), fades out over `fade_s` and decelerates
/// along the circle to hover. Returns the speed of the turns.
pub fn funnel(b: &mut Builder, center: V3, dir: f64, turns: f64, u_m_s: f64, fade_s: f64) -> f64 {
    let mut arc = Arc::start(b, center, dir, CircleMode::NoseIn);
    let n_turns = Builder::n_samples(std::f64::consts::TAU * turns * arc.r / u_m_s);
    // Trapezoidal arc: at constant speed exactly u·dt per sample.
    let u = std::f64::consts::TAU * turns * arc.r / (n_turns as f64 * DT_SAMPLE_S);
    let t_a = quintic_duration(0.0, u, b.env.max_accel_m_s2, crate::segments::accel::MAX_JERK_M_S3, DT_SAMPLE_S);
    let n_a = Builder::n_samples(t_a);
    let t_a = n_a as f64 * DT_SAMPLE_S;
    let n_f = Builder::n_samples(fade_s);
    let mut prev_u = 0.0;
    b.f_akro = 0.0;
    funnel_part(b, &mut arc, &mut prev_u, MoveKind::NoseCircle, n_a, |i| {
        let (v, a) = quintic_velocity(0.0, u, t_a, i as f64 * DT_SAMPLE_S);
        (v, a, 0.0)
    });
    funnel_part(b, &mut arc, &mut prev_u, MoveKind::FadeIn, n_f, |i| (u, 0.0, i as f64 / n_f as f64));
    funnel_part(b, &mut arc, &mut prev_u, MoveKind::Funnel, n_turns, |_| (u, 0.0, 1.0));
    funnel_part(b, &mut arc, &mut prev_u, MoveKind::Recovery, n_f, |i| (u, 0.0, 1.0 - i as f64 / n_f as f64));
    funnel_part(b, &mut arc, &mut prev_u, MoveKind::NoseCircle, n_a, |i| {
        let (v, a) = quintic_velocity(u, 0.0, t_a, i as f64 * DT_SAMPLE_S);
        (v, a, 0.0)
    });
    b.f_akro = 0.0;
    u
}
