//! The campaign's summary: counts by verdict and the distributions of the figures.

use crate::run::{FailKind, RunRecord};
use std::collections::BTreeMap;
use std::fmt::Write;

/// min, p5, median, p95, max of a sample (nearest rank), and its size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantiles {
    pub n: usize,
    pub min: f64,
    pub p5: f64,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

pub fn quantiles(values: impl IntoIterator<Item = f64>) -> Option<Quantiles> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
    Some(Quantiles { n: v.len(), min: v[0], p5: at(0.05), median: at(0.5), p95: at(0.95), max: v[v.len() - 1] })
}

fn line(out: &mut String, name: &str, q: Option<Quantiles>) {
    match q {
        Some(q) => {
            let _ = writeln!(
                out,
                "  {name:<44} min {:8.2}  p5 {:8.2}  median {:8.2}  p95 {:8.2}  max {:8.2}  (n {})",
                q.min, q.p5, q.median, q.p95, q.max, q.n
            );
        }
        None => {
            let _ = writeln!(out, "  {name:<44} (no values)");
        }
    }
}

/// The verdict line and the distributions (text for the terminal).
pub fn summary(records: &[RunRecord], floor_m: f64) -> String {
    let mut out = String::new();
    let ok = records.iter().filter(|r| r.ok).count();
    let mut by_kind: BTreeMap<String, usize> = BTreeMap::new();
    for r in records.iter().filter(|r| !r.ok) {
        let k = r.fail.map_or("unknown".to_string(), |k: FailKind| serde_json::to_string(&k).unwrap_or_default().trim_matches('"').to_string());
        *by_kind.entry(k).or_default() += 1;
    }
    let verdict = if ok == records.len() { "PASS" } else { "FAIL" };
    let kinds: Vec<String> = by_kind.iter().map(|(k, n)| format!("{n} {k}")).collect();
    let autorotated = records.iter().filter(|r| r.ok && r.autorotation.is_some()).count();
    let _ = writeln!(
        out,
        "verdict: {verdict}: {ok}/{} runs finished above the {floor_m} m floor, inside the fence, without a crash{}{}",
        records.len(),
        if autorotated > 0 { format!(" (of them {autorotated} autorotated and landed after the engine failure)") } else { String::new() },
        if kinds.is_empty() { String::new() } else { format!("; failed: {}", kinds.join(", ")) }
    );
    let ar: Vec<&crate::AutorotationLanding> = records.iter().filter_map(|r| r.autorotation.as_ref()).collect();
    if !ar.is_empty() {
        line(&mut out, "autorotation touchdown vertical [m/s]", quantiles(ar.iter().map(|a| a.touchdown_vz_m_s)));
        line(&mut out, "autorotation touchdown horizontal [m/s]", quantiles(ar.iter().map(|a| a.touchdown_vh_m_s)));
        line(&mut out, "autorotation site error [m]", quantiles(ar.iter().filter_map(|a| a.site_error_m)));
    }
    line(&mut out, "lowest point above ground [m]", quantiles(records.iter().filter_map(|r| r.min_agl_m)));
    line(&mut out, "path deviation RMS [m]", quantiles(records.iter().filter_map(|r| r.path_rms_m)));
    line(&mut out, "path deviation max [m]", quantiles(records.iter().filter_map(|r| r.path_max_m)));
    line(&mut out, "duration from arming [s]", quantiles(records.iter().filter_map(|r| r.duration_s)));
    let mut names: Vec<(u16, String)> = records.iter().flat_map(|r| r.maneuvers.iter().map(|m| (m.seq, m.name.clone()))).collect();
    names.sort();
    names.dedup();
    for (seq, name) in names {
        let of = |f: fn(&crate::ManeuverExit) -> f64| quantiles(records.iter().flat_map(|r| r.maneuvers.iter().filter(|m| m.seq == seq).map(f)).collect::<Vec<_>>());
        line(&mut out, &format!("item {seq} {name}: exit error [m]"), of(|m| m.exit_err_m));
        line(&mut out, &format!("item {seq} {name}: exit height error [m]"), of(|m| m.exit_height_err_m));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let q = quantiles((1..=100).map(|v| v as f64)).unwrap();
        assert_eq!((q.n, q.min, q.p5, q.median, q.p95, q.max), (100, 1.0, 5.0, 50.0, 95.0, 100.0));
        let one = quantiles([3.5]).unwrap();
        assert_eq!((one.min, one.p5, one.median, one.max), (3.5, 3.5, 3.5, 3.5));
        assert!(quantiles([f64::NAN]).is_none());
    }
}
