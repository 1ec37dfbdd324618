//! GPS receiver presets: the error model of the receiver class a user buys (SIM_GPS_TYPE of the
//! simulated plant, and the measurement noise the EKF assumes for the fix type a receiver
//! reports). The default class keeps the `sensors.gps_*` levels of the airframe file (NOTES §1);
//! the RTK classes are chosen from the published figures of dual-frequency RTK receivers
//! (u-blox ZED-F9P data sheet: RTK fixed 0.01 m + 1 ppm CEP horizontal, convergence to fixed in
//! seconds, up to 20 Hz navigation rate, float solutions at the decimetre level).

use crate::SensorParams;

/// The receiver class (SIM_GPS_TYPE value in brackets).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GpsType {
    /// (0) Single-frequency receiver with SBAS-class accuracy, reporting a 3D fix
    /// (GPS_FIX_TYPE_3D_FIX = 3): the airframe file's `sensors.gps_*` levels.
    #[default]
    Sbas,
    /// (1) RTK float (GPS_FIX_TYPE_RTK_FLOAT = 5).
    RtkFloat,
    /// (2) RTK fixed (GPS_FIX_TYPE_RTK_FIXED = 6).
    RtkFixed,
}

/// The error model of one receiver class. White noise σ per axis, a horizontal Gauss-Markov
/// bias (σ, τ) the filter cannot see apart from the position, latency of the solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsPreset {
    /// MAVLink GPS_FIX_TYPE the receiver reports with this solution.
    pub fix_type: u8,
    pub rate_hz: f64,
    pub h_noise_m: f64,
    pub v_noise_m: f64,
    pub h_bias_m: f64,
    pub bias_tau_s: f64,
    pub vel_noise_m_s: f64,
    pub latency_s: f64,
}

impl GpsType {
    pub const ALL: [GpsType; 3] = [GpsType::Sbas, GpsType::RtkFloat, GpsType::RtkFixed];

    /// From the SIM_GPS_TYPE value (0, 1, 2).
    pub fn from_index(i: u8) -> Option<Self> {
        Self::ALL.get(i as usize).copied()
    }

    pub fn index(self) -> u8 {
        self as u8
    }

    pub fn name(self) -> &'static str {
        match self {
            GpsType::Sbas => "sbas",
            GpsType::RtkFloat => "rtk_float",
            GpsType::RtkFixed => "rtk_fixed",
        }
    }

    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == s)
    }

    /// The class a receiver's reported fix type stands for: 6 RTK fixed, 5 RTK float,
    /// anything else the default class (a 2D/no fix is refused by the consumer, not here).
    pub fn from_fix_type(fix_type: u8) -> Self {
        match fix_type {
            6 => GpsType::RtkFixed,
            5 => GpsType::RtkFloat,
            _ => GpsType::Sbas,
        }
    }

    /// The error model of this class; the default class takes the airframe file's levels.
    pub fn preset(self, s: &SensorParams) -> GpsPreset {
        match self {
            GpsType::Sbas => GpsPreset {
                fix_type: 3,
                rate_hz: s.gps_rate_hz,
                h_noise_m: s.gps_h_noise_m,
                v_noise_m: s.gps_v_noise_m,
                h_bias_m: s.gps_h_bias_m,
                bias_tau_s: s.gps_bias_tau_s,
                vel_noise_m_s: s.gps_vel_noise_m_s,
                latency_s: s.gps_latency_s,
            },
            // Chosen: a float solution wanders at the decimetre level until the ambiguities fix.
            GpsType::RtkFloat => GpsPreset {
                fix_type: 5,
                rate_hz: 5.0,
                h_noise_m: 0.1,
                v_noise_m: 0.2,
                h_bias_m: 0.2,
                bias_tau_s: 60.0,
                vel_noise_m_s: 0.05,
                latency_s: 0.05,
            },
            // Chosen: 1.5 cm white per axis (≈ 2 cm horizontal, the data sheet's CEP plus margin),
            // 1 cm slow residual (multipath, base position), 3 cm vertical, 5 Hz.
            GpsType::RtkFixed => GpsPreset {
                fix_type: 6,
                rate_hz: 5.0,
                h_noise_m: 0.015,
                v_noise_m: 0.03,
                h_bias_m: 0.01,
                bias_tau_s: 60.0,
                vel_noise_m_s: 0.02,
                latency_s: 0.05,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::HeliParams;

    #[test]
    fn names_indices_and_fix_types_round_trip() {
        let s = HeliParams::akroheli().sensors;
        for t in GpsType::ALL {
            assert_eq!(GpsType::from_name(t.name()), Some(t));
            assert_eq!(GpsType::from_index(t.index()), Some(t));
            assert_eq!(GpsType::from_fix_type(t.preset(&s).fix_type), t);
        }
        assert_eq!(GpsType::from_index(3), None);
        assert_eq!(GpsType::from_fix_type(4), GpsType::Sbas);
        // Each class is better than the one before.
        let p = GpsType::ALL.map(|t| t.preset(&s));
        assert!(p[0].h_noise_m > p[1].h_noise_m && p[1].h_noise_m > p[2].h_noise_m);
        assert!(p[0].h_bias_m > p[1].h_bias_m && p[1].h_bias_m > p[2].h_bias_m);
    }
}
