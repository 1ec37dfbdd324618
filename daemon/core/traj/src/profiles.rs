//! Elementary time laws: the angular-rate course of Fig. 6.3 (eqs. 6.5–6.6) and the 5th-order
//! velocity polynomial of horizontal accelerations (eqs. 6.18–6.20).

/// Rate course of Fig. 6.3: cubic ramp up, constant ω_max, cubic ramp down (eq. 6.5), with the
/// ramp time and coefficients of eq. 6.6. Used for yaw rates, bank angles, vertical velocities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateProfile {
    /// Signed peak value ω_max.
    pub w_max: f64,
    /// Ramp duration t1 − t0 = 3 ω_max / (2 ω̇_max) (eq. 6.6).
    pub t_ramp: f64,
    /// Duration at ω_max (t2 − t1).
    pub t_const: f64,
    c3: f64,
    c2: f64,
}

impl RateProfile {
    /// Profile with peak `w_max` (signed) and peak derivative `wdot_max` (> 0), constant phase `t_const`.
    pub fn new(w_max: f64, wdot_max: f64, t_const: f64) -> Self {
        let a = w_max.abs();
        if a == 0.0 {
            return Self { w_max: 0.0, t_ramp: 0.0, t_const, c3: 0.0, c2: 0.0 };
        }
        let t_ramp = 1.5 * a / wdot_max;
        // eq. 6.6: c3 = −16 ω̇² ... /(27 ω²)·ω̇, c2 = 4 ω̇²/(3 ω); signed with ω_max.
        let c3 = -16.0 * wdot_max.powi(3) / (27.0 * a * a) * w_max.signum();
        let c2 = 4.0 * wdot_max * wdot_max / (3.0 * a) * w_max.signum();
        Self { w_max, t_ramp, t_const, c3, c2 }
    }

    /// Profile covering `angle` (integral of ω) with |ω| ≤ `w_max`, |ω̇| ≤ `wdot_max`, whose total
    /// duration is a multiple of `quantum` (segments begin and end at nodes, 6.1). The peak rate
    /// is lowered so that the angle is met exactly.
    pub fn for_angle(angle: f64, w_max: f64, wdot_max: f64, quantum: f64) -> Self {
        let a = angle.abs();
        if a < 1e-12 {
            return Self::new(0.0, wdot_max, 0.0);
        }
        let w_max = w_max.abs();
        // Unquantised duration: full peak if the angle allows, else a pure ramp up/down.
        let w_full = w_max.min((a * wdot_max / 1.5).sqrt());
        let t_r = 1.5 * w_full / wdot_max;
        let t_total = 2.0 * t_r + (a / w_full - t_r).max(0.0);
        let tq = ((t_total / quantum) - 1e-9).ceil().max(1.0) * quantum;
        // angle = ω T_q − 1.5 ω²/ω̇  →  smaller root.
        let disc = (tq * tq - 6.0 * a / wdot_max).max(0.0);
        let w = (tq - disc.sqrt()) / (3.0 / wdot_max);
        let t_ramp = 1.5 * w / wdot_max;
        let t_const = (tq - 2.0 * t_ramp).max(0.0);
        Self::new(w * angle.signum(), wdot_max, t_const)
    }

    pub fn duration(&self) -> f64 {
        2.0 * self.t_ramp + self.t_const
    }

    /// ω(t) with t measured from t0 (eq. 6.5).
    pub fn rate(&self, t: f64) -> f64 {
        let t3 = self.duration();
        if t < 0.0 || t >= t3 || self.w_max == 0.0 {
            0.0
        } else if t < self.t_ramp {
            self.c3 * t.powi(3) + self.c2 * t * t
        } else if t < self.t_ramp + self.t_const {
            self.w_max
        } else {
            let r = t3 - t;
            self.c3 * r.powi(3) + self.c2 * r * r
        }
    }

    /// ∫ω from t0 to t (closed form).
    pub fn angle(&self, t: f64) -> f64 {
        let ramp_int = |x: f64| self.c3 * x.powi(4) / 4.0 + self.c2 * x.powi(3) / 3.0;
        let t = t.clamp(0.0, self.duration());
        let tr = self.t_ramp;
        if t < tr {
            ramp_int(t)
        } else if t < tr + self.t_const {
            ramp_int(tr) + self.w_max * (t - tr)
        } else {
            let r = self.duration() - t;
            2.0 * ramp_int(tr) + self.w_max * self.t_const - ramp_int(r)
        }
    }

    /// Total angle covered.
    pub fn total(&self) -> f64 {
        self.angle(self.duration())
    }
}

/// Velocity of the 5th-order law (eqs. 6.18–6.19): (u, u̇) at time `t` into a segment of duration
/// `big_t` from `u0` to `u1`. First and second derivatives vanish at both ends.
pub fn quintic_velocity(u0: f64, u1: f64, big_t: f64, t: f64) -> (f64, f64) {
    let t = t.clamp(0.0, big_t);
    let du = u1 - u0;
    let c5 = 6.0 * du / big_t.powi(5);
    let c4 = -15.0 * du / big_t.powi(4);
    let c3 = 10.0 * du / big_t.powi(3);
    let u = c5 * t.powi(5) + c4 * t.powi(4) + c3 * t.powi(3) + u0;
    let udot = 5.0 * c5 * t.powi(4) + 4.0 * c4 * t.powi(3) + 3.0 * c3 * t * t;
    (u, udot)
}

/// Distance covered by the 5th-order law: the mean of the end speeds times T (by symmetry).
pub fn quintic_distance(u0: f64, u1: f64, big_t: f64) -> f64 {
    0.5 * (u0 + u1) * big_t
}

/// Duration for a speed change with peak acceleration `a_max` (peak of 6.18 is 1.875 Δu/T) and
/// peak jerk `j_max` (60 Δu/T³ at the ends), rounded up to `quantum`.
pub fn quintic_duration(u0: f64, u1: f64, a_max: f64, j_max: f64, quantum: f64) -> f64 {
    let du = (u1 - u0).abs();
    let t = (1.875 * du / a_max).max((60.0 * du / j_max).cbrt());
    ((t / quantum) - 1e-9).ceil().max(1.0) * quantum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_meets_eq_6_6() {
        let p = RateProfile::new(0.8, 0.8, 1.0);
        assert!((p.t_ramp - 1.5).abs() < 1e-12);
        assert!((p.rate(p.t_ramp) - 0.8).abs() < 1e-12);
        // Peak derivative ω̇_max in the middle of the ramp.
        let h = 1e-5;
        let d = (p.rate(0.75 + h) - p.rate(0.75 - h)) / (2.0 * h);
        assert!((d - 0.8).abs() < 1e-6, "{d}");
        // Integral closed form vs numeric.
        let n = 100_000;
        let dt = p.duration() / n as f64;
        let num: f64 = (0..n).map(|i| p.rate((i as f64 + 0.5) * dt) * dt).sum();
        assert!((num - p.total()).abs() < 1e-6);
    }

    #[test]
    fn for_angle_is_exact_and_quantised() {
        for &(ang, w, wd) in &[(std::f64::consts::PI, 0.8, 0.8), (-0.3, 0.8, 0.8), (12.0, 0.7, 0.5), (0.01, 1.0, 1.0)] {
            let p = RateProfile::for_angle(ang, w, wd, 0.2);
            assert!((p.total() - ang).abs() < 1e-9, "{ang}: {}", p.total());
            assert!(p.w_max.abs() <= w + 1e-12);
            let q = p.duration() / 0.2;
            assert!((q - q.round()).abs() < 1e-9);
        }
    }

    #[test]
    fn quintic_boundary_conditions() {
        let (u, a) = quintic_velocity(0.0, 10.0, 5.0, 0.0);
        assert_eq!((u, a), (0.0, 0.0));
        let (u, a) = quintic_velocity(0.0, 10.0, 5.0, 5.0);
        assert!((u - 10.0).abs() < 1e-12 && a.abs() < 1e-12);
        let (_, a) = quintic_velocity(0.0, 10.0, 5.0, 2.5);
        assert!((a - 3.75).abs() < 1e-12);
    }
}
