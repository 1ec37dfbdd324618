//! Aerobatic segments (6.4, 8.3): loop, aileron roll, hammerhead turn, half loop into inverted
//! flight and pull-out from inverted hover/flight, plus pull-up and the recovery into steady
//! flight.
//!
//! As in the thesis the maneuvers are a predefined course of the body rates over time (cubic
//! spline segments, here the cubic ramps of eqs. 6.5–6.6 on one body axis at a time, so the
//! attitude sequence is exact) and a collective law. The path follows from a point-mass model
//! under gravity, thrust along −zB and the fuselage drag of the tilt law (so position, velocity,
//! attitude and nominal collective are mutually consistent). Peak rates stay at or below the
//! envelope's rate limit (the 2.12 rad/s gyro range with margin).

use crate::builder::{drag_acc_ned, gravity, Builder, Regular};
use crate::controls::NominalControls;
use crate::node::{MoveKind, Tolerances, DT_SAMPLE_S};
use crate::profiles::RateProfile;
use crate::quat::{Uq, V3};
use akro_params::G_M_S2;

/// Integration substeps per 50 Hz sample.
const SUBSTEPS: usize = 5;
/// Achievable specific thrust range [m/s²] (|δcol| ≲ 0.8 with the thrust model).
pub const F_THRUST_MAX: f64 = 30.0;
pub const F_THRUST_MIN: f64 = -26.0;
/// Gain of the path-following collective law [1/s].
const K_PATH: f64 = 2.0;
/// Fraction of the collective range the maneuvers may use (margin for the heave feedback,
/// below the compiler's 0.9 check: the bound is taken once per 50 Hz sample).
const COL_MAX: f64 = 0.88;
/// Fraction of the entry angle of attack kept at the top of a loop.
const LOOP_W_MID: f64 = 0.3;

/// A rotation about one body axis (0 = x/p, 1 = y/q, 2 = z/r) following eq. 6.5.
#[derive(Debug, Clone, Copy)]
pub struct RatePhase {
    pub axis: usize,
    pub prof: RateProfile,
}

impl RatePhase {
    pub fn new(axis: usize, angle: f64, w_max: f64, wd_max: f64) -> Self {
        Self { axis, prof: RateProfile::for_angle(angle, w_max, wd_max, DT_SAMPLE_S) }
    }
    fn omega(&self, t: f64) -> V3 {
        let mut w = V3::zeros();
        w[self.axis] = self.prof.rate(t);
        w
    }
}

/// Collective law of a phase.
#[derive(Debug, Clone, Copy)]
pub enum ThrustLaw {
    /// Keeps the body-z velocity w_B on a reference blended from `w_start` to `w_end` over the
    /// phase: the path follows the attitude (pull-ups, loops, pull-outs, vertical lines).
    PathFollow { w_start: f64, w_end: f64 },
    /// As `PathFollow`, with the reference dipping from `w_ends` to `w_mid` and back
    /// (w_ends + (w_mid − w_ends)·sin²(πx)): a loop that leaves on its entry path.
    PathDip { w_ends: f64, w_mid: f64 },
    /// Thrust f0·(1.25 c − 0.25 c²) with c the cosine of the rotation angle so far: carries
    /// the weight upright and inverted and vanishes at knife edge (aileron roll, pull-out from
    /// hover).
    RollSupport { f0: f64 },
    /// Thrust f0·c·(1.5 − 0.5 c²): +f0 upright, −f0 after half a turn, zero at the vertical
    /// (pull-out from inverted hover, f0 < 0 there).
    CosSupport { f0: f64 },
    /// Thrust f0·c·(1 + k·s²) (c, s: cosine and sine of the rotation angle so far): the
    /// weight upright (c = 1) and inverted (pushing, c = −1), and more than the weight's share
    /// between them, so that the vertical impulse lost at the two knife edges of a flip is
    /// made up (k sized by [`flip`]); zero at knife edge.
    FlipSupport { f0: f64, k: f64 },
}

/// Integration state.
#[derive(Debug, Clone, Copy)]
struct St {
    pos: V3,
    vel: V3,
    q: Uq,
}

/// Smooth step 10x³ − 15x⁴ + 6x⁵ and its derivative (the 5th-order law of eq. 6.18 normalised).
pub fn smooth(x: f64) -> (f64, f64) {
    let x = x.clamp(0.0, 1.0);
    (x * x * x * (10.0 - 15.0 * x + 6.0 * x * x), 30.0 * x * x * (1.0 - x) * (1.0 - x))
}

fn thrust(bounds: (f64, f64), law: &ThrustLaw, st: &St, drag: &V3, w: &V3, x: f64, angle: f64) -> f64 {
    let zb = st.q.transform_vector(&V3::z());
    let f = match *law {
        ThrustLaw::PathFollow { .. } | ThrustLaw::PathDip { .. } => {
            let w_ref = match *law {
                ThrustLaw::PathFollow { w_start, w_end } => w_start + (w_end - w_start) * smooth(x).0,
                ThrustLaw::PathDip { w_ends, w_mid } => w_ends + (w_mid - w_ends) * (std::f64::consts::PI * x.clamp(0.0, 1.0)).sin().powi(2),
                _ => 0.0,
            };
            let d = drag;
            let zb_dot = st.q.transform_vector(&w.cross(&V3::z()));
            let w_b = st.vel.dot(&zb);
            gravity().dot(&zb) + d.dot(&zb) + st.vel.dot(&zb_dot) + K_PATH * (w_b - w_ref)
        }
        ThrustLaw::RollSupport { f0 } => {
            let c = angle.cos();
            f0 * (1.25 * c - 0.25 * c * c)
        }
        ThrustLaw::CosSupport { f0 } => {
            let c = angle.cos();
            f0 * c * (1.5 - 0.5 * c * c)
        }
        ThrustLaw::FlipSupport { f0, k } => {
            let (s, c) = angle.sin_cos();
            f0 * c * (1.0 + k * s * s)
        }
    };
    f.clamp(bounds.0, bounds.1)
}

/// Specific-thrust range the collective range gives at this flow (eq. 4.59).
fn thrust_bounds(b: &Builder, ctl: &NominalControls, st: &St) -> (f64, f64) {
    let vb: [f64; 3] = st.q.inverse_transform_vector(&st.vel).into();
    let lim = COL_MAX * b.params.servo.limit;
    (ctl.specific_thrust(-lim, vb).max(F_THRUST_MIN), ctl.specific_thrust(lim, vb).min(F_THRUST_MAX))
}

/// When a phase ends.
#[derive(Debug, Clone, Copy)]
pub enum Until {
    /// When the rate profile is done (plus `extra_s`).
    ProfileDone { extra_s: f64 },
    /// Vertical velocity (NED, + down) rises above `w` (climbing phases decelerate), max `t_max`.
    ClimbRateBelow { w_up: f64, t_max: f64 },
    /// Speed above `v`, max `t_max`.
    SpeedAbove { v: f64, t_max: f64 },
}

/// Flies one phase: rates of `phase` (or none), collective `law`, until `until`.
pub fn fly_phase(b: &mut Builder, phase: Option<RatePhase>, law: ThrustLaw, until: Until) {
    let l = *b.last();
    let mut st = St { pos: l.pos, vel: l.vel, q: l.q_eb };
    let dur_prof = phase.map_or(0.0, |p| p.prof.duration());
    let (t_end, t_max) = match until {
        Until::ProfileDone { extra_s } => (dur_prof + extra_s, dur_prof + extra_s),
        Until::ClimbRateBelow { t_max, .. } | Until::SpeedAbove { t_max, .. } => (f64::INFINITY, t_max),
    };
    let n_max = Builder::n_samples(t_max.min(t_end));
    let h = DT_SAMPLE_S / SUBSTEPS as f64;
    let g = gravity();
    let ctl = NominalControls::new(b.params);
    for i in 1..=n_max {
        let t0 = (i - 1) as f64 * DT_SAMPLE_S;
        let mut acc = V3::zeros();
        let mut f_t = 0.0;
        // Once per sample: the flow through the disc changes little within 20 ms.
        let bounds = thrust_bounds(b, &ctl, &st);
        for j in 0..SUBSTEPS {
            let tm = t0 + (j as f64 + 0.5) * h;
            let w = phase.map_or(V3::zeros(), |p| p.omega(tm));
            let angle = phase.map_or(0.0, |p| p.prof.angle(tm));
            let x = if dur_prof > 0.0 { tm / dur_prof } else { 1.0 };
            let drag = drag_acc_ned(b.params, &st.q, &st.vel);
            f_t = thrust(bounds, &law, &st, &drag, &w, x, angle);
            let zb = st.q.transform_vector(&V3::z());
            acc = g + drag - zb * f_t;
            // Midpoint rule for the translation, exact exponential for the rotation.
            let v_mid = st.vel + acc * (0.5 * h);
            st.pos += v_mid * h;
            st.vel += acc * h;
            st.q *= Uq::from_scaled_axis(w * h);
        }
        let t = i as f64 * DT_SAMPLE_S;
        let w_now = phase.map_or(V3::zeros(), |p| p.omega(t));
        b.push_free(st.pos, st.vel, acc, st.q, w_now, f_t, st.vel.norm());
        let stop = match until {
            Until::ProfileDone { .. } => false,
            Until::ClimbRateBelow { w_up, .. } => -st.vel.z <= w_up && t >= dur_prof,
            Until::SpeedAbove { v, .. } => st.vel.norm() >= v && t >= dur_prof,
        };
        if stop {
            break;
        }
    }
}

/// Body-z velocity of the last sample.
fn w_body(b: &Builder) -> f64 {
    let l = b.last();
    l.vel.dot(&l.q_eb.transform_vector(&V3::z()))
}

fn begin(b: &mut Builder, kind: MoveKind) {
    b.begin(kind, Tolerances { pos_m: 30.0, vel_m_s: 10.0, min_speed_m_s: 0.0 });
    b.f_akro = 1.0;
}

/// Pitch rate and acceleration of the pitch maneuvers [rad/s, rad/s²].
#[derive(Debug, Clone, Copy)]
pub struct AeroRates {
    pub q_loop: f64,
    pub q_pull: f64,
    pub p_roll: f64,
    pub r_hammer: f64,
    pub accel: f64,
}

impl AeroRates {
    /// Rates for a rate limit `max_rate` (gyro range with margin).
    pub fn new(max_rate: f64) -> Self {
        Self { q_loop: 1.3f64.min(max_rate), q_pull: 1.2f64.min(max_rate), p_roll: max_rate, r_hammer: max_rate, accel: 1.5 }
    }
}

/// Loop(s): 2π·count about the pitch axis with the path-following collective (≈25 m at 17 m/s).
pub fn looping(b: &mut Builder, count: u32, r: &AeroRates) {
    begin(b, MoveKind::Loop);
    let w0 = w_body(b);
    // The path aligns with the nose at the top (w_B → W_MID·w0) and returns to the entry angle
    // of attack at the bottom, so the loop leaves level on its entry path.
    let ph = RatePhase::new(1, std::f64::consts::TAU * count as f64, r.q_loop, r.accel);
    fly_phase(b, Some(ph), ThrustLaw::PathDip { w_ends: w0, w_mid: LOOP_W_MID * w0 }, Until::ProfileDone { extra_s: 0.0 });
}

/// Pull-up by `angle` (+ nose up) keeping the angle of attack.
pub fn pull_up(b: &mut Builder, angle: f64, r: &AeroRates, kind: MoveKind) {
    begin(b, kind);
    let w0 = w_body(b);
    let ph = RatePhase::new(1, angle, r.q_pull, r.accel);
    fly_phase(b, Some(ph), ThrustLaw::PathFollow { w_start: w0, w_end: w0 }, Until::ProfileDone { extra_s: 0.0 });
}

/// Aileron roll(s): pull-up by 12° (more from a dive), 2π·count about the roll axis (direction ±1) with the
/// roll-support collective, push back to the entry pitch.
pub fn aileron_roll(b: &mut Builder, dir: f64, count: u32, r: &AeroRates) {
    // Pull up by 12°, or more when the entry is a dive (nose ≈33° down at 29 m/s), so that the
    // roll axis ends at most ≈9° below the horizon and the roll passes belly up.
    let (_, pitch0, _) = b.last().q_eb.euler_angles();
    let climb = 12f64.to_radians().max(-0.15 - pitch0);
    let gentle = AeroRates { q_pull: 0.6, ..*r };
    pull_up(b, climb, &gentle, MoveKind::AileronRoll);
    let l = *b.last();
    // Thrust at the start of the roll (continuity of the collective).
    let f0 = l.f_thrust.unwrap_or(G_M_S2);
    let ph = RatePhase::new(0, dir * std::f64::consts::TAU * count as f64, r.p_roll, 3.0);
    fly_phase(b, Some(ph), ThrustLaw::RollSupport { f0 }, Until::ProfileDone { extra_s: 0.0 });
    let w0 = w_body(b);
    let l = *b.last();
    let (_, pitch, _) = l.q_eb.euler_angles();
    let tilt = crate::tilt::tilt_angle_rad(&b.params.tilt, 0.0, l.vel.norm()).abs();
    let ph = RatePhase::new(1, -tilt - pitch, gentle.q_pull, r.accel);
    fly_phase(b, Some(ph), ThrustLaw::PathFollow { w_start: w0, w_end: w0 }, Until::ProfileDone { extra_s: 0.0 });
}

/// Hammerhead turn (Figs. 6.7–6.9): pull up to the vertical, climb until the climb rate has
/// decayed, yaw 180° about the body 3-axis (direction ±1), dive, pull out level on the
/// reverse track.
pub fn hammerhead(b: &mut Builder, dir: f64, r: &AeroRates) {
    begin(b, MoveKind::Hammerhead);
    let l = *b.last();
    let (_, pitch0, _) = l.q_eb.euler_angles();
    let w0 = w_body(b);
    let up = RatePhase::new(1, std::f64::consts::FRAC_PI_2 - pitch0, r.q_pull, r.accel);
    fly_phase(b, Some(up), ThrustLaw::PathFollow { w_start: w0, w_end: 0.0 }, Until::ProfileDone { extra_s: 0.0 });
    // The yaw about the (horizontal) 3B axis cannot carry the weight: centre it on the apex.
    let yaw = RatePhase::new(2, dir * std::f64::consts::PI, r.r_hammer, 3.0);
    let w_up = 0.5 * G_M_S2 * yaw.prof.duration();
    fly_phase(b, None, ThrustLaw::PathFollow { w_start: 0.0, w_end: 0.0 }, Until::ClimbRateBelow { w_up, t_max: 6.0 });
    fly_phase(b, Some(yaw), ThrustLaw::PathFollow { w_start: 0.0, w_end: 0.0 }, Until::ProfileDone { extra_s: 0.0 });
    fly_phase(b, None, ThrustLaw::PathFollow { w_start: 0.0, w_end: 0.0 }, Until::SpeedAbove { v: 11.0, t_max: 6.0 });
    let l = *b.last();
    let (_, pitch, _) = l.q_eb.euler_angles();
    // Nose is down (pitch ≈ −π/2); pull out to the steady tilt of the exit speed. The pitch
    // rate builds up twice as fast as in the other phases: every 0.1 s of the vertical dive at
    // ≈ 20 m/s costs 2 m of height. 3 rad/s² plans the exit ≈ 9 m higher (33 m instead of 42 m
    // below the entry); flown closed-loop: attitude error ≤ 0.075 rad, 0.011 rad at the exit.
    let v_out = l.vel.norm() + 4.0;
    let tilt = crate::tilt::tilt_angle_rad(&b.params.tilt, 0.0, v_out).abs();
    let out = RatePhase::new(1, -tilt - pitch, r.q_pull.max(1.5f64.min(r.p_roll)), 2.0 * r.accel);
    // The body-z speed of level flight at the nose-down tilt (w_B = v·sin θ, θ = −tilt): with
    // w_B held at 0 the path would follow the nose and leave ≈ 15° down, the fade-out levelling
    // it ≈ 15 m lower.
    let w_level = -v_out * tilt.sin();
    fly_phase(b, Some(out), ThrustLaw::PathFollow { w_start: 0.0, w_end: w_level }, Until::ProfileDone { extra_s: 1.0 });
}

/// Half loop from regular forward flight into inverted flight on the reverse track.
pub fn to_inverted(b: &mut Builder, r: &AeroRates) {
    begin(b, MoveKind::ToInverted);
    let w0 = w_body(b);
    let l = *b.last();
    let a_in = crate::tilt::tilt_angle_rad(&b.params.tilt, 0.0, l.u_x).abs();
    // π plus the tilt at entry and (about) at exit: the nose ends below the horizon again.
    let ph = RatePhase::new(1, std::f64::consts::PI + 2.0 * a_in, r.q_loop, r.accel);
    fly_phase(b, Some(ph), ThrustLaw::PathFollow { w_start: w0, w_end: -w0 }, Until::ProfileDone { extra_s: 0.0 });
    b.inverted = true;
}

/// Pull-out from inverted hover or inverted flight: 180° about the pitch axis into regular
/// flight. From hover the roll-support collective carries the weight; in flight the path
/// follows the attitude (a half loop downwards).
pub fn pull_out(b: &mut Builder, r: &AeroRates) {
    begin(b, MoveKind::PullOut);
    let l = *b.last();
    if l.vel.norm() < 3.0 {
        let f0 = -G_M_S2;
        let ph = RatePhase::new(1, std::f64::consts::PI, r.p_roll, 3.0);
        fly_phase(b, Some(ph), ThrustLaw::CosSupport { f0 }, Until::ProfileDone { extra_s: 0.0 });
    } else {
        let w0 = w_body(b);
        let a_in = crate::tilt::tilt_angle_rad(&b.params.tilt, 0.0, l.u_x).abs();
        let ph = RatePhase::new(1, std::f64::consts::PI + 2.0 * a_in, r.q_pull, r.accel);
        fly_phase(b, Some(ph), ThrustLaw::PathFollow { w_start: w0, w_end: -w0 }, Until::ProfileDone { extra_s: 0.0 });
    }
    b.inverted = false;
}

/// Pitch acceleration of the flip [rad/s²] (as the pull-out from inverted hover).
const FLIP_ACCEL_RAD_S2: f64 = 3.0;
/// Largest support factor k of the flip's collective law tried (f ≤ 2.2 f0 at k = 8, below the
/// collective range in hover).
const FLIP_K_MAX: f64 = 8.0;

/// Flip in place from hover: 2π about the pitch axis (`dir` +1 nose up: back flip, −1 front
/// flip) at the rate limit, with the [`ThrustLaw::FlipSupport`] collective whose factor k is
/// chosen (bisection) so that the flip ends with no vertical speed: the height lost at the knife
/// edges is made up between them and the path stays compact (the thrust leaning back and forth
/// moves it a few metres along the nose, see the tests). Returns k.
pub fn flip(b: &mut Builder, dir: f64, r: &AeroRates) -> f64 {
    begin(b, MoveKind::Flip);
    let ph = RatePhase::new(1, dir * std::f64::consts::TAU, r.p_roll, FLIP_ACCEL_RAD_S2);
    let cp = b.checkpoint();
    let v_down0 = b.last().vel.z;
    let fly = |b: &mut Builder, k: f64| {
        b.rewind(&cp);
        fly_phase(b, Some(ph), ThrustLaw::FlipSupport { f0: G_M_S2, k }, Until::ProfileDone { extra_s: 0.0 });
        b.last().vel.z - v_down0
    };
    // The end's sink rate falls as k grows (more support between the knife edges).
    let (mut lo, mut hi) = (0.0, FLIP_K_MAX);
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if fly(b, mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let k = 0.5 * (lo + hi);
    fly(b, k);
    k
}

/// Largest run-up speed of a flip in place [m/s]: below the recovery's 3 m/s hover threshold.
const FLIP_RUN_UP_MAX_M_S: f64 = 2.5;

/// Flip in place from hover, back to hover at the same place: the thrust leaning back and forth
/// moves a flip along its nose (≈ 10 m backwards for a back flip from hover: the velocity it
/// builds up before each knife edge has one sign), so the flip starts from a slow run-up the
/// other way (guided, f_akro 0), speed `v0` sized (secant on the synthesised end point) so that
/// run-up, fade-in, flip and recovery to hover end where the item began. Returns the run-up
/// speed (+ along the nose) and the end point's distance from the start [m].
pub fn flip_in_place(b: &mut Builder, dir: f64, r: &AeroRates, fade_s: f64, recovery_s: f64) -> (f64, f64) {
    let cp = b.checkpoint();
    let p0 = b.pos();
    let psi = b.heading();
    let nose = V3::new(psi.cos(), psi.sin(), 0.0);
    let fly = |b: &mut Builder, v0: f64| {
        b.rewind(&cp);
        if v0.abs() > 0.05 {
            // Backwards: the track behind the nose (sideslip π), the heading kept.
            let back = if v0 < 0.0 { std::f64::consts::PI } else { 0.0 };
            b.chi = psi + back;
            b.beta = back;
            crate::segments::accel::change_speed(b, v0.abs(), 0.0, MoveKind::Accelerate);
        }
        fade_in(b, fade_s);
        flip(b, dir, r);
        recovery(b, recovery_s, fade_s, 4.0);
        (b.pos() - p0).dot(&nose)
    };
    // The end point moves almost linearly with the run-up speed.
    let (mut v_a, mut d_a) = (0.0, fly(b, 0.0));
    let (mut v_b, mut d_b) = (1.0, fly(b, 1.0));
    for _ in 0..3 {
        if (d_b - d_a).abs() < 1e-9 {
            break;
        }
        let v = (v_b - d_b * (v_b - v_a) / (d_b - d_a)).clamp(-FLIP_RUN_UP_MAX_M_S, FLIP_RUN_UP_MAX_M_S);
        (v_a, d_a) = (v_b, d_b);
        (v_b, d_b) = (v, fly(b, v));
    }
    let end = b.pos() - p0;
    (v_b, (end.x * end.x + end.y * end.y).sqrt())
}

/// Recovery into steady level flight along the current horizontal track (or hover if slow),
/// blending velocity with the 5th-order law and the X-frame attitude from the maneuver's end
/// attitude to level, while f_akro fades out (eq. 7.9). Returns the exit speed.
/// `u_max` caps the exit speed (the level-flight speed limit: a maneuver entered from a dive may
/// leave faster than level flight can hold).
pub fn recovery(b: &mut Builder, duration_s: f64, fade_s: f64, v_vert_accel: f64) -> f64 {
    recovery_capped(b, duration_s, fade_s, v_vert_accel, f64::INFINITY)
}

/// [`recovery`] with the exit speed capped at `u_max` [m/s].
pub fn recovery_capped(b: &mut Builder, duration_s: f64, fade_s: f64, v_vert_accel: f64, u_max: f64) -> f64 {
    let l = *b.last();
    b.begin(MoveKind::Recovery, Tolerances { pos_m: 20.0, vel_m_s: 5.0, min_speed_m_s: 0.0 });
    let vh = V3::new(l.vel.x, l.vel.y, 0.0);
    let u_exit = vh.norm().min(u_max);
    let slow = u_exit < 3.0;
    // X-frame Euler angles that reproduce the end attitude with the steady α*, β = 0.
    let probe = Regular { vel: l.vel, acc: V3::zeros(), chi: 0.0, theta_xr: 0.0, phi_xr: 0.0, beta: 0.0, u_x: vh.norm() };
    let (q_xe_probe, q_eb_probe, _) = b.attitude(&probe);
    let q_bx = q_xe_probe.inverse() * q_eb_probe;
    let q_xe0 = l.q_eb * q_bx.inverse();
    let (phi0, th0, chi0) = q_xe0.euler_angles();
    let chi_track = if slow { chi0 } else { vh.y.atan2(vh.x) };
    let chi_end = chi0 + super::wrap_pi(chi_track - chi0);
    let v_end = if slow { V3::zeros() } else { V3::new(chi_track.cos(), chi_track.sin(), 0.0) * u_exit };
    let t = duration_s.max(1.875 * (l.vel - v_end).norm() / v_vert_accel).max(fade_s);
    let n = Builder::n_samples(t);
    let t = n as f64 * DT_SAMPLE_S;
    for i in 1..=n {
        let x = i as f64 * DT_SAMPLE_S / t;
        let (s, ds) = smooth(x);
        let vel = l.vel + (v_end - l.vel) * s;
        let acc = (v_end - l.vel) * (ds / t);
        b.f_akro = (1.0 - i as f64 * DT_SAMPLE_S / fade_s).max(0.0);
        let vh = V3::new(vel.x, vel.y, 0.0).norm();
        let r = Regular {
            vel,
            acc,
            chi: chi0 + (chi_end - chi0) * s,
            theta_xr: th0 * (1.0 - s),
            phi_xr: phi0 * (1.0 - s),
            beta: 0.0,
            u_x: if slow { u_exit * (1.0 - s) } else { vh },
        };
        b.push_regular(&r);
    }
    b.f_akro = 0.0;
    if slow {
        0.0
    } else {
        u_exit
    }
}

/// Straight flight during which f_akro ramps from 0 to 1 (fade-in before aerobatics, eq. 7.9).
pub fn fade_in(b: &mut Builder, fade_s: f64) {
    b.begin(MoveKind::FadeIn, Tolerances { pos_m: 10.0, vel_m_s: 3.0, min_speed_m_s: 0.0 });
    let n = Builder::n_samples(fade_s);
    let r = b.steady();
    for i in 1..=n {
        b.f_akro = i as f64 / n as f64;
        b.push_regular(&r);
    }
}
