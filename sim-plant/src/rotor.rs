//! Main-rotor thrust: blade-element theory (eq. 4.59) with the induced velocity from momentum
//! theory and Glauert's forward-flight correction (eqs. 4.64–4.66), solved together.
//!
//! T = ½ρ c a0 Nb Ω R² (Ω R θ0 / 3 − (vi − wB) / 2)      (eq. 4.59)
//! vi = T / (2ρA √(V² + vi²))                               (eqs. 4.64, 4.65; V in-plane airspeed)
//!
//! The two are combined into one scalar equation in vi, strictly increasing in vi, so Newton's
//! method from the previous solution converges in one or two iterations. For negative thrust
//! (inverted flight) vi is negative: the inflow follows the thrust sign.
//!
//! Chosen vs thesis: the induced velocity is uniform over the disc. The radial distribution of
//! eq. 4.63 is not applied: it makes vi independent of the vertical velocity and would raise the
//! heave damping to 3.9 1/s, while the uniform disc reproduces the identified −Zw/Zaz = 2.34 1/s,
//! the gain −Zδcol/Zaz and the forward-flight collectives that NOTES §1 derives K_col from.

/// Constant rotor data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotor {
    /// ½ρ c a0 Nb Ω R² [N s/m].
    pub k_bet: f64,
    /// Tip speed Ω R [m/s].
    pub tip_speed_m_s: f64,
    /// 2ρA [kg/m].
    pub two_rho_a: f64,
    /// Collective mapping θ0 = K_col·δcol [rad per unit].
    pub k_col_rad: f64,
}

/// Quasi-static rotor solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorSolution {
    pub thrust_n: f64,
    pub inflow_m_s: f64,
}

impl Rotor {
    pub fn new(r: &akro_params::RotorParams, rho_kg_m3: f64) -> Self {
        let tip = r.omega_rad_s * r.radius_m;
        Self {
            k_bet: 0.5 * rho_kg_m3 * r.chord_m * r.a0_per_rad * r.blades * r.omega_rad_s * r.radius_m * r.radius_m,
            tip_speed_m_s: tip,
            two_rho_a: 2.0 * rho_kg_m3 * r.disc_area_m2,
            k_col_rad: r.k_col_rad,
        }
    }

    /// Thrust along −zB of collective `d_col` with the rotor moving at `w_b_m_s` along zB and
    /// `v_inplane_m_s` in the disc plane relative to the air; `vi_guess` warm-starts Newton.
    #[inline]
    pub fn solve(&self, d_col: f64, w_b_m_s: f64, v_inplane_m_s: f64, vi_guess: f64) -> RotorSolution {
        let theta0 = self.k_col_rad * d_col;
        let c0 = self.k_bet * (self.tip_speed_m_s * theta0 / 3.0 + 0.5 * w_b_m_s);
        let half_k = 0.5 * self.k_bet;
        let v2 = v_inplane_m_s * v_inplane_m_s;
        // f(vi) = 2ρA·vi·√(V² + vi²) + ½k·vi − c0 = 0, f' = 2ρA(V² + 2vi²)/√(V² + vi²) + ½k > 0.
        // Stop when the thrust residual is below 1e-9 N (vi then within ~2e-11 m/s).
        let mut vi = if vi_guess.is_finite() { vi_guess } else { 0.0 };
        for _ in 0..40 {
            let s = (v2 + vi * vi).sqrt();
            let f = self.two_rho_a * vi * s + half_k * vi - c0;
            if f.abs() <= 1e-9 {
                break;
            }
            // step = f/f' with one division (at s = 0, f' = ½k).
            vi -= if s > 0.0 { f * s / (self.two_rho_a * (v2 + 2.0 * vi * vi) + half_k * s) } else { f / half_k };
        }
        RotorSolution { thrust_n: c0 - half_k * vi, inflow_m_s: vi }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    fn rotor() -> Rotor {
        let p = HeliParams::akroheli();
        Rotor::new(&p.rotor, crate::atmosphere::isa(500.0).density_kg_m3)
    }

    #[test]
    fn hover_inflow_is_momentum_value_and_thrust_is_odd() {
        let r = rotor();
        let s = r.solve(0.35, 0.0, 0.0, 0.0);
        // Momentum theory in hover: T = 2ρA·vi² (eq. 4.54).
        assert!((s.thrust_n - r.two_rho_a * s.inflow_m_s * s.inflow_m_s).abs() < 1e-9 * s.thrust_n);
        let m = r.solve(-0.35, 0.0, 0.0, 3.0);
        assert!((m.thrust_n + s.thrust_n).abs() < 1e-8 && (m.inflow_m_s + s.inflow_m_s).abs() < 1e-10);
        assert!(r.solve(0.0, 0.0, 0.0, 1.0).thrust_n.abs() < 1e-8);
    }

    #[test]
    fn glauert_reduces_inflow_in_forward_flight() {
        let r = rotor();
        let hover = r.solve(0.35, 0.0, 0.0, 0.0);
        let fwd = r.solve(0.35, 0.0, 10.0, 0.0);
        assert!(fwd.inflow_m_s < 0.6 * hover.inflow_m_s && fwd.thrust_n > hover.thrust_n, "{fwd:?} {hover:?}");
        // Eq. 4.64 holds at the solution.
        let vi = fwd.inflow_m_s;
        assert!((vi - fwd.thrust_n / (r.two_rho_a * (100.0 + vi * vi).sqrt())).abs() < 1e-9);
    }
}
