//! Steady wind plus Dryden turbulence, MIL-F-8785C low-altitude form (h < 1000 ft). Both off by
//! default. The turbulence components are along the mean wind (u), across it (v) and down (w).
//!
//! The Dryden field is frozen in the air mass and convected past the aircraft (Taylor's
//! hypothesis), so its filters run in the dimensionless distance s = ∫V dt / L. Each filter is
//! kept in unit-variance normalised states and discretised exactly over Δs = V·dt/L: changes of
//! V or h (L, σ) then only change the clock rate and the output scale, never the state's
//! variance. (Integrating the physical-unit form, whose ż has variance 1/(4T³) with T = L/V,
//! amplifies the gust by (T_new/T_old)^1.5 whenever T grows: with V taken from the gusty
//! airspeed itself this fed back into gusts of 30 m/s and NaN, requests/sim-plant.md #1.)

use rand_chacha::ChaCha8Rng;

use crate::math::V3;
use crate::sensors::noise::{gauss, rng_for, stream};

const FT_M: f64 = 0.3048;

/// Lowest height of the low-altitude model: MIL-F-8785C (and MIL-HDBK-1797) define the scales for
/// h ≥ 10 ft; below, L_w = h → 0 would make the field white. The scales are held at 10 ft.
pub const H_MIN_M: f64 = 10.0 * FT_M;

/// Floor of the convection speed: the Dryden model is a frozen field convected at V, undefined
/// in hover; below this speed relative to the mean wind the field passes as if at the floor.
/// Chosen above the drift a hovering helicopter picks up from light gusts (σ_u ≈ 1.5 m/s): at a
/// 1 m/s floor the field's clock V/L followed |gust| itself, large gusts were passed through
/// faster, and the gust felt in hover had σ 6–10 % below the specification (same 200-seed test).
pub const V_MIN_M_S: f64 = 5.0;

/// Wind of a simulation run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WindConfig {
    /// Steady wind, velocity of the air in NED [m/s] (a wind "from the west" is +east).
    pub steady_ned_m_s: [f64; 3],
    /// Dryden turbulence; `None` = calm air.
    pub turbulence: Option<Turbulence>,
}

/// Turbulence intensity in the MIL-F-8785C form: wind speed at 20 ft, W20 (light ≈ 7.7 m/s,
/// moderate ≈ 15.4 m/s, severe ≈ 23.2 m/s); σ_w = 0.1·W20.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turbulence {
    pub w20_m_s: f64,
}

impl WindConfig {
    pub fn validate(&self) -> Result<(), String> {
        if !self.steady_ned_m_s.iter().all(|v| v.is_finite() && v.abs() <= 50.0) {
            return Err(format!("steady wind {:?} must be finite and below 50 m/s", self.steady_ned_m_s));
        }
        if let Some(t) = self.turbulence {
            if !(t.w20_m_s.is_finite() && (0.0..=50.0).contains(&t.w20_m_s)) {
                return Err(format!("turbulence W20 {} must be in [0, 50] m/s", t.w20_m_s));
            }
        }
        Ok(())
    }
}

/// Dryden scales at height `h_m` above ground: (L_u = L_v, L_w) [m] and (σ_u = σ_v, σ_w) [m/s].
/// MIL-F-8785C low altitude: L_w = h, L_u = L_v = h/(0.177 + 0.000823h)^1.2, σ_w = 0.1·W20,
/// σ_u = σ_v = σ_w/(0.177 + 0.000823h)^0.4 (h in ft), h clamped to [10, 1000] ft. A non-finite
/// height (never produced by the plant) is treated as the lowest one.
pub fn dryden_scales(h_m: f64, w20_m_s: f64) -> ((f64, f64), (f64, f64)) {
    let h_ft = if h_m.is_finite() { (h_m / FT_M).clamp(10.0, 1000.0) } else { 10.0 };
    let k = 0.177 + 0.000_823 * h_ft;
    let l_uv = h_ft / k.powf(1.2) * FT_M;
    let l_w = h_ft * FT_M;
    let s_w = 0.1 * w20_m_s;
    ((l_uv, l_w), (s_w / k.powf(0.4), s_w))
}

/// Wind state of a running simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Wind {
    cfg: WindConfig,
    /// Normalised (unit-variance) filter states: first order for u, [ζ1, ζ2] of the second-order
    /// filters for v and w.
    xi_u: f64,
    zeta_v: [f64; 2],
    zeta_w: [f64; 2],
    gust_ned_m_s: V3,
    rng: ChaCha8Rng,
}

impl Wind {
    /// The filters start in their stationary distribution (a frozen field is already there when
    /// the run starts; from rest it would take L_u/V ≈ 40 s in hover at 50 m to build up). The gust output
    /// is set by the first [`Wind::step`].
    pub fn new(cfg: WindConfig, seed: u64) -> Self {
        let mut rng = rng_for(seed, stream::WIND);
        let (mut xi_u, mut zeta_v, mut zeta_w) = (0.0, [0.0; 2], [0.0; 2]);
        if cfg.turbulence.is_some() {
            xi_u = gauss(&mut rng);
            zeta_v = [gauss(&mut rng), gauss(&mut rng)];
            zeta_w = [gauss(&mut rng), gauss(&mut rng)];
        }
        Self { cfg, xi_u, zeta_v, zeta_w, gust_ned_m_s: [0.0; 3], rng }
    }

    /// Air velocity in NED [m/s] (steady + gust).
    #[inline]
    pub fn velocity_ned_m_s(&self) -> V3 {
        let s = self.cfg.steady_ned_m_s;
        [s[0] + self.gust_ned_m_s[0], s[1] + self.gust_ned_m_s[1], s[2] + self.gust_ned_m_s[2]]
    }

    /// Turbulence part of the air velocity in NED [m/s].
    #[inline]
    pub fn gust_ned_m_s(&self) -> V3 {
        self.gust_ned_m_s
    }

    /// Steady (mean) wind in NED [m/s].
    #[inline]
    pub fn steady_ned_m_s(&self) -> V3 {
        self.cfg.steady_ned_m_s
    }

    pub fn is_calm(&self) -> bool {
        self.cfg.turbulence.is_none() && self.cfg.steady_ned_m_s == [0.0; 3]
    }

    /// Advances the turbulence by `dt_s` at height `h_agl_m` and speed `speed_m_s` relative to
    /// the mean wind (the speed at which the frozen field passes; floored at [`V_MIN_M_S`]). Any
    /// finite or non-finite input keeps the gust finite and bounded by the filter statistics.
    pub fn step(&mut self, dt_s: f64, h_agl_m: f64, speed_m_s: f64) {
        let Some(t) = self.cfg.turbulence else { return };
        let ((l_uv, l_w), (s_uv, s_w)) = dryden_scales(h_agl_m, t.w20_m_s);
        let v = if speed_m_s.is_finite() { speed_m_s.max(V_MIN_M_S) } else { V_MIN_M_S };
        let dt = if dt_s.is_finite() { dt_s.max(0.0) } else { 0.0 };
        let (ds_uv, ds_w) = (dt * v / l_uv, dt * v / l_w);
        // u: H_u = σ_u·√(2L/πV)/(1 + (L/V)s), an Ornstein-Uhlenbeck process in s, sampled exactly.
        let phi = (-ds_uv).exp();
        self.xi_u = phi * self.xi_u + (1.0 - phi * phi).max(0.0).sqrt() * gauss(&mut self.rng);
        let n_v = [gauss(&mut self.rng), gauss(&mut self.rng)];
        let n_w = [gauss(&mut self.rng), gauss(&mut self.rng)];
        let g_v = s_uv * second_order(&mut self.zeta_v, ds_uv, n_v);
        let g_w = s_w * second_order(&mut self.zeta_w, ds_w, n_w);
        let g_u = s_uv * self.xi_u;
        // Gust frame: u along the mean horizontal wind (north when calm), v to its right, w down.
        let s = self.cfg.steady_ned_m_s;
        let hs = s[0].hypot(s[1]);
        let (c, sn) = if hs > 1e-6 { (s[0] / hs, s[1] / hs) } else { (1.0, 0.0) };
        self.gust_ned_m_s = [c * g_u - sn * g_v, sn * g_u + c * g_v, g_w];
    }
}

/// One exact step Δs of the Dryden v/w filter H = σ√(L/πV)·(1 + √3·T·s)/(1 + T·s)², T = L/V,
/// returning the unit-σ output.
///
/// With z the state of (1 + T d/dt)² z = η (unit white noise), ζ1 = 2√T·z and ζ2 = 2T^1.5·ż obey
/// dζ = A ζ ds + 2 e2 dW(s), A = [[0, 1], [−1, −2]], in s = t/T, whose stationary covariance is
/// the identity; the filter output is σ√T(z + √3·T·ż) = σ(ζ1 + √3·ζ2)/2 (variance σ²).
/// Exactly: Φ = e^{AΔs} = e^{−Δs}[[1 + Δs, Δs], [−Δs, 1 − Δs]] (A = −I + N, N² = 0), and the
/// process noise covariance Q = 4∫₀^Δs e^{Aτ}e2 (e^{Aτ}e2)ᵀ dτ with e^{Aτ}e2 = e^{−τ}(τ, 1 − τ),
/// i.e. from I_n = ∫₀^Δs τⁿe^{−2τ}dτ (by series at small Δs, where 1 − ΦΦᵀ would cancel), drawn
/// through its Cholesky factor.
fn second_order(z: &mut [f64; 2], ds: f64, n: [f64; 2]) -> f64 {
    let e = (-ds).exp();
    let (p11, p12, p21, p22) = (e * (1.0 + ds), e * ds, -e * ds, e * (1.0 - ds));
    let (i0, i1, i2) = (exp2_moment(0, ds), exp2_moment(1, ds), exp2_moment(2, ds));
    let q11 = 4.0 * i2;
    let q12 = 4.0 * (i1 - i2);
    let q22 = 4.0 * (i0 - 2.0 * i1 + i2);
    let l11 = q11.sqrt();
    let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
    // Q is positive definite for Δs > 0; the clamp only absorbs rounding.
    let l22 = (q22 - l21 * l21).max(0.0).sqrt();
    let (a, b) = (z[0], z[1]);
    z[0] = p11 * a + p12 * b + l11 * n[0];
    z[1] = p21 * a + p22 * b + l21 * n[0] + l22 * n[1];
    0.5 * (z[0] + 3f64.sqrt() * z[1])
}

/// I_n(S) = ∫₀^S τⁿ·e^{−2τ} dτ for n ≤ 2, S ≥ 0: the alternating series Σ (−2)^k S^{n+k+1}/(k!(n+k+1))
/// for S ≤ 1 (to rounding: at most 30 terms, (2S)^k/k! < 1e-23), the closed form above.
fn exp2_moment(n: u32, s: f64) -> f64 {
    if s <= 1.0 {
        let mut term = s.powi(n as i32 + 1); // (−2)^k S^{n+k+1}/k!
        let mut sum = 0.0;
        for k in 0..30u32 {
            let add = term / f64::from(n + k + 1);
            sum += add;
            if add.abs() <= 1e-17 * sum.abs() {
                break;
            }
            term *= -2.0 * s / f64::from(k + 1);
        }
        sum
    } else {
        let e = (-2.0 * s).exp();
        match n {
            0 => 0.5 * (1.0 - e),
            1 => 0.25 * (1.0 - e * (1.0 + 2.0 * s)),
            _ => 0.25 * (1.0 - e * (1.0 + 2.0 * s + 2.0 * s * s)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dryden_scales_follow_mil_f_8785c() {
        // At 1000 ft the low-altitude form meets the medium-altitude one: L = 1000 ft, σu = σw.
        let ((l_uv, l_w), (s_uv, s_w)) = dryden_scales(1000.0 * FT_M, 15.0);
        assert!((l_uv / FT_M - 1000.0).abs() < 1.0 && (l_w / FT_M - 1000.0).abs() < 1e-9);
        assert!((s_uv - s_w).abs() < 1e-3 && (s_w - 1.5).abs() < 1e-12);
        // 50 m = 164 ft: k = 0.3120, L_u = 164.04/k^1.2 ft = 663.7 ft = 202.3 m, σu = 0.77/k^0.4 = 1.227.
        let ((l_uv, l_w), (s_uv, s_w)) = dryden_scales(50.0, 7.7);
        assert!((l_uv - 202.3).abs() < 0.05 && (l_w - 50.0).abs() < 1e-9, "{l_uv} {l_w}");
        assert!((s_w - 0.77).abs() < 1e-12 && (s_uv - 1.227).abs() < 1e-3, "{s_uv}");
        // Below 10 ft the scales are held (L_w = h → 0 would make the field white).
        assert_eq!(dryden_scales(0.0, 7.7), dryden_scales(H_MIN_M, 7.7));
        assert_eq!(dryden_scales(-1.0, 7.7), dryden_scales(H_MIN_M, 7.7));
        assert_eq!(dryden_scales(f64::NAN, 7.7), dryden_scales(H_MIN_M, 7.7));
        let ((l_uv, l_w), (s_uv, _)) = dryden_scales(0.0, 7.7);
        // 10 ft: k = 0.18523, L_u = 75.6 ft = 23.1 m, σu = 0.77/k^0.4 = 1.511 m/s.
        assert!((l_w - 3.048).abs() < 1e-12 && (l_uv - 23.04).abs() < 0.05 && (s_uv - 1.511).abs() < 2e-3, "{l_uv} {s_uv}");
    }

    #[test]
    fn exp2_moments_match_closed_form_and_quadrature() {
        for n in 0..3u32 {
            // Both branches agree at the switch point.
            let (a, b) = (exp2_moment(n, 1.0), exp2_moment(n, 1.0 + 1e-12));
            assert!((a - b).abs() < 1e-12, "n {n}: {a} vs {b}");
            for s in [1e-7, 1e-4, 0.002, 0.3, 1.0, 2.5, 40.0] {
                // Simpson with 20 000 intervals.
                let m = 20_000;
                let h = s / m as f64;
                let f = |t: f64| t.powi(n as i32) * (-2.0 * t).exp();
                let mut q = f(0.0) + f(s);
                for i in 1..m {
                    q += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
                }
                q *= h / 3.0;
                let got = exp2_moment(n, s);
                assert!((got - q).abs() <= 1e-9 * q.abs() + 1e-300, "n {n} s {s}: {got} vs {q}");
            }
        }
    }

    #[test]
    fn exact_step_keeps_the_stationary_covariance_for_any_step() {
        // Φ·I·Φᵀ + Q = I: a unit-covariance state stays unit covariance whatever Δs (i.e. whatever
        // V, L and dt). Q from the moments, Φ in closed form.
        for ds in [1e-6_f64, 3e-5, 0.01, 0.5, 1.0, 3.0, 50.0] {
            let e: f64 = (-ds).exp();
            let p = [[e * (1.0 + ds), e * ds], [-e * ds, e * (1.0 - ds)]];
            let (i0, i1, i2) = (exp2_moment(0, ds), exp2_moment(1, ds), exp2_moment(2, ds));
            let q = [[4.0 * i2, 4.0 * (i1 - i2)], [4.0 * (i1 - i2), 4.0 * (i0 - 2.0 * i1 + i2)]];
            for r in 0..2 {
                for c in 0..2 {
                    let ppt = p[r][0] * p[c][0] + p[r][1] * p[c][1];
                    let want = if r == c { 1.0 } else { 0.0 };
                    assert!((ppt + q[r][c] - want).abs() < 1e-13, "Δs {ds} [{r}{c}]: {}", ppt + q[r][c]);
                }
            }
        }
    }

    fn sigmas(w: &mut Wind, n: usize, dt: f64, h: f64, speed: impl Fn(usize) -> f64) -> (f64, f64, f64) {
        let (mut su, mut sv, mut sw) = (0.0, 0.0, 0.0);
        for k in 0..n {
            w.step(dt, h, speed(k));
            let g = w.gust_ned_m_s;
            // Mean wind east: u is east, v is south (right of east), w down.
            su += g[1] * g[1];
            sv += g[0] * g[0];
            sw += g[2] * g[2];
        }
        ((su / n as f64).sqrt(), (sv / n as f64).sqrt(), (sw / n as f64).sqrt())
    }

    #[test]
    fn turbulence_has_the_specified_intensity() {
        let mut w = Wind::new(WindConfig { steady_ned_m_s: [0.0, 5.0, 0.0], turbulence: Some(Turbulence { w20_m_s: 15.0 }) }, 7);
        let ((_, _), (s_uv, s_w)) = dryden_scales(50.0, 15.0);
        // 4000 s ≈ 300 correlation times of u (L/V = 13.5 s): σ estimates within ≈ 6 %.
        let (su, sv, sw) = sigmas(&mut w, 400_000, 0.01, 50.0, |_| 15.0);
        println!("σ u/v/w {su:.3} {sv:.3} {sw:.3} vs {s_uv:.3} {s_w:.3}");
        assert!((su / s_uv - 1.0).abs() < 0.15, "σu {su} vs {s_uv}");
        assert!((sv / s_uv - 1.0).abs() < 0.15, "σv {sv} vs {s_uv}");
        assert!((sw / s_w - 1.0).abs() < 0.15, "σw {sw} vs {s_w}");
    }

    #[test]
    fn changing_speed_and_height_do_not_amplify_the_gusts() {
        // The failure of the physical-unit filter: T = L/V jumping between small and large values
        // pumped the second-order state (30 m/s gusts on the ground). Speed switching every
        // 0.5 s between 1 and 30 m/s at 500 Hz, near the ground, for 2000 s.
        let mut w = Wind::new(WindConfig { steady_ned_m_s: [0.0, 5.0, 0.0], turbulence: Some(Turbulence { w20_m_s: 7.7 }) }, 3);
        let ((_, _), (s_uv, s_w)) = dryden_scales(0.0, 7.7);
        let (su, sv, sw) = sigmas(&mut w, 1_000_000, 0.002, 0.5, |k| if (k / 250) % 2 == 0 { 1.0 } else { 30.0 });
        println!("switching speed: σ u/v/w {su:.3} {sv:.3} {sw:.3} vs {s_uv:.3} {s_w:.3}");
        assert!((su / s_uv - 1.0).abs() < 0.15 && (sv / s_uv - 1.0).abs() < 0.15 && (sw / s_w - 1.0).abs() < 0.15);
        // Bad inputs never make the gust non-finite.
        for (dt, h, v) in [(f64::NAN, 1.0, 1.0), (0.002, f64::NAN, 1.0), (0.002, 1.0, f64::INFINITY), (f64::INFINITY, 1.0, 1.0), (-1.0, -5.0, -3.0)] {
            w.step(dt, h, v);
            assert!(w.gust_ned_m_s.iter().all(|g| g.is_finite() && g.abs() < 20.0), "{dt} {h} {v}: {:?}", w.gust_ned_m_s);
        }
    }

    #[test]
    fn starts_stationary_and_calm_stays_calm() {
        // Ensemble over seeds of the first gust: already at the stationary σ (no build-up over
        // L_u/V ≈ 13 s in hover at 10 m).
        let ((_, _), (s_uv, s_w)) = dryden_scales(10.0, 7.7);
        let n = 4000;
        // Ensemble at the first step and 30 s later (hover: the speed floor, 50 Hz steps).
        let (mut s0, mut s30) = ([0.0; 3], [0.0; 3]);
        for seed in 0..n {
            let mut w = Wind::new(WindConfig { steady_ned_m_s: [0.0; 3], turbulence: Some(Turbulence { w20_m_s: 7.7 }) }, seed);
            w.step(0.02, 10.0, 0.0);
            (0..3).for_each(|i| s0[i] += w.gust_ned_m_s[i].powi(2));
            for _ in 0..1500 {
                w.step(0.02, 10.0, 0.0);
            }
            (0..3).for_each(|i| s30[i] += w.gust_ned_m_s[i].powi(2));
        }
        for (t, s) in [(0, s0), (30, s30)] {
            let r = [(s[0] / n as f64).sqrt() / s_uv, (s[1] / n as f64).sqrt() / s_uv, (s[2] / n as f64).sqrt() / s_w];
            println!("ensemble of {n} seeds at t = {t} s: σ u/v/w over nominal {:.3} {:.3} {:.3}", r[0], r[1], r[2]);
            // 4000 samples: standard error of σ ≈ 1.1 %.
            assert!(r.iter().all(|r| (r - 1.0).abs() < 0.05), "{r:?}");
        }
        let mut calm = Wind::new(WindConfig { steady_ned_m_s: [1.0, 2.0, 0.0], turbulence: None }, 1);
        calm.step(0.002, 10.0, 3.0);
        assert_eq!(calm.velocity_ned_m_s(), [1.0, 2.0, 0.0]);
    }
}
