//! Magnetometer: the earth field from strength, inclination and declination, rotated into B,
//! plus white noise whose σ is given relative to the field strength.

use akro_params::SensorParams;
use rand_chacha::ChaCha8Rng;

use super::noise::gauss3;
use crate::math::{mat_t_vec, q_to_dcm, Quat};

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Mag {
    /// Earth field in NED [gauss].
    pub field_ned_gauss: [f64; 3],
    noise_gauss: f64,
    rng: ChaCha8Rng,
}

impl Mag {
    pub fn new(p: &SensorParams, rng: ChaCha8Rng) -> Self {
        let (inc, dec) = (p.mag_inclination_deg.to_radians(), p.mag_declination_deg.to_radians());
        let b = p.mag_field_gauss;
        Self {
            field_ned_gauss: [b * inc.cos() * dec.cos(), b * inc.cos() * dec.sin(), b * inc.sin()],
            noise_gauss: p.mag_noise * b,
            rng,
        }
    }

    pub fn sample(&mut self, q_eb: Quat) -> [f32; 3] {
        let m = mat_t_vec(&q_to_dcm(q_eb), self.field_ned_gauss);
        let n = gauss3(&mut self.rng, self.noise_gauss);
        [(m[0] + n[0]) as f32, (m[1] + n[1]) as f32, (m[2] + n[2]) as f32]
    }
}
