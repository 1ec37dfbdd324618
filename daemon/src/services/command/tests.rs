//! The command service with a scripted vehicle, a recording host and a fake clock: every command
//! it accepts and every refusal, with its MAV_RESULT, its text and what reached the core.

use super::*;
use crate::decode::ItemWire;
use crate::services::mission::MissionRefusal;
use akro_core::{CoreEvent, CoreStatus, NavState, Refusal};
use akro_frames::{SensorFrame, TruthState};
use akro_traj::results::command::TEMPORARILY_REJECTED;
use mavlink::dialects::common::{MavCmd, SYSTEM_TIME_DATA};

const GCS: Peer = (255, 190);
const HOME_ALT_M: f64 = 488.0;

/// The vehicle: records what reaches the core; refuses what `refuse` names (by the command's
/// Debug name) with `Refusal::TemporarilyRejected`.
struct FakeVehicle {
    st: CoreStatus,
    got: Vec<String>,
    refuse: Option<&'static str>,
}

impl FakeVehicle {
    fn new() -> Self {
        let mut st = CoreStatus { nav: NavState { att_valid: true, pos_h_valid: true, pos_v_valid: true, ..Default::default() }, ..CoreStatus::default() };
        st.home.alt_msl_m = HOME_ALT_M;
        st.mode = FlightMode::Stabilize;
        FakeVehicle { st, got: Vec::new(), refuse: None }
    }
}

impl Vehicle for FakeVehicle {
    fn kind(&self) -> crate::vehicle::VehicleKind {
        crate::vehicle::VehicleKind::Simulated
    }
    fn status(&self) -> CoreStatus {
        self.st.clone()
    }
    fn command(&mut self, cmd: CoreCommand) -> Result<(), CommandError> {
        let d = format!("{cmd:?}");
        if self.refuse.is_some_and(|r| d.starts_with(r)) {
            return Err(CommandError::new(Refusal::TemporarilyRejected, format!("{d}: not now")));
        }
        if let CoreCommand::SetMode(m) = cmd {
            self.st.mode = m;
        }
        self.got.push(d);
        Ok(())
    }
    fn take_events(&mut self) -> Vec<CoreEvent> {
        Vec::new()
    }
    fn load_mission(&mut self, _items: &[ItemWire]) -> Result<(), MissionRefusal> {
        Ok(())
    }
    /// 1e-5° of latitude north = 1.11 m; longitude likewise east (good enough near home).
    fn to_ned(&self, lat: f64, lon: f64, alt: f64) -> Option<[f64; 3]> {
        Some([(lat - 47.0) * 111_000.0, (lon - 8.0) * 111_000.0, HOME_ALT_M - alt])
    }
    fn truth(&self) -> Option<TruthState> {
        None
    }
    fn last_sensors(&self) -> Option<SensorFrame> {
        None
    }
}

/// The host: records each call; answers as scripted.
#[derive(Default)]
struct FakeHost {
    calls: Vec<String>,
    values: ParamValues,
    refuse_mode: Option<String>,
    px4_mode: Option<FlightMode>,
    interval: Option<Result<IntervalChange, String>>,
    home_set: bool,
}

impl CommandHost for FakeHost {
    fn set_mode<V: Vehicle>(&mut self, req: Result<ModeRequest, String>, _v: &mut V) -> Result<(), String> {
        self.calls.push(format!("set_mode {req:?}"));
        let _ = req?;
        self.refuse_mode.clone().map_or(Ok(()), Err)
    }
    fn px4_sub0_mode(&self, _now: Clock, _from: Peer, custom: f32, sub: f32) -> Option<FlightMode> {
        self.px4_mode.filter(|_| sub == 0.0 && (custom == 6.0 || custom == 3.0))
    }
    fn reposition<V: Vehicle>(&mut self, pos_ned_m: [f64; 3], yaw_rad: f64, _v: &mut V) -> Result<(), String> {
        self.calls.push(format!("reposition {:.0} {:.0} {:.0} yaw {yaw_rad:.3}", pos_ned_m[0], pos_ned_m[1], pos_ned_m[2]));
        Ok(())
    }
    fn set_fence_enable(&mut self, on: bool) -> Result<FenceConfig, String> {
        self.calls.push(format!("fence_enable {on}"));
        Ok(FenceConfig { enabled: on, ..FenceConfig::default() })
    }
    fn mission_started(&mut self) {
        self.calls.push("mission_started".into());
    }
    fn values(&self) -> &ParamValues {
        &self.values
    }
    fn set_message_interval(&mut self, msgid: u32, interval_us: f32) -> Result<IntervalChange, String> {
        self.calls.push(format!("interval {msgid} {interval_us}"));
        self.interval.clone().unwrap_or(Ok(IntervalChange::Set))
    }
    /// SYSTEM_TIME carries the clock it was asked at (the fake clock passes through).
    fn one_shot<V: Vehicle>(&mut self, now: Clock, msgid: u32, _p2: f32, _v: &mut V) -> Vec<MavMessage> {
        match msgid {
            2 => vec![MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA { time_unix_usec: now.unix_us, time_boot_ms: (now.boot_us / 1000) as u32 })],
            _ => Vec::new(),
        }
    }
    fn autopilot_version(&self) -> MavMessage {
        MavMessage::AUTOPILOT_VERSION(Default::default())
    }
    fn home_position<V: Vehicle>(&self, _v: &V) -> Option<MavMessage> {
        self.home_set.then(|| MavMessage::HOME_POSITION(Default::default()))
    }
}

/// The fake clock: 12.5 s after boot.
fn now() -> Clock {
    Clock { boot_us: 12_500_000, wall_us: 12_600_000, unix_us: 1_700_000_012_500_000 }
}

fn ctx() -> DoorContext {
    DoorContext { home_alt_msl_m: HOME_ALT_M, pos_ned_m: [0.0, 0.0, -20.0], yaw_rad: 0.0, max_alt_m: 120.0, max_dist_m: 2000.0 }
}

fn long(cmd: MavCmd, p: [f32; 7]) -> CommandWire {
    CommandWire { command: cmd as u16, params: p, is_int: false, xy_int: [0, 0], frame: 0, target_system: 1, target_component: 1, confirmation: 0 }
}

/// COMMAND_INT: p5/p6 the integers ×1e7, `frame`.
fn int(cmd: MavCmd, frame: u8, p: [f32; 4], lat_e7: i32, lon_e7: i32, z: f32) -> CommandWire {
    CommandWire { command: cmd as u16, params: [p[0], p[1], p[2], p[3], lat_e7 as f32, lon_e7 as f32, z], is_int: true, xy_int: [lat_e7, lon_e7], frame, target_system: 1, target_component: 1, confirmation: 0 }
}

struct Run {
    a: Answer,
    core: Vec<String>,
    host: Vec<String>,
}

fn run_with(c: &CommandWire, host: &mut FakeHost, v: &mut FakeVehicle) -> Run {
    let a = handle(now(), GCS, c, &ctx(), host, v);
    Run { a, core: std::mem::take(&mut v.got), host: std::mem::take(&mut host.calls) }
}

fn run(c: &CommandWire) -> Run {
    run_with(c, &mut FakeHost::default(), &mut FakeVehicle::new())
}

fn accepted(r: &Run) {
    assert_eq!((r.a.result, r.a.reason.as_str()), (ACCEPTED, ""), "core {:?} host {:?}", r.core, r.host);
}

fn refused(r: &Run, code: u8, says: &str) {
    assert_eq!(r.a.result, code, "{:?}", r.a);
    assert!(r.a.reason.contains(says), "reason {:?} should say {says:?}", r.a.reason);
}

const P0: [f32; 7] = [0.0; 7];

#[test]
fn arm_disarm_and_force_disarm() {
    let r = run(&long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    accepted(&r);
    assert_eq!(r.core, ["Arm"]);
    let r = run(&long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, P0));
    assert_eq!(r.core, ["Disarm"]);
    // Only ArduPilot's magic number forces a disarm (in the air).
    let r = run(&long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.core, ["ForceDisarm"]);
    let r = run(&long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 21195.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.core, ["Disarm"]);
    let r = run(&long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    refused(&r, DENIED, "p1 0.5 is neither 0 nor 1");
    assert!(r.core.is_empty());
    // The core's refusal keeps its kind: TEMPORARILY_REJECTED, with the core's reason.
    let mut v = FakeVehicle::new();
    v.refuse = Some("Arm");
    let r = run_with(&long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut FakeHost::default(), &mut v);
    refused(&r, TEMPORARILY_REJECTED, "Arm: not now");
}

#[test]
fn takeoff_altitude_readings_and_refusals() {
    let alt = |c: &CommandWire| {
        let r = run(c);
        accepted(&r);
        assert_eq!(r.core[0], "SetMode(Guided)", "GUIDED first");
        r.core[1].clone()
    };
    let mut p = P0;
    p[6] = 25.0;
    assert_eq!(alt(&long(MavCmd::MAV_CMD_NAV_TAKEOFF, p)), "Takeoff { alt_m: 25.0 }", "above home (ArduCopter)");
    p[6] = f32::NAN;
    assert_eq!(alt(&long(MavCmd::MAV_CMD_NAV_TAKEOFF, p)), "Takeoff { alt_m: 10.0 }", "none: the default");
    p[6] = 498.0;
    assert_eq!(alt(&long(MavCmd::MAV_CMD_NAV_TAKEOFF, p)), "Takeoff { alt_m: 10.0 }", "near home's elevation: above MSL (PX4/MAVSDK)");
    assert_eq!(alt(&int(MavCmd::MAV_CMD_NAV_TAKEOFF, 0, [0.0; 4], 0, 0, 500.0)), "Takeoff { alt_m: 12.0 }", "COMMAND_INT GLOBAL: above MSL");
    assert_eq!(alt(&int(MavCmd::MAV_CMD_NAV_TAKEOFF, 3, [0.0; 4], 0, 0, 15.0)), "Takeoff { alt_m: 15.0 }", "GLOBAL_RELATIVE_ALT: above home");
    let r = run(&int(MavCmd::MAV_CMD_NAV_TAKEOFF, 0, [0.0; 4], 0, 0, 480.0));
    refused(&r, DENIED, "not above home");
    assert!(r.core.is_empty(), "a refused takeoff changes no mode: {:?}", r.core);
    // Already in GUIDED: no mode command.
    let mut v = FakeVehicle::new();
    v.st.mode = FlightMode::Guided;
    p[6] = 25.0;
    let r = run_with(&long(MavCmd::MAV_CMD_NAV_TAKEOFF, p), &mut FakeHost::default(), &mut v);
    assert_eq!(r.core, ["Takeoff { alt_m: 25.0 }"]);
}

#[test]
fn land_and_rtl_pass_core_refusals_on() {
    let r = run(&long(MavCmd::MAV_CMD_NAV_LAND, P0));
    accepted(&r);
    assert_eq!(r.core, ["Land"]);
    let r = run(&long(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, P0));
    assert_eq!(r.core, ["Rtl"]);
    let mut v = FakeVehicle::new();
    v.refuse = Some("Rtl");
    refused(&run_with(&long(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, P0), &mut FakeHost::default(), &mut v), TEMPORARILY_REJECTED, "not now");
}

#[test]
fn mode_commands_go_to_the_host() {
    // ArduCopter custom mode 4 = GUIDED.
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    accepted(&r);
    assert_eq!(r.host, ["set_mode Ok(Mode(Guided))"]);
    // PX4's 6/0 from a sender streaming setpoints: what the host reads from its streams.
    let mut host = FakeHost { px4_mode: Some(FlightMode::Guided), ..Default::default() };
    let r = run_with(&long(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut host, &mut FakeVehicle::new());
    assert_eq!(r.host, ["set_mode Ok(Mode(Guided))"]);
    // Without that context 6 is ArduCopter's RTL.
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.host, ["set_mode Ok(Mode(Rtl))"]);
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_MODE, [0.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    refused(&r, DENIED, "CUSTOM_MODE_ENABLED");
    let mut host = FakeHost { refuse_mode: Some("mode GUIDED: not armable".into()), ..Default::default() };
    refused(&run_with(&long(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut host, &mut FakeVehicle::new()), DENIED, "not armable");
    // DO_SET_STANDARD_MODE: 8 = TAKEOFF, 6 = MISSION; 3 is not one akro has.
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_STANDARD_MODE, [8.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.host, ["set_mode Ok(Takeoff)"]);
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_STANDARD_MODE, [6.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.host, ["set_mode Ok(Mode(Auto))"]);
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_STANDARD_MODE, [3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.a.result, DENIED, "{:?}", r.a);
    assert!(!r.a.reason.is_empty());
}

#[test]
fn mission_start_and_current_item() {
    let r = run(&long(MavCmd::MAV_CMD_MISSION_START, P0));
    accepted(&r);
    assert_eq!((r.core.as_slice(), r.host.as_slice()), (&["MissionStart { first_item: 0 }".to_string()][..], &["mission_started".to_string()][..]));
    let r = run(&long(MavCmd::MAV_CMD_MISSION_START, [3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.core, ["MissionStart { first_item: 3 }"]);
    // A refused start does not tell the host the mission runs.
    let mut v = FakeVehicle::new();
    v.refuse = Some("MissionStart");
    let r = run_with(&long(MavCmd::MAV_CMD_MISSION_START, P0), &mut FakeHost::default(), &mut v);
    refused(&r, TEMPORARILY_REJECTED, "not now");
    assert!(r.host.is_empty());
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(r.core, ["SetMissionCurrent(2)"]);
    for bad in [1.5, -1.0] {
        refused(&run(&long(MavCmd::MAV_CMD_DO_SET_MISSION_CURRENT, [bad, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])), DENIED, "is not an item");
    }
}

#[test]
fn change_speed() {
    let r = run(&long(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, 5.0, -1.0, 0.0, 0.0, 0.0, 0.0]));
    accepted(&r);
    assert_eq!(r.core, ["ChangeSpeed { speed_m_s: 5.0 }"]);
    for bad in [0.0, -2.0] {
        refused(&run(&long(MavCmd::MAV_CMD_DO_CHANGE_SPEED, [1.0, bad, -1.0, 0.0, 0.0, 0.0, 0.0])), DENIED, "change speed");
    }
}

#[test]
fn reposition_resolved_by_the_door() {
    // 47.0001°, 8.0002°, 30 m above home (GLOBAL_RELATIVE_ALT_INT), yaw 90°.
    let c = int(MavCmd::MAV_CMD_DO_REPOSITION, 6, [-1.0, 0.0, 0.0, 90.0], 470_001_000, 80_002_000, 30.0);
    let r = run(&c);
    accepted(&r);
    assert_eq!(r.host, ["reposition 11 22 -30 yaw 1.571"]);
    assert!(r.core.is_empty(), "no mode change without the flag: {:?}", r.core);
    // MAV_DO_REPOSITION_FLAGS_CHANGE_MODE: GUIDED first.
    let c = int(MavCmd::MAV_CMD_DO_REPOSITION, 6, [-1.0, 1.0, 0.0, 90.0], 470_001_000, 80_002_000, 30.0);
    assert_eq!(run(&c).core, ["SetMode(Guided)"]);
    // The door names the field; nothing reaches the core or the host.
    let c = int(MavCmd::MAV_CMD_DO_REPOSITION, 6, [-1.0, 1.0, 0.0, 90.0], 900_000_001, 80_002_000, 30.0);
    let r = run(&c);
    refused(&r, DENIED, "latitude");
    assert!(r.core.is_empty() && r.host.is_empty(), "{:?} {:?}", r.core, r.host);
    // Beyond LIM_DIST_MAX (2 km): 0.1° north is 11 km.
    let c = int(MavCmd::MAV_CMD_DO_REPOSITION, 6, [-1.0, 0.0, 0.0, 0.0], 471_000_000, 80_000_000, 30.0);
    refused(&run(&c), DENIED, "LIM_DIST_MAX");
}

#[test]
fn fence_enable() {
    let mut v = FakeVehicle::new();
    let r = run_with(&long(MavCmd::MAV_CMD_DO_FENCE_ENABLE, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut FakeHost::default(), &mut v);
    refused(&r, FAILED, "no fence present");
    assert!(r.host.is_empty(), "FENCE_ENABLE unchanged");
    v.st.fence.present = 1;
    let r = run_with(&long(MavCmd::MAV_CMD_DO_FENCE_ENABLE, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut FakeHost::default(), &mut v);
    accepted(&r);
    assert_eq!(r.host, ["fence_enable true"]);
    assert!(r.core[0].starts_with("SetFenceConfig(FenceConfig { enabled: true"), "{:?}", r.core);
    let r = run_with(&long(MavCmd::MAV_CMD_DO_FENCE_ENABLE, P0), &mut FakeHost::default(), &mut v);
    assert_eq!(r.host, ["fence_enable false"]);
    let r = run_with(&long(MavCmd::MAV_CMD_DO_FENCE_ENABLE, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut FakeHost::default(), &mut v);
    refused(&r, DENIED, "p1 2 is neither 0 nor 1");
}

#[test]
fn orbit_yaw_behaviours_centre_and_refusals() {
    let orbit = |c: &CommandWire| {
        let r = run(c);
        accepted(&r);
        r.core[0].clone()
    };
    // Radius 30 m, 3 m/s, yaw behaviour 0 (front to the centre → nose in, heading mode 1), one
    // turn (2π), the centre here (NaN), altitude unchanged.
    let n = f32::NAN;
    let s = orbit(&long(MavCmd::MAV_CMD_DO_ORBIT, [30.0, 3.0, 0.0, std::f32::consts::TAU, n, n, n]));
    assert!(s.contains("radius_m: 30.0") && s.contains("speed_m_s: 3.0") && s.contains("heading_mode: 1") && s.contains("center_ned_m: [NaN, NaN, NaN]"), "{s}");
    assert!(s.contains("turns: 1.0"), "{s}");
    // Defaults: radius 20 m, 100 turns; yaw 1 → constant heading (3).
    let s = orbit(&long(MavCmd::MAV_CMD_DO_ORBIT, [n, 2.0, 1.0, 0.0, n, n, n]));
    assert!(s.contains("radius_m: 20.0") && s.contains("turns: 100.0") && s.contains("heading_mode: 3"), "{s}");
    // A centre (COMMAND_INT), altitude above MSL (as PX4 reads it): 508 m MSL = 20 m up.
    let s = orbit(&int(MavCmd::MAV_CMD_DO_ORBIT, 6, [25.0, 2.0, 3.0, 0.0], 470_001_000, 80_002_000, 508.0));
    assert!(s.contains("center_ned_m: [11.1") && s.contains("-20.0]") && s.contains("heading_mode: 0"), "{s}");
    refused(&run(&long(MavCmd::MAV_CMD_DO_ORBIT, [30.0, 3.0, 4.0, 0.0, n, n, n])), DENIED, "yaw behaviour 4 not supported");
}

#[test]
fn identification_sweep_command() {
    let r = run(&long(MavCmd::MAV_CMD_USER_1, P0));
    accepted(&r);
    assert_eq!(r.core, ["StopIdent"]);
    refused(&run(&long(MavCmd::MAV_CMD_USER_1, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])), DENIED, "neither 1 (start) nor 0 (stop)");
}

#[test]
fn message_intervals_on_the_link_it_came_on() {
    let r = run(&long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [33.0, 100_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    accepted(&r);
    assert_eq!(r.host, ["interval 33 100000"]);
    let mut host = FakeHost { interval: Some(Ok(IntervalChange::Clamped(20_000))), ..Default::default() };
    let r = run_with(&long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [33.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut host, &mut FakeVehicle::new());
    accepted(&r);
    assert_eq!(r.a.notes, ["message 33: interval 1 us clamped to 20000 us (the control rate)"]);
    let mut host = FakeHost { interval: Some(Err("HEARTBEAT stays at 1 Hz".into())), ..Default::default() };
    refused(&run_with(&long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut host, &mut FakeVehicle::new()), DENIED, "HEARTBEAT stays at 1 Hz");
    let mut host = FakeHost { interval: Some(Err("unknown".into())), ..Default::default() };
    refused(&run_with(&long(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [-3.0, 1000.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut host, &mut FakeVehicle::new()), DENIED, "message -3 cannot be streamed");
}

#[test]
fn requested_messages_carry_the_clock_and_unknown_ones_are_refused() {
    let r = run(&long(MavCmd::MAV_CMD_REQUEST_MESSAGE, [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    accepted(&r);
    match r.a.replies.as_slice() {
        [MavMessage::SYSTEM_TIME(t)] => assert_eq!((t.time_unix_usec, t.time_boot_ms), (now().unix_us, 12_500)),
        other => panic!("{other:?}"),
    }
    refused(&run(&long(MavCmd::MAV_CMD_REQUEST_MESSAGE, [242.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])), FAILED, HOME_NOT_SET);
    refused(&run(&long(MavCmd::MAV_CMD_REQUEST_MESSAGE, [9999.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])), UNSUPPORTED, "message 9999 cannot be requested");
    #[allow(deprecated)]
    let caps = long(MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let r = run(&caps);
    accepted(&r);
    assert!(matches!(r.a.replies.as_slice(), [MavMessage::AUTOPILOT_VERSION(_)]));
    #[allow(deprecated)]
    let home = long(MavCmd::MAV_CMD_GET_HOME_POSITION, P0);
    refused(&run(&home), FAILED, HOME_NOT_SET);
    let mut host = FakeHost { home_set: true, ..Default::default() };
    let r = run_with(&home, &mut host, &mut FakeVehicle::new());
    accepted(&r);
    assert!(matches!(r.a.replies.as_slice(), [MavMessage::HOME_POSITION(_)]));
}

#[test]
fn unknown_and_unhandled_commands() {
    // Not in MAVLink's common set: answered raw, UNSUPPORTED, without a text.
    let c = CommandWire { command: 12_345, ..long(MavCmd::MAV_CMD_NAV_LAND, P0) };
    let r = run(&c);
    assert!(r.a.unknown_id && r.a.result == UNSUPPORTED && r.a.reason.is_empty(), "{:?}", r.a);
    // Known but not ours (DO_SET_SERVO): UNSUPPORTED, nothing reaches the core.
    let r = run(&long(MavCmd::MAV_CMD_DO_SET_SERVO, [5.0, 1500.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert!(!r.a.unknown_id && r.a.result == UNSUPPORTED && r.core.is_empty(), "{:?}", r.a);
}

#[test]
fn the_door_refuses_before_anything_acts() {
    // A non-finite altitude in a takeoff: the door's text names the command and field.
    let mut p = P0;
    p[6] = f32::INFINITY;
    let r = run(&long(MavCmd::MAV_CMD_NAV_TAKEOFF, p));
    refused(&r, DENIED, "NAV_TAKEOFF");
    assert!(r.core.is_empty() && r.host.is_empty());
    // A terrain frame is refused (akro has no terrain data).
    let r = run(&int(MavCmd::MAV_CMD_DO_REPOSITION, 10, [-1.0, 0.0, 0.0, 0.0], 470_001_000, 80_002_000, 30.0));
    refused(&r, DENIED, "terrain");
}
