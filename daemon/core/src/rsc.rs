//! Rotor speed control (RSC) as TradHeli users know it from ArduPilot (AP_MotorsHeli_RSC,
//! H_RSC_* parameters): the motor output ramps from idle to the governor set point over the ramp
//! time after arming, a run-up timer says when the rotor has reached flight speed, takeoffs wait
//! for it; on disarm the output drops to idle and the rotor spools down.
//!
//! Same names and meanings as ArduPilot where they fit:
//! - H_RSC_MODE: 0 off (akro only: no motor channel; the helicopter's own governor is set by the
//!   pilot, as on the thesis's AkroHeli, sec. 2.2.2), 2 set point to an external governor (ESC or
//!   engine governor). ArduPilot's 1 (RC passthrough), 3 (throttle curve) and 4 (internal
//!   governor) are not offered.
//! - H_RSC_SETPOINT [%]: the output in flight (the governor's speed command).
//! - H_RSC_IDLE [%]: the output while disarmed / interlock off.
//! - H_RSC_RAMP_TIME [s]: idle → set point of the output.
//! - H_RSC_RUNUP_TIME [s]: the time the rotor needs to reach flight speed (≥ the ramp time); the
//!   run-up is complete when it has passed (ArduPilot: a timer, not a measurement) and, unlike
//!   ArduPilot, when an RPM sensor reads, also when the rotor is within 5 % of H_RSC_NOMINAL.
//! - H_RSC_CRITICAL [%]: below this share of the run-up (the timer running back after the output
//!   dropped) the run-up counts as lost.
//!
//! Pure: stepped with the core's dt, the RPM reading comes in with the sensor frame.

use crate::api::*;
use crate::flight_core::{Activity, FlightCore};

/// Rotor speed control mode (H_RSC_MODE).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RscMode {
    /// No motor channel (`ActuatorCmd::motor` = None): nothing to run up.
    #[default]
    Off = 0,
    /// Set point to an external governor (ArduPilot's H_RSC_MODE 2).
    Setpoint = 2,
}

/// H_RSC_* settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RscConfig {
    pub mode: RscMode,
    /// Output in flight, 0..1 (H_RSC_SETPOINT / 100).
    pub setpoint: f64,
    /// Output at idle, 0..1 (H_RSC_IDLE / 100).
    pub idle: f64,
    pub ramp_time_s: f64,
    pub runup_time_s: f64,
    /// Share of the run-up below which it counts as lost, 0..1 (H_RSC_CRITICAL / 100).
    pub critical: f64,
    /// Nominal rotor speed [rpm] the RPM sensor is compared with (app. B.1: 1650 rpm).
    pub nominal_rpm: f64,
}

impl RscConfig {
    /// ArduPilot's defaults (set point 70 %, idle 0, ramp 1 s, run-up 10 s, critical 50 %), mode
    /// off.
    pub const DEFAULT: RscConfig =
        RscConfig { mode: RscMode::Off, setpoint: 0.7, idle: 0.0, ramp_time_s: 1.0, runup_time_s: 10.0, critical: 0.5, nominal_rpm: 1650.0 };

    /// Every value finite and in range (a PARAM_SET of one value out of range is refused).
    pub fn validate(&self) -> Result<(), String> {
        let unit = |x: f64| x.is_finite() && (0.0..=1.0).contains(&x);
        if !(unit(self.setpoint) && unit(self.idle) && unit(self.critical)) {
            return Err("H_RSC_SETPOINT, H_RSC_IDLE and H_RSC_CRITICAL must be 0..100 %".into());
        }
        if !(self.ramp_time_s.is_finite() && self.ramp_time_s >= 0.0 && self.runup_time_s.is_finite() && self.runup_time_s >= 0.0) {
            return Err(format!("H_RSC_RAMP_TIME {} s and H_RSC_RUNUP_TIME {} s must be >= 0", self.ramp_time_s, self.runup_time_s));
        }
        if !(self.nominal_rpm.is_finite() && self.nominal_rpm > 0.0) {
            return Err(format!("nominal rotor speed {} rpm must be > 0", self.nominal_rpm));
        }
        Ok(())
    }

    /// The pairs ArduPilot checks before arming (the values may be set in any order): run-up ≥
    /// ramp, idle below the set point.
    pub fn prearm_failure(&self) -> Option<String> {
        if self.mode == RscMode::Off {
            return None;
        }
        if self.runup_time_s < self.ramp_time_s {
            return Some(format!("H_RSC_RUNUP_TIME {} s must be >= H_RSC_RAMP_TIME {} s", self.runup_time_s, self.ramp_time_s));
        }
        if self.idle >= self.setpoint {
            return Some(format!("H_RSC_IDLE {:.0} % must be below H_RSC_SETPOINT {:.0} %", 100.0 * self.idle, 100.0 * self.setpoint));
        }
        None
    }
}

impl Default for RscConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Where the rotor is (reported in telemetry).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotorState {
    /// Output at idle, the run-up at zero (on the ground, disarmed).
    Stopped,
    /// Output ramping / the run-up timer running.
    RunningUp,
    /// The run-up is complete: flight speed.
    Ready,
    /// Output at idle, the run-up timer running back (after disarm or an interlock cut).
    SpoolingDown,
}

/// How long an RPM reading stays current [µs] (the pre-arm check wants one at least this fresh).
pub const RPM_STALE_US: u64 = 1_000_000;
/// Share of the nominal speed the RPM sensor must read for the run-up to complete.
const RUNUP_RPM_SHARE: f64 = 0.95;
/// A reading above this share of the nominal speed on the ground, disarmed, is implausible.
const PLAUSIBLE_RPM_SHARE: f64 = 1.5;
/// Rotor speed below this share of nominal in flight, for [`UNDERSPEED_S`], is an underspeed:
/// the engine has failed or cannot give the power (ArduPilot's governor declares its underspeed
/// fault the same way, after 0.5 s out of its range).
const UNDERSPEED_SHARE: f64 = 0.9;
const UNDERSPEED_S: f64 = 0.5;

/// The rotor speed controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Rsc {
    cfg: RscConfig,
    /// Output ramp 0..1 (idle → set point).
    ramp: f64,
    /// Run-up estimate 0..1 (time-based, as ArduPilot's).
    runup: f64,
    runup_complete: bool,
    /// Last RPM reading and its time.
    rpm: Option<(f32, u64)>,
    /// Time the rotor has been under speed in flight [s] and whether that was announced.
    underspeed_s: f64,
    underspeed_told: bool,
}

impl Rsc {
    pub fn new(cfg: RscConfig) -> Self {
        Self { cfg, ramp: 0.0, runup: 0.0, runup_complete: cfg.mode == RscMode::Off, rpm: None, underspeed_s: 0.0, underspeed_told: false }
    }

    pub fn config(&self) -> &RscConfig {
        &self.cfg
    }

    /// A new configuration (PARAM_SET); the ramp and run-up state carry over.
    pub fn set_config(&mut self, cfg: RscConfig) {
        let was_off = self.cfg.mode == RscMode::Off;
        self.cfg = cfg;
        if cfg.mode == RscMode::Off {
            self.runup_complete = true;
        } else if was_off {
            self.runup_complete = false;
            self.ramp = 0.0;
            self.runup = 0.0;
        }
    }

    /// A rotor speed reading [rpm] at `time_us`.
    pub fn on_rpm(&mut self, rpm: f32, time_us: u64) {
        self.rpm = Some((rpm, time_us));
    }

    /// The reading, if one is current at `now_us`.
    pub fn rpm(&self, now_us: u64) -> Option<f32> {
        self.rpm.filter(|(_, t)| now_us.saturating_sub(*t) <= RPM_STALE_US).map(|(r, _)| r)
    }

    /// One tick: `interlock` = the rotor should turn (armed and not cut). Returns true when the
    /// run-up completed in this tick (the caller announces it).
    pub fn update(&mut self, interlock: bool, now_us: u64, dt_s: f64) -> bool {
        if self.cfg.mode == RscMode::Off {
            self.runup_complete = true;
            return false;
        }
        let step = |t: f64| if t > 0.0 { dt_s / t } else { 1.0 };
        let was_complete = self.runup_complete;
        if interlock {
            self.ramp = (self.ramp + step(self.cfg.ramp_time_s)).min(1.0);
            // The run-up timer runs while the output is above idle (ArduPilot: from the ramp).
            self.runup = (self.runup + step(self.cfg.runup_time_s)).min(1.0);
            let rpm_ok = match self.rpm(now_us) {
                Some(r) => r as f64 >= RUNUP_RPM_SHARE * self.cfg.nominal_rpm,
                None => true,
            };
            if self.runup >= 1.0 && rpm_ok {
                self.runup_complete = true;
            }
        } else {
            // The output drops to idle at once (ArduPilot: interlock off → idle); the rotor
            // slows over about its run-up time.
            self.ramp = 0.0;
            self.runup = (self.runup - step(self.cfg.runup_time_s)).max(0.0);
        }
        if self.runup_complete && self.runup < self.cfg.critical {
            self.runup_complete = false;
        }
        !was_complete && self.runup_complete
    }

    /// Underspeed watch in flight: true once when the RPM reading has stayed below 90 % of
    /// nominal for 0.5 s with the run-up complete (an engine failure, or not enough power); it
    /// re-arms when the speed is back. The caller announces it (the autorotation has its own,
    /// faster watch: `autorotation::EngineOutDetector`).
    pub fn underspeed(&mut self, flying: bool, now_us: u64, dt_s: f64) -> Option<f32> {
        let low = match self.rpm(now_us) {
            Some(r) if flying && self.runup_complete && (r as f64) < UNDERSPEED_SHARE * self.cfg.nominal_rpm => Some(r),
            _ => None,
        };
        match low {
            Some(r) => {
                self.underspeed_s += dt_s;
                if self.underspeed_s >= UNDERSPEED_S && !self.underspeed_told {
                    self.underspeed_told = true;
                    return Some(r);
                }
            }
            None => {
                self.underspeed_s = 0.0;
                self.underspeed_told = false;
            }
        }
        None
    }

    /// The motor output 0..1 (`None` when off: no motor channel).
    pub fn output(&self) -> Option<f64> {
        match self.cfg.mode {
            RscMode::Off => None,
            RscMode::Setpoint => Some(self.cfg.idle + (self.cfg.setpoint - self.cfg.idle) * self.ramp),
        }
    }

    pub fn runup_complete(&self) -> bool {
        self.runup_complete
    }

    /// Seconds of run-up left (0 when complete; the timer's share, at least one tick while an
    /// RPM sensor still reads low).
    pub fn runup_left_s(&self) -> f64 {
        if self.runup_complete {
            0.0
        } else {
            ((1.0 - self.runup) * self.cfg.runup_time_s).max(0.0)
        }
    }

    pub fn state(&self) -> RotorState {
        if self.runup_complete && self.ramp > 0.0 || self.cfg.mode == RscMode::Off {
            RotorState::Ready
        } else if self.ramp > 0.0 {
            RotorState::RunningUp
        } else if self.runup > 0.0 {
            RotorState::SpoolingDown
        } else {
            RotorState::Stopped
        }
    }

    /// Pre-arm: with a motor channel, a current and plausible RPM reading (None: no check or
    /// passed; Some(reason)).
    pub fn prearm_failure(&self, now_us: u64) -> Option<String> {
        if let Some(why) = self.cfg.prearm_failure() {
            return Some(why);
        }
        if self.cfg.mode == RscMode::Off {
            return None;
        }
        match self.rpm(now_us) {
            None => Some("no rotor speed reading (RPM sensor)".into()),
            Some(r) if !(r.is_finite() && r >= 0.0) || r as f64 > PLAUSIBLE_RPM_SHARE * self.cfg.nominal_rpm => {
                Some(format!("implausible rotor speed reading {r:.0} rpm (nominal {:.0})", self.cfg.nominal_rpm))
            }
            Some(_) => None,
        }
    }
}


/// The rotor speed control as the core reports it (telemetry).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RotorStatus {
    pub mode: RscMode,
    pub state: RotorState,
    /// Current RPM reading [rpm], if one is fresh.
    pub rpm: Option<f32>,
    pub runup_complete: bool,
    /// Seconds of run-up left (0 when complete).
    pub runup_left_s: f64,
    /// Motor output 0..1 (None: no motor channel).
    pub output: Option<f64>,
}

impl Default for RotorState {
    fn default() -> Self {
        RotorState::Stopped
    }
}

impl Rsc {
    pub fn status(&self, now_us: u64) -> RotorStatus {
        RotorStatus {
            mode: self.cfg.mode,
            state: self.state(),
            rpm: self.rpm(now_us),
            runup_complete: self.runup_complete,
            runup_left_s: self.runup_left_s(),
            output: self.output(),
        }
    }
}

/// The flight core's side: interlock = armed, the motor output into the actuator command, the
/// run-up announced, takeoffs gated by it, an AUTO start deferred until it is complete.
impl FlightCore {
    /// Step 6b of `step`: after the servo commands of this tick.
    pub(crate) fn rotor_tick(&mut self) {
        // An autorotation cuts the interlock: the output at idle (the engine failed, or idled
        // for training; ArduPilot's autorotation idles the throttle the same way).
        let interlock = self.armed && !self.autorotating();
        let completed = self.rsc.update(interlock, self.time_us, self.cfg.dt_s);
        self.actuators.motor = self.rsc.output().map(|v| v as f32);
        if completed {
            self.text(severity::INFO, "Rotor run-up complete".into());
        }
        let flying = self.armed && self.landed != LandedState::OnGround;
        if let Some(rpm) = self.rsc.underspeed(flying, self.time_us, self.cfg.dt_s) {
            let share = 100.0 * rpm as f64 / self.rsc.config().nominal_rpm;
            let then = if self.autorotating() { "autorotating" } else if self.cfg.autorotation.enabled { "no autorotation in this mode" } else { "AROT_ENABLE 0: no autorotation" };
            self.text(severity::CRITICAL, format!("Rotor underspeed: {rpm:.0} rpm ({share:.0} %): engine failure? ({then})"));
        }
        if !self.armed || self.mode != FlightMode::Auto {
            self.auto_after_runup = false;
        }
        if self.auto_after_runup && self.rsc.runup_complete() {
            self.auto_after_runup = false;
            if let Err(e) = self.start_mission() {
                self.text(severity::WARNING, format!("AUTO: mission not started: {}", e.reason));
            }
        }
    }

    /// A takeoff (NAV_TAKEOFF, GUIDED) is refused until the rotor has run up (TEMPORARILY_REJECTED:
    /// try again in the time given).
    pub(crate) fn rotor_ready_for_takeoff(&self) -> Result<(), CommandError> {
        if self.rsc.runup_complete() {
            return Ok(());
        }
        let reason = match self.rsc.rpm(self.time_us) {
            Some(r) if self.rsc.runup_left_s() == 0.0 => format!("Takeoff refused: rotor at {r:.0} rpm, below 95 % of {:.0}", self.rsc.config().nominal_rpm),
            _ => format!("Takeoff refused: rotor run-up {:.1} s left", self.rsc.runup_left_s()),
        };
        Err(CommandError::new(Refusal::TemporarilyRejected, reason))
    }

    /// An AUTO start on the ground during the run-up: the mission starts when it completes
    /// (ArduPilot's heli AUTO takeoff waits on the ground the same way). True when deferred.
    pub(crate) fn wait_for_runup(&mut self) -> bool {
        if self.rsc.runup_complete() || self.landed != LandedState::OnGround {
            return false;
        }
        if !self.auto_after_runup {
            self.text(severity::INFO, format!("AUTO: mission starts after the rotor run-up ({:.1} s left)", self.rsc.runup_left_s()));
        }
        self.auto_after_runup = true;
        self.activity = Activity::Ground;
        true
    }

    /// CoreCommand::SetRsc.
    pub(crate) fn set_rsc(&mut self, c: RscConfig) -> Result<(), CommandError> {
        c.validate().map_err(|r| CommandError::new(Refusal::Failed, r))?;
        if self.armed && c != self.cfg.rsc {
            return Err(CommandError::new(Refusal::Denied, "armed: change H_RSC_* disarmed, on the ground"));
        }
        self.rsc.set_config(c);
        self.cfg.rsc = c;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.02;

    fn on() -> RscConfig {
        RscConfig { mode: RscMode::Setpoint, ..RscConfig::DEFAULT }
    }

    #[test]
    fn off_has_no_motor_channel_and_is_always_ready() {
        let mut r = Rsc::new(RscConfig::DEFAULT);
        assert!(!r.update(false, 0, DT));
        assert_eq!(r.output(), None);
        assert!(r.runup_complete() && r.prearm_failure(0).is_none() && r.state() == RotorState::Ready);
    }

    #[test]
    fn ramp_then_runup_then_spool_down() {
        let mut r = Rsc::new(on());
        assert_eq!(r.output(), Some(0.0));
        assert_eq!(r.state(), RotorState::Stopped);
        let mut t_us = 0;
        let mut done_at = None;
        for k in 1..=600 {
            t_us += 20_000;
            if r.update(true, t_us, DT) {
                done_at = Some(k as f64 * DT);
            }
            if k == 25 {
                // Half the 1 s ramp: half-way to the set point; run-up 9.5 s left.
                assert!((r.output().unwrap() - 0.35).abs() < 1e-9, "{:?}", r.output());
                assert!((r.runup_left_s() - 9.5).abs() < 1e-6 && r.state() == RotorState::RunningUp);
            }
        }
        let done_at = done_at.expect("run-up completes");
        assert!((done_at - 10.0).abs() < 0.03, "{done_at}");
        assert!(r.runup_complete() && r.state() == RotorState::Ready && r.output() == Some(0.7));
        // Disarm: idle at once, the run-up is lost below 50 % (5 s later).
        let mut lost_at = None;
        for k in 1..=600 {
            t_us += 20_000;
            r.update(false, t_us, DT);
            if lost_at.is_none() && !r.runup_complete() {
                lost_at = Some(k as f64 * DT);
            }
        }
        assert_eq!(r.output(), Some(0.0));
        assert!((lost_at.unwrap() - 5.0).abs() < 0.03, "{lost_at:?}");
        assert_eq!(r.state(), RotorState::Stopped);
    }

    #[test]
    fn runup_waits_for_the_rpm_sensor_when_it_reads() {
        let mut r = Rsc::new(on());
        let mut t_us = 0;
        for _ in 0..600 {
            t_us += 20_000;
            r.on_rpm(1200.0, t_us);
            r.update(true, t_us, DT);
        }
        assert!(!r.runup_complete() && r.runup_left_s() == 0.0, "the timer ran out, the rotor is slow");
        r.on_rpm(1640.0, t_us);
        assert!(r.update(true, t_us + 20_000, DT));
    }

    #[test]
    fn prearm_wants_a_fresh_plausible_reading() {
        let mut r = Rsc::new(on());
        assert!(r.prearm_failure(0).unwrap().contains("no rotor speed reading"));
        r.on_rpm(0.0, 1_000_000);
        assert_eq!(r.prearm_failure(1_500_000), None);
        assert!(r.prearm_failure(2_100_000).unwrap().contains("no rotor speed reading"), "stale");
        r.on_rpm(5000.0, 2_200_000);
        assert!(r.prearm_failure(2_200_000).unwrap().contains("implausible"));
    }

    #[test]
    fn underspeed_is_told_once_after_half_a_second_in_flight() {
        let mut r = Rsc::new(RscConfig::DEFAULT);
        let mut told = Vec::new();
        for k in 0..100u64 {
            let t = k * 20_000;
            r.on_rpm(if k < 10 { 1650.0 } else { 1400.0 }, t);
            if let Some(rpm) = r.underspeed(true, t, DT) {
                told.push((k, rpm));
            }
        }
        // Low from tick 10; 0.5 s = 25 ticks later, once.
        assert_eq!(told, vec![(34, 1400.0)]);
        // On the ground it is no underspeed (a spool-down).
        let mut g = Rsc::new(RscConfig::DEFAULT);
        assert!((0..100u64).all(|k| {
            g.on_rpm(100.0, k * 20_000);
            g.underspeed(false, k * 20_000, DT).is_none()
        }));
    }

    #[test]
    fn config_is_validated() {
        assert!(on().validate().is_ok());
        assert!(RscConfig { setpoint: f64::NAN, ..on() }.validate().is_err());
        assert!(RscConfig { runup_time_s: -1.0, ..on() }.validate().is_err());
        // The pairs are pre-arm checks (ArduPilot), whatever order they were set in.
        let r = Rsc::new(RscConfig { runup_time_s: 0.5, ..on() });
        assert!(r.prearm_failure(0).unwrap().contains("H_RSC_RUNUP_TIME"));
        let r = Rsc::new(RscConfig { idle: 0.8, ..on() });
        assert!(r.prearm_failure(0).unwrap().contains("H_RSC_IDLE"));
        assert!(RscConfig { idle: 0.8, ..RscConfig::DEFAULT }.prearm_failure().is_none(), "off: not checked");
    }
}
