//! DO_CHANGE_SPEED (`CoreCommand::ChangeSpeed`): a speed the trajectory compiler would refuse
//! for the guided/RTL legs (above its level-flight cruise limit, 25.6 m/s) is refused at command
//! time with the compiler's reason; the set-point is unchanged.

use akro_core::{ControllerSet, CoreCommand, CoreConfig, FlightCore, Refusal};
use akro_params::HeliParams;

fn core() -> FlightCore {
    let controllers = ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap();
    FlightCore::new(CoreConfig::default(), &HeliParams::akroheli(), controllers).unwrap()
}

#[test]
fn speeds_above_the_cruise_limit_are_refused_with_the_reason() {
    let mut c = core();
    for v in [1.0, 12.0, 25.0] {
        c.command(CoreCommand::ChangeSpeed { speed_m_s: v }).unwrap();
        assert_eq!(c.status().speed_setpoint_m_s, v);
    }
    for v in [26.0, 30.0, 35.0] {
        let e = c.command(CoreCommand::ChangeSpeed { speed_m_s: v }).unwrap_err();
        assert_eq!(e.kind, Refusal::Denied, "{v}");
        assert!(e.reason.starts_with("change speed: level flight at") && e.reason.contains("the cruise limit is 25.6 m/s"), "{v}: {}", e.reason);
        assert_eq!(c.status().speed_setpoint_m_s, 25.0, "unchanged after refusing {v}");
    }
    // Above LIM_SPEED_MAX (35 m/s) and nonsense: Failed, as before.
    for v in [36.0, 0.0, -3.0, f64::NAN] {
        assert_eq!(c.command(CoreCommand::ChangeSpeed { speed_m_s: v }).unwrap_err().kind, Refusal::Failed, "{v}");
    }
}
