//! Telemetry messages built from the core status (and the simulated truth). Pure functions.

use super::modes::{mode_properties, standard_mode};
use crate::wire::char_array;
use akro_core::{CoreStatus, FlightMode, LandedState};
use akro_frames::{SensorFrame, TruthState};
use mavlink::dialects::common::*;
use num_traits::FromPrimitive;

pub fn heartbeat(st: &CoreStatus) -> MavMessage {
    let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED;
    if st.armed {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    match st.mode {
        FlightMode::Auto => base |= MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED,
        FlightMode::Guided | FlightMode::Loiter | FlightMode::PosHold | FlightMode::Rtl | FlightMode::Land | FlightMode::Autorotate => {
            base |= MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED
        }
        FlightMode::Stabilize => base |= MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED | MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
        FlightMode::Acro | FlightMode::Bypass => base |= MavModeFlag::MAV_MODE_FLAG_MANUAL_INPUT_ENABLED,
    }
    let system_status = if st.failsafe.ekf || st.failsafe.gcs_link || st.failsafe.plant_link {
        MavState::MAV_STATE_CRITICAL
    } else if st.armed {
        MavState::MAV_STATE_ACTIVE
    } else {
        MavState::MAV_STATE_STANDBY
    };
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: st.mode.custom_mode(),
        mavtype: MavType::MAV_TYPE_HELICOPTER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
        base_mode: base,
        system_status,
        mavlink_version: 3,
    })
}

/// SYS_STATUS with honest sensor bits: present/enabled always for what the sim board carries,
/// health from the EKF status and the pre-arm checks.
pub fn sys_status(st: &CoreStatus, drop_rate_comm: u16, errors_comm: u16) -> MavMessage {
    use MavSysStatusSensor as S;
    let present = S::MAV_SYS_STATUS_SENSOR_3D_GYRO
        | S::MAV_SYS_STATUS_SENSOR_3D_ACCEL
        | S::MAV_SYS_STATUS_SENSOR_3D_MAG
        | S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
        | S::MAV_SYS_STATUS_SENSOR_GPS
        | S::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
        | S::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
        | S::MAV_SYS_STATUS_SENSOR_YAW_POSITION
        | S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
        | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
        | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        | S::MAV_SYS_STATUS_AHRS
        | S::MAV_SYS_STATUS_PREARM_CHECK;
    let mut health = S::empty();
    let nav = &st.nav;
    // A silent plant link (--board) carries neither the IMU nor the servo commands.
    let plant_ok = !st.failsafe.plant_link;
    if !st.ekf.gyro_clipped && plant_ok {
        health |= S::MAV_SYS_STATUS_SENSOR_3D_GYRO;
    }
    if plant_ok {
        health |= S::MAV_SYS_STATUS_SENSOR_3D_ACCEL | S::MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS;
    }
    if st.ekf.compass_variance < 1.0 && plant_ok {
        health |= S::MAV_SYS_STATUS_SENSOR_3D_MAG;
    }
    if nav.pos_v_valid {
        health |= S::MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | S::MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL;
    }
    // Clients arm once GPS is healthy (MAVSDK's is_global_position_ok is this bit): healthy
    // only when the navigation pre-arm checks pass, i.e. the EKF has settled, not at its first fix.
    let nav_checks_ok = ["plant_link", "sensors", "attitude", "position", "gps_settle"]
        .iter()
        .all(|name| st.prearm.checks.iter().any(|c| c.name == *name && c.ok));
    if nav.pos_h_valid && nav_checks_ok {
        health |= S::MAV_SYS_STATUS_SENSOR_GPS | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL;
    }
    if nav.att_valid {
        health |= S::MAV_SYS_STATUS_AHRS
            | S::MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
            | S::MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
            | S::MAV_SYS_STATUS_SENSOR_YAW_POSITION;
    }
    if st.prearm.all_ok() {
        health |= S::MAV_SYS_STATUS_PREARM_CHECK;
    }
    // Geofence (ArduPilot): present when there is something to check, enabled with
    // FENCE_ENABLE, healthy while not breached.
    let (mut present, mut enabled) = (present, present);
    if st.fence.present != 0 {
        present |= S::MAV_SYS_STATUS_GEOFENCE;
        if st.fence.enabled {
            enabled |= S::MAV_SYS_STATUS_GEOFENCE;
        }
        if st.fence.breaches == 0 {
            health |= S::MAV_SYS_STATUS_GEOFENCE;
        }
    }
    MavMessage::SYS_STATUS(SYS_STATUS_DATA {
        onboard_control_sensors_present: present,
        onboard_control_sensors_enabled: enabled,
        onboard_control_sensors_health: health,
        load: 0,
        voltage_battery: u16::MAX,
        current_battery: -1,
        drop_rate_comm,
        errors_comm,
        battery_remaining: -1,
        errors_count1: 0,
        errors_count2: 0,
        errors_count3: 0,
        errors_count4: 0,
        // (the bitflags' DEFAULT is their first flag, not empty)
        onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
    })
}

fn boot_ms(st: &CoreStatus) -> u32 {
    (st.time_us / 1000) as u32
}

pub fn attitude(st: &CoreStatus) -> MavMessage {
    let e = st.nav.euler_rad;
    let w = st.nav.omega_b_rad_s;
    MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: boot_ms(st),
        roll: e[0] as f32,
        pitch: e[1] as f32,
        yaw: e[2] as f32,
        rollspeed: w[0] as f32,
        pitchspeed: w[1] as f32,
        yawspeed: w[2] as f32,
    })
}

pub fn attitude_quaternion(st: &CoreStatus) -> MavMessage {
    let q = st.nav.q_eb;
    let w = st.nav.omega_b_rad_s;
    MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
        time_boot_ms: boot_ms(st),
        q1: q[0] as f32,
        q2: q[1] as f32,
        q3: q[2] as f32,
        q4: q[3] as f32,
        rollspeed: w[0] as f32,
        pitchspeed: w[1] as f32,
        yawspeed: w[2] as f32,
        repr_offset_q: [0.0; 4],
    })
}

fn heading_cdeg(yaw_rad: f64) -> u16 {
    (yaw_rad.to_degrees().rem_euclid(360.0) * 100.0).round() as u16 % 36000
}

pub fn global_position_int(st: &CoreStatus) -> MavMessage {
    let n = &st.nav;
    MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
        time_boot_ms: boot_ms(st),
        lat: (n.lat_deg * 1e7).round() as i32,
        lon: (n.lon_deg * 1e7).round() as i32,
        alt: (n.alt_msl_m * 1000.0).round() as i32,
        relative_alt: (-n.pos_ned_m[2] * 1000.0).round() as i32,
        vx: (n.vel_ned_m_s[0] * 100.0).round() as i16,
        vy: (n.vel_ned_m_s[1] * 100.0).round() as i16,
        vz: (n.vel_ned_m_s[2] * 100.0).round() as i16,
        hdg: heading_cdeg(n.euler_rad[2]),
    })
}

pub fn local_position_ned(st: &CoreStatus) -> MavMessage {
    let n = &st.nav;
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms: boot_ms(st),
        x: n.pos_ned_m[0] as f32,
        y: n.pos_ned_m[1] as f32,
        z: n.pos_ned_m[2] as f32,
        vx: n.vel_ned_m_s[0] as f32,
        vy: n.vel_ned_m_s[1] as f32,
        vz: n.vel_ned_m_s[2] as f32,
    })
}

/// WIND_COV: the core's wind estimate from the attitude its loops need (`akro_core::wind_estimate`),
/// NaN until it has one; var_horiz and horiz_accuracy carry its per-axis 1σ [m/s] (the scatter
/// of the raw estimate about the filtered one); no vertical wind is estimated.
pub fn wind_cov(st: &CoreStatus) -> MavMessage {
    let w = &st.wind;
    let (x, y, sd) = if w.valid {
        (w.wind_ne_m_s[0] as f32, w.wind_ne_m_s[1] as f32, w.var_horiz_m2_s2.sqrt() as f32)
    } else {
        (f32::NAN, f32::NAN, f32::NAN)
    };
    MavMessage::WIND_COV(WIND_COV_DATA {
        time_usec: st.time_us,
        wind_x: x,
        wind_y: y,
        wind_z: f32::NAN,
        var_horiz: sd,
        var_vert: f32::NAN,
        wind_alt: st.nav.alt_msl_m as f32,
        horiz_accuracy: if sd.is_finite() { sd } else { 0.0 },
        vert_accuracy: 0.0,
    })
}

pub fn vfr_hud(st: &CoreStatus) -> MavMessage {
    let v = st.nav.vel_ned_m_s;
    let gs = (v[0] * v[0] + v[1] * v[1]).sqrt() as f32;
    MavMessage::VFR_HUD(VFR_HUD_DATA {
        airspeed: gs,
        groundspeed: gs,
        alt: st.nav.alt_msl_m as f32,
        climb: -v[2] as f32,
        heading: (st.nav.euler_rad[2].to_degrees().rem_euclid(360.0)) as i16,
        // Collective δcol ∈ [−1, 1] shown as 0..100 %.
        throttle: (((st.actuators.d_col + 1.0) * 50.0).clamp(0.0, 100.0)) as u16,
    })
}

pub fn nav_controller_output(st: &CoreStatus) -> MavMessage {
    let n = &st.nav_controller;
    MavMessage::NAV_CONTROLLER_OUTPUT(NAV_CONTROLLER_OUTPUT_DATA {
        nav_roll: n.nav_roll_rad.to_degrees() as f32,
        nav_pitch: n.nav_pitch_rad.to_degrees() as f32,
        alt_error: n.alt_error_m as f32,
        aspd_error: n.aspd_error_m_s as f32,
        xtrack_error: n.xtrack_error_m as f32,
        nav_bearing: n.nav_bearing_rad.to_degrees().round() as i16,
        target_bearing: n.target_bearing_rad.to_degrees().round() as i16,
        wp_dist: n.wp_dist_m.clamp(0.0, 65535.0) as u16,
    })
}

/// Servo commands [−1, 1] as 1000..2000 µs PWM.
pub fn servo_output_raw(st: &CoreStatus) -> MavMessage {
    let pwm = |x: f32| (1500.0 + 500.0 * x.clamp(-1.0, 1.0)).round() as u16;
    let a = st.actuators;
    MavMessage::SERVO_OUTPUT_RAW(SERVO_OUTPUT_RAW_DATA {
        time_usec: st.time_us as u32,
        servo1_raw: pwm(a.d_lat),
        servo2_raw: pwm(a.d_lon),
        servo3_raw: pwm(a.d_col),
        servo4_raw: pwm(a.d_yaw),
        ..Default::default()
    })
}

/// RAW_RPM index 0: the main rotor speed reading the core has (the common dialect's RPM
/// message; ArduPilot's heli sends its own RPM message, in its dialect).
pub fn raw_rpm(st: &CoreStatus) -> Option<MavMessage> {
    let rpm = st.rotor.rpm?;
    Some(MavMessage::RAW_RPM(RAW_RPM_DATA { index: 0, frequency: rpm }))
}

pub fn extended_sys_state(st: &CoreStatus) -> MavMessage {
    let landed = MavLandedState::from_u8(st.landed.mav_landed_state()).unwrap_or(MavLandedState::MAV_LANDED_STATE_UNDEFINED);
    MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA { vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED, landed_state: landed })
}

pub fn mission_current(st: &CoreStatus, total: u16, mission_id: u32, complete: bool) -> MavMessage {
    let state = if total == 0 {
        MissionState::MISSION_STATE_NO_MISSION
    } else if complete {
        MissionState::MISSION_STATE_COMPLETE
    } else if st.mode == FlightMode::Auto && st.armed {
        MissionState::MISSION_STATE_ACTIVE
    } else if st.mission_current.is_some_and(|c| c + 1 >= total) && st.landed == LandedState::OnGround && !st.armed {
        MissionState::MISSION_STATE_NOT_STARTED
    } else {
        MissionState::MISSION_STATE_PAUSED
    };
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: st.mission_current.unwrap_or(0),
        total: if total == 0 { u16::MAX } else { total },
        mission_state: state,
        mission_mode: (st.mode == FlightMode::Auto) as u8,
        mission_id,
        fence_id: 0,
        rally_points_id: 0,
    })
}

/// GPS_RAW_INT h_acc / v_acc / vel_acc [mm, mm, mm/s]: the 1σ the EKF fuses the fix with,
/// from its fix type (the class's preset, `akro_params::GpsType`: white noise and slow bias
/// together) scaled by the reported dilution of precision against the nominal (eph 120, epv
/// 180), as the EKF does. The fix frame (HIL_GPS) carries no accuracy of its own, so this is
/// the same on the embedded and the HIL path. 0 = unknown (no 3D fix).
fn gps_acc_mm(g: &akro_frames::GpsFix) -> (u32, u32, u32) {
    static SENSORS: std::sync::OnceLock<akro_params::SensorParams> = std::sync::OnceLock::new();
    if g.fix_type < 3 {
        return (0, 0, 0);
    }
    let s = SENSORS.get_or_init(|| akro_params::HeliParams::akroheli().sensors);
    let p = akro_params::GpsType::from_fix_type(g.fix_type).preset(s);
    let dop = |v: u16, r: f64| if v == 0 || v == u16::MAX { 1.0 } else { (v as f64 / r).max(1.0) };
    let mm = |x: f64| (x * 1000.0).round().clamp(1.0, u32::MAX as f64) as u32;
    (
        mm(p.h_noise_m.hypot(p.h_bias_m) * dop(g.eph_cm, 120.0)),
        mm(p.v_noise_m * dop(g.epv_cm, 180.0)),
        mm(p.vel_noise_m_s),
    )
}

pub fn gps_raw_int(s: Option<&SensorFrame>, last_fix: Option<&akro_frames::GpsFix>) -> MavMessage {
    let t = s.map(|f| f.time_us).unwrap_or(0);
    match last_fix {
        Some(g) => MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
            time_usec: t,
            lat: g.lat_e7,
            lon: g.lon_e7,
            alt: g.alt_mm,
            eph: g.eph_cm,
            epv: g.epv_cm,
            vel: g.vel_cm_s,
            cog: g.cog_cdeg,
            fix_type: GpsFixType::from_u8(g.fix_type).unwrap_or(GpsFixType::GPS_FIX_TYPE_NO_FIX),
            satellites_visible: g.satellites_visible,
            h_acc: gps_acc_mm(g).0,
            v_acc: gps_acc_mm(g).1,
            vel_acc: gps_acc_mm(g).2,
            ..Default::default()
        }),
        None => MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA { time_usec: t, fix_type: GpsFixType::GPS_FIX_TYPE_NO_GPS, eph: u16::MAX, epv: u16::MAX, ..Default::default() }),
    }
}

pub fn highres_imu(s: &SensorFrame) -> MavMessage {
    let a = s.imu.accel_b_m_s2;
    let g = s.imu.gyro_b_rad_s;
    let m = s.mag_b_gauss.unwrap_or([0.0; 3]);
    let b = s.baro.unwrap_or_default();
    let mut fields = HighresImuUpdatedFlags::from_bits_truncate(0b111111);
    if s.mag_b_gauss.is_some() {
        fields |= HighresImuUpdatedFlags::from_bits_truncate(0b111000000);
    }
    if s.baro.is_some() {
        fields |= HighresImuUpdatedFlags::from_bits_truncate(0b1101000000000);
    }
    MavMessage::HIGHRES_IMU(HIGHRES_IMU_DATA {
        time_usec: s.time_us,
        xacc: a[0],
        yacc: a[1],
        zacc: a[2],
        xgyro: g[0],
        ygyro: g[1],
        zgyro: g[2],
        xmag: m[0],
        ymag: m[1],
        zmag: m[2],
        abs_pressure: b.abs_pressure_hpa,
        diff_pressure: 0.0,
        pressure_alt: b.pressure_alt_m,
        temperature: b.temperature_degc,
        fields_updated: fields,
        id: 0,
    })
}

/// SIM_STATE (#108): the simulated truth.
pub fn sim_state(t: &TruthState) -> MavMessage {
    let q = t.q_eb;
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    MavMessage::SIM_STATE(SIM_STATE_DATA {
        q1: w as f32,
        q2: x as f32,
        q3: y as f32,
        q4: z as f32,
        roll: roll as f32,
        pitch: pitch as f32,
        yaw: yaw as f32,
        xacc: t.accel_b_m_s2[0] as f32,
        yacc: t.accel_b_m_s2[1] as f32,
        zacc: t.accel_b_m_s2[2] as f32,
        xgyro: t.omega_b_rad_s[0] as f32,
        ygyro: t.omega_b_rad_s[1] as f32,
        zgyro: t.omega_b_rad_s[2] as f32,
        lat: t.lat_deg as f32,
        lon: t.lon_deg as f32,
        alt: t.alt_msl_m as f32,
        std_dev_horz: 0.0,
        std_dev_vert: 0.0,
        vn: t.vel_ned_m_s[0] as f32,
        ve: t.vel_ned_m_s[1] as f32,
        vd: t.vel_ned_m_s[2] as f32,
        lat_int: (t.lat_deg * 1e7).round() as i32,
        lon_int: (t.lon_deg * 1e7).round() as i32,
    })
}

/// HOME_POSITION once home is set (the EKF has settled, see `CoreStatus::home_set`): before
/// that none is sent, as ArduPilot does (MAVSDK's is_home_position_ok is "one was received").
pub fn home_position(st: &CoreStatus) -> Option<MavMessage> {
    if !st.home_set {
        return None;
    }
    let h = st.home;
    Some(MavMessage::HOME_POSITION(HOME_POSITION_DATA {
        latitude: (h.lat_deg * 1e7).round() as i32,
        longitude: (h.lon_deg * 1e7).round() as i32,
        altitude: (h.alt_msl_m * 1000.0).round() as i32,
        q: [1.0, 0.0, 0.0, 0.0],
        time_usec: st.time_us,
        ..Default::default()
    }))
}

pub fn system_time(st: &CoreStatus, unix_us: u64) -> MavMessage {
    MavMessage::SYSTEM_TIME(SYSTEM_TIME_DATA { time_unix_usec: unix_us, time_boot_ms: boot_ms(st) })
}

pub fn current_mode(st: &CoreStatus, intended: FlightMode) -> MavMessage {
    MavMessage::CURRENT_MODE(CURRENT_MODE_DATA {
        custom_mode: st.mode.custom_mode(),
        intended_custom_mode: intended.custom_mode(),
        standard_mode: MavStandardMode::from_u8(standard_mode(st.mode)).unwrap_or(MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD),
    })
}

/// AVAILABLE_MODES for mode index 1..=N (MAVLink numbering starts at 1).
pub fn available_mode(index: u8) -> Option<MavMessage> {
    let m = *FlightMode::ALL.get(index.checked_sub(1)? as usize)?;
    Some(MavMessage::AVAILABLE_MODES(AVAILABLE_MODES_DATA {
        custom_mode: m.custom_mode(),
        properties: MavModeProperty::from_bits_truncate(mode_properties(m)),
        number_modes: FlightMode::ALL.len() as u8,
        mode_index: index,
        standard_mode: MavStandardMode::from_u8(standard_mode(m)).unwrap_or(MavStandardMode::MAV_STANDARD_MODE_NON_STANDARD),
        mode_name: char_array(m.name()),
    }))
}

/// AUTOPILOT_VERSION with the capabilities we really have.
pub fn autopilot_version(sysid: u8) -> MavMessage {
    use MavProtocolCapability as C;
    let caps = C::MAV_PROTOCOL_CAPABILITY_MISSION_INT
        | C::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | C::MAV_PROTOCOL_CAPABILITY_MAVLINK2
        | C::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
        | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
        | C::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
        // Geofence and rally lists over the mission protocol (services::fence).
        | C::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
        | C::MAV_PROTOCOL_CAPABILITY_MISSION_RALLY;
    let v: Vec<u32> = env!("CARGO_PKG_VERSION").split('.').map(|x| x.parse().unwrap_or(0)).collect();
    // flight_sw_version: major.minor.patch.type(255 = release), as ArduPilot/PX4 encode it.
    let sw = (v.first().copied().unwrap_or(0) << 24) | (v.get(1).copied().unwrap_or(0) << 16) | (v.get(2).copied().unwrap_or(0) << 8) | 255;
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: caps,
        uid: 0x414b_524f_0000_0000 | sysid as u64,
        flight_sw_version: sw,
        ..Default::default()
    })
}

#[cfg(test)]
mod ready_tests {
    use super::*;
    use akro_core::{PreArmCheck, PreArmReport};

    fn status(gps_settled: bool) -> CoreStatus {
        let mut st = CoreStatus::default();
        st.nav.pos_h_valid = true;
        st.nav.pos_v_valid = true;
        st.nav.att_valid = true;
        let c = |name: &'static str, ok: bool| PreArmCheck { name, ok, reason: if ok { String::new() } else { "x".into() } };
        st.prearm = PreArmReport {
            checks: vec![c("plant_link", true), c("sensors", true), c("attitude", true), c("position", true), c("gps_settle", gps_settled), c("landed", true)],
        };
        st.home_set = gps_settled;
        st
    }

    fn health(st: &CoreStatus) -> MavSysStatusSensor {
        match sys_status(st, 0, 0) {
            MavMessage::SYS_STATUS(s) => s.onboard_control_sensors_health,
            _ => unreachable!(),
        }
    }

    #[test]
    fn gps_health_and_home_wait_for_the_settled_ekf() {
        use MavSysStatusSensor as S;
        // A valid position but the EKF still settling: the arm would be refused, so no GPS
        // health, no PREARM_CHECK and no HOME_POSITION.
        let settling = status(false);
        let h = health(&settling);
        assert!(!h.contains(S::MAV_SYS_STATUS_SENSOR_GPS) && !h.contains(S::MAV_SYS_STATUS_PREARM_CHECK), "{h:?}");
        assert!(h.contains(S::MAV_SYS_STATUS_AHRS), "attitude is healthy already");
        assert!(home_position(&settling).is_none());
        let settled = status(true);
        let h = health(&settled);
        assert!(h.contains(S::MAV_SYS_STATUS_SENSOR_GPS | S::MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | S::MAV_SYS_STATUS_PREARM_CHECK), "{h:?}");
        assert!(matches!(home_position(&settled), Some(MavMessage::HOME_POSITION(_))));
    }
}
