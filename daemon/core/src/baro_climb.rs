//! Vertical speed from the barometer alone (issue 17): what the EKF failsafe's blind descent
//! flies on. When the failsafe comes from inconsistent innovations, the filter's vertical
//! velocity is the accelerometer's integral with the tuning it started with, and a failing
//! accelerometer takes it with it; the pressure altitude does not depend on it. A second-order
//! α-β tracker on the pressure altitude (ω 1 rad/s, critically damped): ≈ 0.1 m/s of noise for
//! the default 0.3 m barometer, lag ≈ 2 s.

/// Tracker bandwidth [rad/s].
const OMEGA_RAD_S: f64 = 1.0;
/// A barometer silent for longer than this gives no speed [µs].
const STALE_US: u64 = 500_000;

#[derive(Debug, Clone, Default)]
pub struct BaroClimb {
    /// Altitude [m] and climb rate (up positive) [m/s] estimates, and the last sample time.
    alt_m: f64,
    climb_m_s: f64,
    last_us: Option<u64>,
}

impl BaroClimb {
    /// One pressure-altitude sample at `time_us`.
    pub fn update(&mut self, time_us: u64, pressure_alt_m: f64) {
        if !pressure_alt_m.is_finite() {
            return;
        }
        match self.last_us {
            Some(t) if time_us > t && time_us - t < STALE_US => {
                let dt = (time_us - t) as f64 / 1e6;
                let pred = self.alt_m + self.climb_m_s * dt;
                let r = pressure_alt_m - pred;
                self.alt_m = pred + 2.0 * OMEGA_RAD_S * dt * r;
                self.climb_m_s += OMEGA_RAD_S * OMEGA_RAD_S * dt * r;
            }
            _ => {
                self.alt_m = pressure_alt_m;
                self.climb_m_s = 0.0;
            }
        }
        self.last_us = Some(time_us);
    }

    /// Vertical speed, NED (down positive) [m/s], while the barometer is fresh at `now_us`.
    pub fn vz_ned_m_s(&self, now_us: u64) -> Option<f64> {
        self.last_us.filter(|&t| now_us.saturating_sub(t) < STALE_US).map(|_| -self.climb_m_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_a_steady_descent_and_rejects_noise() {
        let mut b = BaroClimb::default();
        // 0.5 m/s down, 0.3 m white noise (a fixed pseudo-random sequence), 50 Hz, 20 s.
        let mut seed = 12345u64;
        let mut noise = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.3 * 12f64.sqrt()
        };
        let mut worst: f64 = 0.0;
        for k in 0..1000u64 {
            let t = k * 20_000;
            b.update(t, 500.0 - 0.5 * t as f64 / 1e6 + noise());
            if k > 500 {
                worst = worst.max((b.vz_ned_m_s(t).unwrap() - 0.5).abs());
            }
        }
        assert!(worst < 0.35, "worst speed error {worst:.3} m/s");
        assert_eq!(b.vz_ned_m_s(1000 * 20_000 + 600_000), None, "stale");
    }
}
