//! Small fixed-size vector and quaternion helpers on plain arrays (the derivative is hot: no
//! allocation, no generic dispatch). Quaternions are scalar first, q_EB rotates B vectors into E.

pub type V3 = [f64; 3];
pub type Quat = [f64; 4];

#[inline]
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
#[inline]
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
#[inline]
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// Hamilton product p ⊗ q.
#[inline]
pub fn q_mul(p: Quat, q: Quat) -> Quat {
    [
        p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
        p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
        p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
        p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0],
    ]
}

pub fn q_norm(q: Quat) -> f64 {
    (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt()
}

pub fn q_normalised(q: Quat) -> Quat {
    let n = q_norm(q);
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// Rotation matrix R_EB (columns: B axes in E) of a unit quaternion (eq. 4.22).
#[inline]
pub fn q_to_dcm(q: Quat) -> [[f64; 3]; 3] {
    let [w, x, y, z] = q;
    [
        [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
        [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
        [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
    ]
}

/// R·v.
#[inline]
pub fn mat_vec(r: &[[f64; 3]; 3], v: V3) -> V3 {
    [dot(r[0], v), dot(r[1], v), dot(r[2], v)]
}

/// Rᵀ·v.
#[inline]
pub fn mat_t_vec(r: &[[f64; 3]; 3], v: V3) -> V3 {
    [
        r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
        r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
        r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
    ]
}

/// Quaternion of a rotation vector (axis·angle).
pub fn q_from_rotvec(v: V3) -> Quat {
    let a = norm(v);
    if a < 1e-12 {
        return q_normalised([1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]]);
    }
    let s = (0.5 * a).sin() / a;
    [(0.5 * a).cos(), v[0] * s, v[1] * s, v[2] * s]
}

/// Rotation vector of a unit quaternion (shortest rotation).
pub fn q_to_rotvec(q: Quat) -> V3 {
    let q = if q[0] < 0.0 { [-q[0], -q[1], -q[2], -q[3]] } else { q };
    let s = (q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if s < 1e-12 {
        return [2.0 * q[1], 2.0 * q[2], 2.0 * q[3]];
    }
    let a = 2.0 * s.atan2(q[0]);
    [q[1] / s * a, q[2] / s * a, q[3] / s * a]
}

/// Quaternion of ZYX Euler angles (yaw ψ, pitch θ, roll φ), q_EB.
pub fn q_from_euler(roll: f64, pitch: f64, yaw: f64) -> Quat {
    let (sr, cr) = (0.5 * roll).sin_cos();
    let (sp, cp) = (0.5 * pitch).sin_cos();
    let (sy, cy) = (0.5 * yaw).sin_cos();
    [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
}

/// ZYX Euler angles (roll, pitch, yaw) of q_EB.
pub fn q_to_euler(q: Quat) -> V3 {
    let r = q_to_dcm(q);
    [r[2][1].atan2(r[2][2]), (-r[2][0]).clamp(-1.0, 1.0).asin(), r[1][0].atan2(r[0][0])]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_and_rotvec_round_trip() {
        let q = q_from_euler(0.3, -0.2, 2.0);
        let e = q_to_euler(q);
        assert!((e[0] - 0.3).abs() < 1e-12 && (e[1] + 0.2).abs() < 1e-12 && (e[2] - 2.0).abs() < 1e-12);
        let v = q_to_rotvec(q);
        let q2 = q_from_rotvec(v);
        for i in 0..4 {
            assert!((q[i] - q2[i]).abs() < 1e-12);
        }
        // A nose-up pitch rotates the body x axis upwards (negative NED z).
        let r = q_to_dcm(q_from_euler(0.0, 0.5, 0.0));
        assert!(mat_vec(&r, [1.0, 0.0, 0.0])[2] < -0.4);
        let v = [0.1, 0.2, 0.3];
        let back = mat_t_vec(&r, mat_vec(&r, v));
        assert!(norm(sub(back, v)) < 1e-15);
    }
}
