//! Barometer: ISA pressure of the true altitude plus white noise and a random-walk drift,
//! expressed as pressure altitude (the noise is specified in metres, NOTES §1).

use akro_frames::BaroSample;
use akro_params::SensorParams;
use rand_chacha::ChaCha8Rng;

use super::noise::gauss;
use crate::atmosphere::isa;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Baro {
    pub(super) noise_m: f64,
    drift_m_sqrt_s: f64,
    /// Current drift of the pressure altitude [m].
    pub drift_m: f64,
    rng: ChaCha8Rng,
}

impl Baro {
    pub fn new(p: &SensorParams, rng: ChaCha8Rng) -> Self {
        Self { noise_m: p.baro_noise_m, drift_m_sqrt_s: p.baro_drift_m_sqrt_s, drift_m: 0.0, rng }
    }

    pub fn sample(&mut self, alt_msl_m: f64, dt_s: f64) -> BaroSample {
        self.drift_m += self.drift_m_sqrt_s * dt_s.sqrt() * gauss(&mut self.rng);
        let alt = alt_msl_m + self.drift_m + self.noise_m * gauss(&mut self.rng);
        let air = isa(alt);
        BaroSample {
            abs_pressure_hpa: (air.pressure_pa * 0.01) as f32,
            pressure_alt_m: alt as f32,
            temperature_degc: (isa(alt_msl_m).temperature_k - 273.15) as f32,
        }
    }
}
