//! Daemon-side link with a fake clock: rejection and counting, silence, reconnection, missing
//! replies, GPS association.

use akro_frames::{ActuatorCmd, GpsFix, SensorFrame};
use akro_hil::codec::encode_sensor;
use akro_hil::mavlink::dialects::common::MavMessage;
use akro_hil::{BoardEvent, BoardLinkConfig, FrameEncoder, HilBoardLink, Rejected, StreamParser};

const DT: u64 = 20_000;

fn frame(t: u64) -> SensorFrame {
    let mut f = SensorFrame { time_us: t, ..Default::default() };
    f.imu.accel_b_m_s2 = [0.01, -0.02, -9.81];
    f
}

struct Plant {
    enc: FrameEncoder,
}

impl Plant {
    fn new(sysid: u8) -> Self {
        Self { enc: FrameEncoder::new(sysid, 1) }
    }
    fn sensor(&mut self, f: &SensorFrame, reset: bool) -> Vec<u8> {
        let m = encode_sensor(f, reset).unwrap();
        let mut out = Vec::new();
        if let Some(g) = m.gps {
            self.enc.encode_into(&MavMessage::HIL_GPS(g), &mut out);
        }
        self.enc.encode_into(&MavMessage::HIL_SENSOR(m.sensor), &mut out);
        out
    }
    fn gps(&mut self, g: &GpsFix) -> Vec<u8> {
        self.enc.encode(&MavMessage::HIL_GPS(akro_hil::codec::encode_gps(g).unwrap()))
    }
}

fn frames(ev: &[BoardEvent]) -> Vec<SensorFrame> {
    ev.iter().filter_map(|e| if let BoardEvent::Frame(f) = e { Some(*f) } else { None }).collect()
}

fn has(ev: &[BoardEvent], p: impl Fn(&BoardEvent) -> bool) -> bool {
    ev.iter().any(p)
}

#[test]
fn out_of_order_duplicate_nan_and_foreign_frames_are_rejected_and_counted() {
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut plant = Plant::new(1);
    let mut stranger = Plant::new(42);
    let mut accepted = Vec::new();
    let mut now = 0;
    for k in 1..=10u64 {
        now += DT;
        accepted.extend(frames(&link.on_bytes(now, &plant.sensor(&frame(k * DT), k == 1))));
    }
    // Duplicate of frame 10, out of order frame 5, NaN gyro, wrong system id.
    let ev = link.on_bytes(now, &plant.sensor(&frame(10 * DT), false));
    assert!(has(&ev, |e| *e == BoardEvent::Rejected(Rejected::Duplicate { time_us: 10 * DT })));
    let ev = link.on_bytes(now, &plant.sensor(&frame(5 * DT), false));
    assert!(has(&ev, |e| *e == BoardEvent::Rejected(Rejected::OutOfOrder { time_us: 5 * DT, last_us: 10 * DT })));
    let mut d = encode_sensor(&frame(11 * DT), false).unwrap().sensor;
    d.ygyro = f32::NAN;
    let ev = link.on_bytes(now, &plant.enc.encode(&MavMessage::HIL_SENSOR(d)));
    assert!(has(&ev, |e| matches!(e, BoardEvent::Rejected(Rejected::Invalid(_)))));
    let ev = link.on_bytes(now, &stranger.sensor(&frame(11 * DT), false));
    assert!(has(&ev, |e| *e == BoardEvent::Rejected(Rejected::WrongSystem { sysid: 42 })));
    // Garbage and a corrupted frame on the line.
    let mut bad = plant.sensor(&frame(11 * DT), false);
    bad[20] ^= 0xFF;
    assert!(frames(&link.on_bytes(now, &[0xFD, 0x00, 0x13, 0x37])).is_empty());
    assert!(frames(&link.on_bytes(now, &bad)).is_empty());
    // None of them reached the core; the stream continues with frame 11.
    accepted.extend(frames(&link.on_bytes(now + DT, &plant.sensor(&frame(11 * DT), false))));
    let times: Vec<u64> = accepted.iter().map(|f| f.time_us).collect();
    assert_eq!(times, (1..=11).map(|k| k * DT).collect::<Vec<_>>());
    let s = link.stats();
    assert_eq!((s.duplicates, s.out_of_order, s.invalid, s.wrong_sysid), (1, 1, 1, 1));
    assert_eq!((s.frames_received, s.frames_accepted), (15, 11));
    assert!(link.parser_stats().bad_crc >= 1);
    // SYS_STATUS: 4 rejected + at least one CRC error; 4 of 15 frames dropped = 2666 c%.
    assert!(link.errors_comm() >= 5);
    assert_eq!(link.drop_rate_comm(), 2666);
}

#[test]
fn unlocked_sysid_locks_onto_the_first_plant() {
    let mut link = HilBoardLink::new(BoardLinkConfig { plant_sysid: None, ..Default::default() });
    let (mut a, mut b) = (Plant::new(7), Plant::new(8));
    assert_eq!(frames(&link.on_bytes(0, &a.sensor(&frame(DT), true))).len(), 1);
    let ev = link.on_bytes(0, &b.sensor(&frame(2 * DT), false));
    assert!(has(&ev, |e| *e == BoardEvent::Rejected(Rejected::WrongSystem { sysid: 8 })));
}

#[test]
fn silence_is_detected_within_0_2_s_and_reconnection_restores_the_link() {
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut plant = Plant::new(1);
    let mut now = 1_000;
    let mut t = 0;
    let mut lost_at = None;
    // 1 s of frames at 50 Hz with polls every 5 ms, then silence.
    while now < 3_000_000 {
        if now < 1_000_000 && now % DT == 1_000 {
            t += DT;
            let ev = link.on_bytes(now, &plant.sensor(&frame(t), t == DT));
            assert_eq!(frames(&ev).len(), 1);
        }
        for e in link.poll(now) {
            if let BoardEvent::LinkLost { silent_us } = e {
                assert!(lost_at.is_none(), "reported once");
                assert!(silent_us > 100_000);
                lost_at = Some(now);
            }
        }
        if now < 1_000_000 {
            assert!(lost_at.is_none(), "no false alarm while frames flow");
        }
        now += 5_000;
    }
    let last_rx = 981_000;
    let lost_at = lost_at.expect("silence detected");
    assert!(lost_at > last_rx + 100_000 && lost_at <= last_rx + 200_000, "lost at {lost_at}");
    assert!(!link.is_connected());
    // The plant comes back (same session: its time continues).
    let ev = link.on_bytes(now, &plant.sensor(&frame(t + DT), false));
    assert!(has(&ev, |e| matches!(e, BoardEvent::LinkRestored { silent_us } if *silent_us == now - last_rx)));
    assert_eq!(frames(&ev).len(), 1);
    assert!(link.is_connected());
    assert_eq!((link.stats().link_losses, link.stats().reconnects), (1, 1));
}

#[test]
fn a_restarted_plant_starts_a_new_session() {
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut plant = Plant::new(1);
    for k in 1..=50 {
        link.on_bytes(k * DT, &plant.sensor(&frame(k * DT), k == 1));
    }
    // Restarted with the RESET flag: time starts over and is accepted.
    let ev = link.on_bytes(51 * DT, &plant.sensor(&frame(DT), true));
    assert!(has(&ev, |e| *e == BoardEvent::PlantReset));
    assert_eq!(frames(&ev)[0].time_us, DT);
    // Without RESET, a restarted timeline is accepted only after a link loss.
    let ev = link.on_bytes(52 * DT, &plant.sensor(&frame(DT / 2), false));
    assert!(has(&ev, |e| matches!(e, BoardEvent::Rejected(Rejected::OutOfOrder { .. }))));
    link.poll(52 * DT + 150_000);
    let ev = link.on_bytes(52 * DT + 150_000, &plant.sensor(&frame(DT / 2), false));
    assert!(has(&ev, |e| *e == BoardEvent::PlantReset));
    assert!(has(&ev, |e| matches!(e, BoardEvent::LinkRestored { .. })));
    assert_eq!(frames(&ev).len(), 1);
    assert_eq!(link.stats().plant_resets, 3);
}

#[test]
fn missing_actuator_reply_is_detected_in_lockstep() {
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut plant = Plant::new(1);
    assert!(link.reply(0, &ActuatorCmd::default(), false).is_err(), "nothing to answer yet");
    link.on_bytes(0, &plant.sensor(&frame(DT), true));
    let bytes = link.reply(1_000, &ActuatorCmd { d_col: 0.35, ..Default::default() }, true).unwrap();
    // The reply names the frame it answers and carries lockstep + armed.
    let msgs = StreamParser::new().push(&bytes);
    let MavMessage::HIL_ACTUATOR_CONTROLS(d) = &msgs[0].1 else { panic!() };
    assert_eq!((d.time_usec, d.flags.bits(), d.controls[2]), (DT, 1, 0.35));
    assert_eq!(link.stats().max_reply_delay_us, 1_000);
    assert!(link.poll(60_000).iter().all(|e| !matches!(e, BoardEvent::ReplyMissing { .. })));
    // Frame 2 left unanswered for more than 50 ms.
    link.on_bytes(100_000, &plant.sensor(&frame(2 * DT), false));
    assert!(link.poll(140_000).iter().all(|e| !matches!(e, BoardEvent::ReplyMissing { .. })));
    let ev = link.poll(151_000);
    assert!(has(&ev, |e| *e == BoardEvent::ReplyMissing { frame_time_us: 2 * DT, waited_us: 51_000 }));
    assert!(link.poll(160_000).iter().all(|e| !matches!(e, BoardEvent::ReplyMissing { .. })), "once");
    assert_eq!(link.stats().replies_missing, 1);
}

#[test]
fn a_repeated_frame_gets_the_same_reply_again_without_reaching_the_core() {
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut plant = Plant::new(1);
    link.on_bytes(0, &plant.sensor(&frame(DT), true));
    let reply = link.reply(0, &ActuatorCmd { d_lat: 0.1, ..Default::default() }, false).unwrap();
    let ev = link.on_bytes(500_000, &plant.sensor(&frame(DT), false));
    assert!(frames(&ev).is_empty());
    assert!(has(&ev, |e| *e == BoardEvent::Send(reply.clone())));
    assert_eq!(link.stats().replies_repeated, 1);
}

#[test]
fn gps_rides_with_the_frame_of_its_bundle_whichever_side_it_arrives() {
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut plant = Plant::new(1);
    let fix = |t| GpsFix { time_us: t, fix_type: 3, lat_e7: 473_977_420, lon_e7: 85_455_940, alt_mm: 488_000, ..Default::default() };
    link.on_bytes(DT, &plant.sensor(&frame(DT), true));
    // Before its frame (the sim-plant order): the fix valid at 0 delivered with frame 2.
    link.on_bytes(2 * DT, &plant.gps(&fix(0)));
    let f = frames(&link.on_bytes(2 * DT, &plant.sensor(&frame(2 * DT), false)));
    assert_eq!(f[0].gps, Some(fix(0)));
    // After its frame (a board sending SENSOR then GPS): it goes with the next frame.
    let f = frames(&link.on_bytes(3 * DT, &plant.sensor(&frame(3 * DT), false)));
    assert_eq!(f[0].gps, None);
    link.on_bytes(3 * DT, &plant.gps(&fix(3 * DT)));
    let f = frames(&link.on_bytes(4 * DT, &plant.sensor(&frame(4 * DT), false)));
    assert_eq!(f[0].gps, Some(fix(3 * DT)));
    // A fix newer than the next frame waits for a frame at least as new.
    link.on_bytes(4 * DT, &plant.gps(&fix(6 * DT)));
    assert_eq!(frames(&link.on_bytes(5 * DT, &plant.sensor(&frame(5 * DT), false)))[0].gps, None);
    assert_eq!(frames(&link.on_bytes(6 * DT, &plant.sensor(&frame(6 * DT), false)))[0].gps, Some(fix(6 * DT)));
    // Repeated and older fixes are rejected.
    link.on_bytes(7 * DT, &plant.gps(&fix(6 * DT)));
    let ev = link.on_bytes(7 * DT, &plant.sensor(&frame(7 * DT), false));
    assert!(has(&ev, |e| *e == BoardEvent::Rejected(Rejected::Duplicate { time_us: 6 * DT })));
    assert_eq!(frames(&ev)[0].gps, None);
    assert_eq!((link.stats().gps_accepted, link.stats().gps_rejected), (3, 1));
}

#[test]
fn heartbeat_once_per_second() {
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut n = 0;
    for k in 0..=300 {
        n += link.poll(k * 10_000).iter().filter(|e| matches!(e, BoardEvent::Send(_))).count();
    }
    assert_eq!(n, 4); // t = 0, 1, 2, 3 s
}
