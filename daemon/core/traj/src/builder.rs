//! 50 Hz synthesis buffer: segments append samples (dt = 0.02 s); `finish` derives the nominal
//! rates (numerically, 6.3.4) and controls (6.3.7) and stores every 10th sample as a node (6.1).

use crate::controls::{ControlInput, NominalControls};
use crate::envelope::Envelope;
use crate::node::{ManeuverId, MoveKind, Node, Tolerances, DT_SAMPLE_S};
use crate::quat::{body_delta, to_arr, yaw, Uq, V3};
use akro_model::tilt::steady_tilt_rad;
use akro_model::Drag;
use akro_params::{HeliParams, G_M_S2};
use std::cell::Cell;

/// Samples per node (dT/dt).
pub const SAMPLES_PER_NODE: usize = 10;

/// One 50 Hz sample of the synthesised trajectory.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t: f64,
    pub pos: V3,
    pub vel: V3,
    pub acc: V3,
    pub q_xe: Uq,
    pub q_eb: Uq,
    /// [α, β, γ] (eq. 6.1).
    pub alpha_bx: [f64; 3],
    /// Designed body rates (aerobatics); None: derived from the attitude.
    pub omega: Option<V3>,
    /// Designed specific thrust along −zB; None: from the kinematics.
    pub f_thrust: Option<f64>,
    pub u_x: f64,
    pub f_akro: f64,
    pub m: ManeuverId,
    pub inverted: bool,
    pub item: Option<u16>,
}

/// Kinematic state of regular (non-aerobatic) flight: X-frame Euler angles plus α*.
#[derive(Debug, Clone, Copy)]
pub struct Regular {
    pub vel: V3,
    pub acc: V3,
    /// Track angle χ (yaw of X).
    pub chi: f64,
    /// Pitch of X, eq. 6.21.
    pub theta_xr: f64,
    /// Bank of X, eq. 6.16.
    pub phi_xr: f64,
    /// Sideslip β_BX (unwrapped).
    pub beta: f64,
    /// Speed along the path.
    pub u_x: f64,
}

/// Synthesis buffer and the flight state carried from segment to segment.
pub struct Builder<'a> {
    pub params: &'a HeliParams,
    pub env: &'a Envelope,
    pub samples: Vec<Sample>,
    pub move_id: u32,
    pub kind: MoveKind,
    pub tol: Tolerances,
    pub item: Option<u16>,
    pub inverted: bool,
    pub f_akro: f64,
    /// Track and sideslip of the last regular sample (unwrapped).
    pub chi: f64,
    pub beta: f64,
    /// θ_XR of the last regular sample (non-zero in steady dives, see [`Self::steady`]).
    pub theta_xr: f64,
    /// The last [`Self::attitude`] with the bits of what it depends on (φ_XR, θ_XR, χ, β, u_X,
    /// inverted, the airframe): holds, hover, straight legs and loiters repeat one attitude for
    /// every sample, and its trigonometry was a third of a compile (issue 16).
    last_attitude: Cell<Option<([u64; 7], Attitude)>>,
    /// Positions only ([`Self::path_only`]).
    path_only: bool,
}

/// X-frame and body attitude with [α, β, γ] (see [`Builder::attitude`]).
type Attitude = (Uq, Uq, [f64; 3]);

/// Fraction of the servo range the nominal collective may use: the margin left to the heave
/// feedback (checked by the compiler over every node).
pub const COL_MARGIN: f64 = 0.9;

/// Body-axis fuselage drag that reproduces the tilt law (NOTES §1: D = m g tan α), the model
/// the simulated plant flies (`akro_model::Drag`), as an acceleration in NED [m/s²].
pub fn drag_acc_ned(p: &HeliParams, q_eb: &Uq, vel: &V3) -> V3 {
    let vb = q_eb.inverse_transform_vector(vel);
    let d = Drag::new(p).force_b([vb.x, vb.y, vb.z]);
    q_eb.transform_vector(&(V3::new(d[0], d[1], d[2]) / p.body.mass_kg))
}

/// The limit of control channel `ch` for the nominal controls: the servo limit, for the
/// collective (channel 2) [`COL_MARGIN`] of it.
fn control_limit(ctl: &NominalControls, ch: usize) -> f64 {
    if ch == 2 {
        COL_MARGIN * ctl.limit()
    } else {
        ctl.limit()
    }
}

/// Gravity in NED [m/s²].
pub fn gravity() -> V3 {
    V3::new(0.0, 0.0, G_M_S2)
}

/// The longest trajectory compiled: 2 h of flight at 50 Hz (longer than any endurance of the
/// airframe; ≈ 360 000 samples).
pub const MAX_SAMPLES: usize = 2 * 3600 * 50;

/// What a trial synthesis is rewound to (see [`Builder::checkpoint`]).
#[derive(Debug, Clone, Copy)]
pub struct Checkpoint {
    len: usize,
    move_id: u32,
    kind: MoveKind,
    tol: Tolerances,
    item: Option<u16>,
    inverted: bool,
    f_akro: f64,
    chi: f64,
    beta: f64,
    theta_xr: f64,
}

impl<'a> Builder<'a> {
    /// The state now, for [`Self::rewind`]: segments sized by trial (the flip's run-up speed)
    /// are synthesised, measured and rewound.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            len: self.samples.len(),
            move_id: self.move_id,
            kind: self.kind,
            tol: self.tol,
            item: self.item,
            inverted: self.inverted,
            f_akro: self.f_akro,
            chi: self.chi,
            beta: self.beta,
            theta_xr: self.theta_xr,
        }
    }

    /// Drops everything synthesised since `c` was taken.
    pub fn rewind(&mut self, c: &Checkpoint) {
        self.samples.truncate(c.len);
        (self.move_id, self.kind, self.tol, self.item, self.inverted) = (c.move_id, c.kind, c.tol, c.item, c.inverted);
        (self.f_akro, self.chi, self.beta, self.theta_xr) = (c.f_akro, c.chi, c.beta, c.theta_xr);
    }

    pub fn new(params: &'a HeliParams, env: &'a Envelope, pos: V3, yaw_rad: f64, kind: MoveKind) -> Self {
        let mut b = Self {
            params,
            env,
            samples: Vec::with_capacity(256),
            move_id: 1,
            kind,
            tol: Tolerances::default(),
            item: None,
            inverted: false,
            f_akro: 0.0,
            chi: yaw_rad,
            beta: 0.0,
            theta_xr: 0.0,
            last_attitude: Cell::new(None),
            path_only: false,
        };
        let r = Regular { vel: V3::zeros(), acc: V3::zeros(), chi: yaw_rad, theta_xr: 0.0, phi_xr: 0.0, beta: 0.0, u_x: 0.0 };
        let s = b.make_regular(0.0, pos, &r);
        b.samples.push(s);
        b
    }

    /// As [`Self::new`] for the path alone (the compiler's fly-by geometry: where a curve ends):
    /// regular samples get no attitude (identity, [α, β, γ] = 0), the positions are the same bit
    /// for bit (they integrate the velocities only). Not for [`Self::finish`].
    pub fn path_only(params: &'a HeliParams, env: &'a Envelope, pos: V3, yaw_rad: f64, kind: MoveKind) -> Self {
        let mut b = Self::new(params, env, pos, yaw_rad, kind);
        b.path_only = true;
        b
    }

    /// Re-creates the single start sample in regular or inverted attitude (γ = 0 or π).
    pub fn restart_inverted(&mut self, inverted: bool) {
        self.inverted = inverted;
        let r = self.steady();
        let pos = self.pos();
        self.samples.truncate(1);
        self.samples[0] = self.make_regular(0.0, pos, &r);
    }

    pub fn last(&self) -> &Sample {
        self.samples.last().expect("builder starts with one sample")
    }

    pub fn t(&self) -> f64 {
        self.last().t
    }

    pub fn pos(&self) -> V3 {
        self.last().pos
    }

    /// Starts a new move (new m_ID).
    pub fn begin(&mut self, kind: MoveKind, tol: Tolerances) {
        self.move_id += 1;
        self.kind = kind;
        self.tol = tol;
    }

    /// Current heading ψ = χ − β (eq. 6.9), valid after regular samples.
    pub fn heading(&self) -> f64 {
        self.chi - self.beta
    }

    fn m(&self) -> ManeuverId {
        ManeuverId { id: self.move_id, kind: self.kind, tol: self.tol }
    }

    /// Body attitude from X and α* (eq. 6.3), the tilt applied about 2X so that the thrust leans
    /// along the track for every sideslip (equal to q_β q_α of eq. 6.4 at β = 0 and β = π).
    pub fn attitude(&self, r: &Regular) -> Attitude {
        let key = [r.phi_xr, r.theta_xr, r.chi, r.beta, r.u_x].map(f64::to_bits);
        // The airframe by address: `params` is a pub field, and what it points to cannot change
        // while borrowed.
        let key = [key[0], key[1], key[2], key[3], key[4], self.inverted as u64, self.params as *const HeliParams as u64];
        if let Some((k, a)) = self.last_attitude.get() {
            if k == key {
                return a;
            }
        }
        let a = self.attitude_uncached(r);
        self.last_attitude.set(Some((key, a)));
        a
    }

    fn attitude_uncached(&self, r: &Regular) -> Attitude {
        let q_xe = Uq::from_euler_angles(r.phi_xr, r.theta_xr, r.chi);
        // Tilt of steady flight with the plant's drag: eq. 5.17 within its identified range.
        let alpha = steady_tilt_rad(&Drag::new(self.params), r.beta, r.u_x);
        let gamma = if self.inverted { std::f64::consts::PI } else { 0.0 };
        let q_tilt = Uq::from_axis_angle(&V3::y_axis(), -alpha.abs());
        let q_bx = q_tilt * yaw(-r.beta) * Uq::from_axis_angle(&V3::x_axis(), gamma);
        (q_xe, q_xe * q_bx, [alpha, r.beta, gamma])
    }

    fn make_regular(&self, t: f64, pos: V3, r: &Regular) -> Sample {
        let (q_xe, q_eb, alpha_bx) = if self.path_only { (Uq::identity(), Uq::identity(), [0.0; 3]) } else { self.attitude(r) };
        Sample {
            t,
            pos,
            vel: r.vel,
            acc: r.acc,
            q_xe,
            q_eb,
            alpha_bx,
            omega: None,
            f_thrust: None,
            u_x: r.u_x,
            f_akro: self.f_akro,
            m: self.m(),
            inverted: self.inverted,
            item: self.item,
        }
    }

    /// Appends one regular sample dt after the last; position by trapezoidal integration.
    pub fn push_regular(&mut self, r: &Regular) {
        let last = *self.last();
        let pos = last.pos + (last.vel + r.vel) * (0.5 * DT_SAMPLE_S);
        let s = self.make_regular(last.t + DT_SAMPLE_S, pos, r);
        self.chi = r.chi;
        self.beta = r.beta;
        self.theta_xr = r.theta_xr;
        self.samples.push(s);
    }

    /// Appends one regular sample at a given position (closed-form paths such as circles).
    pub fn push_regular_at(&mut self, pos: V3, r: &Regular) {
        let t = self.t() + DT_SAMPLE_S;
        let s = self.make_regular(t, pos, r);
        self.chi = r.chi;
        self.beta = r.beta;
        self.theta_xr = r.theta_xr;
        self.samples.push(s);
    }

    /// Appends a free (aerobatic) sample with its designed rates and thrust.
    #[allow(clippy::too_many_arguments)]
    pub fn push_free(&mut self, pos: V3, vel: V3, acc: V3, q_eb: Uq, omega: V3, f_thrust: f64, u_x: f64) {
        let last_t = self.t();
        // X frame during aerobatics: the body attitude without γ (guidance is open, 7.3).
        let gamma = if self.inverted { std::f64::consts::PI } else { 0.0 };
        let q_xe = q_eb * Uq::from_axis_angle(&V3::x_axis(), -gamma);
        self.samples.push(Sample {
            t: last_t + DT_SAMPLE_S,
            pos,
            vel,
            acc,
            q_xe,
            q_eb,
            alpha_bx: [0.0, 0.0, gamma],
            omega: Some(omega),
            f_thrust: Some(f_thrust),
            u_x,
            f_akro: self.f_akro,
            m: self.m(),
            inverted: self.inverted,
            item: self.item,
        });
    }

    /// The regular state of the last sample, at rest in its attitude (hover, straight flight,
    /// or a steady dive, which keeps its θ_XR).
    pub fn steady(&self) -> Regular {
        let l = self.last();
        let theta_xr = if l.vel.z.abs() > 1e-9 { self.theta_xr } else { 0.0 };
        Regular { vel: l.vel, acc: V3::zeros(), chi: self.chi, theta_xr, phi_xr: 0.0, beta: self.beta, u_x: l.u_x }
    }

    /// Holds the current steady state (hover, or straight flight at constant velocity) for `n`
    /// samples (at most up to [`MAX_SAMPLES`]: the compiler refuses a longer trajectory, and a
    /// hold of 10⁹ s sent over a link must not take the memory or the CPU with it).
    pub fn hold_samples(&mut self, n: usize) {
        let r = self.steady();
        for _ in 0..n.min((MAX_SAMPLES + 1).saturating_sub(self.samples.len())) {
            self.push_regular(&r);
        }
    }

    /// Beyond the longest trajectory the compiler accepts ([`MAX_SAMPLES`]).
    pub fn too_long(&self) -> bool {
        self.samples.len() > MAX_SAMPLES
    }

    /// Number of samples for a duration (rounded, at least one).
    pub fn n_samples(duration_s: f64) -> usize {
        ((duration_s / DT_SAMPLE_S).round() as usize).max(1)
    }

    /// Pads with the steady state until the last sample is a node (6.1: segments end at nodes).
    pub fn pad_to_node(&mut self) {
        let rem = (self.samples.len() - 1) % SAMPLES_PER_NODE;
        if rem != 0 {
            self.hold_samples(SAMPLES_PER_NODE - rem);
        }
    }

    /// Derives rates and controls and returns every 10th sample as a node.
    pub fn finish(self) -> Vec<Node> {
        self.finish_checked().0
    }

    /// As [`Self::finish`], also returning the worst nominal control beyond the servo limit, or
    /// for the collective beyond [`COL_MARGIN`] of it (node index, channel, unclamped value).
    pub fn finish_checked(mut self) -> (Vec<Node>, Option<(usize, usize, f64)>) {
        debug_assert!(!self.path_only, "a path-only synthesis has no attitude to finish");
        self.pad_to_node();
        let n = self.samples.len();
        let ctl = NominalControls::new(self.params);
        let mut nodes = Vec::with_capacity(n / SAMPLES_PER_NODE + 1);
        let mut worst: Option<(usize, usize, f64)> = None;
        for i in (0..n).step_by(SAMPLES_PER_NODE) {
            let s = &self.samples[i];
            let rates = self.rates_at(i);
            let raw = self.raw_controls(&ctl, &rates, i);
            for (ch, u) in raw.iter().enumerate() {
                let over = u.abs() - control_limit(&ctl, ch);
                if over > 1e-9 && worst.is_none_or(|w: (usize, usize, f64)| over > w.2.abs() - control_limit(&ctl, w.1)) {
                    worst = Some((nodes.len(), ch, *u));
                }
            }
            nodes.push(Node {
                t_s: s.t,
                pos_ned_m: s.pos.into(),
                vel_ned_m_s: s.vel.into(),
                acc_ned_m_s2: s.acc.into(),
                q_xe: to_arr(&s.q_xe),
                q_eb: to_arr(&s.q_eb),
                omega_b_rad_s: rates[0].into(),
                alpha_bx: s.alpha_bx,
                u_nom: raw.map(|u| u.clamp(-ctl.limit(), ctl.limit())),
                u_x_m_s: s.u_x,
                f_akro: s.f_akro,
                m: s.m,
                aerobatic: s.m.kind.is_aerobatic(),
                inverted: s.inverted,
                item_seq: s.item,
            });
        }
        (nodes, worst)
    }

    /// Whether every nominal control keeps its margin: the same as
    /// `self.finish_checked().1.is_none()` without building the nodes, and stopping at the first
    /// node beyond (the trial syntheses of the compiler — cruise speed limit, curve and climb
    /// margins — mostly fail; issue 16).
    pub fn within_margin(mut self) -> bool {
        self.pad_to_node();
        let ctl = NominalControls::new(self.params);
        // `!(over > 1e-9)`, not `over <= 1e-9`: a NaN is no excess in `finish_checked` either.
        (0..self.samples.len())
            .step_by(SAMPLES_PER_NODE)
            .all(|i| self.raw_controls(&ctl, &self.rates_at(i), i).iter().enumerate().all(|(ch, u)| !(u.abs() - control_limit(&ctl, ch) > 1e-9)))
    }

    /// Nominal rate ω with its first and second derivatives at sample `i`: ω as
    /// [`nominal_rates`], the derivatives central differences (one-sided at the ends) of ω and
    /// ω̇. Computed from the samples i−3..=i+2 alone, bit for bit what differencing the whole
    /// sequence gives there: the nodes need them at every 10th sample only (issue 16).
    fn rates_at(&self, i: usize) -> [V3; 3] {
        let s = &self.samples;
        let n = s.len();
        let dt = DT_SAMPLE_S;
        // Forward body increments k → k+1 for k in k0..k1, each computed once.
        let (lo, hi) = (i.saturating_sub(2), (i + 3).min(n));
        let (k0, k1) = (lo.saturating_sub(1), hi.min(n.saturating_sub(1)).max(lo.saturating_sub(1)));
        let mut fwd = [V3::zeros(); 6];
        for k in k0..k1 {
            fwd[k - k0] = body_delta(&s[k].q_eb, &s[k + 1].q_eb) / dt;
        }
        let fwd_at = |k: usize| (k < n - 1).then(|| fwd[k - k0]);
        let mut w = [V3::zeros(); 5];
        for j in lo..hi {
            w[j - lo] = match s[j].omega {
                Some(o) => o,
                None => match (j.checked_sub(1).and_then(fwd_at), fwd_at(j)) {
                    (Some(a), Some(b)) => (a + b) * 0.5,
                    (Some(a), None) | (None, Some(a)) => a,
                    (None, None) => V3::zeros(),
                },
            };
        }
        let w_at = |j: usize| w[j - lo];
        let deriv = |x: &dyn Fn(usize) -> V3, j: usize| -> V3 {
            if n < 2 {
                V3::zeros()
            } else if j == 0 {
                (x(1) - x(0)) / dt
            } else if j + 1 == n {
                (x(j) - x(j - 1)) / dt
            } else {
                (x(j + 1) - x(j - 1)) / (2.0 * dt)
            }
        };
        let wd_at = |j: usize| deriv(&w_at, j);
        [w_at(i), wd_at(i), deriv(&wd_at, i)]
    }

    /// The unclamped nominal controls (6.3.7) at sample `i`.
    fn raw_controls(&self, ctl: &NominalControls, [w, wd, wdd]: &[V3; 3], i: usize) -> [f64; 4] {
        let s = &self.samples[i];
        let vel_b = s.q_eb.inverse_transform_vector(&s.vel);
        let f_t = match s.f_thrust {
            Some(f) => f,
            None => {
                let f_vec = s.acc - gravity() - drag_acc_ned(self.params, &s.q_eb, &s.vel);
                -s.q_eb.transform_vector(&V3::z()).dot(&f_vec)
            }
        };
        let input = ControlInput { omega: (*w).into(), omega_dot: (*wd).into(), omega_ddot: (*wdd).into(), vel_b: vel_b.into(), f_thrust_m_s2: f_t };
        ctl.compute_raw(&input)
    }

    /// The 50 Hz samples with their nominal rates (for tests of the synthesis).
    pub fn samples_with_rates(&self) -> Vec<(Sample, V3)> {
        let w = nominal_rates(&self.samples);
        self.samples.iter().copied().zip(w).collect()
    }
}

/// Nominal rates: designed, else from the attitude sequence (mean of the two one-sided body
/// increments, second-order accurate; 6.3.4 "calculated numerically for each time step").
pub fn nominal_rates(s: &[Sample]) -> Vec<V3> {
    let n = s.len();
    let dt = DT_SAMPLE_S;
    // Forward body increments, each computed once (the backward one of i is the forward of i−1).
    let fwd: Vec<V3> = s.windows(2).map(|w| body_delta(&w[0].q_eb, &w[1].q_eb) / dt).collect();
    (0..n)
        .map(|i| match s[i].omega {
            Some(o) => o,
            None => match (i.checked_sub(1).map(|j| fwd[j]), fwd.get(i).copied()) {
                (Some(a), Some(b)) => (a + b) * 0.5,
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => V3::zeros(),
            },
        })
        .collect()
}
