//! The flight-core configuration carried by parameters: LIM_*, WPNAV_SPEED, WVANE_GAIN, HOLD_VEL_GAIN and AKRO_GUIDE → `LimitsConfig`,
//! FS_GCS_ACTION and FS_EKF_* → `FailsafeConfig`. Used when the core is built and, on PARAM_SET,
//! to apply a change at once (`CoreCommand::SetLimits` / `SetFailsafe`) or refuse it.

use super::param_table::{ParamValues, PARAMS};
use crate::vehicle::Vehicle;
use akro_core::{AutorotationConfig, CoreCommand, FailsafeConfig, GcsLossAction, LimitsConfig, RscConfig, RscMode};

/// An f32 parameter as the decimal it was written as (its shortest round-trip text), not its
/// binary value widened: 0.8f32 → 0.8, where `0.8f32 as f64` is 0.800000011920929.
pub fn decimal_f64(x: f32) -> f64 {
    x.to_string().parse().unwrap_or(x as f64)
}

/// FS_GCS_ACTION: 0 continue, 1 hold, 2 RTL, 3 land (anything else holds).
pub fn gcs_loss_action(v: &ParamValues) -> GcsLossAction {
    match v.fs_gcs_action as u8 {
        0 => GcsLossAction::Continue,
        2 => GcsLossAction::Rtl,
        3 => GcsLossAction::Land,
        _ => GcsLossAction::Hold,
    }
}

/// The limits the parameters describe (degrees → radians).
pub fn limits(v: &ParamValues) -> LimitsConfig {
    LimitsConfig {
        stick_max_tilt_rad: (v.lim_tilt_deg as f64).to_radians(),
        stick_max_rate_rad_s: (v.lim_rate_dps as f64).to_radians(),
        stick_max_climb_m_s: v.lim_climb_m_s as f64,
        max_alt_m: v.lim_alt_max_m as f64,
        vertical_speed_m_s: v.lim_vz_m_s as f64,
        cruise_speed_m_s: v.wpnav_speed_m_s as f64,
        max_speed_m_s: v.lim_speed_max_m_s as f64,
        weathervane_gain: decimal_f64(v.wvane_gain),
        hold_vel_gain: decimal_f64(v.hold_vel_gain),
        maneuver_tracking: v.akro_guide >= 0.5,
    }
}

/// The failsafe settings the parameters describe.
pub fn failsafe(v: &ParamValues) -> FailsafeConfig {
    FailsafeConfig {
        gcs_loss_action: gcs_loss_action(v),
        ekf_fail_descent_m_s: v.fs_ekf_descent_m_s as f64,
        ekf_fail_delay_s: v.fs_ekf_delay_s as f64,
        ekf_variance_threshold: decimal_f64(v.fs_ekf_thresh),
    }
}

/// The rotor speed control the H_RSC_* parameters describe (percent → 0..1).
pub fn rsc(v: &ParamValues) -> RscConfig {
    RscConfig {
        mode: if v.h_rsc_mode as u8 == 2 { RscMode::Setpoint } else { RscMode::Off },
        setpoint: v.h_rsc_setpoint as f64 / 100.0,
        idle: v.h_rsc_idle as f64 / 100.0,
        ramp_time_s: v.h_rsc_ramp_time_s as f64,
        runup_time_s: v.h_rsc_runup_time_s as f64,
        critical: v.h_rsc_critical as f64 / 100.0,
        ..RscConfig::DEFAULT
    }
}

/// The autorotation the AROT_* parameters describe (cm/s → m/s).
pub fn autorotation(v: &ParamValues) -> AutorotationConfig {
    AutorotationConfig {
        enabled: v.arot_enable >= 0.5,
        head_speed_rpm: v.arot_hs_set_pt_rpm as f64,
        glide_speed_m_s: v.arot_targ_sp_cm_s as f64 / 100.0,
    }
}

/// Which core configuration a parameter belongs to (None: not the core's, or applied elsewhere).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoreGroup {
    Limits,
    Failsafe,
    /// FENCE_* (FENCE_ALT_MIN included: the core's altitude floor).
    Fence,
    /// H_RSC_*.
    Rsc,
    /// AROT_*.
    Autorotation,
}

pub fn group_of(name: &str) -> Option<CoreGroup> {
    if name.starts_with("LIM_") || name == "WPNAV_SPEED" || name == "WVANE_GAIN" || name == "HOLD_VEL_GAIN" || name == "AKRO_GUIDE" {
        Some(CoreGroup::Limits)
    } else if name.starts_with("FS_EKF_") {
        Some(CoreGroup::Failsafe)
    } else if name.starts_with("FENCE_") {
        Some(CoreGroup::Fence)
    } else if name.starts_with("H_RSC_") {
        Some(CoreGroup::Rsc)
    } else if name.starts_with("AROT_") {
        Some(CoreGroup::Autorotation)
    } else {
        None
    }
}

/// Hand the candidate `values` (parameter `index` just changed) to the core; Err is the core's
/// reason for refusing them (the caller keeps the old value).
pub fn apply<V: Vehicle>(values: &ParamValues, index: usize, v: &mut V) -> Result<(), String> {
    let cmd = match PARAMS.get(index).and_then(|p| group_of(p.name)) {
        Some(CoreGroup::Limits) => CoreCommand::SetLimits(limits(values)),
        Some(CoreGroup::Failsafe) => CoreCommand::SetFailsafe(failsafe(values)),
        Some(CoreGroup::Fence) => CoreCommand::SetFenceConfig(super::fence::config(values)),
        Some(CoreGroup::Rsc) => CoreCommand::SetRsc(rsc(values)),
        Some(CoreGroup::Autorotation) => CoreCommand::SetAutorotation(autorotation(values)),
        None => return Ok(()),
    };
    v.command(cmd).map_err(|e| e.reason)
}

/// Whether the core and the embedded plant accept `values` (parameter `index` just set), checked
/// without a vehicle: the checks `apply` and `sim_noise::apply` make on a PARAM_SET, made at the
/// start on the persisted values (a hand-edited file, or one from another version of the table).
pub fn check_at_start(values: &ParamValues, index: usize) -> Result<(), String> {
    let Some(p) = PARAMS.get(index) else { return Ok(()) };
    match group_of(p.name) {
        Some(CoreGroup::Limits) => limits(values).validate().map_err(|e| e.reason)?,
        Some(CoreGroup::Failsafe) => failsafe(values).validate().map_err(|e| e.reason)?,
        Some(CoreGroup::Fence) => super::fence::config(values).validate()?,
        Some(CoreGroup::Rsc) => rsc(values).validate()?,
        Some(CoreGroup::Autorotation) => autorotation(values).validate()?,
        None => {}
    }
    if super::sim_noise::is_sim_noise(p.name) {
        super::sim_noise::noise(values).validate()?;
    }
    Ok(())
}

/// The values the daemon starts with: `loaded` parameter by parameter in table order (as a
/// sequence of PARAM_SETs would), each one `check_at_start` refuses replaced by its default.
/// The list names each replaced parameter, its value and the reason.
pub fn start_values(loaded: &ParamValues) -> (ParamValues, Vec<String>) {
    let mut v = ParamValues::default();
    let mut refused = Vec::new();
    for (i, p) in PARAMS.iter().enumerate() {
        let x = loaded.get(i).unwrap_or(p.default);
        if x == p.default {
            continue;
        }
        let mut candidate = v;
        candidate.put(i, x);
        match check_at_start(&candidate, i) {
            Ok(()) => v = candidate,
            Err(reason) => refused.push(format!("{} = {x} refused at start ({reason}): default {} used", p.name, p.default)),
        }
    }
    (v, refused)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_core_parameter_range_is_inside_the_core_bounds() {
        // Each LIM_* / FS_EKF_* / WPNAV_SPEED at both ends of its table range (the others at
        // their defaults) is accepted by the core: the table never allows what the core refuses.
        for (i, p) in PARAMS.iter().enumerate().filter(|(_, p)| group_of(p.name).is_some()) {
            for x in [p.min, p.max] {
                let mut v = ParamValues::default();
                v.put(i, x);
                let ok = match group_of(p.name) {
                    Some(CoreGroup::Limits) => limits(&v).validate(),
                    Some(CoreGroup::Fence) => super::super::fence::config(&v).validate().map_err(|e| akro_core::CommandError::new(akro_core::Refusal::Failed, e)),
                    Some(CoreGroup::Rsc) => rsc(&v).validate().map_err(|e| akro_core::CommandError::new(akro_core::Refusal::Failed, e)),
                    _ => failsafe(&v).validate(),
                };
                assert!(ok.is_ok(), "{} = {x}: {:?}", p.name, ok);
            }
        }
        let rate = PARAMS.iter().find(|p| p.name == "LIM_RATE_DPS").unwrap();
        assert_eq!(rate.max, 114.5, "2 rad/s = 114.59 deg/s, rounded down");
        let mut v = ParamValues::default();
        v.lim_rate_dps = 114.6;
        assert!(limits(&v).validate().is_err(), "just above: the core refuses");
    }

    #[test]
    fn start_values_replace_what_the_core_refuses_by_the_default() {
        let mut loaded = ParamValues::default();
        loaded.wpnav_speed_m_s = 7.0;
        loaded.lim_rate_dps = 500.0; // beyond the core's bound (a hand-edited file)
        loaded.sim_acc_noise = -1.0;
        let (v, refused) = start_values(&loaded);
        assert_eq!(v.wpnav_speed_m_s, 7.0);
        assert_eq!((v.lim_rate_dps, v.sim_acc_noise), (ParamValues::default().lim_rate_dps, ParamValues::default().sim_acc_noise));
        assert_eq!(refused.len(), 2, "{refused:?}");
        assert!(refused[0].starts_with("LIM_RATE_DPS = 500 refused at start ("), "{refused:?}");
        assert!(refused[1].starts_with("SIM_ACC_NOISE = -1 refused at start ("), "{refused:?}");
        assert_eq!(start_values(&ParamValues::default()), (ParamValues::default(), vec![]));
    }

    #[test]
    fn decimals_survive_the_f32_table() {
        assert_eq!(decimal_f64(0.8), 0.8);
        assert_eq!(decimal_f64(0.003), 0.003);
        assert_eq!(decimal_f64(0.3), 0.3);
        assert_ne!(0.8f32 as f64, 0.8, "why decimal_f64 exists");
        assert_eq!(decimal_f64(1.5), 1.5, "exact binaries stay");
        assert!(decimal_f64(f32::NAN).is_nan());
    }

    #[test]
    fn every_core_parameter_has_a_group_and_no_restart() {
        for p in PARAMS {
            let own = p.name.starts_with("FENCE_") || p.name.starts_with("H_RSC_") || p.name.starts_with("AROT_");
            let core = p.name.starts_with("LIM_") || p.name.starts_with("FS_EKF_") || p.name == "WPNAV_SPEED" || p.name == "WVANE_GAIN" || p.name == "HOLD_VEL_GAIN" || p.name == "AKRO_GUIDE" || own;
            assert_eq!(group_of(p.name).is_some(), core, "{}", p.name);
            if core {
                assert!(!p.reboot, "{} applies at once", p.name);
            }
        }
        assert_eq!(group_of("FS_GCS_ACTION"), None, "applied by SetGcsLossAction");
    }
}
