//! Quaternion helpers (thesis 4.3): conversions, Slerp (eq. 4.41), rates from attitude pairs.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

pub type Uq = UnitQuaternion<f64>;
pub type V3 = Vector3<f64>;

pub fn to_arr(q: &Uq) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

pub fn from_arr(a: [f64; 4]) -> Uq {
    Uq::new_normalize(Quaternion::new(a[0], a[1], a[2], a[3]))
}

/// Rotation about the vertical axis by ψ (eqs. 6.10, 7.2).
pub fn yaw(psi: f64) -> Uq {
    Uq::from_axis_angle(&V3::z_axis(), psi)
}

/// Spherical linear interpolation along the shorter arc (eq. 4.41); `s` in [0, 1].
pub fn slerp(a: [f64; 4], b: [f64; 4], s: f64) -> [f64; 4] {
    let mut dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    let mut b = b;
    if dot < 0.0 {
        // q and −q are the same attitude: take the short way.
        dot = -dot;
        b = [-b[0], -b[1], -b[2], -b[3]];
    }
    let (ka, kb) = if dot > 0.9995 {
        (1.0 - s, s)
    } else {
        let th = dot.min(1.0).acos();
        let st = th.sin();
        (((1.0 - s) * th).sin() / st, (s * th).sin() / st)
    };
    let mut r = [ka * a[0] + kb * b[0], ka * a[1] + kb * b[1], ka * a[2] + kb * b[2], ka * a[3] + kb * b[3]];
    let n = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]).sqrt();
    for v in &mut r {
        *v /= n;
    }
    r
}

/// Body-frame rotation vector taking `a` to `b` (b = a ⊗ exp(v/2)).
pub fn body_delta(a: &Uq, b: &Uq) -> V3 {
    (a.inverse() * b).scaled_axis()
}

