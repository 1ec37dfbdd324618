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
        let h_home = self.home.alt_msl_m();
        let r = self.cfg.baro_noise_m.powi(2);
        if !self.baro_init {
            // b̂ = z − (h_home − p̂_D) ⇒ δb = δp_D − n: copy the p_D row, add the noise.
            self.x.baro_bias_m = alt - (h_home - self.x.pos_ned_m.z);
            for j in 0..N {
                let v = if j == BAROB { 0.0 } else { self.p[(POS + 2, j)] };
                self.p[(BAROB, j)] = v;
                self.p[(j, BAROB)] = v;
            }
            self.p[(BAROB, BAROB)] = self.p[(POS + 2, POS + 2)] + r;
            self.baro_init = true;
            rep.baro = Outcome::Initialised;
            return;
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
