//! Touchdown from physical evidence only (issue 17): the core disarms on its own only when the
//! sensors say the ground carries the helicopter, never because a trajectory or a target says
//! the ground should be here.
//!
//! Two kinds of evidence, either one suffices:
//! - **Supported**: for [`SUPPORTED_S`] the vertical speed is ≈ 0 while the commanded collective is
//!   well below hover *and* the specific force still carries ≈ 1 g. In the air that combination is
//!   impossible: a collective below hover accelerates the helicopter downwards (specific force
//!   below 1 g, vertical speed growing by ≥ 0.5 m/s within the window). On the skids the ground
//!   takes the missing thrust. (ArduPilot's land detector, in the same spirit: throttle at its
//!   lower limit, no vertical speed, no acceleration, for 1 s.)
//! - **Impact**: the skid impact (specific force > 1.25 g) within [`IMPACT_NEAR_GROUND_M`] of the
//!   ground the landing expects, and not climbing. A pull-up in the air gives the same specific
//!   force, so an impact far from the expected ground is no evidence at all; a landing on ground
//!   higher than planned is found by the first kind instead.

use akro_params::G_M_S2;

/// Vertical speed below which the helicopter is "not moving" [m/s].
pub const STILL_M_S: f64 = 0.12;
/// How long the supported evidence must hold [s].
pub const SUPPORTED_S: f64 = 0.5;
/// Commanded collective below this fraction of the hover collective: the loop wants down.
pub const LOW_COLLECTIVE_FRACTION: f64 = 0.85;
/// Specific force (low-passed) at least this fraction of g: something carries the weight.
pub const SUPPORTED_FORCE_FRACTION: f64 = 0.92;
/// The supported window of a [`LandDetector::cautious`] detector [s].
pub const CAUTIOUS_WINDOW_S: f64 = 3.0;
/// Specific force of a skid impact [m/s²].
pub const IMPACT_M_S2: f64 = 1.25 * G_M_S2;
/// An impact counts only this close above the expected ground [m] (the planned ground carries
/// the barometer's error, ≈ 1 m).
pub const IMPACT_NEAR_GROUND_M: f64 = 3.0;
/// Low-pass time constant of the specific force [s] (accelerometer noise, rotor vibration).
const FORCE_TAU_S: f64 = 0.1;

/// What the detector reads each control step.
#[derive(Debug, Clone, Copy)]
pub struct LandInputs {
    /// Estimated vertical velocity, NED (down positive) [m/s]; `None` when not valid.
    pub vz_ned_m_s: Option<f64>,
    /// Measured specific force along −z_B [m/s²] (≈ g in hover).
    pub specific_force_up_m_s2: f64,
    /// Collective commanded on the previous step and the hover collective [servo units].
    pub col_cmd: f64,
    pub hover_col: f64,
    /// Estimated height above the ground the landing expects [m]; `None` when unknown.
    pub height_above_ground_m: Option<f64>,
}

#[derive(Debug, Clone)]
pub struct LandDetector {
    supported_s: f64,
    force_lp: Option<f64>,
    /// How long the supported evidence must hold [s], and the force low-pass [s].
    window_s: f64,
    force_tau_s: f64,
    /// Whether a single impact sample counts (not on a failed accelerometer).
    impact_counts: bool,
    /// Vertical speed that counts as still [m/s].
    still_m_s: f64,
}

impl Default for LandDetector {
    fn default() -> Self {
        Self { supported_s: 0.0, force_lp: None, window_s: SUPPORTED_S, force_tau_s: FORCE_TAU_S, impact_counts: true, still_m_s: STILL_M_S }
    }
}

/// Which evidence ended the landing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Touchdown {
    Supported,
    Impact,
}

impl LandDetector {
    pub fn reset(&mut self) {
        *self = Self::default();
    }

    /// For a landing on a navigation that failed its consistency test (the EKF failsafe): no
    /// impact credit (one accelerometer sample of a failing sensor says nothing), and the
    /// supported evidence must hold [`CAUTIOUS_WINDOW_S`] with the force low-passed over 1 s —
    /// a missed touchdown only keeps a low collective on the skids, a false one drops the
    /// helicopter. Its vertical speed is the barometer's (see `baro_climb`), still below
    /// 0.3 m/s (that estimate's noise is ≈ 0.1 m/s).
    pub fn cautious() -> Self {
        Self { window_s: CAUTIOUS_WINDOW_S, force_tau_s: 1.0, impact_counts: false, still_m_s: 0.3, ..Self::default() }
    }

    /// For the end of an autorotation: the supported evidence only (the flare's cushion pulls
    /// the 1.3 g of a skid impact near the ground, in the air).
    pub fn supported_only() -> Self {
        Self { impact_counts: false, ..Self::default() }
    }

    /// One step of `dt_s`; `Some` once the evidence says the skids carry the helicopter.
    pub fn update(&mut self, i: &LandInputs, dt_s: f64) -> Option<Touchdown> {
        let f = i.specific_force_up_m_s2;
        let lp = match self.force_lp {
            Some(lp) if f.is_finite() => lp + (f - lp) * (dt_s / self.force_tau_s).min(1.0),
            Some(lp) => lp,
            None => if f.is_finite() { f } else { G_M_S2 },
        };
        self.force_lp = Some(lp);
        if self.impact_counts && self.impact(i) {
            return Some(Touchdown::Impact);
        }
        let supported = i.vz_ned_m_s.is_some_and(|vz| vz.abs() < self.still_m_s)
            && i.col_cmd < LOW_COLLECTIVE_FRACTION * i.hover_col
            && lp >= SUPPORTED_FORCE_FRACTION * G_M_S2;
        self.supported_s = if supported { self.supported_s + dt_s } else { 0.0 };
        (self.supported_s >= self.window_s).then_some(Touchdown::Supported)
    }

    /// The skids hit the ground the landing expects (see the module text).
    pub fn impact(&self, i: &LandInputs) -> bool {
        let near = match i.height_above_ground_m {
            Some(h) => h <= IMPACT_NEAR_GROUND_M,
            // No height information at all (EKF failsafe without a vertical estimate): the
            // impact is the only evidence there is.
            None => i.vz_ned_m_s.is_none(),
        };
        let not_climbing = i.vz_ned_m_s.is_none_or(|vz| vz > -0.2);
        near && not_climbing && i.specific_force_up_m_s2 > IMPACT_M_S2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.02;

    fn hover() -> LandInputs {
        LandInputs { vz_ned_m_s: Some(0.0), specific_force_up_m_s2: G_M_S2, col_cmd: 0.5, hover_col: 0.5, height_above_ground_m: Some(40.0) }
    }

    fn run(d: &mut LandDetector, i: &LandInputs, s: f64) -> Option<Touchdown> {
        let mut r = None;
        for _ in 0..(s / DT).round() as usize {
            r = r.or(d.update(i, DT));
        }
        r
    }

    #[test]
    fn a_pull_up_high_above_the_ground_is_no_impact() {
        let mut d = LandDetector::default();
        // 1.33 g at 48 m (what a fuzzed GUIDED sequence then LAND produced, issue 17).
        let i = LandInputs { specific_force_up_m_s2: 13.06, vz_ned_m_s: Some(0.76), height_above_ground_m: Some(48.8), ..hover() };
        assert_eq!(run(&mut d, &i, 2.0), None);
        // The same impact 1 m above the expected ground is the touchdown.
        let i = LandInputs { height_above_ground_m: Some(1.0), ..i };
        assert_eq!(d.update(&i, DT), Some(Touchdown::Impact));
        // Not while climbing away from it.
        let i = LandInputs { vz_ned_m_s: Some(-1.0), ..i };
        assert_eq!(LandDetector::default().update(&i, DT), None);
    }

    #[test]
    fn hovering_still_is_not_landed_whatever_the_height() {
        let mut d = LandDetector::default();
        for h in [40.0, 2.0, 0.1] {
            let i = LandInputs { height_above_ground_m: Some(h), ..hover() };
            assert_eq!(run(&mut d, &i, 5.0), None, "hover collective at {h} m");
        }
    }

    #[test]
    fn a_low_collective_in_the_air_falls_and_is_not_landed() {
        // In the air a collective at 80 % of hover gives ≈ 0.8 g and a growing descent.
        let mut d = LandDetector::default();
        let mut vz = 0.0;
        let mut found = None;
        for _ in 0..100 {
            let i = LandInputs { vz_ned_m_s: Some(vz), specific_force_up_m_s2: 0.8 * G_M_S2, col_cmd: 0.4, ..hover() };
            found = found.or(d.update(&i, DT));
            vz += 0.2 * G_M_S2 * DT;
        }
        assert_eq!(found, None);
    }

    #[test]
    fn the_ground_carrying_a_low_collective_is_landed_after_the_window() {
        let mut d = LandDetector::default();
        // Terrain 12 m above the planned ground: no impact credit, the support finds it.
        let i = LandInputs { col_cmd: 0.3, height_above_ground_m: Some(12.0), ..hover() };
        assert_eq!(run(&mut d, &i, SUPPORTED_S - 0.1), None);
        assert_eq!(run(&mut d, &i, 0.2), Some(Touchdown::Supported));
        // Any movement restarts the window.
        let mut d = LandDetector::default();
        run(&mut d, &i, 0.4);
        d.update(&LandInputs { vz_ned_m_s: Some(0.3), ..i }, DT);
        assert_eq!(run(&mut d, &i, 0.4), None);
    }

    #[test]
    fn a_cautious_detector_ignores_impacts_and_wants_three_seconds() {
        let mut d = LandDetector::cautious();
        let spike = LandInputs { specific_force_up_m_s2: 30.0, height_above_ground_m: Some(0.5), ..hover() };
        assert_eq!(d.update(&spike, DT), None);
        let i = LandInputs { col_cmd: 0.3, height_above_ground_m: Some(0.5), ..hover() };
        let mut d = LandDetector::cautious();
        assert_eq!(run(&mut d, &i, CAUTIOUS_WINDOW_S - 0.1), None);
        assert_eq!(run(&mut d, &i, 0.2), Some(Touchdown::Supported));
    }

    #[test]
    fn without_any_vertical_estimate_only_the_impact_counts() {
        let mut d = LandDetector::default();
        let i = LandInputs { vz_ned_m_s: None, height_above_ground_m: None, col_cmd: 0.3, ..hover() };
        assert_eq!(run(&mut d, &i, 3.0), None);
        assert_eq!(d.update(&LandInputs { specific_force_up_m_s2: 14.0, ..i }, DT), Some(Touchdown::Impact));
    }
}
