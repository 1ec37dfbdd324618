//! The error-state EKF: one `update` per IMU sample, in the order
//! time check → IMU check → (alignment) → strapdown prediction → GPS → baro → magnetometer →
//! covariance hygiene → mode and flags.

use crate::align::Aligner;
use crate::config::{ConfigError, EkfConfig};
use crate::delay::DelayBuffer;
use crate::fusion;
use crate::geo::GeoHome;
use crate::input::check_imu;
use crate::predict::{propagate_covariance, propagate_nominal, StepNoise};
use crate::solution::{NavSolution, NavValid};
use akro_params::GpsType;
use crate::state::{Cov, ErrVec, Nominal, ATT, BA, BAROB, BG, GPSB, POS, VEL};
use crate::status::{estimator_flags as ef, ekf_flags as kf, EkfMode, EkfStatus, Outcome, RejectReason, TickReport};
use akro_frames::SensorFrame;
use akro_params::G_M_S2;
use nalgebra::Vector3;

/// The commanded/reference body rate (from the trajectory or the actuator model), used on a
/// gyro axis while it is clipped (model-aided navigation, thesis ch. 9).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RateAid {
    pub omega_b_rad_s: [f64; 3],
}

/// Largest plausible aid rate [rad/s]; beyond it the aid is ignored.
const MAX_AID_RATE_RAD_S: f64 = 20.0;

/// GPS/INS error-state (multiplicative) EKF. See the crate docs for the state vector.
#[derive(Debug, Clone)]
pub struct Ekf {
    pub(crate) cfg: EkfConfig,
    pub(crate) home: GeoHome,
    /// Unit earth field in NED.
    pub(crate) m_e: Vector3<f64>,
    pub(crate) mode: EkfMode,
    pub(crate) x: Nominal,
    pub(crate) p: Cov,
    max_var: ErrVec,
    aligner: Aligner,
    pub(crate) delay: DelayBuffer,
    last_time_us: Option<u64>,
    pub(crate) now_us: u64,
    last_good_imu: Option<(Vector3<f64>, Vector3<f64>)>,
    /// Rate and specific force used by the last prediction (bias-corrected / aided).
    omega_used_b: Vector3<f64>,
    f_used_b: Vector3<f64>,
    /// Specific force in NED and R_EB of the last prediction (for the delayed-fusion Jacobians).
    pub(crate) f_ned: Vector3<f64>,
    pub(crate) pos_init: bool,
    pub(crate) baro_init: bool,
    pub(crate) last_gps_pos_us: Option<u64>,
    /// Last GPS position or velocity fusion (either bounds the position error growth).
    pub(crate) last_gps_aid_us: Option<u64>,
    pub(crate) gps_pos_fail_since_us: Option<u64>,
    pub(crate) gps_vpos_fail_since_us: Option<u64>,
    pub(crate) gps_vel_fail_since_us: Option<u64>,
    pub(crate) baro_fail_since_us: Option<u64>,
    pub(crate) mag_fail_since_us: Option<u64>,
    pub(crate) last_mag_us: Option<u64>,
    /// Consecutive clipped samples per gyro axis.
    clip_ticks: [u32; 3],
    /// Position correction still allowed in this tick [m] (no steps in the estimate).
    pub(crate) step_budget_m: f64,
    /// Receiver class of the last fix fused (from its fix type): chooses the GPS noise.
    pub(crate) gps_class: GpsType,
    pub(crate) status: EkfStatus,
}

impl Ekf {
    /// A filter waiting for its alignment. Panics if `cfg` is invalid (see [`Ekf::try_new`]);
    /// `EkfConfig::from_params` always gives a valid one.
    pub fn new(cfg: EkfConfig, home: GeoHome) -> Self {
        match Self::try_new(cfg, home) {
            Ok(e) => e,
            Err(e) => panic!("{e}"),
        }
    }

    pub fn try_new(cfg: EkfConfig, home: GeoHome) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let m = cfg.mag_field_unit_ned();
        let mut max_var = ErrVec::zeros();
        for i in 0..3 {
            max_var[POS + i] = 1e8;
            max_var[VEL + i] = 1e4;
            max_var[ATT + i] = 10.0;
            max_var[BG + i] = 1.0;
            max_var[BA + i] = 100.0;
        }
        max_var[GPSB] = 1e4;
        max_var[GPSB + 1] = 1e4;
        max_var[BAROB] = 1e6;
        let delay = DelayBuffer::new(cfg.gps_max_delay_s + 0.1, cfg.imu_rate_hz * 1.5);
        let mut ekf = Self {
            cfg,
            home,
            m_e: Vector3::new(m[0], m[1], m[2]),
            mode: EkfMode::Aligning,
            x: Nominal::default(),
            p: Cov::identity(),
            max_var,
            aligner: Aligner::default(),
            delay,
            last_time_us: None,
            now_us: 0,
            last_good_imu: None,
            omega_used_b: Vector3::zeros(),
            f_used_b: Vector3::zeros(),
            f_ned: Vector3::new(0.0, 0.0, -G_M_S2),
            pos_init: false,
            baro_init: false,
            last_gps_pos_us: None,
            last_gps_aid_us: None,
            gps_pos_fail_since_us: None,
            gps_vpos_fail_since_us: None,
            gps_vel_fail_since_us: None,
            baro_fail_since_us: None,
            mag_fail_since_us: None,
            last_mag_us: None,
            step_budget_m: 0.0,
            clip_ticks: [0; 3],
            gps_class: GpsType::Sbas,
            status: EkfStatus::default(),
        };
        ekf.restart();
        ekf.status = EkfStatus::default();
        Ok(ekf)
    }

    pub fn config(&self) -> &EkfConfig {
        &self.cfg
    }

    pub fn home(&self) -> &GeoHome {
        &self.home
    }

    /// Back to the state after construction (counters cleared too).
    pub fn reset(&mut self) {
        self.restart();
        self.last_time_us = None;
        self.last_good_imu = None;
        self.status = EkfStatus::default();
    }

    /// Re-alignment: states and covariance to their priors, counters kept.
    fn restart(&mut self) {
        self.mode = EkfMode::Aligning;
        self.x = Nominal::default();
        self.aligner = Aligner::default();
        self.delay.clear();
        self.pos_init = false;
        self.baro_init = false;
        self.last_gps_pos_us = None;
        self.last_gps_aid_us = None;
        self.gps_pos_fail_since_us = None;
        self.gps_vpos_fail_since_us = None;
        self.gps_vel_fail_since_us = None;
        self.baro_fail_since_us = None;
        self.mag_fail_since_us = None;
        self.last_mag_us = None;
        self.omega_used_b = Vector3::zeros();
        self.f_used_b = Vector3::zeros();
        self.clip_ticks = [0; 3];
        self.gps_class = GpsType::Sbas;
        self.f_ned = Vector3::new(0.0, 0.0, -G_M_S2);
        let c = &self.cfg;
        let mut d = ErrVec::zeros();
        for i in 0..3 {
            d[POS + i] = 1e6;
            d[VEL + i] = 1e2;
            d[ATT + i] = 1.0;
            d[BG + i] = c.gyro_bias_init_rad_s.powi(2);
            d[BA + i] = c.accel_bias_init_m_s2.powi(2);
        }
        d[GPSB] = c.gps_h_bias_m.powi(2).max(1e-6);
        d[GPSB + 1] = d[GPSB];
        d[BAROB] = 1e4;
        self.p = Cov::from_diagonal(&d);
    }

    /// One IMU tick. `aid`: the commanded/reference body rate, used while the gyro is clipped.
    pub fn update(&mut self, frame: &SensorFrame, aid: Option<&RateAid>) -> TickReport {
        let mut rep = TickReport::default();
        self.status.counters.ticks += 1;

        // Time: the sensor timestamp is the clock; it must advance.
        let mut dt = match self.last_time_us {
            None => 1.0 / self.cfg.imu_rate_hz,
            Some(t0) if frame.time_us <= t0 => {
                self.status.counters.time_faults += 1;
                rep.imu = Outcome::Rejected(RejectReason::OutOfRange);
                self.status.last_tick = rep;
                return rep;
            }
            Some(t0) => (frame.time_us - t0) as f64 * 1e-6,
        };
        if dt > self.cfg.max_imu_gap_s {
            // A long gap cannot be bridged by integration: re-align.
            self.status.counters.imu_gaps += 1;
            self.restart();
            dt = 1.0 / self.cfg.imu_rate_hz;
        }
        self.last_time_us = Some(frame.time_us);
        self.now_us = frame.time_us;

        // IMU: a bad sample is replaced by the last good one (zero-order hold).
        let (gyro, accel) = match check_imu(&frame.imu, &self.cfg) {
            Ok(v) => {
                self.last_good_imu = Some(v);
                rep.imu = Outcome::Fused;
                v
            }
            Err(reason) => {
                self.status.counters.imu_rejected += 1;
                rep.imu = Outcome::Rejected(reason);
                match self.last_good_imu {
                    Some(v) => v,
                    None => {
                        self.finish_tick(rep);
                        return rep;
                    }
                }
            }
        };

        if self.mode == EkfMode::Aligning {
            self.align_step(&gyro, &accel, frame, dt, &mut rep);
            self.finish_tick(rep);
            return rep;
        }

        self.predict(&gyro, &accel, aid, dt);
        self.step_budget_m = self.cfg.gps_max_pos_step_m;
        if let Some(fix) = &frame.gps {
            self.fuse_gps(fix, &mut rep);
        }
        if let Some(b) = &frame.baro {
            self.fuse_baro(b, &mut rep);
        }
        if let Some(m) = &frame.mag_b_gauss {
            self.fuse_mag(m, &mut rep);
        }
        self.finish_tick(rep);
        rep
    }

    fn align_step(&mut self, gyro: &Vector3<f64>, accel: &Vector3<f64>, frame: &SensorFrame, dt: f64, rep: &mut TickReport) {
        let mag = frame.mag_b_gauss.as_ref().and_then(|m| match crate::input::check_mag(m, &self.cfg) {
            Ok(v) => Some(v),
            Err(reason) => {
                self.status.counters.mag_bad += 1;
                rep.mag = Outcome::Rejected(reason);
                None
            }
        });
        if mag.is_some() {
            rep.mag = Outcome::Initialised;
        }
        self.aligner.add(gyro, accel, mag.as_ref(), dt);
        if !self.aligner.ready(self.cfg.align_time_s) {
            return;
        }
        let Some(al) = self.aligner.solve(&self.m_e, self.cfg.accel_noise_m_s2, self.cfg.mag_noise) else {
            // Degenerate (free fall, field along gravity): start averaging again.
            self.aligner = Aligner::default();
            return;
        };
        self.x.q_eb = al.q_eb;
        let mut pa = self.p.fixed_view_mut::<3, 3>(ATT, ATT);
        pa.fill(0.0);
        pa[(0, 0)] = al.tilt_var_rad2;
        pa[(1, 1)] = al.tilt_var_rad2;
        pa[(2, 2)] = al.heading_var_rad2;
        self.mode = EkfMode::AttitudeOnly;
        self.status.counters.alignments += 1;
    }

    /// Bias-corrected rate, with the aid on clipped axes, and the extra attitude variance per
    /// body axis for this step (clipped: the unknown excess rate; aided: the aid's error).
    fn corrected_rate(&mut self, gyro: &Vector3<f64>, aid: Option<&RateAid>, dt: f64) -> (Vector3<f64>, Vector3<f64>) {
        let c = &self.cfg;
        let clip_level = c.gyro_range_rad_s - c.gyro_clip_margin_rad_s;
        let mut omega = gyro - self.x.gyro_bias_rad_s;
        let mut extra = Vector3::zeros();
        let (mut clipped, mut aided) = (false, false);
        for i in 0..3 {
            if gyro[i].abs() < clip_level {
                self.clip_ticks[i] = 0;
                continue;
            }
            clipped = true;
            self.clip_ticks[i] += 1;
            // The rate error of a clipped axis (unknown excess, or the aid's tracking error) is
            // correlated over the clipped interval, not white: the attitude σ grows like σ_ω·t,
            // so the n-th clipped sample adds (2n − 1)(σ_ω·dt)².
            let growth = (2 * self.clip_ticks[i] - 1) as f64;
            // The true rate is at least the clip level with the sign of the reading: an aid
            // that says otherwise is not believed.
            let a = aid.map(|a| a.omega_b_rad_s[i]).filter(|a| {
                a.is_finite() && a.abs() <= MAX_AID_RATE_RAD_S && a.signum() == gyro[i].signum() && a.abs() >= clip_level
            });
            match a {
                Some(a) => {
                    omega[i] = a;
                    extra[i] = growth * (c.aid_rate_sigma_rad_s * dt).powi(2);
                    aided = true;
                }
                None => extra[i] = growth * (c.clip_rate_sigma_rad_s * dt).powi(2),
            }
        }
        if clipped {
            self.status.counters.gyro_clipped += 1;
        }
        if aided {
            self.status.counters.gyro_aided += 1;
        }
        self.status.gyro_clipped = clipped;
        self.status.gyro_aided = aided;
        (omega, extra)
    }

    fn predict(&mut self, gyro: &Vector3<f64>, accel: &Vector3<f64>, aid: Option<&RateAid>, dt: f64) {
        let (omega, extra) = self.corrected_rate(gyro, aid, dt);
        let f_b = accel - self.x.accel_bias_m_s2;
        let inc = propagate_nominal(&mut self.x, &omega, &f_b, dt);
        let c = &self.cfg;
        let att_var = (c.gyro_noise_rad_s * dt).powi(2) + c.att_model_noise_rad_sqrt_s.powi(2) * dt;
        let g = c.gps_noise(self.gps_class);
        let phi = (-dt / g.bias_tau_s).exp();
        let q = StepNoise {
            vel: (c.accel_noise_m_s2 * dt).powi(2) + c.vel_model_noise_m_s_sqrt_s.powi(2) * dt,
            att_body: Vector3::repeat(att_var) + extra,
            gyro_bias: c.gyro_bias_rw_rad_s_sqrt_s.powi(2) * dt,
            accel_bias: c.accel_bias_rw_m_s2_sqrt_s.powi(2) * dt,
            gps_phi: phi,
            gps_q: g.h_bias_m.powi(2) * (1.0 - phi * phi),
            baro_q: c.baro_drift_m_sqrt_s.powi(2) * dt,
        };
        propagate_covariance(&mut self.p, &inc, dt, &q);
        self.x.gps_bias_ne_m *= phi;
        self.delay.push(self.now_us, &inc.dp_ned_m, &inc.dv_ned_m_s);
        self.omega_used_b = omega;
        self.f_used_b = f_b;
        self.f_ned = inc.f_ned_m_s2;
    }

    /// Covariance hygiene, non-finite guard, mode and flags.
    fn finish_tick(&mut self, rep: TickReport) {
        fusion::symmetrise(&mut self.p);
        if fusion::repair(&mut self.p, &self.max_var) {
            self.status.counters.cov_repairs += 1;
        }
        if !self.x.is_finite() {
            // Cannot happen with checked inputs; if it does, never hand NaN downstream.
            self.status.counters.cov_repairs += 1;
            let counters = self.status.counters;
            self.restart();
            self.status.counters = counters;
        }
        self.update_mode();
        self.status.time_us = self.now_us;
        self.status.mode = self.mode;
        self.status.last_tick = rep;
        self.status.time_since_gps_s = match self.last_gps_pos_us {
            Some(t) => self.now_us.saturating_sub(t) as f64 * 1e-6,
            None => f64::INFINITY,
        };
        let v = self.validity();
        let mut f = 0u16;
        let mut e = 0u16;
        if v.attitude {
            f |= kf::ATTITUDE;
            e |= ef::ATTITUDE;
        }
        if v.velocity {
            f |= kf::VELOCITY_HORIZ | kf::VELOCITY_VERT;
            e |= ef::VELOCITY_HORIZ | ef::VELOCITY_VERT;
        }
        if v.pos_horiz {
            f |= kf::POS_HORIZ_REL | kf::POS_HORIZ_ABS | kf::PRED_POS_HORIZ_REL | kf::PRED_POS_HORIZ_ABS;
            e |= ef::POS_HORIZ_REL | ef::POS_HORIZ_ABS | ef::PRED_POS_HORIZ_REL | ef::PRED_POS_HORIZ_ABS;
        }
        if v.pos_vert {
            f |= kf::POS_VERT_ABS;
            e |= ef::POS_VERT_ABS;
        }
        if self.mode == EkfMode::AttitudeOnly {
            f |= kf::CONST_POS_MODE;
            e |= ef::CONST_POS_MODE;
        }
        if self.mode == EkfMode::Aligning {
            f |= kf::UNINITIALIZED;
        }
        if self.status.gps_glitch {
            f |= kf::GPS_GLITCH;
            e |= ef::GPS_GLITCH;
        }
        self.status.ekf_flags = f;
        self.status.estimator_flags = e;
    }

    fn update_mode(&mut self) {
        if self.mode == EkfMode::Aligning {
            return;
        }
        if !self.pos_init {
            self.mode = EkfMode::AttitudeOnly;
            return;
        }
        let age = |t: Option<u64>| t.map_or(f64::INFINITY, |t| self.now_us.saturating_sub(t) as f64 * 1e-6);
        let since = age(self.last_gps_pos_us);
        let since_aid = age(self.last_gps_aid_us);
        let h_std = (self.p[(POS, POS)].max(self.p[(POS + 1, POS + 1)])).sqrt();
        self.mode = if since_aid > self.cfg.dead_reckoning_max_s || h_std > self.cfg.pos_invalid_std_m {
            EkfMode::PositionLost
        } else if since > self.cfg.gps_timeout_s {
            EkfMode::DeadReckoning
        } else {
            EkfMode::Navigating
        };
    }

    fn validity(&self) -> NavValid {
        if self.mode == EkfMode::Aligning {
            return NavValid::default();
        }
        let std = |i: usize| self.p[(i, i)].sqrt();
        let c = &self.cfg;
        let tilt_ok = std(ATT) < c.att_invalid_std_rad && std(ATT + 1) < c.att_invalid_std_rad;
        // Heading validity follows its σ, which grows while the magnetometer is missing.
        let mag_seen = self.last_mag_us.is_some();
        let vel_ok = self.pos_init && (0..3).all(|i| std(VEL + i) < c.vel_invalid_std_m_s);
        NavValid {
            attitude: tilt_ok,
            heading: tilt_ok && std(ATT + 2) < c.att_invalid_std_rad && mag_seen,
            velocity: vel_ok,
            pos_horiz: self.pos_init && matches!(self.mode, EkfMode::Navigating | EkfMode::DeadReckoning),
            pos_vert: self.pos_init && std(POS + 2) < c.pos_invalid_std_m,
        }
    }

    /// The current estimate.
    pub fn solution(&self) -> NavSolution {
        let x = &self.x;
        let (roll, pitch, yaw) = x.q_eb.euler_angles();
        let pos = [x.pos_ned_m.x, x.pos_ned_m.y, x.pos_ned_m.z];
        let (lat, lon, alt) = self.home.to_geo(pos);
        let std3 = |o: usize| [self.p[(o, o)].sqrt(), self.p[(o + 1, o + 1)].sqrt(), self.p[(o + 2, o + 2)].sqrt()];
        let aligned = self.mode != EkfMode::Aligning;
        NavSolution {
            time_us: self.now_us,
            pos_ned_m: x.pos_ned_m,
            vel_ned_m_s: x.vel_ned_m_s,
            q_eb: x.q_eb,
            omega_b_rad_s: self.omega_used_b,
            accel_b_m_s2: self.f_used_b,
            accel_ned_m_s2: self.f_ned + Vector3::new(0.0, 0.0, G_M_S2),
            euler_rpy_rad: [roll, pitch, yaw],
            lat_deg: lat,
            lon_deg: lon,
            alt_msl_m: alt,
            pos_std_m: if self.pos_init { std3(POS) } else { [f64::INFINITY; 3] },
            vel_std_m_s: if self.pos_init { std3(VEL) } else { [f64::INFINITY; 3] },
            att_std_rad: if aligned { std3(ATT) } else { [f64::INFINITY; 3] },
            gyro_bias_rad_s: x.gyro_bias_rad_s,
            accel_bias_m_s2: x.accel_bias_m_s2,
            valid: self.validity(),
            gyro_clipped: self.status.gyro_clipped,
        }
    }

    /// Ratios, flags, counters and innovations of the last fusions.
    pub fn status(&self) -> EkfStatus {
        self.status
    }

    /// The error covariance (state layout in [`crate::state`]), for consistency tests and logs.
    pub fn covariance(&self) -> &Cov {
        &self.p
    }

    /// Estimated GPS horizontal bias (north, east) [m] and barometer offset [m].
    pub fn sensor_biases(&self) -> ([f64; 2], f64) {
        ([self.x.gps_bias_ne_m.x, self.x.gps_bias_ne_m.y], self.x.baro_bias_m)
    }

    /// Applies an accumulated error estimate of one measurement group.
    pub(crate) fn inject(&mut self, dx: &ErrVec) {
        self.x.inject(dx);
    }
}
