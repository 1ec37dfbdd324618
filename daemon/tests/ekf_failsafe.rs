//! EKF health drives a failsafe, and a crash locks arming (issue 17, item 5): the sensors of the
//! embedded plant made extremely noisy in flight (in-range SIM_* values; the EKF keeps the
//! tuning it started with, as it would with a failing real sensor), then RTL. The report: it
//! crashed in RTL at 7.3 m/s and 42° tilt with no EKF failsafe, and accepted an arm 1.3 s later.

use akrod::autopilot::Out;
use akrod::vehicle::Vehicle;
use akrod::wire::from_char_array;
use mavlink::dialects::common::*;

use super::common;
use common::{cmd, hovering, param_set, SimDaemon};

fn texts(outs: &[Out]) -> Vec<String> {
    outs.iter()
        .filter_map(|o| match &o.msg {
            MavMessage::STATUSTEXT(t) => Some(from_char_array(&t.text)),
            _ => None,
        })
        .collect()
}

fn ack(outs: &[Out]) -> Option<MavResult> {
    outs.iter().find_map(|o| match &o.msg {
        MavMessage::COMMAND_ACK(a) => Some(a.result),
        _ => None,
    })
}

/// What happened from the noise on: (sim s of the EKF failsafe, of the first ground contact,
/// its vertical speed [m/s] and tilt [deg], whether a crash was detected), texts.
struct Outcome {
    failsafe_s: Option<f64>,
    contact: Option<(f64, f64, f64)>,
    crash_text: bool,
    log: Vec<String>,
}

fn noisy_rtl(d: &mut SimDaemon, noise: &[(&str, f32)]) -> Outcome {
    let t0 = d.v.time_us();
    let secs = |d: &SimDaemon| (d.v.time_us() - t0) as f64 / 1e6;
    let mut log = Vec::new();
    // Away from home first, so that the RTL has a leg to fly.
    d.send(&cmd(MavCmd::MAV_CMD_DO_REPOSITION, [-1.0, 0.0, 0.0, f32::NAN, 47.3981, 8.5462, 488.0 + 40.0]));
    for _ in 0..(50 * 25) {
        d.step();
    }
    for &(name, v) in noise {
        let o = d.send(&param_set(name, v));
        log.extend(texts(&o));
    }
    log.extend(texts(&d.send(&cmd(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7]))));
    let mut out = Outcome { failsafe_s: None, contact: None, crash_text: false, log };
    for _ in 0..(50 * 240) {
        d.v.step().unwrap();
        let now = d.now();
        let o = d.ap.tick(now, &mut d.v);
        for t in texts(&o) {
            if t.starts_with("EKF failsafe") && out.failsafe_s.is_none() {
                out.failsafe_s = Some(secs(d));
            }
            out.crash_text |= t.starts_with("Crash");
            out.log.push(format!("{:.1} {t}", secs(d)));
        }
        let t = d.v.truth().unwrap();
        if t.on_ground && out.contact.is_none() && -t.pos_ned_m[2] < 0.5 {
            let q = t.q_eb;
            let tilt = (1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])).clamp(-1.0, 1.0).acos().to_degrees();
            out.contact = Some((secs(d), t.vel_ned_m_s[2], tilt));
        }
        if !d.v.status().armed {
            assert!(out.contact.is_some(), "disarmed in the air at {:.1} m\n{}", -t.pos_ned_m[2], out.log.join("\n"));
            break;
        }
    }
    out
}

#[test]
fn extreme_sensor_noise_in_flight_triggers_the_ekf_failsafe_before_the_ground() {
    let mut worst_vz: f64 = 0.0;
    for plant in [1, 2, 3] {
        let mut d = hovering(plant);
        let o = noisy_rtl(&mut d, &[("SIM_GPS_NOISE", 38.0), ("SIM_ACC_NOISE", 5.0), ("SIM_GYRO_NOISE", 0.45)]);
        println!("plant {plant}: EKF failsafe at {:?} s, ground contact {:?} (s, m/s down, tilt deg), crash detected {}\n  {}", o.failsafe_s, o.contact, o.crash_text, o.log.join("\n  "));
        let fs = o.failsafe_s.expect("the EKF failsafe triggered");
        let (contact_s, vz, _tilt) = o.contact.expect("it came down");
        assert!(fs < contact_s, "failsafe at {fs:.1} s, before the ground at {contact_s:.1} s");
        worst_vz = worst_vz.max(vz);
        assert!(vz < 1.5, "came down at {vz:.2} m/s");
        assert!(!d.v.status().armed, "disarmed on the skids within the 240 s");
        // Whatever the touchdown, arming right after it is refused (EKF or crash lock-out).
        let a = d.send(&cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        assert_ne!(ack(&a), Some(MavResult::MAV_RESULT_ACCEPTED), "armed right after: {:?}", texts(&a));
        println!("  arm after touchdown: {:?} {:?}", ack(&a), texts(&a));
    }
    println!("worst ground contact: {worst_vz:.2} m/s down");
}

#[test]
fn noise_a_real_receiver_can_have_does_not_trip_it() {
    // Twice the default GPS noise and a noisy accelerometer: the filter copes, no failsafe.
    let mut d = hovering(2);
    let o = noisy_rtl(&mut d, &[("SIM_GPS_NOISE", 1.6), ("SIM_ACC_NOISE", 0.2)]);
    assert_eq!(o.failsafe_s, None, "{}", o.log.join("\n"));
    let (_, vz, tilt) = o.contact.expect("RTL landed");
    assert!(vz < 1.0 && tilt < 10.0, "landed at {vz:.2} m/s, {tilt:.0}°");
    assert!(!o.crash_text);
}
