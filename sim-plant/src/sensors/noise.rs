//! Seeded noise sources shared by the sensor models: one independent ChaCha8 stream per sensor, so
//! that adding draws to one sensor never changes the noise of another.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Stream numbers of the plant's random processes.
pub(crate) mod stream {
    pub const IMU: u64 = 1;
    pub const GPS: u64 = 2;
    pub const BARO: u64 = 3;
    pub const MAG: u64 = 4;
    pub const WIND: u64 = 5;
    pub const RPM: u64 = 6;
}

/// A seeded generator for one stream.
pub(crate) fn rng_for(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// One standard normal draw.
#[inline]
pub(crate) fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample::<f64, _>(StandardNormal)
}

/// Three independent standard normal draws scaled by `sigma`.
#[inline]
pub(crate) fn gauss3(rng: &mut ChaCha8Rng, sigma: f64) -> [f64; 3] {
    [sigma * gauss(rng), sigma * gauss(rng), sigma * gauss(rng)]
}

/// First-order Gauss-Markov process with stationary standard deviation `sigma` and correlation
/// time `tau_s`, sampled exactly: x ← φx + σ√(1−φ²)·n, φ = exp(−dt/τ).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GaussMarkov {
    pub sigma: f64,
    pub tau_s: f64,
    pub x: f64,
}

impl GaussMarkov {
    /// Starts in the stationary distribution.
    pub fn new(sigma: f64, tau_s: f64, rng: &mut ChaCha8Rng) -> Self {
        Self { sigma, tau_s, x: sigma * gauss(rng) }
    }

    pub fn step(&mut self, dt_s: f64, rng: &mut ChaCha8Rng) -> f64 {
        let phi = (-dt_s / self.tau_s).exp();
        self.x = phi * self.x + self.sigma * (1.0 - phi * phi).sqrt() * gauss(rng);
        self.x
    }
}
