//! GPS receiver: fixes at the GPS rate whose position carries white noise, a horizontal
//! Gauss-Markov bias and, after aerobatics, a random 5–10 m step that decays (thesis 2.3, 7.3,
//! 8.3.3); each fix describes the state `latency` before it is delivered.

use std::collections::VecDeque;

use akro_frames::{GpsFix, TruthState};
use akro_params::{GpsPreset, GpsType, SensorParams};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::noise::{gauss, GaussMarkov};
use crate::config::GpsFaultKind;
use akro_frames::GeoHome;

/// HDOP/VDOP × 100 reported with a healthy solution.
const EPH_NOMINAL_CM: f64 = 120.0;
const EPV_NOMINAL_CM: f64 = 180.0;
const SATELLITES: u8 = 10;
/// The aerobatic trigger re-arms once the rate fell below this fraction of the threshold.
const AERO_REARM: f64 = 0.8;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Gps {
    home: GeoHome,
    period_us: u64,
    latency_us: u64,
    pub(super) h_noise_m: f64,
    v_noise_m: f64,
    vel_noise_m_s: f64,
    /// GPS_FIX_TYPE reported with each fix (the class's).
    fix_type: u8,
    /// The receiver class in use and the error model of each class (index = SIM_GPS_TYPE);
    /// the default class's white noise and bias follow SIM_GPS_NOISE / SIM_GPS_BIAS.
    pub(super) gps_type: GpsType,
    pub(super) presets: [GpsPreset; 3],
    aero_rate_rad_s: f64,
    aero_step_m: (f64, f64),
    aero_recovery_s: f64,
    pub(super) bias_n: GaussMarkov,
    pub(super) bias_e: GaussMarkov,
    /// Post-aerobatic solution error (north, east) [m]; decays with `aero_recovery_s`.
    pub aero_offset_m: [f64; 2],
    aero_armed: bool,
    next_valid_us: Option<u64>,
    /// Fixes computed but not yet delivered: (delivery time, fix).
    pending: VecDeque<(u64, GpsFix)>,
    rng: ChaCha8Rng,
    /// Scheduled dropouts and glitches (`SimConfig::gps_faults`).
    pub(super) faults: Vec<crate::GpsFault>,
}

impl Gps {
    pub fn new(p: &SensorParams, rate_hz: f64, home: GeoHome, mut rng: ChaCha8Rng) -> Self {
        let bias_n = GaussMarkov::new(p.gps_h_bias_m, p.gps_bias_tau_s, &mut rng);
        let bias_e = GaussMarkov::new(p.gps_h_bias_m, p.gps_bias_tau_s, &mut rng);
        let (lo, hi) = (p.gps_aero_step_min_m.min(p.gps_aero_step_max_m), p.gps_aero_step_max_m.max(p.gps_aero_step_min_m));
        Self {
            home,
            period_us: (1e6 / rate_hz).round().max(1.0) as u64,
            latency_us: (p.gps_latency_s * 1e6).round() as u64,
            h_noise_m: p.gps_h_noise_m,
            v_noise_m: p.gps_v_noise_m,
            vel_noise_m_s: p.gps_vel_noise_m_s,
            fix_type: 3,
            gps_type: GpsType::Sbas,
            presets: GpsType::ALL.map(|t| GpsPreset { rate_hz: if t == GpsType::Sbas { rate_hz } else { t.preset(p).rate_hz }, ..t.preset(p) }),
            aero_rate_rad_s: p.gps_aero_rate_rad_s,
            aero_step_m: (lo, hi),
            aero_recovery_s: p.gps_aero_recovery_s,
            bias_n,
            bias_e,
            aero_offset_m: [0.0; 2],
            aero_armed: true,
            next_valid_us: None,
            pending: VecDeque::new(),
            rng,
            faults: Vec::new(),
        }
    }

    /// Switch to the error model of receiver class `t` from the next fix on (a receiver that
    /// gains or loses its RTK solution). Only scales change: every draw keeps its place in the
    /// random stream. The bias keeps its normalised value (x/σ), so its realisation continues in
    /// the new σ; fixes computed but not yet delivered keep their old latency.
    pub fn set_type(&mut self, t: GpsType) {
        self.gps_type = t;
        self.apply(self.presets[t.index() as usize]);
    }

    pub(super) fn apply(&mut self, c: GpsPreset) {
        self.period_us = (1e6 / c.rate_hz).round().max(1.0) as u64;
        self.latency_us = (c.latency_s * 1e6).round() as u64;
        self.h_noise_m = c.h_noise_m;
        self.v_noise_m = c.v_noise_m;
        self.vel_noise_m_s = c.vel_noise_m_s;
        self.fix_type = c.fix_type;
        for b in [&mut self.bias_n, &mut self.bias_e] {
            b.x = if b.sigma > 0.0 { b.x * c.h_bias_m / b.sigma } else { 0.0 };
            b.sigma = c.h_bias_m;
            b.tau_s = c.bias_tau_s;
        }
    }

    /// Advances the receiver to `truth.time_us` (`dt_s` since the previous call, `rate_rad_s` the
    /// body rate magnitude) and returns the fix delivered at this instant, if any.
    pub fn sample(&mut self, truth: &TruthState, rate_rad_s: f64, dt_s: f64) -> Option<GpsFix> {
        let t = truth.time_us;
        self.update_aero(rate_rad_s, dt_s);
        let next = *self.next_valid_us.get_or_insert(t);
        if t >= next {
            let fix = self.make_fix(truth);
            self.pending.push_back((t + self.latency_us, fix));
            // Keep the grid of validity times even if a call skipped one.
            let periods = (t - next) / self.period_us + 1;
            self.next_valid_us = Some(next + periods * self.period_us);
        }
        let mut out = None;
        while let Some(&(deliver_us, fix)) = self.pending.front() {
            if deliver_us > t {
                break;
            }
            self.pending.pop_front();
            out = Some(fix);
        }
        // A dropout swallows the fixes due now; every draw above was made as without it.
        if self.faults.iter().any(|f| f.kind == GpsFaultKind::Dropout && f.active_at(t)) {
            return None;
        }
        out
    }

    /// The horizontal offset of the glitches in force at `time_us` (north, east) [m].
    fn glitch_m(&self, time_us: u64) -> [f64; 2] {
        self.faults.iter().filter(|f| f.active_at(time_us)).fold([0.0; 2], |o, f| match f.kind {
            GpsFaultKind::Glitch { offset_ne_m } => [o[0] + offset_ne_m[0], o[1] + offset_ne_m[1]],
            GpsFaultKind::Dropout => o,
        })
    }

    fn update_aero(&mut self, rate_rad_s: f64, dt_s: f64) {
        let decay = if self.aero_recovery_s > 0.0 { (-dt_s / self.aero_recovery_s).exp() } else { 0.0 };
        self.aero_offset_m = [self.aero_offset_m[0] * decay, self.aero_offset_m[1] * decay];
        if self.aero_armed && rate_rad_s > self.aero_rate_rad_s {
            self.aero_armed = false;
            let (lo, hi) = self.aero_step_m;
            let size = if hi > lo { self.rng.gen_range(lo..hi) } else { lo };
            let dir = self.rng.gen_range(0.0..std::f64::consts::TAU);
            self.aero_offset_m[0] += size * dir.cos();
            self.aero_offset_m[1] += size * dir.sin();
        } else if rate_rad_s < AERO_REARM * self.aero_rate_rad_s {
            self.aero_armed = true;
        }
    }

    fn make_fix(&mut self, truth: &TruthState) -> GpsFix {
        let dt_s = self.period_us as f64 * 1e-6;
        let b_n = self.bias_n.step(dt_s, &mut self.rng);
        let b_e = self.bias_e.step(dt_s, &mut self.rng);
        let g = self.glitch_m(truth.time_us);
        let n = truth.pos_ned_m[0] + b_n + self.aero_offset_m[0] + g[0] + self.h_noise_m * gauss(&mut self.rng);
        let e = truth.pos_ned_m[1] + b_e + self.aero_offset_m[1] + g[1] + self.h_noise_m * gauss(&mut self.rng);
        let d = truth.pos_ned_m[2] + self.v_noise_m * gauss(&mut self.rng);
        let v: [f64; 3] = std::array::from_fn(|i| truth.vel_ned_m_s[i] + self.vel_noise_m_s * gauss(&mut self.rng));
        let (lat, lon, alt) = self.home.to_geo([n, e, d]);
        // A degraded solution reports a proportionally worse dilution of precision.
        let degrade = 1.0 + (self.aero_offset_m[0].hypot(self.aero_offset_m[1]) / self.h_noise_m.max(0.1));
        let ground_speed = v[0].hypot(v[1]);
        let cog = v[1].atan2(v[0]).to_degrees().rem_euclid(360.0);
        let cm_i16 = |x: f64| (x * 100.0).round().clamp(i16::MIN as f64, i16::MAX as f64) as i16;
        GpsFix {
            time_us: truth.time_us,
            fix_type: self.fix_type,
            lat_e7: (lat * 1e7).round() as i32,
            lon_e7: (lon * 1e7).round() as i32,
            alt_mm: (alt * 1000.0).round().clamp(i32::MIN as f64, i32::MAX as f64) as i32,
            eph_cm: (EPH_NOMINAL_CM * degrade).round().min(u16::MAX as f64 - 1.0) as u16,
            epv_cm: (EPV_NOMINAL_CM * degrade).round().min(u16::MAX as f64 - 1.0) as u16,
            vel_cm_s: (ground_speed * 100.0).round().min(u16::MAX as f64 - 1.0) as u16,
            vn_cm_s: cm_i16(v[0]),
            ve_cm_s: cm_i16(v[1]),
            vd_cm_s: cm_i16(v[2]),
            cog_cdeg: ((cog * 100.0).round() as u16) % 36000,
            satellites_visible: SATELLITES,
        }
    }
}
