//! Barometer and magnetometer fusion.

use crate::ekf::Ekf;
use crate::fusion::Scalar;
use crate::input::{check_baro, check_mag};
use crate::state::{skew, ErrVec, ATT, BAROB, N, POS};
use crate::status::{Outcome, RejectReason, TickReport};
use akro_frames::BaroSample;

impl Ekf {
    /// Baro: z = h_home − p_D + b_baro (pressure altitude MSL with an estimated offset).
    pub(crate) fn fuse_baro(&mut self, b: &BaroSample, rep: &mut TickReport) {
        let alt = match check_baro(b) {
            Ok(a) => a,
            Err(reason) => {
                self.status.counters.baro_bad += 1;
                rep.baro = Outcome::Rejected(reason);
                return;
            }
        };
        if !self.pos_init {
            rep.baro = Outcome::Rejected(RejectReason::NotReady);
            return;
        }
        let h_home = self.home.alt_msl_m;
        let r = self.cfg.baro_noise_m.powi(2);
        if !self.baro_init {
            if !self.init_baro(alt, h_home, r) {
                rep.baro = Outcome::Initialised;
                return;
            }
            // The baro was trusted: its first sample is fused below like any other.
        }
        let mut h = ErrVec::zeros();
        h[POS + 2] = -1.0;
        h[BAROB] = 1.0;
        let innov = alt - (h_home - self.x.pos_ned_m.z + self.x.baro_bias_m);
        let mut since = self.baro_fail_since_us;
        let res = self.fuse_group([Scalar { h, innov, r }], self.cfg.baro_gate_sigma, &mut since, self.cfg.baro_timeout_s, None);
        self.baro_fail_since_us = since;
        self.status.baro_test_ratio = res.test;
        self.status.baro_innov_ratio = res.ratio;
        self.status.innovations.baro_m = res.innov[0];
        self.status.innovations.baro_var_m2 = res.s[0];
        match res.outcome {
            Outcome::Rejected(RejectReason::InnovationGate) => self.status.counters.baro_gated += 1,
            Outcome::Fused | Outcome::FusedSoft => self.status.counters.baro_fused += 1,
            _ => {}
        }
        rep.baro = res.outcome;
    }

    /// First baro sample after the position initialisation.
    ///
    /// The vertical position comes from one GPS fix (σ_v 1.5 m). The barometer is far better
    /// (σ 0.3 m) and its offset against the home-referenced altitude is known to
    /// `baro_offset_init_m` (the baro is referenced to the home altitude, drift starts at 0):
    /// start the offset at 0 with that σ and fuse the sample, so the height snaps to the baro
    /// instead of sitting up to a metre below the ground while the GPS fixes average out.
    /// If the sample disagrees with the GPS height beyond the gate (an unreferenced baro, a
    /// wrong QNH), the offset absorbs the difference with the GPS's uncertainty instead.
    /// Returns true if the reference was trusted (the sample is then fused by the caller).
    fn init_baro(&mut self, alt: f64, h_home: f64, r: f64) -> bool {
        let innov = alt - (h_home - self.x.pos_ned_m.z);
        let s0 = self.cfg.baro_offset_init_m.powi(2);
        let s = self.p[(POS + 2, POS + 2)] + s0 + r;
        let gate = self.cfg.baro_gate_sigma;
        self.baro_init = true;
        if innov * innov <= gate * gate * s {
            self.x.baro_bias_m = 0.0;
            for j in 0..N {
                self.p[(BAROB, j)] = 0.0;
                self.p[(j, BAROB)] = 0.0;
            }
            self.p[(BAROB, BAROB)] = s0;
            self.status.counters.baro_referenced += 1;
            return true;
        }
        // b̂ = z − (h_home − p̂_D) ⇒ δb = δp_D − n: copy the p_D row, add the noise.
        self.x.baro_bias_m = innov;
        for j in 0..N {
            let v = if j == BAROB { 0.0 } else { self.p[(POS + 2, j)] };
            self.p[(BAROB, j)] = v;
            self.p[(j, BAROB)] = v;
        }
        self.p[(BAROB, BAROB)] = self.p[(POS + 2, POS + 2)] + r;
        false
    }

    /// Magnetometer, 3 axes of the normalised field: z = R̂ᵀ m_E + R̂ᵀ [m_E]× δθ.
    pub(crate) fn fuse_mag(&mut self, m: &[f32; 3], rep: &mut TickReport) {
        let z = match check_mag(m, &self.cfg) {
            Ok(v) => v,
            Err(reason) => {
                self.status.counters.mag_bad += 1;
                rep.mag = Outcome::Rejected(reason);
                return;
            }
        };
        let r_be = self.x.q_eb.to_rotation_matrix().into_inner().transpose();
        let pred = r_be * self.m_e;
        let h_att = r_be * skew(&self.m_e);
        let r = self.cfg.mag_noise.powi(2);
        let meas: [Scalar; 3] = std::array::from_fn(|i| {
            let mut h = ErrVec::zeros();
            for j in 0..3 {
                h[ATT + j] = h_att[(i, j)];
            }
            Scalar { h, innov: z[i] - pred[i], r }
        });
        let mut since = self.mag_fail_since_us;
        let res = self.fuse_group(meas, self.cfg.mag_gate_sigma, &mut since, self.cfg.mag_timeout_s, None);
        self.mag_fail_since_us = since;
        self.status.mag_test_ratio = res.test;
        self.status.mag_innov_ratio = res.ratio;
        self.status.innovations.mag_b = res.innov;
        self.status.innovations.mag_var = res.s;
        match res.outcome {
            Outcome::Rejected(RejectReason::InnovationGate) => self.status.counters.mag_gated += 1,
            Outcome::Fused | Outcome::FusedSoft => {
                self.status.counters.mag_fused += 1;
                self.last_mag_us = Some(self.now_us);
            }
            _ => {}
        }
        rep.mag = res.outcome;
    }
}
