//! The navigation solution and EKF health as the core's status reports them.

use crate::api::{EkfHealth, NavState};
use akro_nav::{EkfStatus, NavSolution};

pub fn nav_state(n: &NavSolution) -> NavState {
    NavState {
        time_us: n.time_us,
        pos_ned_m: n.pos_ned_m.into(),
        vel_ned_m_s: n.vel_ned_m_s.into(),
        q_eb: [n.q_eb.w, n.q_eb.i, n.q_eb.j, n.q_eb.k],
        euler_rad: n.euler_rpy_rad,
        omega_b_rad_s: n.omega_b_rad_s.into(),
        lat_deg: n.lat_deg,
        lon_deg: n.lon_deg,
        alt_msl_m: n.alt_msl_m,
        att_valid: n.valid.attitude,
        pos_h_valid: n.valid.pos_horiz,
        pos_v_valid: n.valid.pos_vert,
        pos_std_m: n.pos_std_m,
        vel_std_m_s: n.vel_std_m_s,
    }
}

pub fn ekf_health(s: &EkfStatus, n: &NavSolution) -> EkfHealth {
    let v = s.ekf_status_report_variances();
    let c = &s.counters;
    let rejected = c.imu_rejected + c.gps_bad + c.gps_pos_gated + c.gps_vel_gated + c.baro_bad + c.baro_gated + c.mag_bad + c.mag_gated;
    EkfHealth {
        velocity_variance: v[0],
        pos_horiz_variance: v[1],
        pos_vert_variance: v[2],
        compass_variance: v[3],
        terrain_alt_variance: 0.0,
        flags: s.ekf_flags,
        rejected_count: rejected.min(u32::MAX as u64) as u32,
        gyro_clipped: n.gyro_clipped,
    }
}
