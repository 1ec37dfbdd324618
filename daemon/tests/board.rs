//! `--board` without sockets: the plant side (`sim_plant::Plant` + `akro_hil::HilPlantServer`,
//! what the `sim-plant` binary runs) and the daemon side (`BoardDriver` + an external
//! `Helicopter`) exchange bytes in memory, in lockstep, with an injected wall clock.

use akro_core::{CoreCommand, CoreConfig, CoreEvent, FailsafeKind, LandedState};
use akro_frames::SensorFrame;
use akro_hil::mavlink::dialects::common::{HilSensorUpdatedFlags, MavMessage, HIL_SENSOR_DATA};
use akro_hil::{BoardLinkConfig, FrameEncoder, HilPlantServer, PlantAction, PlantServerConfig};
use akrod::board::{BoardDriver, BoardOutput};
use akrod::sim::Helicopter;
use akrod::vehicle::Vehicle;
use sim_plant::{Plant, SimConfig};

const SEED: u64 = 5;
const DT_S: f64 = 0.02;

fn controllers() -> akro_core::ControllerSet {
    akro_core::ControllerSet::from_toml_str(akro_core::ControllerSet::SHIPPED_50HZ).unwrap()
}

fn embedded() -> Helicopter {
    Helicopter::new(CoreConfig::default(), &akro_params::HeliParams::akroheli(), controllers(), SEED).unwrap()
}

fn external() -> Helicopter {
    Helicopter::new_external(CoreConfig::default(), &akro_params::HeliParams::akroheli(), controllers()).unwrap()
}

/// The plant process, in memory.
struct PlantSide {
    plant: Plant,
    server: HilPlantServer,
}

impl PlantSide {
    fn new(own_sysid: u8) -> Self {
        let cfg = CoreConfig::default();
        let sim_cfg = SimConfig {
            seed: SEED,
            home: cfg.home,
            ..SimConfig::default()
        };
        let plant = Plant::new(&akro_params::HeliParams::akroheli(), sim_cfg).unwrap();
        let server = HilPlantServer::new(PlantServerConfig { speedup: 0.0, own_sysid, ..Default::default() }).unwrap();
        Self { plant, server }
    }

    /// Bytes the plant sends now (heartbeat or the next frame); None: waiting for a reply.
    fn next_bytes(&mut self, now_us: u64) -> Option<Vec<u8>> {
        match self.server.poll(now_us) {
            PlantAction::Step { cmd, .. } => {
                let frame = self.plant.step(&cmd, DT_S).unwrap();
                Some(self.server.frame_bytes(now_us, &frame, Some(&self.plant.truth())).unwrap())
            }
            PlantAction::Send(b) => Some(b),
            PlantAction::Wait { .. } => None,
        }
    }
}

/// Runs plant and daemon until `frames` core steps happened (1 ms of wall time per exchange);
/// returns the outputs seen.
fn exchange(p: &mut PlantSide, d: &mut BoardDriver, v: &mut Helicopter, now_us: &mut u64, frames: u32) -> Vec<BoardOutput> {
    let mut outs = Vec::new();
    let mut steps = 0;
    let mut idle = 0;
    while steps < frames {
        *now_us += 1000;
        match p.next_bytes(*now_us) {
            Some(b) => {
                idle = 0;
                let o = d.on_bytes(*now_us, &b, v);
                steps += o.steps;
                for r in &o.to_plant {
                    p.server.on_bytes(*now_us, r);
                }
                outs.push(o);
            }
            None => {
                idle += 1;
                assert!(idle < 10, "lockstep stalled after {steps} frames");
            }
        }
        outs.push(d.poll(*now_us, v));
    }
    outs
}

fn texts(outs: &[BoardOutput]) -> Vec<String> {
    outs.iter().flat_map(|o| o.texts.iter().map(|t| t.1.clone())).collect()
}

#[test]
fn hil_flight_is_bit_exact_with_the_embedded_plant() {
    let mut emb = embedded();
    let mut ext = external();
    let mut p = PlantSide::new(1);
    let mut d = BoardDriver::new(BoardLinkConfig::default());
    let mut now = 0;
    // 15 s on the ground (the EKF fuses 10 GPS fixes), then arm and climb to 5 m for 20 s: both vehicles get the same
    // commands after the same frames.
    for phase in 0..2 {
        let n = if phase == 0 { 750 } else { 1000 };
        for _ in 0..n {
            emb.step().unwrap();
        }
        let outs = exchange(&mut p, &mut d, &mut ext, &mut now, n);
        assert!(texts(&outs).is_empty(), "{:?}", texts(&outs));
        let (a, b) = (emb.last_sensors().unwrap(), ext.last_sensors().unwrap());
        assert_eq!(a, b, "sensor frames differ after phase {phase}");
        assert_eq!(emb.status(), ext.status(), "core status differs after phase {phase}");
        if phase == 0 {
            for v in [&mut emb, &mut ext] {
                v.command(CoreCommand::Arm).expect("arm");
                v.command(CoreCommand::Takeoff { alt_m: 5.0 }).expect("takeoff");
            }
        }
    }
    let st = ext.status();
    assert!(st.armed && st.landed == LandedState::InAir, "{st:?}");
    assert!((-st.nav.pos_ned_m[2] - 5.0).abs() < 1.0, "altitude {}", -st.nav.pos_ned_m[2]);
    assert_eq!(ext.time_us(), 35_000_000);
    // SIM_STATE source: the plant's truth, within the HIL_STATE_QUATERNION units (mm, cm/s).
    let (te, tx) = (emb.truth().unwrap(), ext.truth().unwrap());
    for i in 0..3 {
        assert!((te.pos_ned_m[i] - tx.pos_ned_m[i]).abs() < 0.01, "truth pos {i}");
    }
    let s = d.link().stats();
    assert_eq!((s.frames_accepted, s.replies_sent, s.duplicates, s.invalid), (1750, 1750, 0, 0));
    assert_eq!(d.comm_status(), (0, 0));
    // The replies carry the armed flag.
    assert!(p.server.armed());
}

#[test]
fn rejected_frames_never_reach_the_core() {
    let mut ext = external();
    let mut p = PlantSide::new(1);
    let mut d = BoardDriver::new(BoardLinkConfig::default());
    let mut now = 0;
    exchange(&mut p, &mut d, &mut ext, &mut now, 10);
    let before: SensorFrame = ext.last_sensors().unwrap();
    let status = ext.status();
    // Duplicate of the last frame (the plant lost our reply): no step, the reply is repeated.
    let mut enc = FrameEncoder::new(1, 1);
    let mut dup = HIL_SENSOR_DATA { time_usec: before.time_us, fields_updated: HilSensorUpdatedFlags::from_bits_truncate(0x3F), ..Default::default() };
    dup.zacc = -9.8;
    let o = d.on_bytes(now, &enc.encode(&MavMessage::HIL_SENSOR(dup.clone())), &mut ext);
    assert_eq!(o.steps, 0);
    assert_eq!(o.to_plant.len(), 1, "stored reply re-sent");
    // Older, NaN, partial group, wrong system: all rejected, counted.
    let mut old = dup.clone();
    old.time_usec -= 20_000;
    let mut nan = dup.clone();
    nan.time_usec += 20_000;
    nan.xgyro = f32::NAN;
    let mut foreign = dup.clone();
    foreign.time_usec += 20_000;
    let mut enc7 = FrameEncoder::new(7, 1);
    for bytes in [enc.encode(&MavMessage::HIL_SENSOR(old)), enc.encode(&MavMessage::HIL_SENSOR(nan)), enc7.encode(&MavMessage::HIL_SENSOR(foreign))] {
        let o = d.on_bytes(now, &bytes, &mut ext);
        assert_eq!((o.steps, o.to_plant.len()), (0, 0));
    }
    assert_eq!(ext.last_sensors().unwrap(), before);
    assert_eq!(ext.status(), status);
    let s = d.link().stats();
    assert_eq!((s.duplicates, s.out_of_order, s.invalid, s.wrong_sysid), (1, 1, 1, 1));
    let (drop, errors) = d.comm_status();
    assert_eq!(errors, 4);
    assert_eq!(drop, 4 * 10_000 / 14, "4 of 14 received frames dropped");
    // Its part of the all-links SYS_STATUS counts: 14 received, 4 errors: 4 / 18 = 22.22 %.
    let c = d.comm_counts();
    assert_eq!((c.frames, c.corrupt), (14, 4));
    assert_eq!(akrod::link::sys_status_comm(c), (2222, 4));
    // The plant goes on as if nothing happened.
    exchange(&mut p, &mut d, &mut ext, &mut now, 5);
    assert_eq!(ext.time_us(), 15 * 20_000);
}

#[test]
fn silence_is_a_failsafe_and_the_clock_keeps_running() {
    let mut ext = external();
    let mut p = PlantSide::new(1);
    let mut d = BoardDriver::new(BoardLinkConfig::default());
    let mut now = 0;
    exchange(&mut p, &mut d, &mut ext, &mut now, 50);
    assert!(d.connected());
    let boot_at_loss = d.boot_us(&ext, now);
    assert_eq!(boot_at_loss, 1_000_000);
    // 100 ms is still fine, 101 ms is a loss, reported once.
    assert!(d.poll(now + 100_000, &mut ext).texts.is_empty());
    let lost = d.poll(now + 101_000, &mut ext);
    assert_eq!(lost.texts.len(), 1);
    assert!(lost.texts[0].1.starts_with("failsafe: plant link lost"), "{:?}", lost.texts);
    // The core is told: failsafe flag, pre-arm refuses, the event goes out as STATUSTEXT.
    let st = ext.status();
    assert!(st.failsafe.plant_link);
    assert!(st.prearm.checks.iter().any(|c| c.name == "plant_link" && !c.ok && c.reason == "plant link lost (no sensor frames)"), "{:?}", st.prearm);
    assert!(ext.take_events().contains(&CoreEvent::FailsafeTriggered(FailsafeKind::PlantLink)));
    assert!(d.poll(now + 500_000, &mut ext).texts.is_empty());
    assert!(!d.connected());
    // Telemetry time goes on on wall time (heartbeats), monotonic.
    let b1 = d.boot_us(&ext, now + 600_000);
    let b2 = d.boot_us(&ext, now + 1_600_000);
    assert!(b1 > boot_at_loss && b2 - b1 == 1_000_000, "{boot_at_loss} {b1} {b2}");
    // The plant comes back (it continued: same session): restored, flying on.
    now += 1_700_000;
    let outs = exchange(&mut p, &mut d, &mut ext, &mut now, 5);
    let t = texts(&outs);
    assert!(t.iter().any(|t| t.starts_with("plant link restored")), "{t:?}");
    assert!(!ext.status().failsafe.plant_link);
    assert!(ext.take_events().contains(&CoreEvent::FailsafeCleared(FailsafeKind::PlantLink)));
    assert!(d.connected());
    assert_eq!(ext.time_us(), 55 * 20_000);
    assert!(d.boot_us(&ext, now) >= b2, "clock never goes back");
    assert_eq!(d.link().stats().link_losses, 1);
}

#[test]
fn restarted_plant_gets_a_fresh_core() {
    let mut ext = external();
    let mut p = PlantSide::new(1);
    let mut d = BoardDriver::new(BoardLinkConfig::default());
    let mut now = 0;
    exchange(&mut p, &mut d, &mut ext, &mut now, 100);
    assert_eq!(ext.time_us(), 2_000_000);
    let boot = d.boot_us(&ext, now);
    // A new sim-plant process: its first frame (t = 20 ms) carries RESET.
    let mut p2 = PlantSide::new(1);
    let outs = exchange(&mut p2, &mut d, &mut ext, &mut now, 10);
    assert!(outs.iter().any(|o| o.core_restarted));
    assert!(texts(&outs).iter().any(|t| t.starts_with("plant restarted")), "{:?}", texts(&outs));
    assert_eq!(ext.time_us(), 10 * 20_000, "the new core runs on the new plant's clock");
    assert_eq!(ext.status().time_us, 10 * 20_000);
    assert!(d.boot_us(&ext, now) >= boot);
    assert!(!ext.status().armed);
}

#[test]
fn a_plant_at_another_sensor_rate_is_reported_once_per_session() {
    let mut ext = external();
    let mut now = 0;
    // The core expects 100 Hz (CTL_RATE_HZ 100); the plant sends 50 Hz frames.
    let mut d = BoardDriver::new(BoardLinkConfig::default()).expect_period_us(10_000);
    let mut p = PlantSide::new(1);
    let t = texts(&exchange(&mut p, &mut d, &mut ext, &mut now, 30));
    let hits: Vec<&String> = t.iter().filter(|t| t.contains("does not match")).collect();
    assert_eq!(hits.len(), 1, "{t:?}");
    assert!(hits[0].starts_with("plant sensor period 20.0 ms (50 Hz) does not match the control rate 100 Hz"), "{}", hits[0]);
    // A new plant session is checked again.
    // (the period is learnt over the first 10 intervals of a session)
    let mut p2 = PlantSide::new(1);
    let t = texts(&exchange(&mut p2, &mut d, &mut ext, &mut now, 15));
    assert_eq!(t.iter().filter(|t| t.contains("does not match")).count(), 1, "{t:?}");
    // The matching rate says nothing.
    let mut d = BoardDriver::new(BoardLinkConfig::default()).expect_period_us(20_000);
    let mut ext = external();
    let mut p = PlantSide::new(1);
    assert!(!texts(&exchange(&mut p, &mut d, &mut ext, &mut now, 30)).iter().any(|t| t.contains("does not match")));
}

#[test]
fn frames_missing_from_a_free_running_plant_are_counted_as_gaps() {
    let cfg = CoreConfig::default();
    let sim_cfg = SimConfig {
        seed: SEED,
        home: cfg.home,
        ..SimConfig::default()
    };
    let mut p = PlantSide {
        plant: Plant::new(&akro_params::HeliParams::akroheli(), sim_cfg).unwrap(),
        server: HilPlantServer::new(PlantServerConfig { mode: akro_hil::PlantMode::FreeRun, speedup: 1.0, own_sysid: 1, ..Default::default() }).unwrap(),
    };
    let mut ext = external();
    let mut d = BoardDriver::new(BoardLinkConfig::default()).expect_period_us(20_000);
    let mut all = Vec::new();
    let mut frame = 0;
    // 80 periods of wall time; frames 30, 31 and 50 are lost on the line (3 periods, 2 gaps).
    for k in 0..80u64 {
        let now = 20_000 * (k + 1);
        while let Some(b) = p.next_bytes(now) {
            let is_frame = akro_hil::StreamParser::new().push(&b).iter().any(|(_, m)| matches!(m, MavMessage::HIL_SENSOR(_)));
            if is_frame {
                frame += 1;
            }
            if is_frame && [30, 31, 50].contains(&frame) {
                continue;
            }
            let o = d.on_bytes(now, &b, &mut ext);
            for r in &o.to_plant {
                p.server.on_bytes(now, r);
            }
            all.push(o);
        }
        all.push(d.poll(now, &mut ext));
    }
    assert_eq!(d.gap_stats(), akrod::board::GapStats { gaps: 2, missed_periods: 3 });
    let t = texts(&all);
    // The first gap is reported at once, the next not within 10 s; no rate complaint.
    assert_eq!(t.iter().filter(|t| t.contains("period(s) missed")).count(), 1, "{t:?}");
    assert!(t.iter().any(|t| t.starts_with("plant link: 2 sensor period(s) missed at 0.64 s, last command held")), "{t:?}");
    assert!(!t.iter().any(|t| t.contains("does not match")), "{t:?}");
    assert!(d.summary().contains("2 gaps (3 periods missed)"), "{}", d.summary());
}
