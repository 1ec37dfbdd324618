//! Public API of the flight core: configuration, commands, events and status.
//!
//! The daemon (akrod) and the lockstep harness drive the core only through [`FlightCore`]
//! (`command`, `step`, `status`, `take_events`). All types here are plain data; the core never
//! reads a clock: the [`SensorFrame`] timestamp is the time.

use akro_frames::{ActuatorCmd, GeoHome};
use std::fmt;

/// What the core does when the GCS link is lost while airborne (GCS failsafe). The
/// discriminants are the daemon's FS_GCS_ACTION values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GcsLossAction {
    /// Keep flying the current mode (mission continues, hover holds).
    Continue = 0,
    /// Position hold at the current point.
    Hold = 1,
    /// Return to launch at the current altitude, then land.
    Rtl = 2,
    /// Land vertically here.
    Land = 3,
}

/// Failsafe settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailsafeConfig {
    /// Action on GCS link loss (also settable by [`CoreCommand::SetGcsLossAction`]).
    pub gcs_loss_action: GcsLossAction,
    /// Vertical speed of the blind descent when the EKF solution is invalid [m/s] (attitude held
    /// level, heave loop on the barometric/accelerometer estimate, or open loop if that is gone too).
    pub ekf_fail_descent_m_s: f64,
    /// Seconds the EKF may be invalid before the failsafe triggers (short dropouts are ridden out).
    pub ekf_fail_delay_s: f64,
    /// EKF consistency (ArduPilot FS_EKF_THRESH): the solution counts as bad when at least two
    /// of the velocity, horizontal position and compass innovation test ratios (the √ that
    /// EKF_STATUS_REPORT reports as "variance") reach this; 1 = only when measurements are
    /// rejected outright.
    pub ekf_variance_threshold: f64,
}

impl FailsafeConfig {
    /// The defaults: the one declaration, also of the daemon's FS_GCS_ACTION, FS_EKF_DESCENT,
    /// FS_EKF_DELAY and FS_EKF_THRESH defaults (param_table.rs reads them).
    pub const DEFAULT: FailsafeConfig = FailsafeConfig {
        gcs_loss_action: GcsLossAction::Hold,
        ekf_fail_descent_m_s: 0.5,
        ekf_fail_delay_s: 1.0,
        ekf_variance_threshold: 0.8,
    };
}

impl Default for FailsafeConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Limits of the manual and guided modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitsConfig {
    /// Stabilize (attitude) mode: full stick = this roll/pitch angle [rad].
    pub stick_max_tilt_rad: f64,
    /// Stabilize/acro: full yaw stick = this yaw rate [rad/s]; acro: full roll/pitch stick rate.
    pub stick_max_rate_rad_s: f64,
    /// Stabilize: full throttle deflection from mid = this climb rate [m/s].
    pub stick_max_climb_m_s: f64,
    /// Highest takeoff / guided altitude above home [m].
    pub max_alt_m: f64,
    /// Takeoff and landing vertical speed [m/s].
    pub vertical_speed_m_s: f64,
    /// Cruise speed for guided repositioning and RTL [m/s].
    pub cruise_speed_m_s: f64,
    /// Highest speed accepted by ChangeSpeed [m/s]: an upper bound on top of the trajectory
    /// compiler's own airframe limit. Whatever this says, ChangeSpeed above the level-flight
    /// cruise limit (25.6 m/s, akro-traj) is refused at once (NOTES: envelope ≤ 35 m/s
    /// forward, reachable only in a dive).
    pub max_speed_m_s: f64,
    /// Weathervane (ArduPilot WVANE_ENABLE/WVANE_GAIN, PX4 WV_GAIN) in a position hold: yaw
    /// rate [rad/s] per rad of roll the position loop adds beyond the nominal attitude, which
    /// turns the nose into the wind; 0 = off, the heading is held. At most `MAX_WEATHERVANE_GAIN`.
    pub weathervane_gain: f64,
    /// Gain on the velocity loops (7.22) in a position hold (the same holds as the weathervane):
    /// 1 = the thesis loops (crossover 0.68 rad/s); the default 1.75 (chosen from the hover
    /// figures of 1, 1.5, 1.75, 2: at 2 the default-GPS hover's attitude error passes 0.02 rad).
    /// The position loops cross over at 0.22–0.32 rad/s, only 2–3× below the velocity loops, and
    /// the cascade amplifies the estimate's wander at 0.3–1.2 rad/s (|S| ≈ 1.7 there, measured):
    /// a faster velocity loop damps it. Out of the holds (trajectories, fades around aerobatics)
    /// the synthesised loops fly unchanged. Ramped in and out over `HOLD_VEL_GAIN_RAMP_S`; at most
    /// `MAX_HOLD_VEL_GAIN`.
    pub hold_vel_gain: f64,
    /// Guidance through the aerobatic maneuvers (issue 16, `maneuver_tracking.rs`): false = the
    /// thesis's open loop (8.3.4: attitude loop on the planned attitude, open-loop collective,
    /// path re-anchored afterwards); true = the whole reference R* tracked (position and velocity
    /// errors in the reference body frame corrected through attitude and collective).
    pub maneuver_tracking: bool,
}

impl LimitsConfig {
    /// Default full-stick tilt [deg]: the daemon's LIM_TILT_DEG carries it in degrees.
    pub const DEFAULT_TILT_DEG: f64 = 28.6;
    /// Default full-stick rate [deg/s]: the daemon's LIM_RATE_DPS carries it in deg/s.
    pub const DEFAULT_RATE_DPS: f64 = 86.0;
    /// The defaults: the one declaration, also of the daemon's LIM_*, WPNAV_SPEED and
    /// WVANE_GAIN defaults (param_table.rs reads them).
    pub const DEFAULT: LimitsConfig = LimitsConfig {
        stick_max_tilt_rad: Self::DEFAULT_TILT_DEG.to_radians(),
        stick_max_rate_rad_s: Self::DEFAULT_RATE_DPS.to_radians(),
        stick_max_climb_m_s: 2.0,
        max_alt_m: 120.0,
        vertical_speed_m_s: 1.0,
        cruise_speed_m_s: 5.0,
        max_speed_m_s: 35.0,
        weathervane_gain: 0.0,
        hold_vel_gain: 1.75,
        maneuver_tracking: false,
    };
}

impl Default for LimitsConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// `Ok` when `v` is finite and in (0, max]; otherwise the field and the reason.
/// The first field of `fields` (name, value, upper bound) outside (0, max], with the reason.
pub(crate) fn first_out_of_range(fields: &[(&'static str, f64, f64)]) -> Option<(&'static str, String)> {
    fields
        .iter()
        .find(|(_, v, max)| !(v.is_finite() && *v > 0.0 && v <= max))
        .map(|&(field, v, max)| (field, format!("{v} is outside (0, {max}]")))
}

fn check_fields(fields: &[(&'static str, f64, f64)]) -> Result<(), CommandError> {
    match first_out_of_range(fields) {
        None => Ok(()),
        Some((field, reason)) => Err(CommandError::new(Refusal::Failed, format!("{field}: {reason}"))),
    }
}

impl FailsafeConfig {
    /// Every field with its upper bound (all must lie in (0, max]): the one declaration that
    /// `validate` and `FlightCore::new` check.
    pub(crate) fn bounded_fields(&self) -> [(&'static str, f64, f64); 3] {
        [
            ("failsafe.ekf_fail_descent_m_s", self.ekf_fail_descent_m_s, 3.0),
            ("failsafe.ekf_fail_delay_s", self.ekf_fail_delay_s, 30.0),
            ("failsafe.ekf_variance_threshold", self.ekf_variance_threshold, 1.0),
        ]
    }

    /// Range check of every field (the same bounds `FlightCore::new` applies); the error names
    /// the first bad field.
    pub fn validate(&self) -> Result<(), CommandError> {
        check_fields(&self.bounded_fields())
    }
}

impl LimitsConfig {
    /// Upper bound of `stick_max_rate_rad_s` [rad/s] (the gyros clip at 2.12 rad/s): the one
    /// declaration, also of the daemon's LIM_RATE_DPS range.
    pub const MAX_STICK_RATE_RAD_S: f64 = 2.0;
    /// Upper bound of `weathervane_gain` [1/s].
    pub const MAX_WEATHERVANE_GAIN: f64 = 2.0;
    /// Upper bound of `hold_vel_gain` (at 3 the hover starts to shake: attitude error RMS
    /// 0.19 rad, measured).
    pub const MAX_HOLD_VEL_GAIN: f64 = 2.5;
    /// Time over which the hold gain ramps between 1 and `hold_vel_gain` [s].
    pub const HOLD_VEL_GAIN_RAMP_S: f64 = 2.0;

    /// Every field with its upper bound (all must lie in (0, max]): the one declaration that
    /// `validate` and `FlightCore::new` check.
    pub(crate) fn bounded_fields(&self) -> [(&'static str, f64, f64); 8] {
        [
            ("limits.stick_max_tilt_rad", self.stick_max_tilt_rad, 1.2),
            ("limits.stick_max_rate_rad_s", self.stick_max_rate_rad_s, Self::MAX_STICK_RATE_RAD_S),
            ("limits.stick_max_climb_m_s", self.stick_max_climb_m_s, 5.0),
            ("limits.max_alt_m", self.max_alt_m, 1000.0),
            ("limits.vertical_speed_m_s", self.vertical_speed_m_s, 3.0),
            ("limits.cruise_speed_m_s", self.cruise_speed_m_s, 35.0),
            ("limits.max_speed_m_s", self.max_speed_m_s, 35.0),
            ("limits.hold_vel_gain", self.hold_vel_gain, Self::MAX_HOLD_VEL_GAIN),
        ]
    }

    /// Range check of every field (the same bounds `FlightCore::new` applies); the error names
    /// the first bad field. The weathervane gain may be 0 (off).
    pub fn validate(&self) -> Result<(), CommandError> {
        check_fields(&self.bounded_fields())?;
        let g = self.weathervane_gain;
        if !(g.is_finite() && (0.0..=Self::MAX_WEATHERVANE_GAIN).contains(&g)) {
            return Err(CommandError::new(
                Refusal::Failed,
                format!("limits.weathervane_gain = {g} outside [0, {}]", Self::MAX_WEATHERVANE_GAIN),
            ));
        }
        Ok(())
    }
}

/// Configuration of the flight core.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreConfig {
    /// Control period [s]: one `step` per IMU sample (0.02 s at the 50 Hz of the thesis).
    pub dt_s: f64,
    pub home: GeoHome,
    pub failsafe: FailsafeConfig,
    pub limits: LimitsConfig,
    /// Rotor speed control (H_RSC_*; off by default: no motor channel).
    pub rsc: crate::rsc::RscConfig,
    /// Autorotation (AROT_*; on by default).
    pub autorotation: crate::autorotation::AutorotationConfig,
}

impl Default for CoreConfig {
    fn default() -> Self {
        Self {
            dt_s: 0.02,
            home: GeoHome::DEFAULT,
            failsafe: FailsafeConfig::default(),
            limits: LimitsConfig::default(),
            rsc: crate::rsc::RscConfig::DEFAULT,
            autorotation: crate::autorotation::AutorotationConfig::DEFAULT,
        }
    }
}

/// Flight modes. The numbers are the `custom_mode` values that pymavlink/MAVProxy map for
/// helicopters (ArduCopter's), NOTES §3. `Bypass` = 100 is ours: ArduCopter does not use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum FlightMode {
    /// Attitude held to stick references (thesis 8.1.1); throttle stick commands climb rate.
    Stabilize = 0,
    /// Body rates from the sticks.
    Acro = 1,
    /// Fly the loaded mission.
    Auto = 3,
    /// Hover at a point set by Reposition / Takeoff.
    Guided = 4,
    /// Position hold at the point where the mode was entered (a hover trajectory).
    Loiter = 5,
    /// Return to home at the current altitude, then land.
    Rtl = 6,
    /// Vertical descent here, touchdown, disarm.
    Land = 9,
    /// Position hold (same behaviour as Loiter here).
    PosHold = 16,
    /// Autorotation (ArduCopter heli's AUTOROTATE, 26): entered by itself on an engine failure
    /// in flight, or selected in flight for training (the engine idled, H_RSC_MODE 2).
    Autorotate = 26,
    /// Manual bypass: sticks straight to the servos (safety-pilot switch, identification flights).
    Bypass = 100,
}

impl FlightMode {
    pub const ALL: [FlightMode; 10] = [
        FlightMode::Stabilize,
        FlightMode::Acro,
        FlightMode::Auto,
        FlightMode::Guided,
        FlightMode::Loiter,
        FlightMode::Rtl,
        FlightMode::Land,
        FlightMode::PosHold,
        FlightMode::Autorotate,
        FlightMode::Bypass,
    ];

    /// The `custom_mode` number.
    pub fn custom_mode(self) -> u32 {
        self as u32
    }

    /// The mode for a `custom_mode` number, if it is one of ours.
    pub fn from_custom_mode(n: u32) -> Option<FlightMode> {
        Self::ALL.iter().copied().find(|m| m.custom_mode() == n)
    }

    /// Upper-case name as MAVProxy prints it.
    pub fn name(self) -> &'static str {
        match self {
            FlightMode::Stabilize => "STABILIZE",
            FlightMode::Acro => "ACRO",
            FlightMode::Auto => "AUTO",
            FlightMode::Guided => "GUIDED",
            FlightMode::Loiter => "LOITER",
            FlightMode::Rtl => "RTL",
            FlightMode::Land => "LAND",
            FlightMode::PosHold => "POSHOLD",
            FlightMode::Autorotate => "AUTOROTATE",
            FlightMode::Bypass => "BYPASS",
        }
    }

    /// Whether the mode needs a valid position estimate (the navigated modes).
    pub fn needs_position(self) -> bool {
        matches!(
            self,
            FlightMode::Auto
                | FlightMode::Guided
                | FlightMode::Loiter
                | FlightMode::Rtl
                | FlightMode::Land
                | FlightMode::PosHold
                | FlightMode::Autorotate
        )
    }
}

impl fmt::Display for FlightMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Landed state (MAVLink EXTENDED_SYS_STATE: see [`LandedState::mav_landed_state`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LandedState {
    #[default]
    OnGround,
    TakingOff,
    InAir,
    Landing,
}

impl LandedState {
    /// MAV_LANDED_STATE: ON_GROUND 1, IN_AIR 2, TAKEOFF 3, LANDING 4.
    pub fn mav_landed_state(self) -> u8 {
        match self {
            LandedState::OnGround => 1,
            LandedState::InAir => 2,
            LandedState::TakingOff => 3,
            LandedState::Landing => 4,
        }
    }
}

/// Pilot sticks (RC or MANUAL_CONTROL): roll, pitch, yaw in [−1, 1], throttle in [0, 1].
/// Positive roll = right, positive pitch = nose up (pull), positive yaw = nose right.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sticks {
    pub roll: f32,
    pub pitch: f32,
    pub throttle: f32,
    pub yaw: f32,
}

/// A command to the core (from the GCS via the daemon, or from a test).
#[derive(Debug, Clone)]
pub enum CoreCommand {
    /// Arm (pre-arm checks must pass; on the ground only).
    Arm,
    /// Disarm (on the ground only).
    Disarm,
    /// Disarm anywhere, immediately (MAV_CMD_COMPONENT_ARM_DISARM p2 = 21196).
    ForceDisarm,
    SetMode(FlightMode),
    /// Vertical climb to `alt_m` above home from the ground or hover (GUIDED takeoff).
    Takeoff {
        alt_m: f64,
    },
    /// Land here (= SetMode(Land)).
    Land,
    /// Return to launch (= SetMode(Rtl)).
    Rtl,
    /// Replace the mission by its items (NED already, seq == index, a QGC WPL home line
    /// included): the core compiles them now (`akro_traj::compile_mission`, refusing with the
    /// compiler's reason; refused while the mission is being flown) and recompiles from the
    /// then-current pose when AUTO starts, so a mission uploaded on the ground can be started
    /// from hover. The daemon and the closed-loop tests both load missions this way.
    LoadMissionItems(Vec<akro_traj::MissionItem>),
    ClearMission,
    /// Start the mission (switches to AUTO) at `first_item` (MAV_CMD_MISSION_START p1).
    MissionStart {
        first_item: u16,
    },
    /// MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT: flying the mission, continue at that item
    /// now (recompiled from the current pose); otherwise where AUTO starts next time.
    SetMissionCurrent(u16),
    /// DO_CHANGE_SPEED in GUIDED/RTL (missions carry their speeds in the compiled trajectory).
    /// Above `limits.max_speed_m_s` → `Refusal::Failed`; above what the trajectory compiler
    /// accepts for a level leg (cruise limit 25.6 m/s) → `Refusal::Denied` with its reason.
    ChangeSpeed {
        speed_m_s: f64,
    },
    /// DO_REPOSITION / SET_POSITION_TARGET: fly to this NED point and hover with this yaw (GUIDED).
    Reposition {
        pos_ned_m: [f64; 3],
        yaw_rad: f64,
    },
    /// Latest pilot sticks (STABILIZE, ACRO, BYPASS).
    Sticks(Sticks),
    /// The daemon's GCS link supervision: `connected = false` triggers the GCS failsafe action.
    GcsLink {
        connected: bool,
    },
    SetGcsLossAction(GcsLossAction),
    /// The daemon's plant-link supervision (`--board`: the flight board / sim-plant link).
    /// `ok = false` (no sensor frame for > 100 ms) raises [`FailsafeKind::PlantLink`]: the
    /// pre-arm check "plant_link" refuses arming; `ok = true` clears it. The core cannot fly
    /// without frames, so nothing else changes (the board bridge's own failsafe acts).
    PlantLink {
        ok: bool,
    },
    /// Replace the limits at run time (LIM_* parameters). Validated like `FlightCore::new`
    /// (non-finite or out-of-range field → `Refusal::Failed` naming the field; nothing changes).
    /// Applied at once, so the next tick and the next command use them: takeoff/reposition
    /// altitude and ChangeSpeed checks, stick scaling (the stick reference restarts from the
    /// current attitude, as at mode entry), and the guided/RTL speed set-point (set to the new
    /// cruise speed when that changed, clamped to the new maximum speed). A trajectory being
    /// flown (mission, takeoff, goto, RTL, land) is NOT recompiled: it keeps the speeds and
    /// altitudes it was compiled with; the new limits apply from the next compile.
    SetLimits(LimitsConfig),
    /// Replace the failsafe settings at run time (FS_EKF_*, and the GCS loss action). Validated
    /// like `FlightCore::new` (→ `Refusal::Failed` naming the field; nothing changes); applied
    /// from the next tick: an EKF outage already running is timed against the new delay, and an
    /// active EKF failsafe descends at the new speed.
    SetFailsafe(FailsafeConfig),
    /// Replace the rotor speed control settings (H_RSC_*). Validated (→ `Refusal::Failed` with
    /// the reason); refused while armed (ArduPilot changes them on the ground only).
    SetRsc(crate::rsc::RscConfig),
    /// AROT_* (any time; an autorotation under way keeps the settings it started with).
    SetAutorotation(crate::autorotation::AutorotationConfig),
    /// Start the identification sweep (thesis 5.2, eqs. 5.4–5.7): Δu is added to the one channel
    /// on top of what the active mode commands (BYPASS: the pilot's sticks; otherwise the
    /// controllers' output), before the servo clip. Refused (`Denied`) when disarmed, on the
    /// ground, during an aerobatic maneuver (f_akro > 0), in LAND/RTL, with a failsafe active or
    /// while a sweep runs; a bad configuration is `Failed` naming the field. The sweep stops by
    /// itself at 2·t1 ([`CoreEvent::IdentFinished`]) and is aborted on disarm, LAND/RTL, a
    /// failsafe, touchdown or the start of a maneuver ([`CoreEvent::IdentAborted`]).
    StartIdent(crate::ident::ChirpConfig),
    /// Stop the sweep now (`IdentAborted`, "stopped by command"); nothing running: no-op.
    StopIdent,
    /// Replace the geofence zones (local NED about home; the daemon converts the uploaded
    /// MAV_MISSION_TYPE_FENCE items). Invalid geometry → `Failed` naming the zone.
    SetFence(crate::geofence::FenceGeometry),
    /// Replace the fence settings (FENCE_* parameters, DO_FENCE_ENABLE); validated first.
    SetFenceConfig(crate::geofence::FenceConfig),
    /// Replace the rally points (local NED): RTL flies to the nearest of home and these.
    SetRallyPoints(Vec<[f64; 3]>),
    /// MAV_CMD_DO_ORBIT (GUIDED, airborne): circle about `center_ned_m` (NaN x/y: here, NaN z:
    /// the current altitude) at `radius_m` (+ clockwise seen from above, as MAVLink) for `turns`
    /// circles at `speed_m_s` (NaN: the cruise speed; the circle's bank and yaw-rate limits cap
    /// it), compiled from the current pose as a NAV_LOITER_TURNS, then hover. `heading_mode` as
    /// NAV_LOITER_TURNS p2: 0 nose forward (tangent), 1 nose to the centre, 2 tail to the centre,
    /// 3 constant heading. Bad values → `Refusal::Failed` with the compiler's reason.
    Orbit {
        center_ned_m: [f64; 3],
        radius_m: f64,
        speed_m_s: f64,
        turns: f64,
        heading_mode: u8,
    },
    /// The deterministic start (`akrod --arm-at`): at the first step at or after `time_us` of
    /// sensor time, arm and start the mission from its first item (what a GCS sends), inside the
    /// step, so that every plant gets the commands between the same two steps. A refusal is said
    /// (STATUSTEXT CRITICAL) and kept for `FlightCore::take_start_refusal`.
    StartAt { time_us: u64 },
}

/// Why a command was refused (maps onto MAV_RESULT).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refusal {
    /// Not allowed in this state (e.g. arming with failing pre-arm checks).
    Denied,
    /// Not now, maybe later (e.g. the EKF is still aligning).
    TemporarilyRejected,
    /// The core does not implement it.
    Unsupported,
    /// Parameters invalid or execution failed.
    Failed,
}

impl Refusal {
    /// MAV_RESULT: TEMPORARILY_REJECTED 1, DENIED 2, UNSUPPORTED 3, FAILED 4.
    pub fn mav_result(self) -> u8 {
        use akro_traj::results::command::*;
        match self {
            Refusal::TemporarilyRejected => TEMPORARILY_REJECTED,
            Refusal::Denied => DENIED,
            Refusal::Unsupported => UNSUPPORTED,
            Refusal::Failed => FAILED,
        }
    }
}

/// A refused command: kind and a human-readable reason (the daemon sends it as STATUSTEXT).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CommandError {
    pub kind: Refusal,
    pub reason: String,
}

impl CommandError {
    pub fn new(kind: Refusal, reason: impl Into<String>) -> Self {
        Self {
            kind,
            reason: reason.into(),
        }
    }
}

impl fmt::Display for CommandError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}: {}", self.kind, self.reason)
    }
}

impl std::error::Error for CommandError {}

/// STATUSTEXT severities (MAV_SEVERITY).
pub mod severity {
    pub const EMERGENCY: u8 = 0;
    pub const ALERT: u8 = 1;
    pub const CRITICAL: u8 = 2;
    pub const ERROR: u8 = 3;
    pub const WARNING: u8 = 4;
    pub const NOTICE: u8 = 5;
    pub const INFO: u8 = 6;
}

/// Which failsafe fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailsafeKind {
    /// EKF solution invalid: attitude held level, slow descent.
    Ekf,
    /// GCS link lost: the configured [`GcsLossAction`].
    GcsLink,
    /// Plant link (sensor frames in, actuator commands out) silent: arming refused.
    PlantLink,
}

/// Something that happened during a step or a command (drained by `take_events`).
#[derive(Debug, Clone, PartialEq)]
pub enum CoreEvent {
    /// A mission item was completed (MISSION_ITEM_REACHED).
    ItemReached(u16),
    /// The current mission item changed (MISSION_CURRENT).
    MissionCurrent(u16),
    ModeChanged(FlightMode),
    LandedChanged(LandedState),
    Armed,
    Disarmed,
    StatusText {
        severity: u8,
        text: String,
    },
    /// The last item is done; the core hovers at the end point (MaintainAll).
    MissionFinished,
    FailsafeTriggered(FailsafeKind),
    FailsafeCleared(FailsafeKind),
    /// An aerobatic maneuver began (guidance faded out, f_akro → 1).
    ManeuverStarted {
        item_seq: u16,
    },
    /// The maneuver ended and guidance re-engaged at the re-anchored path (thesis 7.3).
    ManeuverFinished {
        item_seq: u16,
    },
    /// An identification sweep started (the configuration it runs with).
    IdentStarted(crate::ident::ChirpConfig),
    /// The sweep ran its full 2·t1.
    IdentFinished {
        channel: crate::ident::IdentChannel,
    },
    /// The sweep was stopped early, and why.
    IdentAborted {
        channel: crate::ident::IdentChannel,
        reason: String,
    },
}

/// The navigation solution as the core uses it (copied from the EKF each tick).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NavState {
    /// Sensor time of the solution [µs].
    pub time_us: u64,
    pub pos_ned_m: [f64; 3],
    pub vel_ned_m_s: [f64; 3],
    /// Attitude q_EB scalar first [w, x, y, z].
    pub q_eb: [f64; 4],
    /// Roll, pitch, yaw (ZYX Euler) [rad].
    pub euler_rad: [f64; 3],
    /// Bias-corrected body rates [rad/s].
    pub omega_b_rad_s: [f64; 3],
    /// Geodetic position (lat, lon deg; alt MSL m).
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_msl_m: f64,
    /// Attitude / horizontal / vertical position are trustworthy.
    pub att_valid: bool,
    pub pos_h_valid: bool,
    pub pos_v_valid: bool,
    /// One-sigma uncertainties.
    pub pos_std_m: [f64; 3],
    pub vel_std_m_s: [f64; 3],
}

/// EKF health as MAVLink EKF_STATUS_REPORT carries it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EkfHealth {
    /// Test ratios (innovation² / gate²; > 1 = rejected).
    pub velocity_variance: f32,
    pub pos_horiz_variance: f32,
    pub pos_vert_variance: f32,
    pub compass_variance: f32,
    pub terrain_alt_variance: f32,
    /// EKF_STATUS_FLAGS bits (ATTITUDE 1, VELOCITY_HORIZ 2, VELOCITY_VERT 4, POS_HORIZ_REL 8,
    /// POS_HORIZ_ABS 16, POS_VERT_ABS 32, …, GPS_GLITCH 32768).
    pub flags: u16,
    /// Measurements rejected since start (gating, NaN, absurd values).
    pub rejected_count: u32,
    /// The gyro was clipped at the last IMU sample.
    pub gyro_clipped: bool,
}

/// The reference the core is flying now (R*(s), thesis eq. 6.1: the trajectory generator's
/// sample, `akro_traj::Reference`) and the attitude the guidance commands for it. Reads as
/// the reference (`r.pos_ned_m`, `r.q_eb` the nominal attitude q*, `r.s_total()` the running
/// variable k + s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceState {
    pub reference: akro_traj::Reference,
    /// Attitude commanded to the attitude controller: q_ref of calcQuatRef (eq. 7.32) [w, x, y, z].
    pub q_ref: [f64; 4],
}

impl std::ops::Deref for ReferenceState {
    type Target = akro_traj::Reference;
    fn deref(&self) -> &akro_traj::Reference {
        &self.reference
    }
}

/// One pre-arm check.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PreArmCheck {
    pub name: &'static str,
    pub ok: bool,
    /// Why it fails (empty when ok).
    pub reason: String,
}

/// All pre-arm checks (SYS_STATUS health bits and the arming refusal reason come from here).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PreArmReport {
    pub checks: Vec<PreArmCheck>,
}

impl PreArmReport {
    pub fn all_ok(&self) -> bool {
        self.checks.iter().all(|c| c.ok)
    }
    /// The first failing check as "name: reason".
    pub fn first_failure(&self) -> Option<String> {
        self.checks.iter().find(|c| !c.ok).map(|c| format!("{}: {}", c.name, c.reason))
    }
}

/// Active failsafes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FailsafeFlags {
    pub ekf: bool,
    pub gcs_link: bool,
    pub plant_link: bool,
}

/// NAV_CONTROLLER_OUTPUT content.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NavControllerOutput {
    /// Roll/pitch the guidance commands (from q_ref) [rad].
    pub nav_roll_rad: f64,
    pub nav_pitch_rad: f64,
    /// Bearing of the reference velocity and to the current target [rad].
    pub nav_bearing_rad: f64,
    pub target_bearing_rad: f64,
    /// Horizontal distance to the end of the current item [m].
    pub wp_dist_m: f64,
    /// Altitude error reference − estimate (positive: below the reference) [m].
    pub alt_error_m: f64,
    /// Airspeed (ground speed, no air data) error [m/s].
    pub aspd_error_m_s: f64,
    /// Cross-track error (horizontal distance from the reference position) [m].
    pub xtrack_error_m: f64,
}

/// The identification sweep running now (CoreStatus::ident).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentStatus {
    pub channel: crate::ident::IdentChannel,
    /// Δu added this tick (before the servo clip) [servo units].
    pub delta_u: f64,
    /// Time since the start [s] and the whole duration 2·t1 [s].
    pub elapsed_s: f64,
    pub duration_s: f64,
}

/// Snapshot of the core for telemetry (cheap to copy out each tick).
#[derive(Debug, Clone, PartialEq)]
pub struct CoreStatus {
    /// Time of the last step [µs] (sensor clock; 0 before the first).
    pub time_us: u64,
    pub mode: FlightMode,
    pub armed: bool,
    pub landed: LandedState,
    pub nav: NavState,
    pub ekf: EkfHealth,
    pub reference: Option<ReferenceState>,
    /// Last servo commands.
    pub actuators: ActuatorCmd,
    /// Current mission item (None without mission).
    pub mission_current: Option<u16>,
    /// Number of items in the loaded mission (0 = none).
    pub mission_items: u16,
    pub prearm: PreArmReport,
    pub failsafe: FailsafeFlags,
    pub nav_controller: NavControllerOutput,
    pub home: GeoHome,
    /// Home is "set" (HOME_POSITION may be reported): the navigation pre-arm checks have passed
    /// once (the EKF has settled), so an arm would not be refused for navigation.
    pub home_set: bool,
    /// Guided/RTL cruise speed [m/s].
    pub speed_setpoint_m_s: f64,
    /// The identification sweep, None when off.
    pub ident: Option<IdentStatus>,
    /// Geofence state (FENCE_STATUS, SYS_STATUS geofence bits).
    pub fence: crate::geofence::FenceStatus,
    /// Wind estimated from the attitude the loops need (`wind_estimate`; WIND_COV).
    pub wind: crate::wind_estimate::WindEstimate,
    /// Rotor speed control: state, run-up, RPM reading (RAW_RPM, STATUSTEXT).
    pub rotor: crate::rsc::RotorStatus,
    /// The autorotation's phase while one is flown.
    pub autorotation: Option<crate::autorotation::ArPhase>,
}

impl Default for CoreStatus {
    /// The status of a core before its first step: STABILIZE, disarmed, on the ground, no
    /// mission, the default limits' cruise speed (what `FlightCore::new` starts from).
    fn default() -> Self {
        Self {
            time_us: 0,
            mode: FlightMode::Stabilize,
            armed: false,
            landed: LandedState::OnGround,
            nav: NavState::default(),
            ekf: EkfHealth::default(),
            reference: None,
            actuators: ActuatorCmd::default(),
            mission_current: None,
            mission_items: 0,
            prearm: PreArmReport::default(),
            failsafe: FailsafeFlags::default(),
            nav_controller: NavControllerOutput::default(),
            home: GeoHome::DEFAULT,
            home_set: false,
            speed_setpoint_m_s: LimitsConfig::default().cruise_speed_m_s,
            ident: None,
            fence: crate::geofence::FenceStatus::default(),
            wind: Default::default(),
            rotor: Default::default(),
            autorotation: None,
        }
    }
}

/// Errors creating the core.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CoreError {
    #[error("config {key}: {reason}")]
    BadConfig { key: &'static str, reason: String },
    #[error("controller {name}: {reason}")]
    BadController { name: String, reason: String },
}
