//! On-board trajectory generator: the finite state machine of Fig. 7.2 (InitGuidance,
//! MoveAndRotateTrajectory, CalculateS, CalculateTrajNow, MaintainAll), anchoring (eqs. 7.1–7.6),
//! the running variable s (eqs. 7.7–7.17) and the reconstruction by smoothing splines over the
//! nodes k−2..k+3 (eq. 6.22) and Slerp for attitudes (eq. 4.41).

use crate::builder::Builder;
use crate::envelope::Envelope;
use crate::node::{CompiledTrajectory, MoveKind, Node, Reference, DT_NODE_S, DT_SAMPLE_S};
use crate::quat::{from_arr, slerp, to_arr, yaw, V3};
use crate::spline::{eval, SmoothingSpline, WINDOW};
use akro_params::HeliParams;

/// Smoothing weight of the reconstruction (node units); small: the thesis shows visible but
/// mild smoothing (Fig. 6.10).
pub const SPLINE_LAMBDA: f64 = 0.01;

/// States of Fig. 7.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GenState {
    InitGuidance,
    MoveAndRotateTrajectory,
    CalculateS,
    CalculateTrajNow,
    MaintainAll,
}

/// Number of spline-reconstructed scalars per node.
const NSIG: usize = 21;

fn signals(n: &Node) -> [f64; NSIG] {
    let mut o = [0.0; NSIG];
    o[0..3].copy_from_slice(&n.pos_ned_m);
    o[3..6].copy_from_slice(&n.vel_ned_m_s);
    o[6..9].copy_from_slice(&n.acc_ned_m_s2);
    o[9..12].copy_from_slice(&n.omega_b_rad_s);
    o[12..15].copy_from_slice(&n.alpha_bx);
    o[15..19].copy_from_slice(&n.u_nom);
    o[19] = n.u_x_m_s;
    o[20] = n.f_akro;
    o
}

/// Trajectory generator (Fig. 7.2).
#[derive(Debug, Clone)]
pub struct TrajectoryGenerator {
    nodes: Vec<Node>,
    item_end_node: Vec<(u16, usize)>,
    next_item: usize,
    reached: Vec<u16>,
    dt_s: f64,
    spline: SmoothingSpline,
    state: GenState,
    /// Compiled reference point and the anchoring applied to it (eqs. 7.1–7.5).
    compiled_start: V3,
    compiled_yaw: f64,
    anchor_pos: V3,
    anchor_yaw: f64,
    anchor_at_heli: bool,
    k: usize,
    s_time: f64,
    s_pos: f64,
    coef: [[f64; 4]; NSIG],
    coef_k: usize,
    last: Option<Reference>,
}

impl TrajectoryGenerator {
    /// Replays a compiled trajectory where it was compiled (geographic missions): the reference
    /// point R stays at the compiled start pose. `dt_s` is the tick (0.02 s); a non-finite or
    /// non-positive value falls back to 0.02 s.
    pub fn new(traj: CompiledTrajectory, dt_s: f64) -> Self {
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 { dt_s } else { DT_SAMPLE_S };
        let start = V3::from(traj.start_pos_ned_m);
        let mut nodes = traj.nodes;
        if nodes.is_empty() {
            // Defensive: an empty trajectory is a hover at its start.
            let p = HeliParams::akroheli();
            let env = Envelope::default();
            let mut b = Builder::new(&p, &env, start, traj.start_yaw_rad, MoveKind::Hover);
            b.hold_samples(10);
            nodes = b.finish();
        }
        Self {
            nodes,
            item_end_node: traj.item_end_node,
            next_item: 0,
            reached: Vec::new(),
            dt_s,
            spline: SmoothingSpline::new(SPLINE_LAMBDA),
            state: GenState::InitGuidance,
            compiled_start: start,
            compiled_yaw: traj.start_yaw_rad,
            anchor_pos: start,
            anchor_yaw: traj.start_yaw_rad,
            anchor_at_heli: false,
            k: 0,
            s_time: 0.0,
            s_pos: 0.0,
            coef: [[0.0; 4]; NSIG],
            coef_k: usize::MAX,
            last: None,
        }
    }

    /// Like `new`, but InitGuidance moves the reference point R to the helicopter's position
    /// at the first tick and rotates it to `yaw_rad` (eqs. 7.1–7.2): for relative missions.
    pub fn new_anchored_at_heli(traj: CompiledTrajectory, dt_s: f64, yaw_rad: f64) -> Self {
        let mut g = Self::new(traj, dt_s);
        g.anchor_at_heli = true;
        if yaw_rad.is_finite() {
            g.anchor_yaw = yaw_rad;
        }
        g
    }

    /// Position hold (MaintainAll from the first tick) at `pos_ned_m`, heading `yaw_rad`,
    /// regular or inverted, with the model's hover controls.
    pub fn hover_at(pos_ned_m: [f64; 3], yaw_rad: f64, inverted: bool, params: &HeliParams, dt_s: f64) -> Self {
        let env = Envelope::default();
        let pos = if pos_ned_m.iter().all(|v| v.is_finite()) { V3::from(pos_ned_m) } else { V3::zeros() };
        let yaw_rad = if yaw_rad.is_finite() { yaw_rad } else { 0.0 };
        let mut b = Builder::new(params, &env, pos, yaw_rad, MoveKind::Hover);
        b.restart_inverted(inverted);
        b.hold_samples(10);
        let nodes = b.finish();
        let traj = CompiledTrajectory {
            nodes,
            dt_node_s: DT_NODE_S,
            item_end_node: Vec::new(),
            start_pos_ned_m: pos.into(),
            start_yaw_rad: yaw_rad,
            ends_on_ground: false,
        };
        let mut g = Self::new(traj, dt_s);
        g.k = g.nodes.len() - 1;
        g.state = GenState::MaintainAll;
        g
    }

    pub fn state(&self) -> GenState {
        self.state
    }

    pub fn finished(&self) -> bool {
        self.state == GenState::MaintainAll
    }

    /// Items reached since the last call (for MISSION_ITEM_REACHED), drained.
    pub fn reached_items(&mut self) -> Vec<u16> {
        std::mem::take(&mut self.reached)
    }

    /// The nodes being replayed (compiled frame).
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// Current node index k.
    pub fn node_index(&self) -> usize {
        self.k
    }

    /// Re-anchoring after an aerobatic maneuver (7.3): the path is moved so that the reference
    /// position now coincides with `pos_ned_m`. Non-finite input is ignored.
    pub fn reanchor(&mut self, pos_ned_m: [f64; 3]) {
        if !pos_ned_m.iter().all(|v| v.is_finite()) {
            return;
        }
        if let Some(r) = self.last {
            self.anchor_pos += V3::from(pos_ned_m) - V3::from(r.pos_ned_m);
        }
    }

    /// Compiled → NED transform of eqs. 7.3–7.6.
    fn rot(&self) -> nalgebra::UnitQuaternion<f64> {
        yaw(self.anchor_yaw - self.compiled_yaw)
    }

    fn map_pos(&self, p: V3) -> V3 {
        self.rot().transform_vector(&(p - self.compiled_start)) + self.anchor_pos
    }

    fn node_pos(&self, k: usize) -> V3 {
        self.map_pos(V3::from(self.nodes[k.min(self.nodes.len() - 1)].pos_ned_m))
    }

    fn kmax(&self) -> usize {
        self.nodes.len() - 1
    }

    fn update_coefficients(&mut self) {
        if self.coef_k == self.k {
            return;
        }
        let kmax = self.kmax() as isize;
        let mut win = [[0.0; NSIG]; WINDOW];
        for (j, w) in win.iter_mut().enumerate() {
            let idx = (self.k as isize + j as isize - 2).clamp(0, kmax) as usize;
            *w = signals(&self.nodes[idx]);
        }
        for (sig, c) in self.coef.iter_mut().enumerate() {
            let y: [f64; WINDOW] = std::array::from_fn(|j| win[j][sig]);
            *c = self.spline.coefficients(&y);
        }
        self.coef_k = self.k;
    }

    /// c̃_pos of eq. 7.10 at node k.
    fn c_pos_tilde(n: &Node) -> f64 {
        if !n.m.kind.is_horizontal_flight() {
            0.0
        } else if n.u_x_m_s >= 10.0 {
            1.0
        } else if n.u_x_m_s >= 2.0 {
            (n.u_x_m_s - 2.0) / 8.0
        } else {
            0.0
        }
    }

    /// s_pos of eq. 7.16 with the bounds of eq. 7.17.
    fn calc_s_pos(&self, est: V3) -> f64 {
        let a = self.node_pos(self.k);
        let b = self.node_pos(self.k + 1);
        let d = b - a;
        let l2 = d.norm_squared();
        if l2 < 1e-9 {
            return self.s_time;
        }
        let raw = (est - a).dot(&d) / l2;
        let lo = 0.5 * self.s_time;
        let hi = 2.0 * self.s_time;
        raw.clamp(lo, hi.max(lo)).clamp(0.0, 1.0).max(self.s_pos)
    }

    /// One tick: CalculateS from the estimated position/velocity (eqs. 7.7–7.17), then
    /// CalculateTrajNow. Returns the reference now.
    pub fn step(&mut self, est_pos_ned_m: [f64; 3], est_vel_ned_m_s: [f64; 3]) -> Reference {
        let est_ok = est_pos_ned_m.iter().chain(est_vel_ned_m_s.iter()).all(|v| v.is_finite());
        let est = V3::from(est_pos_ned_m);
        if self.state == GenState::InitGuidance {
            if self.anchor_at_heli && est_ok {
                self.anchor_pos = est; // eq. 7.1
            }
            self.state = GenState::MoveAndRotateTrajectory;
        }
        if self.state == GenState::MoveAndRotateTrajectory {
            self.k = 0;
            self.s_time = 0.0;
            self.s_pos = 0.0;
            self.state = if self.kmax() == 0 { GenState::MaintainAll } else { GenState::CalculateS };
            self.collect_reached();
            return self.calc_traj_now(0.0, 0.0, 1.0);
        }
        if self.state == GenState::MaintainAll {
            return self.calc_traj_now(0.0, 0.0, 1.0);
        }
        // CalculateS.
        let mut c_pos;
        let mut s;
        loop {
            let node = self.nodes[self.k];
            c_pos = (1.0 - node.f_akro.clamp(0.0, 1.0)) * Self::c_pos_tilde(&node); // eq. 7.11
            if !est_ok {
                c_pos = 0.0;
            }
            self.s_time += self.dt_s / DT_NODE_S; // eq. 7.13
            if c_pos > 0.0 {
                self.s_pos = self.calc_s_pos(est);
            }
            s = (1.0 - c_pos) * self.s_time + c_pos * self.s_pos; // eqs. 7.7, 7.12
            if s < 1.0 {
                break;
            }
            // Node passed: k := k + 1; the overshoot in time is carried to the new node.
            self.k += 1;
            self.s_time = (self.s_time - 1.0).max(0.0) - self.dt_s / DT_NODE_S;
            self.s_pos = 0.0;
            self.collect_reached();
            if self.k >= self.kmax() {
                self.k = self.kmax();
                self.state = GenState::MaintainAll;
                return self.calc_traj_now(0.0, 0.0, 1.0);
            }
        }
        self.state = GenState::CalculateS;
        self.calc_traj_now(s, c_pos, 1.0 - c_pos)
    }

    fn collect_reached(&mut self) {
        while self.next_item < self.item_end_node.len() && self.item_end_node[self.next_item].1 <= self.k {
            self.reached.push(self.item_end_node[self.next_item].0);
            self.next_item += 1;
        }
    }

    /// CalculateTrajNow: splines at s for the scalars, Slerp for the attitudes, anchoring applied.
    fn calc_traj_now(&mut self, s: f64, c_pos: f64, c_time: f64) -> Reference {
        let kmax = self.kmax();
        let finished = self.state == GenState::MaintainAll;
        let k = self.k.min(kmax);
        let node = self.nodes[k];
        let rot = self.rot();
        let (sig, q_xe, q_eb, t_s) = if finished || k == kmax {
            (signals(&self.nodes[kmax]), node.q_xe, node.q_eb, node.t_s)
        } else {
            self.update_coefficients();
            let next = self.nodes[k + 1];
            let sig: [f64; NSIG] = std::array::from_fn(|i| eval(&self.coef[i], s));
            (sig, slerp(node.q_xe, next.q_xe, s), slerp(node.q_eb, next.q_eb, s), node.t_s + s * DT_NODE_S)
        };
        let pos = self.map_pos(V3::new(sig[0], sig[1], sig[2]));
        let mut vel = rot.transform_vector(&V3::new(sig[3], sig[4], sig[5]));
        let mut acc = rot.transform_vector(&V3::new(sig[6], sig[7], sig[8]));
        if finished {
            // MaintainAll: the helicopter stays in hover (7.2.1).
            vel = V3::zeros();
            acc = V3::zeros();
        }
        let q_xe = to_arr(&(rot * from_arr(q_xe)));
        let q_eb = to_arr(&(rot * from_arr(q_eb)));
        let r = Reference {
            node: Node {
                t_s,
                pos_ned_m: pos.into(),
                vel_ned_m_s: vel.into(),
                acc_ned_m_s2: acc.into(),
                q_xe,
                q_eb,
                omega_b_rad_s: if finished { [0.0; 3] } else { [sig[9], sig[10], sig[11]] },
                alpha_bx: [sig[12], sig[13], sig[14]],
                u_nom: [sig[15], sig[16], sig[17], sig[18]],
                u_x_m_s: if finished { 0.0 } else { sig[19] },
                f_akro: sig[20].clamp(0.0, 1.0),
                m: node.m,
                aerobatic: node.aerobatic,
                inverted: node.inverted,
                item_seq: node.item_seq,
            },
            node_k: k,
            s,
            c_pos,
            c_time,
            finished,
        };
        self.last = Some(r);
        r
    }
}
