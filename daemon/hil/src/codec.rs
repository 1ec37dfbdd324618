//! Plant-link codec: `SensorFrame` ⇄ HIL_SENSOR (+ HIL_GPS, + RAW_RPM), `TruthState` ⇄ HIL_STATE_QUATERNION,
//! `ActuatorCmd` ⇄ HIL_ACTUATOR_CONTROLS. Sensor values are f32 on both sides and copied, never
//! converted, so a frame survives the wire bit for bit (the embedded and the HIL path fly alike).
//! Non-finite or out-of-range values are refused with [`CodecError`], in both directions.

use akro_frames::{ActuatorCmd, BaroSample, GeoHome, GpsFix, ImuSample, SensorFrame, TruthState};
use mavlink::dialects::common::{
    HilActuatorControlsFlags, HilSensorUpdatedFlags, MavModeFlag, HIL_ACTUATOR_CONTROLS_DATA, HIL_GPS_DATA,
    HIL_SENSOR_DATA, HIL_STATE_QUATERNION_DATA, RAW_RPM_DATA,
};

/// Largest rotor speed reading a RAW_RPM may carry [rpm] (ten times the nominal 1650 rpm).
pub const RPM_MAX: f64 = 20_000.0;

/// Standard gravity used by HIL_STATE_QUATERNION's mG accelerations.
const G0_M_S2: f64 = 9.806_65;

/// HIL_SENSOR `fields_updated` bits of the IMU (always set: the core ticks on every frame).
pub const UPDATED_IMU: u32 = 0x3F;
/// Magnetometer bits (xmag, ymag, zmag): set when `mag_b_gauss` is Some.
pub const UPDATED_MAG: u32 = 0x1C0;
/// Barometer bits (abs_pressure, pressure_alt, temperature): set when `baro` is Some.
pub const UPDATED_BARO: u32 = 0x200 | 0x800 | 0x1000;
/// HIL_SENSOR_UPDATED_RESET: the plant restarted; the receiver forgets the previous session.
pub const UPDATED_RESET: u32 = 0x8000_0000;

/// Why a message could not be converted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CodecError {
    #[error("field {field} is not finite ({value})")]
    NonFinite { field: &'static str, value: f32 },
    #[error("field {field} = {value} is outside [{min}, {max}]")]
    OutOfRange { field: &'static str, value: f64, min: f64, max: f64 },
    #[error("HIL_SENSOR fields_updated {bits:#x}: {reason}")]
    BadUpdateBits { bits: u32, reason: &'static str },
}

fn finite(field: &'static str, value: f32) -> Result<f32, CodecError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CodecError::NonFinite { field, value })
    }
}

fn finite3(fields: [&'static str; 3], v: [f32; 3]) -> Result<[f32; 3], CodecError> {
    Ok([finite(fields[0], v[0])?, finite(fields[1], v[1])?, finite(fields[2], v[2])?])
}

fn in_range(field: &'static str, value: f64, min: f64, max: f64) -> Result<f64, CodecError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(CodecError::OutOfRange { field, value, min, max })
    }
}

/// One sensor frame as it goes on the wire: the HIL_GPS (if a fix came with it) and the RAW_RPM
/// (if a rotor speed reading came) are sent first, in that order.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorMessages {
    pub gps: Option<HIL_GPS_DATA>,
    pub rpm: Option<RAW_RPM_DATA>,
    pub sensor: HIL_SENSOR_DATA,
}

/// A decoded HIL_SENSOR: the frame without GPS (GPS travels in its own message) and the
/// RESET flag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodedSensor {
    pub frame: SensorFrame,
    pub reset: bool,
}

/// SensorFrame → HIL_SENSOR (+ HIL_GPS). `reset` sets HIL_SENSOR_UPDATED_RESET (first frame of
/// a restarted plant). Fields without a new sample are sent as 0 with their bits clear.
pub fn encode_sensor(frame: &SensorFrame, reset: bool) -> Result<SensorMessages, CodecError> {
    validate_frame(frame)?;
    let mut bits = UPDATED_IMU;
    let [xacc, yacc, zacc] = frame.imu.accel_b_m_s2;
    let [xgyro, ygyro, zgyro] = frame.imu.gyro_b_rad_s;
    let [xmag, ymag, zmag] = frame.mag_b_gauss.unwrap_or([0.0; 3]);
    if frame.mag_b_gauss.is_some() {
        bits |= UPDATED_MAG;
    }
    let baro = frame.baro.unwrap_or_default();
    if frame.baro.is_some() {
        bits |= UPDATED_BARO;
    }
    if reset {
        bits |= UPDATED_RESET;
    }
    let sensor = HIL_SENSOR_DATA {
        time_usec: frame.time_us,
        xacc,
        yacc,
        zacc,
        xgyro,
        ygyro,
        zgyro,
        xmag,
        ymag,
        zmag,
        abs_pressure: baro.abs_pressure_hpa,
        diff_pressure: 0.0,
        pressure_alt: baro.pressure_alt_m,
        temperature: baro.temperature_degc,
        fields_updated: HilSensorUpdatedFlags::from_bits_retain(bits),
        id: 0,
    };
    let gps = match &frame.gps {
        Some(fix) => Some(encode_gps(fix)?),
        None => None,
    };
    let rpm = match frame.rpm {
        Some(r) => Some(encode_rpm(r)?),
        None => None,
    };
    Ok(SensorMessages { gps, rpm, sensor })
}

/// A main rotor speed reading [rpm] → RAW_RPM index 0 (the way boards report an RPM sensor in
/// the common dialect; ArduPilot's own RPM message is in its dialect). Finite, in [0, RPM_MAX].
pub fn encode_rpm(rpm: f32) -> Result<RAW_RPM_DATA, CodecError> {
    in_range("RAW_RPM.frequency", finite("RAW_RPM.frequency", rpm)? as f64, 0.0, RPM_MAX)?;
    Ok(RAW_RPM_DATA { index: 0, frequency: rpm })
}

/// RAW_RPM → the main rotor speed [rpm]: `None` for another sensor index (not the main rotor's),
/// an error for a non-finite or out-of-range reading.
pub fn decode_rpm(d: &RAW_RPM_DATA) -> Result<Option<f32>, CodecError> {
    if d.index != 0 {
        return Ok(None);
    }
    encode_rpm(d.frequency).map(|m| Some(m.frequency))
}

fn validate_frame(f: &SensorFrame) -> Result<(), CodecError> {
    finite3(["xacc", "yacc", "zacc"], f.imu.accel_b_m_s2)?;
    finite3(["xgyro", "ygyro", "zgyro"], f.imu.gyro_b_rad_s)?;
    if let Some(m) = f.mag_b_gauss {
        finite3(["xmag", "ymag", "zmag"], m)?;
    }
    if let Some(b) = f.baro {
        finite3(["abs_pressure", "pressure_alt", "temperature"], [b.abs_pressure_hpa, b.pressure_alt_m, b.temperature_degc])?;
    }
    Ok(())
}

/// HIL_SENSOR → SensorFrame (gps None). All six IMU bits must be set; the mag and baro groups
/// must be all set or all clear. Every field of a set group must be finite.
pub fn decode_sensor(d: &HIL_SENSOR_DATA) -> Result<DecodedSensor, CodecError> {
    let bits = d.fields_updated.bits();
    if bits & UPDATED_IMU != UPDATED_IMU {
        return Err(CodecError::BadUpdateBits { bits, reason: "accelerometer and gyro must be updated in every frame" });
    }
    let group = |mask: u32, reason| match bits & mask {
        0 => Ok(false),
        m if m == mask => Ok(true),
        _ => Err(CodecError::BadUpdateBits { bits, reason }),
    };
    let has_mag = group(UPDATED_MAG, "magnetometer axes updated partially")?;
    let has_baro = group(UPDATED_BARO, "abs_pressure, pressure_alt and temperature must be updated together")?;
    let imu = ImuSample {
        accel_b_m_s2: finite3(["xacc", "yacc", "zacc"], [d.xacc, d.yacc, d.zacc])?,
        gyro_b_rad_s: finite3(["xgyro", "ygyro", "zgyro"], [d.xgyro, d.ygyro, d.zgyro])?,
    };
    let mag_b_gauss = if has_mag { Some(finite3(["xmag", "ymag", "zmag"], [d.xmag, d.ymag, d.zmag])?) } else { None };
    let baro = if has_baro {
        let [p, a, t] = finite3(["abs_pressure", "pressure_alt", "temperature"], [d.abs_pressure, d.pressure_alt, d.temperature])?;
        Some(BaroSample { abs_pressure_hpa: p, pressure_alt_m: a, temperature_degc: t })
    } else {
        None
    };
    Ok(DecodedSensor {
        frame: SensorFrame { time_us: d.time_usec, imu, mag_b_gauss, baro, gps: None, rpm: None },
        reset: bits & UPDATED_RESET != 0,
    })
}

/// GpsFix → HIL_GPS (time_usec = the fix's time of validity). Latitude/longitude out of the
/// earth are refused.
pub fn encode_gps(f: &GpsFix) -> Result<HIL_GPS_DATA, CodecError> {
    validate_gps(f.lat_e7, f.lon_e7)?;
    Ok(HIL_GPS_DATA {
        time_usec: f.time_us,
        lat: f.lat_e7,
        lon: f.lon_e7,
        alt: f.alt_mm,
        eph: f.eph_cm,
        epv: f.epv_cm,
        vel: f.vel_cm_s,
        vn: f.vn_cm_s,
        ve: f.ve_cm_s,
        vd: f.vd_cm_s,
        cog: f.cog_cdeg,
        fix_type: f.fix_type,
        satellites_visible: f.satellites_visible,
        id: 0,
        yaw: 0,
    })
}

fn validate_gps(lat_e7: i32, lon_e7: i32) -> Result<(), CodecError> {
    in_range("lat", lat_e7 as f64, -900_000_000.0, 900_000_000.0)?;
    in_range("lon", lon_e7 as f64, -1_800_000_000.0, 1_800_000_000.0)?;
    Ok(())
}

/// HIL_GPS → GpsFix.
pub fn decode_gps(d: &HIL_GPS_DATA) -> Result<GpsFix, CodecError> {
    validate_gps(d.lat, d.lon)?;
    Ok(GpsFix {
        time_us: d.time_usec,
        fix_type: d.fix_type,
        lat_e7: d.lat,
        lon_e7: d.lon,
        alt_mm: d.alt,
        eph_cm: d.eph,
        epv_cm: d.epv,
        vel_cm_s: d.vel,
        vn_cm_s: d.vn,
        ve_cm_s: d.ve,
        vd_cm_s: d.vd,
        cog_cdeg: d.cog,
        satellites_visible: d.satellites_visible,
    })
}

/// Mode flags carried with the actuator reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActuatorFlags {
    /// `mode` bit MAV_MODE_FLAG_SAFETY_ARMED (128).
    pub armed: bool,
    /// `flags` bit HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP (1): the sender runs in lockstep.
    pub lockstep: bool,
}

/// A decoded actuator reply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorReply {
    /// time_us of the sensor frame this reply answers.
    pub frame_time_us: u64,
    pub cmd: ActuatorCmd,
    pub flags: ActuatorFlags,
}

fn check_cmd(cmd: [f32; 4]) -> Result<(), CodecError> {
    const NAMES: [&str; 4] = ["controls[0] (d_lat)", "controls[1] (d_lon)", "controls[2] (d_col)", "controls[3] (d_yaw)"];
    for (name, v) in NAMES.iter().zip(cmd) {
        finite(name, v)?;
        in_range(name, v as f64, -1.0, 1.0)?;
    }
    Ok(())
}

/// ActuatorCmd → HIL_ACTUATOR_CONTROLS answering the frame of `frame_time_us`. `mode` always
/// carries MAV_MODE_FLAG_HIL_ENABLED (32), plus SAFETY_ARMED (128) when armed.
pub fn encode_actuators(frame_time_us: u64, cmd: &ActuatorCmd, flags: ActuatorFlags) -> Result<HIL_ACTUATOR_CONTROLS_DATA, CodecError> {
    let a = cmd.as_array();
    check_cmd(a)?;
    let mut controls = [0.0f32; 16];
    controls[..4].copy_from_slice(&a);
    controls[MOTOR_CONTROL] = encode_motor(cmd.motor)?;
    let mut mode = MavModeFlag::MAV_MODE_FLAG_HIL_ENABLED;
    if flags.armed {
        mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    let f = if flags.lockstep { HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP } else { HilActuatorControlsFlags::empty() };
    Ok(HIL_ACTUATOR_CONTROLS_DATA { time_usec: frame_time_us, flags: f, controls, mode })
}

/// The motor channel's index in HIL_ACTUATOR_CONTROLS.controls (the RSC output, H_RSC_*).
pub const MOTOR_CONTROL: usize = 4;

/// The motor output: NaN on the wire for "no motor channel" (`None`), else finite in [0, 1].
fn encode_motor(m: Option<f32>) -> Result<f32, CodecError> {
    match m {
        None => Ok(f32::NAN),
        Some(v) => Ok(in_range("controls[4] (motor)", finite("controls[4] (motor)", v)? as f64, 0.0, 1.0)? as f32),
    }
}

/// HIL_ACTUATOR_CONTROLS → reply. controls[0..3] must be finite and within [−1, 1];
/// controls[4] is the motor output: NaN = no motor channel (the plant's ideal governor), else
/// within [0, 1]; controls[5..15] are not used.
pub fn decode_actuators(d: &HIL_ACTUATOR_CONTROLS_DATA) -> Result<ActuatorReply, CodecError> {
    let a = [d.controls[0], d.controls[1], d.controls[2], d.controls[3]];
    check_cmd(a)?;
    let m = d.controls[MOTOR_CONTROL];
    let motor = if m.is_nan() { None } else { Some(encode_motor(Some(m))?) };
    Ok(ActuatorReply {
        frame_time_us: d.time_usec,
        cmd: ActuatorCmd { motor, ..ActuatorCmd::from_array(a) },
        flags: ActuatorFlags {
            armed: d.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
            lockstep: d.flags.contains(HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP),
        },
    })
}

fn round_to<T: TryFrom<i64>>(field: &'static str, v: f64, min: f64, max: f64) -> Result<T, CodecError> {
    let r = in_range(field, v.round(), min, max)?;
    T::try_from(r as i64).map_err(|_| CodecError::OutOfRange { field, value: v, min, max })
}

/// TruthState → HIL_STATE_QUATERNION. Lossy by the message's units: attitude and rates f32,
/// lat/lon 1e-7 deg, alt mm, velocity cm/s, specific force mG; airspeeds carry the ground speed
/// (the truth has no air data). Thrust and ground contact are not on the wire.
pub fn encode_truth(t: &TruthState) -> Result<HIL_STATE_QUATERNION_DATA, CodecError> {
    let all = t.pos_ned_m.iter().chain(&t.vel_ned_m_s).chain(&t.q_eb).chain(&t.omega_b_rad_s).chain(&t.accel_b_m_s2);
    if let Some(v) = all.chain([&t.lat_deg, &t.lon_deg, &t.alt_msl_m]).find(|v| !v.is_finite()) {
        return Err(CodecError::NonFinite { field: "truth", value: *v as f32 });
    }
    let v = t.vel_ned_m_s;
    let speed_cm_s = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * 100.0;
    // The whole i16 range: decode_truth takes −32768 too, so a decoded truth always re-encodes.
    let (i16_min, i16_max) = (i16::MIN as f64, i16::MAX as f64);
    let mg = |a: f64, f| round_to::<i16>(f, a / G0_M_S2 * 1000.0, i16_min, i16_max);
    let cms = |x: f64, f| round_to::<i16>(f, x * 100.0, i16_min, i16_max);
    Ok(HIL_STATE_QUATERNION_DATA {
        time_usec: t.time_us,
        attitude_quaternion: t.q_eb.map(|q| q as f32),
        rollspeed: t.omega_b_rad_s[0] as f32,
        pitchspeed: t.omega_b_rad_s[1] as f32,
        yawspeed: t.omega_b_rad_s[2] as f32,
        lat: round_to("lat", t.lat_deg * 1e7, -9e8, 9e8)?,
        lon: round_to("lon", t.lon_deg * 1e7, -1.8e9, 1.8e9)?,
        alt: round_to("alt", t.alt_msl_m * 1e3, i32::MIN as f64, i32::MAX as f64)?,
        vx: cms(v[0], "vx")?,
        vy: cms(v[1], "vy")?,
        vz: cms(v[2], "vz")?,
        ind_airspeed: round_to("ind_airspeed", speed_cm_s, 0.0, u16::MAX as f64)?,
        true_airspeed: round_to("true_airspeed", speed_cm_s, 0.0, u16::MAX as f64)?,
        xacc: mg(t.accel_b_m_s2[0], "xacc")?,
        yacc: mg(t.accel_b_m_s2[1], "yacc")?,
        zacc: mg(t.accel_b_m_s2[2], "zacc")?,
    })
}

/// HIL_STATE_QUATERNION → TruthState, NED position relative to `origin`. `thrust_n` = 0 and
/// `on_ground` = false: they are not on the wire.
pub fn decode_truth(d: &HIL_STATE_QUATERNION_DATA, origin: &GeoHome) -> Result<TruthState, CodecError> {
    let q = d.attitude_quaternion;
    for (i, name) in ["q[0]", "q[1]", "q[2]", "q[3]"].iter().enumerate() {
        finite(name, q[i])?;
    }
    let omega = finite3(["rollspeed", "pitchspeed", "yawspeed"], [d.rollspeed, d.pitchspeed, d.yawspeed])?;
    validate_gps(d.lat, d.lon)?;
    let (lat, lon, alt) = (d.lat as f64 * 1e-7, d.lon as f64 * 1e-7, d.alt as f64 * 1e-3);
    Ok(TruthState {
        time_us: d.time_usec,
        pos_ned_m: origin.to_ned(lat, lon, alt),
        vel_ned_m_s: [d.vx as f64 * 0.01, d.vy as f64 * 0.01, d.vz as f64 * 0.01],
        q_eb: q.map(|v| v as f64),
        omega_b_rad_s: omega.map(|v| v as f64),
        accel_b_m_s2: [d.xacc, d.yacc, d.zacc].map(|v| v as f64 * 1e-3 * G0_M_S2),
        lat_deg: lat,
        lon_deg: lon,
        alt_msl_m: alt,
        thrust_n: 0.0,
        on_ground: false,
    })
}
