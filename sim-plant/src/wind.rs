//! Steady wind plus Dryden turbulence, MIL-F-8785C low-altitude form (h < 1000 ft). Both off by
//! default. The turbulence components are along the mean wind (u), across it (v) and down (w).

use rand_chacha::ChaCha8Rng;

use crate::math::V3;
use crate::sensors::noise::{gauss, rng_for, stream};

const FT_M: f64 = 0.3048;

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
pub fn dryden_scales(h_m: f64, w20_m_s: f64) -> ((f64, f64), (f64, f64)) {
    let h_ft = (h_m / FT_M).clamp(10.0, 1000.0);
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
    /// Longitudinal filter state (first order) and the two second-order filters (v, w).
    x_u: f64,
    x_v: [f64; 2],
    x_w: [f64; 2],
    gust_ned_m_s: V3,
    rng: ChaCha8Rng,
}

/// Airspeed floor of the turbulence filters: the Dryden model is a frozen field convected at V,
/// undefined in hover; below this speed the field evolves as if convected at the floor.
const V_MIN_M_S: f64 = 1.0;

impl Wind {
    pub fn new(cfg: WindConfig, seed: u64) -> Self {
        Self { cfg, x_u: 0.0, x_v: [0.0; 2], x_w: [0.0; 2], gust_ned_m_s: [0.0; 3], rng: rng_for(seed, stream::WIND) }
    }

    /// Air velocity in NED [m/s] (steady + gust).
    #[inline]
    pub fn velocity_ned_m_s(&self) -> V3 {
        let s = self.cfg.steady_ned_m_s;
        [s[0] + self.gust_ned_m_s[0], s[1] + self.gust_ned_m_s[1], s[2] + self.gust_ned_m_s[2]]
    }

    pub fn is_calm(&self) -> bool {
        self.cfg.turbulence.is_none() && self.cfg.steady_ned_m_s == [0.0; 3]
    }

    /// Advances the turbulence by `dt_s` at height `h_agl_m` and airspeed `airspeed_m_s`.
    pub fn step(&mut self, dt_s: f64, h_agl_m: f64, airspeed_m_s: f64) {
        let Some(t) = self.cfg.turbulence else { return };
        let ((l_uv, l_w), (s_uv, s_w)) = dryden_scales(h_agl_m, t.w20_m_s);
        let v = airspeed_m_s.max(V_MIN_M_S);
        // u: H_u = σ_u·√(2L/πV)/(1 + (L/V)s), sampled exactly as a Gauss-Markov process.
        let phi = (-dt_s * v / l_uv).exp();
        self.x_u = phi * self.x_u + s_uv * (1.0 - phi * phi).sqrt() * gauss(&mut self.rng);
        let g_v = Self::second_order(&mut self.x_v, l_uv / v, s_uv, dt_s, gauss(&mut self.rng));
        let g_w = Self::second_order(&mut self.x_w, l_w / v, s_w, dt_s, gauss(&mut self.rng));
        // Gust frame: u along the mean horizontal wind (north when calm), v to its right, w down.
        let s = self.cfg.steady_ned_m_s;
        let hs = s[0].hypot(s[1]);
        let (c, sn) = if hs > 1e-6 { (s[0] / hs, s[1] / hs) } else { (1.0, 0.0) };
        self.gust_ned_m_s = [c * self.x_u - sn * g_v, sn * self.x_u + c * g_v, g_w];
    }

    /// H = σ·√T·(1 + √3·T·s)/(1 + T·s)² driven by unit-intensity white noise (stationary output
    /// variance σ²), Euler–Maruyama with state [z, ż] of (1 + Ts)² z = η.
    fn second_order(x: &mut [f64; 2], t_s: f64, sigma: f64, dt_s: f64, n: f64) -> f64 {
        let t2 = t_s * t_s;
        let z_dd = (-x[0] - 2.0 * t_s * x[1]) / t2;
        x[0] += dt_s * x[1];
        x[1] += dt_s * z_dd + dt_s.sqrt() * n / t2;
        sigma * t_s.sqrt() * (x[0] + 3f64.sqrt() * t_s * x[1])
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
    }

    #[test]
    fn turbulence_has_the_specified_intensity() {
        let mut w = Wind::new(WindConfig { steady_ned_m_s: [0.0, 5.0, 0.0], turbulence: Some(Turbulence { w20_m_s: 15.0 }) }, 7);
        let ((_, _), (s_uv, s_w)) = dryden_scales(50.0, 15.0);
        let (mut su, mut sv, mut sw) = (0.0, 0.0, 0.0);
        // 4000 s ≈ 300 correlation times of u (L/V = 13.5 s): σ estimates within ≈ 6 %.
        let n = 400_000;
        for _ in 0..n {
            w.step(0.01, 50.0, 15.0);
            let g = w.gust_ned_m_s;
            // Mean wind east: u is east, v is south (right of east), w down.
            su += g[1] * g[1];
            sv += g[0] * g[0];
            sw += g[2] * g[2];
        }
        let (su, sv, sw) = ((su / n as f64).sqrt(), (sv / n as f64).sqrt(), (sw / n as f64).sqrt());
        assert!((su / s_uv - 1.0).abs() < 0.15, "σu {su} vs {s_uv}");
        assert!((sv / s_uv - 1.0).abs() < 0.15, "σv {sv} vs {s_uv}");
        assert!((sw / s_w - 1.0).abs() < 0.15, "σw {sw} vs {s_w}");
    }
}
