//! PARAM_SET of the SIM_* sensor-noise parameters changes the embedded plant's sensors from the
//! next frame, deterministically, without a restart; out-of-range values are
//! refused with the old value echoed. Services (`Autopilot`) wired to the embedded simulation
//! (`Helicopter`: real core and plant) with a fake clock that follows the sensor clock.

use akro_frames::SensorFrame;
use akrod::autopilot::Out;
use akrod::vehicle::Vehicle;
use akrod::wire::from_char_array;
use mavlink::dialects::common::*;

use super::common;
use common::{param_set, SimDaemon};

impl SimDaemon {
    fn set(&mut self, name: &str, x: f32) -> Vec<Out> {
        self.send(&param_set(name, x))
    }

    /// `n` control steps on the ground; the frames the core saw.
    fn run(&mut self, n: usize) -> Vec<SensorFrame> {
        (0..n)
            .map(|_| {
                self.step();
                self.v.last_sensors().unwrap()
            })
            .collect()
    }
}

fn echoed(out: &[Out], name: &str) -> Option<f32> {
    out.iter().find_map(|o| match &o.msg {
        MavMessage::PARAM_VALUE(d) if from_char_array(&d.param_id) == name => Some(d.param_value),
        _ => None,
    })
}

/// Scatter of the GPS fixes' north position [m] about their mean (on the ground: truth fixed).
fn gps_north_sigma(frames: &[SensorFrame]) -> f64 {
    let lat: Vec<f64> = frames.iter().filter_map(|f| f.gps.map(|g| g.lat_e7 as f64 * 1e-7 * 111_195.0)).collect();
    // First differences / √2: the white part, free of the slowly varying bias.
    let d: Vec<f64> = lat.windows(2).map(|w| w[1] - w[0]).collect();
    let m = d.iter().sum::<f64>() / d.len() as f64;
    (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt() / 2f64.sqrt()
}

#[test]
fn sim_gps_noise_applies_at_once_without_a_restart() {
    let mut d = SimDaemon::new(5);
    let before = d.run(300 * 50); // 300 s at 50 Hz: 300 fixes
    let o = d.set("SIM_GPS_NOISE", 5.0);
    assert_eq!(echoed(&o, "SIM_GPS_NOISE"), Some(5.0));
    let texts: Vec<String> = o.iter().filter_map(|o| if let MavMessage::STATUSTEXT(t) = &o.msg { Some(from_char_array(&t.text)) } else { None }).collect();
    assert!(texts.is_empty(), "no 'takes effect after a restart': {texts:?}");
    assert_eq!(d.v.plant.as_ref().unwrap().sensors().noise().gps_h_noise_m, 5.0);
    let after = d.run(300 * 50);
    let (s0, s1) = (gps_north_sigma(&before), gps_north_sigma(&after));
    eprintln!("GPS north white sigma: {s0:.2} m before, {s1:.2} m after SIM_GPS_NOISE 5");
    assert!((0.6..1.0).contains(&s0), "{s0}");
    assert!((4.2..5.8).contains(&s1), "{s1}");
}

#[test]
fn the_same_changes_at_the_same_sim_times_give_the_same_run() {
    let run = |change_at: usize| {
        let mut d = SimDaemon::new(5);
        let mut frames = d.run(change_at);
        d.set("SIM_GYRO_NOISE", 0.02);
        d.set("SIM_BARO_NOISE", 2.0);
        frames.extend(d.run(1000));
        (frames, d.v.truth().unwrap())
    };
    let (a, b, c) = (run(500), run(500), run(501));
    assert_eq!(a.0, b.0, "sensor frames bit-identical");
    assert_eq!(a.1, b.1, "truth bit-identical");
    assert_eq!(a.0[..500], c.0[..500], "identical up to the change");
    assert_ne!(a.0[500], c.0[500], "the change shows in the first frame after it");
}

#[test]
fn out_of_range_noise_is_refused_with_the_old_value() {
    let mut d = SimDaemon::new(5);
    d.run(10);
    let noise = d.v.plant.as_ref().unwrap().sensors().noise();
    for bad in [-1.0, 51.0, f32::NAN] {
        let o = d.set("SIM_GPS_NOISE", bad);
        assert_eq!(echoed(&o, "SIM_GPS_NOISE"), Some(0.8), "{bad}");
        assert_eq!(d.v.plant.as_ref().unwrap().sensors().noise(), noise);
    }
}

#[test]
fn sim_parameters_are_refused_on_a_board_with_the_reason() {
    use akrod::autopilot::Autopilot;
    use akrod::services::params::ParamStore;
    use akrod::vehicle::VehicleKind;
    let controllers = akro_core::ControllerSet::from_toml_str(akro_core::ControllerSet::SHIPPED_50HZ).unwrap();
    let mut board = akrod::sim::Helicopter::new_external(akro_core::CoreConfig::default(), &akro_params::HeliParams::akroheli(), controllers).unwrap();
    assert_eq!(board.kind(), VehicleKind::Board);
    let mut ap = Autopilot::new(1, ParamStore::new());
    for name in ["SIM_GPS_NOISE", "SIM_GPS_BIAS", "SIM_GYRO_NOISE", "SIM_ACC_NOISE", "SIM_BARO_NOISE", "SIM_GPS_TYPE"] {
        let before = ap.params.values.get(akrod::services::param_table::index_of(name).unwrap()).unwrap();
        let out = ap.handle(common::clock_at(1.0), &param_set(name, 1.0), &mut board);
        assert_eq!(echoed(&out, name), Some(before), "{name}: the old value is echoed");
        let said: String = out.iter().filter_map(|o| if let MavMessage::STATUSTEXT(t) = &o.msg { Some(from_char_array(&t.text)) } else { None }).collect();
        assert!(said.contains(name) && said.contains("board"), "{name}: {said}");
        assert!(!ap.params_dirty, "{name}: nothing to save");
    }
    // The embedded simulation takes them.
    let mut d = SimDaemon::new(1);
    assert_eq!(d.v.kind(), VehicleKind::Simulated);
    assert_eq!(echoed(&d.set("SIM_ACC_NOISE", 1.0), "SIM_ACC_NOISE"), Some(1.0));
}
