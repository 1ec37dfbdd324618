//! Mode numbers on the wire: ArduCopter custom modes (NOTES §3), the PX4 main/sub encoding that
//! MAVSDK sends in DO_SET_MODE to non-ArduPilot autopilots, and MAVLink standard modes
//! (AVAILABLE_MODES / CURRENT_MODE / DO_SET_STANDARD_MODE).

use akro_core::FlightMode;

/// What a mode request asks for: a mode, or a GUIDED takeoff (PX4 "Takeoff" / standard TAKEOFF).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeRequest {
    Mode(FlightMode),
    Takeoff,
}

/// DO_SET_MODE (p1 base mode, p2 custom/main mode, p3 sub mode) or SET_MODE.
/// p3 ≠ 0 is the PX4 encoding (main 4 = AUTO with sub modes); otherwise p2 is our custom mode.
pub fn from_do_set_mode(base_mode: f32, custom: f32, sub: f32) -> Result<ModeRequest, String> {
    if !(base_mode.is_finite() && custom.is_finite() && sub.is_finite()) {
        return Err("mode parameters are not finite".into());
    }
    // MAV_MODE_FLAG_CUSTOM_MODE_ENABLED (1) must be set for a custom mode.
    if (base_mode as u32) & 1 == 0 {
        return Err("base mode without CUSTOM_MODE_ENABLED".into());
    }
    if custom < 0.0 || custom.fract() != 0.0 || sub < 0.0 || sub.fract() != 0.0 {
        return Err(format!("mode {custom}/{sub} is not a mode number"));
    }
    let (c, s) = (custom as u32, sub as u32);
    if s != 0 {
        return match (c, s) {
            (4, 2) => Ok(ModeRequest::Takeoff),
            (4, 3) => Ok(ModeRequest::Mode(FlightMode::Loiter)),
            (4, 4) => Ok(ModeRequest::Mode(FlightMode::Auto)),
            (4, 5) => Ok(ModeRequest::Mode(FlightMode::Rtl)),
            (4, 6) => Ok(ModeRequest::Mode(FlightMode::Land)),
            _ => Err(format!("PX4 mode {c}/{s} is not supported")),
        };
    }
    FlightMode::from_custom_mode(c).map(ModeRequest::Mode).ok_or_else(|| format!("custom mode {c} is not a mode of akro"))
}

/// MAV_STANDARD_MODE of a mode (0 = non-standard).
pub fn standard_mode(m: FlightMode) -> u8 {
    match m {
        FlightMode::Loiter | FlightMode::PosHold => 1, // POSITION_HOLD
        FlightMode::Rtl => 5,                           // SAFE_RECOVERY
        FlightMode::Auto => 6,                          // MISSION
        FlightMode::Land => 7,                          // LAND
        _ => 0,
    }
}

/// DO_SET_STANDARD_MODE p1.
pub fn from_standard_mode(p1: f32) -> Result<ModeRequest, String> {
    match p1 as i64 {
        1 if p1.fract() == 0.0 => Ok(ModeRequest::Mode(FlightMode::PosHold)),
        5 if p1.fract() == 0.0 => Ok(ModeRequest::Mode(FlightMode::Rtl)),
        6 if p1.fract() == 0.0 => Ok(ModeRequest::Mode(FlightMode::Auto)),
        7 if p1.fract() == 0.0 => Ok(ModeRequest::Mode(FlightMode::Land)),
        8 if p1.fract() == 0.0 => Ok(ModeRequest::Takeoff),
        _ => Err(format!("standard mode {p1} is not supported")),
    }
}

/// MAV_MODE_PROPERTY: ADVANCED 1 (bypass and acro are for experts), NOT_USER_SELECTABLE 2.
pub fn mode_properties(m: FlightMode) -> u32 {
    match m {
        FlightMode::Acro | FlightMode::Bypass => 1,
        _ => 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_do_set_mode_encodings() {
        // ArduCopter numbers, p3 = 0 (pymavlink set_mode, MAVProxy).
        assert_eq!(from_do_set_mode(1.0, 3.0, 0.0), Ok(ModeRequest::Mode(FlightMode::Auto)));
        assert_eq!(from_do_set_mode(217.0, 9.0, 0.0), Ok(ModeRequest::Mode(FlightMode::Land)));
        assert_eq!(from_do_set_mode(1.0, 16.0, 0.0), Ok(ModeRequest::Mode(FlightMode::PosHold)));
        // MAVSDK / PX4: Mission 4/4, Hold 4/3, RTL 4/5, Land 4/6, Takeoff 4/2.
        assert_eq!(from_do_set_mode(1.0, 4.0, 4.0), Ok(ModeRequest::Mode(FlightMode::Auto)));
        assert_eq!(from_do_set_mode(1.0, 4.0, 3.0), Ok(ModeRequest::Mode(FlightMode::Loiter)));
        assert_eq!(from_do_set_mode(1.0, 4.0, 5.0), Ok(ModeRequest::Mode(FlightMode::Rtl)));
        assert_eq!(from_do_set_mode(1.0, 4.0, 6.0), Ok(ModeRequest::Mode(FlightMode::Land)));
        assert_eq!(from_do_set_mode(1.0, 4.0, 2.0), Ok(ModeRequest::Takeoff));
        assert!(from_do_set_mode(1.0, 4.0, 9.0).is_err());
        assert!(from_do_set_mode(0.0, 3.0, 0.0).is_err(), "custom flag missing");
        assert!(from_do_set_mode(1.0, 2.0, 0.0).is_err(), "ALT_HOLD is not ours");
        assert!(from_do_set_mode(1.0, f32::NAN, 0.0).is_err());
    }

    #[test]
    fn standard_modes_round_trip() {
        for m in FlightMode::ALL {
            let s = standard_mode(m);
            if s != 0 {
                let back = from_standard_mode(s as f32).unwrap();
                let ModeRequest::Mode(b) = back else { panic!() };
                assert_eq!(standard_mode(b), s);
            }
        }
        assert_eq!(from_standard_mode(8.0), Ok(ModeRequest::Takeoff));
        assert!(from_standard_mode(3.0).is_err());
    }
}
