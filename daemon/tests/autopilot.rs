#![allow(deprecated)] // SET_MODE is deprecated in common.xml but still sent by GCSs.
//! The MAVLink services wired together (`Autopilot`), driven with a scripted fake vehicle and a
//! fake clock: no sockets, no flight core.

use akro_core::{CommandError, CoreCommand, CoreEvent, CoreStatus, FlightMode, LandedState, NavState, Refusal};
use akro_frames::{SensorFrame, TruthState};
use akrod::autopilot::Autopilot;
use akrod::decode::ItemWire;
use akrod::services::mission::MissionRefusal;
use akrod::services::params::ParamStore;
use akrod::vehicle::{Vehicle, VehicleKind};
use akrod::wire::{encode_v2, FrameParser};
use mavlink::dialects::common::*;

use super::common;
use common::{clock_at as now, cmd, frame};

struct Fake {
    st: CoreStatus,
    commands: Vec<CoreCommand>,
    events: Vec<CoreEvent>,
    refuse_arm: Option<String>,
    loaded: usize,
}

impl Fake {
    fn new() -> Self {
        Self {
            st: CoreStatus {
                nav: NavState { att_valid: true, pos_h_valid: true, pos_v_valid: true, ..Default::default() },
                ..CoreStatus::default()
            },
            commands: vec![],
            events: vec![],
            refuse_arm: None,
            loaded: 0,
        }
    }
}

impl Vehicle for Fake {
    fn kind(&self) -> VehicleKind {
        VehicleKind::Simulated
    }
    fn status(&self) -> CoreStatus {
        self.st.clone()
    }
    fn command(&mut self, cmd: CoreCommand) -> Result<(), CommandError> {
        self.commands.push(cmd.clone());
        match cmd {
            CoreCommand::Arm => match &self.refuse_arm {
                Some(r) => Err(CommandError::new(Refusal::Denied, r.clone())),
                None => {
                    self.st.armed = true;
                    Ok(())
                }
            },
            CoreCommand::SetMode(m) => {
                self.st.mode = m;
                Ok(())
            }
            _ => Ok(()),
        }
    }
    fn take_events(&mut self) -> Vec<CoreEvent> {
        std::mem::take(&mut self.events)
    }
    fn load_mission(&mut self, items: &[ItemWire]) -> Result<(), MissionRefusal> {
        self.loaded = items.len();
        Ok(())
    }
    fn to_ned(&self, _lat: f64, _lon: f64, _alt: f64) -> Option<[f64; 3]> {
        Some([10.0, 20.0, -30.0])
    }
    fn truth(&self) -> Option<TruthState> {
        Some(TruthState { q_eb: [1.0, 0.0, 0.0, 0.0], ..Default::default() })
    }
    fn last_sensors(&self) -> Option<SensorFrame> {
        None
    }
}



fn acks(out: &[akrod::autopilot::Out]) -> Vec<(MavCmd, MavResult, u8)> {
    out.iter()
        .filter_map(|o| match &o.msg {
            MavMessage::COMMAND_ACK(a) => Some((a.command, a.result, a.target_system)),
            _ => None,
        })
        .collect()
}


#[test]
fn arm_disarm_force_and_refusal_reason() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    let out = ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out), vec![(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, MavResult::MAV_RESULT_ACCEPTED, 255)]);
    ap.handle(now(0.1), &cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 21196.0, 0., 0., 0., 0., 0.]), &mut v);
    assert!(matches!(v.commands[1], CoreCommand::ForceDisarm));
    v.refuse_arm = Some("ekf: not aligned".into());
    let out = ap.handle(now(0.2), &cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_DENIED);
    assert!(out.iter().any(|o| matches!(&o.msg, MavMessage::STATUSTEXT(t) if akrod::wire::from_char_array(&t.text) == "ekf: not aligned")));
}

#[test]
fn modes_in_both_encodings_and_standard_mode() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 5.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::Loiter);
    ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 4.0, 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::Auto);
    ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_SET_STANDARD_MODE, [7.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::Land);
    let out = ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 2.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_DENIED);
    // SET_MODE message.
    ap.handle(now(0.0), &frame(MavMessage::SET_MODE(SET_MODE_DATA { custom_mode: 16, target_system: 1, base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED })), &mut v);
    assert_eq!(v.st.mode, FlightMode::PosHold);
    // The mode change is announced at the next tick (HEARTBEAT + CURRENT_MODE).
    let out = ap.tick(now(0.02), &mut v);
    assert!(out.iter().any(|o| matches!(&o.msg, MavMessage::CURRENT_MODE(c) if c.custom_mode == 16 && c.standard_mode == MavStandardMode::MAV_STANDARD_MODE_POSITION_HOLD)));
}

/// PX4's main/sub numbers with sub mode 0 collide with ArduCopter's (OFFBOARD 6 = RTL, POSCTL 3 =
/// AUTO): the sender's setpoint / manual-control stream decides, as PX4 itself only enters
/// OFFBOARD with setpoints streaming.
#[test]
fn px4_offboard_and_posctl_only_with_their_streams() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    // Without a stream: the ArduCopter numbers (RTL 6, AUTO 3 → the Fake accepts any mode).
    ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 6.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::Rtl);
    // Setpoints streaming from the same GCS: 6/0 is OFFBOARD → GUIDED.
    let sp = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA { target_system: 1, target_component: 1, z: -10.0, ..Default::default() });
    ap.handle(now(1.0), &frame(sp.clone()), &mut v);
    ap.handle(now(1.5), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 6.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::Guided);
    // The stream stopped 2 s ago: RTL again.
    ap.handle(now(3.5), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 6.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::Rtl);
    // Manual control streaming: 3/0 is POSCTL → POSHOLD; without it, AUTO.
    let mc = MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA { target: 1, z: 500, ..Default::default() });
    ap.handle(now(4.0), &frame(mc), &mut v);
    ap.handle(now(4.2), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 3.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::PosHold);
    ap.handle(now(6.0), &cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 3.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(v.st.mode, FlightMode::Auto);
}

#[test]
fn takeoff_altitude_conventions_and_reposition() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0., 0., 0., 0., 0., 0., 15.0]), &mut v);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::Takeoff { alt_m } if *alt_m == 15.0)));
    ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0., 0., 0., 0., 0., 0., f32::NAN]), &mut v);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::Takeoff { alt_m } if *alt_m == 10.0)));
    // MAVSDK (PX4 semantics) sends p7 above MSL: home 488 m + 12 m.
    ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0., 0., 0., 0., 0., 0., 500.0]), &mut v);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::Takeoff { alt_m } if (*alt_m - 12.0).abs() < 1e-6)), "{:?}", v.commands);
    v.st.mode = FlightMode::Guided;
    let out = ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_REPOSITION, [-1.0, 0., 0., 90.0, 47.4, 8.5, 520.0]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_ACCEPTED);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::Reposition { pos_ned_m, yaw_rad } if *pos_ned_m == [10.0, 20.0, -30.0] && (*yaw_rad - 1.5708).abs() < 1e-3)));
    let out = ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, f32::NAN, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_DENIED);
}

#[test]
fn unknown_command_gets_unsupported_with_its_own_id() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    let out = ap.handle(now(0.0), &cmd(MavCmd::MAV_CMD_DO_FLIGHTTERMINATION, [1.0; 7]), &mut v);
    assert_eq!(acks(&out), vec![(MavCmd::MAV_CMD_DO_FLIGHTTERMINATION, MavResult::MAV_RESULT_UNSUPPORTED, 255)]);
    // An id the dialect does not know: raw COMMAND_ACK carrying that id.
    let mut b = encode_v2(255, 190, 0, &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA { command: MavCmd::MAV_CMD_NAV_WAYPOINT, target_system: 1, target_component: 1, ..Default::default() }));
    let n = b.len();
    b[10 + 28..10 + 30].copy_from_slice(&31999u16.to_le_bytes());
    let crc = mavlink::calculate_crc(&b[1..n - 2], <MavMessage as mavlink::Message>::extra_crc(76));
    b[n - 2..].copy_from_slice(&crc.to_le_bytes());
    let f = FrameParser::new().push(&b).remove(0);
    assert!(ap.handle(now(0.0), &f, &mut v).is_empty());
    let raw = ap.take_raw();
    assert_eq!(raw.len(), 1);
    let (to, id, payload) = &raw[0];
    assert_eq!((*to, *id), (Some((255, 190)), 77));
    assert_eq!(u16::from_le_bytes([payload[0], payload[1]]), 31999);
    assert_eq!(payload[2], 3, "MAV_RESULT_UNSUPPORTED");
    // Not for us: no answer at all.
    let other = frame(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA { command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, param1: 1.0, target_system: 42, target_component: 1, ..Default::default() }));
    assert!(ap.handle(now(0.0), &other, &mut v).is_empty());
    assert!(!v.st.armed);
}

#[test]
fn streams_interval_request_message_and_sim_state_rate() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    let count = |ap: &mut Autopilot, v: &mut Fake, t0: f64, secs: f64, pick: &dyn Fn(&MavMessage) -> bool| {
        let steps = (secs / 0.02).round() as u64;
        (0..steps).map(|k| ap.tick(now(t0 + k as f64 * 0.02), v).iter().filter(|o| pick(&o.msg)).count()).sum::<usize>()
    };
    let sim = count(&mut ap, &mut v, 0.0, 10.0, &|m| matches!(m, MavMessage::SIM_STATE(_)));
    assert_eq!(sim, 100, "SIM_STATE at 10 Hz of sensor time");
    let hb = count(&mut ap, &mut v, 10.0, 10.0, &|m| matches!(m, MavMessage::HEARTBEAT(_)));
    assert_eq!(hb, 10);
    // SET_MESSAGE_INTERVAL: ATTITUDE at 50 Hz.
    let out = ap.handle(now(20.0), &cmd(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [30.0, 20_000.0, 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_ACCEPTED);
    let att = count(&mut ap, &mut v, 20.0, 2.0, &|m| matches!(m, MavMessage::ATTITUDE(_)));
    assert_eq!(att, 100);
    // REQUEST_MESSAGE HOME_POSITION (refused until home is set: the EKF has settled) and
    // AVAILABLE_MODES (all 10).
    let out = ap.handle(now(22.0), &cmd(MavCmd::MAV_CMD_REQUEST_MESSAGE, [242.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_FAILED);
    assert!(!out.iter().any(|o| matches!(&o.msg, MavMessage::HOME_POSITION(_))));
    assert_eq!(count(&mut ap, &mut v, 22.0, 2.0, &|m| matches!(m, MavMessage::HOME_POSITION(_))), 0, "not streamed before home is set");
    v.st.home_set = true;
    let out = ap.handle(now(24.0), &cmd(MavCmd::MAV_CMD_REQUEST_MESSAGE, [242.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert!(out.iter().any(|o| matches!(&o.msg, MavMessage::HOME_POSITION(h) if h.latitude == 473977420)));
    assert_eq!(count(&mut ap, &mut v, 24.0, 2.0, &|m| matches!(m, MavMessage::HOME_POSITION(_))), 2, "1 Hz once set");
    let out = ap.handle(now(26.0), &cmd(MavCmd::MAV_CMD_REQUEST_MESSAGE, [435.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(out.iter().filter(|o| matches!(&o.msg, MavMessage::AVAILABLE_MODES(_))).count(), 10);
    let out = ap.handle(now(26.0), &cmd(MavCmd::MAV_CMD_REQUEST_MESSAGE, [9999.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_UNSUPPORTED);
}

#[test]
fn gcs_link_loss_only_in_the_air_with_fake_clock() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    let gcs_hb = frame(MavMessage::HEARTBEAT(HEARTBEAT_DATA { mavtype: MavType::MAV_TYPE_GCS, ..Default::default() }));
    ap.handle(now(0.0), &gcs_hb, &mut v);
    ap.tick(now(10.0), &mut v);
    assert!(!v.commands.iter().any(|c| matches!(c, CoreCommand::GcsLink { .. })), "on the ground: nothing");
    v.st.armed = true;
    v.st.landed = LandedState::InAir;
    ap.handle(now(10.0), &gcs_hb, &mut v);
    ap.tick(now(14.9), &mut v);
    assert!(!v.commands.iter().any(|c| matches!(c, CoreCommand::GcsLink { .. })), "FS_GCS_TIMEOUT is 5 s");
    ap.tick(now(15.1), &mut v);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::GcsLink { connected: false })));
    ap.handle(now(16.0), &gcs_hb, &mut v);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::GcsLink { connected: true })));
}

#[test]
fn events_become_mission_messages_and_params_apply() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    v.events = vec![CoreEvent::ItemReached(3), CoreEvent::StatusText { severity: 4, text: "x".repeat(70) }];
    let out = ap.tick(now(0.0), &mut v);
    assert!(out.iter().any(|o| matches!(&o.msg, MavMessage::MISSION_ITEM_REACHED(r) if r.seq == 3)));
    assert_eq!(out.iter().filter(|o| matches!(&o.msg, MavMessage::STATUSTEXT(t) if t.id != 0)).count(), 2, "chunked");
    let set = frame(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: 3.0,
        target_system: 1,
        target_component: 1,
        param_id: akrod::wire::char_array("FS_GCS_ACTION"),
        param_type: MavParamType::MAV_PARAM_TYPE_INT32,
    }));
    ap.handle(now(0.0), &set, &mut v);
    assert!(ap.params_dirty);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::SetGcsLossAction(akro_core::GcsLossAction::Land))));
    // TIMESYNC request answered with our clock.
    let out = ap.handle(now(1.5), &frame(MavMessage::TIMESYNC(TIMESYNC_DATA { tc1: 0, ts1: 77, target_system: 1, target_component: 1 })), &mut v);
    assert!(out.iter().any(|o| matches!(&o.msg, MavMessage::TIMESYNC(t) if t.ts1 == 77 && t.tc1 == 1_500_000_000)));
}

#[test]
fn fence_settings_reach_the_core_and_do_fence_enable() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    // First tick: the FENCE_* settings, the (empty) fence and rally points go to the core once.
    ap.tick(now(0.0), &mut v);
    let fence_cmds = |v: &Fake| v.commands.iter().filter(|c| matches!(c, CoreCommand::SetFenceConfig(_) | CoreCommand::SetFence(_) | CoreCommand::SetRallyPoints(_))).count();
    assert_eq!(fence_cmds(&v), 3);
    ap.tick(now(0.02), &mut v);
    assert_eq!(fence_cmds(&v), 3, "not again without a change");
    // Nothing present (FENCE_TYPE 0 in the core's status): enabling fails, as in ArduPilot.
    let out = ap.handle(now(0.1), &cmd(MavCmd::MAV_CMD_DO_FENCE_ENABLE, [1.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_FAILED);
    v.st.fence.present = akro_core::geofence::fence_type::ALT_MAX;
    let out = ap.handle(now(0.2), &cmd(MavCmd::MAV_CMD_DO_FENCE_ENABLE, [2.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_DENIED, "2 (floor only) is not implemented");
    let out = ap.handle(now(0.3), &cmd(MavCmd::MAV_CMD_DO_FENCE_ENABLE, [1.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_ACCEPTED);
    assert_eq!(ap.params.values.fence_enable, 1.0);
    assert!(ap.params_dirty, "persisted like a PARAM_SET");
    assert!(matches!(v.commands.last(), Some(CoreCommand::SetFenceConfig(c)) if c.enabled));
    // FENCE_STATUS is built only while enabled (the core's status says so).
    v.st.fence.enabled = true;
    v.st.fence.breaches = akro_core::geofence::breach::ALT_MAX;
    let out = ap.handle(now(0.4), &cmd(MavCmd::MAV_CMD_REQUEST_MESSAGE, [162.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    assert!(out.iter().any(|o| matches!(&o.msg, MavMessage::FENCE_STATUS(f) if f.breach_status == 1)), "{out:?}");
    let out = ap.handle(now(0.5), &cmd(MavCmd::MAV_CMD_REQUEST_MESSAGE, [1.0, 0., 0., 0., 0., 0., 0.]), &mut v);
    let s = out.iter().find_map(|o| match &o.msg {
        MavMessage::SYS_STATUS(s) => Some(s.clone()),
        _ => None,
    });
    let s = s.expect("SYS_STATUS");
    let g = MavSysStatusSensor::MAV_SYS_STATUS_GEOFENCE;
    assert!(s.onboard_control_sensors_present.contains(g) && s.onboard_control_sensors_enabled.contains(g));
    assert!(!s.onboard_control_sensors_health.contains(g), "breached: not healthy");
}

#[test]
fn mission_item_with_current_2_is_a_guided_target() {
    // MAVProxy `guided LAT LON ALT`: MISSION_ITEM_INT current = 2, not an upload. GUIDED: a
    // reposition with no yaw (NaN: face the target), MISSION_ACK ACCEPTED; otherwise ERROR + text.
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    let target = |current: u8, command: MavCmd, frame_: MavFrame| {
        frame(MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            target_system: 1,
            target_component: 1,
            seq: 0,
            frame: frame_,
            command,
            current,
            autocontinue: 0,
            x: 473_980_000,
            y: 85_460_000,
            z: 15.0,
            ..Default::default()
        }))
    };
    let mission_acks = |out: &[akrod::autopilot::Out]| -> Vec<MavMissionResult> {
        out.iter().filter_map(|r| if let MavMessage::MISSION_ACK(a) = &r.msg { Some(a.mavtype) } else { None }).collect()
    };
    let texts = |out: &[akrod::autopilot::Out]| out.iter().filter(|r| matches!(r.msg, MavMessage::STATUSTEXT(_))).count();
    let rel = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
    // Not in GUIDED: refused, nothing commanded.
    let out = ap.handle(now(0.0), &target(2, MavCmd::MAV_CMD_NAV_WAYPOINT, rel), &mut v);
    assert_eq!(mission_acks(&out), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert!(texts(&out) > 0);
    assert!(!v.commands.iter().any(|c| matches!(c, CoreCommand::Reposition { .. })));
    v.st.mode = FlightMode::Guided;
    let out = ap.handle(now(0.0), &target(2, MavCmd::MAV_CMD_NAV_WAYPOINT, rel), &mut v);
    assert_eq!(mission_acks(&out), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
    assert!(v.commands.iter().any(|c| matches!(c, CoreCommand::Reposition { pos_ned_m, yaw_rad } if *pos_ned_m == [10.0, 20.0, -30.0] && yaw_rad.is_nan())), "{:?}", v.commands);
    // A local frame or another command: ERROR naming why.
    for (c, f) in [(MavCmd::MAV_CMD_NAV_WAYPOINT, MavFrame::MAV_FRAME_LOCAL_NED), (MavCmd::MAV_CMD_NAV_LAND, rel)] {
        let out = ap.handle(now(0.0), &target(2, c, f), &mut v);
        assert_eq!(mission_acks(&out), vec![MavMissionResult::MAV_MISSION_ERROR]);
        assert!(texts(&out) > 0);
    }
    // current = 0 without an upload: the mission protocol's answer (an error ACK), no reposition.
    let n = v.commands.len();
    let out = ap.handle(now(0.0), &target(0, MavCmd::MAV_CMD_NAV_WAYPOINT, rel), &mut v);
    assert_eq!(mission_acks(&out), vec![MavMissionResult::MAV_MISSION_ERROR]);
    assert_eq!(v.commands.len(), n);
}

/// What two links got from `ticks` control steps of 20 ms from `t0` [s]: per link, per message id.
fn per_link_counts(ap: &mut Autopilot, v: &mut Fake, t0: f64, ticks: u32) -> std::collections::HashMap<(usize, u32), u32> {
    use mavlink::Message;
    let mut c = std::collections::HashMap::new();
    for k in 0..ticks {
        // Whole µs (a float clock would land a step 1 µs before its slot now and then).
        let broadcast = ap.tick(common::clock_at_us((t0 * 1e6) as u64 + k as u64 * 20_000), v);
        assert!(
            !broadcast.iter().any(|o| matches!(o.msg, MavMessage::ATTITUDE(_) | MavMessage::GLOBAL_POSITION_INT(_))),
            "with links registered, streams go per link"
        );
        for (l, m) in ap.take_link_out() {
            *c.entry((l, m.message_id())).or_default() += 1;
        }
    }
    c
}

fn text_of(out: &[akrod::autopilot::Out]) -> String {
    out.iter()
        .filter_map(|o| match &o.msg {
            MavMessage::STATUSTEXT(t) => Some(akrod::wire::from_char_array(&t.text)),
            _ => None,
        })
        .collect::<Vec<_>>()
        .join(" | ")
}

#[test]
fn streams_are_per_link_and_heartbeat_cannot_be_silenced() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::new();
    ap.add_link(0);
    ap.add_link(1);
    ap.set_max_stream_hz(50.0);
    let interval = |msgid: f32, us: f32| cmd(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [msgid, us, 0., 0., 0., 0., 0.]);
    // HEARTBEAT: off, 1 µs, 2 s are refused with the reason; the default (0) and 1 Hz accepted.
    for us in [-1.0, 1.0, 2e6] {
        let out = ap.handle_on(0, now(0.0), &interval(0.0, us), &mut v);
        assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_DENIED, "{us}");
        assert!(text_of(&out).contains("HEARTBEAT is always sent at 1 Hz"), "{}", text_of(&out));
    }
    for us in [0.0, 1e6] {
        assert_eq!(acks(&ap.handle_on(0, now(0.0), &interval(0.0, us), &mut v))[0].1, MavResult::MAV_RESULT_ACCEPTED);
    }
    // Intervals below −1 are invalid (MAVLink), on any message.
    let out = ap.handle_on(0, now(0.0), &interval(30.0, -5.0), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_DENIED);
    assert!(text_of(&out).contains("invalid"), "{}", text_of(&out));
    // Link 0 turns ATTITUDE off and stops every REQUEST_DATA_STREAM group; link 1 asks for
    // GLOBAL_POSITION_INT every µs: clamped to the control rate (said so), accepted.
    assert_eq!(acks(&ap.handle_on(0, now(0.0), &interval(30.0, -1.0), &mut v))[0].1, MavResult::MAV_RESULT_ACCEPTED);
    let stop_all = frame(MavMessage::REQUEST_DATA_STREAM(REQUEST_DATA_STREAM_DATA { req_message_rate: 0, target_system: 1, target_component: 1, req_stream_id: MavDataStream::MAV_DATA_STREAM_ALL, start_stop: 0 }));
    ap.handle_on(0, now(0.0), &stop_all, &mut v);
    let out = ap.handle_on(1, now(0.0), &interval(33.0, 1.0), &mut v);
    assert_eq!(acks(&out)[0].1, MavResult::MAV_RESULT_ACCEPTED);
    assert!(text_of(&out).contains("clamped to 20000 us"), "{}", text_of(&out));
    // 10 s of 50 Hz steps.
    let c = per_link_counts(&mut ap, &mut v, 0.0, 500);
    let n = |l: usize, id: u32| c.get(&(l, id)).copied().unwrap_or(0);
    assert_eq!((n(0, 0), n(1, 0)), (10, 10), "HEARTBEAT 1 Hz on both links");
    assert_eq!((n(0, 30), n(1, 30)), (0, 100), "ATTITUDE off on link 0 only (SR_ATTITUDE 10 Hz on link 1)");
    assert_eq!((n(0, 33), n(1, 33)), (0, 500), "GLOBAL_POSITION_INT: stopped on 0, 50 Hz on 1");
    assert_eq!(n(0, 1), 0, "SYS_STATUS stopped with the rest on link 0");
    assert_eq!(n(1, 1), 20, "SYS_STATUS at SR_EXT_STAT 2 Hz on link 1");
    // An SR_* change is the new default of every link (as setting SRn_* in ArduPilot).
    ap.handle_on(1, now(10.0), &common::param_set("SR_EXT_STAT", 5.0), &mut v);
    let c = per_link_counts(&mut ap, &mut v, 10.0, 500);
    assert_eq!((c.get(&(0, 1)).copied(), c.get(&(1, 1)).copied()), (Some(50), Some(50)));
}
