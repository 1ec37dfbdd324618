//! PARAM_SET of the core's parameters (LIM_*, FS_EKF_*, WPNAV_SPEED) takes effect at once, without
//! a restart: the services (`Autopilot`) wired to the embedded simulation (`Helicopter`, real
//! flight core and plant), driven with a fake clock that follows the sensor clock.

use akro_core::{CoreCommand, Refusal};
use akrod::autopilot::Out;
use akrod::vehicle::Vehicle;
use akrod::wire::from_char_array;
use mavlink::dialects::common::*;

use super::common;
use common::{cmd, param_set, SimDaemon};

fn param_values(out: &[Out]) -> Vec<(String, f32)> {
    out.iter()
        .filter_map(|o| match &o.msg {
            MavMessage::PARAM_VALUE(d) => Some((from_char_array(&d.param_id), d.param_value)),
            _ => None,
        })
        .collect()
}

/// All STATUSTEXT of `out`, chunks joined.
fn texts(out: &[Out]) -> String {
    out.iter()
        .filter_map(|o| match &o.msg {
            MavMessage::STATUSTEXT(t) => Some(from_char_array(&t.text)),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join("")
}

fn ack(out: &[Out]) -> Option<MavResult> {
    out.iter().find_map(|o| match &o.msg {
        MavMessage::COMMAND_ACK(a) => Some(a.result),
        _ => None,
    })
}

impl SimDaemon {
    /// Step the simulation until the pre-arm checks pass (at most 60 s).
    fn ready(&mut self) {
        for _ in 0..3000 {
            self.step();
            if self.v.status().prearm.all_ok() {
                return;
            }
        }
        panic!("pre-arm: {:?}", self.v.status().prearm.first_failure());
    }
}

#[test]
fn lim_alt_max_refuses_a_takeoff_above_it_without_restart() {
    let mut d = SimDaemon::new(3);
    d.ready();
    let out = d.send(&param_set("LIM_ALT_MAX", 20.0));
    assert_eq!(param_values(&out), vec![("LIM_ALT_MAX".to_string(), 20.0)]);
    assert!(!texts(&out).contains("restart"), "no restart needed: {}", texts(&out));
    assert!(d.ap.params_dirty, "persisted");
    assert_eq!(d.ap.params.values.lim_alt_max_m, 20.0);

    let out = d.send(&cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0., 0., 0., 0., 0., 0.]));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_ACCEPTED), "{}", texts(&out));
    // 30 m above home: above the new 20 m ceiling (the default 120 m would accept it).
    let out = d.send(&cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0., 0., 0., 0., 0., 0., 30.0]));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_FAILED));
    assert!(texts(&out).contains("outside (0, 20]"), "{}", texts(&out));
    let out = d.send(&cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0., 0., 0., 0., 0., 0., 15.0]));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_ACCEPTED), "{}", texts(&out));
}

#[test]
fn a_rate_above_the_core_bound_is_refused_with_the_old_value_echoed() {
    let mut d = SimDaemon::new(3);
    // 119 deg/s is above the core's 2 rad/s (114.6 deg/s): the table's range is that bound.
    let out = d.send(&param_set("LIM_RATE_DPS", 119.0));
    assert_eq!(param_values(&out), vec![("LIM_RATE_DPS".to_string(), 86.0)]);
    let t = texts(&out);
    assert_eq!(t, "PARAM_SET refused: LIM_RATE_DPS: 119 outside 10..114.5");
    assert_eq!(d.ap.params.values.lim_rate_dps, 86.0);
    assert!(!d.ap.params_dirty, "nothing to persist");
    // The top of the range is accepted by both.
    let out = d.send(&param_set("LIM_RATE_DPS", 114.5));
    assert_eq!(param_values(&out), vec![("LIM_RATE_DPS".to_string(), 114.5)]);
    assert!(d.ap.params_dirty);
}

#[test]
fn change_speed_above_the_cruise_limit_is_denied_with_the_reason() {
    let mut d = SimDaemon::new(3);
    let out = d.send(&cmd(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, 30.0, -1.0, 0., 0., 0., 0.]));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_DENIED));
    assert!(texts(&out).contains("the cruise limit is 25.6 m/s"), "{}", texts(&out));
    assert_eq!(d.v.status().speed_setpoint_m_s, 5.0);
    let out = d.send(&cmd(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, 20.0, -1.0, 0., 0., 0., 0.]));
    assert_eq!(ack(&out), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(d.v.status().speed_setpoint_m_s, 20.0);
}

#[test]
fn limits_and_failsafe_reach_the_core_and_survive_a_core_restart() {
    let mut d = SimDaemon::new(3);
    let out = d.send(&param_set("LIM_SPEED_MAX", 10.0));
    assert_eq!(param_values(&out), vec![("LIM_SPEED_MAX".to_string(), 10.0)]);
    let e = d.v.command(CoreCommand::ChangeSpeed { speed_m_s: 12.0 }).unwrap_err();
    assert_eq!(e.kind, Refusal::Failed);
    // WPNAV_SPEED resets the guided/RTL speed set-point at once.
    d.send(&param_set("WPNAV_SPEED", 7.0));
    assert_eq!(d.v.status().speed_setpoint_m_s, 7.0);
    // FS_EKF_* are range-checked by the core too (in range here: accepted, no restart text).
    let out = d.send(&param_set("FS_EKF_DELAY", 0.5));
    assert_eq!(param_values(&out), vec![("FS_EKF_DELAY".to_string(), 0.5)]);
    assert!(!texts(&out).contains("restart"));
    // A new plant session rebuilds the core: it keeps the run-time limits.
    d.v.restart_core().unwrap();
    assert_eq!(d.v.status().speed_setpoint_m_s, 7.0);
    assert!(d.v.command(CoreCommand::ChangeSpeed { speed_m_s: 12.0 }).is_err());
    d.v.command(CoreCommand::ChangeSpeed { speed_m_s: 9.0 }).unwrap();
}
