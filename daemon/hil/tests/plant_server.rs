//! Plant-side link with a fake clock: lockstep waiting, pacing, re-sending, free-running gaps,
//! and a closed loop against the board link through bytes.

use akro_frames::{ActuatorCmd, SensorFrame};
use akro_hil::codec::encode_actuators;
use akro_hil::mavlink::dialects::common::MavMessage;
use akro_hil::{ActuatorFlags, BoardEvent, BoardLinkConfig, FrameEncoder, HilBoardLink, HilPlantServer, PlantAction, PlantMode, PlantServerConfig};

const DT: u64 = 20_000;

fn reply(enc: &mut FrameEncoder, t: u64, d_col: f32) -> Vec<u8> {
    let d = encode_actuators(t, &ActuatorCmd { d_col, ..Default::default() }, ActuatorFlags { armed: true, lockstep: true }).unwrap();
    enc.encode(&MavMessage::HIL_ACTUATOR_CONTROLS(d))
}

/// Poll until something other than a heartbeat comes out.
fn next(s: &mut HilPlantServer, now: u64) -> PlantAction {
    loop {
        match s.poll(now) {
            PlantAction::Send(b) if StreamParser::new().push(&b).iter().all(|(_, m)| matches!(m, MavMessage::HEARTBEAT(_))) => continue,
            a => return a,
        }
    }
}
use akro_hil::StreamParser;

fn frame(t: u64) -> SensorFrame {
    SensorFrame { time_us: t, ..Default::default() }
}

#[test]
fn lockstep_waits_for_the_reply_to_the_current_frame() {
    let mut s = HilPlantServer::new(PlantServerConfig { speedup: 0.0, ..Default::default() }).unwrap();
    let mut d = FrameEncoder::new(1, 1);
    assert_eq!(next(&mut s, 0), PlantAction::Step { cmd: ActuatorCmd::POWER_UP, gap: false });
    let first = s.frame_bytes(0, &frame(DT), None).unwrap();
    assert!(matches!(next(&mut s, 1_000), PlantAction::Wait { .. }));
    // Replies to another frame do not release the step.
    s.on_bytes(1_000, &reply(&mut d, 0, 0.5));
    s.on_bytes(1_000, &reply(&mut d, 2 * DT, 0.5));
    assert!(matches!(next(&mut s, 1_000), PlantAction::Wait { .. }));
    // A NaN command for the right frame is refused as well.
    let mut nan = encode_actuators(DT, &ActuatorCmd::default(), ActuatorFlags::default()).unwrap();
    nan.controls[1] = f32::NAN;
    s.on_bytes(1_500, &d.encode(&MavMessage::HIL_ACTUATOR_CONTROLS(nan)));
    assert!(matches!(next(&mut s, 1_500), PlantAction::Wait { .. }));
    s.on_bytes(2_000, &[0x00, 0xFD, 0x07]); // garbage
    s.on_bytes(2_000, &reply(&mut d, DT, 0.35));
    assert_eq!(next(&mut s, 2_000), PlantAction::Step { cmd: ActuatorCmd { d_col: 0.35, ..Default::default() }, gap: false });
    assert!(matches!(next(&mut s, 2_000), PlantAction::Wait { .. }), "one step per reply");
    s.frame_bytes(2_000, &frame(2 * DT), None).unwrap();
    // Repeated reply to frame 1 is stale now.
    s.on_bytes(3_000, &reply(&mut d, DT, 0.9));
    assert!(matches!(next(&mut s, 3_000), PlantAction::Wait { .. }));
    let st = *s.stats();
    assert_eq!((st.replies_accepted, st.replies_stale, st.replies_rejected), (1, 2, 2));
    assert_eq!(s.take_latencies_us(), vec![2_000]);
    // The first frame carried RESET.
    let msgs = StreamParser::new().push(&first);
    let MavMessage::HIL_SENSOR(h) = &msgs[0].1 else { panic!() };
    assert_ne!(h.fields_updated.bits() & 0x8000_0000, 0);
}

#[test]
fn lockstep_resends_a_frame_whose_reply_is_lost_and_on_reconnect() {
    let mut s = HilPlantServer::new(PlantServerConfig { speedup: 0.0, ..Default::default() }).unwrap();
    next(&mut s, 0);
    let bytes = s.frame_bytes(0, &frame(DT), None).unwrap();
    assert_eq!(next(&mut s, 499_999), PlantAction::Wait { until_us: 500_000 });
    assert_eq!(next(&mut s, 500_000), PlantAction::Send(bytes.clone()));
    assert_eq!(next(&mut s, 600_000), PlantAction::Wait { until_us: 1_000_000 });
    s.on_connect(700_000);
    assert_eq!(next(&mut s, 700_000), PlantAction::Send(bytes));
    assert_eq!(s.stats().resends, 2);
}

#[test]
fn lockstep_paced_at_speedup() {
    let mut s = HilPlantServer::new(PlantServerConfig { speedup: 2.0, ..Default::default() }).unwrap();
    let mut d = FrameEncoder::new(1, 1);
    next(&mut s, 0);
    s.frame_bytes(0, &frame(DT), None).unwrap();
    s.on_bytes(100, &reply(&mut d, DT, 0.0));
    // 2× real time: the next step is due 10 ms of wall time after the previous one.
    assert_eq!(next(&mut s, 100), PlantAction::Wait { until_us: 10_000 });
    assert!(matches!(next(&mut s, 10_000), PlantAction::Step { .. }));
}

#[test]
fn free_run_steps_at_real_time_holding_the_last_command_and_flags_gaps() {
    let mut s = HilPlantServer::new(PlantServerConfig { mode: PlantMode::FreeRun, ..Default::default() }).unwrap();
    let mut d = FrameEncoder::new(1, 1);
    let mut steps = Vec::new();
    for k in 0..=10u64 {
        let now = k * DT;
        if k == 2 || k == 3 || k == 7 {
            s.on_bytes(now, &reply(&mut d, (k) * DT, k as f32 / 10.0));
        }
        loop {
            match next(&mut s, now) {
                PlantAction::Step { cmd, gap } => {
                    steps.push((now, cmd.d_col, gap));
                    s.frame_bytes(now, &frame((k + 1) * DT), None).unwrap();
                }
                PlantAction::Send(_) => {}
                PlantAction::Wait { .. } => break,
            }
        }
    }
    // Steps at 0, 20, …, 200 ms; commands from replies 2, 3 (held) and 7.
    assert_eq!(steps.len(), 11);
    assert!(steps.iter().enumerate().all(|(k, s)| s.0 == k as u64 * DT));
    let cols: Vec<f32> = steps.iter().map(|s| s.1).collect();
    assert_eq!(cols, vec![0.0, 0.0, 0.2, 0.3, 0.3, 0.3, 0.3, 0.7, 0.7, 0.7, 0.7]);
    let gaps: Vec<bool> = steps.iter().map(|s| s.2).collect();
    assert_eq!(gaps, vec![false, true, false, false, true, true, true, false, true, true, true]);
    assert_eq!(s.stats().gaps, 7);
}

#[test]
fn closed_loop_against_the_board_link_through_bytes() {
    let mut s = HilPlantServer::new(PlantServerConfig { speedup: 0.0, ..Default::default() }).unwrap();
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut now = 0u64;
    let mut sim_t = 0u64;
    let mut to_daemon: Vec<u8> = Vec::new();
    let mut cmds_applied = Vec::new();
    for _ in 0..2_000 {
        now += 50;
        loop {
            match s.poll(now) {
                PlantAction::Send(b) => to_daemon.extend(b),
                PlantAction::Step { cmd, .. } => {
                    cmds_applied.push(cmd.d_col);
                    sim_t += DT;
                    to_daemon.extend(s.frame_bytes(now, &frame(sim_t), None).unwrap());
                }
                PlantAction::Wait { .. } => break,
            }
        }
        for e in link.on_bytes(now, &std::mem::take(&mut to_daemon)) {
            if let BoardEvent::Frame(f) = e {
                // The "core": collective from the frame time.
                let c = (f.time_us / DT % 10) as f32 / 10.0;
                let b = link.reply(now, &ActuatorCmd { d_col: c, ..Default::default() }, true).unwrap();
                s.on_bytes(now, &b);
            }
        }
    }
    assert!(cmds_applied.len() > 1_900);
    for (k, c) in cmds_applied.iter().enumerate().skip(1) {
        assert_eq!(*c, (k % 10) as f32 / 10.0, "step {k} uses the reply to frame {k}");
    }
    assert_eq!(link.stats().frames_accepted, s.stats().frames_sent);
    assert_eq!(s.stats().replies_stale + s.stats().replies_rejected + s.stats().resends, 0);
}
