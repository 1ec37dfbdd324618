//! Run-time configuration: `CoreCommand::SetLimits` and `CoreCommand::SetFailsafe` are validated
//! (the bad field named, nothing changed) and apply at once, without rebuilding the core; a
//! trajectory already being flown is not recompiled.

use akro_core::nav::NavSolution;
use akro_core::{
    ControllerSet, CoreCommand, CoreConfig, CoreEvent, FailsafeConfig, FailsafeKind, FlightCore, FlightMode, GcsLossAction, LandedState,
    LimitsConfig, Refusal,
};
use akro_frames::ActuatorCmd;
use akro_params::HeliParams;
use sim_plant::Plant;

use super::common;
use common::DT_S;

/// The core closed around the simulated plant (no wind, seed 1).
struct Rig {
    core: FlightCore,
    plant: Plant,
    cmd: ActuatorCmd,
}

impl Rig {
    fn new() -> Self {
        let (core, plant) = common::core_and_plant();
        Rig { core, plant, cmd: ActuatorCmd::default() }
    }

    fn step(&mut self, n: usize) {
        for _ in 0..n {
            let f = self.plant.step(&self.cmd, DT_S).unwrap();
            self.cmd = self.core.step(&f);
        }
    }

    /// Tick on the ground until the pre-arm checks pass, then arm in GUIDED.
    fn armed_guided() -> Self {
        let mut r = Rig::new();
        for _ in 0..3000 {
            r.step(1);
            if r.core.status().prearm.all_ok() {
                break;
            }
        }
        assert!(r.core.status().prearm.all_ok(), "pre-arm: {:?}", r.core.status().prearm.first_failure());
        r.core.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
        r.core.command(CoreCommand::Arm).unwrap();
        r
    }

    /// Take off to `alt_m` and fly until in the air and settled near it.
    fn hovering(alt_m: f64) -> Self {
        let mut r = Rig::armed_guided();
        r.core.command(CoreCommand::Takeoff { alt_m }).unwrap();
        r.step(((alt_m / LimitsConfig::default().vertical_speed_m_s + 10.0) / DT_S) as usize);
        let st = r.core.status();
        assert_eq!(st.landed, LandedState::InAir);
        assert!((-st.nav.pos_ned_m[2] - alt_m).abs() < 1.0, "altitude {}", -st.nav.pos_ned_m[2]);
        r.core.take_events();
        r
    }

    fn alt_m(&self) -> f64 {
        -self.core.status().nav.pos_ned_m[2]
    }
}

fn core_on_ground() -> FlightCore {
    let p = HeliParams::akroheli();
    FlightCore::new(CoreConfig::default(), &p, ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap()).unwrap()
}

#[test]
fn bad_limits_are_refused_naming_the_field_and_change_nothing() {
    let mut core = core_on_ground();
    let ok = LimitsConfig::default();
    type Setter = fn(&mut LimitsConfig, f64);
    let fields: [(&str, f64, Setter); 7] = [
        ("limits.stick_max_tilt_rad", 1.2, |l, v| l.stick_max_tilt_rad = v),
        ("limits.stick_max_rate_rad_s", 2.0, |l, v| l.stick_max_rate_rad_s = v),
        ("limits.stick_max_climb_m_s", 5.0, |l, v| l.stick_max_climb_m_s = v),
        ("limits.max_alt_m", 1000.0, |l, v| l.max_alt_m = v),
        ("limits.vertical_speed_m_s", 3.0, |l, v| l.vertical_speed_m_s = v),
        ("limits.cruise_speed_m_s", 35.0, |l, v| l.cruise_speed_m_s = v),
        ("limits.max_speed_m_s", 35.0, |l, v| l.max_speed_m_s = v),
    ];
    for (name, max, set) in fields {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.0, max * 1.001] {
            let mut l = ok;
            l.max_speed_m_s = 10.0; // would be visible through ChangeSpeed if it were applied
            set(&mut l, bad);
            let e = core.command(CoreCommand::SetLimits(l)).unwrap_err();
            assert_eq!(e.kind, Refusal::Failed, "{name} = {bad}");
            assert!(e.reason.contains(name), "{name} = {bad}: {}", e.reason);
        }
        // The upper bound itself is accepted.
        let mut l = ok;
        set(&mut l, max);
        core.command(CoreCommand::SetLimits(l)).unwrap();
        core.command(CoreCommand::SetLimits(ok)).unwrap();
    }
    // Nothing of the refused sets leaked (max 10 m/s): ChangeSpeed still accepts 20 m/s (up to the
    // compiler's cruise limit, 25.6 m/s, below the default 35 m/s).
    core.command(CoreCommand::ChangeSpeed { speed_m_s: 20.0 }).unwrap();
    assert_eq!(core.status().speed_setpoint_m_s, 20.0);
}

#[test]
fn speed_limits_apply_at_once() {
    let mut core = core_on_ground();
    assert_eq!(core.status().speed_setpoint_m_s, 5.0);
    let mut l = LimitsConfig { max_speed_m_s: 10.0, ..LimitsConfig::default() };
    core.command(CoreCommand::SetLimits(l)).unwrap();
    let e = core.command(CoreCommand::ChangeSpeed { speed_m_s: 12.0 }).unwrap_err();
    assert_eq!(e.kind, Refusal::Failed);
    assert!(e.reason.contains("(0, 10]"), "{}", e.reason);
    core.command(CoreCommand::ChangeSpeed { speed_m_s: 10.0 }).unwrap();
    assert_eq!(core.status().speed_setpoint_m_s, 10.0);
    // Same cruise speed: the DO_CHANGE_SPEED set-point is kept …
    core.command(CoreCommand::SetLimits(l)).unwrap();
    assert_eq!(core.status().speed_setpoint_m_s, 10.0);
    // … a new cruise speed replaces it, and a lower maximum clamps it.
    l.cruise_speed_m_s = 8.0;
    core.command(CoreCommand::SetLimits(l)).unwrap();
    assert_eq!(core.status().speed_setpoint_m_s, 8.0);
    l.max_speed_m_s = 6.0;
    core.command(CoreCommand::SetLimits(l)).unwrap();
    assert_eq!(core.status().speed_setpoint_m_s, 6.0);
}

#[test]
fn bad_failsafe_settings_are_refused_naming_the_field() {
    let mut core = core_on_ground();
    let ok = FailsafeConfig::default();
    for bad in [f64::NAN, f64::INFINITY, 0.0, -0.5, 3.01] {
        let e = core.command(CoreCommand::SetFailsafe(FailsafeConfig { ekf_fail_descent_m_s: bad, ..ok })).unwrap_err();
        assert_eq!(e.kind, Refusal::Failed);
        assert!(e.reason.contains("failsafe.ekf_fail_descent_m_s"), "{}", e.reason);
    }
    for bad in [f64::NAN, f64::NEG_INFINITY, 0.0, 30.5] {
        let e = core.command(CoreCommand::SetFailsafe(FailsafeConfig { ekf_fail_delay_s: bad, ..ok })).unwrap_err();
        assert_eq!(e.kind, Refusal::Failed);
        assert!(e.reason.contains("failsafe.ekf_fail_delay_s"), "{}", e.reason);
    }
    core.command(CoreCommand::SetFailsafe(FailsafeConfig { ekf_fail_descent_m_s: 3.0, ekf_fail_delay_s: 30.0, ..ok })).unwrap();
}

#[test]
fn new_altitude_limit_refuses_a_takeoff_without_restart() {
    let mut r = Rig::armed_guided();
    r.core.command(CoreCommand::SetLimits(LimitsConfig { max_alt_m: 20.0, ..LimitsConfig::default() })).unwrap();
    let e = r.core.command(CoreCommand::Takeoff { alt_m: 30.0 }).unwrap_err();
    assert_eq!(e.kind, Refusal::Failed);
    assert!(e.reason.contains("(0, 20]"), "{}", e.reason);
    // Raising it again accepts the same takeoff.
    r.core.command(CoreCommand::SetLimits(LimitsConfig { max_alt_m: 40.0, ..LimitsConfig::default() })).unwrap();
    r.core.command(CoreCommand::Takeoff { alt_m: 30.0 }).unwrap();
}

#[test]
fn a_trajectory_in_flight_is_not_recompiled_by_new_limits() {
    let mut r = Rig::armed_guided();
    r.core.command(CoreCommand::Takeoff { alt_m: 8.0 }).unwrap();
    r.step(50);
    // Lower the ceiling below the takeoff target while climbing: the takeoff is not cut short …
    r.core.command(CoreCommand::SetLimits(LimitsConfig { max_alt_m: 5.0, ..LimitsConfig::default() })).unwrap();
    r.step((18.0 / DT_S) as usize);
    assert!((r.alt_m() - 8.0).abs() < 1.0, "altitude {}", r.alt_m());
    // … but the next command compiled is checked against it.
    let e = r.core.command(CoreCommand::Reposition { pos_ned_m: [5.0, 0.0, -6.0], yaw_rad: f64::NAN }).unwrap_err();
    assert_eq!(e.kind, Refusal::Failed);
    assert!(e.reason.contains("limit 5 m"), "{}", e.reason);
}

#[test]
fn new_gcs_loss_action_applies_at_once() {
    let mut r = Rig::hovering(6.0);
    r.core.command(CoreCommand::SetFailsafe(FailsafeConfig { gcs_loss_action: GcsLossAction::Land, ..FailsafeConfig::default() })).unwrap();
    r.core.command(CoreCommand::GcsLink { connected: false }).unwrap();
    let ev = r.core.take_events();
    assert!(ev.contains(&CoreEvent::FailsafeTriggered(FailsafeKind::GcsLink)), "{ev:?}");
    assert_eq!(r.core.status().mode, FlightMode::Land);
}

/// Ticks of invalid navigation until the EKF failsafe fires (None: not within `max_ticks`).
fn ticks_to_ekf_failsafe(delay_s: f64, max_ticks: usize) -> Option<usize> {
    let mut r = Rig::hovering(6.0);
    r.core.command(CoreCommand::SetFailsafe(FailsafeConfig { ekf_fail_delay_s: delay_s, ..FailsafeConfig::default() })).unwrap();
    for k in 1..=max_ticks {
        // An invalid solution (NavValid all false) for the next tick.
        r.core.debug_override_nav(NavSolution::default());
        r.step(1);
        if r.core.take_events().contains(&CoreEvent::FailsafeTriggered(FailsafeKind::Ekf)) {
            return Some(k);
        }
    }
    None
}

#[test]
fn new_ekf_failsafe_delay_applies_at_once() {
    // Default 1.0 s = 50 ticks; set to 0.2 s / 0.6 s it fires after 10 / 30 invalid ticks
    // (± one tick of float rounding in the accumulated time).
    let k = ticks_to_ekf_failsafe(0.2, 40).expect("EKF failsafe after 0.2 s");
    assert!((10..=11).contains(&k), "{k} ticks");
    let k = ticks_to_ekf_failsafe(0.6, 100).expect("EKF failsafe after 0.6 s");
    assert!((30..=31).contains(&k), "{k} ticks");
}
