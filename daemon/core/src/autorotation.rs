//! Autonomous autorotation after an engine failure (issue 20), and on purpose for training.
//!
//! Not in the thesis (its rotor is governed, sec. 2.2.2). The phases are the ones a pilot flies
//! and ArduPilot's heli autorotation mode names (AC_Autorotation: entry, glide; its AROT_*
//! parameters where they fit), with the flare and the touchdown that ArduPilot leaves to the
//! pilot done here too:
//! - **Entry**: detected from the rotor's decay (0.2–0.3 s after the failure), the collective
//!   goes down at once and the helicopter falls into the descent that drives the rotor; until
//!   the rotor is past its lowest and back above 88 %.
//! - **Glide**: the collective holds the rotor speed (AROT_HS_SET_PT) — in the windmill state the
//!   rotor takes its power from the air coming up through it, and more collective loads it
//!   more; the pitch holds the ground speed towards the landing site — the nearest of home and
//!   the rally points within gliding reach — that brings the helicopter over it as the flare
//!   ends (at most AROT_TARG_SP; slower and steeper when the site is near or below, down to a
//!   vertical descent onto it; a site behind is turned back to), or straight ahead at
//!   AROT_TARG_SP when none is in reach.
//! - **Flare**: from an energy-based height (the sink rate arrested at [`FLARE_DECEL_M_S2`] plus
//!   the lag) the collective tracks a sink rate falling with the height to the touchdown rate
//!   (the heave loop, 7.6, now with the rotor's stored energy behind it), the pitch brings the
//!   ground speed down with the height.
//! - **Touchdown**: level, no ground speed, a slow sink until the ground carries the weight
//!   (the land detector's supported evidence only: the cushion's own load factor is a 1.3 g the
//!   impact evidence would mistake for the skids), then disarm.
//!
//! Height above ground: the estimate's height over home's ground (no range finder on the
//! AkroHeli); the site is taken at that height.
//!
//! Pure: stepped with the core's dt on the navigation solution and the RPM reading.

use crate::manual::wrap_pi;
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector2, Vector3};

/// AROT_* settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutorotationConfig {
    /// AROT_ENABLE: an engine failure in flight starts the autorotation (akro's default 1;
    /// ArduPilot's is 0).
    pub enabled: bool,
    /// AROT_HS_SET_PT [rpm]: rotor speed held in the glide.
    pub head_speed_rpm: f64,
    /// AROT_TARG_SP / 100 [m/s]: ground speed of the glide.
    pub glide_speed_m_s: f64,
}

impl AutorotationConfig {
    /// Enabled; 1500 rpm (91 % of the nominal 1650: the profile power falls with Ω³, the sink
    /// with it, and 85 % is still well clear); 11 m/s (ArduPilot's AROT_TARG_SP default, near
    /// this helicopter's speed of least power).
    pub const DEFAULT: AutorotationConfig = AutorotationConfig { enabled: true, head_speed_rpm: 1500.0, glide_speed_m_s: 11.0 };
    pub const HEAD_SPEED_RANGE_RPM: (f64, f64) = (1300.0, 1800.0);
    pub const GLIDE_SPEED_RANGE_M_S: (f64, f64) = (6.0, 20.0);

    pub fn validate(&self) -> Result<(), String> {
        let (h0, h1) = Self::HEAD_SPEED_RANGE_RPM;
        if !(self.head_speed_rpm.is_finite() && (h0..=h1).contains(&self.head_speed_rpm)) {
            return Err(format!("AROT_HS_SET_PT {} rpm is outside [{h0}, {h1}]", self.head_speed_rpm));
        }
        let (v0, v1) = Self::GLIDE_SPEED_RANGE_M_S;
        if !(self.glide_speed_m_s.is_finite() && (v0..=v1).contains(&self.glide_speed_m_s)) {
            return Err(format!("AROT_TARG_SP {} cm/s is outside [{}, {}]", 100.0 * self.glide_speed_m_s, 100.0 * v0, 100.0 * v1));
        }
        Ok(())
    }
}

impl Default for AutorotationConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Rotor speed share below which, for [`ENGINE_OUT_S`], the engine counts as failed (in a
/// maneuver [`ENGINE_OUT_SHARE_MANEUVER`]: a governor may droop in a pull-up).
pub const ENGINE_OUT_SHARE: f64 = 0.93;
pub const ENGINE_OUT_SHARE_MANEUVER: f64 = 0.8;
pub const ENGINE_OUT_S: f64 = 0.15;

/// The site counts as reached this close [m] (the compiler's reach counts it in reach from any
/// height): the glide goes on straight from there.
const SITE_OVER_M: f64 = akro_traj::OVER_SITE_M;
/// Least sink the time left to the flare is reckoned with [m/s] (the entry's is still small).
const AIM_SINK_MIN_M_S: f64 = 3.0;
/// Least ground speed of the glide towards a site [m/s] (the flare's; at most AROT_TARG_SP).
const FLARE_SPEED_MIN_M_S: f64 = 8.0;
/// Entry: it ends when the rotor is back above this share of its speed (and not before
/// [`ENTRY_MIN_S`]; the flare may come first: the same law flies both, the phase says whether
/// the rotor has recovered).
const ENTRY_END_SHARE: f64 = 0.88;
/// …and the descent has built up to this sink rate [m/s] (from cruise the rotor decays
/// slowly enough to read 88 % after the first 0.6 s, and goes on falling until the descent
/// drives it: that is still the entry).
const ENTRY_END_SINK_M_S: f64 = 6.0;
const ENTRY_MIN_S: f64 = 0.6;
/// …and the rotor is past its lowest (back up by this share), or at the glide's speed already:
/// the filtered reading lags the decay, so 88 % alone may still be on the way down.
const ENTRY_RISE_SHARE: f64 = 0.01;
/// The sink reference's slew [m/s²] and the sink rate the speed loop starts from [m/s]: the
/// entry drops the collective at once and lets the helicopter fall into the descent. Until the
/// descent is built there is no flow up through the disc, and the rotor pays its profile power
/// (≈ 400 W of its ≈ 1800 J) from its own speed: the least it can lose is that power over the
/// time a fall needs to reach the glide's sink, ≈ 0.9 s — from the 94 % of a detection 0.25 s
/// after the failure, down to ≈ 83 %. A slower entry (3 m/s², the thrust held at 0.7 of the
/// weight) bottomed at 65–71 %; free fall (30 m/s²) gains nothing over 15.
const SINK_REF_SLEW_M_S2: f64 = 15.0;
const GLIDE_SINK_GUESS_M_S: f64 = 10.0;
/// Most sink the rotor speed loop asks for [m/s]: the steady glide at 11 m/s and 91 % sinks
/// ≈ 9 m/s (profile ≈ 410 W, induced ≈ 80 W, fuselage ≈ 80 W over the 66 N weight); more only
/// costs the height the flare needs (an entry that asked for 13 m/s flared 10 m higher).
const SINK_REF_MAX_M_S: f64 = 10.5;
/// Rotor speed loop, outer: sink rate per unit of speed share error [m/s] and its integral
/// [m/s²]. The rotor speeds up with the power the descent gives it, W·(w − w_eq): at this
/// helicopter's J·Ω² ≈ 3300 J, 1 m/s of extra sink is ≈ 2 %/s of speed, so 25 m/s per unit is
/// a 0.5 rad/s loop.
const HS_W_KP: f64 = 15.0;
const HS_W_KI: f64 = 5.0;
/// Sink loop, inner (collective per m/s of sink error, and its integral [1/s]), at the nominal
/// speed (thrust per collective falls with Ω²: the gains rise with 1/n²). The thrust gain of
/// 40 m/s² per unit (NOTES §1) makes 0.08 a ≈ 3 rad/s loop.
const SINK_KP: f64 = 0.2;
const SINK_KI: f64 = 0.4;
/// Ground speed loop: gain [1/s], integral [1/s²], acceleration bound [m/s²], the ground speed
/// reference's slew [m/s²] (ArduPilot's AROT_AS_ACC_MAX is 0.6 m/s² for its larger helicopters).
const VEL_KP: f64 = 0.6;
const VEL_KI: f64 = 0.08;
const VEL_I_MAX_M_S2: f64 = 2.5;
const GLIDE_ACC_MAX_M_S2: f64 = 3.5;
const GLIDE_VREF_SLEW_M_S2: f64 = 3.0;
/// Heading slew [rad/s] and the ground speed above which the nose follows the track [m/s].
const YAW_SLEW_RAD_S: f64 = 0.6;
const YAW_FOLLOW_MIN_M_S: f64 = 3.0;
/// Flare: deceleration of the sink [m/s²], the lag allowed for [s], the touchdown height [m]
/// and sink rate [m/s], the floor of the flare height [m]; the pitch-up's acceleration bound
/// and speed gain.
pub const FLARE_DECEL_M_S2: f64 = 2.5;
const FLARE_LAG_S: f64 = 1.0;
pub const TOUCHDOWN_HEIGHT_M: f64 = 1.0;
pub const TOUCHDOWN_SINK_M_S: f64 = 0.5;
/// The sink profile reaches the touchdown rate this high [m] (the skids' height over the
/// estimate's ground, with margin): below the touchdown height the profile goes on, so the
/// rotor's energy is spent on the last metre, not on a slow hover-like descent.
const PROFILE_FLOOR_M: f64 = 1.0;
const FLARE_MIN_HEIGHT_M: f64 = 5.0;
const FLARE_ACC_MAX_M_S2: f64 = 5.0;
const FLARE_VEL_KP: f64 = 1.5;
/// The ground speed is down to zero this far above the touchdown height [m].
const FLARE_STOP_ABOVE_M: f64 = 1.0;
/// Touchdown phase: the sink loop's gains × this.
const TOUCHDOWN_GAIN: f64 = 1.5;
/// Touchdown phase: acceleration bound [m/s²].
const TOUCHDOWN_ACC_MAX_M_S2: f64 = 2.5;
/// Sink-rate low-pass for the flare height [s].
const SINK_TAU_S: f64 = 0.5;
/// RPM reading low-pass [s] (10 Hz pickup, 5 rpm noise).
const RPM_TAU_S: f64 = 0.15;

/// Why the autorotation was started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArCause {
    /// The rotor speed fell: the engine has failed.
    EngineOut,
    /// Mode AUTOROTATE selected in flight (training): the core idles the engine.
    Training,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArPhase {
    Entry,
    Glide,
    Flare,
    Touchdown,
}

impl ArPhase {
    pub fn name(self) -> &'static str {
        match self {
            ArPhase::Entry => "entry",
            ArPhase::Glide => "glide",
            ArPhase::Flare => "flare",
            ArPhase::Touchdown => "touchdown",
        }
    }
}

/// Where the glide goes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArSite {
    /// Home (index 0 of the sites) or rally point i (index i + 1), at north/east [m].
    Home([f64; 2]),
    Rally(usize, [f64; 2]),
    /// Nothing in reach: straight ahead along this unit vector (north, east).
    Ahead([f64; 2]),
}

impl ArSite {
    pub fn target_ne_m(&self) -> Option<[f64; 2]> {
        match *self {
            ArSite::Home(p) | ArSite::Rally(_, p) => Some(p),
            ArSite::Ahead(_) => None,
        }
    }
}

/// One tick's navigation and rotor readings.
#[derive(Debug, Clone, Copy)]
pub struct ArInputs {
    pub pos_ned_m: Vector3<f64>,
    pub vel_ned_m_s: Vector3<f64>,
    pub q_eb: UnitQuaternion<f64>,
    /// Estimated height above the landing ground [m].
    pub height_agl_m: f64,
    /// A new RPM reading this tick [rpm], if one came.
    pub rpm: Option<f64>,
    /// The collective commanded last tick.
    pub col_prev: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArOutput {
    pub q_ref: UnitQuaternion<f64>,
    pub omega_ref_b_rad_s: [f64; 3],
    /// Collective [servo units].
    pub collective: f64,
}

/// The autorotation controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Autorotation {
    cfg: AutorotationConfig,
    dt_s: f64,
    nominal_rpm: f64,
    servo_limit: f64,
    pub cause: ArCause,
    pub site: ArSite,
    phase: ArPhase,
    t_phase_s: f64,
    /// Filtered rotor speed share (None until a reading came).
    n: Option<f64>,
    /// Sink loop integrator (the collective's trim) and the output.
    col_i: f64,
    col: f64,
    /// Rotor speed loop integrator [m/s] and the slewed sink reference [m/s].
    w_i: f64,
    w_ref: f64,
    /// The flare's sink reference [m/s].
    w_ref_flare: f64,
    /// Ground speed reference (slewed) [m/s] and the velocity loop's integrator [m/s²].
    v_ref_m_s: f64,
    v_int: Vector2<f64>,
    yaw_rad: f64,
    /// The glide's last direction (north, east), and whether the site was reached.
    glide_dir: Vector2<f64>,
    over_site: bool,
    /// Filtered sink rate [m/s] and the flare's entry values.
    sink_m_s: f64,
    flare_height_m: f64,
    flare_speed_m_s: f64,
    flare_dir: Vector2<f64>,
    /// Phase changes for the STATUSTEXT (taken by the core).
    events: Vec<String>,
    /// Lowest rotor speed share in the entry (for the STATUSTEXT at its end).
    pub entry_n_min: f64,
}

impl Autorotation {
    /// Start at the current state; `sites` are home (first) and the rally points (north, east).
    pub fn start(cfg: AutorotationConfig, cause: ArCause, dt_s: f64, nominal_rpm: f64, servo_limit: f64, i: &ArInputs, sites: &[[f64; 2]]) -> Self {
        let p = i.pos_ned_m.xy();
        let v = i.vel_ned_m_s.xy();
        let yaw = crate::geometry::heading_rad(&i.q_eb);
        let reach = reach_m(i.height_agl_m);
        let d = |s: &[f64; 2]| (Vector2::new(s[0], s[1]) - p).norm();
        let best = sites.iter().enumerate().filter(|(_, s)| d(s) <= reach).min_by(|a, b| d(a.1).total_cmp(&d(b.1)));
        let ahead = if v.norm() > 2.0 { v.normalize() } else { Vector2::new(yaw.cos(), yaw.sin()) };
        let site = match best {
            Some((0, s)) => ArSite::Home(*s),
            Some((k, s)) => ArSite::Rally(k - 1, *s),
            None => ArSite::Ahead([ahead.x, ahead.y]),
        };
        let what = match cause {
            ArCause::EngineOut => "engine out",
            ArCause::Training => "training (engine idle)",
        };
        let to = match site {
            ArSite::Home(s) => format!("gliding to home {:.0} m away (reach {reach:.0} m)", d(&s)),
            ArSite::Rally(k, s) => format!("gliding to rally point {} {:.0} m away (reach {reach:.0} m)", k + 1, d(&s)),
            ArSite::Ahead(_) => {
                let nearest = sites.iter().map(d).fold(f64::INFINITY, f64::min);
                format!("no landing site in reach (nearest {nearest:.0} m, reach {reach:.0} m): straight ahead")
            }
        };
        Self {
            cfg,
            dt_s,
            nominal_rpm,
            servo_limit,
            cause,
            site,
            phase: ArPhase::Entry,
            t_phase_s: 0.0,
            n: None,
            col_i: i.col_prev,
            col: i.col_prev,
            w_i: GLIDE_SINK_GUESS_M_S.max(i.vel_ned_m_s.z),
            w_ref: i.vel_ned_m_s.z,
            w_ref_flare: 0.0,
            v_ref_m_s: v.norm(),
            v_int: Vector2::zeros(),
            yaw_rad: yaw,
            glide_dir: ahead,
            over_site: false,
            sink_m_s: i.vel_ned_m_s.z.max(0.0),
            flare_height_m: FLARE_MIN_HEIGHT_M,
            flare_speed_m_s: 0.0,
            flare_dir: ahead,
            events: vec![format!("Autorotation: {what}, {to}")],
            entry_n_min: f64::INFINITY,
        }
    }

    pub fn phase(&self) -> ArPhase {
        self.phase
    }

    /// The filtered rotor speed share (None before the first reading).
    pub fn speed_share(&self) -> Option<f64> {
        self.n
    }

    pub fn take_events(&mut self) -> Vec<String> {
        std::mem::take(&mut self.events)
    }

    fn enter(&mut self, p: ArPhase, why: String) {
        self.phase = p;
        self.t_phase_s = 0.0;
        self.events.push(why);
    }

    pub fn update(&mut self, i: &ArInputs) -> ArOutput {
        let dt = self.dt_s;
        self.t_phase_s += dt;
        if let Some(rpm) = i.rpm.filter(|r| r.is_finite()) {
            let share = rpm / self.nominal_rpm;
            self.n = Some(match self.n {
                Some(n) => n + (share - n) * (dt / RPM_TAU_S).min(1.0),
                None => share,
            });
        }
        self.sink_m_s += (i.vel_ned_m_s.z - self.sink_m_s) * (dt / SINK_TAU_S).min(1.0);
        let h = i.height_agl_m;
        // Phase changes.
        match self.phase {
            ArPhase::Entry
                if self.t_phase_s >= ENTRY_MIN_S
                    && self.n.is_none_or(|n| n >= ENTRY_END_SHARE && (n >= self.entry_n_min + ENTRY_RISE_SHARE || n >= self.cfg.head_speed_rpm / self.nominal_rpm))
                    && self.sink_m_s >= ENTRY_END_SINK_M_S =>
            {
                let n = self.n.map_or(String::new(), |n| format!(", rotor {:.0} % (lowest {:.0} %)", 100.0 * n, 100.0 * self.entry_n_min));
                self.enter(ArPhase::Glide, format!("Autorotation: glide after {:.1} s{n}", self.t_phase_s))
            }
            ArPhase::Entry | ArPhase::Glide => {
                let h_flare = flare_height_m(self.sink_m_s);
                if h <= h_flare {
                    self.flare_height_m = h.max(TOUCHDOWN_HEIGHT_M + 0.5);
                    let v = i.vel_ned_m_s.xy();
                    self.flare_speed_m_s = v.norm();
                    self.flare_dir = if v.norm() > 0.5 { v.normalize() } else { self.flare_dir };
                    let n = self.n.map_or(String::new(), |n| format!(", rotor {:.0} %", 100.0 * n));
                    self.enter(ArPhase::Flare, format!("Autorotation: flare at {h:.1} m, sink {:.1} m/s, speed {:.1} m/s{n}", self.sink_m_s, v.norm()));
                }
            }
            ArPhase::Flare if h <= TOUCHDOWN_HEIGHT_M => {
                self.enter(ArPhase::Touchdown, format!("Autorotation: touchdown phase, sink {:.1} m/s, speed {:.1} m/s", i.vel_ned_m_s.z, i.vel_ned_m_s.xy().norm()))
            }
            _ => {}
        }
        if self.phase == ArPhase::Entry {
            self.entry_n_min = self.entry_n_min.min(self.n.unwrap_or(1.0));
        }
        match self.phase {
            ArPhase::Entry | ArPhase::Glide => self.glide(i),
            ArPhase::Flare => self.flare(i),
            ArPhase::Touchdown => self.touchdown(i),
        }
    }

    /// The sink rate that holds the rotor speed (PI on the speed share; no reading: the
    /// integrator held), slewed.
    fn head_speed_sink(&mut self) -> f64 {
        let target = self.cfg.head_speed_rpm / self.nominal_rpm;
        let raw = match self.n {
            Some(n) => {
                let e = target - n;
                self.w_i = (self.w_i + HS_W_KI * e * self.dt_s).clamp(0.0, SINK_REF_MAX_M_S);
                self.w_i + HS_W_KP * e
            }
            None => self.w_i,
        };
        let s = SINK_REF_SLEW_M_S2 * self.dt_s;
        self.w_ref += (raw.clamp(0.0, SINK_REF_MAX_M_S) - self.w_ref).clamp(-s, s);
        self.w_ref
    }

    /// Collective tracking a sink rate (PI, gains × 1/n²), within 90 % of the servo range.
    fn sink_collective(&mut self, w_ref: f64, w: f64) -> f64 {
        // The last metre may use the whole collective range, and answers gusts faster.
        let (lim, boost) = if self.phase == ArPhase::Touchdown { (self.servo_limit, TOUCHDOWN_GAIN) } else { (0.9 * self.servo_limit, 1.0) };
        let n = self.n.unwrap_or(1.0).clamp(0.5, 1.2);
        let g = boost / (n * n);
        // Sinking slower than wanted (e > 0): less collective.
        let e = w_ref - w;
        let raw = self.col_i - SINK_KP * g * e;
        let winding = (raw >= lim && e < 0.0) || (raw <= -lim && e > 0.0);
        if !winding {
            self.col_i = (self.col_i - SINK_KI * g * e * self.dt_s).clamp(-lim, lim);
        }
        self.col = raw.clamp(-lim, lim);
        self.col
    }

    fn glide(&mut self, i: &ArInputs) -> ArOutput {
        let dt = self.dt_s;
        let w_ref = self.head_speed_sink();
        let col = self.sink_collective(w_ref, i.vel_ned_m_s.z);
        let p = i.pos_ned_m.xy();
        let (dir, v_target) = self.glide_aim(p, i.height_agl_m);
        self.glide_dir = dir;
        let s = GLIDE_VREF_SLEW_M_S2 * dt;
        self.v_ref_m_s += (v_target - self.v_ref_m_s).clamp(-s, s);
        let v_ref = dir * self.v_ref_m_s;
        let acc = self.velocity_loop(v_ref, i.vel_ned_m_s.xy(), VEL_KP, GLIDE_ACC_MAX_M_S2, true);
        let yaw_target = if self.v_ref_m_s > YAW_FOLLOW_MIN_M_S { dir.y.atan2(dir.x) } else { self.yaw_rad };
        let yaw_rate = self.slew_yaw(yaw_target);
        ArOutput { q_ref: thrust_attitude(acc, 0.0, self.yaw_rad), omega_ref_b_rad_s: [0.0, 0.0, yaw_rate], collective: col }
    }

    fn flare(&mut self, i: &ArInputs) -> ArOutput {
        let h = i.height_agl_m;
        let x = ((h - TOUCHDOWN_HEIGHT_M) / (self.flare_height_m - TOUCHDOWN_HEIGHT_M)).clamp(0.0, 1.0);
        let h_stop = TOUCHDOWN_HEIGHT_M + FLARE_STOP_ABOVE_M;
        let x_speed = ((h - h_stop) / (self.flare_height_m - h_stop).max(0.5)).clamp(0.0, 1.0);
        // Sink: a constant deceleration down to the touchdown rate at the touchdown height.
        let w_ref = sink_profile_m_s(h).min(self.sink_m_s.max(TOUCHDOWN_SINK_M_S));
        self.w_ref_flare = w_ref;
        // Ground speed: down with the height, to zero at the touchdown height.
        let v_ref = self.flare_dir * (self.flare_speed_m_s * x_speed);
        let acc = self.velocity_loop(v_ref, i.vel_ned_m_s.xy(), FLARE_VEL_KP, FLARE_ACC_MAX_M_S2, false);
        let yaw_rate = self.slew_yaw(self.yaw_rad);
        let col = self.sink_collective(w_ref, i.vel_ned_m_s.z);
        ArOutput {
            q_ref: thrust_attitude(acc, FLARE_DECEL_M_S2 * x, self.yaw_rad),
            omega_ref_b_rad_s: [0.0, 0.0, yaw_rate],
            collective: col,
        }
    }

    fn touchdown(&mut self, i: &ArInputs) -> ArOutput {
        let acc = self.velocity_loop(Vector2::zeros(), i.vel_ned_m_s.xy(), FLARE_VEL_KP, TOUCHDOWN_ACC_MAX_M_S2, false);
        let yaw_rate = self.slew_yaw(self.yaw_rad);
        let w_ref = sink_profile_m_s(i.height_agl_m).min(self.w_ref_flare.max(TOUCHDOWN_SINK_M_S));
        self.w_ref_flare = w_ref;
        let col = self.sink_collective(w_ref, i.vel_ned_m_s.z);
        ArOutput {
            q_ref: thrust_attitude(acc, 0.0, self.yaw_rad),
            omega_ref_b_rad_s: [0.0, 0.0, yaw_rate],
            collective: col,
        }
    }

    /// Horizontal acceleration from the ground velocity error (P + I), bounded.
    fn velocity_loop(&mut self, v_ref: Vector2<f64>, v: Vector2<f64>, kp: f64, acc_max: f64, integrate: bool) -> Vector2<f64> {
        let e = v_ref - v;
        if integrate {
            self.v_int += e * (VEL_KI * self.dt_s);
            let m = self.v_int.norm();
            if m > VEL_I_MAX_M_S2 {
                self.v_int *= VEL_I_MAX_M_S2 / m;
            }
        }
        let a = e * kp + self.v_int;
        let m = a.norm();
        if m > acc_max {
            a * (acc_max / m)
        } else {
            a
        }
    }

    fn slew_yaw(&mut self, target: f64) -> f64 {
        let s = YAW_SLEW_RAD_S * self.dt_s;
        let d = wrap_pi(target - self.yaw_rad).clamp(-s, s);
        self.yaw_rad = wrap_pi(self.yaw_rad + d);
        d / self.dt_s
    }

    /// Direction (unit, north/east) and ground speed of the glide. Straight ahead at the glide
    /// speed when there is no site; towards the site at the ground speed that brings the
    /// helicopter over it as the flare ends — the distance over the time left to the flare
    /// height at the present sink plus the flare's own ([`flare_time_equivalent_s`]) — within
    /// [FLARE_SPEED_MIN, AROT_TARG_SP]: pilots steepen an autorotation that would overshoot by
    /// slowing down; a site behind is turned back to; over the site (within [`SITE_OVER_M`])
    /// straight on. Re-judged every tick, so a gust or a sink that differs from the one
    /// assumed is corrected on the way.
    fn glide_aim(&mut self, p: Vector2<f64>, h_agl_m: f64) -> (Vector2<f64>, f64) {
        let v_max = self.cfg.glide_speed_m_s;
        let target = match self.site.target_ne_m() {
            None => return (self.glide_dir, v_max),
            Some(t) => Vector2::new(t[0], t[1]),
        };
        let d = target - p;
        let r = d.norm();
        // Over it: on straight from here (the flare needs the speed; a reversal the height).
        if r < SITE_OVER_M && !self.over_site {
            self.over_site = true;
            self.events.push(format!("Autorotation: over the site ({r:.0} m) at {h_agl_m:.0} m, gliding on"));
        }
        let dir = if self.over_site { self.glide_dir } else { d / r };
        let h_flare = flare_height_m(self.sink_m_s);
        let t_left_s = (h_agl_m - h_flare).max(0.0) / self.sink_m_s.max(AIM_SINK_MIN_M_S);
        let v = r / (t_left_s + flare_time_equivalent_s(h_flare));
        // Not slower than FLARE_SPEED_MIN: the flare needs forward speed (its kinetic energy
        // goes into the rotor as the pitch comes up, and the glide sinks less), and a site
        // right below is overflown, not descended onto — the vertical descent onto home landed
        // 2 m from it but at 1.25 m/s on 2 of 50 plants (the rotor's own energy alone did not
        // arrest 10.5 m/s of sink), a speed that only built up in the last 30 m on 3.
        (dir, v.max(FLARE_SPEED_MIN_M_S).min(v_max))
    }
}

/// The flare's ground distance per unit of the ground speed it starts with [s]: its speed
/// reference falls linearly with the height from the flare height to
/// [`TOUCHDOWN_HEIGHT_M`] + [`FLARE_STOP_ABOVE_M`] while the sink follows [`sink_profile_m_s`],
/// so it covers v_f·∫ x(h)/w(h) dh (midpoint rule, 32 steps).
pub fn flare_time_equivalent_s(h_flare_m: f64) -> f64 {
    let h_stop = TOUCHDOWN_HEIGHT_M + FLARE_STOP_ABOVE_M;
    let span = h_flare_m - h_stop;
    if !(span > 0.0) {
        return 0.0;
    }
    const STEPS: usize = 32;
    let dh = span / STEPS as f64;
    (0..STEPS)
        .map(|k| {
            let h = h_stop + (k as f64 + 0.5) * dh;
            (h - h_stop) / span / sink_profile_m_s(h) * dh
        })
        .sum()
}

/// Detects the engine failure from the RPM reading: the rotor below [`ENGINE_OUT_SHARE`] of its
/// nominal speed for [`ENGINE_OUT_S`], or — sooner, outside a maneuver — below
/// [`DECAY_OUT_SHARE`] and falling faster than [`DECAY_OUT_PER_S`] over two readings in a row (a
/// governed engine does not let the rotor decay: this rotor, J·Ω² ≈ 3600 J, loses ≈ 21 %/s with
/// the hover's power gone, so every 0.1 s of detection costs 2 % of rotor speed the entry cannot
/// win back before the descent drives it). A reading that falls faster than a rotor can
/// ([`MAX_DECAY_PER_S`]: a pickup come loose, a wire cut, reads 0 at once) is a sensor fault,
/// not an engine failure: it is not counted until the reading is back above the limit (an
/// autorotation with the engine running would put a healthy helicopter down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineOutDetector {
    low_s: f64,
    /// The last reading that differed from the one before, and the time since [s].
    last: Option<f64>,
    since_s: f64,
    /// The decay rate between the last two readings [1/s] (positive falling).
    last_decay_per_s: f64,
    /// Two readings in a row fell faster than [`DECAY_OUT_PER_S`] below [`DECAY_OUT_SHARE`].
    decaying: bool,
    /// A physically impossible drop was seen; cleared when the reading is back.
    pub implausible: bool,
}

/// Fastest plausible decay of the speed share [1/s] (the torque of the whole thrust range on
/// this rotor's inertia: an engine failure at full collective loses ≈ 20 %/s), plus one
/// reading's noise margin.
pub const MAX_DECAY_PER_S: f64 = 0.5;
const DECAY_MARGIN: f64 = 0.05;
/// The decay rule: below this share [-] (a governed rotor reads 1.00 ± 0.003; a collective step
/// of the whole hover power droops the governor ≈ 2 %), falling faster than this [1/s] between
/// each of the last two pairs of readings (one interval's noise at 10 Hz and 5 rpm is ≈ 4 %/s).
pub const DECAY_OUT_SHARE: f64 = 0.97;
pub const DECAY_OUT_PER_S: f64 = 0.1;

impl EngineOutDetector {
    /// `share`: the latest reading over the nominal speed (None: no current reading);
    /// `flying`: armed and in the air with the run-up complete. True once it is out.
    pub fn update(&mut self, share: Option<f64>, flying: bool, in_maneuver: bool, dt_s: f64) -> bool {
        let limit = if in_maneuver { ENGINE_OUT_SHARE_MANEUVER } else { ENGINE_OUT_SHARE };
        self.since_s += dt_s;
        if let Some(n) = share {
            if self.last != Some(n) {
                if let Some(prev) = self.last {
                    if prev - n > MAX_DECAY_PER_S * self.since_s + DECAY_MARGIN {
                        self.implausible = true;
                    }
                    let decay = (prev - n) / self.since_s.max(1e-3);
                    self.decaying = decay > DECAY_OUT_PER_S && self.last_decay_per_s > DECAY_OUT_PER_S && n < DECAY_OUT_SHARE;
                    self.last_decay_per_s = decay;
                }
                if n >= limit {
                    self.implausible = false;
                }
                self.last = Some(n);
                self.since_s = 0.0;
            }
        }
        match share {
            Some(n) if flying && n < limit && !self.implausible => self.low_s += dt_s,
            _ => self.low_s = 0.0,
        }
        let decayed = self.decaying && flying && !in_maneuver && !self.implausible && share.is_some();
        self.low_s >= ENGINE_OUT_S || decayed
    }

    pub fn reset(&mut self) {
        *self = Self::default();
    }
}

/// The flare's sink reference at height `h` [m/s]: a constant deceleration down to the
/// touchdown rate at [`PROFILE_FLOOR_M`].
pub fn sink_profile_m_s(h_agl_m: f64) -> f64 {
    TOUCHDOWN_SINK_M_S + (2.0 * FLARE_DECEL_M_S2 * (h_agl_m - PROFILE_FLOOR_M).max(0.0)).sqrt()
}

/// How far the glide reaches from height `h` [m]: the compiler's rule, so that what a loaded
/// mission announces as out of reach is what the autorotation would find
/// (`akro_traj::glide_reach`).
pub fn reach_m(h_agl_m: f64) -> f64 {
    akro_traj::glide_reach_m(h_agl_m)
}

/// Height at which the flare starts for a sink rate [m/s]: the sink arrested at
/// [`FLARE_DECEL_M_S2`] down to the touchdown rate, the lag, the touchdown height.
pub fn flare_height_m(sink_m_s: f64) -> f64 {
    let w = sink_m_s.max(0.0);
    let brake = (w * w - TOUCHDOWN_SINK_M_S * TOUCHDOWN_SINK_M_S).max(0.0) / (2.0 * FLARE_DECEL_M_S2);
    (brake + w * FLARE_LAG_S + PROFILE_FLOOR_M).max(FLARE_MIN_HEIGHT_M)
}

/// The attitude whose thrust (along −z_B) gives the horizontal acceleration `acc_ne` and
/// `acc_up` upwards against gravity, nose at `yaw`.
pub fn thrust_attitude(acc_ne_m_s2: Vector2<f64>, acc_up_m_s2: f64, yaw_rad: f64) -> UnitQuaternion<f64> {
    let g = akro_params::G_M_S2;
    // Specific force wanted (NED): a − g⃗ = (a_n, a_e, −(g + a_up)); z_B points against it.
    let z_b = Vector3::new(-acc_ne_m_s2.x, -acc_ne_m_s2.y, g + acc_up_m_s2).normalize();
    let x_c = Vector3::new(yaw_rad.cos(), yaw_rad.sin(), 0.0);
    let y_b = z_b.cross(&x_c).normalize();
    let x_b = y_b.cross(&z_b);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x_b, y_b, z_b])))
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.02;

    fn inputs(h: f64, vel: [f64; 3]) -> ArInputs {
        ArInputs {
            pos_ned_m: Vector3::new(0.0, 0.0, -h),
            vel_ned_m_s: Vector3::from(vel),
            q_eb: UnitQuaternion::identity(),
            height_agl_m: h,
            rpm: Some(1500.0),
            col_prev: 0.3,
        }
    }

    #[test]
    fn thrust_attitude_tilts_towards_the_acceleration() {
        // Forward acceleration g·tan(10°), north, nose north: pitch −10° (nose down).
        let a = akro_params::G_M_S2 * 10f64.to_radians().tan();
        let (r, p, y) = thrust_attitude(Vector2::new(a, 0.0), 0.0, 0.0).euler_angles();
        assert!(r.abs() < 1e-12 && (p + 10f64.to_radians()).abs() < 1e-12 && y.abs() < 1e-12, "{r} {p} {y}");
        // East acceleration, nose north: roll right.
        let (r, _, _) = thrust_attitude(Vector2::new(0.0, a), 0.0, 0.0).euler_angles();
        assert!((r - 10f64.to_radians()).abs() < 1e-9, "{r}");
        // Level, heading kept.
        let (_, _, y) = thrust_attitude(Vector2::zeros(), 2.0, 1.0).euler_angles();
        assert!((y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn flare_height_grows_with_the_sink() {
        assert_eq!(flare_height_m(0.0), FLARE_MIN_HEIGHT_M);
        let h8 = flare_height_m(8.0);
        // 8²−0.5² over 2·2.5 + 8·1.0 + 1.0.
        assert!((h8 - ((64.0 - 0.25) / 5.0 + 8.0 + 1.0)).abs() < 1e-12, "{h8}");
        assert!(flare_height_m(10.0) > h8);
    }

    #[test]
    fn picks_the_nearest_site_in_reach_else_straight_ahead() {
        let cfg = AutorotationConfig::DEFAULT;
        let i = inputs(60.0, [10.0, 0.0, 0.0]);
        // Reach (60 − 15)·1.2 = 54 m: home at 40 m, a rally point at 20 m.
        let ar = Autorotation::start(cfg, ArCause::EngineOut, DT, 1650.0, 1.0, &i, &[[40.0, 0.0], [0.0, 20.0]]);
        assert_eq!(ar.site, ArSite::Rally(0, [0.0, 20.0]));
        let ar = Autorotation::start(cfg, ArCause::EngineOut, DT, 1650.0, 1.0, &i, &[[200.0, 0.0]]);
        assert_eq!(ar.site, ArSite::Ahead([1.0, 0.0]));
        let mut ar = ar;
        let e = ar.take_events();
        assert!(e[0].contains("no landing site in reach (nearest 200 m, reach 54 m): straight ahead"), "{e:?}");
    }

    #[test]
    fn entry_lowers_the_collective_and_builds_the_sink_gradually() {
        let mut ar = Autorotation::start(AutorotationConfig::DEFAULT, ArCause::EngineOut, DT, 1650.0, 1.0, &inputs(100.0, [0.0; 3]), &[[0.0, 0.0]]);
        let mut i = inputs(100.0, [0.0; 3]);
        i.rpm = Some(1300.0);
        let mut w_prev = 0.0;
        for _ in 0..25 {
            ar.update(&i);
            assert!(ar.w_ref - w_prev <= SINK_REF_SLEW_M_S2 * DT + 1e-12);
            w_prev = ar.w_ref;
            i.rpm = None;
        }
        assert!(ar.col < 0.3 - 0.05, "{}", ar.col);
        assert_eq!(ar.phase(), ArPhase::Entry);
        // The rotor back above 88 % but no descent yet: still the entry; with it, the glide.
        for _ in 0..10 {
            i.rpm = Some(1500.0);
            ar.update(&i);
        }
        assert_eq!(ar.phase(), ArPhase::Entry);
        i.vel_ned_m_s = Vector3::new(0.0, 0.0, 7.0);
        for _ in 0..50 {
            i.rpm = Some(1500.0);
            ar.update(&i);
        }
        assert_eq!(ar.phase(), ArPhase::Glide);
    }

    #[test]
    fn glide_collective_rises_when_the_rotor_is_fast() {
        let mut ar = Autorotation::start(AutorotationConfig::DEFAULT, ArCause::EngineOut, DT, 1650.0, 1.0, &inputs(100.0, [11.0, 0.0, 7.0]), &[[0.0, 0.0]]);
        let mut i = inputs(100.0, [11.0, 0.0, 7.0]);
        for _ in 0..100 {
            ar.update(&i);
        }
        i.rpm = Some(1700.0);
        let c0 = ar.update(&i).collective;
        for _ in 0..50 {
            i.rpm = Some(1700.0);
            ar.update(&i);
        }
        let c1 = ar.update(&i).collective;
        assert!(c1 > c0, "a fast rotor takes more collective: {c0} → {c1}");
    }

    #[test]
    fn flare_and_touchdown_phases_follow_the_height() {
        let mut ar = Autorotation::start(AutorotationConfig::DEFAULT, ArCause::EngineOut, DT, 1650.0, 1.0, &inputs(100.0, [11.0, 0.0, 7.0]), &[[0.0, 0.0]]);
        let mut i = inputs(100.0, [11.0, 0.0, 7.0]);
        for _ in 0..200 {
            ar.update(&i);
        }
        assert_eq!(ar.phase(), ArPhase::Glide);
        i.height_agl_m = flare_height_m(7.0) - 0.1;
        ar.update(&i);
        assert_eq!(ar.phase(), ArPhase::Flare);
        assert!(ar.w_ref_flare <= 7.0 + 1e-9);
        // Half-way down the flare the pitch is up (slowing the flight north).
        i.height_agl_m = 0.5 * (flare_height_m(7.0) + TOUCHDOWN_HEIGHT_M);
        let o = ar.update(&i);
        let (_, pitch, _) = o.q_ref.euler_angles();
        assert!(pitch > 0.0, "{pitch}");
        i.height_agl_m = TOUCHDOWN_HEIGHT_M - 0.1;
        ar.update(&i);
        assert_eq!(ar.phase(), ArPhase::Touchdown);
        let ev = ar.take_events();
        assert!(ev.iter().any(|e| e.starts_with("Autorotation: flare at")), "{ev:?}");
    }

    #[test]
    fn engine_out_needs_the_low_speed_to_last() {
        let mut d = EngineOutDetector::default();
        assert!(!d.update(Some(0.85), true, false, 0.1));
        assert!(!d.update(Some(0.95), true, false, 0.1));
        assert!(!d.update(Some(0.85), true, false, 0.1));
        assert!(d.update(Some(0.85), true, false, 0.1));
        d.reset();
        // On the ground or in a maneuver above 80 %: no.
        assert!(!d.update(Some(0.5), false, false, 1.0));
        assert!(!d.update(Some(0.85), true, true, 1.0));
        assert!(d.update(Some(0.75), true, true, 1.0));
    }

    #[test]
    fn a_rotor_decaying_like_a_failed_engine_is_out_before_the_level_rule() {
        // 21 %/s from 100 % at 10 Hz readings, 50 Hz ticks: out on the third reading (0.2 s,
        // 95.8 %), where the level rule (93 % for 0.15 s) needs 0.5 s.
        let mut d = EngineOutDetector::default();
        let mut when = None;
        for k in 0..50 {
            let t = k as f64 * 0.02;
            let share = 1.0 - 0.21 * (0.1 * (t / 0.1).floor());
            if d.update(Some(share), true, false, 0.02) && when.is_none() {
                when = Some(t);
            }
        }
        let t = when.expect("never out");
        assert!((0.19..0.25).contains(&t), "{t}");
        // In a maneuver only the level rule (80 %); a governor droop that recovers: not out.
        let mut d = EngineOutDetector::default();
        assert!(!(0..25).any(|k| d.update(Some(1.0 - 0.21 * (0.1 * ((k as f64 * 0.02) / 0.1).floor())), true, true, 0.02)));
        let mut d = EngineOutDetector::default();
        // The governor's droop for a collective step of the whole hover power (≈ 2.4 %) at
        // any rate: not below 97 %, not out.
        for share in [1.0, 0.985, 0.9705, 0.971, 0.98, 0.99, 1.0] {
            for _ in 0..5 {
                assert!(!d.update(Some(share), true, false, 0.02), "droop {share}");
            }
        }
    }

    #[test]
    fn a_reading_that_drops_faster_than_a_rotor_can_is_a_sensor_fault() {
        let mut d = EngineOutDetector::default();
        // 100 % → 0 from one 0.1 s reading to the next: the pickup, not the engine.
        assert!(!d.update(Some(1.0), true, false, 0.1));
        for _ in 0..20 {
            assert!(!d.update(Some(0.0), true, false, 0.02));
        }
        assert!(d.implausible);
        // Back above the limit: trusted again; a real decay (3 %/0.1 s) is detected.
        assert!(!d.update(Some(0.99), true, false, 0.1));
        assert!(!d.implausible);
        let mut n = 0.99;
        let mut out = false;
        for _ in 0..10 {
            n -= 0.03;
            out |= d.update(Some(n), true, false, 0.1);
        }
        assert!(out && !d.implausible);
    }

    #[test]
    fn config_ranges() {
        assert!(AutorotationConfig::DEFAULT.validate().is_ok());
        let bad = AutorotationConfig { head_speed_rpm: 900.0, ..AutorotationConfig::DEFAULT };
        assert!(bad.validate().unwrap_err().contains("AROT_HS_SET_PT"));
        let bad = AutorotationConfig { glide_speed_m_s: f64::NAN, ..AutorotationConfig::DEFAULT };
        assert!(bad.validate().unwrap_err().contains("AROT_TARG_SP"));
    }
}
