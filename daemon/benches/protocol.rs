//! Protocol services without sockets: frame parsing and a 500-item mission upload through the
//! mission server (the daemon's own share of the e2e upload time).
use akrod::services::mission::{MissionConfig, MissionServer};
use akrod::wire::{encode_v2, FrameParser};
use criterion::{criterion_group, criterion_main, Criterion};
use mavlink::dialects::common::*;

fn item(seq: u16) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        seq,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        x: 473977420 + seq as i32 * 100,
        y: 85455940,
        z: 20.0,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

fn benches(c: &mut Criterion) {
    let stream: Vec<u8> = (0..1000).flat_map(|i| encode_v2(255, 190, i as u8, &item(i))).collect();
    c.bench_function("parse 1000 MISSION_ITEM_INT frames", |b| b.iter(|| FrameParser::new().push(&stream).len()));
    let count = FrameParser::new()
        .push(&encode_v2(255, 190, 0, &MavMessage::MISSION_COUNT(MISSION_COUNT_DATA { count: 500, target_system: 1, target_component: 1, ..Default::default() })))
        .remove(0);
    let items: Vec<_> = (0..500).map(|i| FrameParser::new().push(&encode_v2(255, 190, 0, &item(i))).remove(0)).collect();
    c.bench_function("mission server: 500-item upload", |b| {
        b.iter(|| {
            let mut s = MissionServer::new(MissionConfig::default());
            let mut acc = |_: &[akrod::decode::ItemWire]| Ok(());
            s.handle(0, (255, 190), &count, &mut acc);
            for f in &items {
                s.handle(0, (255, 190), f, &mut acc);
            }
            s.items().len()
        })
    });
}

criterion_group!(g, benches);
criterion_main!(g);
