//! GIVEN hover at 10 m WHEN the mission flies a 400 m straight leg at a given speed and heading
//! THEN the cross-track error about its mean and the speed error on the constant-speed part stay
//! within the acceptance bounds (truth from the plant, EKF navigation).

use akro_lockstep::{items, Sim};

struct Leg {
    speed: f32,
    /// heading held along the leg (deg); the leg goes north, so 0 = forward, 180 = backward,
    /// 270 = sideways (nose west, flying to its right).
    yaw_deg: f32,
}

fn fly(leg: Leg, seed: u64) -> (f64, f64, f64, f64) {
    let mut sim = Sim::new(seed).unwrap();
    let len = 400.0;
    let m = vec![
        items::takeoff(0, 10.0),
        items::speed(1, leg.speed),
        items::waypoint(2, [len, 0.0, -10.0], 0.0, leg.yaw_deg),
    ];
    let t_end = sim.fly_mission(m, 200.0).unwrap();
    // constant-speed part: reference speed within 1 % of the cruise speed, 3 s after reaching it
    let v = sim.trace().all();
    let cruise: Vec<f64> =
        v.s.iter()
            .filter(|s| (s.ref_vel_ned_m_s[0].hypot(s.ref_vel_ned_m_s[1]) - leg.speed as f64).abs() < 0.01 * leg.speed as f64)
            .map(|s| s.t_s)
            .collect();
    let (c0, c1) = (cruise[0] + 3.0, *cruise.last().unwrap());
    let w = sim.trace().between(c0, c1);
    let f = w.path_figures();
    let end = sim.truth().pos_ned_m;
    println!(
        "speed {} heading {}: cruise {c0:.1}-{c1:.1} s, xtrack rms {:.3} m (mean {:.3}), speed err max {:.3} m/s, alt rms {:.3} m, att rms {:.4}; finished {t_end:.1} s at {end:.1?}",
        leg.speed, leg.yaw_deg, f.xtrack_rms_m, f.xtrack_mean_m, f.speed_err_max_m_s, f.alt_rms_m, f.att_rms_rad
    );
    (f.xtrack_rms_m, f.speed_err_max_m_s, c1 - c0, (end[0] - len).hypot(end[1]))
}

fn check(leg: Leg) {
    let (xt, sp, dur, end_err) = fly(leg, 11);
    assert!(dur > 10.0, "constant-speed part only {dur} s");
    assert!(xt <= 1.0, "cross-track RMS {xt}");
    assert!(sp <= 0.5, "speed error {sp}");
    assert!(end_err < 3.0, "ends {end_err} m from the waypoint");
}

#[test]
fn forward_10_m_s() {
    check(Leg { speed: 10.0, yaw_deg: 0.0 });
}

#[test]
fn forward_16_m_s() {
    check(Leg { speed: 16.0, yaw_deg: 0.0 });
}

#[test]
fn backward_8_m_s() {
    check(Leg {
        speed: 8.0,
        yaw_deg: 180.0,
    });
}

#[test]
fn sideways_8_m_s() {
    check(Leg {
        speed: 8.0,
        yaw_deg: 270.0,
    });
}
