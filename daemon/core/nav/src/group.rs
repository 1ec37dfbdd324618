//! Fusion of one measurement group (a vector measurement as sequential scalars): gate test,
//! persistent-rejection recovery by noise inflation, step limiting, Joseph updates, injection.

use crate::ekf::Ekf;
use crate::fusion::{self, Scalar};
use crate::state::ErrVec;
use crate::status::{Outcome, RejectReason};

/// The result of fusing one group.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GroupResult<const M: usize> {
    pub outcome: Outcome,
    /// Max test ratio ν²/(gate²·S) and innovation ratio |ν|/√S over the components (prior P).
    pub test: f64,
    pub ratio: f64,
    pub innov: [f64; M],
    pub s: [f64; M],
}

/// Optional correction limit: the correction of the states `axes` has a norm ≤ `max_step`
/// and ≤ what is left of the tick's budget (`Ekf::step_budget_m`).
pub(crate) type StepLimit<'a> = Option<(f64, &'a [usize])>;

impl Ekf {
    /// Gates and fuses `meas`. A group that fails the gate is rejected, unless it has failed
    /// continuously for `timeout_s` (`fail_since` tracks that): then it is a persistent offset,
    /// not a glitch, and it is fused with its noise inflated so that it sits on the gate — the
    /// state converges over several fixes instead of stepping.
    pub(crate) fn fuse_group<const M: usize>(
        &mut self,
        mut meas: [Scalar; M],
        gate_sigma: f64,
        fail_since: &mut Option<u64>,
        timeout_s: f64,
        step: StepLimit<'_>,
    ) -> GroupResult<M> {
        let (test, ratio, s) = fusion::gate(&self.p, &meas, gate_sigma);
        let innov = meas.map(|m| m.innov);
        let mut res = GroupResult { outcome: Outcome::Fused, test, ratio, innov, s };
        let mut soft = false;
        if test <= 1.0 {
            *fail_since = None;
        } else {
            let since = *fail_since.get_or_insert(self.now_us);
            let failing_s = self.now_us.saturating_sub(since) as f64 * 1e-6;
            if !(test.is_finite() && failing_s >= timeout_s) {
                res.outcome = Outcome::Rejected(RejectReason::InnovationGate);
                return res;
            }
            for (m, sk) in meas.iter_mut().zip(s) {
                let need = m.innov * m.innov / (gate_sigma * gate_sigma) - (sk - m.r);
                if need > m.r {
                    m.r = need;
                }
            }
            soft = true;
        }
        // Sequential Joseph updates on a copy; if the correction of the limited axes is larger
        // than allowed, the noise of the whole group is scaled up and the update redone (a
        // correction ∝ 1/R for R ≫ HPHᵀ, so a few rounds suffice).
        // The limit is a budget per tick shared by the groups of one GPS fix.
        let budget = step.map_or(f64::INFINITY, |(max_step, _)| self.step_budget_m.min(max_step).max(0.05 * max_step));
        let mut scale = 1.0;
        for round in 0..8 {
            let mut p = self.p;
            let mut dx = ErrVec::zeros();
            for m in meas.iter() {
                let m = Scalar { r: m.r * scale, ..*m };
                if fusion::joseph_update(&mut p, &mut dx, &m).is_err() {
                    self.status.counters.cov_repairs += 1;
                    res.outcome = Outcome::Rejected(RejectReason::Numerical);
                    return res;
                }
            }
            if let Some((_, axes)) = step {
                let n = axes.iter().map(|&i| dx[i] * dx[i]).sum::<f64>().sqrt();
                if n > budget && round < 7 {
                    scale *= 1.1 * n / budget;
                    soft = true;
                    continue;
                }
                self.step_budget_m = (self.step_budget_m - n).max(0.0);
            }
            self.p = p;
            self.inject(&dx);
            break;
        }
        if soft {
            res.outcome = Outcome::FusedSoft;
        }
        res
    }
}
