//! `FlightCore`: the one object the daemon and the harness drive. This file holds its state,
//! the ordered `step` (thesis Fig. 7.1) and the status; commands are in `commands.rs`.

use crate::api::*;
use crate::attitude::{ned_to_body, AttitudeConfig, AttitudeController, AttitudeInput};
use crate::controllers::Loops;
use crate::geometry::{euler_zyx, heading_rad, yaw_quat};
use crate::guidance::{Guidance, GuidanceConfig};
use crate::heave::{HeaveController, HeaveRegime};
use crate::manual::{bypass, collective_from_throttle, StickReference};
use crate::reference::{phase, q_nom_eb, quat_array, Phase};
use akro_control::ControllerSet;
use akro_frames::{ActuatorCmd, SensorFrame};
use akro_nav::{Ekf, EkfConfig, NavSolution, RateAid};
use akro_params::HeliParams;
use akro_traj::{CompiledTrajectory, ManeuverId, MoveKind, Node, NominalControls, Reference, Tolerances, TrajectoryGenerator};
use nalgebra::{UnitQuaternion, Vector3};

/// Why the core follows a trajectory generator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Purpose {
    Mission,
    Takeoff,
    Hold,
    Goto,
    Rtl,
    Land,
}

/// What the core does this tick.
pub(crate) enum Activity {
    /// On the ground: servos at zero pitch, controllers reset (armed or not).
    Ground,
    /// Following a trajectory (mission, takeoff, hold, goto, RTL, land).
    Traj { gen: Box<TrajectoryGenerator>, purpose: Purpose },
    /// Final metres of a landing: hold x/y, descend at touchdown speed until the ground stops us.
    Touchdown { pos_ned_m: [f64; 3], yaw_rad: f64 },
    /// STABILIZE / ACRO: attitude or rate references from the sticks (8.1.1).
    Stick,
    /// Sticks straight to the servos.
    Bypass,
    /// EKF failsafe: attitude level, heading held, slow descent.
    BlindDescent { yaw_rad: f64 },
    /// Engine out (or training): entry, glide, flare, touchdown (`autorotation`).
    Autorotation(Box<crate::autorotation::Autorotation>),
}

/// Time constant and speed limit of the bleed-off of the re-anchoring shift [s], [m/s]:
/// horizontal (the path slides back slower than the guidance follows; 1.5 m/s so that a 30 m
/// along-track shift after the last open-loop maneuver is gone within the ≈ 35 s of a leg home
/// joined in flight — at 0.5 m/s the demo show ended up to 28 m from its start point in
/// turbulence, at 1 m/s 8 m once the hammerhead's level exit left the leg home 6 s shorter; the
/// cost: the slide is not fed forward, so the guided path error grows with it, demo show Monte
/// Carlo worst path RMS 2.99 → 3.39 m)…
const ANCHOR_BLEED_TAU_S: f64 = 10.0;
const ANCHOR_BLEED_MAX_M_S: f64 = 1.5;
/// Horizontal time constant of the bleed-off once the trajectory has ended (hovering at its
/// last point, nothing ahead to keep smooth) [s]: the rest of the shift goes within seconds at
/// the same speed limit (a show whose leg home after the last maneuver climbs back on the way
/// ends sooner, with more of the shift left: 4.8 m at 10 s after the end at τ 10 s on the worst
/// of the demo show's 50 ±20 % plants).
const ANCHOR_BLEED_END_TAU_S: f64 = 3.0;
/// …and vertical, faster: a maneuver that ends low leaves a height deficit the next maneuver
/// of a sequence would inherit (loop → roll → hammerhead added them up to the ground in
/// turbulence); the heave loop wins it back at up to 2 m/s between the maneuvers.
const ANCHOR_BLEED_VERT_TAU_S: f64 = 2.0;
const ANCHOR_BLEED_VERT_MAX_M_S: f64 = 2.0;

/// Thrust-trim ratio (commanded / nominal collective) learnt in guided flight and applied to the
/// open-loop collective of aerobatics (an addition to 7.6: without it a thrust model error of
/// 20 % integrates into tens of metres of height error during a maneuver): bounds, time constant.
const COL_TRIM_RATIO_MIN: f64 = 0.7;
const COL_TRIM_RATIO_MAX: f64 = 1.5;
/// LOITER / POSHOLD: hold-point speed at full roll/pitch stick [m/s] (ArduCopter LOIT_SPEED is
/// 12.5 m/s; a small helicopter close to its pilot, 5 m/s).
const STICK_HOLD_SPEED_M_S: f64 = 5.0;
/// Stick dead band around centre (fraction of full deflection).
const STICK_DEAD_BAND: f64 = 0.1;
/// Sticks not refreshed for this long are centred (ArduPilot's RC override timeout is 1–3 s) [µs].
const STICK_TIMEOUT_US: u64 = 500_000;
const COL_TRIM_TAU_S: f64 = 5.0;

/// Collective slew rate on the ground [1/s]: hover collective in ≈ 0.35 s.
const GROUND_COL_SLEW_PER_S: f64 = 1.0;

/// Speed of the final descent onto the skids [m/s] (what ends it: [`crate::land_detector`]).
pub(crate) const TOUCHDOWN_SPEED_M_S: f64 = 0.4;

/// The flight core (thesis Fig. 7.1): navigation → trajectory generator → guidance →
/// attitude/heave control → servos, stepped once per IMU sample.
pub struct FlightCore {
    pub(crate) cfg: CoreConfig,
    pub(crate) params: HeliParams,
    /// The envelope every trajectory is compiled with (the default one) and the cruise speed
    /// limit of `params` in it, computed here once: the airframe and the envelope are fixed for
    /// the core's life, and the limit's trial syntheses cost more than a whole mission's
    /// compile (`akro_traj::cruise_speed_limit_m_s`).
    pub(crate) compile_env: akro_traj::Envelope,
    pub(crate) ekf: Ekf,
    pub(crate) nav: NavSolution,
    pub(crate) guidance: Guidance,
    pub(crate) attitude: AttitudeController,
    pub(crate) heave: HeaveController,
    /// Guidance through the maneuvers (issue 16), active when `limits.maneuver_tracking`.
    pub(crate) maneuver: crate::maneuver_tracking::ManeuverTracking,
    pub(crate) sticks_ref: StickReference,
    pub(crate) hover_col: f64,
    pub(crate) mode: FlightMode,
    pub(crate) armed: bool,
    pub(crate) landed: LandedState,
    pub(crate) activity: Activity,
    pub(crate) mission: Option<Box<CompiledTrajectory>>,
    pub(crate) mission_items: Option<Vec<akro_traj::MissionItem>>,
    pub(crate) mission_current: Option<u16>,
    /// (item seq, end point) of the trajectory being flown, for NAV_CONTROLLER_OUTPUT.
    pub(crate) item_targets: Vec<(u16, [f64; 3])>,
    /// Ground height the trajectory being flown ends on (NED z), if it lands.
    pub(crate) ground_z: Option<f64>,
    /// Touchdown evidence of the landing in progress.
    pub(crate) land: crate::land_detector::LandDetector,
    /// Crash detection, and when the last crash was detected (sensor time [µs]).
    pub(crate) crash: crate::crash_check::CrashCheck,
    pub(crate) crash_at_us: Option<u64>,
    /// Climb rate from the barometer alone (the blind descent's vertical speed).
    pub(crate) baro_climb: crate::baro_climb::BaroClimb,
    pub(crate) mission_finished_sent: bool,
    /// `CoreCommand::StartAt`: sensor time [µs] of the deterministic start (None: none, or done),
    /// and why it was refused.
    pub(crate) start_at_us: Option<u64>,
    pub(crate) start_refused: Option<String>,
    /// The altitude floor (FENCE_ALT_MIN) counts: climbed above it since arming (`supervise_alt_floor`).
    pub(crate) floor_armed: bool,
    /// The touchdown in progress ends the mission (MissionFinished on touchdown).
    pub(crate) landing_mission: bool,
    pub(crate) last_reached: Option<u16>,
    pub(crate) in_maneuver: Option<u16>,
    /// The navigation pre-arm checks have passed once (see `CoreStatus::home_set`).
    pub(crate) home_set: bool,
    /// Accumulated shift of the path by re-anchoring (7.3), bled off in guided flight.
    pub(crate) anchor_offset_m: Vector3<f64>,
    /// Position hold point (NED [m]) and heading [rad] of the Hold trajectory, which the sticks
    /// move in LOITER / POSHOLD (`stick_reposition`).
    pub(crate) hold_target: Option<([f64; 3], f64)>,
    /// Sensor time of the last stick input [µs] (stale sticks do not move the hold point).
    pub(crate) sticks_time_us: u64,
    /// Target of the last GUIDED reposition (NED [m], yaw [rad] or NaN): a setpoint stream
    /// repeating it changes nothing.
    pub(crate) goto_target: Option<([f64; 3], f64)>,
    /// Heading the weathervane added to the current hold (reset with every new trajectory).
    pub(crate) vane: crate::weathervane::WeatherVane,
    /// Wind from the attitude the loops need (WIND_COV).
    wind: crate::wind_estimate::WindEstimate,
    /// A hold out of bank (the attitude correction at its limit): warned once per episode.
    hold_limit: crate::hold_limit::HoldLimit,
    /// The guidance's attitude correction was at its limit in the last `fly_reference`.
    att_corr_saturated: bool,
    /// Guidance fading back in after a maneuver (weighted re-anchoring active).
    pub(crate) fading_out: bool,
    /// Thrust-trim ratio for the open-loop collective (COL_TRIM_*).
    pub(crate) col_trim_ratio: f64,
    pub(crate) sticks: [f64; 4],
    pub(crate) gcs_loss_action: GcsLossAction,
    pub(crate) failsafe: FailsafeFlags,
    pub(crate) ekf_bad_s: f64,
    pub(crate) speed_m_s: f64,
    pub(crate) time_us: u64,
    pub(crate) started: bool,
    pub(crate) actuators: ActuatorCmd,
    pub(crate) reference: Option<Reference>,
    /// q_ref commanded to the attitude loop this tick.
    pub(crate) q_ref: UnitQuaternion<f64>,
    pub(crate) nav_out: NavControllerOutput,
    /// Debugging aid only: a navigation solution that replaces the EKF's for the next step.
    pub(crate) nav_override: Option<NavSolution>,
    /// Measurement switch: the EKF runs without the reference-rate aid (see `measure_without_rate_aid`).
    rate_aid_off: bool,
    pub(crate) events: Vec<CoreEvent>,
    /// Identification sweep in progress (thesis 5.2) and what it added this tick.
    pub(crate) ident: Option<crate::ident::Chirp>,
    pub(crate) ident_status: Option<IdentStatus>,
    /// Geofence zones, settings and breach state (checked every step, `fence_action`).
    pub(crate) fence: crate::geofence::Geofence,
    /// Rally points (local NED) RTL may return to instead of home.
    pub(crate) rally_ned_m: Vec<[f64; 3]>,
    /// Rotor speed control (H_RSC_*) and an AUTO start waiting for its run-up.
    pub(crate) rsc: crate::rsc::Rsc,
    pub(crate) auto_after_runup: bool,
    /// Engine failure detection from the RPM reading, and this tick's reading [rpm].
    pub(crate) engine_out: crate::autorotation::EngineOutDetector,
    pub(crate) rpm_this_tick: Option<f64>,
    /// Where the last autorotation glided to.
    pub(crate) ar_site: Option<crate::autorotation::ArSite>,
}

impl FlightCore {
    pub fn new(cfg: CoreConfig, params: &HeliParams, controllers: ControllerSet) -> Result<Self, CoreError> {
        validate_config(&cfg)?;
        let cfg_rsc = cfg.rsc;
        let loops = Loops::from_set(&controllers, cfg.dt_s)?;
        let bad = |name: &str, reason: String| CoreError::BadController { name: name.into(), reason };
        let guidance = Guidance::new(GuidanceConfig::default(), loops.pos, loops.vel).map_err(|r| bad("guidance", r))?;
        let attitude = AttitudeController::new(AttitudeConfig::from_params(params), loops.roll, loops.pitch, loops.yaw)
            .map_err(|r| bad("attitude", r))?;
        let heave = HeaveController::new(loops.heave, params.servo.limit).map_err(|r| bad("heave", r))?;
        // A bad EKF configuration (airframe sensor values) is refused, never a panic.
        let ekf = Ekf::try_new(EkfConfig::from_params(params), cfg.home).map_err(|e| CoreError::BadConfig { key: "ekf", reason: e.to_string() })?;
        Ok(Self {
            hover_col: NominalControls::new(params).hover_col(false),
            maneuver: crate::maneuver_tracking::ManeuverTracking::new(Default::default(), params),
            sticks_ref: StickReference::new(cfg.limits.stick_max_tilt_rad, cfg.limits.stick_max_rate_rad_s, cfg.dt_s),
            gcs_loss_action: cfg.failsafe.gcs_loss_action,
            speed_m_s: cfg.limits.cruise_speed_m_s,
            cfg,
            params: params.clone(),
            compile_env: akro_traj::Envelope::default().with_cruise_limit(params),
            nav: ekf.solution(),
            ekf,
            guidance,
            attitude,
            heave,
            mode: FlightMode::Stabilize,
            armed: false,
            landed: LandedState::OnGround,
            activity: Activity::Ground,
            mission: None,
            mission_items: None,
            mission_current: None,
            item_targets: Vec::new(),
            ground_z: None,
            land: Default::default(),
            crash: Default::default(),
            crash_at_us: None,
            baro_climb: Default::default(),
            mission_finished_sent: false,
            floor_armed: false,
            start_at_us: None,
            start_refused: None,
            landing_mission: false,
            last_reached: None,
            in_maneuver: None,
            home_set: false,
            anchor_offset_m: Vector3::zeros(),
            hold_target: None,
            sticks_time_us: 0,
            goto_target: None,
            vane: Default::default(),
            wind: Default::default(),
            hold_limit: Default::default(),
            att_corr_saturated: false,
            fading_out: false,
            col_trim_ratio: 1.0,
            sticks: [0.0; 4],
            failsafe: FailsafeFlags::default(),
            ekf_bad_s: 0.0,
            time_us: 0,
            started: false,
            actuators: ActuatorCmd::default(),
            reference: None,
            q_ref: UnitQuaternion::identity(),
            nav_out: NavControllerOutput::default(),
            nav_override: None,
            rate_aid_off: false,
            events: Vec::new(),
            ident: None,
            ident_status: None,
            fence: crate::geofence::Geofence::default(),
            rally_ned_m: Vec::new(),
            rsc: crate::rsc::Rsc::new(cfg_rsc),
            auto_after_runup: false,
            engine_out: Default::default(),
            rpm_this_tick: None,
            ar_site: None,
        })
    }

    /// One control tick; the frame's timestamp is the clock.
    pub fn step(&mut self, frame: &SensorFrame) -> ActuatorCmd {
        // 0. Clock: frames must advance in time (a repeated or older frame is ignored).
        if self.started && frame.time_us <= self.time_us {
            return self.actuators;
        }
        self.started = true;
        self.time_us = frame.time_us;
        if let Some(rpm) = frame.rpm {
            self.rsc.on_rpm(rpm, frame.time_us);
        }
        self.rpm_this_tick = frame.rpm.map(f64::from);
        // 1. Navigation: EKF predict + fusion; while the gyro clips, the reference rate aids it.
        let aid = self.reference.filter(|_| !self.rate_aid_off).map(|r| RateAid {
            omega_b_rad_s: r.omega_b_rad_s,
        });
        self.ekf.update(frame, aid.as_ref());
        if let Some(b) = frame.baro {
            self.baro_climb.update(frame.time_us, b.pressure_alt_m as f64);
        }
        self.nav = match self.nav_override.take() {
            Some(n) => n,
            None => self.ekf.solution(),
        };
        // 2. Supervision: EKF failsafe (may switch the activity).
        self.supervise_nav();
        if !self.home_set && self.nav_settled() {
            self.home_set = true;
        }
        // 2a. Geofence on the EKF position (a new breach may switch to RTL/LAND).
        self.supervise_fence();
        // 2b. The altitude floor of AUTO/GUIDED flight (FENCE_ALT_MIN).
        self.supervise_alt_floor();
        // 2c. Engine failure in flight: autorotation (AROT_ENABLE).
        self.supervise_engine();
        // 3–5. Reference → guidance → attitude/heave control, per activity.
        let u = match self.activity {
            Activity::Ground => self.fly_ground(),
            Activity::Traj { .. } => {
                self.stick_reposition();
                self.fly_trajectory()
            }
            Activity::Touchdown { .. } => self.fly_touchdown(),
            Activity::Stick => self.fly_sticks(),
            Activity::Bypass => {
                self.reference = None;
                // Landed state from height, as in the other pilot modes (an identification sweep
                // in bypass needs to know the helicopter is in the air).
                let airborne = self.nav.valid.pos_vert && self.nav.pos_ned_m.z < -0.5;
                self.set_landed(if airborne { LandedState::InAir } else { LandedState::OnGround });
                bypass(self.sticks)
            }
            Activity::BlindDescent { .. } => self.fly_blind_descent(),
            Activity::Autorotation(_) => self.fly_autorotation(),
        };
        // 5a. Crash check (ArduPilot's): far off the attitude reference while at rest.
        let u = if self.crash_detected() { [0.0; 4] } else { u };
        // 6. Actuators: clipped to the servo range; NaN can never reach a servo. On the skids the
        // collective is slewed (spool-up/down), never stepped.
        let mut u = u;
        if self.armed && self.landed == LandedState::OnGround && !matches!(self.activity, Activity::Bypass) {
            let prev = self.actuators.d_col as f64;
            let d = GROUND_COL_SLEW_PER_S * self.cfg.dt_s;
            u[2] = u[2].clamp(prev - d, prev + d);
        }
        // 6a. Identification sweep: u = u_mode + Δu on one channel (eq. 5.4), before the clip.
        self.ident_status = self.ident_tick();
        if let Some(s) = self.ident_status {
            u[s.channel.index()] += s.delta_u;
        }
        let lim = self.params.servo.limit;
        let clip = |v: f64| if v.is_finite() { v.clamp(-lim, lim) as f32 } else { 0.0 };
        self.actuators = ActuatorCmd {
            d_lat: clip(u[0]),
            d_lon: clip(u[1]),
            d_col: clip(u[2]),
            d_yaw: clip(u[3]),
            motor: None,
        };
        // 6b. Rotor speed control: the motor output, the run-up (rsc.rs).
        self.rotor_tick();
        // 7. The deterministic start, after this step's commands (as a GCS's between two steps).
        self.scheduled_start();
        self.actuators
    }

    pub fn status(&self) -> CoreStatus {
        CoreStatus {
            time_us: self.time_us,
            mode: self.mode,
            armed: self.armed,
            landed: self.landed,
            nav: crate::nav_view::nav_state(&self.nav),
            ekf: crate::nav_view::ekf_health(&self.ekf.status(), &self.nav),
            reference: self.reference.map(|r| ReferenceState { reference: r, q_ref: quat_array(&self.q_ref) }),
            actuators: self.actuators,
            mission_current: self.mission_current,
            mission_items: self.mission_items.as_ref().map_or(0, |m| m.len() as u16),
            prearm: self.prearm_report(),
            failsafe: self.failsafe,
            nav_controller: self.nav_out,
            home: self.cfg.home,
            home_set: self.home_set,
            speed_setpoint_m_s: self.speed_m_s,
            ident: self.ident_status,
            fence: self.fence.status(),
            wind: self.wind,
            rotor: self.rsc.status(self.time_us),
            autorotation: match &self.activity {
                Activity::Autorotation(a) => Some(a.phase()),
                _ => None,
            },
        }
    }

    /// The identification sweep this tick (None when off); cheaper than `status()`, for the
    /// per-tick identification log.
    pub fn ident_status(&self) -> Option<IdentStatus> {
        self.ident_status
    }

    /// DEBUGGING AID (truth-fed navigation in simulation): the next `step` uses `nav` instead of
    /// the EKF solution. Never used by the product or the acceptance tests.
    #[doc(hidden)]
    pub fn debug_override_nav(&mut self, nav: NavSolution) {
        self.nav_override = Some(nav);
    }

    /// MEASUREMENT AID (simulation): while `off`, the EKF gets no reference-rate aid while the
    /// gyro clips, to measure what the aid buys. Never used by the product.
    #[doc(hidden)]
    pub fn measure_without_rate_aid(&mut self, off: bool) {
        self.rate_aid_off = off;
    }

    /// The EKF's own status and counters (gyro clipped / aided samples, rejections).
    pub fn ekf_status(&self) -> akro_nav::EkfStatus {
        self.ekf.status()
    }

    pub fn take_events(&mut self) -> Vec<CoreEvent> {
        std::mem::take(&mut self.events)
    }

    // ----- activities ---------------------------------------------------------------------

    fn fly_ground(&mut self) -> [f64; 4] {
        self.reset_loops();
        self.reference = None;
        [0.0; 4]
    }

    /// The autonomous path: trajectory → guidance (7.4) → attitude (7.5) / heave (7.6).
    /// LOITER / POSHOLD with stick input (ArduCopter's loiter: the pilot repositions with the
    /// sticks): roll/pitch deflection beyond the dead band moves the hold point at up to
    /// STICK_HOLD_SPEED_M_S in the heading frame; centred sticks hold where the point is. Sticks
    /// older than STICK_TIMEOUT_US (a client that stopped sending) count as centred.
    fn stick_reposition(&mut self) {
        let holding = matches!(self.activity, Activity::Traj { purpose: Purpose::Hold, .. });
        if !holding || !matches!(self.mode, FlightMode::Loiter | FlightMode::PosHold) {
            return;
        }
        let Some((mut p, yaw)) = self.hold_target else { return };
        if self.time_us.saturating_sub(self.sticks_time_us) > STICK_TIMEOUT_US {
            return;
        }
        let dead = |x: f64| if x.abs() < STICK_DEAD_BAND { 0.0 } else { (x - STICK_DEAD_BAND * x.signum()) / (1.0 - STICK_DEAD_BAND) };
        // Stick pitch forward is negative (nose down), roll right positive.
        let (fwd, right) = (-dead(self.sticks[1]), dead(self.sticks[0]));
        if fwd == 0.0 && right == 0.0 {
            return;
        }
        let (c, sn) = (yaw.cos(), yaw.sin());
        let d = STICK_HOLD_SPEED_M_S * self.cfg.dt_s;
        p[0] += d * (fwd * c - right * sn);
        p[1] += d * (fwd * sn + right * c);
        let inverted = self.reference.map_or(false, |r| r.inverted);
        let gen = TrajectoryGenerator::hover_at(p, yaw, inverted, &self.params, self.cfg.dt_s);
        self.activity = Activity::Traj { gen: Box::new(gen), purpose: Purpose::Hold };
        self.hold_target = Some((p, yaw));
    }

    fn fly_trajectory(&mut self) -> [f64; 4] {
        let (pos, vel) = (self.nav.pos_ned_m, self.nav.vel_ned_m_s);
        let Activity::Traj { gen, purpose } = &mut self.activity else {
            unreachable!()
        };
        let purpose = *purpose;
        // Trajectory generator: CalculateS from the estimate (7.7–7.17), R*(s).
        let r = gen.step(pos.into(), vel.into());
        let reached = gen.reached_items();
        let finished = gen.finished();
        // Re-anchor the path at the helicopter once a maneuver is over (7.3): while the guidance
        // fades back in, the path is pulled onto the helicopter with weight f_akro, so that at
        // f_akro = 0 it starts from where the helicopter is, smoothly.
        let maneuver_over = self.in_maneuver.is_some() && !r.aerobatic && r.f_akro < 1.0;
        if maneuver_over {
            self.fading_out = true;
        }
        if self.fading_out && r.f_akro > 0.0 && !r.aerobatic {
            let shift = (pos - Vector3::from(r.pos_ned_m)) * r.f_akro;
            gen.reanchor((Vector3::from(r.pos_ned_m) + shift).into());
            self.anchor_offset_m += shift;
        } else if r.f_akro == 0.0 && self.anchor_offset_m.norm() > 1e-3 {
            self.fading_out = false;
            // Once guided again, bleed the shift off so that the mission's absolute waypoints and
            // planned heights are met (see `anchor_bleed_step`).
            let tau_h = if finished { ANCHOR_BLEED_END_TAU_S } else { ANCHOR_BLEED_TAU_S };
            let step = anchor_bleed_step(&self.anchor_offset_m, tau_h, self.cfg.dt_s);
            gen.reanchor((Vector3::from(r.pos_ned_m) + step).into());
            self.anchor_offset_m += step;
        }
        self.track_items(&r, &reached, finished, purpose, maneuver_over);
        if !matches!(self.activity, Activity::Traj { .. }) {
            // track_items switched to touchdown: fly that this tick.
            return self.fly_touchdown();
        }
        if self.landed == LandedState::OnGround {
            // Still on the skids before the takeoff: the ground holds the attitude, so the loops
            // would only wind up against it and kick at lift-off (dynamic rollover). Nominal
            // controls only, loop states held at zero.
            self.reset_loops();
            self.reference = Some(r);
            return r.u_nom;
        }
        // Weathervane in a hold: the roll the loops added last tick turns the nose (off: gain 0).
        let holding = crate::weathervane::WeatherVane::holding(&r) && self.landed == LandedState::InAir;
        let fb_roll = self.reference.map_or(0.0, |p| (q_nom_eb(&p).inverse() * self.q_ref).euler_angles().0);
        self.vane.update(self.cfg.limits.weathervane_gain, holding, fb_roll, self.cfg.dt_s);
        let lim = &self.cfg.limits;
        let hold_gain = if holding { lim.hold_vel_gain } else { 1.0 };
        let step = (lim.hold_vel_gain - 1.0).abs().max(1e-9) * self.cfg.dt_s / LimitsConfig::HOLD_VEL_GAIN_RAMP_S;
        self.guidance.set_vel_gain(hold_gain, step);
        let r = self.vane.apply(&r);
        let u = self.fly_reference(&r, None);
        let vane_on = self.cfg.limits.weathervane_gain > 0.0;
        if let Some(t) = self.hold_limit.update(holding, self.att_corr_saturated, vane_on, self.cfg.dt_s) {
            self.text(severity::WARNING, t);
        }
        // Wind estimate in steady guided flight (the attitude the loops need against the law's).
        if phase(&r) == Phase::Flight && !r.aerobatic && !r.inverted && r.f_akro == 0.0 && self.landed == LandedState::InAir {
            self.wind.update(&self.params.tilt, &q_nom_eb(&r), &self.q_ref, r.vel_ned_m_s, self.cfg.dt_s);
        }
        u
    }

    /// Guidance + attitude + heave on one reference sample. `w_ref_override` replaces the heave
    /// loop's velocity reference (touchdown, blind descent).
    pub(crate) fn fly_reference(&mut self, r: &Reference, w_ref_override: Option<f64>) -> [f64; 4] {
        let q_nom_eb = q_nom_eb(r);
        let mut g = self.guidance.update(r, self.nav.pos_ned_m.into(), self.nav.vel_ned_m_s.into());
        // Open-loop collective of the aerobatic phases, corrected by the thrust-trim ratio the
        // heave loop needed in guided flight before (see `col_trim_ratio`), faded in with f_akro.
        let f = r.f_akro.clamp(0.0, 1.0);
        let mut u_col_nom = r.u_nom[2] * (1.0 + f * (self.col_trim_ratio - 1.0));
        let mut omega_ref_b_rad_s = r.omega_b_rad_s;
        let mut u_nom_att = [r.u_nom[0], r.u_nom[1], r.u_nom[3]];
        // Guidance through the maneuver (issue 16), faded in with f_akro as the above fades out.
        if self.cfg.limits.maneuver_tracking && w_ref_override.is_none() {
            let t = self.maneuver.update(r, self.nav.pos_ned_m.into(), self.nav.vel_ned_m_s.into(), u_col_nom, self.cfg.dt_s);
            g.q_ref *= t.dq;
            // The planned rotation seen from the corrected body axes (a 0.3 rad pitch correction
            // in a 2 rad/s roll is otherwise a 0.6 rad/s yaw-rate error).
            omega_ref_b_rad_s = (t.dq.inverse() * Vector3::from(r.omega_b_rad_s) + Vector3::from(t.omega_b_rad_s)).into();
            u_col_nom += t.d_col;
            u_nom_att[0] += t.d_cyclic[0];
            u_nom_att[1] += t.d_cyclic[1];
        }
        // Scheduling from the reference velocity in body axes (7.5.3), never from the estimate.
        let vb = ned_to_body(&q_nom_eb, r.vel_ned_m_s);
        let a = self.attitude.update(&AttitudeInput {
            q_ref: g.q_ref,
            omega_ref_b_rad_s,
            q_eb_hat: self.nav.q_eb,
            omega_b_hat_rad_s: self.nav.omega_b_rad_s.into(),
            vel_ref_b_m_s: [vb[0], vb[1]],
            u_nom: u_nom_att,
        });
        let regime = if r.aerobatic {
            HeaveRegime::Aerobatic
        } else if r.inverted {
            HeaveRegime::Inverted
        } else {
            HeaveRegime::Regular
        };
        let h = self
            .heave
            .update(w_ref_override.unwrap_or(g.w_ref_m_s), g.w_hat_m_s, r.f_akro, regime, u_col_nom);
        if f == 0.0 && phase(r) == Phase::Flight && r.u_nom[2].abs() > 0.15 && !h.saturated {
            // Learn the ratio (commanded / nominal collective) in guided flight, τ = 5 s.
            let ratio = (h.d_col / r.u_nom[2]).clamp(COL_TRIM_RATIO_MIN, COL_TRIM_RATIO_MAX);
            self.col_trim_ratio += (ratio - self.col_trim_ratio) * (self.cfg.dt_s / COL_TRIM_TAU_S);
        }
        self.reference = Some(*r);
        self.q_ref = g.q_ref;
        self.att_corr_saturated = g.att_corr_saturated;
        self.update_nav_output(r, &g.q_ref, g.pos_err_x_m);
        [a.cmd[0], a.cmd[1], h.d_col, a.cmd[2]]
    }

    fn fly_touchdown(&mut self) -> [f64; 4] {
        let Activity::Touchdown { pos_ned_m, yaw_rad } = self.activity else {
            unreachable!()
        };
        let z = self.nav.pos_ned_m.z;
        let r = hover_sample(
            [pos_ned_m[0], pos_ned_m[1], z],
            yaw_rad,
            self.hover_col,
            [0.0, 0.0, TOUCHDOWN_SPEED_M_S],
            MoveKind::Land,
        );
        // The ground stops the commanded descent and carries the weight, or the skids hit it:
        // that is the touchdown. The collective is cut at once so the skids cannot bounce.
        let i = self.land_inputs(Some(self.ground_z.unwrap_or(0.0)));
        if self.land.update(&i, self.cfg.dt_s).is_some() {
            self.touched_down();
            return [0.0; 4];
        }
        self.fly_reference(&r, Some(TOUCHDOWN_SPEED_M_S))
    }

    fn fly_blind_descent(&mut self) -> [f64; 4] {
        let Activity::BlindDescent { yaw_rad } = self.activity else {
            unreachable!()
        };
        let rate = self.cfg.failsafe.ekf_fail_descent_m_s;
        let q = yaw_quat(yaw_rad);
        self.q_ref = q;
        // Attitude level (position loops cannot be trusted); the heave loop holds the descent
        // rate on whatever vertical velocity the filter still has.
        let a = self.attitude.update(&AttitudeInput {
            q_ref: q,
            omega_ref_b_rad_s: [0.0; 3],
            q_eb_hat: self.nav.q_eb,
            omega_b_hat_rad_s: self.nav.omega_b_rad_s.into(),
            vel_ref_b_m_s: [0.0; 2],
            u_nom: [0.0; 3],
        });
        // The barometer's own climb rate: the filter's vertical velocity is what failed when the
        // innovations did (a failing accelerometer integrates into it).
        let baro_vz = self.baro_climb.vz_ned_m_s(self.time_us);
        let w_hat = baro_vz.unwrap_or(self.nav.vel_ned_m_s.z);
        let col = if baro_vz.is_some() || self.nav.valid.velocity || self.nav.valid.pos_vert {
            self.heave.update(rate, w_hat, 0.0, HeaveRegime::Regular, self.hover_col).d_col
        } else {
            // No vertical information at all: slightly below hover collective, open loop.
            0.9 * self.hover_col
        };
        self.reference = None;
        // The home's ground when the vertical position is still trusted; the barometer's speed.
        let ground = self.nav.valid.pos_vert.then_some(0.0);
        let mut i = self.land_inputs(ground);
        i.vz_ned_m_s = baro_vz.or(i.vz_ned_m_s);
        if self.land.update(&i, self.cfg.dt_s).is_some() {
            self.touched_down();
            return [0.0; 4];
        }
        [a.cmd[0], a.cmd[1], col, a.cmd[2]]
    }

    /// What the land detector reads now, with the ground the landing expects at NED z
    /// `ground_z` (`None`: unknown).
    pub(crate) fn land_inputs(&self, ground_z: Option<f64>) -> crate::land_detector::LandInputs {
        let v = self.nav.valid;
        crate::land_detector::LandInputs {
            vz_ned_m_s: v.velocity.then_some(self.nav.vel_ned_m_s.z),
            specific_force_up_m_s2: -self.nav.accel_b_m_s2.z,
            col_cmd: self.actuators.d_col as f64,
            hover_col: self.hover_col,
            height_above_ground_m: ground_z.filter(|_| v.pos_vert).map(|g| g - self.nav.pos_ned_m.z),
        }
    }

    fn fly_sticks(&mut self) -> [f64; 4] {
        let s = self.sticks;
        let o = if self.mode == FlightMode::Acro {
            self.sticks_ref.acro(s)
        } else {
            self.sticks_ref.stabilize(s)
        };
        let col = collective_from_throttle(s[2], self.hover_col);
        // On the ground with the throttle down, keep the loops from winding up against the skids.
        let grounded = s[2] < 0.1 && self.landed == LandedState::OnGround;
        if grounded {
            self.attitude.reset();
            self.sticks_ref.reset(&self.nav.q_eb);
        }
        let vb = ned_to_body(&self.nav.q_eb, self.nav.vel_ned_m_s.into());
        let a = self.attitude.update(&AttitudeInput {
            q_ref: o.q_ref,
            omega_ref_b_rad_s: o.omega_ref_b_rad_s,
            q_eb_hat: self.nav.q_eb,
            omega_b_hat_rad_s: self.nav.omega_b_rad_s.into(),
            vel_ref_b_m_s: [vb[0], vb[1]],
            u_nom: [0.0; 3],
        });
        self.reference = None;
        // Landed state from height (pilot modes have no takeoff/land phases).
        let airborne = self.nav.valid.pos_vert && self.nav.pos_ned_m.z < -0.5;
        self.set_landed(if airborne { LandedState::InAir } else { LandedState::OnGround });
        if grounded {
            return [0.0, 0.0, col, 0.0];
        }
        [a.cmd[0], a.cmd[1], col, a.cmd[2]]
    }

    // ----- supervision --------------------------------------------------------------------

    /// Why a sweep may not run now (None: it may). Checked at the start and every tick.
    pub(crate) fn ident_blocker(&self) -> Option<&'static str> {
        if !self.armed {
            Some("disarmed")
        } else if self.landed == LandedState::OnGround {
            Some("on the ground")
        } else if matches!(self.mode, FlightMode::Land | FlightMode::Rtl) {
            Some("landing (LAND/RTL)")
        } else if self.failsafe.ekf || self.failsafe.gcs_link {
            Some("failsafe active")
        } else if self.in_maneuver.is_some() || self.reference.is_some_and(|r| r.f_akro > 0.0 || r.aerobatic) {
            Some("maneuver (f_akro > 0)")
        } else {
            None
        }
    }

    /// One tick of the identification sweep: abort it when it may no longer run, finish it at
    /// 2·t1, else its Δu for this tick.
    fn ident_tick(&mut self) -> Option<IdentStatus> {
        let channel = self.ident.as_ref()?.config().channel;
        if let Some(reason) = self.ident_blocker() {
            self.ident_abort(reason);
            return None;
        }
        let chirp = self.ident.as_mut()?;
        let elapsed_s = chirp.elapsed_s();
        match chirp.update() {
            crate::ident::ChirpOutput::Running(delta_u) => Some(IdentStatus {
                channel,
                delta_u,
                elapsed_s,
                duration_s: chirp.config().duration_s(),
            }),
            crate::ident::ChirpOutput::Done => {
                self.ident = None;
                self.events.push(CoreEvent::IdentFinished { channel });
                None
            }
        }
    }

    /// Stop the sweep (if one runs) with an `IdentAborted` event.
    pub(crate) fn ident_abort(&mut self, reason: &str) {
        if let Some(c) = self.ident.take() {
            self.ident_status = None;
            self.events.push(CoreEvent::IdentAborted { channel: c.config().channel, reason: reason.to_string() });
        }
    }

    /// The crash check of this step; a crash disarms (collective cut) and locks arming.
    fn crash_detected(&mut self) -> bool {
        let controlled = matches!(
            self.activity,
            Activity::Traj { .. } | Activity::Touchdown { .. } | Activity::BlindDescent { .. } | Activity::Autorotation(_)
        );
        let checking = self.armed && controlled && self.in_maneuver.is_none() && self.landed != LandedState::OnGround;
        let g = akro_params::G_M_S2;
        if !self.crash.update(checking, &self.q_ref, &self.nav.q_eb, &self.nav.accel_b_m_s2, g, self.cfg.dt_s) {
            return false;
        }
        let err = self.q_ref.angle_to(&self.nav.q_eb).to_degrees();
        self.text(severity::CRITICAL, format!("Crash: disarming (attitude {err:.0} deg off its reference for 2 s, at rest)"));
        self.crash_at_us = Some(self.time_us);
        self.crash.reset();
        self.on_the_skids();
        true
    }

    /// EKF consistency (FS_EKF_THRESH): two of the velocity, horizontal position and compass
    /// innovation test ratios at or over the threshold (ArduPilot's EKF failsafe test).
    pub(crate) fn ekf_inconsistent(&self) -> bool {
        let v = self.ekf.status().ekf_status_report_variances();
        let t = self.cfg.failsafe.ekf_variance_threshold;
        [v[0], v[1], v[3]].iter().filter(|&&x| x as f64 >= t).count() >= 2
    }

    fn supervise_nav(&mut self) {
        let navigated = matches!(self.activity, Activity::Traj { .. } | Activity::Touchdown { .. });
        let v = self.nav.valid;
        let ok = v.attitude && v.velocity && v.pos_horiz && v.pos_vert && !self.ekf_inconsistent();
        self.ekf_bad_s = if ok { 0.0 } else { self.ekf_bad_s + self.cfg.dt_s };
        if navigated && self.ekf_bad_s >= self.cfg.failsafe.ekf_fail_delay_s && !self.failsafe.ekf {
            self.failsafe.ekf = true;
            self.events.push(CoreEvent::FailsafeTriggered(FailsafeKind::Ekf));
            let why = if self.ekf_inconsistent() { "innovations over FS_EKF_THRESH" } else { "navigation invalid" };
            self.text(severity::CRITICAL, format!("EKF failsafe: {why}, levelling and descending"));
            let yaw = heading_rad(&self.nav.q_eb);
            self.set_mode_event(FlightMode::Land);
            self.activity = Activity::BlindDescent { yaw_rad: yaw };
            self.land = crate::land_detector::LandDetector::cautious();
            self.set_landed(LandedState::Landing);
        } else if self.failsafe.ekf && ok {
            self.failsafe.ekf = false;
            self.events.push(CoreEvent::FailsafeCleared(FailsafeKind::Ekf));
            if matches!(self.activity, Activity::BlindDescent { .. }) {
                // Navigation is back: land properly at this point.
                self.text(severity::WARNING, "EKF recovered: landing here".into());
                if let Err(e) = self.start_land() {
                    self.text(severity::ERROR, format!("EKF recovered but landing failed: {}", e.reason));
                }
            }
        }
    }

    fn track_items(&mut self, r: &Reference, reached: &[u16], finished: bool, purpose: Purpose, maneuver_over: bool) {
        self.landing_mission = purpose == Purpose::Mission;
        if purpose == Purpose::Mission {
            for &seq in reached {
                self.events.push(CoreEvent::ItemReached(seq));
                self.last_reached = Some(seq);
            }
            if let Some(seq) = r.item_seq {
                if self.mission_current != Some(seq) {
                    self.mission_current = Some(seq);
                    self.events.push(CoreEvent::MissionCurrent(seq));
                }
            }
            if finished && !self.mission_finished_sent {
                self.mission_finished_sent = true;
                self.events.push(CoreEvent::MissionFinished);
                self.text(severity::INFO, "Mission finished".into());
            }
        }
        if r.aerobatic && self.in_maneuver.is_none() {
            let seq = r.item_seq.unwrap_or(0);
            self.in_maneuver = Some(seq);
            self.events.push(CoreEvent::ManeuverStarted { item_seq: seq });
        }
        if maneuver_over {
            if let Some(seq) = self.in_maneuver.take() {
                self.events.push(CoreEvent::ManeuverFinished { item_seq: seq });
            }
        }
        match phase(r) {
            Phase::Takeoff => self.set_landed(LandedState::TakingOff),
            Phase::Land => {
                self.set_landed(LandedState::Landing);
                // Last half metre of the planned descent, or the skids already touched: finish
                // on the skids (the planned ground height carries the barometer's error).
                let ground_z = self.ground_z.unwrap_or(0.0);
                if r.pos_ned_m[2] > ground_z - 0.5 || self.land.impact(&self.land_inputs(Some(ground_z))) {
                    let yaw = heading_rad(&q_nom_eb(r));
                    self.activity = Activity::Touchdown {
                        pos_ned_m: r.pos_ned_m,
                        yaw_rad: yaw,
                    };
                    self.land.reset();
                }
            }
            Phase::Ground => {
                if self.landed == LandedState::Landing {
                    // The trajectory reached the ground: finish on the skids.
                    let yaw = heading_rad(&q_nom_eb(r));
                    self.activity = Activity::Touchdown {
                        pos_ned_m: r.pos_ned_m,
                        yaw_rad: yaw,
                    };
                    self.land.reset();
                }
            }
            Phase::Flight | Phase::Aerobatic => self.set_landed(LandedState::InAir),
        }
    }

    pub(crate) fn touched_down(&mut self) {
        self.text(severity::INFO, "Touchdown: disarming".into());
        self.on_the_skids();
    }

    /// Disarmed on the ground after a landing (or a crash): the mission's landing item done,
    /// the loops reset, LAND/RTL back to LOITER.
    fn on_the_skids(&mut self) {
        if self.landing_mission && matches!(self.activity, Activity::Touchdown { .. }) {
            // The mission ended with its landing: its last item is done.
            if let Some(&(last, _)) = self.item_targets.last() {
                if self.last_reached != Some(last) {
                    self.events.push(CoreEvent::ItemReached(last));
                    self.last_reached = Some(last);
                }
            }
            if !self.mission_finished_sent {
                self.mission_finished_sent = true;
                self.events.push(CoreEvent::MissionFinished);
                self.text(severity::INFO, "Mission finished".into());
            }
        }
        self.landing_mission = false;
        self.activity = Activity::Ground;
        self.set_landed(LandedState::OnGround);
        self.failsafe.ekf = false;
        if self.armed {
            self.armed = false;
            self.events.push(CoreEvent::Disarmed);
        }
        // LAND and RTL cannot be armed in: once they have put the helicopter on its skids, the
        // vehicle waits in LOITER (position hold, armable), as PX4 returns to Hold, so that a
        // ground station can arm and take off again without a mode change of its own.
        if matches!(self.mode, FlightMode::Land | FlightMode::Rtl | FlightMode::Autorotate) {
            self.set_mode_event(FlightMode::Loiter);
        }
        self.reset_loops();
    }

    pub(crate) fn reset_loops(&mut self) {
        self.guidance.reset();
        self.maneuver.reset();
        self.attitude.reset();
        self.heave.reset();
        self.in_maneuver = None;
    }

    pub(crate) fn set_landed(&mut self, l: LandedState) {
        if self.landed != l {
            self.landed = l;
            self.events.push(CoreEvent::LandedChanged(l));
        }
    }

    pub(crate) fn set_mode_event(&mut self, m: FlightMode) {
        if self.mode != m {
            self.mode = m;
            self.events.push(CoreEvent::ModeChanged(m));
        }
    }

    pub(crate) fn text(&mut self, severity: u8, text: String) {
        self.events.push(CoreEvent::StatusText { severity, text });
    }

    fn update_nav_output(&mut self, r: &Reference, q_ref: &UnitQuaternion<f64>, pos_err_x: [f64; 3]) {
        let e = euler_zyx(q_ref);
        let p = self.nav.pos_ned_m;
        let v = Vector3::from(r.vel_ned_m_s);
        let target = self.current_target().unwrap_or(r.pos_ned_m);
        let (dn, de) = (target[0] - p.x, target[1] - p.y);
        let speed_est = self.nav.vel_ned_m_s.xy().norm();
        self.nav_out = NavControllerOutput {
            nav_roll_rad: e[0],
            nav_pitch_rad: e[1],
            nav_bearing_rad: if v.xy().norm() > 0.5 {
                v.y.atan2(v.x)
            } else {
                heading_rad(&q_nom_eb(r))
            },
            target_bearing_rad: if dn.hypot(de) > 0.5 {
                de.atan2(dn)
            } else {
                heading_rad(&q_nom_eb(r))
            },
            wp_dist_m: dn.hypot(de),
            alt_error_m: p.z - r.pos_ned_m[2],
            aspd_error_m_s: v.xy().norm() - speed_est,
            xtrack_error_m: pos_err_x[0].hypot(pos_err_x[1]),
        };
    }

    /// End point of the current mission item (for NAV_CONTROLLER_OUTPUT wp_dist).
    fn current_target(&self) -> Option<[f64; 3]> {
        let seq = self.reference.and_then(|r| r.item_seq)?;
        self.item_targets.iter().find(|(s, _)| *s == seq).map(|(_, p)| *p)
    }
}

/// One tick of the bleed-off of the re-anchoring shift `offset` (the step to add to it):
/// first-order towards zero, horizontal (time constant `tau_h_s`) and vertical parts each with
/// their own time constant and speed limit.
fn anchor_bleed_step(offset: &Vector3<f64>, tau_h_s: f64, dt: f64) -> Vector3<f64> {
    let limited = |v: Vector3<f64>, tau: f64, max_m_s: f64| {
        let s = -v * (dt / tau);
        if s.norm() > max_m_s * dt {
            s * (max_m_s * dt / s.norm())
        } else {
            s
        }
    };
    let h = limited(Vector3::new(offset.x, offset.y, 0.0), tau_h_s, ANCHOR_BLEED_MAX_M_S);
    let v = limited(Vector3::new(0.0, 0.0, offset.z), ANCHOR_BLEED_VERT_TAU_S, ANCHOR_BLEED_VERT_MAX_M_S);
    h + v
}

/// A hover reference at `pos` with heading `yaw` (touchdown, blind phases), of move `kind`.
pub(crate) fn hover_sample(pos: [f64; 3], yaw: f64, hover_col: f64, vel: [f64; 3], kind: MoveKind) -> Reference {
    let q = quat_array(&yaw_quat(yaw));
    Reference::at(Node {
        t_s: 0.0,
        pos_ned_m: pos,
        vel_ned_m_s: vel,
        acc_ned_m_s2: [0.0; 3],
        q_xe: q,
        q_eb: q,
        omega_b_rad_s: [0.0; 3],
        alpha_bx: [0.0; 3],
        u_nom: [0.0, 0.0, hover_col, 0.0],
        u_x_m_s: 0.0,
        f_akro: 0.0,
        m: ManeuverId { id: 0, kind, tol: Tolerances::default() },
        aerobatic: false,
        inverted: false,
        item_seq: None,
    })
}

fn validate_config(cfg: &CoreConfig) -> Result<(), CoreError> {
    let bad = |key: &'static str, reason: String| Err(CoreError::BadConfig { key, reason });
    if !(cfg.dt_s.is_finite() && cfg.dt_s > 0.0 && cfg.dt_s <= 0.1) {
        return bad("dt_s", format!("{} s is outside (0, 0.1]", cfg.dt_s));
    }
    let h = cfg.home;
    if !(h.lat_deg.is_finite() && h.lat_deg.abs() <= 90.0) {
        return bad("home.lat_deg", format!("{} is not a latitude", h.lat_deg));
    }
    if !(h.lon_deg.is_finite() && h.lon_deg.abs() <= 180.0) {
        return bad("home.lon_deg", format!("{} is not a longitude", h.lon_deg));
    }
    if !(h.alt_msl_m.is_finite() && (-500.0..=9000.0).contains(&h.alt_msl_m)) {
        return bad("home.alt_msl_m", format!("{} m is outside [-500, 9000]", h.alt_msl_m));
    }
    if let Err(reason) = cfg.rsc.validate() {
        return bad("rsc", reason);
    }
    let limits = cfg.limits.bounded_fields();
    let failsafe = cfg.failsafe.bounded_fields();
    if let Some((key, reason)) = crate::api::first_out_of_range(&limits).or_else(|| crate::api::first_out_of_range(&failsafe)) {
        return bad(key, reason);
    }
    let g = cfg.limits.weathervane_gain;
    if !(g.is_finite() && (0.0..=LimitsConfig::MAX_WEATHERVANE_GAIN).contains(&g)) {
        return bad("limits.weathervane_gain", format!("{g} is outside [0, {}]", LimitsConfig::MAX_WEATHERVANE_GAIN));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchor_bleed_wins_back_height_faster_than_position() {
        let dt = 0.02;
        let tau = ANCHOR_BLEED_TAU_S;
        // 12 m low and 30 m off track: height back at ≤ 2 m/s, the track at ≤ 1.5 m/s.
        let s = anchor_bleed_step(&Vector3::new(30.0, 0.0, 12.0), tau, dt);
        assert!((s.z + 2.0 * dt).abs() < 1e-12, "{s:?}");
        assert!((s.x + 1.5 * dt).abs() < 1e-12, "{s:?}");
        // Small offsets: first order, τ 2 s vertical, 10 s horizontal.
        let s = anchor_bleed_step(&Vector3::new(1.0, 0.0, 1.0), tau, dt);
        assert!((s.z + dt / 2.0).abs() < 1e-12 && (s.x + dt / 10.0).abs() < 1e-12, "{s:?}");
        // A 12 m deficit: 4 s at 2 m/s down to 4 m, then τ 2 s: 4·e⁻³ ≈ 0.2 m left after 10 s.
        let mut o = Vector3::new(0.0, 0.0, 12.0);
        for _ in 0..500 {
            o += anchor_bleed_step(&o, tau, dt);
        }
        assert!((o.z - 4.0 * (-3.0f64).exp()).abs() < 0.01, "{o:?}");
    }

    #[test]
    fn anchor_bleed_after_the_trajectory_ends_is_faster_at_the_same_speed_limit() {
        let dt = 0.02;
        // Large: the same 1.5 m/s either way.
        let s = anchor_bleed_step(&Vector3::new(30.0, 0.0, 0.0), ANCHOR_BLEED_END_TAU_S, dt);
        assert!((s.x + 1.5 * dt).abs() < 1e-12, "{s:?}");
        // 5 m: 0.5 m at 1.5 m/s (1/3 s), then τ 3 s: 4.5·e⁻²⁹ᐟ⁹ ≈ 0.18 m after 10 s (τ 10 s:
        // 5·e⁻¹ ≈ 1.8 m).
        let run = |tau: f64| {
            let mut o = Vector3::new(5.0, 0.0, 0.0);
            for _ in 0..500 {
                o += anchor_bleed_step(&o, tau, dt);
            }
            o.x
        };
        let (end, leg) = (run(ANCHOR_BLEED_END_TAU_S), run(ANCHOR_BLEED_TAU_S));
        assert!((end - 4.5 * (-29.0f64 / 9.0).exp()).abs() < 0.02, "{end}");
        assert!((leg - 5.0 * (-1.0f64).exp()).abs() < 0.02, "{leg}");
    }
}
