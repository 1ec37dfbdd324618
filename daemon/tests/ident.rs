//! AKRO_IDENT (MAV_CMD_USER_1) and the identification log through the `Autopilot` services, with
//! a scripted fake vehicle and a fake clock: the command becomes the core's `StartIdent` from the
//! ID_* parameters and its overrides, refusals are acknowledged with a reason, the sweep events
//! become STATUSTEXT, and the recorded ticks go to the tlog only.

use akro_core::{
    ChirpConfig, CommandError, CoreCommand, CoreEvent, CoreStatus, FlightMode, IdentChannel, IdentStatus, LandedState, NavState, Refusal,
};
use akro_frames::{ActuatorCmd, ImuSample, SensorFrame, TruthState};
use akrod::autopilot::Autopilot;
use akrod::decode::ItemWire;
use akrod::services::mission::MissionRefusal;
use akrod::services::params::ParamStore;
use akrod::vehicle::{TickSample, Vehicle, VehicleKind};
use mavlink::dialects::common::*;

use super::common;
use common::{clock_at as now, cmd, param_set};

fn status(time_us: u64) -> CoreStatus {
    CoreStatus {
        time_us,
        mode: FlightMode::Loiter,
        armed: true,
        landed: LandedState::InAir,
        nav: NavState { att_valid: true, pos_h_valid: true, pos_v_valid: true, q_eb: [1.0, 0.0, 0.0, 0.0], pos_ned_m: [1.0, 2.0, -20.0], ..Default::default() },
        actuators: ActuatorCmd { d_lat: 0.01, d_lon: -0.02, d_col: 0.35, d_yaw: 0.04, motor: None },
        ..CoreStatus::default()
    }
}

#[derive(Default)]
struct Fake {
    commands: Vec<CoreCommand>,
    refuse: Option<CommandError>,
    events: Vec<CoreEvent>,
    ticks: Vec<TickSample>,
    log_all: Option<bool>,
}

impl Vehicle for Fake {
    fn kind(&self) -> VehicleKind {
        VehicleKind::Simulated
    }
    fn status(&self) -> CoreStatus {
        status(0)
    }
    fn command(&mut self, c: CoreCommand) -> Result<(), CommandError> {
        self.commands.push(c);
        self.refuse.clone().map_or(Ok(()), Err)
    }
    fn take_events(&mut self) -> Vec<CoreEvent> {
        std::mem::take(&mut self.events)
    }
    fn load_mission(&mut self, _items: &[ItemWire]) -> Result<(), MissionRefusal> {
        Ok(())
    }
    fn to_ned(&self, _lat: f64, _lon: f64, _alt: f64) -> Option<[f64; 3]> {
        None
    }
    fn truth(&self) -> Option<TruthState> {
        None
    }
    fn last_sensors(&self) -> Option<SensorFrame> {
        None
    }
    fn set_tick_log(&mut self, all: bool) {
        self.log_all = Some(all);
    }
    fn take_tick_log(&mut self) -> Vec<TickSample> {
        std::mem::take(&mut self.ticks)
    }
}


fn ack_and_texts(out: &[akrod::autopilot::Out]) -> (Option<MavResult>, Vec<String>) {
    let mut ack = None;
    let mut texts = vec![];
    for o in out {
        match &o.msg {
            MavMessage::COMMAND_ACK(a) => {
                assert_eq!(a.command, MavCmd::MAV_CMD_USER_1);
                ack = Some(a.result);
            }
            MavMessage::STATUSTEXT(t) => texts.push(akrod::wire::from_char_array(&t.text)),
            _ => {}
        }
    }
    (ack, texts)
}

fn ident(p: [f32; 7]) -> akrod::wire::RawFrame {
    cmd(MavCmd::MAV_CMD_USER_1, p)
}

#[test]
fn akro_ident_starts_the_sweep_from_the_parameters_and_overrides() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::default();
    ap.handle(now(0.0), &param_set("ID_T1", 4.0), &mut v);
    ap.handle(now(0.0), &param_set("ID_AXIS", 2.0), &mut v);
    let (ack, _) = ack_and_texts(&ap.handle(now(0.1), &ident([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut v));
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    let want = ChirpConfig { channel: IdentChannel::Lon, amplitude: 0.05f32 as f64, omega0_rad_s: 2.0, omega1_rad_s: 60.0, t1_s: 4.0 };
    assert!(matches!(v.commands.last(), Some(CoreCommand::StartIdent(c)) if *c == want), "{:?}", v.commands.last());
    // Overrides: channel 4, amplitude 0.1.
    ap.handle(now(0.2), &ident([1.0, 4.0, 0.1, 0.0, 0.0, 0.0, 0.0]), &mut v);
    assert!(matches!(v.commands.last(), Some(CoreCommand::StartIdent(c)) if c.channel == IdentChannel::Yaw && c.amplitude == 0.1f32 as f64));
    // Stop.
    let (ack, _) = ack_and_texts(&ap.handle(now(0.3), &ident([0.0; 7]), &mut v));
    assert_eq!(ack, Some(MavResult::MAV_RESULT_ACCEPTED));
    assert!(matches!(v.commands.last(), Some(CoreCommand::StopIdent)));
}

#[test]
fn refusals_are_acknowledged_with_the_reason() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::default();
    let n = v.commands.len();
    for (p, what) in [([2.0, 0.0, 0.0], "param1 2"), ([1.0, 5.0, 0.0], "axis 5"), ([1.0, 0.0, -0.1], "amplitude -0.1")] {
        let (ack, texts) = ack_and_texts(&ap.handle(now(0.0), &ident([p[0], p[1], p[2], 0.0, 0.0, 0.0, 0.0]), &mut v));
        assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED), "{what}");
        assert!(texts.iter().any(|t| t.contains(what)), "{what}: {texts:?}");
    }
    assert_eq!(v.commands.len(), n, "malformed commands never reach the core");
    v.refuse = Some(CommandError::new(Refusal::Failed, "identification: amplitude 0.5 is outside (0, 0.3]"));
    let (ack, texts) = ack_and_texts(&ap.handle(now(0.1), &ident([1.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0]), &mut v));
    assert_eq!(ack, Some(MavResult::MAV_RESULT_FAILED));
    assert!(texts[0].contains("amplitude 0.5"), "{texts:?}");
    v.refuse = Some(CommandError::new(Refusal::Denied, "identification refused: on the ground"));
    let (ack, texts) = ack_and_texts(&ap.handle(now(0.2), &ident([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]), &mut v));
    assert_eq!(ack, Some(MavResult::MAV_RESULT_DENIED));
    assert_eq!(texts, vec!["identification refused: on the ground"]);
}

#[test]
fn sweep_events_become_statustext_and_ticks_go_to_the_tlog_only() {
    let mut ap = Autopilot::new(1, ParamStore::new());
    let mut v = Fake::default();
    let c = ChirpConfig { channel: IdentChannel::Col, amplitude: 0.05, omega0_rad_s: 2.0, omega1_rad_s: 60.0, t1_s: 30.0 };
    v.events = vec![
        CoreEvent::IdentStarted(c),
        CoreEvent::IdentFinished { channel: IdentChannel::Col },
        CoreEvent::IdentAborted { channel: IdentChannel::Lat, reason: "disarmed".into() },
    ];
    for k in 0..3u64 {
        let mut st = status(1_000_000 + 20_000 * k);
        st.ident = Some(IdentStatus { channel: IdentChannel::Col, delta_u: 0.01 * k as f64, elapsed_s: 0.02 * k as f64, duration_s: 60.0 });
        let frame = SensorFrame { time_us: st.time_us, imu: ImuSample { accel_b_m_s2: [0.1, 0.2, -9.8], gyro_b_rad_s: [0.01, 0.02, 0.03] }, ..Default::default() };
        v.ticks.push(TickSample { frame, status: st });
    }
    let out = ap.tick(now(1.0), &mut v);
    let (_, texts) = ack_and_texts(&out);
    assert!(texts.contains(&"ident: start d_col A 0.050 w 2.0-60.0 t1 30.0".to_string()), "{texts:?}");
    assert!(texts.contains(&"ident: done d_col".to_string()));
    assert!(texts.contains(&"ident: aborted d_lat: disarmed".to_string()));
    assert_eq!(v.log_all, Some(false), "LOG_IDENT = 0 by default");
    assert!(!out.iter().any(|o| matches!(o.msg, MavMessage::ACTUATOR_CONTROL_TARGET(_) | MavMessage::HIGHRES_IMU(_))), "tlog only");
    let log = ap.take_tlog_only();
    assert_eq!(log.len(), 12, "4 records per tick");
    let act: Vec<&ACTUATOR_CONTROL_TARGET_DATA> = log.iter().filter_map(|m| if let MavMessage::ACTUATOR_CONTROL_TARGET(a) = m { Some(a) } else { None }).collect();
    assert_eq!(act.len(), 3);
    for (k, a) in act.iter().enumerate() {
        assert_eq!(a.time_usec, 1_000_000 + 20_000 * k as u64);
        assert_eq!(a.group_mlx, 0);
        assert_eq!(a.controls, [0.01, -0.02, 0.35, 0.04, (0.01 * k as f64) as f32, 3.0, 0.0, 0.0]);
    }
    let imu: Vec<&HIGHRES_IMU_DATA> = log.iter().filter_map(|m| if let MavMessage::HIGHRES_IMU(a) = m { Some(a) } else { None }).collect();
    assert_eq!((imu[1].time_usec, imu[1].zacc, imu[1].ygyro), (1_020_000, -9.8, 0.02));
    let lp: Vec<&LOCAL_POSITION_NED_DATA> = log.iter().filter_map(|m| if let MavMessage::LOCAL_POSITION_NED(a) = m { Some(a) } else { None }).collect();
    assert_eq!((lp[2].time_boot_ms, lp[2].z), (1040, -20.0));
    assert!(ap.take_tlog_only().is_empty());
    // LOG_IDENT = 1 asks the vehicle for every tick.
    ap.handle(now(1.1), &param_set("LOG_IDENT", 1.0), &mut v);
    ap.tick(now(1.2), &mut v);
    assert_eq!(v.log_all, Some(true));
}
