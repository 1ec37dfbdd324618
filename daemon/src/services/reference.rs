//! The reference path R* (thesis eq. 6.1) the core is flying, as telemetry: POSITION_TARGET_LOCAL_NED
//! (#85, reference position and velocity NED) and ATTITUDE_TARGET (#83, q_ref of calcQuatRef
//! eq. 7.32, the reference body rates and the nominal collective u*_col as thrust). Sent only while
//! a trajectory is flown (the core has a reference: mission, takeoff, hold, goto, RTL, land);
//! rates of the Position / Attitude stream groups, or SET_MESSAGE_INTERVAL. Pure functions.

use akro_core::CoreStatus;
use mavlink::dialects::common::*;

fn boot_ms(st: &CoreStatus) -> u32 {
    (st.time_us / 1000) as u32
}

/// POSITION_TARGET_LOCAL_NED: R* position and velocity (LOCAL_NED about home); acceleration,
/// force, yaw and yaw rate are marked ignored in type_mask.
pub fn position_target_local_ned(st: &CoreStatus) -> Option<MavMessage> {
    let r = st.reference?;
    use PositionTargetTypemask as M;
    let type_mask = M::POSITION_TARGET_TYPEMASK_AX_IGNORE
        | M::POSITION_TARGET_TYPEMASK_AY_IGNORE
        | M::POSITION_TARGET_TYPEMASK_AZ_IGNORE
        | M::POSITION_TARGET_TYPEMASK_YAW_IGNORE
        | M::POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE;
    Some(MavMessage::POSITION_TARGET_LOCAL_NED(POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: boot_ms(st),
        x: r.pos_ned_m[0] as f32,
        y: r.pos_ned_m[1] as f32,
        z: r.pos_ned_m[2] as f32,
        vx: r.vel_ned_m_s[0] as f32,
        vy: r.vel_ned_m_s[1] as f32,
        vz: r.vel_ned_m_s[2] as f32,
        afx: 0.0,
        afy: 0.0,
        afz: 0.0,
        yaw: 0.0,
        yaw_rate: 0.0,
        type_mask,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
    }))
}

/// ATTITUDE_TARGET: q_ref [w, x, y, z] (the attitude commanded to the attitude loop), the
/// reference body rates [rad/s] and thrust = the nominal collective u*_col (negative inverted).
pub fn attitude_target(st: &CoreStatus) -> Option<MavMessage> {
    let r = st.reference?;
    let q = r.q_ref;
    let w = r.omega_b_rad_s;
    Some(MavMessage::ATTITUDE_TARGET(ATTITUDE_TARGET_DATA {
        time_boot_ms: boot_ms(st),
        q: [q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32],
        body_roll_rate: w[0] as f32,
        body_pitch_rate: w[1] as f32,
        body_yaw_rate: w[2] as f32,
        thrust: r.u_nom[2] as f32,
        type_mask: AttitudeTargetTypemask::empty(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_core::{ReferenceState, *};

    fn status(reference: Option<ReferenceState>) -> CoreStatus {
        CoreStatus {
            time_us: 12_345_678,
            mode: FlightMode::Auto,
            armed: true,
            landed: LandedState::InAir,
            reference,
            ..CoreStatus::default()
        }
    }

    #[test]
    fn reference_fields_and_masks() {
        let p = akro_params::HeliParams::akroheli();
        let mut reference = akro_traj::TrajectoryGenerator::hover_at([0.0; 3], 0.0, false, &p, 0.02).step([0.0; 3], [0.0; 3]);
        reference.node.pos_ned_m = [10.0, -5.0, -20.0];
        reference.node.vel_ned_m_s = [3.0, 0.5, -0.25];
        reference.node.omega_b_rad_s = [0.1, -0.2, 0.3];
        reference.node.u_nom = [0.0, 0.0, 0.34, 0.0];
        let r = ReferenceState { reference, q_ref: [0.9, 0.1, -0.2, 0.3] };
        let st = status(Some(r));
        let Some(MavMessage::POSITION_TARGET_LOCAL_NED(p)) = position_target_local_ned(&st) else { panic!() };
        assert_eq!((p.time_boot_ms, p.x, p.y, p.z, p.vx, p.vy, p.vz), (12_345, 10.0, -5.0, -20.0, 3.0, 0.5, -0.25));
        assert_eq!(p.type_mask.bits(), 64 | 128 | 256 | 1024 | 2048, "pos + vel valid");
        assert_eq!(p.coordinate_frame, MavFrame::MAV_FRAME_LOCAL_NED);
        let Some(MavMessage::ATTITUDE_TARGET(a)) = attitude_target(&st) else { panic!() };
        assert_eq!((a.q, a.body_roll_rate, a.body_pitch_rate, a.body_yaw_rate, a.thrust), ([0.9, 0.1, -0.2, 0.3], 0.1, -0.2, 0.3, 0.34));
        assert_eq!(a.type_mask.bits(), 0);
        assert!(position_target_local_ned(&status(None)).is_none() && attitude_target(&status(None)).is_none());
    }
}
