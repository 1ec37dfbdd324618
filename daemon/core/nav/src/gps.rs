//! GPS fusion at the delayed horizon: validation, first-fix initialisation, velocity and
//! position fusion with retrodiction, glitch handling and position reset.
//!
//! A fix valid at t_d = t − Δ is compared with x̂(t_d) = x̂(t) − (inertial increments since t_d)
//! (see `delay.rs`). To first order the errors at t_d are those at t mapped back:
//!   δp(t_d) = δp(t) − Δ·δv(t)
//!   δv(t_d) = δv(t) + Δ·([f_E]× δθ + R δb_a)
//! which is the measurement Jacobian used below, so the correction lands on the current state
//! with the right gains (retrodiction of the innovation).

use crate::ekf::Ekf;
use crate::fusion::Scalar;
use crate::state::{skew, ErrVec, ATT, BA, BAROB, GPSB, N, POS, VEL};
use crate::status::{EkfMode, Outcome, RejectReason, TickReport};
use akro_frames::GpsFix;
use akro_params::GpsType;
use nalgebra::Vector3;

impl Ekf {
    pub(crate) fn fuse_gps(&mut self, fix: &GpsFix, rep: &mut TickReport) {
        let reject = |rep: &mut TickReport, r: RejectReason| {
            rep.gps_pos = Outcome::Rejected(r);
            rep.gps_vel = Outcome::Rejected(r);
        };
        if fix.fix_type < 3 {
            self.status.counters.gps_no_fix += 1;
            return reject(rep, RejectReason::NoFix);
        }
        // The receiver's class (its fix type) sets the noise the fix is fused with.
        let class = GpsType::from_fix_type(fix.fix_type);
        if class != self.gps_class {
            self.switch_gps_class(class);
        }
        let c = &self.cfg;
        let lat = fix.lat_e7 as f64 * 1e-7;
        let lon = fix.lon_e7 as f64 * 1e-7;
        let alt = fix.alt_mm as f64 * 1e-3;
        let z_p = match self.home.try_to_ned(lat, lon, alt) {
            Ok(v) => Vector3::new(v[0], v[1], v[2]),
            Err(_) => {
                self.status.counters.gps_bad += 1;
                return reject(rep, RejectReason::OutOfRange);
            }
        };
        let z_v = Vector3::new(fix.vn_cm_s as f64, fix.ve_cm_s as f64, fix.vd_cm_s as f64) * 0.01;
        if z_p.norm() > c.gps_max_range_m || z_v.norm() > c.gps_max_speed_m_s {
            self.status.counters.gps_bad += 1;
            return reject(rep, RejectReason::OutOfRange);
        }
        // Time of validity: the fix's own, or the nominal latency if it has none usable.
        let t_fix = if fix.time_us > 0 && fix.time_us <= self.now_us {
            fix.time_us
        } else {
            self.now_us.saturating_sub((c.gps_latency_s * 1e6) as u64)
        };
        let delay_s = (self.now_us - t_fix) as f64 * 1e-6;
        let increments = if delay_s > c.gps_max_delay_s { None } else { self.delay.since(t_fix) };
        let Some((dp, dv)) = increments else {
            self.status.counters.gps_stale += 1;
            return reject(rep, RejectReason::Stale);
        };

        if !self.pos_init {
            self.init_pos_vel(&(z_p + dp), &(z_v + dv), delay_s);
            rep.gps_pos = Outcome::Initialised;
            rep.gps_vel = Outcome::Initialised;
            self.status.counters.gps_fused += 1;
            return;
        }
        rep.gps_vel = self.fuse_gps_vel(&z_v, &dv, delay_s);
        // While the GPS velocity agrees, the inertial position cannot have drifted: a position
        // offset is the receiver's (thesis 7.3: steps after aerobatics) and is waited out longer.
        let timeout_s = if rep.gps_vel == Outcome::Fused { self.cfg.gps_glitch_timeout_vel_ok_s } else { self.cfg.gps_glitch_timeout_s };
        // The receiver's own quality report: a worse dilution of precision, a noisier fix
        // (0 = unknown: nominal).
        let dop = |v: u16, r: f64| if v == 0 || v == u16::MAX { 1.0 } else { (v as f64 / r).max(1.0) };
        let scale = (dop(fix.eph_cm, self.cfg.gps_eph_ref_cm), dop(fix.epv_cm, self.cfg.gps_epv_ref_cm));
        rep.gps_pos = self.fuse_gps_pos(&z_p, &dp, delay_s, timeout_s, scale);
        if matches!(rep.gps_pos, Outcome::Fused | Outcome::FusedSoft | Outcome::Initialised) {
            self.status.counters.gps_fused += 1;
        }
        if matches!(rep.gps_pos, Outcome::Fused | Outcome::FusedSoft | Outcome::Initialised)
            || matches!(rep.gps_vel, Outcome::Fused | Outcome::FusedSoft)
        {
            self.last_gps_aid_us = Some(self.now_us);
        }
        if matches!(rep.gps_pos, Outcome::FusedSoft) || matches!(rep.gps_vel, Outcome::FusedSoft) {
            self.status.counters.gps_soft += 1;
        }
        self.status.gps_glitch = self.gps_pos_fail_since_us.is_some();
    }

    fn fuse_gps_vel(&mut self, z_v: &Vector3<f64>, dv: &Vector3<f64>, delay_s: f64) -> Outcome {
        let r_eb = self.x.q_eb.to_rotation_matrix().into_inner();
        let sf = skew(&self.f_ned);
        let v_d = self.x.vel_ned_m_s - dv;
        let r = self.cfg.gps_noise(self.gps_class).vel_noise_m_s.powi(2);
        let meas: [Scalar; 3] = std::array::from_fn(|i| {
            let mut h = ErrVec::zeros();
            h[VEL + i] = 1.0;
            for j in 0..3 {
                h[ATT + j] = delay_s * sf[(i, j)];
                h[BA + j] = delay_s * r_eb[(i, j)];
            }
            Scalar { h, innov: z_v[i] - v_d[i], r }
        });
        let mut since = self.gps_vel_fail_since_us;
        // Velocity corrections move the position through the correlations: limited as well.
        let step = Some((self.cfg.gps_max_pos_step_m, &[POS, POS + 1, POS + 2][..]));
        let res = self.fuse_group(meas, self.cfg.gps_vel_gate_sigma, &mut since, self.cfg.gps_glitch_timeout_s, step);
        self.gps_vel_fail_since_us = since;
        self.status.vel_test_ratio = res.test;
        self.status.vel_innov_ratio = res.ratio;
        self.status.innovations.gps_vel_ned_m_s = res.innov;
        self.status.innovations.gps_vel_var = res.s;
        if matches!(res.outcome, Outcome::Rejected(RejectReason::InnovationGate)) {
            self.status.counters.gps_vel_gated += 1;
        }
        res.outcome
    }

    fn pos_scalar(&self, i: usize, z_p: &Vector3<f64>, p_d: &Vector3<f64>, delay_s: f64, r: f64) -> Scalar {
        let mut h = ErrVec::zeros();
        h[POS + i] = 1.0;
        h[VEL + i] = -delay_s;
        let mut pred = p_d[i];
        if i < 2 {
            h[GPSB + i] = 1.0;
            pred += self.x.gps_bias_ne_m[i];
        }
        Scalar { h, innov: z_p[i] - pred, r }
    }

    fn fuse_gps_pos(&mut self, z_p: &Vector3<f64>, dp: &Vector3<f64>, delay_s: f64, timeout_s: f64, dop_scale: (f64, f64)) -> Outcome {
        let c = self.cfg.clone();
        let g = c.gps_noise(self.gps_class);
        let p_d = self.x.pos_ned_m - dp;
        let rh = (g.h_noise_m * dop_scale.0).powi(2);
        let horiz = [self.pos_scalar(0, z_p, &p_d, delay_s, rh), self.pos_scalar(1, z_p, &p_d, delay_s, rh)];
        let offset_h = (horiz[0].innov.powi(2) + horiz[1].innov.powi(2)).sqrt();

        // Position lost (long dead reckoning), or a persistent offset beyond the glitch radius:
        // the estimate is not worth keeping, reset it to the GPS.
        let failing_s = self.gps_pos_fail_since_us.map(|t| self.now_us.saturating_sub(t) as f64 * 1e-6);
        let persistent_far = failing_s.is_some_and(|f| f >= timeout_s) && offset_h > c.gps_glitch_radius_m;
        let outcome_h = if self.mode == EkfMode::PositionLost || persistent_far {
            self.reset_pos_horiz(&Vector3::new(z_p.x + dp.x, z_p.y + dp.y, 0.0));
            self.gps_pos_fail_since_us = None;
            self.status.counters.pos_resets += 1;
            Outcome::Initialised
        } else {
            let mut since = self.gps_pos_fail_since_us;
            let step = Some((c.gps_max_pos_step_m, &[POS, POS + 1, POS + 2][..]));
            let res = self.fuse_group(horiz, c.gps_pos_gate_sigma, &mut since, timeout_s, step);
            self.gps_pos_fail_since_us = since;
            self.status.pos_horiz_test_ratio = res.test;
            self.status.pos_horiz_innov_ratio = res.ratio;
            self.status.innovations.gps_pos_ned_m[..2].copy_from_slice(&res.innov);
            self.status.innovations.gps_pos_var_m2[..2].copy_from_slice(&res.s);
            if matches!(res.outcome, Outcome::Rejected(RejectReason::InnovationGate)) {
                self.status.counters.gps_pos_gated += 1;
            }
            res.outcome
        };
        if matches!(outcome_h, Outcome::Fused | Outcome::FusedSoft | Outcome::Initialised) {
            self.last_gps_pos_us = Some(self.now_us);
        }

        // Vertical: the barometer carries the height; GPS keeps the baro offset observable.
        let p_d = self.x.pos_ned_m - dp;
        let vert = [self.pos_scalar(2, z_p, &p_d, delay_s, (g.v_noise_m * dop_scale.1).powi(2))];
        let mut since = self.gps_vpos_fail_since_us;
        let step = Some((c.gps_max_pos_step_m, &[POS, POS + 1, POS + 2][..]));
        let res = self.fuse_group(vert, c.gps_pos_gate_sigma, &mut since, timeout_s, step);
        self.gps_vpos_fail_since_us = since;
        self.status.pos_vert_test_ratio = res.test;
        self.status.pos_vert_innov_ratio = res.ratio;
        self.status.innovations.gps_pos_ned_m[2] = res.innov[0];
        self.status.innovations.gps_pos_var_m2[2] = res.s[0];
        if matches!(res.outcome, Outcome::Rejected(RejectReason::InnovationGate)) {
            self.status.counters.gps_pos_gated += 1;
        }
        outcome_h
    }

    /// First fix: position and velocity from the GPS (propagated over the latency), GPS bias
    /// zero with its prior; cross-covariances cleared.
    fn init_pos_vel(&mut self, pos: &Vector3<f64>, vel: &Vector3<f64>, delay_s: f64) {
        let g = self.cfg.gps_noise(self.gps_class);
        self.x.pos_ned_m = *pos;
        self.x.vel_ned_m_s = *vel;
        self.x.gps_bias_ne_m.fill(0.0);
        for k in (POS..POS + 3).chain(VEL..VEL + 3).chain(GPSB..GPSB + 2).chain([BAROB]) {
            for j in 0..N {
                self.p[(k, j)] = 0.0;
                self.p[(j, k)] = 0.0;
            }
        }
        let (sh, sb, sv, svel) = (g.h_noise_m.powi(2), g.h_bias_m.powi(2), g.v_noise_m.powi(2), g.vel_noise_m_s.powi(2));
        // z = p + b + n ⇒ δp = −(b + n): var σn² + σb², cov(δp, δb) = −σb².
        for i in 0..2 {
            self.p[(POS + i, POS + i)] = sh + sb + svel * delay_s * delay_s;
            self.p[(GPSB + i, GPSB + i)] = sb.max(1e-6);
            self.p[(POS + i, GPSB + i)] = -sb;
            self.p[(GPSB + i, POS + i)] = -sb;
        }
        self.p[(POS + 2, POS + 2)] = sv + svel * delay_s * delay_s;
        for i in 0..3 {
            self.p[(VEL + i, VEL + i)] = svel;
        }
        self.p[(BAROB, BAROB)] = 1e4;
        self.pos_init = true;
        self.baro_init = false;
        self.last_gps_pos_us = Some(self.now_us);
        self.last_gps_aid_us = Some(self.now_us);
        self.gps_pos_fail_since_us = None;
        self.gps_vel_fail_since_us = None;
        self.gps_vpos_fail_since_us = None;
        self.mode = EkfMode::Navigating;
    }

    /// Horizontal position reset to the GPS (north, east of `pos`), bias to its prior.
    fn reset_pos_horiz(&mut self, pos: &Vector3<f64>) {
        let g = self.cfg.gps_noise(self.gps_class);
        let (sh, sb) = (g.h_noise_m.powi(2), g.h_bias_m.powi(2));
        for i in 0..2 {
            self.x.pos_ned_m[i] = pos[i];
            self.x.gps_bias_ne_m[i] = 0.0;
            for k in [POS + i, GPSB + i] {
                for j in 0..N {
                    self.p[(k, j)] = 0.0;
                    self.p[(j, k)] = 0.0;
                }
            }
            self.p[(POS + i, POS + i)] = sh + sb;
            self.p[(GPSB + i, GPSB + i)] = sb.max(1e-6);
            self.p[(POS + i, GPSB + i)] = -sb;
            self.p[(GPSB + i, POS + i)] = -sb;
        }
    }

    /// The receiver changed class (RTK fixed ↔ float ↔ 3D fix): its slow error is a different
    /// process from now on. The bias state restarts at zero with the new class's σ and no
    /// correlation with the rest, the position keeps its estimate and variance: the offset of
    /// the new solution is then taken up by the bias state, not the position (a drop from RTK
    /// moves the estimate by a fraction σ_p²/(σ_p² + σ_b² + σ_n²) of it), while a gain in
    /// class pulls the position to the better fix within the per-fix step limit.
    fn switch_gps_class(&mut self, class: GpsType) {
        self.gps_class = class;
        let sb = self.cfg.gps_noise(class).h_bias_m.powi(2).max(1e-6);
        self.x.gps_bias_ne_m.fill(0.0);
        for i in 0..2 {
            for j in 0..N {
                self.p[(GPSB + i, j)] = 0.0;
                self.p[(j, GPSB + i)] = 0.0;
            }
            self.p[(GPSB + i, GPSB + i)] = sb;
        }
        self.status.counters.gps_class_changes += 1;
    }
}
