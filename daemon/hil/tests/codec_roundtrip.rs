//! Property tests: random finite frames and commands survive encode → MAVLink 2 bytes → parse →
//! decode bit for bit; non-finite values are refused.

use akro_frames::{ActuatorCmd, BaroSample, GpsFix, ImuSample, SensorFrame};
use akro_hil::codec::{decode_actuators, decode_gps, decode_rpm, decode_sensor, encode_actuators, encode_rpm, encode_sensor, ActuatorFlags, CodecError};
use akro_hil::mavlink::dialects::common::MavMessage;
use akro_hil::{BoardEvent, BoardLinkConfig, FrameEncoder, HilBoardLink, StreamParser};
use proptest::prelude::*;

fn finite_f32() -> impl Strategy<Value = f32> {
    use proptest::num::f32::*;
    POSITIVE | NEGATIVE | NORMAL | SUBNORMAL | ZERO
}

fn v3() -> impl Strategy<Value = [f32; 3]> {
    [finite_f32(), finite_f32(), finite_f32()]
}

prop_compose! {
    fn gps_fix()(time_us in 0u64..u64::MAX / 2, fix_type in 0u8..=6, lat_e7 in -900_000_000i32..=900_000_000,
                 lon_e7 in -1_800_000_000i32..=1_800_000_000, alt_mm: i32, eph_cm: u16, epv_cm: u16, vel_cm_s: u16,
                 vn_cm_s: i16, ve_cm_s: i16, vd_cm_s: i16, cog_cdeg: u16, satellites_visible: u8) -> GpsFix {
        GpsFix { time_us, fix_type, lat_e7, lon_e7, alt_mm, eph_cm, epv_cm, vel_cm_s, vn_cm_s, ve_cm_s, vd_cm_s, cog_cdeg, satellites_visible }
    }
}

prop_compose! {
    fn sensor_frame()(time_us in 1u64..u64::MAX / 2, accel in v3(), gyro in v3(), mag in proptest::option::of(v3()),
                      baro in proptest::option::of(v3()), gps in proptest::option::of(gps_fix()),
                      rpm in proptest::option::of(0.0f32..=20_000.0)) -> SensorFrame {
        SensorFrame {
            time_us,
            imu: ImuSample { accel_b_m_s2: accel, gyro_b_rad_s: gyro },
            mag_b_gauss: mag,
            baro: baro.map(|b| BaroSample { abs_pressure_hpa: b[0], pressure_alt_m: b[1], temperature_degc: b[2] }),
            // The fix is never newer than the frame it rides with.
            gps: gps.map(|g| GpsFix { time_us: g.time_us.min(time_us), ..g }),
            rpm,
        }
    }
}

fn bits(f: &SensorFrame) -> Vec<u32> {
    let mut v: Vec<u32> = f.imu.accel_b_m_s2.iter().chain(&f.imu.gyro_b_rad_s).map(|x| x.to_bits()).collect();
    v.extend(f.mag_b_gauss.iter().flatten().map(|x| x.to_bits()));
    v.extend(f.baro.iter().flat_map(|b| [b.abs_pressure_hpa, b.pressure_alt_m, b.temperature_degc]).map(|x| x.to_bits()));
    v
}

/// Encode a frame into the bytes a plant sends.
fn wire(frame: &SensorFrame, reset: bool) -> Vec<u8> {
    let m = encode_sensor(frame, reset).unwrap();
    let mut enc = FrameEncoder::new(1, 1);
    let mut out = Vec::new();
    if let Some(g) = m.gps {
        enc.encode_into(&MavMessage::HIL_GPS(g), &mut out);
    }
    if let Some(r) = m.rpm {
        enc.encode_into(&MavMessage::RAW_RPM(r), &mut out);
    }
    enc.encode_into(&MavMessage::HIL_SENSOR(m.sensor), &mut out);
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn sensor_frames_round_trip_bit_exact(frame in sensor_frame()) {
        let mut p = StreamParser::new();
        let msgs = p.push(&wire(&frame, false));
        let mut got = None;
        let mut gps = None;
        let mut rpm = None;
        for (_, m) in &msgs {
            match m {
                MavMessage::HIL_GPS(g) => gps = Some(decode_gps(g).unwrap()),
                MavMessage::RAW_RPM(r) => rpm = decode_rpm(r).unwrap(),
                MavMessage::HIL_SENSOR(s) => got = Some(decode_sensor(s).unwrap()),
                _ => prop_assert!(false, "unexpected message"),
            }
        }
        let got = got.unwrap();
        prop_assert!(!got.reset);
        let back = SensorFrame { gps, rpm, ..got.frame };
        prop_assert_eq!(bits(&back), bits(&frame));
        prop_assert_eq!(back.mag_b_gauss.is_some(), frame.mag_b_gauss.is_some());
        prop_assert_eq!(back.baro.is_some(), frame.baro.is_some());
        prop_assert_eq!(back.gps, frame.gps);
        prop_assert_eq!(back.rpm.map(f32::to_bits), frame.rpm.map(f32::to_bits));
        prop_assert_eq!(back.time_us, frame.time_us);
    }

    #[test]
    fn sensor_frames_round_trip_through_the_board_link(frame in sensor_frame()) {
        let mut link = HilBoardLink::new(BoardLinkConfig::default());
        let ev = link.on_bytes(0, &wire(&frame, true));
        let frames: Vec<_> = ev.iter().filter_map(|e| if let BoardEvent::Frame(f) = e { Some(*f) } else { None }).collect();
        prop_assert_eq!(frames.len(), 1);
        prop_assert!(ev.contains(&BoardEvent::PlantReset));
        prop_assert_eq!(bits(&frames[0]), bits(&frame));
        prop_assert_eq!(frames[0].gps, frame.gps);
        prop_assert_eq!(frames[0].rpm.map(f32::to_bits), frame.rpm.map(f32::to_bits));
    }

    #[test]
    fn actuator_commands_round_trip_bit_exact(a in [-1.0f32..=1.0, -1.0f32..=1.0, -1.0f32..=1.0, -1.0f32..=1.0],
                                              t: u64, armed: bool, lockstep: bool) {
        let cmd = ActuatorCmd::from_array(a);
        let flags = ActuatorFlags { armed, lockstep };
        let d = encode_actuators(t, &cmd, flags).unwrap();
        let bytes = FrameEncoder::new(1, 1).encode(&MavMessage::HIL_ACTUATOR_CONTROLS(d));
        let msgs = StreamParser::new().push(&bytes);
        prop_assert_eq!(msgs.len(), 1);
        let MavMessage::HIL_ACTUATOR_CONTROLS(d) = &msgs[0].1 else { panic!("wrong message") };
        let r = decode_actuators(d).unwrap();
        prop_assert_eq!(r.cmd.as_array().map(f32::to_bits), a.map(f32::to_bits));
        prop_assert_eq!(r.frame_time_us, t);
        prop_assert_eq!(r.flags, flags);
    }

    #[test]
    fn any_non_finite_sensor_field_is_refused(frame in sensor_frame(), field in 0usize..12, bad in prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)]) {
        let mut f = SensorFrame { mag_b_gauss: Some([0.3, 0.0, 0.4]), baro: Some(BaroSample::default()), ..frame };
        match field {
            0..=2 => f.imu.accel_b_m_s2[field] = bad,
            3..=5 => f.imu.gyro_b_rad_s[field - 3] = bad,
            6..=8 => f.mag_b_gauss.as_mut().unwrap()[field - 6] = bad,
            9 => f.baro.as_mut().unwrap().abs_pressure_hpa = bad,
            10 => f.baro.as_mut().unwrap().pressure_alt_m = bad,
            _ => f.baro.as_mut().unwrap().temperature_degc = bad,
        }
        let is_non_finite = matches!(encode_sensor(&f, false), Err(CodecError::NonFinite { .. }));
        prop_assert!(is_non_finite);
        // The same value forced onto the wire is refused by the receiver, and counted.
        let mut d = encode_sensor(&SensorFrame { mag_b_gauss: Some([0.3, 0.0, 0.4]), baro: Some(BaroSample::default()), ..frame }, false).unwrap().sensor;
        let slot = [&mut d.xacc, &mut d.yacc, &mut d.zacc, &mut d.xgyro, &mut d.ygyro, &mut d.zgyro, &mut d.xmag, &mut d.ymag, &mut d.zmag,
                    &mut d.abs_pressure, &mut d.pressure_alt, &mut d.temperature];
        *slot.into_iter().nth(field).unwrap() = bad;
        let is_non_finite = matches!(decode_sensor(&d), Err(CodecError::NonFinite { .. }));
        prop_assert!(is_non_finite);
        let mut link = HilBoardLink::new(BoardLinkConfig::default());
        let ev = link.on_bytes(0, &FrameEncoder::new(1, 1).encode(&MavMessage::HIL_SENSOR(d)));
        prop_assert!(!ev.iter().any(|e| matches!(e, BoardEvent::Frame(_))));
        prop_assert_eq!(link.stats().invalid, 1);
    }
}

#[test]
fn fields_updated_bits_select_mag_and_baro() {
    let f = SensorFrame { time_us: 20_000, mag_b_gauss: Some([0.2, 0.0, 0.4]), baro: None, ..Default::default() };
    let m = encode_sensor(&f, false).unwrap();
    assert_eq!(m.sensor.fields_updated.bits(), 0x3F | 0x1C0);
    let f = SensorFrame { time_us: 20_000, mag_b_gauss: None, baro: Some(BaroSample { abs_pressure_hpa: 955.0, pressure_alt_m: 488.0, temperature_degc: 11.8 }), ..Default::default() };
    let mut d = encode_sensor(&f, true).unwrap().sensor;
    assert_eq!(d.fields_updated.bits(), 0x3F | 0x200 | 0x800 | 0x1000 | 0x8000_0000);
    let dec = decode_sensor(&d).unwrap();
    assert!(dec.reset && dec.frame.mag_b_gauss.is_none() && dec.frame.baro == f.baro);
    // A NaN in a field that is not flagged as updated is not used, hence not an error.
    d.xmag = f32::NAN;
    assert!(decode_sensor(&d).is_ok());
    // Partial groups and missing IMU bits are refused.
    for bad in [0x3F | 0x40, 0x3F | 0x200, 0x1F] {
        d.fields_updated = akro_hil::mavlink::dialects::common::HilSensorUpdatedFlags::from_bits_retain(bad);
        assert!(matches!(decode_sensor(&d), Err(CodecError::BadUpdateBits { .. })), "{bad:#x}");
    }
}

#[test]
fn actuator_values_out_of_range_or_nan_are_refused() {
    for v in [f32::NAN, f32::INFINITY, 1.0001, -1.5] {
        let cmd = ActuatorCmd { d_col: v, ..Default::default() };
        assert!(encode_actuators(0, &cmd, ActuatorFlags::default()).is_err(), "{v}");
        let mut d = encode_actuators(0, &ActuatorCmd::default(), ActuatorFlags::default()).unwrap();
        d.controls[2] = v;
        assert!(decode_actuators(&d).is_err(), "{v}");
    }
    // Flag bits on the wire: LOCKSTEP = flags bit 0, armed = mode bit 7, HIL_ENABLED = mode bit 5.
    let d = encode_actuators(5, &ActuatorCmd::default(), ActuatorFlags { armed: true, lockstep: true }).unwrap();
    assert_eq!(d.flags.bits(), 1);
    assert_eq!(d.mode.bits(), 128 | 32);
    let d = encode_actuators(5, &ActuatorCmd::default(), ActuatorFlags { armed: false, lockstep: false }).unwrap();
    assert_eq!((d.flags.bits(), d.mode.bits()), (0, 32));
}

#[test]
fn truth_round_trip_within_wire_resolution() {
    use akro_frames::TruthState;
    use akro_hil::codec::{decode_truth, encode_truth};
    let origin = akro_frames::GeoHome::DEFAULT;
    // 100 m north, 50 m west, 30 m up, geodetic by the one conversion (akro_frames::geo).
    let (lat_deg, lon_deg, alt_msl_m) = origin.to_geo([100.0, -50.0, -30.0]);
    let t = TruthState {
        time_us: 1_000_000,
        pos_ned_m: [100.0, -50.0, -30.0],
        vel_ned_m_s: [3.21, -1.5, 0.25],
        q_eb: [0.9238795, 0.0, 0.0, 0.3826834],
        omega_b_rad_s: [0.1, -0.2, 0.3],
        accel_b_m_s2: [0.0, 0.0, -9.80665],
        lat_deg,
        lon_deg,
        alt_msl_m,
        thrust_n: 66.0,
        on_ground: false,
    };
    let d = encode_truth(&t).unwrap();
    assert_eq!(d.zacc, -1000);
    assert_eq!((d.vx, d.vy, d.vz), (321, -150, 25));
    // 30 m above home, plus the ≈ 1 mm the tangent plane rises above the ellipsoid in 112 m.
    assert_eq!(d.alt, 518_001);
    let back = decode_truth(&d, &origin).unwrap();
    // Within half a unit of the wire: 1e-7 deg is 11.1 mm north, 7.5 mm east at 47° N; alt 1 mm.
    assert!((back.pos_ned_m[0] - 100.0).abs() < 5.6e-3, "{:?}", back.pos_ned_m);
    assert!((back.pos_ned_m[1] + 50.0).abs() < 3.8e-3, "{:?}", back.pos_ned_m);
    assert!((back.pos_ned_m[2] + 30.0).abs() < 0.5e-3, "{:?}", back.pos_ned_m);
    assert!((back.q_eb[3] - 0.3826834).abs() < 1e-7);
    assert!(encode_truth(&TruthState { q_eb: [f64::NAN, 0.0, 0.0, 0.0], ..t }).is_err());
}

/// Found by the hil_codec fuzz target (tools/fuzz): a HIL_STATE_QUATERNION with vz = −32768 cm/s
/// (i16::MIN) decoded, but the encoder's range stopped at −32767, so the decoded truth did not
/// re-encode. Every i16 velocity and acceleration now survives decode → encode → decode.
#[test]
fn truth_at_the_i16_extremes_round_trips() {
    use akro_hil::codec::{decode_truth, encode_truth};
    use akro_hil::mavlink::dialects::common::HIL_STATE_QUATERNION_DATA;
    let origin = akro_frames::GeoHome::DEFAULT;
    for x in [i16::MIN, i16::MAX] {
        let d = HIL_STATE_QUATERNION_DATA {
            attitude_quaternion: [1.0, 0.0, 0.0, 0.0],
            lat: 473_977_420,
            lon: 85_455_940,
            alt: 488_000,
            vx: x,
            vy: x,
            vz: x,
            xacc: x,
            yacc: x,
            zacc: x,
            ..Default::default()
        };
        let t = decode_truth(&d, &origin).unwrap();
        let e = encode_truth(&t).unwrap_or_else(|e| panic!("{x}: decoded truth does not re-encode: {e}"));
        assert_eq!((e.vx, e.vy, e.vz, e.xacc, e.yacc, e.zacc), (x, x, x, x, x, x));
    }
}

#[test]
fn rpm_readings_out_of_range_are_refused_and_other_sensors_ignored() {
    use akro_hil::mavlink::dialects::common::RAW_RPM_DATA;
    for bad in [f32::NAN, f32::INFINITY, -1.0, 20_001.0] {
        assert!(encode_rpm(bad).is_err(), "{bad}");
        assert!(decode_rpm(&RAW_RPM_DATA { index: 0, frequency: bad }).is_err(), "{bad}");
    }
    assert_eq!(decode_rpm(&RAW_RPM_DATA { index: 0, frequency: 1650.0 }), Ok(Some(1650.0)));
    // Another RPM sensor (a second engine, a wheel) is not the main rotor's: ignored.
    assert_eq!(decode_rpm(&RAW_RPM_DATA { index: 1, frequency: 1650.0 }), Ok(None));
    // A bad reading on the board link is rejected and the frame still goes through, without it.
    let mut link = HilBoardLink::new(BoardLinkConfig::default());
    let mut enc = FrameEncoder::new(1, 1);
    let mut bytes = enc.encode(&MavMessage::RAW_RPM(RAW_RPM_DATA { index: 0, frequency: -5.0 }));
    let f = SensorFrame { time_us: 20_000, ..Default::default() };
    bytes.extend(wire(&f, true));
    let ev = link.on_bytes(0, &bytes);
    assert!(ev.iter().any(|e| matches!(e, BoardEvent::Rejected(_))), "{ev:?}");
    let frames: Vec<_> = ev.iter().filter_map(|e| if let BoardEvent::Frame(f) = e { Some(*f) } else { None }).collect();
    assert_eq!(frames.len(), 1);
    assert_eq!(frames[0].rpm, None);
}

#[test]
fn the_motor_channel_rides_in_controls_4() {
    for motor in [None, Some(0.0), Some(0.7), Some(1.0)] {
        let cmd = ActuatorCmd { d_col: 0.3, motor, ..Default::default() };
        let d = encode_actuators(5, &cmd, ActuatorFlags::default()).unwrap();
        assert_eq!(d.controls[4].is_nan(), motor.is_none());
        assert_eq!(decode_actuators(&d).unwrap().cmd, cmd);
    }
    for bad in [-0.1f32, 1.5, f32::INFINITY] {
        assert!(encode_actuators(5, &ActuatorCmd { motor: Some(bad), ..Default::default() }, ActuatorFlags::default()).is_err(), "{bad}");
        let mut d = encode_actuators(5, &ActuatorCmd::default(), ActuatorFlags::default()).unwrap();
        d.controls[4] = bad;
        assert!(decode_actuators(&d).is_err(), "{bad}");
    }
}
