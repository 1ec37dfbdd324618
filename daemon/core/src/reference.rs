//! How the loops read the reference sample (`akro_traj::Reference`, R*(s), eq. 6.1, plus the
//! generator's running state): its phase, and its attitudes as unit quaternions.

use akro_traj::{MoveKind, Reference};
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

/// The phase of the move the reference belongs to.
pub fn phase(r: &Reference) -> Phase {
    match r.m.kind {
        MoveKind::Ground => Phase::Ground,
        MoveKind::Takeoff => Phase::Takeoff,
        MoveKind::Land => Phase::Land,
        _ if r.aerobatic => Phase::Aerobatic,
        _ => Phase::Flight,
    }
}

pub fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

pub fn quat_array(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// Error-frame attitude q_XE (eq. 7.6).
pub fn q_xe(r: &Reference) -> UnitQuaternion<f64> {
    quat(r.q_xe)
}

/// Nominal body attitude q*_EB (eq. 6.3).
pub fn q_nom_eb(r: &Reference) -> UnitQuaternion<f64> {
    quat(r.q_eb)
}
