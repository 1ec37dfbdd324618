//! Mission compiler: MAVLink items (NOTES §3) → segment sequence → nodes. Inserts the connecting
//! segments (accelerations, decelerations, corner curves with a bank limit, hover rotations,
//! speed gains before aerobatics), enforces Fig. 6.1 compatibility and the envelope, and ends
//! in hover (or on the ground after a landing).

use crate::builder::{Builder, Sample, COL_MARGIN, SAMPLES_PER_NODE};
use crate::envelope::Envelope;
use crate::error::{CompileError, Rule};
use crate::mission::{cmd, frame, MissionItem, StartState};
use crate::node::{CompiledTrajectory, MoveKind, DT_NODE_S};
use crate::quat::V3;
use crate::segments::curve::{circle, CircleMode};
use crate::segments::{accel, climb, curve, hover, straight, vertical, wrap_pi};
use akro_params::HeliParams;
use std::f64::consts::{PI, TAU};

mod aero;
mod in_place;
mod jumps;
mod roi;

/// Below this horizontal distance two points are the same place [m].
const SAME_POINT_M: f64 = 0.5;
/// Vertical offset handled as a separate climb/descent [m].
const SAME_ALT_M: f64 = 0.3;
/// Largest corner flown as a fly-by curve; sharper corners stop and turn in hover.
const MAX_FLYBY_RAD: f64 = 150.0 * PI / 180.0;
/// Largest turn onto the track to a waypoint in flight (`join_turn`): a turn-around, and a
/// little more where the turn itself carries the track past the bearing.
const MAX_JOIN_TURN_RAD: f64 = 200.0 * PI / 180.0;
/// A join turn up to this before a maneuver is flown at the speed a maneuver left with (a
/// larger one slows to the cruise speed first, for a tighter turn).
const GENTLE_JOIN_RAD: f64 = 30.0 * PI / 180.0;
/// A turn through a waypoint (param3 = 0) swings out at most this far from the next leg's line
/// [m]: the corner is flown slower where it would swing out farther (an 80 m square at 10 m/s
/// cruise would swing out ≈ 20 m at 8 m/s).
const THROUGH_SWING_M: f64 = 5.0;
/// A MAVLink home line is within this distance of the start point [m].
const HOME_LINE_M: f64 = 5.0;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Flight {
    Ground,
    Hover,
    /// Moving along the builder's track at its u_X (after fly-by corners and aerobatics).
    Moving,
}

/// A waypoint whose leg is flown once the next item is known (fly-by corners need it).
#[derive(Debug, Clone, Copy)]
struct Leg {
    seq: u16,
    target: V3,
    /// Heading held along the leg [rad]; None: nose along the track.
    heading: Option<f64>,
    hold_s: f64,
    speed: f64,
    /// Pirouette superimposed on this leg.
    pirouette: Option<Pirouette>,
    /// NAV_WAYPOINT param3: 0 the path passes through the waypoint (the turn starts at it),
    /// > 0 a fly-by curve passing it at most this far [m].
    pass_radius_m: f64,
    /// NAV_WAYPOINT param2: reached (MISSION_ITEM_REACHED) once within this distance [m];
    /// 0: where the leg ends (at the point, or at the turn through it).
    accept_radius_m: f64,
    /// The leg ends in flight, straight on through the waypoint, because an aerobatic maneuver
    /// follows that gains its entry speed from there: that entry speed [m/s]. None: the leg ends
    /// in a corner towards the next leg or at a stop (`fly_leg`).
    through_m_s: Option<f64>,
}

impl Leg {
    /// A plain leg to `target` (loiter entries, landings): ends at the point.
    fn to(seq: u16, target: V3, speed: f64) -> Self {
        Self { seq, target, heading: None, hold_s: 0.0, speed, pirouette: None, pass_radius_m: 0.0, accept_radius_m: 0.0, through_m_s: None }
    }
}

/// Horizontal position (if both x and y are set) and altitude (if z is set) of an item.
type OptionalPos = (Option<(f64, f64)>, Option<f64>);

/// Pirouette waiting for its straight leg.
#[derive(Debug, Clone, Copy)]
struct Pirouette {
    seq: u16,
    turns: f64,
    r_max: f64,
}

struct Compiler<'a> {
    b: Builder<'a>,
    env: &'a Envelope,
    flight: Flight,
    cruise: f64,
    ground_z: f64,
    start: V3,
    /// Launch point for RTL.
    home: V3,
    start_yaw: f64,
    /// (seq, sample index at which the item is reached).
    reached: Vec<(u16, usize)>,
    deferred: Vec<u16>,
    pending: Option<Leg>,
    pirouette: Option<Pirouette>,
    /// ROI items in flight order: (seq, point; None = DO_SET_ROI_NONE).
    rois: Vec<(u16, Option<V3>)>,
    /// An open CONDITION_DISTANCE: (param1 m, its seq and the DO items after it), waiting for
    /// the next waypoint.
    near_open: Option<(f64, Vec<u16>)>,
    /// The CONDITION_DISTANCE of the pending leg: reached with its DO items where the leg
    /// first comes within the distance of its waypoint.
    near_pending: Option<(f64, Vec<u16>)>,
    /// [`cruise_speed_limit_m_s`] of this airframe and envelope: the envelope's, or computed by
    /// the first DO_CHANGE_SPEED that needs it.
    cruise_limit_m_s: Option<f64>,
}

/// What a trial synthesis of the compiler is rewound to ([`Compiler::mark_state`]).
struct StateMark {
    b: crate::builder::Checkpoint,
    flight: Flight,
    reached: usize,
    deferred: Vec<u16>,
    pending: Option<Leg>,
    near_open: Option<(f64, Vec<u16>)>,
    near_pending: Option<(f64, Vec<u16>)>,
}

/// How a command uses the item's position (x/y/z), which decides the frames it accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PositionUse {
    /// Needs a position frame (NAV_WAYPOINT, NAV_TAKEOFF's altitude).
    Required,
    /// "Here" without coordinates (NAV_LAND, NAV_LOITER_*): any frame when they are 0.
    Optional,
    /// Never read (NAV_RETURN_TO_LAUNCH, DO_/CONDITION_ items, aerobatics): any frame.
    Ignored,
}

fn position_use(command: u16) -> PositionUse {
    match command {
        cmd::NAV_WAYPOINT | cmd::NAV_TAKEOFF | cmd::NAV_SPLINE_WAYPOINT | cmd::DO_SET_ROI_LOCATION => PositionUse::Required,
        // DO_SET_ROI p1 0 (none) has no position, 3 (location) one.
        cmd::NAV_LAND | cmd::NAV_LOITER_TIME | cmd::NAV_LOITER_TURNS | cmd::NAV_LOITER_UNLIM | cmd::DO_SET_HOME | cmd::DO_SET_ROI | cmd::FUNNEL => PositionUse::Optional,
        _ => PositionUse::Ignored,
    }
}

fn err(seq: u16, rule: Rule, detail: impl Into<String>) -> CompileError {
    CompileError::new(Some(seq), rule, detail)
}

/// Highest cruise speed [m/s]: the acceleration to it from hover (5th-order law at the
/// envelope's limits with the X-frame pitch of eq. 6.21, eqs. 6.18–6.21) and level flight at
/// it keep the nominal collective within ±[`COL_MARGIN`]; found by synthesising that speed
/// change (the acceleration needs more thrust and tilt than steady flight), bisection on 21
/// trial accelerations. A pure function of the airframe and of the envelope's acceleration
/// limit (`max_accel_m_s2`, the only envelope field a speed change reads): whoever fixes both
/// computes it once and hands it to every compile in [`Envelope::cruise_speed_limit_m_s`]
/// (the flight core at its start, [`Envelope::with_cruise_limit`]); a compile without it
/// computes it the first time a DO_CHANGE_SPEED asks (it was 60 % of the demo show's compile,
/// issue 16).
pub fn cruise_speed_limit_m_s(params: &HeliParams, env: &Envelope) -> f64 {
    let ok = |v: f64| {
        let mut b = Builder::new(params, env, V3::new(0.0, 0.0, -100.0), 0.0, MoveKind::Hover);
        accel::change_speed(&mut b, v, 0.0, MoveKind::Accelerate);
        b.hold_samples(SAMPLES_PER_NODE);
        b.within_margin()
    };
    let (mut lo, mut hi) = (0.0, level_speed_limit_m_s(params));
    if ok(hi) {
        return hi;
    }
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl Envelope {
    /// This envelope with [`Envelope::cruise_speed_limit_m_s`] computed for the airframe
    /// `params` ([`cruise_speed_limit_m_s`]): for a caller that compiles many missions with
    /// the same airframe and envelope.
    pub fn with_cruise_limit(self, params: &HeliParams) -> Self {
        let limit = cruise_speed_limit_m_s(params, &self);
        Self { cruise_speed_limit_m_s: Some(limit), ..self }
    }
}

/// Highest regular level-flight speed whose nominal collective stays within
/// ±[`COL_MARGIN`] in steady flight (akro-model: 26.7 m/s for the AkroHeli).
fn level_speed_limit_m_s(params: &HeliParams) -> f64 {
    akro_model::HeliModel::at_params_altitude(params).level_speed_limit_m_s(COL_MARGIN * params.servo.limit).unwrap_or(0.0)
}

/// Compiles a mission into nodes every dT = 0.2 s (eq. 6.1), or refuses it with the item,
/// the rule and the limit.
pub fn compile(items: &[MissionItem], start: &StartState, params: &HeliParams, env: &Envelope) -> Result<CompiledTrajectory, CompileError> {
    compile_inner(items, 0, start, params, env, false).map(|r| r.0)
}

/// As [`compile`], also returning the 50 Hz synthesis samples with their nominal rates
/// (tests, tools and post-flight analysis).
pub fn compile_detailed(items: &[MissionItem], start: &StartState, params: &HeliParams, env: &Envelope) -> Result<(CompiledTrajectory, Vec<(Sample, V3)>), CompileError> {
    compile_inner(items, 0, start, params, env, true)
}

/// Compiles the mission starting at item `first_seq` (mid-mission start, resume after an
/// interruption): `items` is the whole mission (seq == index, so DO_JUMP targets keep their
/// meaning) and the items before `first_seq` are not flown; DO_JUMPs after it are unrolled as
/// from a fresh start (their counters start at zero, as ArduPilot's on a mission start). Seqs
/// in the result are the mission's.
pub fn compile_from(items: &[MissionItem], first_seq: u16, start: &StartState, params: &HeliParams, env: &Envelope) -> Result<CompiledTrajectory, CompileError> {
    compile_inner(items, first_seq as usize, start, params, env, false).map(|r| r.0)
}

fn compile_inner(items: &[MissionItem], first: usize, start: &StartState, params: &HeliParams, env: &Envelope, detailed: bool) -> Result<(CompiledTrajectory, Vec<(Sample, V3)>), CompileError> {
    if !start.pos_ned_m.iter().all(|v| v.is_finite()) || !start.yaw_rad.is_finite() {
        return Err(CompileError::new(None, Rule::Synthesis, "start state is not finite"));
    }
    env.validate().map_err(|d| CompileError::new(None, Rule::Synthesis, d))?;
    if items.is_empty() {
        return Err(CompileError::new(None, Rule::EmptyMission, "no items"));
    }
    for (i, it) in items.iter().enumerate() {
        if it.seq as usize != i {
            return Err(err(it.seq, Rule::BadSequence, format!("expected seq {i}")));
        }
    }
    if first >= items.len() {
        return Err(CompileError::new(Some(first as u16), Rule::BadSequence, format!("start item {first} is beyond the last item {}", items.len() - 1)));
    }
    let flown = jumps::flight_order(items, first)?;
    if flown.is_empty() {
        return Err(CompileError::new(None, Rule::EmptyMission, "no item to fly (only DO_JUMPs)"));
    }
    let start_v = V3::from(start.pos_ned_m);
    let home = env.home_ned_m.filter(|h| h.iter().all(|v| v.is_finite())).map(V3::from);
    let ground_z = env.ground_down_m.filter(|g| g.is_finite()).unwrap_or(match home {
        Some(h) => h.z,
        None if start.on_ground => start_v.z,
        None => 0.0,
    });
    let kind0 = if start.on_ground { MoveKind::Ground } else { MoveKind::Hover };
    let mut c = Compiler {
        b: Builder::new(params, env, start_v, start.yaw_rad, kind0),
        env,
        flight: if start.on_ground { Flight::Ground } else { Flight::Hover },
        cruise: env.cruise_speed_m_s,
        ground_z,
        start: start_v,
        // Home is the origin of the local NED frame unless the envelope names it (a mission may
        // be compiled in the air, away from the launch point).
        home: home.unwrap_or_else(V3::zeros),
        start_yaw: start.yaw_rad,
        reached: Vec::new(),
        deferred: Vec::new(),
        pending: None,
        pirouette: None,
        rois: Vec::new(),
        near_open: None,
        near_pending: None,
        cruise_limit_m_s: env.cruise_speed_limit_m_s,
    };
    if start.on_ground {
        c.b.hold_samples(SAMPLES_PER_NODE);
    }
    for it in &flown {
        c.item(it)?;
        if c.b.too_long() {
            let h = crate::builder::MAX_SAMPLES as f64 * crate::node::DT_SAMPLE_S / 3600.0;
            return Err(err(it.seq, Rule::OutOfRange, format!("the trajectory would last more than {h:.0} h")));
        }
    }
    c.finish(detailed)
}

impl<'a> Compiler<'a> {
    fn mark(&mut self, seq: u16) {
        let i = self.b.samples.len() - 1;
        self.reached.push((seq, i));
    }

    fn check_point(&self, seq: u16, p: V3) -> Result<(), CompileError> {
        let agl = self.ground_z - p.z;
        if agl < self.env.floor_agl_m - 1e-9 {
            return Err(err(seq, Rule::BelowFloor, format!("{agl:.1} m above ground < floor {:.1} m", self.env.floor_agl_m)));
        }
        if !(agl <= self.env.ceiling_agl_m) {
            return Err(err(seq, Rule::OutOfRange, format!("{agl:.1} m above ground > ceiling {:.0} m", self.env.ceiling_agl_m)));
        }
        let r = ((p.x - self.start.x).powi(2) + (p.y - self.start.y).powi(2)).sqrt();
        if r > self.env.max_range_m {
            return Err(err(seq, Rule::OutOfRange, format!("{r:.0} m from start > {:.0} m", self.env.max_range_m)));
        }
        Ok(())
    }

    fn finite_param(it: &MissionItem, idx: usize) -> Result<f64, CompileError> {
        let v = it.params[idx] as f64;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(err(it.seq, Rule::InvalidParam(idx as u8 + 1), format!("param{} is {v}", idx + 1)))
        }
    }

    /// Horizontal position if given (both finite), with the z if finite.
    fn optional_xy(it: &MissionItem) -> Result<OptionalPos, CompileError> {
        let [x, y, z] = it.pos_ned_m;
        let xy = match (x.is_finite(), y.is_finite()) {
            (true, true) => Some((x, y)),
            (false, false) if x.is_nan() && y.is_nan() => None,
            _ => return Err(err(it.seq, Rule::InvalidParam(if x.is_finite() { 6 } else { 5 }), "x/y must both be set or both NaN")),
        };
        if z.is_infinite() {
            return Err(err(it.seq, Rule::InvalidParam(7), "z is infinite"));
        }
        Ok((xy, z.is_finite().then_some(z)))
    }

    fn item(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let nav = matches!(
            it.command,
            cmd::NAV_WAYPOINT
                | cmd::NAV_SPLINE_WAYPOINT
                | cmd::NAV_LOITER_UNLIM
                | cmd::NAV_LOITER_TURNS
                | cmd::NAV_LOITER_TIME
                | cmd::NAV_RETURN_TO_LAUNCH
                | cmd::NAV_LAND
                | cmd::NAV_TAKEOFF
        );
        let known = nav
            || matches!(
                it.command,
                cmd::CONDITION_YAW
                    | cmd::DO_CHANGE_SPEED
                    | cmd::NAV_DELAY
                    | cmd::CONDITION_DELAY
                    | cmd::CONDITION_DISTANCE
                    | cmd::DO_SET_HOME
                    | cmd::DO_LAND_START
                    | cmd::DO_SET_ROI_LOCATION
                    | cmd::DO_SET_ROI_NONE
                    | cmd::DO_SET_ROI
                    | cmd::LOOP
                    | cmd::AILERON_ROLL
                    | cmd::HAMMERHEAD
                    | cmd::TO_INVERTED
                    | cmd::TO_REGULAR
                    | cmd::PIROUETTE
                    | cmd::FLIP
                    | cmd::FUNNEL
            );
        if !known {
            return Err(err(it.seq, Rule::UnknownCommand, format!("MAV_CMD {} is not supported", it.command)));
        }
        // The frame matters only where the command uses the position (MAVSDK and QGC send
        // RETURN_TO_LAUNCH and position-less LAND/LOITER in MAV_FRAME_MISSION).
        let owned;
        let it = if frame::is_position_frame(it.frame) {
            it
        } else {
            match position_use(it.command) {
                PositionUse::Ignored => {}
                PositionUse::Required => {
                    return Err(err(it.seq, Rule::UnsupportedFrame, format!("frame {} carries no position, MAV_CMD {} needs one", it.frame, it.command)));
                }
                PositionUse::Optional => {
                    // Without a position frame only "no coordinates" (0 or NaN) is meaningful.
                    if it.pos_ned_m.iter().any(|v| !v.is_nan() && *v != 0.0) {
                        return Err(err(it.seq, Rule::UnsupportedFrame, format!("frame {} carries no position: the coordinates of MAV_CMD {} must be 0", it.frame, it.command)));
                    }
                }
            }
            owned = MissionItem { pos_ned_m: [f64::NAN; 3], ..*it };
            &owned
        };
        if let Some(p) = self.pirouette.filter(|_| it.command != cmd::NAV_WAYPOINT && it.command != cmd::DO_CHANGE_SPEED) {
            return Err(err(p.seq, Rule::Compatibility, "a pirouette must be followed by a straight leg (NAV_WAYPOINT)"));
        }
        match it.command {
            cmd::NAV_WAYPOINT | cmd::NAV_SPLINE_WAYPOINT => self.waypoint(it),
            cmd::DO_CHANGE_SPEED => self.change_speed(it),
            cmd::NAV_LOITER_UNLIM => self.loiter_unlim(it),
            cmd::NAV_DELAY | cmd::CONDITION_DELAY => self.delay(it),
            cmd::CONDITION_DISTANCE => self.condition_distance(it),
            cmd::DO_SET_HOME => self.set_home(it),
            cmd::DO_LAND_START => {
                self.mark_do(it.seq);
                Ok(())
            }
            cmd::DO_SET_ROI_LOCATION | cmd::DO_SET_ROI_NONE | cmd::DO_SET_ROI => self.set_roi(it),
            cmd::NAV_TAKEOFF => self.takeoff(it),
            cmd::NAV_LOITER_TIME => self.loiter_time(it),
            cmd::NAV_LOITER_TURNS => self.loiter_turns(it),
            cmd::NAV_LAND => self.land(it),
            cmd::NAV_RETURN_TO_LAUNCH => self.rtl(it),
            cmd::CONDITION_YAW => self.condition_yaw(it),
            cmd::PIROUETTE => self.pirouette_item(it),
            cmd::FLIP => self.in_place(it, Self::flip_item),
            cmd::FUNNEL => self.in_place(it, Self::funnel_item),
            _ => self.aerobatic(it),
        }
    }

    /// [`level_speed_limit_m_s`] of the airframe.
    pub(super) fn level_speed_limit_m_s(&self) -> f64 {
        level_speed_limit_m_s(self.b.params)
    }

    /// Highest cruise speed [m/s] ([`cruise_speed_limit_m_s`]), computed once per compile
    /// when the envelope does not carry it.
    pub(super) fn cruise_speed_limit_m_s(&mut self) -> f64 {
        *self.cruise_limit_m_s.get_or_insert_with(|| cruise_speed_limit_m_s(self.b.params, self.env))
    }

    fn airborne(&self, seq: u16) -> Result<(), CompileError> {
        if self.flight == Flight::Ground {
            Err(err(seq, Rule::NotAirborne, "on the ground: a NAV_TAKEOFF must come first"))
        } else {
            Ok(())
        }
    }

    fn regular_only(&self, seq: u16, what: &str) -> Result<(), CompileError> {
        if self.b.inverted {
            Err(err(seq, Rule::Compatibility, format!("{what} is not possible in inverted flight: TO_REGULAR first")))
        } else {
            Ok(())
        }
    }

    // ---------------------------------------------------------------- waypoints and legs

    fn waypoint(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        // ArduPilot (`loc_from_cmd`): latitude/longitude 0 is the point where the previous item
        // leaves the helicopter, altitude 0 its altitude; the caller gives NaN for both.
        let (xy, z) = Self::optional_xy(it)?;
        let from = self.pending.map_or(self.b.pos(), |p| p.target);
        let target = V3::new(xy.map_or(from.x, |p| p.0), xy.map_or(from.y, |p| p.1), z.unwrap_or(from.z));
        let hold = Self::finite_param(it, 0)?;
        if hold < 0.0 {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("hold time {hold} s < 0")));
        }
        let hdg = it.params[3] as f64;
        if hdg.is_infinite() {
            return Err(err(it.seq, Rule::InvalidParam(4), "heading is infinite"));
        }
        if self.flight == Flight::Ground {
            // A QGC WPL home line (MAVProxy uploads it as seq 0) is a no-op on the ground.
            let d = ((target.x - self.start.x).powi(2) + (target.y - self.start.y).powi(2)).sqrt();
            if self.pending.is_none() && d < HOME_LINE_M {
                self.mark(it.seq);
                return Ok(());
            }
            return self.airborne(it.seq);
        }
        self.check_point(it.seq, target)?;
        if self.pending.is_none() && self.flight == Flight::Moving && (hdg.is_finite() || self.pirouette.is_some()) {
            // After an aerobatic maneuver a leg with a set heading or a pirouette starts from
            // hover; a plain leg is joined in flight when it is flown (`fly_leg`, which knows
            // what follows it).
            self.stop();
        }
        let from = self.pending.map_or(self.b.pos(), |p| p.target);
        let dh = ((target.x - from.x).powi(2) + (target.y - from.y).powi(2)).sqrt();
        if dh < SAME_POINT_M && (target.z - from.z).abs() < SAME_ALT_M && xy.is_none() {
            // "Here" (ArduPilot's spline files end on one): reached where the previous item
            // ends, after its hold time.
            if hold > 0.0 {
                self.flush()?;
                self.stop();
                self.hover_item(it.seq, hold);
            } else {
                self.mark_do(it.seq);
            }
            return Ok(());
        }
        if dh < SAME_POINT_M && (target.z - from.z).abs() < SAME_ALT_M {
            if self.pending.is_none() && self.flight == Flight::Hover && self.pirouette.is_none() {
                // Hovering at the waypoint already (a mission started or resumed in the air over
                // its next waypoint): reached here, after its heading and hold time.
                self.hover_here(it.seq, hdg, hold);
                return Ok(());
            }
            if self.pending.is_none() && self.flight == Flight::Moving && hold == 0.0 && !hdg.is_finite() {
                // A maneuver left the helicopter at the waypoint: reached as it passes.
                self.mark_do(it.seq);
                return Ok(());
            }
            return Err(err(it.seq, Rule::ZeroLengthLeg, format!("same point as the previous one ({dh:.2} m)")));
        }
        let accept = Self::finite_param(it, 1)?;
        let pass = Self::finite_param(it, 2)?;
        if !(0.0..=500.0).contains(&accept) {
            return Err(err(it.seq, Rule::InvalidParam(2), format!("acceptance radius {accept} m not in [0, 500]")));
        }
        // ArduPilot: a negative pass radius passes counter-clockwise (planes); a copter has no
        // side. A spline waypoint is passed through (its param2/3 are unused).
        let (accept, pass) = if it.command == cmd::NAV_SPLINE_WAYPOINT { (0.0, 0.0) } else { (accept, pass.abs()) };
        let leg = Leg {
            seq: it.seq,
            target,
            // MAVLink: a spline waypoint has no heading (params 2..4 empty).
            heading: (hdg.is_finite() && it.command == cmd::NAV_WAYPOINT).then(|| hdg.to_radians()),
            hold_s: hold,
            speed: self.cruise,
            pirouette: self.pirouette.take(),
            pass_radius_m: pass,
            accept_radius_m: accept,
            through_m_s: None,
        };
        // Pirouette legs are checked now so that the refusal names the right item.
        if let Some(p) = leg.pirouette {
            let u = leg.speed.min(self.env.max_side_speed_m_s).min(self.env.max_back_speed_m_s);
            let (_, d_a) = accel::plan(0.0, u, self.env.max_accel_m_s2);
            let t_p = straight::pirouette_duration(p.turns, p.r_max, self.env.hover_yaw_accel_rad_s2);
            if 2.0 * d_a + u * t_p > dh {
                return Err(err(it.seq, Rule::LegTooShort, format!("pirouette needs {:.0} m, leg is {dh:.0} m", 2.0 * d_a + u * t_p)));
            }
        }
        // A CONDITION_DISTANCE before this waypoint belongs to its leg, flown after `prev`.
        let near = self.near_open.take();
        if let Some(prev) = self.pending.take() {
            self.fly_leg(prev, Some(leg))?;
        }
        self.near_pending = near;
        self.pending = Some(leg);
        Ok(())
    }

    /// Flies the pending leg to a stop (hover at its waypoint).
    fn flush(&mut self) -> Result<(), CompileError> {
        if let Some(p) = self.pending.take() {
            self.fly_leg(p, None)?;
        }
        for seq in std::mem::take(&mut self.deferred) {
            self.mark(seq);
        }
        // A CONDITION_DISTANCE followed by another NAV item than a waypoint (or by none): its
        // DO items act where the previous item ends (see `condition_distance`).
        if let Some((_, seqs)) = self.near_open.take() {
            for seq in seqs {
                self.mark(seq);
            }
        }
        Ok(())
    }

    /// Whether the current track (flying, after a maneuver or a fly-over) leads to `target`:
    /// ahead, and off the track's line by less than a quarter of [`SAME_POINT_M`].
    fn on_track_to(&self, target: V3) -> bool {
        let e = V3::new(self.b.chi.cos(), self.b.chi.sin(), 0.0);
        let cur = self.b.pos();
        let d = V3::new(target.x - cur.x, target.y - cur.y, 0.0);
        d.dot(&e) > SAME_POINT_M && (d - e * d.dot(&e)).norm() < 0.25 * SAME_POINT_M
    }

    /// Turns onto the track to `target` in flight (after an aerobatic maneuver, or after a
    /// waypoint flown over) instead of stopping: a curve at the corner bank whose end points the
    /// track at the target after slowing to the cruise speed (up to a turn-around: a maneuver
    /// that left away from the target); with `keep_speed` (a maneuver follows the leg, which
    /// passes its waypoint at speed) at the current speed where that is a gentle turn (≤ 30°:
    /// the small misalignment a maneuver leaves, kept at its exit speed). A leg that slows down
    /// anyway slows down first: a turn at a maneuver's exit speed asks the rotor for more
    /// thrust where a weak airframe has none left (±20 % Monte Carlo of the demo show: 2 m more
    /// below the path in the turn). True: on the track to the target, moving (the leg's speed
    /// and height are `fly_leg`'s). False: nothing flown (the target within the turn, the curve
    /// beyond the collective margin, a sideslip).
    fn join_turn(&mut self, seq: u16, target: V3, keep_speed: bool) -> bool {
        let u0 = self.b.last().u_x;
        if u0 < 2.0 || self.b.beta.abs() > 1e-6 {
            return false;
        }
        let u_cruise = self.cruise.min(u0).min(self.env.speed_limit_m_s(0.0));
        let gentle = if keep_speed { self.turn_onto(target, u0).filter(|d| d.abs() <= GENTLE_JOIN_RAD && u0 <= self.env.speed_limit_m_s(0.0)) } else { None };
        let Some((u, dchi)) = gentle.map(|d| (u0, d)).or_else(|| self.turn_onto(target, u_cruise).map(|d| (u_cruise, d))) else {
            return false;
        };
        self.b.item = Some(seq);
        accel::change_speed(&mut self.b, u, 0.0, MoveKind::Decelerate);
        let bank = self.corner_bank(u);
        curve::curve(&mut self.b, dchi, bank);
        self.b.item = None;
        true
    }

    /// The Δχ of a curve at `u` (after slowing from the current speed to it) whose end points
    /// the track at `target`, if the target is then ahead on the track and the curve keeps the
    /// collective margin.
    fn turn_onto(&self, target: V3, u: f64) -> Option<f64> {
        let cur = self.b.pos();
        let u0 = self.b.last().u_x;
        let chi = self.b.chi;
        let e = V3::new(chi.cos(), chi.sin(), 0.0);
        // Where the slow-down ends, then Δχ by fixed point: after the curve the track must point
        // at the target (the curve displaces the start of the new track). The bearing is
        // unwrapped about the current Δχ, so that a turn-around (|Δχ| near π) keeps its side.
        let p0 = cur + e * if (u - u0).abs() < 1e-9 { 0.0 } else { accel::plan(u0, u, self.env.max_accel_m_s2).1 };
        let bearing = |p: V3| (target.y - p.y).atan2(target.x - p.x);
        let mut dchi = wrap_pi(bearing(p0) - chi);
        // Eight steps, or fewer once a step returns its input bit for bit (the rest would
        // repeat it: the same Δχ as eight, without synthesising the curve again).
        let mut last: Option<(f64, V3)> = None;
        for _ in 0..8 {
            let disp = self.curve_displacement(chi, u, dchi);
            let next = dchi + wrap_pi(bearing(p0 + disp) - chi - dchi);
            last = Some((dchi, disp));
            if next.to_bits() == dchi.to_bits() {
                break;
            }
            dchi = next;
        }
        if dchi.abs() > MAX_JOIN_TURN_RAD {
            return None;
        }
        let p1 = p0
            + match last {
                Some((d, disp)) if d.to_bits() == dchi.to_bits() => disp,
                _ => self.curve_displacement(chi, u, dchi),
            };
        let e1 = V3::new((chi + dchi).cos(), (chi + dchi).sin(), 0.0);
        let d = V3::new(target.x - p1.x, target.y - p1.y, 0.0);
        let (along, lateral) = (d.dot(&e1), (d - e1 * d.dot(&e1)).norm());
        (lateral <= 0.25 * SAME_POINT_M && along >= SAME_POINT_M && self.curve_keeps_margin(u, dchi)).then_some(dchi)
    }

    /// The height change of `dz` (NED) that fits in flight at `u` within `room_m` of track:
    /// all of it, else (a climb back after a maneuver, on a waypoint too close for it) the part
    /// that fits, else none.
    fn height_that_fits(&self, dz: f64, u: f64, room_m: f64) -> f64 {
        if dz.abs() <= SAME_ALT_M || u < 2.0 || room_m <= 0.0 {
            return 0.0;
        }
        let mut dz_fly = dz;
        // The synthesised profile is quantised to whole samples: shrink until it fits.
        while dz_fly.abs() > SAME_ALT_M && self.height_dist(dz_fly, u) > room_m {
            dz_fly *= 0.98;
        }
        if dz_fly.abs() > SAME_ALT_M && self.height_in_flight_ok(dz_fly, u) {
            dz_fly
        } else {
            0.0
        }
    }

    /// Whether a curve by `dchi` at `u` m/s from level flight keeps every nominal control
    /// within its margin.
    fn curve_keeps_margin(&self, u: f64, dchi: f64) -> bool {
        let mut b = Builder::new(self.b.params, self.env, V3::new(0.0, 0.0, -100.0), 0.0, MoveKind::Hover);
        accel::change_speed(&mut b, u, 0.0, MoveKind::Accelerate);
        straight::straight(&mut b, MoveKind::Straight, u);
        curve::curve(&mut b, dchi, self.corner_bank(u));
        straight::straight(&mut b, MoveKind::Straight, u);
        b.within_margin()
    }

    /// Whether a climb by `dh_up` at `u` m/s (from level flight at `u`) keeps every nominal
    /// control within its margin.
    fn climb_keeps_margin(&self, u: f64, dh_up: f64) -> bool {
        let mut b = Builder::new(self.b.params, self.env, V3::new(0.0, 0.0, -100.0), 0.0, MoveKind::Hover);
        accel::change_speed(&mut b, u, 0.0, MoveKind::Accelerate);
        straight::straight(&mut b, MoveKind::Straight, u);
        climb::climb_along_track(&mut b, dh_up, self.env.max_climb_m_s, self.env.max_vert_accel_m_s2);
        straight::straight(&mut b, MoveKind::Straight, u);
        b.within_margin()
    }

    /// Whether a climb by `dh_up` while the speed changes from `u0` to `u1` m/s (from steady
    /// level flight at `u0`, a second of it before and after) keeps every nominal control within
    /// its margin. The trial starts in that steady flight, not from hover: a maneuver may leave
    /// faster than the acceleration to it from hover keeps the margin, and 700 samples of it
    /// were most of the trial's time.
    fn climb_changing_speed_keeps_margin(&self, u0: f64, u1: f64, dh_up: f64) -> bool {
        let mut b = Builder::new(self.b.params, self.env, V3::new(0.0, 0.0, -100.0), 0.0, MoveKind::Straight);
        b.samples[0].vel = V3::new(u0, 0.0, 0.0);
        b.samples[0].u_x = u0;
        b.restart_inverted(false);
        straight::straight(&mut b, MoveKind::Straight, u0);
        climb::climb_changing_speed(&mut b, dh_up, u1, self.env.max_climb_m_s, self.env.max_vert_accel_m_s2);
        straight::straight(&mut b, MoveKind::Straight, u1);
        b.within_margin()
    }

    /// Decelerates to hover along the current track (after aerobatics).
    fn stop(&mut self) {
        if self.flight == Flight::Moving {
            accel::change_speed(&mut self.b, 0.0, 0.0, MoveKind::Decelerate);
            self.flight = Flight::Hover;
        }
    }

    fn leg_speed(&self, leg: &Leg, beta: f64) -> f64 {
        // Under a region of interest the nose may point anywhere: the slowest direction's limit.
        if self.rois.last().is_some_and(|r| r.1.is_some()) {
            return leg.speed.min(self.env.speed_limit_m_s(beta)).min(self.env.max_side_speed_m_s).min(self.env.max_back_speed_m_s);
        }
        leg.speed.min(self.env.speed_limit_m_s(beta))
    }

    /// Curve displacement in NED for a curve from track `chi` at speed `u` by `dchi`.
    fn curve_displacement(&self, chi: f64, u: f64, dchi: f64) -> V3 {
        self.curve_displacement_bank(chi, u, dchi, self.corner_bank(u))
    }

    /// [`Self::curve_displacement`] at a given bank (a fly-by gentler than the corner bank).
    fn curve_displacement_bank(&self, chi: f64, u: f64, dchi: f64, bank: f64) -> V3 {
        let mut s = Builder::path_only(self.b.params, self.env, V3::zeros(), chi, MoveKind::Straight);
        let dir = V3::new(chi.cos(), chi.sin(), 0.0);
        s.samples[0].vel = dir * u;
        s.samples[0].u_x = u;
        curve::curve(&mut s, dchi, bank);
        s.pos()
    }

    fn corner_bank(&self, u: f64) -> f64 {
        // Corners use 3/4 of the bank limit: margin for the guidance corrections; at low speed
        // less, so that the turn rate g·tan Φ / u (eq. 6.17) stays within half the rate limit
        // (as the circles' u/r, `loiter_turns`).
        let rate_bank = (0.5 * self.env.max_rate_rad_s * u / akro_params::G_M_S2).atan();
        (0.75 * self.env.max_bank_rad).min(rate_bank)
    }

    /// Horizontal distance [m] a height change by `dz` (NED, + down) takes in forward flight at
    /// `u` (the envelope's climb or descent rate, eqs. 6.5–6.6 as in 6.3.3); 0 for none.
    fn height_dist(&self, dz: f64, u: f64) -> f64 {
        if dz.abs() <= SAME_ALT_M {
            return 0.0;
        }
        let w = if dz < 0.0 { self.env.max_climb_m_s } else { self.env.max_descent_m_s };
        climb::plan(dz.abs(), u, w, self.env.max_vert_accel_m_s2).1
    }

    /// Flies `dist` straight at the current speed, changing the height by `dz` (NED) on the
    /// way (`segments::climb`): climbs at the start, descents at the end (stay high over
    /// obstacles). The caller has checked that the height change fits.
    fn cruise(&mut self, dist: f64, dz: f64) {
        let d_h = self.height_dist(dz, self.b.last().u_x);
        if d_h == 0.0 {
            straight::straight(&mut self.b, MoveKind::Straight, dist);
            return;
        }
        let (w, wd) = (if dz < 0.0 { self.env.max_climb_m_s } else { self.env.max_descent_m_s }, self.env.max_vert_accel_m_s2);
        if dz < 0.0 {
            climb::climb_along_track(&mut self.b, -dz, w, wd);
            straight::straight(&mut self.b, MoveKind::Straight, dist - d_h);
        } else {
            straight::straight(&mut self.b, MoveKind::Straight, dist - d_h);
            climb::climb_along_track(&mut self.b, -dz, w, wd);
        }
    }

    /// Whether the height change `dz` can be flown along a leg at speed `u` (collective margin
    /// of a climb; descents need less collective than level flight).
    fn height_in_flight_ok(&self, dz: f64, u: f64) -> bool {
        dz.abs() <= SAME_ALT_M || (u >= 2.0 && (dz > 0.0 || self.climb_keeps_margin(u, -dz)))
    }

    /// Marks a waypoint reached: within its acceptance radius (param2) when it has one, else at
    /// the last sample; the DO items after it with it.
    fn mark_waypoint(&mut self, leg: &Leg, leg_start: usize) {
        let last = self.b.samples.len() - 1;
        let i = if leg.accept_radius_m > 0.0 {
            (leg_start..=last).find(|&i| (self.b.samples[i].pos - leg.target).norm() <= leg.accept_radius_m).unwrap_or(last)
        } else {
            last
        };
        // The DO items behind a CONDITION_DISTANCE before this leg: where the leg first comes
        // within the distance of the waypoint (horizontal, as ArduPilot's `wp_distance`), at
        // the latest with the waypoint.
        if let Some((d, seqs)) = self.near_pending.take() {
            let t = leg.target;
            let near = (leg_start..=last).find(|&k| {
                let p = self.b.samples[k].pos;
                ((p.x - t.x).powi(2) + (p.y - t.y).powi(2)).sqrt() <= d
            });
            let k = near.unwrap_or(last).min(i);
            self.reached.extend(seqs.into_iter().map(|s| (s, k)));
        }
        self.reached.push((leg.seq, i));
        for s in std::mem::take(&mut self.deferred) {
            self.reached.push((s, i));
        }
    }

    /// The corner at the end of a leg as planned: curve after a straight of the leg.
    fn fly_corner(&mut self, leg: &Leg, next: Option<Leg>, dchi: f64, bank: f64, leg_start: usize) {
        if leg.pass_radius_m == 0.0 {
            // Through the point: reached there, the turn belongs to the next leg.
            self.mark_waypoint(leg, leg_start);
            self.b.item = next.map(|n| n.seq);
            curve::curve(&mut self.b, dchi, bank);
        } else {
            curve::curve(&mut self.b, dchi, bank);
            self.mark_waypoint(leg, leg_start);
        }
        self.flight = Flight::Moving;
        self.b.item = None;
    }

    /// Flies `leg` from the current state. With `next` (a following waypoint) the corner may be
    /// flown in flight (through the point or as a fly-by curve, param3); with
    /// `leg.through_m_s` (a maneuver follows) the leg passes the waypoint at speed, straight
    /// on; otherwise the leg ends in hover at the waypoint. Height changes are flown along the
    /// leg when they fit (class 7: no stop for an altitude change), else vertically in hover
    /// (climbs before the leg, descents at its end). In flight (after a maneuver) the leg is
    /// joined without a stop: a turn onto its track, the climb back at speed, and what does
    /// not fit before a waypoint that is passed in flight carried on past it.
    fn fly_leg(&mut self, leg: Leg, next: Option<Leg>) -> Result<(), CompileError> {
        if self.flight == Flight::Moving {
            // Onto the track to this waypoint, else (a set heading, a pirouette, a turn that
            // does not fit) from hover.
            let plain = leg.heading.is_none() && leg.pirouette.is_none();
            if !(plain && (self.on_track_to(leg.target) || self.join_turn(leg.seq, leg.target, leg.through_m_s.is_some()))) {
                self.stop();
            }
        }
        let a_max = self.env.max_accel_m_s2;
        let leg_start = self.b.samples.len();
        let cur = self.b.pos();
        let d = V3::new(leg.target.x - cur.x, leg.target.y - cur.y, 0.0);
        let dist = d.norm();
        let chi_leg = if dist > 1e-6 { d.y.atan2(d.x) } else { self.b.chi };
        let beta = leg.heading.map_or(0.0, |h| wrap_pi(chi_leg - h));
        let pir = leg.pirouette;
        let dz = leg.target.z - cur.z;
        // The height change along the leg if it fits at the leg's speed, else in hover. Not
        // with a held heading (sideslip β ≠ 0): the climb margins (`height_in_flight_ok`) are
        // those of forward flight, and a descent in sideslip at the β speed limit saturates
        // the nominal controls (ArduPilot's DO_CHANGE_SPEED autotest mission, p4 = 0: δlon 3.3).
        let u_plain = self.leg_speed(&leg, beta);
        let dz_fly = if self.flight == Flight::Hover {
            let fits = pir.is_none() && beta.abs() < 1e-6 && dist >= SAME_POINT_M && self.height_dist(dz, u_plain) + 2.0 * accel::plan(0.0, u_plain, a_max).1 <= dist;
            if fits && self.height_in_flight_ok(dz, u_plain) {
                dz
            } else {
                0.0
            }
        } else {
            0.0
        };
        if self.flight == Flight::Hover && dz_fly == 0.0 && dz < -SAME_ALT_M {
            vertical::vertical(&mut self.b, MoveKind::Vertical, dz, self.env.max_climb_m_s, self.env.max_vert_accel_m_s2, 0.0);
        }
        // From hover the leg passes its waypoint in flight unless a descent is left for hover
        // at its end, or there is no leg to fly.
        let through = leg.through_m_s.is_some() && !(self.flight == Flight::Hover && (dist < SAME_POINT_M || (dz_fly == 0.0 && dz > SAME_ALT_M)));
        self.b.item = Some(leg.seq);
        if self.flight == Flight::Hover {
            if dist >= SAME_POINT_M {
                let (u_max, beta_start) = match pir {
                    Some(p) => (leg.speed.min(self.env.max_side_speed_m_s).min(self.env.max_back_speed_m_s), beta + TAU * p.turns),
                    None => (u_plain, beta),
                };
                let psi_now = self.b.heading();
                let dpsi = wrap_pi(chi_leg - beta_start - psi_now);
                hover::hover_rotate(&mut self.b, dpsi, chi_leg);
                // Pin the unwrapped β to the planned value (the attitude is identical).
                self.b.chi = chi_leg;
                self.b.beta = chi_leg - (psi_now + dpsi);
                let pir_dist = |u: f64| pir.map_or(0.0, |p| u * straight::pirouette_duration(p.turns, p.r_max, self.env.hover_yaw_accel_rad_s2));
                let flyby = [true, false].into_iter().find_map(|exact| self.plan_flyby(&leg, next, beta, chi_leg, u_max, dist, 0.0, pir.is_some(), dz_fly, exact, false));
                match flyby {
                    Some((u_c, l1, dchi, bank)) => {
                        // A corner slower than the leg's speed (a height change on the next
                        // leg): cruise at the leg's speed and slow down for the corner, when
                        // that fits.
                        let u = if u_plain > u_c + 0.1 && pir.is_none() {
                            let need = accel::plan(0.0, u_plain, a_max).1 + accel::plan(u_plain, u_c, a_max).1 + self.height_dist(dz_fly, u_plain) + l1;
                            if need <= dist && self.height_in_flight_ok(dz_fly, u_plain) {
                                u_plain
                            } else {
                                u_c
                            }
                        } else {
                            u_c
                        };
                        let d_a = accel::change_speed(&mut self.b, u, 0.0, MoveKind::Accelerate);
                        let d_s = if u > u_c { accel::plan(u, u_c, a_max).1 } else { 0.0 };
                        self.cruise(dist - d_a - d_s - l1, dz_fly);
                        accel::change_speed(&mut self.b, u_c, 0.0, MoveKind::Decelerate);
                        self.fly_corner(&leg, next, dchi, bank, leg_start);
                        return Ok(());
                    }
                    None => {
                        // Largest speed whose acceleration, pirouette, height change and
                        // deceleration (none when the leg ends in flight) fit.
                        let speed_changes = if through { 1.0 } else { 2.0 };
                        let mut u = u_max;
                        loop {
                            let (_, d_a) = accel::plan(0.0, u, a_max);
                            if speed_changes * d_a + pir_dist(u) + self.height_dist(dz_fly, u) <= dist || u < 0.3 {
                                break;
                            }
                            u *= 0.97;
                        }
                        let (_, d_a) = accel::plan(0.0, u, a_max);
                        let free = (dist - speed_changes * d_a - pir_dist(u)).max(0.0);
                        self.b.item = Some(leg.seq);
                        accel::change_speed(&mut self.b, u, 0.0, MoveKind::Accelerate);
                        if let Some(p) = pir {
                            straight::straight(&mut self.b, MoveKind::Straight, 0.5 * free);
                            straight::pirouette(&mut self.b, p.turns, p.r_max, self.env.hover_yaw_accel_rad_s2);
                            self.mark(p.seq);
                            straight::straight(&mut self.b, MoveKind::Straight, 0.5 * free);
                        } else {
                            self.cruise(free, dz_fly);
                        }
                        if through {
                            return Ok(self.pass_in_flight(&leg, leg_start));
                        }
                        accel::change_speed(&mut self.b, 0.0, 0.0, MoveKind::Decelerate);
                    }
                }
            }
        } else {
            // Moving along this leg after a corner flown in flight, a maneuver or a waypoint
            // flown over: remaining distance along the track, the height change on the way if
            // it fits.
            let e = V3::new(self.b.chi.cos(), self.b.chi.sin(), 0.0);
            let rem = d.dot(&e);
            let u0 = self.b.last().u_x;
            let u_leg = self.leg_speed(&leg, beta);
            // The corner in flight at the leg's speed, the current one, or slower (a height
            // change on the next leg may need it); else to a stop at the point.
            // Also the speeds between the current one and the leg's (accelerate after a slow
            // turn through the point, then a fly-by faster than it), the fastest first.
            let mut candidates = vec![u_leg, u0];
            let mut v = u0.max(u_leg) * 0.85;
            while v >= 2.0 {
                candidates.push(v);
                v *= 0.85;
            }
            candidates.sort_by(|a, b| b.total_cmp(a));
            // (cruise speed, its speed change, corner speed, its speed change, height, corner)
            let mut plan = None;
            // A fly-by passing at param3 first (`exact`), else one passing closer; last (after
            // a maneuver whose climb back does not fit before the corner) one that carries the
            // rest of the climb round the corner onto the next leg.
            if next.is_some() {
                'search: for (exact, carry) in [(true, false), (false, false), (false, true)] {
                    for &u_c in &candidates {
                        for u in [u_leg.max(u_c), u_c] {
                            let d_c = if (u - u0).abs() < 1e-9 { 0.0 } else { accel::plan(u0, u, a_max).1 };
                            let d_s = if (u - u_c).abs() < 1e-9 { 0.0 } else { accel::plan(u, u_c, a_max).1 };
                            let dz_fly = if carry {
                                self.height_that_fits(dz, u, rem - d_c - d_s)
                            } else if dz.abs() > SAME_ALT_M && self.height_in_flight_ok(dz, u) {
                                dz
                            } else {
                                0.0
                            };
                            // plan_flyby counts the height change at the corner speed; it is flown at u.
                            let avail = rem - d_c - d_s - self.height_dist(dz_fly, u) + self.height_dist(dz_fly, u_c);
                            if let Some(f) = self.plan_flyby(&leg, next, beta, self.b.chi, u_c, avail, u_c, false, dz_fly, exact, carry) {
                                plan = Some((u, d_c, u_c, d_s, dz_fly, Some(f)));
                                break 'search;
                            }
                        }
                    }
                }
            }
            let no_stop_before = accel::plan(u0, 0.0, a_max).1 > rem + SAME_POINT_M;
            if plan.is_none() && (leg.through_m_s.is_some() || (no_stop_before && next.is_some_and(|n| n.heading.is_none() && n.pirouette.is_none()))) {
                // Passed in flight, straight on: a maneuver follows (its speed gain goes on from
                // here), or a leg whose corner does not fit where a stop does not fit either (a
                // maneuver's exit too close to it: flown over instead of past and back; the next
                // leg turns onto its track after the waypoint).
                self.b.item = Some(leg.seq);
                self.over_waypoint(&leg, rem, dz);
                return Ok(self.pass_in_flight(&leg, leg_start));
            }
            if plan.is_none() && no_stop_before {
                // A stop the waypoint is too close for (the plan needs one there): to a stop,
                // then back to it from hover.
                self.stop();
                return self.fly_leg(leg, next);
            }
            let (u, d_c, u_c, d_s, dz_fly, flyby) = plan.unwrap_or_else(|| {
                // At the leg's speed where its speed change and the stop fit (slower than a
                // maneuver's exit: more of the climb back fits), the height change on the way as
                // far as it fits, the rest in hover at the point.
                let (_, d_c) = accel::plan(u0, u_leg, a_max);
                let u = if d_c + accel::plan(u_leg, 0.0, a_max).1 <= rem { u_leg } else { u0 };
                let d_c = if u == u0 { 0.0 } else { d_c };
                let dz_fly = self.height_changing_speed(dz, u, rem - accel::plan(u, 0.0, a_max).1);
                (u, d_c, u, 0.0, dz_fly, None)
            });
            self.b.item = Some(leg.seq);
            if flyby.is_none() {
                // To the stop: the speed change (with the climb during it), then the slow-down,
                // with the rest of a climb back during it and, where the slow-down is the
                // shorter, at its end in hover (one segment, no hover rotation or restart).
                let (_, d_d) = accel::plan(u, 0.0, a_max);
                self.fly_changing_speed(u, dz_fly, rem - d_d);
                let dh_rest = self.b.pos().z - leg.target.z;
                if dh_rest > SAME_ALT_M && self.climb_changing_speed_keeps_margin(u, 0.0, dh_rest) {
                    climb::climb_changing_speed(&mut self.b, dh_rest, 0.0, self.env.max_climb_m_s, self.env.max_vert_accel_m_s2);
                } else {
                    accel::change_speed(&mut self.b, 0.0, 0.0, MoveKind::Decelerate);
                }
            } else {
                accel::change_speed(&mut self.b, u, 0.0, MoveKind::Accelerate);
            }
            match flyby {
                Some((_, l1, dchi, bank)) => {
                    self.cruise(rem - d_c - d_s - l1, dz_fly);
                    accel::change_speed(&mut self.b, u_c, 0.0, MoveKind::Decelerate);
                    self.fly_corner(&leg, next, dchi, bank, leg_start);
                    return Ok(());
                }
                None => {}
            }
        }
        self.flight = Flight::Hover;
        self.b.item = Some(leg.seq);
        let now = self.b.pos();
        let dz_left = leg.target.z - now.z;
        if dz_left.abs() > SAME_ALT_M {
            let w = if dz_left > 0.0 { self.env.max_descent_m_s } else { self.env.max_climb_m_s };
            vertical::vertical(&mut self.b, MoveKind::Vertical, dz_left, w, self.env.max_vert_accel_m_s2, 0.0);
        }
        if leg.hold_s > 0.0 {
            hover::hover(&mut self.b, leg.hold_s);
        }
        self.mark_waypoint(&leg, leg_start);
        self.b.item = None;
        Ok(())
    }

    /// The rest of a leg flown in flight over its waypoint, straight on (`rem` m along the
    /// track, height change `dz`): the speed the waypoint is passed at and the height change on
    /// the way. Before a maneuver: the fastest of the current speed (a maneuver's exit speed
    /// feeds the next one, whose speed gain after the waypoint changes it) and slower ones down
    /// to the leg's at which the whole climb back fits (slower, it takes less track); else the
    /// leg's speed, as near as the speed change reaches within `rem`. Where the whole height
    /// change fits at none, the speed that flies the most of it, and the rest is carried on
    /// past the waypoint: into the maneuver that follows (whose floor check counts it) or onto
    /// the next leg.
    fn over_waypoint(&mut self, leg: &Leg, rem: f64, dz: f64) {
        let a_max = self.env.max_accel_m_s2;
        let u0 = self.b.last().u_x;
        let u_leg = self.leg_speed(leg, 0.0);
        let reach = |u: f64| if (u - u0).abs() < 1e-9 { 0.0 } else { accel::plan(u0, u, a_max).1 };
        // The speed nearest `u` (from the current one) that the speed change reaches in `rem`.
        let reachable = |u: f64| {
            if reach(u) <= rem {
                return u;
            }
            let (mut ok, mut far) = (u0, u);
            for _ in 0..30 {
                let mid = 0.5 * (ok + far);
                if reach(mid) <= rem {
                    ok = mid;
                } else {
                    far = mid;
                }
            }
            ok
        };
        let mut speeds = Vec::new();
        if leg.through_m_s.is_some() {
            let mut v = u0;
            while v > u_leg {
                speeds.push(v);
                v *= 0.85;
            }
        }
        speeds.push(reachable(u_leg));
        let mut best: Option<(f64, f64)> = None;
        for u in speeds {
            let dz_fly = self.height_changing_speed(dz, u, rem);
            if best.is_none_or(|(_, b)| dz_fly.abs() > b.abs()) {
                best = Some((u, dz_fly));
            }
            if (dz_fly - dz).abs() < 1e-9 {
                break;
            }
        }
        let (u, dz_fly) = best.unwrap_or((u0, 0.0));
        self.fly_changing_speed(u, dz_fly, rem);
    }

    /// The height change of `dz` (NED) that fits in flight within `room_m` of track while the
    /// speed changes from the current one to `u`: a climb during the speed change and after it
    /// ([`climb::climb_changing_speed`]: slowing down, the climb back after a maneuver starts at
    /// once), a descent after it at `u` ([`Self::height_that_fits`]); all of it, else the part
    /// that fits, else none.
    fn height_changing_speed(&self, dz: f64, u: f64, room_m: f64) -> f64 {
        let a_max = self.env.max_accel_m_s2;
        let u0 = self.b.last().u_x;
        let d_c = if (u - u0).abs() < 1e-9 { 0.0 } else { accel::plan(u0, u, a_max).1 };
        if dz >= -SAME_ALT_M {
            return self.height_that_fits(dz, u, room_m - d_c);
        }
        let (w, wd) = (self.env.max_climb_m_s, self.env.max_vert_accel_m_s2);
        if u < 2.0 || room_m <= 0.0 {
            return 0.0;
        }
        let mut dh = -dz;
        // The synthesised profile is quantised to whole samples: shrink until it fits.
        while dh > SAME_ALT_M && climb::plan_changing_speed(dh, u0, u, w, wd, a_max).1 > room_m {
            dh *= 0.98;
        }
        if dh > SAME_ALT_M && self.climb_changing_speed_keeps_margin(u0, u, dh) {
            -dh
        } else {
            0.0
        }
    }

    /// Flies `dist` m straight on while the speed changes from the current one to `u` and the
    /// height by `dz` (NED; the caller has checked that it fits: [`Self::height_changing_speed`]):
    /// a climb during the speed change, a descent at the end.
    fn fly_changing_speed(&mut self, u: f64, dz: f64, dist: f64) {
        if dz < -SAME_ALT_M {
            let d = climb::climb_changing_speed(&mut self.b, -dz, u, self.env.max_climb_m_s, self.env.max_vert_accel_m_s2);
            straight::straight(&mut self.b, MoveKind::Straight, (dist - d).max(0.0));
        } else {
            let d_c = accel::change_speed(&mut self.b, u, 0.0, MoveKind::Accelerate);
            self.cruise((dist - d_c).max(0.0), dz);
        }
    }

    /// A leg that ends in flight at its waypoint: reached there, moving on along the track.
    fn pass_in_flight(&mut self, leg: &Leg, leg_start: usize) {
        self.flight = Flight::Moving;
        self.mark_waypoint(leg, leg_start);
        self.b.item = None;
    }

    /// Horizontal positions of a curve by `dchi` from track `chi` at `u`, started at the origin.
    fn curve_path(&self, chi: f64, u: f64, dchi: f64) -> Vec<V3> {
        self.curve_path_bank(chi, u, dchi, self.corner_bank(u))
    }

    fn curve_path_bank(&self, chi: f64, u: f64, dchi: f64, bank: f64) -> Vec<V3> {
        let mut s = Builder::path_only(self.b.params, self.env, V3::zeros(), chi, MoveKind::Straight);
        s.samples[0].vel = V3::new(chi.cos(), chi.sin(), 0.0) * u;
        s.samples[0].u_x = u;
        curve::curve(&mut s, dchi, bank);
        s.samples.iter().map(|x| V3::new(x.pos.x, x.pos.y, 0.0)).collect()
    }

    /// Closest horizontal distance [m] of a curve by `dchi` from track `chi` at `u` and `bank`,
    /// started `l1` before the corner, to the corner (the fly-by's pass distance).
    fn curve_pass_distance(&self, chi: f64, u: f64, dchi: f64, l1: f64, bank: f64) -> f64 {
        let corner = V3::new(chi.cos(), chi.sin(), 0.0) * l1;
        self.curve_path_bank(chi, u, dchi, bank).iter().map(|p| (p - corner).norm()).fold(f64::INFINITY, f64::min)
    }

    /// Fly-by curve (param3 > 0) by `dchi0` from track `chi` at `u`, tangent to both legs
    /// (unit vectors `e1`, `e2`): (L1, L2, bank). It passes the point at param3 (MAVLink: the
    /// radius to pass by the waypoint): banked less than the corner bank where that one would
    /// turn tighter and pass closer; None if even the corner bank passes farther than param3.
    fn flyby_curve(&self, chi: f64, u: f64, dchi0: f64, e1: V3, e2: V3, pass_m: f64) -> Option<(f64, f64, f64)> {
        let det = e1.x * e2.y - e1.y * e2.x;
        if det.abs() < 1e-9 {
            return None;
        }
        let tangent = |bank: f64| {
            let disp = self.curve_displacement_bank(chi, u, dchi0, bank);
            // L1 e1 + L2 e2 = disp (the curve starts L1 before the corner and ends L2 after).
            ((disp.x * e2.y - disp.y * e2.x) / det, (e1.x * disp.y - e1.y * disp.x) / det)
        };
        let pass = |bank: f64| self.curve_pass_distance(chi, u, dchi0, tangent(bank).0, bank);
        let bank_max = self.corner_bank(u);
        if pass(bank_max) > pass_m {
            return None;
        }
        // The pass distance falls as the bank grows: bisect for the bank passing at param3.
        let (mut lo, mut hi) = (0.02f64.min(bank_max), bank_max);
        if pass(lo) <= pass_m {
            hi = lo;
        } else {
            for _ in 0..10 {
                let mid = 0.5 * (lo + hi);
                if pass(mid) > pass_m {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        }
        let (l1, l2) = tangent(hi);
        Some((l1, l2, hi))
    }

    /// Farthest horizontal distance [m] of a turn started at a corner (track `chi`, speed `u`,
    /// by `dchi`) from the line of the next leg (direction `e2` through the corner): how far a
    /// turn through the point swings out.
    fn curve_excursion(&self, chi: f64, u: f64, dchi: f64, e2: V3) -> f64 {
        self.curve_path(chi, u, dchi).iter().map(|p| (p.x * e2.y - p.y * e2.x).abs()).fold(0.0, f64::max)
    }

    /// Corner in flight at the end of `leg` towards `next`: (speed, lead distance L1, Δχ) if
    /// the curve fits both legs with the room for the height changes and the deceleration on
    /// the next leg. Through the point (param3 = 0): L1 = 0, Δχ such that the track after the
    /// curve points at the next waypoint (the curve overshoots the corner on its outside).
    /// Fly-by (param3 > 0): the curve tangent to both legs, slower where it would pass the point
    /// farther than param3.
    #[allow(clippy::too_many_arguments)]
    fn plan_flyby(&self, leg: &Leg, next: Option<Leg>, beta: f64, chi: f64, u_max: f64, avail: f64, u_entry: f64, pirouette: bool, dz_leg: f64, exact: bool, carry: bool) -> Option<(f64, f64, f64, f64)> {
        let next = next?;
        // The leg's height change must be flown on the way (else it ends in hover at the point),
        // unless `carry`: the rest of a climb back after a maneuver goes on along the next leg.
        let dz_unflown = leg.target.z - self.b.pos().z - dz_leg;
        if leg.hold_s > 0.0 || pirouette || beta.abs() > 1e-6 || next.heading.is_some() || (dz_unflown.abs() > SAME_ALT_M && !carry) {
            return None;
        }
        let d2 = V3::new(next.target.x - leg.target.x, next.target.y - leg.target.y, 0.0);
        let len2 = d2.norm();
        if len2 < SAME_POINT_M {
            return None;
        }
        let dz_next = next.target.z - leg.target.z;
        let chi2 = d2.y.atan2(d2.x);
        let dchi0 = wrap_pi(chi2 - chi);
        if dchi0.abs() > MAX_FLYBY_RAD {
            return None;
        }
        let e1 = V3::new(chi.cos(), chi.sin(), 0.0);
        let e2 = d2 / len2;
        let mut u = u_max.min(next.speed.min(self.env.speed_limit_m_s(0.0)));
        if u_entry > 0.0 {
            u = u_entry;
        }
        let a_max = self.env.max_accel_m_s2;
        while u >= 2.0 {
            let d_a = if u_entry > 0.0 { 0.0 } else { accel::plan(0.0, u, a_max).1 };
            let d_d = accel::plan(u, 0.0, a_max).1;
            let room_next = self.height_dist(dz_next, u) + d_d;
            let height_ok = self.height_in_flight_ok(dz_next, u);
            let bank0 = self.corner_bank(u);
            let fits = if dchi0.abs() < 0.01 {
                Some((0.0, dchi0, bank0))
            } else if leg.pass_radius_m == 0.0 {
                // Δχ by fixed point: the curve displaces the start of the next track.
                let mut dchi = dchi0;
                for _ in 0..12 {
                    let p1 = leg.target + self.curve_displacement(chi, u, dchi);
                    dchi = wrap_pi((next.target.y - p1.y).atan2(next.target.x - p1.x) - chi);
                }
                let p1 = leg.target + self.curve_displacement(chi, u, dchi);
                let ex = V3::new((chi + dchi).cos(), (chi + dchi).sin(), 0.0);
                let dn = V3::new(next.target.x - p1.x, next.target.y - p1.y, 0.0);
                let (along, lateral) = (dn.dot(&ex), (dn - ex * dn.dot(&ex)).norm());
                let swing_ok = self.curve_excursion(chi, u, dchi, e2) <= THROUGH_SWING_M;
                (dchi.abs() <= MAX_FLYBY_RAD && lateral < 0.25 * SAME_POINT_M && along >= room_next && swing_ok).then_some((0.0, dchi, bank0))
            } else {
                let room = |l1: f64, l2: f64| l1 >= 0.0 && l2 >= 0.0 && l2 + room_next <= len2 && d_a + l1 + self.height_dist(dz_leg, u) <= avail;
                match self.flyby_curve(chi, u, dchi0, e1, e2, leg.pass_radius_m) {
                    Some((l1, l2, bank)) if room(l1, l2) => Some((l1, dchi0, bank)),
                    // The gentler curve does not fit the legs: unless `exact`, the corner
                    // bank's (closer to the point; the callers try `exact` first).
                    Some(_) if exact => None,
                    Some(_) => {
                        let disp = self.curve_displacement(chi, u, dchi0);
                        let det = e1.x * e2.y - e1.y * e2.x;
                        let (l1, l2) = ((disp.x * e2.y - disp.y * e2.x) / det, (e1.x * disp.y - e1.y * disp.x) / det);
                        room(l1, l2).then_some((l1, dchi0, bank0))
                    }
                    None => None,
                }
            };
            if let Some((l1, dchi, bank)) = fits {
                if height_ok && d_a + l1 + self.height_dist(dz_leg, u) <= avail {
                    return Some((u, l1, dchi, bank));
                }
            }
            if u_entry > 0.0 {
                return None;
            }
            u *= 0.85;
        }
        None
    }

    // ---------------------------------------------------------------- other items

    fn change_speed(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let v = Self::finite_param(it, 1)?;
        if v == -1.0 || v == -2.0 {
            // MAVLink: −1 (and −2) mean "no change".
        } else if v <= 0.0 {
            return Err(err(it.seq, Rule::InvalidParam(2), format!("speed {v} m/s must be > 0")));
        } else if v > self.env.max_fwd_speed_m_s {
            return Err(err(it.seq, Rule::SpeedOverEnvelope, format!("{v} m/s > {} m/s", self.env.max_fwd_speed_m_s)));
        } else if v > self.cruise_speed_limit_m_s() {
            // The legs are level: above this speed the collective leaves its margin.
            return Err(err(
                it.seq,
                Rule::ControlLimit,
                format!(
                    "level flight at {v} m/s needs δcol beyond ±{COL_MARGIN}: the cruise limit is {:.1} m/s (steady level flight {:.1} m/s)",
                    self.cruise_speed_limit_m_s(),
                    self.level_speed_limit_m_s()
                ),
            ));
        } else {
            self.cruise = v;
        }
        self.mark_do(it.seq);
        Ok(())
    }

    /// A DO item counts as reached with the waypoint before it (its leg is flown once the next
    /// waypoint is known).
    fn mark_do(&mut self, seq: u16) {
        if let Some((_, seqs)) = self.near_open.as_mut() {
            seqs.push(seq);
        } else if self.pending.is_some() {
            self.deferred.push(seq);
        } else {
            self.mark(seq);
        }
    }

    /// DO_SET_HOME as a mission item: param1 = 1 the point where the previous item leaves the
    /// helicopter, else the item's position. It moves the point a later NAV_RETURN_TO_LAUNCH of
    /// this mission returns to (ArduPilot: home itself moves).
    fn set_home(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let p1 = Self::finite_param(it, 0)?;
        let here = self.pending.map_or(self.b.pos(), |p| p.target);
        let home = if p1 == 1.0 {
            here
        } else {
            let (xy, _) = Self::optional_xy(it)?;
            let (x, y) = xy.ok_or_else(|| err(it.seq, Rule::InvalidParam(5), "param1 = 0 needs a position (latitude/longitude)"))?;
            V3::new(x, y, here.z)
        };
        // Only the range matters for a home (its height is the ground's).
        self.check_point(it.seq, V3::new(home.x, home.y, self.ground_z - self.env.floor_agl_m))?;
        self.home = home;
        self.mark_do(it.seq);
        Ok(())
    }

    /// DO_SET_ROI_LOCATION / DO_SET_ROI (p1 = MAV_ROI_LOCATION 3, or MAV_ROI_NONE 0) /
    /// DO_SET_ROI_NONE: the nose on the point from this item on (`roi`).
    fn set_roi(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let mode = if it.command == cmd::DO_SET_ROI { Self::finite_param(it, 0)? } else { 3.0 };
        let point = match (it.command, mode) {
            (cmd::DO_SET_ROI_NONE, _) | (cmd::DO_SET_ROI, 0.0) => None,
            (_, 3.0) => {
                let (xy, _) = Self::optional_xy(it)?;
                let (x, y) = xy.ok_or_else(|| err(it.seq, Rule::InvalidParam(5), "a region of interest needs a position"))?;
                Some(V3::new(x, y, 0.0))
            }
            (_, m) => return Err(err(it.seq, Rule::InvalidParam(1), format!("ROI mode {m} not supported (0 none, 3 location)"))),
        };
        self.rois.push((it.seq, point));
        self.mark_do(it.seq);
        Ok(())
    }

    /// CONDITION_DISTANCE (ArduPilot Copter): the DO items after it, up to the next NAV item,
    /// act once the helicopter is within param1 m of the next waypoint; the condition is
    /// reached there too. The path is not changed. Before a NAV item other than a waypoint
    /// (loiter, land, RTL, delay, maneuver) the DO items act where the previous item ends
    /// (akro: its distance is counted to NAV_WAYPOINT / NAV_SPLINE_WAYPOINT only).
    fn condition_distance(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let d = Self::finite_param(it, 0)?;
        if !(0.0..=10_000.0).contains(&d) {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("distance {d} m not in [0, 10000]")));
        }
        // A second condition before the first one's waypoint: the earlier one is met first.
        if let Some((_, seqs)) = self.near_open.take() {
            for s in seqs {
                self.mark_do(s);
            }
        }
        self.near_open = Some((d, vec![it.seq]));
        Ok(())
    }

    /// NAV_DELAY / CONDITION_DELAY: hover for param1 seconds where the previous item ends.
    /// ArduPilot's NAV_DELAY hovers the same way; its CONDITION_DELAY only delays the DO items
    /// after it while the flight goes on (akro hovers: the DO items it knows act at waypoints).
    fn delay(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let t = Self::finite_param(it, 0)?;
        if it.command == cmd::NAV_DELAY && t == -1.0 {
            return Err(err(it.seq, Rule::InvalidParam(1), "a delay until a time of day (param1 = -1) is not supported: give seconds"));
        }
        if !(0.0..=3600.0).contains(&t) {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("delay {t} s not in [0, 3600]")));
        }
        self.flush()?;
        self.stop();
        self.hover_item(it.seq, t);
        Ok(())
    }

    /// Flies to the point of a hover item (x/y and z: here where not given) and stops there;
    /// the item is not reached yet.
    fn fly_to_item_point(&mut self, seq: u16, xy: Option<(f64, f64)>, z: Option<f64>) -> Result<(), CompileError> {
        let cur = self.b.pos();
        let target = V3::new(xy.map_or(cur.x, |p| p.0), xy.map_or(cur.y, |p| p.1), z.unwrap_or(cur.z));
        self.check_point(seq, target)?;
        if ((target.x - cur.x).powi(2) + (target.y - cur.y).powi(2)).sqrt() >= SAME_POINT_M || (target.z - cur.z).abs() > SAME_ALT_M {
            self.fly_leg(Leg::to(seq, target, self.cruise), None)?;
            self.reached.pop();
        }
        Ok(())
    }

    /// Hovers `t_s` as item `seq`, reached at the end.
    fn hover_item(&mut self, seq: u16, t_s: f64) {
        self.b.item = Some(seq);
        hover::hover(&mut self.b, t_s);
        self.mark(seq);
        self.b.item = None;
    }

    /// NAV_LOITER_UNLIM: to the point (NaN = where the previous item ends) and hover there; the
    /// last flown item (the flight order ends at it), never reached, as in ArduPilot (which also
    /// ignores its radius on a copter). The trajectory ends hovering there.
    fn loiter_unlim(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let (xy, z) = Self::optional_xy(it)?;
        self.flush()?;
        self.stop();
        self.fly_to_item_point(it.seq, xy, z)?;
        self.b.item = Some(it.seq);
        hover::hover(&mut self.b, 2.0);
        self.b.item = None;
        Ok(())
    }

    fn takeoff(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        let z = it.pos_ned_m[2];
        if !z.is_finite() {
            return Err(err(it.seq, Rule::InvalidParam(7), format!("altitude is {z}")));
        }
        self.flush()?;
        self.regular_only(it.seq, "takeoff")?;
        self.stop();
        let cur = self.b.pos();
        // Below the helicopter's minimum height the takeoff climbs to the minimum (client
        // defaults such as MAVSDK's 2.5 m are below it); the caller says so to the operator.
        let z = z.min(self.ground_z - self.env.floor_agl_m);
        if self.flight != Flight::Ground && z >= cur.z - SAME_ALT_M {
            // In the air at or above the takeoff altitude: the takeoff is already done (ArduPilot
            // Copter completes it at once; it never descends for a takeoff).
            self.mark(it.seq);
            return Ok(());
        }
        let target = V3::new(cur.x, cur.y, z);
        self.check_point(it.seq, target)?;
        self.b.item = Some(it.seq);
        let dz = z - cur.z;
        if dz.abs() > 1e-3 {
            let (kind, w) = if dz < 0.0 { (MoveKind::Takeoff, self.env.max_climb_m_s) } else { (MoveKind::Vertical, self.env.max_descent_m_s) };
            vertical::vertical(&mut self.b, kind, dz, w, self.env.max_vert_accel_m_s2, 0.0);
        }
        self.flight = Flight::Hover;
        self.mark(it.seq);
        self.b.item = None;
        Ok(())
    }

    fn loiter_time(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let t = Self::finite_param(it, 0)?;
        if t < 0.0 {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("loiter time {t} s < 0")));
        }
        let hdg = it.params[3] as f64;
        if hdg.is_infinite() {
            return Err(err(it.seq, Rule::InvalidParam(4), "heading is infinite"));
        }
        let (xy, z) = Self::optional_xy(it)?;
        self.flush()?;
        self.stop();
        self.fly_to_item_point(it.seq, xy, z)?;
        self.hover_here(it.seq, hdg, t);
        Ok(())
    }

    /// Item `seq` in hover here: turn to `hdg_deg` (if finite), hover `t_s`, reached.
    fn hover_here(&mut self, seq: u16, hdg_deg: f64, t_s: f64) {
        self.b.item = Some(seq);
        if hdg_deg.is_finite() {
            let dpsi = wrap_pi(hdg_deg.to_radians() - self.b.heading());
            let chi_end = self.b.chi + dpsi;
            hover::hover_rotate(&mut self.b, dpsi, chi_end);
        }
        self.hover_item(seq, t_s);
    }

    fn loiter_turns(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let turns = Self::finite_param(it, 0)?;
        if turns <= 0.0 || turns > 100.0 {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("turns {turns} not in (0, 100]")));
        }
        let m = Self::finite_param(it, 1)?;
        let mode = [CircleMode::NoseForward, CircleMode::NoseIn, CircleMode::TailIn, CircleMode::ConstHeading]
            .into_iter()
            .zip([0.0, 1.0, 2.0, 3.0])
            .find(|(_, v)| *v == m)
            .map(|(c, _)| c)
            .ok_or_else(|| err(it.seq, Rule::InvalidParam(2), format!("heading mode {m} not in 0..3")))?;
        let radius = Self::finite_param(it, 2)?;
        if radius.abs() < 2.0 || radius.abs() > 500.0 {
            return Err(err(it.seq, Rule::InvalidParam(3), format!("radius |{radius}| m not in [2, 500]")));
        }
        let (xy, z) = Self::optional_xy(it)?;
        self.flush()?;
        self.stop();
        let cur = self.b.pos();
        let center = V3::new(xy.map_or(cur.x, |p| p.0), xy.map_or(cur.y, |p| p.1), z.unwrap_or(cur.z));
        let r = radius.abs();
        let dir = radius.signum();
        let rel = V3::new(cur.x - center.x, cur.y - center.y, 0.0);
        let out = if rel.norm() > 0.1 { rel / rel.norm() } else { V3::new(self.b.heading().cos(), self.b.heading().sin(), 0.0) };
        let entry = center + out * r;
        for k in 0..8 {
            let a = k as f64 * PI / 4.0;
            self.check_point(it.seq, center + V3::new(a.cos(), a.sin(), 0.0) * r)?;
        }
        // Speed: cruise, the envelope for the sideslip, the bank limit (eq. 6.16) and the yaw
        // rate u/r.
        // 0.5 % below the sideways limit: the circle's construction overshoots its speed by up
        // to ≈ 0.4 % (entry blend), which the final envelope check refuses (found by the
        // property test: NAV_LOITER_TURNS nose-in, r 21.5 m, cruise 20 m/s).
        let side_ok = 0.995 * self.env.max_side_speed_m_s;
        let u_env = match mode {
            CircleMode::NoseForward => self.env.max_fwd_speed_m_s,
            CircleMode::NoseIn | CircleMode::TailIn => side_ok,
            CircleMode::ConstHeading => side_ok.min(self.env.max_back_speed_m_s),
        };
        let u_bank = (r * akro_params::G_M_S2 * (0.75 * self.env.max_bank_rad).tan()).sqrt();
        let u_rate = if mode == CircleMode::ConstHeading { f64::INFINITY } else { r * self.env.max_rate_rad_s * 0.5 };
        let u = self.cruise.min(u_env).min(u_bank).min(u_rate);
        if (entry - cur).norm() >= SAME_POINT_M {
            self.fly_leg(Leg::to(it.seq, entry, self.cruise), None)?;
            self.reached.pop();
        }
        self.b.item = Some(it.seq);
        let chi_entry = curve::circle_track(center, self.b.pos(), dir);
        if let Some(beta) = mode.beta(dir) {
            let dpsi = wrap_pi(chi_entry - beta - self.b.heading());
            hover::hover_rotate(&mut self.b, dpsi, chi_entry);
        } else {
            hover::hover_rotate(&mut self.b, 0.0, chi_entry);
        }
        circle(&mut self.b, center, dir, TAU * turns, u, mode);
        self.flight = Flight::Hover;
        self.mark(it.seq);
        self.b.item = None;
        Ok(())
    }

    fn descend_to_ground(&mut self, seq: u16) {
        let cur = self.b.pos();
        self.b.item = Some(seq);
        vertical::land(&mut self.b, (self.ground_z - cur.z).max(0.0), 2.0);
        self.flight = Flight::Ground;
        self.mark(seq);
        self.b.item = None;
    }

    fn land(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let (xy, _) = Self::optional_xy(it)?;
        self.flush()?;
        self.regular_only(it.seq, "landing")?;
        self.stop();
        if let Some((x, y)) = xy {
            let cur = self.b.pos();
            let target = V3::new(x, y, cur.z);
            // Landing where it is needs no check (it may hover below the floor, e.g. after a
            // takeoff to the floor); a move to the landing point does.
            if ((x - cur.x).powi(2) + (y - cur.y).powi(2)).sqrt() >= SAME_POINT_M {
                self.check_point(it.seq, target)?;
                self.fly_leg(Leg::to(it.seq, target, self.cruise), None)?;
                self.reached.pop();
            }
        }
        self.descend_to_ground(it.seq);
        Ok(())
    }

    fn rtl(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        self.flush()?;
        self.regular_only(it.seq, "return to launch")?;
        self.stop();
        let cur = self.b.pos();
        // The nearest of home and the rally points (ArduPilot), at the current altitude.
        let d = |ne: [f64; 2]| (ne[0] - cur.x).hypot(ne[1] - cur.y);
        let ne = self.env.rally_ne_m.iter().fold([self.home.x, self.home.y], |best, &r| if d(r) < d(best) { r } else { best });
        let target = V3::new(ne[0], ne[1], cur.z);
        if ((target.x - cur.x).powi(2) + (target.y - cur.y).powi(2)).sqrt() >= SAME_POINT_M {
            self.fly_leg(Leg::to(it.seq, target, self.cruise), None)?;
            self.reached.pop();
        }
        self.descend_to_ground(it.seq);
        Ok(())
    }

    fn condition_yaw(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let angle = Self::finite_param(it, 0)?;
        let rate = Self::finite_param(it, 1)?;
        let dir = Self::finite_param(it, 2)?;
        let rel = Self::finite_param(it, 3)?;
        if rate < 0.0 {
            return Err(err(it.seq, Rule::InvalidParam(2), format!("rate {rate} deg/s < 0")));
        }
        if rate.to_radians() > self.env.max_rate_rad_s {
            return Err(err(it.seq, Rule::RateLimit, format!("{rate} deg/s > {:.0} deg/s", self.env.max_rate_rad_s.to_degrees())));
        }
        if !(-1.0..=1.0).contains(&dir) {
            return Err(err(it.seq, Rule::InvalidParam(3), format!("direction {dir} not in -1..1")));
        }
        if rel != 0.0 && rel != 1.0 {
            return Err(err(it.seq, Rule::InvalidParam(4), format!("relative flag {rel} not 0/1")));
        }
        if rel == 0.0 && !(0.0..=360.0).contains(&angle) {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("heading {angle} deg not in 0..360")));
        }
        self.flush()?;
        self.stop();
        let psi = self.b.heading();
        let a = angle.to_radians();
        let dpsi = if rel == 1.0 {
            if dir < 0.0 { -a } else { a }
        } else {
            let d = wrap_pi(a - psi);
            if dir > 0.0 && d < 0.0 {
                d + TAU
            } else if dir < 0.0 && d > 0.0 {
                d - TAU
            } else {
                d
            }
        };
        self.b.item = Some(it.seq);
        let r_max = if rate > 0.0 { rate.to_radians() } else { self.env.hover_yaw_rate_rad_s };
        let chi_end = self.b.chi + dpsi;
        hover::hover_rotate_rate(&mut self.b, dpsi, chi_end, r_max);
        self.mark(it.seq);
        self.b.item = None;
        Ok(())
    }

    fn pirouette_item(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        let turns = Self::finite_param(it, 0)?;
        let rate = Self::finite_param(it, 1)?;
        if turns == 0.0 || turns.abs() > 10.0 || ((turns * 2.0).round() - turns * 2.0).abs() > 1e-6 {
            return Err(err(it.seq, Rule::InvalidParam(1), format!("turns {turns}: a non-zero multiple of 0.5, |turns| ≤ 10")));
        }
        let r_max = if rate == 0.0 { self.env.hover_yaw_rate_rad_s } else { rate.to_radians() };
        if r_max <= 0.0 {
            return Err(err(it.seq, Rule::InvalidParam(2), format!("rate {rate} deg/s ≤ 0")));
        }
        if r_max > self.env.max_rate_rad_s {
            return Err(err(it.seq, Rule::RateLimit, format!("{rate} deg/s > {:.0} deg/s", self.env.max_rate_rad_s.to_degrees())));
        }
        self.flush()?;
        self.stop();
        self.pirouette = Some(Pirouette { seq: it.seq, turns, r_max });
        Ok(())
    }

    fn aerobatic(&mut self, it: &MissionItem) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        // A maneuver entered from forward flight after a plain leg: the leg passes its waypoint
        // at speed, straight on, and the maneuver gains its entry speed from there (shows in
        // line, issue 16: the thesis's aileron roll took its speed from the hammerhead before
        // it, 8.3.4) instead of stopping at the waypoint and gaining it from hover. The leg
        // then carries into the maneuver what it could not climb back of an earlier maneuver's
        // loss; where that puts the maneuver below its floor margin, the leg ends at a stop
        // instead, the rest climbed in hover (the height does not allow the join).
        let plain = |p: &Leg| p.hold_s == 0.0 && p.heading.is_none() && p.pirouette.is_none();
        if let (Some(u_e), Some(p)) = (self.in_line_entry_m_s(it), self.pending.filter(plain)) {
            let mark = self.mark_state();
            self.pending = Some(Leg { through_m_s: Some(u_e), ..p });
            self.flush()?;
            match self.aerobatic_item(it) {
                Err(e) if e.rule == Rule::BelowFloor => self.restore_state(mark),
                r => return r,
            }
        }
        self.flush()?;
        self.aerobatic_item(it)
    }

    /// The compiler's state before a trial (see [`Self::restore_state`]).
    fn mark_state(&self) -> StateMark {
        StateMark {
            b: self.b.checkpoint(),
            flight: self.flight,
            reached: self.reached.len(),
            deferred: self.deferred.clone(),
            pending: self.pending,
            near_open: self.near_open.clone(),
            near_pending: self.near_pending.clone(),
        }
    }

    /// Drops everything a trial flew since `m` was taken.
    fn restore_state(&mut self, m: StateMark) {
        self.b.rewind(&m.b);
        self.flight = m.flight;
        self.reached.truncate(m.reached);
        (self.deferred, self.pending, self.near_open, self.near_pending) = (m.deferred, m.pending, m.near_open, m.near_pending);
    }

    /// A maneuver flown from hover (FLIP, FUNNEL): airborne and upright; the legs before it are
    /// flown and a maneuver that left with speed is stopped first (as before a waypoint with a
    /// heading after a maneuver).
    fn in_place(&mut self, it: &MissionItem, fly: fn(&mut Self, &MissionItem) -> Result<(), CompileError>) -> Result<(), CompileError> {
        self.airborne(it.seq)?;
        self.regular_only(it.seq, if it.command == cmd::FLIP { "FLIP" } else { "FUNNEL" })?;
        self.flush()?;
        self.stop();
        fly(self, it)
    }

    /// Final envelope check over every node (a safety net behind the per-item checks): body
    /// rates within the gyro margin, regular-flight speeds per direction, floor and range.
    fn validate(env: &Envelope, start: V3, ground_z: f64, nodes: &[crate::node::Node]) -> Result<(), CompileError> {
        let name = |n: &crate::node::Node| n.item_seq;
        for n in nodes {
            let wmax = n.omega_b_rad_s.iter().fold(0.0f64, |a, w| a.max(w.abs()));
            if wmax > env.max_rate_rad_s * 1.001 {
                return Err(CompileError::new(name(n), Rule::RateLimit, format!("nominal rate {wmax:.2} rad/s > {:.2} rad/s", env.max_rate_rad_s)));
            }
            let p = V3::from(n.pos_ned_m);
            let r = ((p.x - start.x).powi(2) + (p.y - start.y).powi(2)).sqrt();
            if r > env.max_range_m {
                return Err(CompileError::new(name(n), Rule::OutOfRange, format!("trajectory reaches {r:.0} m from start > {:.0} m", env.max_range_m)));
            }
            if n.aerobatic || n.m.kind == MoveKind::Recovery {
                continue;
            }
            let flying = !matches!(n.m.kind, MoveKind::Ground | MoveKind::Takeoff | MoveKind::Land);
            // Started in hover below the floor (a takeoff to the floor settles a little low):
            // not lower than the start (the items' own checks keep their points above the floor).
            let start_agl_m = ground_z - start.z;
            let floor_agl_m = if start_agl_m > 0.5 { env.floor_agl_m.min(start_agl_m) } else { env.floor_agl_m };
            if flying && ground_z - p.z < floor_agl_m - 0.05 {
                return Err(CompileError::new(name(n), Rule::BelowFloor, format!("{:.1} m above ground < floor {:.1} m", ground_z - p.z, env.floor_agl_m)));
            }
            let q = crate::quat::from_arr(n.q_xe);
            let psi = q.euler_angles().2 - n.alpha_bx[1];
            let v = V3::from(n.vel_ned_m_s);
            let (fwd, side) = (v.x * psi.cos() + v.y * psi.sin(), -v.x * psi.sin() + v.y * psi.cos());
            let over = (fwd > env.max_fwd_speed_m_s * 1.001) || (-fwd > env.max_back_speed_m_s * 1.001) || (side.abs() > env.max_side_speed_m_s * 1.001);
            if over {
                return Err(CompileError::new(name(n), Rule::SpeedOverEnvelope, format!("forward {fwd:.1} / side {side:.1} m/s outside {}/{}/{} m/s", env.max_fwd_speed_m_s, env.max_back_speed_m_s, env.max_side_speed_m_s)));
            }
        }
        Ok(())
    }

    fn finish(mut self, detailed: bool) -> Result<(CompiledTrajectory, Vec<(Sample, V3)>), CompileError> {
        if let Some(p) = self.pirouette {
            return Err(err(p.seq, Rule::Compatibility, "a pirouette must be followed by a straight leg (NAV_WAYPOINT)"));
        }
        self.flush()?;
        self.stop();
        let ends_on_ground = self.flight == Flight::Ground;
        if !ends_on_ground {
            // Every trajectory ends in hover (7.2.1).
            hover::hover(&mut self.b, 1.0);
        }
        let start_pos = self.start;
        let start_yaw = self.start_yaw;
        let reached = std::mem::take(&mut self.reached);
        self.b.pad_to_node();
        // Where each ROI item takes effect: its reached sample, matched in flight order.
        let mut spans = Vec::with_capacity(self.rois.len());
        let mut marks = reached.iter();
        for (seq, point) in &self.rois {
            if let Some(&(_, i)) = marks.by_ref().find(|(s, _)| s == seq) {
                spans.push((i, *point));
            }
        }
        roi::apply(&mut self.b, &spans)?;
        let samples = if detailed { self.b.samples_with_rates() } else { Vec::new() };
        let (nodes, saturated) = self.b.finish_checked();
        let last = nodes.len() - 1;
        let item_end_node = reached.into_iter().map(|(s, i)| (s, i.div_ceil(SAMPLES_PER_NODE).min(last))).collect();
        let ok = nodes.iter().all(|n| {
            n.pos_ned_m.iter().chain(n.vel_ned_m_s.iter()).chain(n.q_eb.iter()).chain(n.omega_b_rad_s.iter()).chain(n.u_nom.iter()).all(|v| v.is_finite())
        });
        if !ok {
            return Err(CompileError::new(None, Rule::Synthesis, "non-finite value in the synthesised trajectory"));
        }
        Self::validate(self.env, self.start, self.ground_z, &nodes)?;
        if let Some((k, ch, u)) = saturated {
            let n = &nodes[k];
            let speed = V3::from(n.vel_ned_m_s).norm();
            return Err(CompileError::new(
                n.item_seq,
                Rule::ControlLimit,
                format!(
                    "nominal {} {u:.2} beyond ±{} ({:?} at {speed:.1} m/s)",
                    ["δlat", "δlon", "δcol", "δyaw"][ch],
                    if ch == 2 { COL_MARGIN } else { 1.0 },
                    n.m.kind
                ),
            ));
        }
        Ok((CompiledTrajectory { nodes, dt_node_s: DT_NODE_S, item_end_node, start_pos_ned_m: start_pos.into(), start_yaw_rad: start_yaw, ends_on_ground }, samples))
    }
}
