//! Aerobatic mission items (NOTES §3, cmds 31000–31004; 31006–31007 in `in_place.rs`): speed gain, fade-in of f_akro, the
//! maneuver, recovery with fade-out (eq. 7.9), with the compatibility rules of Fig. 6.1.

use super::{err, Compiler, Flight, SAME_POINT_M};
use crate::builder::COL_MARGIN;
use crate::error::{CompileError, Rule};
use crate::mission::{cmd, MissionItem};
use crate::node::MoveKind;
use crate::quat::V3;
use crate::segments::aerobatic::{self as aero, AeroRates};
use crate::segments::{accel, hover, straight, wrap_pi};

/// (default, min) entry speed [m/s] per maneuver: hammerhead ≈19 m/s (thesis 8.3), loop
/// 18 m/s (≈27 m tall), half loop 20 m/s, aileron roll ≈29 m/s (thesis 8.3). Level flight holds
/// δcol ≤ 0.9 only up to 26.7 m/s (akro-model), so the roll's speed gain is a shallow dive
/// (≈8° at 29 m/s, see [`Compiler::speed_gain`]).
fn entry_speeds(command: u16) -> (f64, f64) {
    match command {
        cmd::LOOP => (18.0, 14.0),
        cmd::AILERON_ROLL => (29.0, 18.0),
        cmd::HAMMERHEAD => (19.0, 14.0),
        _ => (20.0, 15.0),
    }
}

fn count_param(it: &MissionItem, idx: usize, max: f64) -> Result<u32, CompileError> {
    let v = Compiler::finite_param(it, idx)?;
    let v = if v == 0.0 { 1.0 } else { v };
    if v < 1.0 || v > max || v.fract() != 0.0 {
        return Err(err(it.seq, Rule::InvalidParam(idx as u8 + 1), format!("count {v} not an integer in 1..{max}")));
    }
    Ok(v as u32)
}

pub(super) fn direction_param(it: &MissionItem, idx: usize) -> Result<f64, CompileError> {
    let v = Compiler::finite_param(it, idx)?;
    if v == 0.0 || v == 1.0 {
        Ok(1.0)
    } else if v == -1.0 {
        Ok(-1.0)
    } else {
        Err(err(it.seq, Rule::InvalidParam(idx as u8 + 1), format!("direction {v} not ±1")))
    }
}

/// Height a flown maneuver may lose beyond its plan [m]: a fixed part plus a fraction of its
/// planned height span (top to lowest point, speed gain and recovery included). The open-loop
/// collective (eq. 7.57) cannot correct a thrust or gust error inside the maneuver, and the error
/// grows with the maneuver's size. Sized on the show Monte Carlo (50 runs, ±20 % plant, W20 =
/// 7.7 m/s turbulence, `tests/tests/show.rs`): worst loss beyond plan 16.4 m in the 30 m loop,
/// 17.8 m in the 21 m aileron roll (level entry), 21.2 m in the 58 m hammerhead; 10 m + 40 %
/// gives 22 / 18.5 / 33 m. (`akro-maneuver-table`, 50 runs, one maneuver between two legs:
/// 19.6 / 16.0 / 20.6 m.) The hammerhead's level pull-out plans it in a 48 m span (26 m up, 22 m
/// below the entry): 29 m against 23.2 / 23.8 m measured (right / left, `akro-maneuver-table`).
pub(crate) const FLOOR_MARGIN_FIXED_M: f64 = 10.0;
pub(crate) const FLOOR_MARGIN_SPAN_FRAC: f64 = 0.4;

/// Safety factor on the measured worst loss of a maneuver (tracked; FLIP and FUNNEL also open
/// loop).
pub(crate) const TRACKED_SAFETY_FACTOR: f64 = 1.5;

/// Worst loss beyond plan [m] of a maneuver flown with its reference tracked (AKRO_GUIDE 1), over
/// `akro-maneuver-table`'s 50 ±20 % plants in light turbulence (loop 9.1 m, hammerhead 5.7 m with
/// its level pull-out (4.8 m with the pull-out along the nose, which planned it 11 m lower), the
/// 21 m aileron roll entered level at 22 m/s 10.8 m: 0.51 of its span, on a plant whose collective
/// saturates in the level flight before it; the 29 m/s roll from a dive 22.8 m, the same fraction)
/// and the tracked show Monte Carlo (`tests/tests/show.rs` with AKRO_GUIDE 1, demo show: half
/// loop 4.1 m, pull-out 1.9 m).
fn tracked_loss_m(command: u16, span_m: f64) -> f64 {
    match command {
        cmd::LOOP => 9.1,
        cmd::AILERON_ROLL => 0.51 * span_m,
        cmd::HAMMERHEAD => 5.7,
        cmd::TO_INVERTED => 4.1,
        // `akro-maneuver-table`: back flip 3.8 m, front flip 6.2 m, funnel (10 m, 45°) 3.0 m.
        cmd::FLIP => 6.2,
        cmd::FUNNEL => 3.0,
        _ => 1.9,
    }
}

/// Worst loss beyond plan [m] of FLIP and FUNNEL flown open loop (AKRO_GUIDE 0), over
/// `akro-maneuver-table`'s 50 plants: back flip 12.3 m, front flip 12.7 m, funnel 11.3 m. The
/// 10 m + 40 % of the span was sized on the maneuvers from forward flight and is too small for
/// these (a flip's span is ≈ 1 m, and it hangs on the open-loop collective for 4.4 s).
fn open_loop_loss_m(command: u16) -> Option<f64> {
    match command {
        cmd::FLIP => Some(12.7),
        cmd::FUNNEL => Some(11.3),
        _ => None,
    }
}

/// The margin above the aerobatic floor for maneuver `command` of planned height span `span_m`:
/// open loop (the thesis) 10 m + 40 % of the span, at least the measured worst open-loop loss
/// times [`TRACKED_SAFETY_FACTOR`] where there is one (FLIP, FUNNEL); tracked, the measured worst
/// loss times [`TRACKED_SAFETY_FACTOR`].
pub(crate) fn floor_margin_m(command: u16, span_m: f64, tracked: bool) -> f64 {
    if tracked {
        TRACKED_SAFETY_FACTOR * tracked_loss_m(command, span_m.max(0.0))
    } else {
        let by_span = FLOOR_MARGIN_FIXED_M + FLOOR_MARGIN_SPAN_FRAC * span_m.max(0.0);
        open_loop_loss_m(command).map_or(by_span, |l| by_span.max(TRACKED_SAFETY_FACTOR * l))
    }
}

/// Whole metres by which a maneuver whose lowest point is `agl_m` above ground must enter higher
/// to keep `need_m` (rounded up: raising it by that much always suffices).
pub(crate) fn raise_by_m(agl_m: f64, need_m: f64) -> f64 {
    (need_m - agl_m).max(0.0).ceil()
}

/// Collective the speed gain's steady dive is sized for: below the 0.9 margin, leaving room
/// for the acceleration along the path and the pull-up of the maneuver.
const DIVE_COL: f64 = 0.85;
/// The dive of a speed gain starts this much below the entry speed [m/s] (level before).
const DIVE_SPAN_M_S: f64 = 10.0;
/// Acceleration along the path in the dive [m/s²] (gravity supplies part of it).
const DIVE_ACCEL_M_S2: f64 = 1.5;

impl<'a> Compiler<'a> {
    /// Descent angle [rad] of the speed gain to `u_e`: 0 when level flight reaches it with
    /// |δcol| ≤ [`DIVE_COL`], else the shallowest steady dive that does (akro-model). Refused
    /// (Rule::ControlLimit) when no dive up to 1 rad does.
    fn entry_dive_angle(&self, seq: u16, u_e: f64) -> Result<f64, CompileError> {
        let model = akro_model::HeliModel::at_params_altitude(self.b.params);
        let lim = DIVE_COL * self.b.params.servo.limit;
        match model.min_descent_angle_rad(u_e, lim) {
            Ok(Some(g)) => Ok(g),
            Ok(None) => Err(err(seq, Rule::ControlLimit, format!("entry speed {u_e} m/s needs δcol beyond ±{COL_MARGIN} even in a 57° dive"))),
            Err(e) => Err(err(seq, Rule::Synthesis, format!("entry speed {u_e} m/s: {e}"))),
        }
    }

    /// The speed gain before an aerobatic maneuver: level (eqs. 6.18–6.21) or, above the
    /// level-flight limit, a shallow dive (the thesis's speed gains are dives).
    fn speed_gain(&mut self, _seq: u16, u_e: f64, gamma: f64) -> Result<(), CompileError> {
        if gamma > 0.0 {
            accel::dive_speed_gain(&mut self.b, u_e, gamma, u_e - DIVE_SPAN_M_S, DIVE_ACCEL_M_S2, MoveKind::SpeedGain);
        } else {
            accel::change_speed(&mut self.b, u_e, 0.0, MoveKind::SpeedGain);
        }
        Ok(())
    }


    /// The entry speed [m/s] of a maneuver that is entered from forward flight along the track
    /// it finds (LOOP, AILERON_ROLL, HAMMERHEAD, TO_INVERTED, no entry point of its own, in
    /// regular flight), so that a leg before it can pass its waypoint in flight; None for any
    /// other (and for a bad entry speed, which `aerobatic_item` refuses).
    pub(super) fn in_line_entry_m_s(&self, it: &MissionItem) -> Option<f64> {
        let from_flight = matches!(it.command, cmd::LOOP | cmd::AILERON_ROLL | cmd::HAMMERHEAD | cmd::TO_INVERTED);
        if !from_flight || self.b.inverted || !matches!(Self::optional_xy(it), Ok((None, _))) {
            return None;
        }
        let (u_def, u_min) = entry_speeds(it.command);
        let p1 = it.params[0] as f64;
        let u_e = if p1 == 0.0 { u_def } else { p1 };
        (u_e.is_finite() && u_e >= u_min && u_e <= self.env.max_fwd_speed_m_s).then_some(u_e)
    }

    pub(super) fn aerobatic_item(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let rates = AeroRates::new(self.env.max_rate_rad_s);
        let first_sample = self.b.samples.len();
        if it.command == cmd::TO_REGULAR {
            if !self.b.inverted {
                return Err(err(it.seq, Rule::Compatibility, "TO_REGULAR needs inverted flight (TO_INVERTED first)"));
            }
            // p1: inverted speed to pull out from (0: from the current state, hover or flight).
            let u_in = Self::finite_param(it, 0)?;
            if u_in < 0.0 || u_in > self.env.max_fwd_speed_m_s {
                return Err(err(it.seq, Rule::InvalidParam(1), format!("speed {u_in} m/s not in [0, {}]", self.env.max_fwd_speed_m_s)));
            }
            self.b.item = Some(it.seq);
            if u_in > 0.0 {
                if self.flight == Flight::Hover {
                    let psi = self.b.heading();
                    self.b.chi = psi;
                    self.b.beta = 0.0;
                }
                accel::change_speed(&mut self.b, u_in, 0.0, MoveKind::Accelerate);
                self.flight = Flight::Moving;
            }
            aero::fade_in(&mut self.b, self.env.fade_s);
            aero::pull_out(&mut self.b, &rates);
        } else {
            if self.b.inverted {
                return Err(err(it.seq, Rule::Compatibility, format!("MAV_CMD {} starts from regular flight: TO_REGULAR first", it.command)));
            }
            let (u_def, u_min) = entry_speeds(it.command);
            let p1 = Self::finite_param(it, 0)?;
            let u_e = if p1 == 0.0 { u_def } else { p1 };
            if u_e > self.env.max_fwd_speed_m_s {
                return Err(err(it.seq, Rule::SpeedOverEnvelope, format!("entry {u_e} m/s > {} m/s", self.env.max_fwd_speed_m_s)));
            }
            if u_e < u_min {
                return Err(err(it.seq, Rule::InvalidParam(1), format!("entry speed {u_e} m/s < {u_min} m/s")));
            }
            let gamma = self.entry_dive_angle(it.seq, u_e)?;
            let (xy, _) = Self::optional_xy(it)?;
            let (loops, roll_dir, rolls, hh_dir) = match it.command {
                cmd::LOOP => (count_param(it, 1, 5.0)?, 1.0, 1, 1.0),
                cmd::AILERON_ROLL => (1, direction_param(it, 1)?, count_param(it, 2, 3.0)?, 1.0),
                cmd::HAMMERHEAD => (1, 1.0, 1, direction_param(it, 1)?),
                _ => (1, 1.0, 1, 1.0),
            };
            if xy.is_some() {
                self.stop();
            }
            self.b.item = Some(it.seq);
            let a_max = self.env.max_accel_m_s2;
            let d_fade = u_e * self.env.fade_s;
            if self.flight == Flight::Hover {
                let cur = self.b.pos();
                let (chi, room) = match xy {
                    Some((x, y)) => {
                        let d = V3::new(x - cur.x, y - cur.y, 0.0);
                        if d.norm() < SAME_POINT_M {
                            return Err(err(it.seq, Rule::NoRoomForSpeedGain, format!("entry point is here: {u_e} m/s needs {:.0} m", accel::plan(0.0, u_e, a_max).1 + d_fade)));
                        }
                        (d.y.atan2(d.x), Some(d.norm()))
                    }
                    None => (self.b.heading(), None),
                };
                let (_, d_sg) = accel::plan(0.0, u_e, a_max);
                if let Some(room) = room {
                    if d_sg + d_fade > room {
                        return Err(err(it.seq, Rule::NoRoomForSpeedGain, format!("{u_e} m/s needs {:.0} m of run-up, entry point is {room:.0} m away", d_sg + d_fade)));
                    }
                }
                let dpsi = wrap_pi(chi - self.b.heading());
                hover::hover_rotate(&mut self.b, dpsi, chi);
                self.b.chi = chi;
                self.b.beta = 0.0;
                self.speed_gain(it.seq, u_e, gamma)?;
                if let Some(room) = room {
                    straight::straight(&mut self.b, MoveKind::Straight, room - d_sg - d_fade);
                }
            } else {
                self.speed_gain(it.seq, u_e, gamma)?;
            }
            aero::fade_in(&mut self.b, self.env.fade_s);
            match it.command {
                cmd::LOOP => aero::looping(&mut self.b, loops, &rates),
                cmd::AILERON_ROLL => aero::aileron_roll(&mut self.b, roll_dir, rolls, &rates),
                cmd::HAMMERHEAD => aero::hammerhead(&mut self.b, hh_dir, &rates),
                _ => aero::to_inverted(&mut self.b, &rates),
            }
        }
        // A maneuver entered from a dive may leave faster than level flight can hold.
        let u_cap = 0.97 * self.level_speed_limit_m_s();
        let u = aero::recovery_capped(&mut self.b, self.env.recovery_s, self.env.fade_s, 4.0, u_cap);
        self.flight = if u > 0.0 { Flight::Moving } else { Flight::Hover };
        self.check_maneuver_floor(it, first_sample)?;
        self.mark(it.seq);
        self.b.item = None;
        Ok(())
    }

    /// The maneuver of item `it` (its samples from `first_sample` on) must stay above the
    /// aerobatic floor, with the margin of [`floor_margin_m`] for the height a flown maneuver
    /// loses beyond its plan.
    pub(super) fn check_maneuver_floor(&self, it: &MissionItem, first_sample: usize) -> Result<(), CompileError> {
        let zs = self.b.samples[first_sample..].iter().map(|s| s.pos.z);
        let (highest, lowest) = zs.fold((f64::MAX, f64::MIN), |(h, l), z| (h.min(z), l.max(z)));
        let agl = self.ground_z - lowest;
        let margin = floor_margin_m(it.command, lowest - highest, self.env.maneuvers_tracked);
        let need = self.env.aerobatic_floor_agl_m + margin;
        if agl < need {
            // What the operator has to change first (within the first two 50-byte STATUSTEXT
            // chunks after "mission refused: item N: below altitude floor: "), then the figures.
            return Err(err(
                it.seq,
                Rule::BelowFloor,
                format!(
                    "raise the entry by ≥ {:.0} m: lowest {agl:.1} m above ground < {:.0} + {margin:.0} m margin",
                    raise_by_m(agl, need),
                    self.env.aerobatic_floor_agl_m,
                ),
            ));
        }
        Ok(())
    }
}
