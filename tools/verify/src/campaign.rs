//! The local campaign: runs over a rayon pool, each result handed back to the caller's thread
//! as it finishes (the caller streams it to a file).

use crate::dist::Distribution;
use crate::mission::Mission;
use crate::run::{fly, Flown};
use akro_lockstep::Sample;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Fly `seeds` on `jobs` threads; `on_result` gets every run on the calling thread, in the order
/// they finish. Returns the wall time [s].
pub fn run_campaign(mission: &Mission, d: &Distribution, seeds: &[u64], jobs: usize, mut on_result: impl FnMut(Flown)) -> Result<f64, String> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs.max(1)).build().map_err(|e| e.to_string())?;
    let t0 = std::time::Instant::now();
    let (tx, rx) = std::sync::mpsc::channel::<Flown>();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            pool.install(|| {
                seeds.par_iter().with_max_len(1).for_each_with(tx, |tx, &seed| {
                    // The receiver outlives the senders; a send fails only if the caller panicked.
                    let _ = tx.send(fly(mission, d, seed));
                })
            })
        });
        for f in rx {
            on_result(f);
        }
    });
    Ok(t0.elapsed().as_secs_f64())
}

/// A run's track thinned to one point a second from arming (for the report's envelope):
/// time since arming [s], north, east, height above ground [m], to centimetres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackLine {
    pub seed: u64,
    pub ok: bool,
    pub t: Vec<f64>,
    pub n: Vec<f64>,
    pub e: Vec<f64>,
    pub alt: Vec<f64>,
}

pub fn thinned_track(f: &Flown) -> TrackLine {
    let cm = |v: f64| (v * 100.0).round() / 100.0;
    let t0 = f.record.t_arm_s.unwrap_or(0.0);
    let mut out = TrackLine { seed: f.record.seed, ok: f.record.ok, t: vec![], n: vec![], e: vec![], alt: vec![] };
    let mut next = t0;
    for s in &f.samples {
        if s.t_s + 1e-9 >= next {
            let p = s.truth.pos_ned_m;
            out.t.push(cm(s.t_s - t0));
            out.n.push(cm(p[0]));
            out.e.push(cm(p[1]));
            out.alt.push(cm(-p[2]));
            next += 1.0;
        }
    }
    out
}

/// The worst of `records`: a failed run before any good one, then the lowest point.
pub fn worst(records: &[crate::RunRecord]) -> Option<&crate::RunRecord> {
    records.iter().min_by(|a, b| a.ok.cmp(&b.ok).then(a.min_agl_m.unwrap_or(f64::INFINITY).total_cmp(&b.min_agl_m.unwrap_or(f64::INFINITY))))
}

/// Track samples of a flown run as the lockstep CSV (akro-fly's format, flightplot reads it).
pub fn write_track_csv(samples: &[Sample], path: &std::path::Path) -> std::io::Result<()> {
    let t = akro_lockstep::Trace { samples: samples.to_vec() };
    t.write_csv(std::io::BufWriter::new(std::fs::File::create(path)?))
}
