//! The one declaration of the daemon's parameters: name (≤ 16 chars), field, kind, default,
//! range, unit, whether a restart is needed, description. The macro generates the value struct
//! (`ParamValues`), the metadata table (`PARAMS`) the MAVLink parameter service serves, and the
//! Markdown table of `docs/params.md` (`markdown()`; a test keeps the file in sync).

/// Value kind on the wire (PARAM_VALUE.param_type; values are sent C-cast as float).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// MAV_PARAM_TYPE_REAL32
    Real,
    /// MAV_PARAM_TYPE_INT32 (value must be integral)
    Int,
}

impl Kind {
    pub fn mav_param_type(self) -> u8 {
        match self {
            Kind::Real => 9,
            Kind::Int => 6,
        }
    }
}

/// Metadata of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamMeta {
    pub name: &'static str,
    pub kind: Kind,
    pub default: f32,
    pub min: f32,
    pub max: f32,
    /// The only values allowed inside [min, max] (empty: any).
    pub choices: &'static [f32],
    pub unit: &'static str,
    /// Takes effect at the next start of the daemon (consumed when the core/plant is built).
    pub reboot: bool,
    pub description: &'static str,
}

/// LIM_RATE_DPS's upper bound: the core's `LimitsConfig::MAX_STICK_RATE_RAD_S` in deg/s, rounded
/// down to 0.1 so that the f32 table value converted back stays inside the core's bound.
const LIM_RATE_MAX_DPS: f32 = ((akro_core::LimitsConfig::MAX_STICK_RATE_RAD_S.to_degrees() * 10.0).floor() / 10.0) as f32;

/// The core's defaults, the one declaration of the LIM_*, WPNAV_SPEED, WVANE_GAIN, FS_* and
/// FENCE_* defaults below (the core reads its configuration from these parameters).
const LIM: akro_core::LimitsConfig = akro_core::LimitsConfig::DEFAULT;
const FS: akro_core::FailsafeConfig = akro_core::FailsafeConfig::DEFAULT;
const FENCE: akro_core::FenceConfig = akro_core::FenceConfig::DEFAULT;

macro_rules! declare_params {
    ($( $name:ident => $field:ident : $kind:ident = $default:expr, [$min:expr, $max:expr $(; $($choice:expr),+)?], $unit:literal, $reboot:literal, $doc:literal; )*) => {
        /// Current values of every parameter (field per parameter, in the declaration's units).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct ParamValues { $( #[doc = $doc] pub $field: f32, )* }

        impl Default for ParamValues {
            fn default() -> Self { Self { $( $field: $default, )* } }
        }

        /// The table, in declaration order (the MAVLink param_index).
        pub const PARAMS: &[ParamMeta] = &[
            $( ParamMeta { name: stringify!($name), kind: Kind::$kind, default: $default, min: $min, max: $max,
                           choices: &[$($($choice),+)?], unit: $unit, reboot: $reboot, description: $doc }, )*
        ];

        impl ParamValues {
            /// Value by table index.
            pub fn get(&self, index: usize) -> Option<f32> {
                let mut i = 0usize;
                $( if i == index { return Some(self.$field); } i += 1; )*
                let _ = i;
                None
            }
            /// Store a value by table index (no checks: use `ParamStore::set`).
            pub(crate) fn put(&mut self, index: usize, v: f32) {
                let mut i = 0usize;
                $( if i == index { self.$field = v; return; } i += 1; )*
                let _ = i;
            }
        }
    };
}

declare_params! {
    FS_GCS_ACTION => fs_gcs_action: Int = FS.gcs_loss_action as u8 as f32, [0.0, 3.0], "", false,
        "GCS link-loss failsafe while airborne: 0 continue the mission, 1 hold position, 2 RTL, 3 land.";
    FS_GCS_TIMEOUT => fs_gcs_timeout_s: Real = 5.0, [1.0, 120.0], "s", false,
        "Seconds without a GCS HEARTBEAT before the link counts as lost.";
    FS_EKF_DELAY => fs_ekf_delay_s: Real = FS.ekf_fail_delay_s as f32, [0.1, 10.0], "s", false,
        "Seconds the EKF may be invalid before the EKF failsafe (level attitude, slow descent).";
    FS_EKF_DESCENT => fs_ekf_descent_m_s: Real = FS.ekf_fail_descent_m_s as f32, [0.1, 3.0], "m/s", false,
        "Descent speed of the EKF failsafe.";
    FS_EKF_THRESH => fs_ekf_thresh: Real = FS.ekf_variance_threshold as f32, [0.5, 1.0], "", false,
        "EKF consistency failsafe (ArduPilot FS_EKF_THRESH): when two of the velocity, horizontal position and compass innovation test ratios (EKF_STATUS_REPORT variances) reach it for FS_EKF_DELAY in navigated flight, the EKF failsafe levels and descends; arming is refused while they do. 1 = only when measurements are being rejected.";
    FENCE_ALT_MIN => fence_alt_min_m: Real = FENCE.alt_min_m as f32, [0.0, 200.0], "m", false,
        "Geofence altitude floor above home while flying a mission (0 = off): counts once climbed 1 m above it after arming; below it in AUTO/GUIDED (not on a LAND/RTL item) the flight core switches to RTL.";
    FENCE_ENABLE => fence_enable: Int = FENCE.enabled as u8 as f32, [0.0, 1.0], "", false,
        "Geofence (ArduPilot FENCE_ENABLE): 1 checks the enabled FENCE_TYPE zones every step on the EKF position, refuses arming outside them and takes FENCE_ACTION at a new breach. MAV_CMD_DO_FENCE_ENABLE sets it too. FENCE_ALT_MIN works independently of it.";
    FENCE_ACTION => fence_action: Int = FENCE.action as u8 as f32, [0.0, 2.0], "", false,
        "What a new geofence breach does while flying in AUTO/GUIDED/LOITER/POSHOLD: 0 report only (STATUSTEXT, FENCE_STATUS), 1 RTL (to the nearest rally point or home; LAND if RTL is refused), 2 LAND. ArduPilot's 3-7 (SmartRTL, brake, guided) are refused. Pilot modes (STABILIZE/ACRO/BYPASS) are never overridden.";
    FENCE_TYPE => fence_type: Int = FENCE.types as f32, [0.0, 15.0], "", false,
        "Geofence zones checked (bitmask, ArduPilot): 1 maximum altitude FENCE_ALT_MAX, 2 circle of FENCE_RADIUS about home, 4 the uploaded polygons and circles, 8 minimum altitude (accepted; the floor is FENCE_ALT_MIN's own check).";
    FENCE_ALT_MAX => fence_alt_max_m: Real = FENCE.alt_max_m as f32, [10.0, 1000.0], "m", false,
        "Geofence maximum altitude above home (FENCE_TYPE bit 1).";
    FENCE_RADIUS => fence_radius_m: Real = FENCE.radius_m as f32, [30.0, 10000.0], "m", false,
        "Geofence circle about home: largest horizontal distance from home (FENCE_TYPE bit 2).";
    FENCE_MARGIN => fence_margin_m: Real = FENCE.margin_m as f32, [0.0, 10.0], "m", false,
        "Geofence margin: closer than this to a boundary already counts as a breach, so that the action starts before the boundary is crossed.";
    LIM_TILT_DEG => lim_tilt_deg: Real = akro_core::LimitsConfig::DEFAULT_TILT_DEG as f32, [5.0, 60.0], "deg", false,
        "STABILIZE: roll/pitch angle at full stick.";
    LIM_RATE_DPS => lim_rate_dps: Real = akro_core::LimitsConfig::DEFAULT_RATE_DPS as f32, [10.0, LIM_RATE_MAX_DPS], "deg/s", false,
        "STABILIZE/ACRO: rate at full stick (the core's bound 2 rad/s, rounded down to 0.1 deg/s; the gyros saturate at 121 deg/s).";
    LIM_CLIMB => lim_climb_m_s: Real = LIM.stick_max_climb_m_s as f32, [0.2, 5.0], "m/s", false,
        "STABILIZE: climb rate at full throttle deflection.";
    LIM_ALT_MAX => lim_alt_max_m: Real = LIM.max_alt_m as f32, [5.0, 500.0], "m", false,
        "Highest takeoff / guided altitude above home (and the highest a GUIDED command or setpoint may ask for).";
    LIM_DIST_MAX => lim_dist_max_m: Real = 2000.0, [50.0, 100000.0], "m", false,
        "Farthest a GUIDED command or setpoint (DO_REPOSITION, DO_ORBIT, NAV_LAND, SET_POSITION_TARGET_*, guided mission items) may put its target from home, horizontally: beyond it the command is DENIED with the distance (issue 17).";
    LIM_VZ => lim_vz_m_s: Real = LIM.vertical_speed_m_s as f32, [0.2, 3.0], "m/s", false,
        "Takeoff and landing vertical speed.";
    WPNAV_SPEED => wpnav_speed_m_s: Real = LIM.cruise_speed_m_s as f32, [0.5, 20.0], "m/s", false,
        "Cruise speed of GUIDED repositioning and RTL (DO_CHANGE_SPEED changes it in flight; setting this parameter resets it).";
    LIM_SPEED_MAX => lim_speed_max_m_s: Real = LIM.max_speed_m_s as f32, [1.0, 35.0], "m/s", false,
        "Highest speed DO_CHANGE_SPEED accepts in GUIDED/RTL: an upper bound on top of the trajectory compiler's airframe limit. Whatever this says, a GUIDED/RTL leg faster than the level-flight cruise limit (25.6 m/s, akro-traj) is refused when it is compiled (35 m/s is reachable only in a dive).";
    WVANE_GAIN => wvane_gain: Real = LIM.weathervane_gain as f32, [0.0, 2.0], "1/s", false,
        "Weathervane in a position hold (GUIDED/LOITER hold, AUTO holds): yaw rate [rad/s] per rad of roll the position loop adds beyond 1 deg, which turns the nose into the wind (ArduPilot WVANE_ENABLE/WVANE_GAIN, PX4 WV_GAIN); at most 0.5 rad/s; turned back once the hold ends. 0 = off: the heading is held.";
    HOLD_VEL_GAIN => hold_vel_gain: Real = LIM.hold_vel_gain as f32, [1.0, akro_core::LimitsConfig::MAX_HOLD_VEL_GAIN as f32], "", false,
        "Gain on the velocity loops in a position hold (the holds WVANE_GAIN acts in), ramped in and out over 2 s: 1 = the thesis's synthesised loops, 1.75 (default) = 1.75 times their gain, which damps the position hold (RTK hover truth RMS 0.039-0.049 m instead of 0.050-0.068 m; default-GPS control error 0.33 m instead of 0.38 m; docs/akrod.md \"Position hold figures\").";
    AKRO_GUIDE => akro_guide: Int = LIM.maneuver_tracking as u8 as f32, [0.0, 1.0], "", false,
        "Guidance through the aerobatic maneuvers (issue 16): 0 the thesis's open loop (8.3.4: the attitude loop on the planned attitude, open-loop collective, the path re-anchored afterwards); 1 the whole reference tracked (position and velocity errors in the reference body axes corrected through collective and attitude, faded in with f_akro), and the compiler's aerobatic floor margins of that mode for the missions compiled from then on. Applies at once; 1 -> 0 is refused while the trajectory being flown has a maneuver ahead. docs/akrod.md \"Maneuver tracking figures\".";
    SR_POSITION => sr_position_hz: Real = 4.0, [0.0, 50.0], "Hz", false,
        "Rate of GLOBAL_POSITION_INT, LOCAL_POSITION_NED and POSITION_TARGET_LOCAL_NED (reference path, while a trajectory is flown).";
    SR_ATTITUDE => sr_attitude_hz: Real = 10.0, [0.0, 50.0], "Hz", false,
        "Rate of ATTITUDE, ATTITUDE_QUATERNION and ATTITUDE_TARGET (reference attitude q_ref, while a trajectory is flown).";
    SR_EXT_STAT => sr_ext_stat_hz: Real = 2.0, [0.0, 50.0], "Hz", false,
        "Rate of SYS_STATUS, GPS_RAW_INT, MISSION_CURRENT, NAV_CONTROLLER_OUTPUT, EXTENDED_SYS_STATE.";
    SR_EXTRA2 => sr_extra2_hz: Real = 4.0, [0.0, 50.0], "Hz", false,
        "Rate of VFR_HUD.";
    SR_RC_CHAN => sr_rc_chan_hz: Real = 2.0, [0.0, 50.0], "Hz", false,
        "Rate of SERVO_OUTPUT_RAW.";
    SR_SIM_STATE => sr_sim_state_hz: Real = 10.0, [0.0, 50.0], "Hz", false,
        "Rate of SIM_STATE (simulation truth; 10 Hz or more by contract).";
    SYSID_MYGCS => sysid_mygcs: Int = 255.0, [1.0, 255.0], "", false,
        "System id of the ground station whose HEARTBEAT keeps the GCS link alive.";
    CTL_RATE_HZ => ctl_rate_hz: Int = 50.0, [50.0, 200.0; 50.0, 100.0, 200.0], "Hz", true,
        "Control rate: the core's step, the shipped controller file params/controllers_<rate>hz.toml (embedded) and the embedded plant's IMU rate; --controllers overrides the file (its rate wins).";
    SIM_GPS_NOISE => sim_gps_noise_m: Real = 0.8, [0.0, 50.0], "m", false,
        "Simulation (--sim): GPS horizontal white noise sigma per axis (0: a perfect receiver; the EKF assumes at least 0.015 m). Applies to the embedded plant from the next sensor frame; the EKF keeps the noise tuning of the value at start (restart to retune it). With --board the external plant keeps its own noise.";
    SIM_GPS_BIAS => sim_gps_bias_m: Real = 0.7, [0.0, 50.0], "m", false,
        "Simulation (--sim): GPS horizontal Gauss-Markov bias sigma per axis (the current bias is rescaled to the new sigma). Applies to the embedded plant from the next sensor frame; the EKF keeps the noise tuning of the value at start (restart to retune it). With --board the external plant keeps its own noise.";
    SIM_GYRO_NOISE => sim_gyro_noise: Real = 0.003, [0.0, 1.0], "rad/s", false,
        "Simulation (--sim): gyro white noise sigma per sample (0: a perfect gyro; the EKF assumes at least 0.0001 rad/s). Applies to the embedded plant from the next sensor frame; the EKF keeps the noise tuning of the value at start (restart to retune it). With --board the external plant keeps its own noise.";
    SIM_ACC_NOISE => sim_acc_noise: Real = 0.05, [0.0, 5.0], "m/s/s", false,
        "Simulation (--sim): accelerometer white noise sigma per sample (0: a perfect accelerometer; the EKF assumes at least 0.001 m/s/s). Applies to the embedded plant from the next sensor frame; the EKF keeps the noise tuning of the value at start (restart to retune it). With --board the external plant keeps its own noise.";
    SIM_BARO_NOISE => sim_baro_noise_m: Real = 0.3, [0.0, 10.0], "m", false,
        "Simulation (--sim): barometric altitude white noise sigma (0: a perfect barometer; the EKF assumes at least 0.01 m). Applies to the embedded plant from the next sensor frame; the EKF keeps the noise tuning of the value at start (restart to retune it). With --board the external plant keeps its own noise.";
    SIM_GPS_TYPE => sim_gps_type: Int = 0.0, [0.0, 2.0], "", false,
        "Simulation (--sim): GPS receiver class of the embedded plant: 0 sbas (3D fix, the SIM_GPS_NOISE / SIM_GPS_BIAS levels), 1 rtk_float (fix type 5), 2 rtk_fixed (fix type 6), each with its preset white noise, bias, latency and rate (docs/akrod.md). Applies from the next fix; the EKF takes its GPS noise from the fix type each fix reports, as with a real receiver. With --board the external plant keeps its own receiver (sim-plant --gps-type).";
    H_RSC_MODE => h_rsc_mode: Int = 0.0, [0.0, 2.0; 0.0, 2.0], "", false,
        "Rotor speed control (ArduPilot's H_RSC_MODE): 0 off, no motor channel (the helicopter's own governor, set by the pilot, holds the rotor speed: the thesis's AkroHeli); 2 set point: after arming the motor output (HIL_ACTUATOR_CONTROLS controls[4]) ramps from H_RSC_IDLE to H_RSC_SETPOINT over H_RSC_RAMP_TIME, takeoffs are refused (GUIDED) or wait (AUTO) until H_RSC_RUNUP_TIME has passed and the RPM sensor reads 95 % of the nominal speed; on disarm the output drops to idle. Changed disarmed only. ArduPilot's 1, 3 and 4 are not offered.";
    H_RSC_SETPOINT => h_rsc_setpoint: Int = 70.0, [10.0, 100.0], "%", false,
        "Rotor speed control: motor output in flight, the external governor's speed command (ArduPilot H_RSC_SETPOINT; the simulated governor holds the nominal 1650 rpm at 70 %).";
    H_RSC_IDLE => h_rsc_idle: Int = 0.0, [0.0, 50.0], "%", false,
        "Rotor speed control: motor output while disarmed (ArduPilot H_RSC_IDLE; must be below H_RSC_SETPOINT).";
    H_RSC_RAMP_TIME => h_rsc_ramp_time_s: Int = 1.0, [0.0, 60.0], "s", false,
        "Rotor speed control: time of the output ramp from idle to the set point after arming (ArduPilot H_RSC_RAMP_TIME).";
    H_RSC_RUNUP_TIME => h_rsc_runup_time_s: Int = 10.0, [0.0, 60.0], "s", false,
        "Rotor speed control: time the rotor needs to reach flight speed after arming; takeoffs wait for it (ArduPilot H_RSC_RUNUP_TIME; at least H_RSC_RAMP_TIME).";
    H_RSC_CRITICAL => h_rsc_critical: Int = 50.0, [0.0, 100.0], "%", false,
        "Rotor speed control: share of the run-up below which, the output at idle, the run-up counts as lost (ArduPilot H_RSC_CRITICAL).";
    AROT_ENABLE => arot_enable: Int = 1.0, [0.0, 1.0], "", false,
        "Autorotation (ArduPilot heli's AROT_ENABLE; akro's default 1, ArduPilot's 0): an engine failure in flight (the RPM reading below 97 % and falling faster than 10 %/s over two reading intervals, or below 93 % of 1650 rpm for 0.15 s; in a maneuver only below 80 % for 0.15 s) switches to mode AUTOROTATE: collective down at once, glide to home or the nearest rally point in reach (else straight ahead) with the rotor speed held, flare, touchdown, disarm; a mission loaded with legs out of gliding reach is announced (STATUSTEXT) (docs/akrod.md \"Autorotation\"). 0: nothing is done but the underspeed STATUSTEXT.";
    AROT_HS_SET_PT => arot_hs_set_pt_rpm: Int = 1500.0, [1300.0, 1800.0], "rpm", false,
        "Autorotation: rotor speed the collective holds in the glide (ArduPilot AROT_HS_SET_PT; 1500 rpm = 91 % of the nominal 1650).";
    AROT_TARG_SP => arot_targ_sp_cm_s: Int = 1100.0, [600.0, 2000.0], "cm/s", false,
        "Autorotation: ground speed of the glide (ArduPilot AROT_TARG_SP, same default); towards a site in reach the glide flies between 8 m/s and this, slower when the site is near, so that it arrives over it as the flare ends.";
    SIM_ENGINE_FAIL => sim_engine_fail: Int = 0.0, [0.0, 1.0], "", false,
        "Simulation (--sim): 1 fails the embedded plant's engine from the next step (no engine torque: the rotor speed decays; the baseline and training case of issue 20, docs/akrod.md \"Rotor speed\"); 0 repairs it. A stored 1 fails it from the start. With --board the external plant keeps its own engine.";
    ID_AXIS => id_axis: Int = 1.0, [1.0, 4.0], "", false,
        "Identification sweep (AKRO_IDENT, MAV_CMD_USER_1 31010): channel 1 d_lat, 2 d_lon, 3 d_col, 4 d_yaw (thesis 5.2).";
    ID_AMP => id_amp: Real = 0.05, [0.001, 0.3], "", false,
        "Identification sweep amplitude A (servo units, full deflection 1), eq. 5.6.";
    ID_W0 => id_w0_rad_s: Real = 2.0, [0.05, 100.0], "rad/s", false,
        "Identification sweep start/end frequency omega0, eq. 5.7 (must be below ID_W1).";
    ID_W1 => id_w1_rad_s: Real = 60.0, [0.1, 141.0], "rad/s", false,
        "Identification sweep highest frequency omega1, reached at ID_T1 (at most 0.9 x Nyquist of the 50 Hz loop = 141.4 rad/s).";
    ID_T1 => id_t1_s: Real = 30.0, [2.0, 300.0], "s", false,
        "Identification sweep: time from omega0 up to omega1; the frequency then falls back to omega0 over another ID_T1 (whole sweep 2 x ID_T1).";
    LOG_IDENT => log_ident: Int = 0.0, [0.0, 1.0], "", false,
        "1: write HIGHRES_IMU, ATTITUDE_QUATERNION, LOCAL_POSITION_NED and ACTUATOR_CONTROL_TARGET to the tlog at every control tick (always done while a sweep runs).";
    LOG_HIL => log_hil: Int = 1.0, [0.0, 1.0], "", false,
        "--board: 1 writes the plant link's HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION (received) and HIL_ACTUATOR_CONTROLS (sent) to the tlog, with the wall time stamp of every record (about 14 kB/s at 50 Hz); 0 leaves them out (long flights).";
}

/// Index of a parameter by name.
pub fn index_of(name: &str) -> Option<usize> {
    PARAMS.iter().position(|p| p.name == name)
}

/// `docs/params.md`, generated from the declaration.
pub fn markdown() -> String {
    let mut s = String::from(
        "# akrod parameters\n\nGenerated from `daemon/src/services/param_table.rs` (`akrod --params-md`); do not edit.\n\
         Set them with any GCS (PARAM_SET); changed values persist in `<state-dir>/params.toml` (saved \
         before the PARAM_VALUE that acknowledges them is sent).\n\n\
         Every value a range allows is one the flight core and the embedded plant accept, at start and \
         in flight (tested for both ends of every range and every allowed value). A stored value refused \
         at start (a hand-edited file) falls back to its default, said on stderr and by STATUSTEXT.\n\n\
         | name | default | range | unit | restart | description |\n|---|---|---|---|---|---|\n",
    );
    for p in PARAMS {
        let range = if p.choices.is_empty() {
            format!("{} … {}", p.min, p.max)
        } else {
            p.choices.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ")
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} |\n",
            p.name,
            p.default,
            range,
            p.unit,
            if p.reboot { "yes" } else { "no" },
            p.description
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_consistent() {
        let v = ParamValues::default();
        for (i, p) in PARAMS.iter().enumerate() {
            assert!(p.name.len() <= 16, "{} too long", p.name);
            assert!(p.min <= p.default && p.default <= p.max, "{} default out of range", p.name);
            assert!(p.choices.is_empty() || p.choices.contains(&p.default), "{} default is not a choice", p.name);
            assert!(p.choices.iter().all(|c| (p.min..=p.max).contains(c)), "{} choice out of range", p.name);
            assert_eq!(v.get(i), Some(p.default));
            assert_eq!(index_of(p.name), Some(i));
            if p.kind == Kind::Int {
                assert_eq!(p.default.fract(), 0.0);
            }
        }
        assert_eq!(v.get(PARAMS.len()), None);
        assert!(PARAMS.iter().find(|p| p.name == "SR_SIM_STATE").unwrap().default >= 10.0);
    }

    #[test]
    fn sim_noise_descriptions_name_the_ekf_floors() {
        use akro_nav::EkfConfig as E;
        for (name, floor) in [("SIM_GPS_NOISE", E::MIN_GPS_H_NOISE_M), ("SIM_GYRO_NOISE", E::MIN_GYRO_NOISE_RAD_S), ("SIM_ACC_NOISE", E::MIN_ACCEL_NOISE_M_S2), ("SIM_BARO_NOISE", E::MIN_BARO_NOISE_M)] {
            let p = PARAMS.iter().find(|p| p.name == name).unwrap();
            assert_eq!(p.min, 0.0, "{name}: a perfect simulated sensor is allowed");
            assert!(p.description.contains(&format!("the EKF assumes at least {floor} ")), "{name}: {}", p.description);
        }
    }

    #[test]
    fn docs_params_md_is_generated_from_the_table() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/params.md");
        let on_disk = std::fs::read_to_string(path).expect("docs/params.md exists (regenerate: akrod --params-md > docs/params.md)");
        assert_eq!(on_disk, markdown(), "docs/params.md is stale: run `akrod --params-md > docs/params.md`");
    }
}
