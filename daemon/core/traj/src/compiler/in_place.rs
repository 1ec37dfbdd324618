//! The maneuvers flown from hover (NOTES §3 range 31000): FLIP (31006), a 360° rotation about
//! the pitch axis back to hover at the same place, and FUNNEL (31007), a nose-in circle at high
//! bank, tail up. Both start in hover (`Compiler::in_place` stops a maneuver that left with
//! speed), fade f_akro in and out like the other maneuvers (eq. 7.9) and keep the aerobatic floor
//! with the margin of `floor_margin_m`.

use super::aero::direction_param;
use super::{err, Compiler, Flight, SAME_POINT_M};
use crate::error::{CompileError, Rule};
use crate::mission::MissionItem;
use crate::quat::V3;
use crate::segments::aerobatic::{self as aero, AeroRates};
use crate::segments::curve::{self, CircleMode};
use crate::segments::{hover, wrap_pi};
use akro_params::G_M_S2;

/// FUNNEL radius where param1 is 0, and the accepted range [m].
pub const FUNNEL_RADIUS_DEFAULT_M: f64 = 10.0;
pub const FUNNEL_RADIUS_MIN_M: f64 = 3.0;
pub const FUNNEL_RADIUS_MAX_M: f64 = 50.0;
/// FUNNEL bank where param2 is 0 [deg]: 45° at the default 10 m radius is 9.9 m/s, just within
/// the sideways limit.
pub const FUNNEL_BANK_DEFAULT_DEG: f64 = 45.0;
/// Least FUNNEL bank [deg]: below it the item is a plain nose-in circle (NAV_LOITER_TURNS), and
/// a bank near 0 would be a circle at walking pace lasting days.
pub const FUNNEL_BANK_MIN_DEG: f64 = 15.0;
/// Most FUNNEL turns in one item.
const FUNNEL_TURNS_MAX: f64 = 10.0;
/// Fraction of the rate limit the funnel's yaw rate u/r may use: the body turns at u/r about
/// the vertical, and the tracking corrections need the rest of the gyro range.
const FUNNEL_RATE_FRAC: f64 = 0.75;
/// Fraction of the sideways speed limit the funnel flies at most: the circle's construction
/// overshoots its speed slightly (as NAV_LOITER_TURNS).
const FUNNEL_SIDE_FRAC: f64 = 0.995;

impl<'a> Compiler<'a> {
    /// FLIP: p1 +1 back flip (nose up first, also 0), −1 front flip. From hover: a slow run-up
    /// against the flip's drift, fade-in, the flip, recovery to hover with the fade-out, back
    /// at the start point ([`aero::flip_in_place`]).
    pub(super) fn flip_item(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let dir = direction_param(it, 0)?;
        let first_sample = self.b.samples.len();
        self.b.item = Some(it.seq);
        let rates = AeroRates::new(self.env.max_rate_rad_s);
        aero::flip_in_place(&mut self.b, dir, &rates, self.env.fade_s, self.env.recovery_s);
        self.flight = Flight::Hover;
        self.check_maneuver_floor(it, first_sample)?;
        self.mark(it.seq);
        self.b.item = None;
        Ok(())
    }

    /// FUNNEL: p1 radius m (0: 10), p2 bank deg (0: 45; 15…60, the speed follows,
    /// u = √(r g tan Φ)),
    /// p3 turns (0: 1), p4 direction (+1 clockwise seen from above, also 0; −1
    /// counter-clockwise); x/y the centre (NaN, i.e. latitude = longitude = 0 or no position
    /// frame: r ahead of the nose, no transit), z its altitude (NaN: here).
    pub(super) fn funnel_item(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let p = |i: usize, default: f64| Self::finite_param(it, i).map(|v| if v == 0.0 { default } else { v });
        let r = p(0, FUNNEL_RADIUS_DEFAULT_M)?;
        if !(FUNNEL_RADIUS_MIN_M..=FUNNEL_RADIUS_MAX_M).contains(&r) {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("radius {r} m not in [{FUNNEL_RADIUS_MIN_M}, {FUNNEL_RADIUS_MAX_M}]")));
        }
        let bank_deg = p(1, FUNNEL_BANK_DEFAULT_DEG)?;
        let bank_max_deg = self.env.funnel_max_bank_rad.to_degrees();
        if bank_deg < FUNNEL_BANK_MIN_DEG {
            return Err(err(it.seq, Rule::InvalidParam(2), format!("bank {bank_deg}° < {FUNNEL_BANK_MIN_DEG}° (a nose-in NAV_LOITER_TURNS)")));
        }
        if bank_deg > bank_max_deg + 1e-9 {
            return Err(err(it.seq, Rule::BankLimit, format!("funnel bank {bank_deg}° > {bank_max_deg:.0}°")));
        }
        let turns = p(2, 1.0)?;
        if !(turns > 0.0 && turns <= FUNNEL_TURNS_MAX) {
            return Err(err(it.seq, Rule::InvalidParam(3), format!("turns {turns} not in (0, {FUNNEL_TURNS_MAX}]")));
        }
        let dir = direction_param(it, 3)?;
        let u = (r * G_M_S2 * bank_deg.to_radians().tan()).sqrt();
        let u_side = FUNNEL_SIDE_FRAC * self.env.max_side_speed_m_s;
        if u > u_side {
            // What to change: the radius for this bank, or the bank for this radius.
            let r_max = u_side * u_side / (G_M_S2 * bank_deg.to_radians().tan());
            let bank_ok = (u_side * u_side / (r * G_M_S2)).atan().to_degrees().floor();
            return Err(err(
                it.seq,
                Rule::SpeedOverEnvelope,
                format!("funnel {bank_deg}° at {r} m needs {u:.1} m/s sideways > {} m/s: radius ≤ {r_max:.1} m or bank ≤ {bank_ok:.0}°", self.env.max_side_speed_m_s),
            ));
        }
        let rate_max = FUNNEL_RATE_FRAC * self.env.max_rate_rad_s;
        if u / r > rate_max {
            // u/r = √(g tan Φ / r): a larger radius or less bank turns slower.
            let r_min = G_M_S2 * bank_deg.to_radians().tan() / (rate_max * rate_max);
            let bank_ok = (rate_max * rate_max * r / G_M_S2).atan().to_degrees().floor();
            return Err(err(it.seq, Rule::RateLimit, format!("funnel yaw rate {:.2} rad/s > {rate_max:.2} rad/s: radius ≥ {r_min:.1} m or bank ≤ {bank_ok:.0}°", u / r)));
        }
        let (xy, z) = Self::optional_xy(it)?;
        let first_sample = self.b.samples.len();
        let cur = self.b.pos();
        let psi = self.b.heading();
        let center = match xy {
            Some((x, y)) => V3::new(x, y, z.unwrap_or(cur.z)),
            None => V3::new(cur.x + r * psi.cos(), cur.y + r * psi.sin(), z.unwrap_or(cur.z)),
        };
        let rel = V3::new(cur.x - center.x, cur.y - center.y, 0.0);
        let out = if rel.norm() > 0.1 { rel / rel.norm() } else { V3::new(-psi.cos(), -psi.sin(), 0.0) };
        let entry = center + out * r;
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            self.check_point(it.seq, center + V3::new(a.cos(), a.sin(), 0.0) * r)?;
        }
        if (entry - cur).norm() >= SAME_POINT_M {
            self.fly_leg(super::Leg::to(it.seq, entry, self.cruise), None)?;
            self.reached.pop();
        }
        self.b.item = Some(it.seq);
        let chi_entry = curve::circle_track(center, self.b.pos(), dir);
        let beta = CircleMode::NoseIn.beta(dir).unwrap_or(0.0);
        let dpsi = wrap_pi(chi_entry - beta - self.b.heading());
        hover::hover_rotate(&mut self.b, dpsi, chi_entry);
        curve::funnel(&mut self.b, center, dir, turns, u, self.env.fade_s);
        self.flight = Flight::Hover;
        self.check_maneuver_floor(it, first_sample)?;
        self.mark(it.seq);
        self.b.item = None;
        Ok(())
    }
}
