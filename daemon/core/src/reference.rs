//! The reference sample the guidance and control loops consume each tick, taken from the
//! trajectory generator's `Reference` (R*(s), eq. 6.1, plus derived signals).

use nalgebra::{Quaternion, UnitQuaternion};

/// What kind of motion the reference describes (drives landed state and maneuver events).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Ground,
    Takeoff,
    Land,
    /// Non-aerobatic flight (hover, straight, curves, …).
    Flight,
    /// Guidance faded/open: aerobatic maneuver (f_akro > 0 belongs here only when fading).
    Aerobatic,
}

#[derive(Debug, Clone, Copy)]
pub struct RefSample {
    pub pos_ned_m: [f64; 3],
    pub vel_ned_m_s: [f64; 3],
    pub q_xe: UnitQuaternion<f64>,
    pub q_nom_eb: UnitQuaternion<f64>,
    pub omega_b_rad_s: [f64; 3],
    pub u_nom: [f64; 4],
    pub f_akro: f64,
    pub inverted: bool,
    /// Inside an aerobatic move (heave open loop, eq. 7.57).
    pub aerobatic: bool,
    pub phase: Phase,
    pub item_seq: Option<u16>,
    /// Running variable s (eq. 7.7) and node index.
    pub s: f64,
}

pub fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

pub fn quat_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The generator's reference as the loops consume it.
pub fn sample(r: &akro_traj::Reference) -> RefSample {
    use akro_traj::MoveKind;
    let phase = match r.m.kind {
        MoveKind::Ground => Phase::Ground,
        MoveKind::Takeoff => Phase::Takeoff,
        MoveKind::Land => Phase::Land,
        _ if r.aerobatic => Phase::Aerobatic,
        _ => Phase::Flight,
    };
    RefSample {
        pos_ned_m: r.pos_ned_m,
        vel_ned_m_s: r.vel_ned_m_s,
        q_xe: quat(r.q_xe),
        q_nom_eb: quat(r.q_eb),
        omega_b_rad_s: r.omega_b_rad_s,
        u_nom: r.u_nom,
        f_akro: r.f_akro,
        inverted: r.inverted,
        aerobatic: r.aerobatic,
        phase,
        item_seq: r.item_seq,
        s: r.node_k as f64 + r.s,
    }
}
