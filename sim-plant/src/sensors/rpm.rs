//! Rotor speed sensor: a magnetic pickup on the main gear counted by the board (the AkroHeli has
//! one for its governor, thesis 2.2.2): a reading of Ω in rpm with white noise at its own rate.

use rand_chacha::ChaCha8Rng;

use super::noise::gauss;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rpm {
    period_us: u64,
    pub(super) noise_rpm: f64,
    next_us: u64,
    rng: ChaCha8Rng,
}

impl Rpm {
    pub fn new(p: &akro_params::EngineParams, rng: ChaCha8Rng) -> Self {
        Self { period_us: (1e6 / p.rpm_rate_hz).round().max(1.0) as u64, noise_rpm: p.rpm_noise_rpm, next_us: 0, rng }
    }

    /// A reading [rpm] when one is due at `time_us` (never negative: a pickup counts pulses).
    pub fn sample(&mut self, time_us: u64, omega_rad_s: f64) -> Option<f32> {
        if time_us < self.next_us {
            return None;
        }
        // The next reading one period after the due time (no drift of the schedule).
        self.next_us = (time_us / self.period_us + 1) * self.period_us;
        let rpm = omega_rad_s * 60.0 / std::f64::consts::TAU + self.noise_rpm * gauss(&mut self.rng);
        Some(rpm.max(0.0) as f32)
    }
}
