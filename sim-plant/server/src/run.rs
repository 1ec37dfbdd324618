//! The plant loop: HilPlantServer decides, the Plant steps, the Transport moves bytes.

use std::io::Write;
use std::time::{Duration, Instant};

use akro_hil::{HilPlantServer, PlantAction};
use sim_plant::Plant;

use crate::transport::{Input, Transport};

/// Counters of one run (printed on stderr).
#[derive(Debug, Default, Clone)]
pub struct RunStats {
    pub steps: u64,
    pub steps_since_print: u64,
    pub latencies_us: Vec<u32>,
}

pub struct Runner {
    pub plant: Plant,
    pub server: HilPlantServer,
    pub link: Transport,
    pub dt_s: f64,
    pub stats_period: Option<Duration>,
    pub duration_s: Option<f64>,
    /// `--truth-csv`: one line per step.
    pub truth_csv: Option<std::io::BufWriter<std::fs::File>>,
}

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("plant: {0}")]
    Plant(#[from] sim_plant::PlantError),
    #[error("codec: {0}")]
    Codec(#[from] akro_hil::CodecError),
    #[error("truth csv: {0}")]
    TruthCsv(#[from] std::io::Error),
}

fn percentile(sorted: &[u32], p: f64) -> u32 {
    if sorted.is_empty() {
        return 0;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

impl Runner {
    pub fn run(mut self) -> Result<(), RunError> {
        let t0 = Instant::now();
        let now_us = || t0.elapsed().as_micros() as u64;
        let mut buf = vec![0u8; 4096];
        let mut st = RunStats::default();
        let mut last_print = Instant::now();
        let end_us = self.duration_s.map(|d| (d * 1e6).round() as u64);
        loop {
            let until = loop {
                let now = now_us();
                match self.server.poll(now) {
                    PlantAction::Send(b) => self.write(now, &b),
                    PlantAction::Step { cmd, gap: _ } => {
                        let frame = self.plant.step(&cmd, self.dt_s)?;
                        let truth = self.plant.truth();
                        if let Some(w) = &mut self.truth_csv {
                            writeln!(w, "{}", akro_hil::truth_csv::row(&truth))?;
                        }
                        let b = self.server.frame_bytes(now, &frame, Some(&truth))?;
                        self.write(now, &b);
                        st.steps += 1;
                        st.steps_since_print += 1;
                        // A free-running plant catching up after an overrun steps several times
                        // in this loop: stop at the duration, not after the burst.
                        if end_us.is_some_and(|e| self.plant.time_us() >= e) {
                            break 0;
                        }
                    }
                    PlantAction::Wait { until_us } => break until_us,
                }
            };
            if end_us.is_some_and(|e| self.plant.time_us() >= e) {
                self.print(&mut st, t0.elapsed(), "done");
                if let Some(w) = &mut self.truth_csv {
                    w.flush()?;
                }
                return Ok(());
            }
            let now = now_us();
            let timeout = Duration::from_micros(until.saturating_sub(now).min(10_000));
            match self.link.read(&mut buf, timeout) {
                Input::Data(n) => self.server.on_bytes(now_us(), &buf[..n]),
                Input::Idle => {}
                Input::Connected(who, n) => {
                    eprintln!("sim-plant: connected: {who}");
                    self.server.on_connect(now_us());
                    self.server.on_bytes(now_us(), &buf[..n]);
                }
                Input::Disconnected(why) => {
                    eprintln!("sim-plant: disconnected: {why}");
                    self.server.on_disconnect(now_us());
                }
            }
            st.latencies_us.extend(self.server.take_latencies_us());
            if let Some(p) = self.stats_period {
                if last_print.elapsed() >= p {
                    self.print(&mut st, last_print.elapsed(), "stats");
                    last_print = Instant::now();
                }
            }
        }
    }

    fn write(&mut self, now: u64, bytes: &[u8]) {
        if let Some(Input::Disconnected(why)) = self.link.write(bytes) {
            eprintln!("sim-plant: disconnected: {why}");
            self.server.on_disconnect(now);
        }
    }

    fn print(&self, st: &mut RunStats, window: Duration, tag: &str) {
        let s = self.server.stats();
        let p = self.server.parser_stats();
        let mut lat = std::mem::take(&mut st.latencies_us);
        lat.sort_unstable();
        let rate = st.steps_since_print as f64 / window.as_secs_f64().max(1e-9);
        eprintln!(
            "sim-plant: {tag}: t_sim={:.2}s steps={} rate={:.0}/s frames_sent={} replies={} stale={} rejected={} resends={} gaps={} overruns={} \
             connects={} disconnects={} bad_crc={} undecodable={} skipped_bytes={} latency_us p50={} p99={} n={}",
            self.plant.time_us() as f64 * 1e-6,
            st.steps,
            rate,
            s.frames_sent,
            s.replies_accepted,
            s.replies_stale,
            s.replies_rejected,
            s.resends,
            s.gaps,
            s.overruns,
            s.connects,
            s.disconnects,
            p.bad_crc,
            p.undecodable,
            p.skipped_bytes,
            percentile(&lat, 0.5),
            percentile(&lat, 0.99),
            lat.len(),
        );
        st.steps_since_print = 0;
    }
}
