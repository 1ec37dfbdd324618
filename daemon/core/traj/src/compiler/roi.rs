//! Region of interest: DO_SET_ROI_LOCATION (195), DO_SET_ROI (201) with MAV_ROI_LOCATION,
//! DO_SET_ROI_NONE (197). The path stays as compiled; the nose is put on the point by changing
//! the sideslip β of every regular sample (ψ = χ − β, eq. 6.9; the attitude follows from eq. 6.3
//! with the tilt for that sideslip, and the nominal rates and controls are derived from it as
//! for any sample, 6.3.4/6.3.7). The helicopter flies its path sideways or backwards as needed
//! (any-sideslip flight); the legs are planned at the slowest direction's speed limit while an
//! ROI is set, and the final envelope check refuses what is still too fast.
//!
//! The heading follows the bearing to the point through a tracker limited to the hover yaw rate
//! and acceleration, so it turns smoothly onto the point when the ROI starts and back to the
//! planned heading after DO_SET_ROI_NONE. As ArduPilot, the ROI takes effect when the item is
//! reached (with the waypoint before it) and holds until the next ROI item or the end.

use crate::builder::{Builder, Regular};
use crate::error::{CompileError, Rule};
use crate::node::DT_SAMPLE_S;
use crate::quat::V3;
use crate::segments::wrap_pi;

/// Below this horizontal distance to the point the bearing is not defined: hold the last one [m].
const NEAR_M: f64 = 2.0;
/// Heading error to yaw-rate gain of the tracker [1/s].
const GAIN_PER_S: f64 = 1.5;

/// Overrides the heading from each `(sample index, point)` on (None: back to the planned
/// heading). Aerobatic samples under an ROI are refused.
pub(super) fn apply(b: &mut Builder, spans: &[(usize, Option<V3>)]) -> Result<(), CompileError> {
    let Some(&(first, _)) = spans.first() else {
        return Ok(());
    };
    let (r_max, a_max) = (b.env.hover_yaw_rate_rad_s, b.env.hover_yaw_accel_rad_s2);
    let planned = |s: &crate::builder::Sample| s.q_xe.euler_angles().2 - s.alpha_bx[1];
    let mut psi = planned(&b.samples[first]);
    let mut rate = 0.0;
    let mut roi: Option<V3> = None;
    // Overriding: under an ROI, or turning back to the planned heading after it.
    let mut active = false;
    let mut bearing = psi;
    let mut next = 0;
    let mut prev_target: Option<f64> = None;
    let inverted0 = b.inverted;
    for k in first..b.samples.len() {
        while next < spans.len() && spans[next].0 <= k {
            roi = spans[next].1;
            active |= roi.is_some();
            next += 1;
        }
        if !active {
            psi = planned(&b.samples[k]);
            rate = 0.0;
            prev_target = None;
            continue;
        }
        let s = b.samples[k];
        // (The funnel's samples are regular ones: its kind tells it is a maneuver.)
        if s.omega.is_some() || s.m.kind.is_aerobatic() {
            return Err(CompileError::new(s.item, Rule::Compatibility, "an aerobatic maneuver while a region of interest is set: DO_SET_ROI_NONE first"));
        }
        let target = match roi {
            Some(p) => {
                let d = V3::new(p.x - s.pos.x, p.y - s.pos.y, 0.0);
                if d.norm() > NEAR_M {
                    bearing = d.y.atan2(d.x);
                }
                bearing
            }
            None => planned(&s),
        };
        // Feed-forward of the bearing's own rate (no lag on a steady pass), then the error.
        let ff = prev_target.map_or(0.0, |p| wrap_pi(target - p) / DT_SAMPLE_S);
        prev_target = Some(target);
        let err = wrap_pi(target - psi);
        let want = (ff + GAIN_PER_S * err).clamp(-r_max, r_max);
        rate += (want - rate).clamp(-a_max * DT_SAMPLE_S, a_max * DT_SAMPLE_S);
        psi += rate * DT_SAMPLE_S;
        if roi.is_none() && err.abs() < 1e-3 && rate.abs() < 1e-3 {
            // Back on the planned heading.
            active = false;
            continue;
        }
        let (phi, theta, chi) = s.q_xe.euler_angles();
        let r = Regular { vel: s.vel, acc: s.acc, chi, theta_xr: theta, phi_xr: phi, beta: chi - psi, u_x: s.u_x };
        b.inverted = s.inverted;
        let (q_xe, q_eb, alpha_bx) = b.attitude(&r);
        let s = &mut b.samples[k];
        s.q_xe = q_xe;
        s.q_eb = q_eb;
        s.alpha_bx = alpha_bx;
    }
    b.inverted = inverted0;
    Ok(())
}
