//! Heave control (thesis 7.6): the vertical-velocity error along 3X, faded by (1 − f_akro), with
//! its sign flipped in inverted flight (eq. 7.57: positive collective then pushes the helicopter
//! down), open loop during aerobatics; the correction (again faded) is added to the nominal
//! collective u*_3. Conditional anti-windup at the collective stops.

use akro_control::DiscreteSs;

/// Flight condition of the heave loop (eq. 7.57).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeaveRegime {
    Regular,
    Inverted,
    /// Aerobatic maneuver: open loop, nominal collective only.
    Aerobatic,
}

#[derive(Debug, Clone)]
pub struct HeaveController {
    k: DiscreteSs,
    servo_limit: f64,
    f_akro_prev: f64,
}

/// One tick's output.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeaveOutput {
    pub d_col: f64,
    /// Controller input e_X3v (eq. 7.57) and output u_c,3 after fading.
    pub e_w_m_s: f64,
    pub u_c: f64,
    pub saturated: bool,
}

impl HeaveController {
    /// `k`: 1 input (e_w = w_ref − ŵ along 3X [m/s]), 1 output (δcol correction).
    pub fn new(k: DiscreteSs, servo_limit: f64) -> Result<Self, String> {
        if k.n_inputs() != 1 || k.n_outputs() != 1 {
            return Err(format!("heave: need 1 input and 1 output, got {}x{}", k.n_inputs(), k.n_outputs()));
        }
        Ok(Self {
            k,
            servo_limit,
            f_akro_prev: 0.0,
        })
    }

    /// `w_ref`, `w_hat`: velocity along 3X (down positive) [m/s]; `f_akro` ∈ [0, 1].
    pub fn update(&mut self, w_ref_m_s: f64, w_hat_m_s: f64, f_akro: f64, regime: HeaveRegime, u_nom_col: f64) -> HeaveOutput {
        let f = f_akro.clamp(0.0, 1.0);
        // The state fades with the error while the loop opens (7.3), and rebuilds from zero.
        if f > self.f_akro_prev {
            let ratio = if self.f_akro_prev < 1.0 {
                (1.0 - f) / (1.0 - self.f_akro_prev)
            } else {
                0.0
            };
            // ratio ∈ [0, 1] by construction.
            self.k.scale_state(ratio).ok();
        }
        self.f_akro_prev = f;
        let fade = 1.0 - f;
        let e = match regime {
            HeaveRegime::Regular => fade * (w_ref_m_s - w_hat_m_s),
            HeaveRegime::Inverted => -fade * (w_ref_m_s - w_hat_m_s),
            HeaveRegime::Aerobatic => 0.0,
        }; // (7.57)
        let u_c = if regime == HeaveRegime::Aerobatic {
            0.0
        } else {
            fade * self.k.output(&[e]).map_or(0.0, |y| y[0])
        };
        let raw = u_nom_col + u_c;
        let lim = self.servo_limit;
        let d_col = raw.clamp(-lim, lim);
        let winding = (raw > lim && u_c > 0.0) || (raw < -lim && u_c < 0.0);
        if regime != HeaveRegime::Aerobatic && !winding {
            self.k.commit();
        }
        HeaveOutput {
            d_col,
            e_w_m_s: e,
            u_c,
            saturated: raw != d_col,
        }
    }

    /// Fade the controller state (thesis 7.3) by `f` ∈ [0, 1] (else refused, state unchanged).
    pub fn scale_state(&mut self, f: f64) -> Result<(), akro_control::SsError> {
        self.k.scale_state(f)
    }

    pub fn reset(&mut self) {
        self.k.reset();
        self.f_akro_prev = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    fn pi() -> DiscreteSs {
        // δcol correction = −(0.05 e + 0.05 ∫e): positive collective climbs (w negative) in regular flight.
        DiscreteSs::new(
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 0.02),
            DMatrix::from_element(1, 1, -0.05),
            DMatrix::from_element(1, 1, -0.05),
        )
        .unwrap()
    }

    /// Heave model (app. B.2.3, as in NOTES: w/δcol DC −17): ẇ = Zw/… realised as a first-order
    /// vertical damping 2.34 1/s with the static acceleration gain −39.8 m/s² per unit and gravity
    /// balanced at u_nom; in inverted flight the thrust direction flips.
    fn fly(regime: HeaveRegime, w_ref: f64) -> f64 {
        let mut h = HeaveController::new(pi(), 1.0).unwrap();
        let mut w = 0.0;
        let sign = if regime == HeaveRegime::Inverted { -1.0 } else { 1.0 };
        for _ in 0..1500 {
            let o = h.update(w_ref, w, 0.0, regime, 0.0);
            let dw = -2.34 * w - sign * 39.8 * o.d_col;
            w += 0.02 * dw;
        }
        w
    }

    #[test]
    fn tracks_climb_rate_regular_and_inverted() {
        assert!((fly(HeaveRegime::Regular, -1.0) + 1.0).abs() < 0.01);
        // Without the sign change of (7.57) the inverted loop would diverge.
        assert!((fly(HeaveRegime::Inverted, -1.0) + 1.0).abs() < 0.01);
    }

    #[test]
    fn aerobatic_is_open_loop_and_fading_scales() {
        let mut h = HeaveController::new(pi(), 1.0).unwrap();
        let o = h.update(5.0, 0.0, 0.0, HeaveRegime::Aerobatic, 0.3);
        assert_eq!((o.d_col, o.u_c), (0.3, 0.0));
        let o = h.update(1.0, 0.0, 1.0, HeaveRegime::Regular, 0.3);
        assert_eq!(o.d_col, 0.3);
        let o = h.update(1.0, 0.0, 0.5, HeaveRegime::Regular, 0.3);
        assert!((o.u_c - 0.5 * (-0.05 * 0.5)).abs() < 1e-12);
        let o = h.update(-100.0, 0.0, 0.0, HeaveRegime::Regular, 0.9);
        assert!(o.saturated && o.d_col == 1.0);
    }
}
