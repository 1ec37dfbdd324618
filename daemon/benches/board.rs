//! `--board` lockstep cost per frame, in memory (no sockets): plant step + HIL encode (the
//! sim-plant side) and HIL decode + flight-core step + reply (the daemon side, `BoardDriver`).
use akro_core::CoreConfig;
use akro_hil::{BoardLinkConfig, HilPlantServer, PlantAction, PlantServerConfig};
use akrod::board::BoardDriver;
use akrod::sim::Helicopter;
use criterion::{criterion_group, criterion_main, Criterion};
use sim_plant::{Plant, SimConfig};

fn lockstep(c: &mut Criterion) {
    let params = akro_params::HeliParams::akroheli();
    let controllers = akro_core::ControllerSet::from_toml_str(akro_core::ControllerSet::SHIPPED_50HZ).unwrap();
    let mut v = Helicopter::new_external(CoreConfig::default(), &params, controllers).unwrap();
    let mut plant = Plant::new(&params, SimConfig { seed: 5, ..SimConfig::default() }).unwrap();
    let mut server = HilPlantServer::new(PlantServerConfig { speedup: 0.0, ..Default::default() }).unwrap();
    let mut d = BoardDriver::new(BoardLinkConfig::default());
    let mut now = 0u64;
    c.bench_function("board_lockstep_frame", |b| {
        b.iter(|| {
            // Until one frame has been stepped and answered (heartbeats in between).
            loop {
                now += 100;
                let bytes = match server.poll(now) {
                    PlantAction::Step { cmd, .. } => {
                        let f = plant.step(&cmd, 0.02).unwrap();
                        server.frame_bytes(now, &f, Some(&plant.truth())).unwrap()
                    }
                    PlantAction::Send(b) => b,
                    PlantAction::Wait { .. } => panic!("lockstep stalled"),
                };
                let o = d.on_bytes(now, &bytes, &mut v);
                for r in &o.to_plant {
                    server.on_bytes(now, r);
                }
                if o.steps > 0 {
                    break;
                }
            }
        })
    });
}

criterion_group!(benches, lockstep);
criterion_main!(benches);
