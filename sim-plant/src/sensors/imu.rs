//! IMU model: gyros and accelerometers with turn-on bias, bias random walk, white noise per
//! sample and saturation (thesis ch. 2: ±2.12 rad/s, ±10 g).

use akro_frames::ImuSample;
use akro_params::SensorParams;
use rand_chacha::ChaCha8Rng;

use super::noise::gauss3;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Imu {
    gyro_range: f64,
    pub(super) gyro_noise: f64,
    gyro_rw: f64,
    accel_range: f64,
    pub(super) accel_noise: f64,
    accel_rw: f64,
    /// Current biases (turn-on value plus the random walk so far).
    pub gyro_bias_rad_s: [f64; 3],
    pub accel_bias_m_s2: [f64; 3],
    rng: ChaCha8Rng,
}

impl Imu {
    pub fn new(p: &SensorParams, mut rng: ChaCha8Rng) -> Self {
        let gyro_bias_rad_s = gauss3(&mut rng, p.gyro_bias_init_rad_s);
        let accel_bias_m_s2 = gauss3(&mut rng, p.accel_bias_init_m_s2);
        Self {
            gyro_range: p.gyro_range_rad_s,
            gyro_noise: p.gyro_noise_rad_s,
            gyro_rw: p.gyro_bias_rw_rad_s_sqrt_s,
            accel_range: p.accel_range_m_s2,
            accel_noise: p.accel_noise_m_s2,
            accel_rw: p.accel_bias_rw_m_s2_sqrt_s,
            gyro_bias_rad_s,
            accel_bias_m_s2,
            rng,
        }
    }

    /// One sample from the interval means of the true rate and specific force; `dt_s` is the
    /// time since the previous sample (drives the bias random walk).
    pub fn sample(&mut self, omega_b: [f64; 3], accel_b: [f64; 3], dt_s: f64) -> ImuSample {
        let rw_g = gauss3(&mut self.rng, self.gyro_rw * dt_s.sqrt());
        let rw_a = gauss3(&mut self.rng, self.accel_rw * dt_s.sqrt());
        let n_g = gauss3(&mut self.rng, self.gyro_noise);
        let n_a = gauss3(&mut self.rng, self.accel_noise);
        let mut out = ImuSample::default();
        for i in 0..3 {
            self.gyro_bias_rad_s[i] += rw_g[i];
            self.accel_bias_m_s2[i] += rw_a[i];
            let g = omega_b[i] + self.gyro_bias_rad_s[i] + n_g[i];
            let a = accel_b[i] + self.accel_bias_m_s2[i] + n_a[i];
            out.gyro_b_rad_s[i] = g.clamp(-self.gyro_range, self.gyro_range) as f32;
            out.accel_b_m_s2[i] = a.clamp(-self.accel_range, self.accel_range) as f32;
        }
        out
    }
}
