//! Nominal controls u* along the trajectory (6.3.7): inversion of the identified LPV roll/pitch
//! models (eqs. 4.83, 4.87), a first-moment inversion of the yaw model (eq. 4.91), and the
//! collective from blade-element/momentum thrust (NOTES §1: θ0 = K_col·δcol) such that the
//! thrust produces the required specific force along −zB. Rotor, atmosphere and input gains
//! are the shared `akro-model` implementation that the simulated plant flies.

use akro_params::{HeliParams, G_M_S2};
use akro_model::{InputGains, Rotor};
use nalgebra::{Matrix3, Vector3};

/// Kinematic inputs of the inversion at one sample.
#[derive(Debug, Clone, Copy, Default)]
pub struct ControlInput {
    /// Body rates and their first and second time derivatives.
    pub omega: [f64; 3],
    pub omega_dot: [f64; 3],
    pub omega_ddot: [f64; 3],
    /// Body-frame velocity [u, v, w] (no wind: airspeed = ground speed) [m/s].
    pub vel_b: [f64; 3],
    /// Required specific thrust along −zB [m/s²] (negative in inverted flight).
    pub f_thrust_m_s2: f64,
}

/// Precomputed model constants for the inversion.
#[derive(Debug, Clone)]
pub struct NominalControls {
    lp: f64,
    l_b1s: f64,
    a_b1s: f64,
    mq: f64,
    m_b1c: f64,
    b_b1c: f64,
    /// Cyclic input gains Aδlat(u, v), Bδlon(u, v) (eqs. 4.84, 4.88, shared with the plant).
    gains: InputGains,
    /// Yaw DC gain r/δyaw and first-moment time constant τ = −G'(0)/G(0).
    yaw_dc: f64,
    yaw_tau: f64,
    mass: f64,
    /// Rotor thrust and its inversion (eqs. 4.59–4.66, shared with the plant).
    rotor: Rotor,
    limit: f64,
}

/// ISA density at altitude h [kg/m³] (the shared atmosphere of `akro-model`).
pub fn isa_density(h_m: f64) -> f64 {
    akro_model::atmosphere::density_kg_m3(h_m)
}

impl NominalControls {
    pub fn new(p: &HeliParams) -> Self {
        let y = &p.yaw;
        let a = Matrix3::new(y.a11, y.a12, y.a13, y.a21, y.a22, y.a23, y.a31, y.a32, y.a33);
        let b = Vector3::new(y.b1, y.b2, y.b3);
        let (yaw_dc, yaw_tau) = match a.try_inverse() {
            Some(ai) => {
                let g0 = -(ai * b)[0];
                let g1 = -(ai * ai * b)[0];
                (g0, -g1 / g0)
            }
            None => (1.0, 0.0),
        };
        Self {
            lp: p.roll.lp,
            l_b1s: p.roll.l_beta1s,
            a_b1s: p.roll.a_beta1s,
            mq: p.pitch.mq,
            m_b1c: p.pitch.m_beta1c,
            b_b1c: p.pitch.b_beta1c,
            gains: InputGains::new(&p.roll, &p.pitch),
            yaw_dc,
            yaw_tau,
            mass: p.body.mass_kg,
            rotor: Rotor::new(&p.rotor, isa_density(p.atmosphere.altitude_m)),
            limit: p.servo.limit,
        }
    }

    /// Yaw model DC gain r/δyaw [rad/s per unit] and its first-moment time constant [s].
    pub fn yaw_model(&self) -> (f64, f64) {
        (self.yaw_dc, self.yaw_tau)
    }

    /// δlat from the roll model: β1s = (ṗ − Lp p)/Lβ1s, δlat = (β̇1s + p − Aβ1s β1s)/Aδlat (4.83).
    pub fn delta_lat(&self, p: f64, pd: f64, pdd: f64, u_b: f64, v_b: f64) -> f64 {
        let b1s = (pd - self.lp * p) / self.l_b1s;
        let b1s_dot = (pdd - self.lp * pd) / self.l_b1s;
        let gain = self.gains.at(u_b, v_b).0; // eq. 4.84
        (b1s_dot + p - self.a_b1s * b1s) / gain
    }

    /// δlon from the pitch model (4.87, 4.88), same structure as roll.
    pub fn delta_lon(&self, q: f64, qd: f64, qdd: f64, u_b: f64, v_b: f64) -> f64 {
        let b1c = (qd - self.mq * q) / self.m_b1c;
        let b1c_dot = (qdd - self.mq * qd) / self.m_b1c;
        let gain = self.gains.at(u_b, v_b).1; // eq. 4.88
        (b1c_dot + q - self.b_b1c * b1c) / gain
    }

    /// δyaw: r ≈ G(0)/(1 + τ s)·δyaw inverted (first-moment match of eq. 4.91).
    pub fn delta_yaw(&self, r: f64, rd: f64) -> f64 {
        (r + self.yaw_tau * rd) / self.yaw_dc
    }

    /// δcol giving the specific thrust `f_t` [m/s²] along −zB at body velocity `vel_b`:
    /// blade-element thrust (eq. 4.59) with the uniform momentum inflow and Glauert's correction
    /// (eqs. 4.64–4.66, V in-plane), inverted by `akro_model::Rotor::collective_for_thrust`, the
    /// model the simulated plant flies; odd in T (inverted flight: the inflow follows the sign).
    /// The body-axis w of a disc tilted into the flow (w = −V·sin α) is part of `vel_b`.
    pub fn delta_col(&self, f_t: f64, vel_b: [f64; 3]) -> f64 {
        let v_inplane = vel_b[0].hypot(vel_b[1]);
        self.rotor.collective_for_thrust(f_t * self.mass, vel_b[2], v_inplane).d_col
    }

    /// Specific thrust [m/s²] along −zB of collective `d_col` at body velocity `vel_b` (the
    /// forward model of [`Self::delta_col`]).
    pub fn specific_thrust(&self, d_col: f64, vel_b: [f64; 3]) -> f64 {
        self.rotor.solve(d_col, vel_b[2], vel_b[0].hypot(vel_b[1]), 0.0).thrust_n / self.mass
    }

    /// u* = [δlat, δlon, δcol, δyaw] before the servo limit.
    pub fn compute_raw(&self, x: &ControlInput) -> [f64; 4] {
        let [u, v, _] = x.vel_b;
        let lat = self.delta_lat(x.omega[0], x.omega_dot[0], x.omega_ddot[0], u, v);
        let lon = self.delta_lon(x.omega[1], x.omega_dot[1], x.omega_ddot[1], u, v);
        let col = self.delta_col(x.f_thrust_m_s2, x.vel_b);
        let yaw = self.delta_yaw(x.omega[2], x.omega_dot[2]);
        [lat, lon, col, yaw]
    }

    /// Servo limit ±limit (normalised).
    pub fn limit(&self) -> f64 {
        self.limit
    }

    /// The full u*, clamped to the servo range.
    pub fn compute(&self, x: &ControlInput) -> [f64; 4] {
        let l = self.limit;
        self.compute_raw(x).map(|u| u.clamp(-l, l))
    }

    /// Hover collective (for tests and the generator's hover_at).
    pub fn hover_col(&self, inverted: bool) -> f64 {
        let f = if inverted { -G_M_S2 } else { G_M_S2 };
        self.delta_col(f, [0.0; 3])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trim_collective_matches_notes() {
        let c = NominalControls::new(&HeliParams::akroheli());
        // NOTES §1: hover δcol ≈ 0.35.
        let h = c.hover_col(false);
        assert!((h - 0.35).abs() < 0.02, "{h}");
        assert!((c.hover_col(true) + h).abs() < 1e-9);
        // Steady level flight with the disc tilted by the tilt law into the flow (wB = −V sin α,
        // T = m g / cos α): δcol 0.278 / 0.259 / 0.333 at 5 / 10 / 15 m/s, the plant's trims.
        // NOTES §1's 0.27 / 0.21 / 0.19 put the disc edge-on (wB = 0, T = m g) and so omit the
        // drag power; that edge-on reading is checked too.
        let p = HeliParams::akroheli();
        for &(v, want, edge_on) in &[(5.0, 0.278, 0.27), (10.0, 0.259, 0.21), (15.0, 0.333, 0.19)] {
            let a: f64 = crate::tilt::tilt_angle_rad(&p.tilt, 0.0, v);
            let d = c.delta_col(G_M_S2 / a.cos(), [v * a.cos(), 0.0, v * a.sin()]);
            assert!((d - want).abs() < 0.003, "{v} m/s: {d}");
            let e = c.delta_col(G_M_S2, [v, 0.0, 0.0]);
            assert!((e - edge_on).abs() < 0.025, "{v} m/s edge-on: {e}");
        }
        // Vertical damping: d(f_T)/dw at fixed δcol ≈ 2.34 1/s (NOTES §1), i.e. climbing at
        // 1 m/s needs ≈ 2.34/39.8 more collective.
        let d_climb = c.delta_col(G_M_S2, [0.0, 0.0, -1.0]) - h;
        assert!((d_climb - 2.34 / 39.8).abs() < 0.006, "{d_climb}");
    }

    #[test]
    fn thrust_model_inverts() {
        let c = NominalControls::new(&HeliParams::akroheli());
        for &(f, v) in &[(9.8, [0.0, 0.0, 0.0]), (20.0, [15.0, 2.0, -3.0]), (-9.8, [0.0, 0.0, 1.0]), (3.0, [25.0, 0.0, 5.0])] {
            let d = c.delta_col(f, v);
            assert!((c.specific_thrust(d, v) - f).abs() < 1e-6, "{f} {v:?}");
        }
    }

    #[test]
    fn dc_gains_match_notes() {
        let c = NominalControls::new(&HeliParams::akroheli());
        // Steady rates: NOTES §1 DC gains 2.514 (roll), 2.572 (pitch), 6.838 (yaw) rad/s per unit.
        assert!((1.0 / c.delta_lat(1.0, 0.0, 0.0, 0.0, 0.0) - 2.514).abs() < 0.01);
        assert!((1.0 / c.delta_lon(1.0, 0.0, 0.0, 0.0, 0.0) - 2.572).abs() < 0.01);
        let (dc, tau) = c.yaw_model();
        assert!((dc - 6.838).abs() < 0.01, "{dc}");
        assert!(tau > 0.0 && tau < 0.5, "{tau}");
    }
}
