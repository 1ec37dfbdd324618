//! Identification flights (thesis 5.2) on the MAVLink side: the AKRO_IDENT command
//! (MAV_CMD_USER_1 = 31010) that starts/stops the core's sweep from the ID_* parameters, the
//! STATUSTEXTs of its events, and the per-tick records written to the tlog while a sweep runs
//! (or LOG_IDENT = 1) for the identification tool.
//!
//! AKRO_IDENT: param1 = 1 start / 0 stop; param2 = channel override 1..4 (0 = ID_AXIS);
//! param3 = amplitude override (0 = ID_AMP). ω0, ω1, t1 come from ID_W0, ID_W1, ID_T1.

use super::param_table::ParamValues;
use crate::vehicle::Vehicle;
use akro_core::{ChirpConfig, CoreCommand, CoreEvent, CoreStatus, IdentChannel};
use akro_frames::SensorFrame;
use mavlink::dialects::common::*;

/// The command id (MAV_CMD_USER_1 in common.xml), documented as AKRO_IDENT.
pub const MAV_CMD_AKRO_IDENT: u16 = 31010;

/// MAV_RESULT_DENIED: a malformed command (its own parameters), before the core sees it.
use akro_traj::results::command::DENIED as RESULT_DENIED;

/// The sweep the parameters describe, with the command's overrides (0 = the parameter).
pub fn chirp_config(v: &ParamValues, axis_override: f32, amp_override: f32) -> Result<ChirpConfig, String> {
    let axis = if axis_override == 0.0 { v.id_axis } else { axis_override };
    let channel = (axis.fract() == 0.0 && (1.0..=4.0).contains(&axis))
        .then(|| IdentChannel::from_number(axis as u8))
        .flatten()
        .ok_or_else(|| format!("ident: axis {axis} is not 1..4 (1 d_lat, 2 d_lon, 3 d_col, 4 d_yaw)"))?;
    if !amp_override.is_finite() || amp_override < 0.0 {
        return Err(format!("ident: amplitude {amp_override} must be > 0 (0 = ID_AMP)"));
    }
    let amplitude = if amp_override == 0.0 { v.id_amp } else { amp_override };
    Ok(ChirpConfig {
        channel,
        amplitude: amplitude as f64,
        omega0_rad_s: v.id_w0_rad_s as f64,
        omega1_rad_s: v.id_w1_rad_s as f64,
        t1_s: v.id_t1_s as f64,
    })
}

/// AKRO_IDENT: Err is (MAV_RESULT, reason) for the COMMAND_ACK and the STATUSTEXT.
pub fn command<V: Vehicle>(p: &[f32; 7], values: &ParamValues, v: &mut V) -> Result<(), (u8, String)> {
    let core = |r: Result<(), akro_core::CommandError>| r.map_err(|e| (e.kind.mav_result(), e.reason));
    if p[0] == 0.0 {
        return core(v.command(CoreCommand::StopIdent));
    }
    if p[0] != 1.0 {
        return Err((RESULT_DENIED, format!("ident: param1 {} is neither 1 (start) nor 0 (stop)", p[0])));
    }
    let cfg = chirp_config(values, p[1], p[2]).map_err(|r| (RESULT_DENIED, r))?;
    core(v.command(CoreCommand::StartIdent(cfg)))
}

/// The STATUSTEXT of an identification event (None for other events). The texts begin with
/// "ident: start", "ident: done" and "ident: aborted" (tools match on them).
pub fn event_text(e: &CoreEvent) -> Option<(MavSeverity, String)> {
    Some(match e {
        CoreEvent::IdentStarted(c) => (
            MavSeverity::MAV_SEVERITY_INFO,
            format!(
                // ≤ 50 characters (one STATUSTEXT) for every valid configuration; w in rad/s, t1 in s.
                "ident: start {} A {:.3} w {:.1}-{:.1} t1 {:.1}",
                c.channel, c.amplitude, c.omega0_rad_s, c.omega1_rad_s, c.t1_s
            ),
        ),
        CoreEvent::IdentFinished { channel } => (MavSeverity::MAV_SEVERITY_INFO, format!("ident: done {channel}")),
        CoreEvent::IdentAborted { channel, reason } => (MavSeverity::MAV_SEVERITY_WARNING, format!("ident: aborted {channel}: {reason}")),
        _ => return None,
    })
}

/// ACTUATOR_CONTROL_TARGET (#140, group 0) of one tick: controls[0..4] = δlat, δlon, δcol, δyaw
/// as sent to the servos (after the sweep was added and clipped), [4] = the sweep's Δu (0 off),
/// [5] = its channel (0 off, 1..4), [6] = f_akro, [7] = 0. time_usec = the sensor frame time.
pub fn actuator_control_target(st: &CoreStatus) -> MavMessage {
    let a = st.actuators;
    let (du, ch) = st.ident.map_or((0.0, 0.0), |i| (i.delta_u as f32, i.channel.number() as f32));
    let f_akro = st.reference.map_or(0.0, |r| r.f_akro as f32);
    MavMessage::ACTUATOR_CONTROL_TARGET(ACTUATOR_CONTROL_TARGET_DATA {
        time_usec: st.time_us,
        controls: [a.d_lat, a.d_lon, a.d_col, a.d_yaw, du, ch, f_akro, 0.0],
        group_mlx: 0,
    })
}

/// The tlog records of one control tick: HIGHRES_IMU (the raw sensor frame), ATTITUDE_QUATERNION
/// and LOCAL_POSITION_NED (the EKF), ACTUATOR_CONTROL_TARGET (the servos and the sweep). All carry
/// the time of that tick's sensor frame.
pub fn tick_records(frame: &SensorFrame, st: &CoreStatus) -> [MavMessage; 4] {
    [
        super::telemetry::highres_imu(frame),
        super::telemetry::attitude_quaternion(st),
        super::telemetry::local_position_ned(st),
        actuator_control_target(st),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameters_and_overrides_make_the_chirp() {
        let v = ParamValues::default();
        let c = chirp_config(&v, 0.0, 0.0).unwrap();
        assert_eq!(c, ChirpConfig { channel: IdentChannel::Lat, amplitude: 0.05f32 as f64, omega0_rad_s: 2.0, omega1_rad_s: 60.0, t1_s: 30.0 });
        let c = chirp_config(&v, 3.0, 0.1).unwrap();
        assert_eq!((c.channel, c.amplitude), (IdentChannel::Col, 0.1f32 as f64));
        for bad in [5.0, -1.0, 2.5, f32::NAN] {
            assert!(chirp_config(&v, bad, 0.0).unwrap_err().contains("axis"), "{bad}");
        }
        assert!(chirp_config(&v, 0.0, -0.1).unwrap_err().contains("amplitude"));
        assert!(chirp_config(&v, 0.0, f32::NAN).is_err());
    }

    #[test]
    fn event_texts_and_record_layout() {
        let c = ChirpConfig { channel: IdentChannel::Yaw, amplitude: 0.02, omega0_rad_s: 2.0, omega1_rad_s: 60.0, t1_s: 10.0 };
        let (_, t) = event_text(&CoreEvent::IdentStarted(c)).unwrap();
        assert_eq!(t, "ident: start d_yaw A 0.020 w 2.0-60.0 t1 10.0");
        let widest = ChirpConfig { channel: IdentChannel::Yaw, amplitude: 0.3, omega0_rad_s: 100.0, omega1_rad_s: 141.0, t1_s: 300.0 };
        assert!(event_text(&CoreEvent::IdentStarted(widest)).unwrap().1.len() <= 50);
        let (_, t) = event_text(&CoreEvent::IdentAborted { channel: IdentChannel::Lat, reason: "disarmed".into() }).unwrap();
        assert_eq!(t, "ident: aborted d_lat: disarmed");
        assert!(event_text(&CoreEvent::Armed).is_none());
    }
}
