//! Storage of the reference trajectory R* (eq. 6.1) as nodes every dT = 0.2 s (6.1, 6.5).

/// Node spacing dT [s] (6.1).
pub const DT_NODE_S: f64 = 0.2;
/// Synthesis sampling time dt [s] (6.1).
pub const DT_SAMPLE_S: f64 = 0.02;

/// Kind of elementary move (Fig. 6.1); drives CalculateS (7.10) and guidance modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MoveKind {
    /// On the ground before takeoff or after touchdown.
    Ground,
    Takeoff,
    Hover,
    /// Hover with rotation about the vertical axis (6.3.2).
    HoverRotate,
    /// Vertical climb/descent, optionally rotating (screwdriver, 6.3.3).
    Vertical,
    Land,
    /// Straight horizontal flight (6.3.4).
    Straight,
    /// Straight flight with superimposed pirouette (6.3.4).
    Pirouette,
    Accelerate,
    Decelerate,
    /// Horizontal curve with bank law (6.3.5).
    Curve,
    /// Circle, nose forward.
    Circle,
    NoseCircle,
    TailCircle,
    CircleConstHeading,
    /// Speed gain before an aerobatic maneuver.
    SpeedGain,
    /// Straight flight while f_akro fades (7.9).
    FadeIn,
    FadeOut,
    Loop,
    AileronRoll,
    Hammerhead,
    /// Half loop into inverted flight.
    ToInverted,
    /// Pull-out from inverted hover/flight.
    PullOut,
    /// Flip in place: 360° about the pitch axis from hover back to hover.
    Flip,
    /// Funnel: the full-bank turns of a nose-in circle, tail up (the fades and the speed
    /// changes before and after it are regular nose circles).
    Funnel,
    /// Levelling after an aerobatic maneuver.
    Recovery,
}

impl MoveKind {
    /// isHorizontalFlight(m_ID) of eq. 7.10.
    pub fn is_horizontal_flight(self) -> bool {
        use MoveKind::*;
        matches!(
            self,
            Straight | Pirouette | Accelerate | Decelerate | Curve | Circle | NoseCircle | TailCircle
                | CircleConstHeading | SpeedGain | FadeIn | FadeOut | Recovery
        )
    }
    /// Moves during which the guidance loop is open (f_akro = 1).
    pub fn is_aerobatic(self) -> bool {
        use MoveKind::*;
        matches!(self, Loop | AileronRoll | Hammerhead | ToInverted | PullOut | Flip | Funnel)
    }
}

/// Move-specific tolerances m_h (6.1, footnote 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Position error tolerated before the guidance saturates its correction [m].
    pub pos_m: f64,
    /// Velocity error tolerated [m/s].
    pub vel_m_s: f64,
    /// Lowest speed tolerated (e.g. the end speed of a deceleration) [m/s].
    pub min_speed_m_s: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self { pos_m: 5.0, vel_m_s: 2.0, min_speed_m_s: 0.0 }
    }
}

/// Maneuver identifier vector m* = [m_ID, m_h] (6.1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ManeuverId {
    /// Unique, positive number of the move within the trajectory.
    pub id: u32,
    pub kind: MoveKind,
    pub tol: Tolerances,
}

/// One node of R* (eq. 6.1), plus the signals the generator derives for guidance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    /// Nominal time since the start of the trajectory [s].
    pub t_s: f64,
    pub pos_ned_m: [f64; 3],
    pub vel_ned_m_s: [f64; 3],
    pub acc_ned_m_s2: [f64; 3],
    /// Attitude of the error frame X, q_XE (6.10/6.14), `[w, x, y, z]`.
    pub q_xe: [f64; 4],
    /// Nominal body attitude q_BE = q_XE q_β q_α q_γ (eq. 6.3), `[w, x, y, z]`.
    pub q_eb: [f64; 4],
    /// Nominal body rates ω* [rad/s].
    pub omega_b_rad_s: [f64; 3],
    /// Relative attitude α* = [tilt α_BX, sideslip β_BX, roll γ_BX] [rad] (eqs. 5.17, 6.2).
    pub alpha_bx: [f64; 3],
    /// Nominal controls u* = [δlat, δlon, δcol, δyaw] (6.3.7).
    pub u_nom: [f64; 4],
    /// Nominal speed along the path u*_X [m/s] (7.10).
    pub u_x_m_s: f64,
    /// Fading parameter f_akro (eq. 7.9) the guidance should follow.
    pub f_akro: f64,
    pub m: ManeuverId,
    pub aerobatic: bool,
    pub inverted: bool,
    /// Mission item being flown.
    pub item_seq: Option<u16>,
}

/// The reference of one tick, R*(s): the signals of a [`Node`] reconstructed at the running
/// variable (splines over the nodes k−2..k+3, Slerp for the attitudes, anchoring applied; its
/// `t_s` the nominal time of this reference), plus the generator's running state. The one
/// reference-sample type: the generator produces it, the core's loops fly it and the core's
/// status reports it. It reads as the node it carries (`r.pos_ned_m` is `r.node.pos_ned_m`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    pub node: Node,
    /// Node index k and running variable s ∈ [0, 1) (eq. 7.7).
    pub node_k: usize,
    pub s: f64,
    /// Weights of the position and the time share of s (eqs. 7.11, 7.12).
    pub c_pos: f64,
    pub c_time: f64,
    /// True once the end of the trajectory is reached (MaintainAll).
    pub finished: bool,
}

impl std::ops::Deref for Reference {
    type Target = Node;
    fn deref(&self) -> &Node {
        &self.node
    }
}

impl Reference {
    /// A reference standing at `node` (s = 0 at node index 0): hover and touchdown references
    /// that no trajectory generator produces.
    pub fn at(node: Node) -> Self {
        Self { node, node_k: 0, s: 0.0, c_pos: 0.0, c_time: 1.0, finished: false }
    }

    /// The running variable along the whole trajectory, k + s [nodes].
    pub fn s_total(&self) -> f64 {
        self.node_k as f64 + self.s
    }
}

/// A compiled mission: nodes every dT plus the item bookkeeping.
#[derive(Debug, Clone, PartialEq)]
pub struct CompiledTrajectory {
    pub nodes: Vec<Node>,
    /// dT = 0.2 s.
    pub dt_node_s: f64,
    /// (item seq, node index at which the item counts as reached), for MISSION_ITEM_REACHED.
    pub item_end_node: Vec<(u16, usize)>,
    /// Pose the trajectory was compiled from (the reference point R).
    pub start_pos_ned_m: [f64; 3],
    pub start_yaw_rad: f64,
    /// True if the mission ends on the ground (landed), else it ends in hover.
    pub ends_on_ground: bool,
}

impl CompiledTrajectory {
    /// Nominal duration [s].
    pub fn duration_s(&self) -> f64 {
        self.nodes.last().map_or(0.0, |n| n.t_s)
    }

    /// 64-bit FNV-1a over the bits of every field (floats by `to_bits`, so −0.0, 0.0 and NaN
    /// payloads differ): equal fingerprints mean a bit-identical trajectory. Tests pin the
    /// compiled demo and lockstep shows with it, so that a speed-up of the compiler provably
    /// changes no result.
    pub fn fingerprint(&self) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut put = |x: u64| {
            for b in x.to_le_bytes() {
                h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        let f = |put: &mut dyn FnMut(u64), xs: &[f64]| xs.iter().for_each(|x| put(x.to_bits()));
        put(self.nodes.len() as u64);
        for n in &self.nodes {
            f(&mut put, &[n.t_s, n.u_x_m_s, n.f_akro, n.m.tol.pos_m, n.m.tol.vel_m_s, n.m.tol.min_speed_m_s]);
            for xs in [&n.pos_ned_m[..], &n.vel_ned_m_s, &n.acc_ned_m_s2, &n.q_xe, &n.q_eb, &n.omega_b_rad_s, &n.alpha_bx, &n.u_nom] {
                f(&mut put, xs);
            }
            put(n.m.id as u64);
            put(n.m.kind as u64);
            put(n.aerobatic as u64 | (n.inverted as u64) << 1);
            put(n.item_seq.map_or(u64::MAX, |s| s as u64));
        }
        f(&mut put, &[self.dt_node_s, self.start_yaw_rad]);
        f(&mut put, &self.start_pos_ned_m);
        put(self.ends_on_ground as u64);
        for &(seq, k) in &self.item_end_node {
            put(seq as u64);
            put(k as u64);
        }
        h
    }
}
