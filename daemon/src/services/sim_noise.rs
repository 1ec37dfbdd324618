//! The SIM_* parameters: the embedded plant's sensor noise (`--sim`). They apply at once to the
//! plant's sensor models (`Vehicle::set_sim_noise`, from the next frame on); the flight core's
//! EKF keeps the noise tuning it was built with (the values at start), as a real estimator
//! cannot know that the sensors got worse.

use super::core_config::decimal_f64;
use super::param_table::{ParamValues, PARAMS};
use crate::vehicle::{Vehicle, VehicleKind};
use sim_plant::sensors::SensorNoise;

/// True for the parameters that set the simulated sensor noise.
pub fn is_sim_noise(name: &str) -> bool {
    matches!(name, "SIM_GPS_NOISE" | "SIM_GPS_BIAS" | "SIM_GYRO_NOISE" | "SIM_ACC_NOISE" | "SIM_BARO_NOISE" | "SIM_GPS_TYPE" | "SIM_ENGINE_FAIL")
}

/// The noise levels the parameters describe, as the decimals they were set to (0.8, not the
/// f32's 0.800000011920929: the embedded plant then draws what `sim-plant` draws).
pub fn noise(v: &ParamValues) -> SensorNoise {
    SensorNoise {
        gps_h_noise_m: decimal_f64(v.sim_gps_noise_m),
        gps_h_bias_m: decimal_f64(v.sim_gps_bias_m),
        gyro_noise_rad_s: decimal_f64(v.sim_gyro_noise),
        accel_noise_m_s2: decimal_f64(v.sim_acc_noise),
        baro_noise_m: decimal_f64(v.sim_baro_noise_m),
        // The table allows only the classes' indices; anything else would be the default class.
        gps_type: akro_params::GpsType::from_index(v.sim_gps_type as u8).unwrap_or_default(),
    }
}

/// Hand the candidate `values` (parameter `index` just changed) to the plant when it is a SIM_*
/// parameter; Err is the plant's reason for refusing them (the caller keeps the old value).
pub fn apply<V: Vehicle>(values: &ParamValues, index: usize, v: &mut V) -> Result<(), String> {
    match PARAMS.get(index) {
        Some(p) if is_sim_noise(p.name) => match v.kind() {
            VehicleKind::Simulated => v.set_sim_noise(values),
            // ArduPilot has SIM_* only in SITL; here they stay in the table (one params.toml for
            // both) but a set that would change nothing is refused, not "succeeded".
            VehicleKind::Board => Err(format!("{}: simulator parameter, and this vehicle flies a board (--board): its sensors are its own", p.name)),
        },
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    #[test]
    fn defaults_are_the_airframe_files_levels() {
        let s = HeliParams::akroheli().sensors;
        let n = noise(&ParamValues::default());
        assert_eq!(n.gps_h_noise_m, s.gps_h_noise_m);
        assert_eq!(n.gps_h_bias_m, s.gps_h_bias_m);
        assert_eq!(n.gyro_noise_rad_s, s.gyro_noise_rad_s);
        assert_eq!(n.accel_noise_m_s2, s.accel_noise_m_s2);
        assert_eq!(n.baro_noise_m, s.baro_noise_m);
    }

    #[test]
    fn every_sim_parameter_applies_at_once_and_the_table_allows_only_valid_levels() {
        let sims: Vec<_> = PARAMS.iter().enumerate().filter(|(_, p)| p.name.starts_with("SIM_")).collect();
        assert_eq!(sims.len(), 7);
        for (i, p) in sims {
            assert!(is_sim_noise(p.name), "{}", p.name);
            assert!(!p.reboot, "{} applies at once", p.name);
            for x in [p.min, p.max] {
                let mut v = ParamValues::default();
                v.put(i, x);
                assert!(noise(&v).validate().is_ok(), "{} = {x}", p.name);
            }
        }
    }
}
