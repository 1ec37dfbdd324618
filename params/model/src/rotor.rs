//! Main-rotor thrust: blade-element theory (eq. 4.59) with the induced velocity from momentum
//! theory and Glauert's forward-flight correction (eqs. 4.64–4.66), solved together, and its
//! inversion (the collective for a required thrust).
//!
//! T = ½ρ c a0 Nb Ω R² (Ω R θ0 / 3 − (vi − wB) / 2)      (eq. 4.59)
//! vi = T / (2ρA √(V² + vi²))                               (eqs. 4.64, 4.65; V in-plane airspeed)
//! θ0 = K_col·δcol                                           (NOTES §1)
//!
//! wB is the rotor's velocity relative to the air along +zB (down the shaft). In trimmed forward
//! flight the disc is tilted nose down by α, so wB = −V·sin α < 0: the free stream passes down
//! through the disc, the drag power has to be paid and the collective rises with speed
//! (δcol 0.278 / 0.259 / 0.333 at 5 / 10 / 15 m/s). NOTES §1 quotes 0.27 / 0.21 / 0.19: those
//! numbers put the disc edge-on to the flow (wB = 0) and so ignore its tilt.
//!
//! The two equations are combined into one scalar equation in vi, strictly increasing in vi, so
//! Newton's method from the previous solution converges in one or two iterations. For negative
//! thrust (inverted flight) vi is negative: the inflow follows the thrust sign.
//!
//! Chosen vs thesis: the induced velocity is uniform over the disc. The radial distribution of
//! eq. 4.63 is not applied: it makes vi independent of the vertical velocity and would raise the
//! heave damping to 3.9 1/s, while the uniform disc reproduces the identified −Zw/Zaz = 2.34 1/s
//! and the gain −Zδcol/Zaz that NOTES §1 derives K_col from.

use crate::error::{finite, ModelError};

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
    /// Thrust along −zB [N] (negative: inverted).
    pub thrust_n: f64,
    /// Uniform induced velocity [m/s], same sign as the thrust.
    pub inflow_m_s: f64,
}

/// Collective that produces a required thrust (inverse of [`Rotor::solve`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollectiveSolution {
    /// Collective δcol [normalised], not limited to the servo range.
    pub d_col: f64,
    /// Induced velocity at that thrust [m/s].
    pub inflow_m_s: f64,
}

impl Rotor {
    /// Rotor constants at air density `rho_kg_m3`.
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
    /// Hot path of the plant: no input checks (see [`Self::thrust_checked`]).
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

    /// [`Self::solve`] with the inputs checked (finite) and a cold start.
    pub fn thrust_checked(&self, d_col: f64, w_b_m_s: f64, v_inplane_m_s: f64) -> Result<RotorSolution, ModelError> {
        finite("d_col", d_col)?;
        finite("w_b_m_s", w_b_m_s)?;
        finite("v_inplane_m_s", v_inplane_m_s)?;
        Ok(self.solve(d_col, w_b_m_s, v_inplane_m_s, 0.0))
    }

    /// Induced velocity of thrust `thrust_n` at in-plane airspeed `v_inplane_m_s` from momentum
    /// theory with Glauert's correction (eq. 4.64): 2ρA·vi·√(V² + vi²) = T.
    #[inline]
    pub fn inflow_for_thrust(&self, thrust_n: f64, v_inplane_m_s: f64) -> f64 {
        let v2 = v_inplane_m_s * v_inplane_m_s;
        // Start from the hover value: there f ≥ 0 and f is convex on each side of 0, so Newton
        // approaches the root monotonically.
        let mut vi = thrust_n.signum() * (thrust_n.abs() / self.two_rho_a).sqrt();
        for _ in 0..60 {
            let s = (v2 + vi * vi).sqrt();
            let f = self.two_rho_a * vi * s - thrust_n;
            let df = if s > 0.0 { self.two_rho_a * (v2 + 2.0 * vi * vi) / s } else { 0.0 };
            if df <= 0.0 {
                break;
            }
            let step = f / df;
            vi -= step;
            if step.abs() <= 1e-13 * (1.0 + vi.abs()) {
                break;
            }
        }
        vi
    }

    /// Collective δcol giving thrust `thrust_n` along −zB with the rotor moving at `w_b_m_s`
    /// along zB and `v_inplane_m_s` in the disc plane (eq. 4.59 solved for θ0 with the inflow of
    /// eq. 4.64). Valid for negative thrust (inverted flight).
    #[inline]
    pub fn collective_for_thrust(&self, thrust_n: f64, w_b_m_s: f64, v_inplane_m_s: f64) -> CollectiveSolution {
        let vi = self.inflow_for_thrust(thrust_n, v_inplane_m_s);
        let theta0 = (thrust_n / self.k_bet + 0.5 * (vi - w_b_m_s)) * 3.0 / self.tip_speed_m_s;
        CollectiveSolution { d_col: theta0 / self.k_col_rad, inflow_m_s: vi }
    }

    /// [`Self::collective_for_thrust`] with the inputs checked (finite).
    pub fn collective_checked(&self, thrust_n: f64, w_b_m_s: f64, v_inplane_m_s: f64) -> Result<CollectiveSolution, ModelError> {
        finite("thrust_n", thrust_n)?;
        finite("w_b_m_s", w_b_m_s)?;
        finite("v_inplane_m_s", v_inplane_m_s)?;
        Ok(self.collective_for_thrust(thrust_n, w_b_m_s, v_inplane_m_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::{HeliParams, G_M_S2};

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

    #[test]
    fn hover_collective_and_heave_gains_match_notes() {
        let p = HeliParams::akroheli();
        let r = rotor();
        let w = p.body.mass_kg * G_M_S2;
        // NOTES §1: hover trim θ0 = 0.0578 rad, δcol ≈ 0.35.
        let h = r.collective_for_thrust(w, 0.0, 0.0);
        assert!((h.d_col * p.rotor.k_col_rad - 0.0578).abs() < 0.001, "{h:?}");
        assert!((h.d_col - 0.346).abs() < 0.005, "{h:?}");
        // Static acceleration gain −Zδcol/Zaz = 39.8 m/s² per unit and vertical damping
        // −Zw/Zaz = 2.34 1/s (NOTES §1), by central differences about hover.
        let e = 1e-4;
        let gain = (r.solve(h.d_col + e, 0.0, 0.0, 0.0).thrust_n - r.solve(h.d_col - e, 0.0, 0.0, 0.0).thrust_n) / (2.0 * e) / p.body.mass_kg;
        assert!((gain - 39.8).abs() < 0.8, "{gain}");
        let damp = (r.solve(h.d_col, e, 0.0, 0.0).thrust_n - r.solve(h.d_col, -e, 0.0, 0.0).thrust_n) / (2.0 * e) / p.body.mass_kg;
        assert!((damp - 2.34).abs() < 0.05, "{damp}");
        // Edge-on forward flight (wB = 0) gives NOTES §1's translational-lift values.
        for (v, want) in [(5.0, 0.27), (10.0, 0.21), (15.0, 0.19)] {
            let d = r.collective_for_thrust(w, 0.0, v).d_col;
            assert!((d - want).abs() < 0.025, "{v} m/s: {d}");
        }
    }

    #[test]
    fn inversion_is_exact_for_both_thrust_signs() {
        let r = rotor();
        for &(t, w, v) in &[(66.2, 0.0, 0.0), (135.0, -3.0, 15.0), (-66.2, 1.0, 0.0), (20.0, 5.0, 25.0), (-150.0, -4.0, 30.0), (0.0, 2.0, 10.0), (1e-3, 0.0, 0.0)] {
            let c = r.collective_for_thrust(t, w, v);
            let s = r.solve(c.d_col, w, v, 0.0);
            assert!((s.thrust_n - t).abs() < 1e-7 * (1.0 + t.abs()), "{t} {w} {v}: {s:?}");
            assert!((s.inflow_m_s - c.inflow_m_s).abs() < 1e-9, "{t} {w} {v}");
        }
    }

    #[test]
    fn checked_entry_points_reject_non_finite_input() {
        let r = rotor();
        assert_eq!(r.thrust_checked(f64::NAN, 0.0, 0.0), Err(ModelError::NonFinite("d_col")));
        assert_eq!(r.collective_checked(60.0, f64::INFINITY, 0.0), Err(ModelError::NonFinite("w_b_m_s")));
        assert!(r.collective_checked(60.0, 0.0, 3.0).is_ok());
    }
}
