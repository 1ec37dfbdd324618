//! Sensor-frame timing of an external plant (`--board`), I/O-free: the plant's regular period
//! (its shortest frame interval, learnt over the first intervals of a session) is checked against
//! the core's control period (CTL_RATE_HZ), and longer intervals are counted as gaps (frames lost
//! on the line, or a free-running plant that stepped on holding the last command).

/// Gaps in the plant's sensor time.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct GapStats {
    /// Intervals longer than 1.5 regular periods.
    pub gaps: u64,
    /// Periods without a frame, summed over the gaps.
    pub missed_periods: u64,
}

/// Frame intervals observed before the regular period is trusted (rate check, gap counting).
const LEARN_INTERVALS: u64 = 10;
/// Sensor time between two gap reports [µs].
const GAP_REPORT_EVERY_US: u64 = 10_000_000;

#[derive(Debug, Clone, Default)]
pub struct FrameTiming {
    /// The core's control period [µs]; 0 = not checked.
    expected_period_us: u64,
    last_frame_us: Option<u64>,
    /// Shortest interval of this session [µs]: the plant's regular period.
    min_period_us: Option<u64>,
    intervals: u64,
    /// The period mismatch was reported (once per session).
    period_reported: bool,
    gaps: GapStats,
    /// Sensor time of the last gap report [µs].
    gap_reported_at_us: Option<u64>,
}

impl FrameTiming {
    pub fn new(expected_period_us: u64) -> Self {
        Self { expected_period_us, ..Self::default() }
    }

    /// A new plant session (its clock restarted): learn its period again. Gap counts stay.
    pub fn new_session(&mut self) {
        *self = Self { expected_period_us: self.expected_period_us, gaps: self.gaps, ..Self::default() };
    }

    /// Gaps since start (all sessions).
    pub fn gaps(&self) -> GapStats {
        self.gaps
    }

    /// An accepted frame at sensor time `time_us`; returns the warnings to report.
    pub fn on_frame(&mut self, time_us: u64) -> Vec<String> {
        let mut out = Vec::new();
        let Some(prev) = self.last_frame_us.replace(time_us) else { return out };
        let d = time_us.saturating_sub(prev);
        if d == 0 {
            return out;
        }
        let period = self.min_period_us.map_or(d, |m| m.min(d));
        self.min_period_us = Some(period);
        self.intervals += 1;
        if self.intervals < LEARN_INTERVALS {
            return out;
        }
        if 2 * d > 3 * period {
            let missed = (d + period / 2) / period - 1;
            self.gaps.gaps += 1;
            self.gaps.missed_periods += missed;
            if self.gap_reported_at_us.is_none_or(|t| time_us >= t + GAP_REPORT_EVERY_US) {
                self.gap_reported_at_us = Some(time_us);
                out.push(format!(
                    "plant link: {missed} sensor period(s) missed at {:.2} s, last command held ({} gaps, {} periods so far)",
                    time_us as f64 * 1e-6,
                    self.gaps.gaps,
                    self.gaps.missed_periods
                ));
            }
        }
        let want = self.expected_period_us;
        if want != 0 && !self.period_reported && period != want {
            self.period_reported = true;
            out.push(format!(
                "plant sensor period {:.1} ms ({:.0} Hz) does not match the control rate {:.0} Hz (CTL_RATE_HZ): the controllers are designed for {:.1} ms",
                period as f64 / 1e3,
                1e6 / period as f64,
                1e6 / want as f64,
                want as f64 / 1e3
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn feed(t: &mut FrameTiming, times: impl IntoIterator<Item = u64>) -> Vec<String> {
        times.into_iter().flat_map(|us| t.on_frame(us)).collect()
    }

    #[test]
    fn regular_frames_at_the_control_rate_say_nothing() {
        let mut t = FrameTiming::new(20_000);
        assert!(feed(&mut t, (1..=500).map(|k| k * 20_000)).is_empty());
        assert_eq!(t.gaps(), GapStats::default());
    }

    #[test]
    fn gaps_are_counted_and_reported_at_most_every_10_s() {
        let mut t = FrameTiming::new(20_000);
        // Periods 30, 31 (2 missed) and 50 (1) at 0.6 s / 1.0 s; 5 missed at 20 s.
        let times: Vec<u64> = (1..=1200u64).filter(|k| ![30, 31, 50, 1000, 1001, 1002, 1003, 1004].contains(k)).map(|k| k * 20_000).collect();
        let w = feed(&mut t, times);
        assert_eq!(t.gaps(), GapStats { gaps: 3, missed_periods: 8 });
        assert_eq!(w.len(), 2, "{w:?}");
        assert_eq!(w[0], "plant link: 2 sensor period(s) missed at 0.64 s, last command held (1 gaps, 2 periods so far)");
        assert!(w[1].starts_with("plant link: 5 sensor period(s) missed at 20.10 s"), "{}", w[1]);
    }

    #[test]
    fn another_rate_is_reported_once_per_session() {
        let mut t = FrameTiming::new(10_000);
        let w = feed(&mut t, (1..=50).map(|k| k * 20_000));
        assert_eq!(w, vec!["plant sensor period 20.0 ms (50 Hz) does not match the control rate 100 Hz (CTL_RATE_HZ): the controllers are designed for 10.0 ms"]);
        // A 50 Hz plant is not "gapped" against a 100 Hz core: its own period is the reference.
        assert_eq!(t.gaps(), GapStats::default());
        t.new_session();
        assert_eq!(feed(&mut t, (1..=50).map(|k| k * 20_000)).len(), 1);
        // Not checked without an expected period.
        let mut t = FrameTiming::new(0);
        assert!(feed(&mut t, (1..=50).map(|k| k * 20_000)).is_empty());
    }
}
