//! Bad inputs are rejected with typed errors and never reach the state.

use akro_frames::ActuatorCmd;
use akro_params::HeliParams;
use akro_frames::GeoHome;
use sim_plant::{InitialState, Plant, PlantError, SimConfig};

#[test]
fn non_finite_actuators_are_rejected_and_state_untouched() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    plant.step(&ActuatorCmd { d_col: 0.6, ..Default::default() }, 0.02).unwrap();
    let before = plant.truth();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for ch in 0..4 {
            let mut a = [0.1f32, 0.0, 0.5, 0.0];
            a[ch] = bad;
            let r = plant.step(&ActuatorCmd::from_array(a), 0.02);
            assert!(matches!(r, Err(PlantError::BadActuator(_))), "{r:?}");
            assert_eq!(plant.truth(), before);
        }
    }
    // Out-of-range but finite values are saturated, not propagated.
    let f = plant.step(&ActuatorCmd { d_col: 1e30, d_lat: -1e30, ..Default::default() }, 0.02).unwrap();
    assert!(plant.servo_positions().iter().all(|v| v.abs() <= 1.0));
    assert!(f.imu.gyro_b_rad_s.iter().all(|v| v.is_finite()));
}

#[test]
fn bad_step_and_config_and_state_are_rejected() {
    let p = HeliParams::akroheli();
    let mut plant = Plant::new(&p, SimConfig::default()).unwrap();
    let before = plant.truth();
    for dt in [0.0, -0.02, 0.0015, f64::NAN, f64::INFINITY] {
        assert!(matches!(plant.step(&ActuatorCmd::default(), dt), Err(PlantError::BadStep { .. })), "{dt}");
    }
    assert_eq!(plant.truth(), before);
    assert!(plant.step(&ActuatorCmd::default(), 0.002).is_ok());
    let bad_home = SimConfig { home: GeoHome { lat_deg: f64::NAN, ..GeoHome::default() }, ..Default::default() };
    assert!(matches!(Plant::new(&p, bad_home), Err(PlantError::BadConfig(_))));
    let bad_rate = SimConfig { rate_hz: Some(333.0), ..Default::default() };
    assert!(matches!(Plant::new(&p, bad_rate), Err(PlantError::BadConfig(_))));
    let before = plant.truth();
    let nan_state = InitialState { vel_ned_m_s: [f64::NAN, 0.0, 0.0], ..Default::default() };
    assert!(matches!(plant.set_state(&nan_state), Err(PlantError::BadState(_))));
    let underground = InitialState { pos_ned_m: [0.0, 0.0, 3.0], ..Default::default() };
    assert!(matches!(plant.set_state(&underground), Err(PlantError::BadState(_))));
    let bad_q = InitialState { q_eb: [0.0; 4], ..Default::default() };
    assert!(matches!(plant.set_state(&bad_q), Err(PlantError::BadState(_))));
    assert_eq!(plant.truth(), before);
}
