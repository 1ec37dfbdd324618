//! Warning when a position hold runs out of bank: the guidance's attitude correction held at its
//! limit (`GuidanceConfig::max_att_corr_rad`, 26°) for seconds means the wind asks for more than
//! the loops may command with the heading held, and the helicopter is being pushed off its
//! point. Measured case (docs/akrod.md "Position hold figures"): a 10 m/s crosswind in moderate
//! turbulence needs 33–43° of bank in the gusts (the identified side drag, app. B.3) and the hold
//! drifts tens of metres downwind; with the nose into the wind (WVANE_GAIN) it holds ≈ 1 m.
//! The core says so once per episode instead of drifting silently.

/// Seconds at the limit, in a hold, before the warning.
pub const WARN_AFTER_S: f64 = 3.0;
/// Seconds off the limit (or out of the hold) before another episode may warn.
pub const REARM_AFTER_S: f64 = 30.0;

#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HoldLimit {
    saturated_s: f64,
    clear_s: f64,
    warned: bool,
}

impl HoldLimit {
    /// One tick: `holding` a position hold, `saturated` the attitude correction at its limit.
    /// Returns the warning text on the tick an episode passes `WARN_AFTER_S`.
    pub fn update(&mut self, holding: bool, saturated: bool, weathervane_on: bool, dt_s: f64) -> Option<String> {
        if holding && saturated {
            self.saturated_s += dt_s;
            self.clear_s = 0.0;
        } else {
            self.saturated_s = 0.0;
            self.clear_s += dt_s;
            if self.clear_s >= REARM_AFTER_S {
                self.warned = false;
            }
        }
        if self.warned || self.saturated_s < WARN_AFTER_S {
            return None;
        }
        self.warned = true;
        let advice = if weathervane_on { "the weathervane is on: land or move" } else { "WVANE_GAIN turns the nose into the wind" };
        Some(format!(
            "Hold: bank correction at its limit for {WARN_AFTER_S:.0} s: wind beyond what this heading can hold, drifting ({advice})"
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warns_once_per_episode_after_three_seconds_at_the_limit() {
        let mut h = HoldLimit::default();
        let dt = 0.02;
        let mut texts = vec![];
        for k in 0..1000 {
            // 10 s saturated, then 2 s clear, then saturated again: one episode, one text.
            let sat = !(500..600).contains(&k);
            if let Some(t) = h.update(true, sat, false, dt) {
                texts.push((k, t));
            }
        }
        assert_eq!(texts.len(), 1, "{texts:?}");
        assert_eq!(texts[0].0, 149, "after 3 s (150 ticks)");
        assert!(texts[0].1.contains("WVANE_GAIN"), "{}", texts[0].1);
        // 30 s clear re-arms it.
        for _ in 0..1600 {
            assert!(h.update(true, false, false, dt).is_none());
        }
        let t: Vec<_> = (0..200).filter_map(|_| h.update(true, true, true, dt)).collect();
        assert_eq!(t.len(), 1);
        assert!(t[0].contains("land or move"), "{}", t[0]);
    }

    #[test]
    fn saturation_outside_a_hold_never_warns() {
        let mut h = HoldLimit::default();
        assert!((0..1000).all(|_| h.update(false, true, false, 0.02).is_none()));
    }
}
