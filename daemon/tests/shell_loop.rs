#![allow(deprecated)] // REQUEST_AUTOPILOT_CAPABILITIES: still sent by ground stations.
//! The shell's one loop (`run::serve`) with injected links and shutdown, on tokio's paused
//! clock: the embedded plant follows the (virtual) wall clock, HEARTBEAT goes out at 1 Hz,
//! a command is answered, a set parameter is on disk, `--duration` and the shutdown future end
//! the loop with the state saved. No sockets, no real waiting. (That a PARAM_VALUE leaves only
//! after the value is durable is the kill -9 test's: tests/e2e/test_state_dir.py.)

use super::common;

use akrod::cli::{check, Cli, Options};
use akrod::endpoint::Endpoint;
use akrod::link::{Inbound, LinkCounters, LinkHandle};
use akrod::run::{prepare, serve, Links, PlantSource, PARAMS_FILE};
use akrod::wire::FrameParser;
use clap::Parser;
use mavlink::dialects::common::*;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, oneshot};
use tokio::time::Instant;

fn state_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("akrod-shell-loop-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn options(dir: &std::path::Path, extra: &[&str]) -> Options {
    let mut args = vec!["akrod", "--sim", "--state-dir", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    check(Cli::try_parse_from(args).unwrap()).unwrap()
}

/// One in-memory ground-station link: what the loop sends comes out of the receiver.
fn memory_link() -> (Links, mpsc::Sender<Inbound>, mpsc::Receiver<Arc<Vec<u8>>>) {
    let (in_tx, inbound) = mpsc::channel(1024);
    let (out_tx, out_rx) = mpsc::channel(1 << 16);
    let handle = LinkHandle { id: 0, endpoint: Endpoint::UdpIn("127.0.0.1:14550".parse().unwrap()), tx: out_tx, counters: Arc::new(LinkCounters::default()) };
    (Links { handles: vec![handle], inbound }, in_tx, out_rx)
}

/// Every frame the loop sent so far, decoded, with the virtual time it was taken at.
fn drain(out: &mut mpsc::Receiver<Arc<Vec<u8>>>, parser: &mut FrameParser, t0: Instant, into: &mut Vec<(f64, MavMessage)>) {
    while let Ok(bytes) = out.try_recv() {
        for f in parser.push(&bytes) {
            if let Some(m) = f.decode() {
                into.push((t0.elapsed().as_secs_f64(), m));
            }
        }
    }
}

#[tokio::test(start_paused = true)]
async fn one_loop_on_paused_time_heartbeats_answers_and_saves() {
    let dir = state_dir("loop");
    let opts = options(&dir, &[]);
    let p = prepare(&opts).unwrap();
    let plant = PlantSource::embedded(&opts, &p.vehicle).unwrap();
    let (links, gcs, mut out) = memory_link();
    let (stop_tx, stop_rx) = oneshot::channel::<()>();
    let t0 = Instant::now();
    let task = tokio::spawn({
        let opts = opts.clone();
        async move { serve(&opts, p, links, plant, async { let _ = stop_rx.await; }).await }
    });
    let mut parser = FrameParser::new();
    let mut got = Vec::new();
    // 20 s of virtual time, looking every 100 ms.
    while t0.elapsed() < Duration::from_secs(20) {
        tokio::time::sleep(Duration::from_millis(100)).await;
        drain(&mut out, &mut parser, t0, &mut got);
    }
    let beats: Vec<f64> = got.iter().filter(|(_, m)| matches!(m, MavMessage::HEARTBEAT(_))).map(|(t, _)| *t).collect();
    assert!((20..=22).contains(&beats.len()), "heartbeats in 20 s of virtual time: {}", beats.len());
    // (The first two leave together: the mode announced at start, and the 1 Hz slot.)
    let gaps: Vec<f64> = beats[1..].windows(2).map(|w| w[1] - w[0]).collect();
    assert!(gaps.iter().all(|g| (0.8..=1.2).contains(g)), "heartbeat gaps {gaps:?}");
    // The sim clock follows the virtual wall clock (speedup 1): time_boot_ms of the last
    // ATTITUDE within 0.2 s of it.
    let (t_last, boot_ms) = got.iter().rev().find_map(|(t, m)| if let MavMessage::ATTITUDE(a) = m { Some((*t, a.time_boot_ms)) } else { None }).expect("ATTITUDE streams");
    assert!((boot_ms as f64 / 1e3 - t_last).abs() < 0.2, "sim {} s vs wall {t_last} s", boot_ms as f64 / 1e3);

    // A command is answered.
    gcs.send(Inbound { link: 0, frame: common::cmd(MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]) }).await.unwrap();
    // A parameter change is on disk by the time its PARAM_VALUE is seen.
    gcs.send(Inbound { link: 0, frame: common::param_set("FS_GCS_TIMEOUT", 7.5) }).await.unwrap();
    let mut saved_when_acknowledged = None;
    let mut acked = false;
    let mut version = false;
    let t_sent = t0.elapsed().as_secs_f64();
    while t0.elapsed() < Duration::from_secs(22) {
        tokio::time::sleep(Duration::from_millis(20)).await;
        let n = got.len();
        drain(&mut out, &mut parser, t0, &mut got);
        for (_, m) in &got[n..] {
            match m {
                MavMessage::COMMAND_ACK(a) if a.command == MavCmd::MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                    assert_eq!(a.result, MavResult::MAV_RESULT_ACCEPTED);
                    acked = true;
                }
                MavMessage::AUTOPILOT_VERSION(_) => version = true,
                MavMessage::PARAM_VALUE(v) if akrod::wire::from_char_array(&v.param_id) == "FS_GCS_TIMEOUT" && saved_when_acknowledged.is_none() => {
                    assert_eq!(v.param_value, 7.5);
                    let text = std::fs::read_to_string(dir.join(PARAMS_FILE)).unwrap_or_default();
                    saved_when_acknowledged = Some(text.contains("FS_GCS_TIMEOUT"));
                }
                _ => {}
            }
        }
    }
    assert!(acked && version, "REQUEST_AUTOPILOT_CAPABILITIES answered (ack {acked}, version {version}) after {t_sent:.1} s");

    // Two long refusals: each chunked text gets its own id from the shell, its chunks share it.
    let n = got.len();
    for _ in 0..2 {
        gcs.send(Inbound { link: 0, frame: common::param_set("LIM_ALT_MAX", 1e9) }).await.unwrap();
    }
    tokio::time::sleep(Duration::from_millis(100)).await;
    drain(&mut out, &mut parser, t0, &mut got);
    let chunks: Vec<(u16, u8)> = got[n..].iter().filter_map(|(_, m)| if let MavMessage::STATUSTEXT(t) = m { (t.id != 0).then_some((t.id, t.chunk_seq)) } else { None }).collect();
    let ids: std::collections::BTreeSet<u16> = chunks.iter().map(|c| c.0).collect();
    assert_eq!(ids.len(), 2, "two chunked texts, two ids: {chunks:?}");
    for id in ids {
        let seqs: Vec<u8> = chunks.iter().filter(|c| c.0 == id).map(|c| c.1).collect();
        assert!(seqs.len() >= 2 && seqs.iter().enumerate().all(|(i, &s)| s as usize == i), "id {id}: chunks {seqs:?}");
    }
    assert_eq!(saved_when_acknowledged, Some(true), "params.toml holds the value when PARAM_VALUE leaves");

    // The shutdown future ends the loop: Ok, nothing lost.
    stop_tx.send(()).unwrap();
    let r = tokio::time::timeout(Duration::from_secs(5), task).await.expect("the loop ends on shutdown").unwrap();
    assert_eq!(r, Ok(()));
    let text = std::fs::read_to_string(dir.join(PARAMS_FILE)).unwrap();
    assert!(text.contains("FS_GCS_TIMEOUT = 7.5"), "{text}");
}

#[tokio::test(start_paused = true)]
async fn duration_ends_the_loop_at_that_sim_time() {
    let dir = state_dir("duration");
    let opts = options(&dir, &["--duration", "3", "--speedup", "4"]);
    let p = prepare(&opts).unwrap();
    let plant = PlantSource::embedded(&opts, &p.vehicle).unwrap();
    let (links, _gcs, mut out) = memory_link();
    let t0 = Instant::now();
    let r = serve(&opts, p, links, plant, std::future::pending()).await;
    assert_eq!(r, Ok(()));
    // 3 s of sim time at speedup 4: 0.75 s of (virtual) wall time.
    let wall = t0.elapsed().as_secs_f64();
    assert!((0.7..0.8).contains(&wall), "ended after {wall} s of wall time");
    let mut parser = FrameParser::new();
    let mut got = Vec::new();
    drain(&mut out, &mut parser, t0, &mut got);
    let last_boot_ms = got.iter().filter_map(|(_, m)| if let MavMessage::ATTITUDE(a) = m { Some(a.time_boot_ms) } else { None }).max().unwrap();
    assert!((2900..=3000).contains(&last_boot_ms), "last ATTITUDE at {last_boot_ms} ms of sim time");
}
