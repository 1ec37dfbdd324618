//! Command handling of the flight core: arming, modes, takeoff/land/RTL, missions, guided
//! repositioning, sticks and failsafe settings. Every refusal says why.

use crate::api::*;
use crate::flight_core::{Activity, FlightCore, Purpose};
use crate::geometry::heading_rad;
use crate::manual::{sanitize, StickReference};
use akro_traj::{cmd, compile, compile_mission, first_flown_seq, frame, CompiledTrajectory, Envelope, MissionItem, StartState, TrajectoryGenerator};

fn deny(reason: impl Into<String>) -> CommandError {
    CommandError::new(Refusal::Denied, reason)
}
fn temp(reason: impl Into<String>) -> CommandError {
    CommandError::new(Refusal::TemporarilyRejected, reason)
}
fn failed(reason: impl Into<String>) -> CommandError {
    CommandError::new(Refusal::Failed, reason)
}

/// DO_CHANGE_SPEED as item 0 of a trajectory the core compiles itself.
fn speed_item(speed_m_s: f64) -> MissionItem {
    MissionItem {
        seq: 0,
        command: cmd::DO_CHANGE_SPEED,
        frame: frame::MISSION,
        params: [0.0, speed_m_s as f32, -1.0, 0.0],
        pos_ned_m: [f64::NAN; 3],
        autocontinue: true,
    }
}

/// GPS fixes the EKF must have fused before arming (a settled position: the mission is compiled
/// from the estimate at arming).
const PREARM_GPS_FIXES: u64 = 10;

/// Largest distance between the pose a mission was compiled from and the helicopter for the
/// mission to be started without recompiling [m].
const START_POSE_TOLERANCE_M: f64 = 3.0;

/// Why a mission was not loaded.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionLoadError {
    /// Not now (the mission is being flown).
    Busy(CommandError),
    /// The compiler refused it: item, rule, MAV_MISSION_RESULT.
    Compile(akro_traj::CompileError),
}

impl FlightCore {
    pub fn command(&mut self, c: CoreCommand) -> Result<(), CommandError> {
        if let Some(e) = self.autorotation_refuses(&c) {
            return Err(e);
        }
        match c {
            CoreCommand::Arm => self.arm(),
            CoreCommand::Disarm => {
                if !self.armed {
                    return Ok(());
                }
                if self.landed != LandedState::OnGround {
                    return Err(deny("in the air: land first (or force-disarm)"));
                }
                self.disarm();
                Ok(())
            }
            CoreCommand::ForceDisarm => {
                self.disarm();
                Ok(())
            }
            CoreCommand::SetMode(m) => self.set_mode(m),
            CoreCommand::Takeoff { alt_m } => self.takeoff(alt_m),
            CoreCommand::Land => self.set_mode(FlightMode::Land),
            CoreCommand::Rtl => self.set_mode(FlightMode::Rtl),
            CoreCommand::LoadMissionItems(items) => self.load_mission_items(items).map_err(|e| match e {
                MissionLoadError::Busy(e) => e,
                MissionLoadError::Compile(e) => failed(e.to_string()),
            }),
            CoreCommand::ClearMission => {
                self.ensure_not_flying_mission()?;
                self.mission = None;
                self.mission_items = None;
                self.mission_current = None;
                Ok(())
            }
            CoreCommand::MissionStart { first_item } => {
                if !self.armed {
                    return Err(deny("disarmed: arm first"));
                }
                if self.mission.is_none() {
                    return Err(deny("no mission loaded"));
                }
                if self.flying_mission() {
                    // Flying it already: MISSION_START 0 changes nothing (ArduPilot: accepted,
                    // the running mission goes on); MISSION_START n > 0 continues at item n.
                    return if first_item == 0 { Ok(()) } else { self.set_mission_current(first_item) };
                }
                self.select_first_item(first_item)?;
                self.set_mode(FlightMode::Auto)
            }
            CoreCommand::SetMissionCurrent(seq) => self.set_mission_current(seq),
            CoreCommand::ChangeSpeed { speed_m_s } => {
                let max = self.cfg.limits.max_speed_m_s;
                if !(speed_m_s.is_finite() && speed_m_s > 0.0 && speed_m_s <= max) {
                    return Err(failed(format!("speed {speed_m_s} m/s outside (0, {max}]")));
                }
                self.check_cruise_speed(speed_m_s)?;
                self.speed_m_s = speed_m_s;
                Ok(())
            }
            CoreCommand::Reposition { pos_ned_m, yaw_rad } => self.reposition(pos_ned_m, yaw_rad),
            CoreCommand::Sticks(s) => {
                self.sticks = sanitize(s);
                self.sticks_time_us = self.time_us;
                Ok(())
            }
            CoreCommand::GcsLink { connected } => {
                self.gcs_link(connected);
                Ok(())
            }
            CoreCommand::PlantLink { ok } => {
                self.plant_link(ok);
                Ok(())
            }
            CoreCommand::SetRsc(c) => self.set_rsc(c),
            CoreCommand::SetAutorotation(c) => {
                c.validate().map_err(failed)?;
                self.cfg.autorotation = c;
                Ok(())
            }
            CoreCommand::SetGcsLossAction(a) => {
                self.gcs_loss_action = a;
                Ok(())
            }
            CoreCommand::SetLimits(l) => self.set_limits(l),
            CoreCommand::SetFailsafe(f) => self.set_failsafe(f),
            CoreCommand::StartIdent(c) => self.start_ident(c),
            CoreCommand::StopIdent => {
                self.ident_abort("stopped by command");
                Ok(())
            }
            CoreCommand::SetFence(g) => self.set_fence(g),
            CoreCommand::SetFenceConfig(c) => self.set_fence_config(c),
            CoreCommand::SetRallyPoints(r) => self.set_rally_points(r),
            CoreCommand::Orbit {
                center_ned_m,
                radius_m,
                speed_m_s,
                turns,
                heading_mode,
            } => self.orbit(center_ned_m, radius_m, speed_m_s, turns, heading_mode),
            CoreCommand::StartAt { time_us } => {
                self.start_at_us = Some(time_us);
                Ok(())
            }
        }
    }

    /// End of a step: the deterministic start when its time has come (`CoreCommand::StartAt`).
    pub(crate) fn scheduled_start(&mut self) {
        let Some(at) = self.start_at_us else { return };
        if self.time_us < at {
            return;
        }
        self.start_at_us = None;
        let r = self.command(CoreCommand::Arm).and_then(|()| self.command(CoreCommand::MissionStart { first_item: 0 }));
        if let Err(e) = r {
            let why = format!("--arm-at {:.3} s: refused at {:.3} s: {}", at as f64 * 1e-6, self.time_us as f64 * 1e-6, e.reason);
            self.text(severity::CRITICAL, why.clone());
            self.start_refused = Some(why);
        }
    }

    /// Why the deterministic start was refused (once).
    pub fn take_start_refusal(&mut self) -> Option<String> {
        self.start_refused.take()
    }

    /// DO_ORBIT (see [`CoreCommand::Orbit`]): the compiler's NAV_LOITER_TURNS from here, flown
    /// in GUIDED like a reposition.
    fn orbit(&mut self, center: [f64; 3], radius_m: f64, speed_m_s: f64, turns: f64, heading_mode: u8) -> Result<(), CommandError> {
        if !self.armed || !self.airborne() {
            return Err(deny("orbit: not flying: take off first"));
        }
        self.nav_ok()?;
        if center.iter().any(|v| v.is_infinite()) || !radius_m.is_finite() || !turns.is_finite() || speed_m_s.is_infinite() {
            return Err(failed("orbit: centre, radius, speed and turns must be finite"));
        }
        if -center[2] > self.cfg.limits.max_alt_m {
            return Err(failed(format!("orbit altitude {} m above the limit {} m", -center[2], self.cfg.limits.max_alt_m)));
        }
        let speed = if speed_m_s.is_nan() { self.speed_m_s } else { speed_m_s };
        if speed > self.cfg.limits.max_speed_m_s {
            return Err(failed(format!("orbit speed {speed} m/s above the limit {} m/s", self.cfg.limits.max_speed_m_s)));
        }
        let items = [
            speed_item(speed),
            MissionItem {
                seq: 1,
                command: cmd::NAV_LOITER_TURNS,
                frame: frame::LOCAL_NED,
                params: [turns as f32, heading_mode as f32, radius_m as f32, f32::NAN],
                pos_ned_m: center,
                autocontinue: true,
            },
        ];
        let t = self.compile_here(&items).map_err(|e| failed(format!("orbit: {}", e.reason)))?;
        self.start_traj(t, Purpose::Goto);
        self.set_mode_event(FlightMode::Guided);
        Ok(())
    }

    /// Identification sweep (see [`CoreCommand::StartIdent`]): state first, then the config.
    fn start_ident(&mut self, c: crate::ident::ChirpConfig) -> Result<(), CommandError> {
        if let Some(why) = self.ident_blocker() {
            return Err(deny(format!("identification refused: {why}")));
        }
        if self.ident.is_some() {
            return Err(deny("identification refused: a sweep is running (stop it first)"));
        }
        let chirp = crate::ident::Chirp::new(c, self.cfg.dt_s).map_err(|e| failed(format!("identification: {e}")))?;
        self.ident = Some(chirp);
        self.events.push(CoreEvent::IdentStarted(c));
        Ok(())
    }

    /// The guided/RTL legs are compiled with this speed later: the compiler's own speed rules
    /// (envelope, level-flight cruise limit 25.6 m/s) decide now, so the refusal comes with the
    /// command and not with the next compile. A lone DO_CHANGE_SPEED item is what it checks.
    fn check_cruise_speed(&self, speed_m_s: f64) -> Result<(), CommandError> {
        let item = speed_item(speed_m_s);
        let p = self.nav.pos_ned_m;
        let start = StartState {
            pos_ned_m: [p.x, p.y, p.z],
            yaw_rad: heading_rad(&self.nav.q_eb),
            on_ground: !self.airborne(),
        };
        match compile(&[item], &start, &self.params, &self.compile_env) {
            Err(e) if matches!(e.rule, akro_traj::Rule::SpeedOverEnvelope | akro_traj::Rule::ControlLimit) => {
                Err(CommandError::new(Refusal::Denied, format!("change speed: {}", e.detail)))
            }
            // Anything else is about the (absent) legs, not the speed.
            _ => Ok(()),
        }
    }

    /// Run-time limits (see [`CoreCommand::SetLimits`]): validated first, all or nothing.
    fn set_limits(&mut self, l: LimitsConfig) -> Result<(), CommandError> {
        l.validate()?;
        // A trajectory with maneuvers planned on the tracked mode's smaller floor margins is not
        // flown open loop (AKRO_GUIDE 1 → 0 waits until it is over; 0 → 1 is always safe).
        if self.cfg.limits.maneuver_tracking && !l.maneuver_tracking && self.flying_aerobatics() {
            return Err(CommandError::new(
                Refusal::Denied,
                "AKRO_GUIDE 0: the trajectory being flown has maneuvers ahead planned with the tracked margins (after them)",
            ));
        }
        let old = self.cfg.limits;
        self.cfg.limits = l;
        if l.stick_max_tilt_rad != old.stick_max_tilt_rad || l.stick_max_rate_rad_s != old.stick_max_rate_rad_s {
            // The stick scaling lives in the reference generator; a new one restarts from the
            // current attitude (what mode entry does), so the held heading does not jump.
            self.sticks_ref = StickReference::new(l.stick_max_tilt_rad, l.stick_max_rate_rad_s, self.cfg.dt_s);
            self.sticks_ref.reset(&self.nav.q_eb);
        }
        if l.cruise_speed_m_s != old.cruise_speed_m_s {
            self.speed_m_s = l.cruise_speed_m_s;
        }
        self.speed_m_s = self.speed_m_s.min(l.max_speed_m_s);
        Ok(())
    }

    /// Whether the trajectory being flown has an aerobatic maneuver ahead (or under way).
    fn flying_aerobatics(&self) -> bool {
        matches!(&self.activity, Activity::Traj { gen, .. } if gen.nodes()[gen.node_index().min(gen.nodes().len())..].iter().any(|n| n.aerobatic))
    }

    /// Run-time failsafe settings (see [`CoreCommand::SetFailsafe`]): validated first.
    fn set_failsafe(&mut self, f: FailsafeConfig) -> Result<(), CommandError> {
        f.validate()?;
        self.cfg.failsafe = f;
        self.gcs_loss_action = f.gcs_loss_action;
        Ok(())
    }

    fn gps_settled(&self) -> bool {
        self.ekf.status().counters.gps_fused >= PREARM_GPS_FIXES
    }

    /// The navigation pre-arm checks pass (frames, attitude, position, settled EKF): what the
    /// GPS health bit and home being set stand for.
    pub(crate) fn nav_settled(&self) -> bool {
        let v = self.nav.valid;
        !self.failsafe.plant_link && self.started && v.attitude && v.heading && v.pos_horiz && v.pos_vert && v.velocity && self.gps_settled()
    }

    /// All pre-arm checks with their reasons.
    pub(crate) fn prearm_report(&self) -> PreArmReport {
        let v = self.nav.valid;
        let check = |name: &'static str, ok: bool, reason: &str| PreArmCheck {
            name,
            ok,
            reason: if ok { String::new() } else { reason.into() },
        };
        let mode_ok = match self.mode {
            FlightMode::Rtl | FlightMode::Land | FlightMode::Autorotate => false,
            FlightMode::Auto => self.mission.is_some(),
            _ => true,
        };
        PreArmReport {
            checks: vec![
                // First: without frames every other check reports stale state.
                check("plant_link", !self.failsafe.plant_link, "plant link lost (no sensor frames)"),
                check("sensors", self.started, "no sensor data yet"),
                check("attitude", v.attitude && v.heading, "EKF attitude/heading not aligned"),
                check(
                    "position",
                    v.pos_horiz && v.pos_vert && v.velocity,
                    "EKF position/velocity not valid (waiting for GPS)",
                ),
                check(
                    "gps_settle",
                    self.gps_settled(),
                    "EKF still settling: fewer than 10 GPS fixes fused",
                ),
                check("landed", self.landed == LandedState::OnGround, "not on the ground"),
                check(
                    "mode",
                    mode_ok,
                    if self.mode == FlightMode::Auto {
                        "AUTO without a mission"
                    } else {
                        "cannot arm in RTL/LAND/AUTOROTATE"
                    },
                ),
                check("failsafe", !self.failsafe.ekf, "EKF failsafe active"),
                check("ekf", !self.ekf_inconsistent(), "EKF inconsistent: innovations over FS_EKF_THRESH"),
                {
                    let since = self.crash_at_us.map(|t| self.time_us.saturating_sub(t) as f64 / 1e6);
                    match since.filter(|&s| s < crate::crash_check::ARM_LOCKOUT_S) {
                        Some(s) => check("crash", false, &format!("crash detected {s:.1} s ago: arming locked for {} s", crate::crash_check::ARM_LOCKOUT_S)),
                        None => check("crash", true, ""),
                    }
                },
                match self.rsc.prearm_failure(self.time_us) {
                    Some(why) => check("rotor", false, &why),
                    None => check("rotor", true, ""),
                },
                {
                    let p = self.nav.pos_ned_m;
                    match self.fence.prearm([p.x, p.y, p.z]) {
                        Ok(()) => check("fence", true, ""),
                        Err(why) => check("fence", false, &why),
                    }
                },
            ],
        }
    }

    fn arm(&mut self) -> Result<(), CommandError> {
        if self.armed {
            return Ok(());
        }
        let report = self.prearm_report();
        // The manual bypass does not need navigation (identification flights).
        let needed = |c: &PreArmCheck| self.mode != FlightMode::Bypass || matches!(c.name, "landed" | "sensors" | "plant_link");
        if let Some(c) = report.checks.iter().find(|c| !c.ok && needed(c)) {
            let kind = if matches!(c.name, "sensors" | "attitude" | "position" | "gps_settle" | "ekf") {
                Refusal::TemporarilyRejected
            } else {
                Refusal::Denied
            };
            return Err(CommandError::new(kind, format!("PreArm: {}: {}", c.name, c.reason)));
        }
        self.armed = true;
        self.floor_armed = false;
        self.events.push(CoreEvent::Armed);
        self.reset_loops();
        self.sticks_ref.reset(&self.nav.q_eb);
        match self.mode {
            FlightMode::Auto => {
                if let Err(e) = self.start_mission() {
                    self.armed = false;
                    self.events.push(CoreEvent::Disarmed);
                    return Err(e);
                }
            }
            FlightMode::Stabilize | FlightMode::Acro => self.activity = Activity::Stick,
            FlightMode::Bypass => self.activity = Activity::Bypass,
            _ => self.activity = Activity::Ground,
        }
        Ok(())
    }

    pub(crate) fn disarm(&mut self) {
        self.ident_abort("disarmed");
        if self.armed {
            self.armed = false;
            self.events.push(CoreEvent::Disarmed);
        }
        self.activity = Activity::Ground;
        self.reset_loops();
        if self.nav.pos_ned_m.z > -0.5 || !self.nav.valid.pos_vert {
            self.set_landed(LandedState::OnGround);
        }
    }

    fn airborne(&self) -> bool {
        self.landed != LandedState::OnGround
    }

    fn nav_ok(&self) -> Result<(), CommandError> {
        let v = self.nav.valid;
        if v.attitude && v.heading && v.velocity && v.pos_horiz && v.pos_vert {
            Ok(())
        } else {
            Err(temp("navigation not valid (EKF position/velocity)"))
        }
    }

    pub(crate) fn set_mode(&mut self, m: FlightMode) -> Result<(), CommandError> {
        if m.needs_position() && (self.armed || m == FlightMode::Auto) {
            self.nav_ok()?;
        }
        if matches!(m, FlightMode::Stabilize | FlightMode::Acro) && self.armed && !self.nav.valid.attitude {
            return Err(temp("attitude estimate not valid"));
        }
        if m == FlightMode::Auto && self.mission.is_none() {
            return Err(deny("no mission loaded"));
        }
        if m == FlightMode::Autorotate {
            return self.start_training_autorotation();
        }
        self.bail_out(m);
        if !self.armed {
            // Disarmed: only remember the mode.
            self.set_mode_event(m);
            return Ok(());
        }
        match m {
            FlightMode::Stabilize | FlightMode::Acro => {
                self.sticks_ref.reset(&self.nav.q_eb);
                self.activity = Activity::Stick;
            }
            FlightMode::Bypass => self.activity = Activity::Bypass,
            FlightMode::Auto => {
                if !self.flying_mission() {
                    self.start_mission()?;
                }
            }
            FlightMode::Guided | FlightMode::Loiter | FlightMode::PosHold => {
                if self.airborne() {
                    self.start_hold();
                } else {
                    self.activity = Activity::Ground;
                }
            }
            FlightMode::Rtl => {
                if self.airborne() {
                    self.start_rtl()?;
                }
            }
            FlightMode::Land => {
                if self.airborne() {
                    self.start_land()?;
                }
            }
            FlightMode::Autorotate => unreachable!("handled above"),
        }
        self.set_mode_event(m);
        Ok(())
    }

    fn takeoff(&mut self, alt_m: f64) -> Result<(), CommandError> {
        if !self.armed {
            return Err(deny("disarmed: arm first"));
        }
        self.rotor_ready_for_takeoff()?;
        self.nav_ok()?;
        let max = self.cfg.limits.max_alt_m;
        if !(alt_m.is_finite() && alt_m > 0.0 && alt_m <= max) {
            return Err(failed(format!("takeoff altitude {alt_m} m outside (0, {max}]")));
        }
        if self.airborne()
            && !matches!(
                self.activity,
                Activity::Traj {
                    purpose: Purpose::Hold | Purpose::Goto | Purpose::Takeoff,
                    ..
                }
            )
        {
            return Err(deny("already flying: use a reposition or a mission"));
        }
        let p = self.nav.pos_ned_m;
        let item = MissionItem {
            seq: 0,
            command: cmd::NAV_TAKEOFF,
            frame: frame::LOCAL_NED,
            params: [0.0, 0.0, 0.0, f32::NAN],
            pos_ned_m: [p.x, p.y, -alt_m],
            autocontinue: true,
        };
        let t = self.compile_here(&[item])?;
        // The compiler raises a takeoff below the floor to the floor (ArduPilot would climb to
        // what was asked): say so, the command is accepted.
        let floor = Envelope::default().floor_agl_m;
        if alt_m < floor {
            self.text(severity::WARNING, format!("Takeoff: {alt_m:.1} m is below the minimum {floor:.1} m: climbing to {floor:.1} m"));
        }
        self.start_traj(t, Purpose::Takeoff);
        self.set_mode_event(FlightMode::Guided);
        Ok(())
    }

    fn reposition(&mut self, pos: [f64; 3], yaw_rad: f64) -> Result<(), CommandError> {
        if !self.armed || !self.airborne() {
            return Err(deny("not flying: take off first"));
        }
        self.nav_ok()?;
        if pos.iter().any(|v| !v.is_finite()) {
            return Err(failed("reposition target not finite"));
        }
        if -pos[2] > self.cfg.limits.max_alt_m {
            return Err(failed(format!(
                "reposition altitude {} m above the limit {} m",
                -pos[2], self.cfg.limits.max_alt_m
            )));
        }
        // Setpoint streams (MAVSDK offboard, SET_POSITION_TARGET at 10–50 Hz) repeat the target:
        // the trajectory to it is already flown, a recompile would restart it from rest.
        let same_yaw = |a: f64, b: f64| (a.is_nan() && b.is_nan()) || (a - b).abs() < 1e-3;
        let guided = matches!(self.activity, Activity::Traj { purpose: Purpose::Goto | Purpose::Hold, .. }) && self.mode == FlightMode::Guided;
        if let Some((p0, y0)) = self.goto_target.filter(|_| guided) {
            if (0..3).all(|i| (p0[i] - pos[i]).abs() < 0.05) && same_yaw(y0, yaw_rad) {
                return Ok(());
            }
        }
        let here = self.nav.pos_ned_m;
        if (pos[0] - here.x).hypot(pos[1] - here.y) < 0.5 && (pos[2] - here.z).abs() < 0.3 {
            // Already there: hold at the point (a zero-length leg has nothing to fly).
            let yaw = if yaw_rad.is_finite() { yaw_rad } else { heading_rad(&self.nav.q_eb) };
            self.start_hold_at(pos, yaw);
            self.goto_target = Some((pos, yaw_rad));
            self.set_mode_event(FlightMode::Guided);
            return Ok(());
        }
        let yaw_deg = if yaw_rad.is_finite() {
            yaw_rad.to_degrees() as f32
        } else {
            f32::NAN
        };
        let items = [
            speed_item(self.speed_m_s),
            MissionItem {
                seq: 1,
                command: cmd::NAV_WAYPOINT,
                frame: frame::LOCAL_NED,
                params: [0.0, 0.0, 0.0, yaw_deg],
                pos_ned_m: pos,
                autocontinue: true,
            },
        ];
        let t = self.compile_here(&items)?;
        self.start_traj(t, Purpose::Goto);
        self.goto_target = Some((pos, yaw_rad));
        self.set_mode_event(FlightMode::Guided);
        Ok(())
    }

    pub(crate) fn start_land(&mut self) -> Result<(), CommandError> {
        let p = self.nav.pos_ned_m;
        let item = MissionItem {
            seq: 0,
            command: cmd::NAV_LAND,
            frame: frame::LOCAL_NED,
            params: [0.0, 0.0, 0.0, f32::NAN],
            pos_ned_m: [p.x, p.y, 0.0],
            autocontinue: true,
        };
        let t = self.compile_here(&[item])?;
        self.start_traj(t, Purpose::Land);
        self.set_mode_event(FlightMode::Land);
        Ok(())
    }

    /// RTL: to home (the NED origin) or the nearest rally point at the current altitude, then
    /// land; above an enabled geofence ceiling it first descends below it (the compiler climbs
    /// at the start of a leg but descends at its end). (The compiler's NAV_RETURN_TO_LAUNCH
    /// returns to the pose it compiles from, which is here.)
    fn start_rtl(&mut self) -> Result<(), CommandError> {
        let p = self.nav.pos_ned_m;
        let [hx, hy] = self.rtl_target_ne();
        let rtl_z = self.rtl_z_ned_m(p.z);
        let mut items = vec![MissionItem {
            seq: 0,
            command: cmd::DO_CHANGE_SPEED,
            frame: frame::MISSION,
            params: [0.0, self.speed_m_s as f32, -1.0, 0.0],
            pos_ned_m: [f64::NAN; 3],
            autocontinue: true,
        }];
        if rtl_z > p.z + 0.5 {
            items.push(MissionItem {
                seq: items.len() as u16,
                command: cmd::NAV_WAYPOINT,
                frame: frame::LOCAL_NED,
                params: [0.0, 0.0, 0.0, f32::NAN],
                pos_ned_m: [p.x, p.y, rtl_z],
                autocontinue: true,
            });
        }
        if (p.x - hx).hypot(p.y - hy) > 2.0 {
            items.push(MissionItem {
                seq: items.len() as u16,
                command: cmd::NAV_WAYPOINT,
                frame: frame::LOCAL_NED,
                params: [0.0, 0.0, 0.0, f32::NAN],
                pos_ned_m: [hx, hy, rtl_z],
                autocontinue: true,
            });
        }
        let seq = items.len() as u16;
        items.push(MissionItem {
            seq,
            command: cmd::NAV_LAND,
            frame: frame::LOCAL_NED,
            params: [0.0, 0.0, 0.0, f32::NAN],
            pos_ned_m: [hx, hy, 0.0],
            autocontinue: true,
        });
        let t = self.compile_here(&items)?;
        self.start_traj(t, Purpose::Rtl);
        Ok(())
    }

    /// Position hold at the current point (a hover trajectory, MaintainAll).
    pub(crate) fn start_hold(&mut self) {
        let p = self.nav.pos_ned_m;
        self.start_hold_at([p.x, p.y, p.z], heading_rad(&self.nav.q_eb));
    }

    /// Position hold at `pos_ned_m` with heading `yaw_rad` (a hover trajectory, MaintainAll).
    fn start_hold_at(&mut self, pos_ned_m: [f64; 3], yaw_rad: f64) {
        let inverted = self.reference.map_or(false, |r| r.inverted);
        let gen = TrajectoryGenerator::hover_at(pos_ned_m, yaw_rad, inverted, &self.params, self.cfg.dt_s);
        self.hold_target = Some((pos_ned_m, yaw_rad));
        self.goto_target = None;
        self.item_targets.clear();
        self.ground_z = None;
        self.activity = Activity::Traj {
            gen: Box::new(gen),
            purpose: Purpose::Hold,
        };
        self.anchor_offset_m = nalgebra::Vector3::zeros();
        self.vane = Default::default();
        self.fading_out = false;
    }

    /// AUTO: fly the stored mission from here, at its current item (ArduPilot semantics: after a
    /// LOITER/GUIDED interruption at the item it was flying, after a finished mission from the
    /// beginning). The trajectory compiled at upload is reused when it starts where we are.
    pub(crate) fn start_mission(&mut self) -> Result<(), CommandError> {
        self.nav_ok()?;
        if self.wait_for_runup() {
            return Ok(());
        }
        let Some(items) = self.mission_items.as_ref() else {
            return Err(deny("no mission loaded"));
        };
        let first = first_flown_seq(items, &Envelope::default());
        let mut seq = self.mission_current.unwrap_or(first);
        if self.mission_finished_sent {
            seq = first;
        } else if self.last_reached == Some(seq) && (seq as usize + 1) < items.len() {
            // Interrupted after reaching it: the next one.
            seq += 1;
        }
        let p = self.nav.pos_ned_m;
        let on_ground = !self.airborne();
        let fits = |t: &CompiledTrajectory| {
            let s = t.start_pos_ned_m;
            let d = ((s[0] - p.x).powi(2) + (s[1] - p.y).powi(2) + (s[2] - p.z).powi(2)).sqrt();
            d <= START_POSE_TOLERANCE_M && t.nodes.first().map_or(false, |n| (n.m.kind == akro_traj::MoveKind::Ground) == on_ground)
        };
        let t = match &self.mission {
            // Compiled at upload without the rally points: with rally points, compiled again
            // (its NAV_RETURN_TO_LAUNCH goes to the nearest of home and them).
            Some(t) if seq == first && fits(t) && self.rally_ned_m.is_empty() => (**t).clone(),
            _ => self.compile_mission_here(seq)?,
        };
        self.fly_mission(t, seq);
        Ok(())
    }

    /// Starts the mission trajectory `t` whose first item is `seq`.
    fn fly_mission(&mut self, t: CompiledTrajectory, seq: u16) {
        self.mission_finished_sent = false;
        self.last_reached = None;
        // Always said: the mission runs again (after a finish, MISSION_CURRENT leaves COMPLETE).
        self.mission_current = Some(seq);
        self.events.push(CoreEvent::MissionCurrent(seq));
        self.start_traj(t, Purpose::Mission);
    }

    /// The stored mission compiled from the current pose, flying from item `seq` on.
    fn compile_mission_here(&self, seq: u16) -> Result<CompiledTrajectory, CommandError> {
        let items = self.mission_items.as_deref().unwrap_or(&[]);
        compile_mission(items, seq, &self.start_state(), &self.params, &self.mission_env()).map_err(|e| failed(e.to_string()))
    }

    /// The envelope a stored mission is compiled with: the default, with the rally points for
    /// its NAV_RETURN_TO_LAUNCH items and the aerobatic margins of the maneuver guidance
    /// (AKRO_GUIDE).
    fn mission_env(&self) -> Envelope {
        Envelope {
            rally_ne_m: self.rally_ned_m.iter().map(|r| [r[0], r[1]]).collect(),
            maneuvers_tracked: self.cfg.limits.maneuver_tracking,
            ..self.compile_env.clone()
        }
    }

    /// A new mission (NED items, seq == index; what [`CoreCommand::LoadMissionItems`] does, with
    /// the compiler's refusal kept for MISSION_ACK): compiled now from the current pose, so that
    /// a refusal comes at upload and the previous mission stays; flown by `start_mission`.
    pub fn load_mission_items(&mut self, items: Vec<MissionItem>) -> Result<(), MissionLoadError> {
        self.ensure_not_flying_mission().map_err(MissionLoadError::Busy)?;
        let env = self.mission_env();
        let start = self.start_state();
        let t = compile_mission(&items, 0, &start, &self.params, &env).map_err(MissionLoadError::Compile)?;
        for (seq, agl) in akro_traj::raised_takeoffs(&items, &start, &env) {
            self.text(
                severity::WARNING,
                format!("Mission item {seq}: takeoff to {agl:.1} m is below the minimum {:.1} m: it climbs to {:.1} m", env.floor_agl_m, env.floor_agl_m),
            );
        }
        if self.cfg.autorotation.enabled {
            // Where an engine failure would find no site to glide to (the autorotation's own
            // rule), told at upload: the ground station sees it before the flight.
            let mut sites = vec![[0.0, 0.0]];
            sites.extend(env.rally_ne_m.iter().copied());
            if let Some(s) = akro_traj::glide_reach(&t, &sites, 0.0).summary() {
                self.text(severity::WARNING, s);
            }
        }
        self.mission_current = Some(first_flown_seq(&items, &env));
        self.mission = Some(Box::new(t));
        self.mission_items = Some(items);
        self.mission_finished_sent = false;
        self.last_reached = None;
        Ok(())
    }

    /// MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT: flying the mission, continue at item `seq`
    /// now (recompiled from here, the switch starts from the current pose); otherwise the item
    /// AUTO starts at next.
    fn set_mission_current(&mut self, seq: u16) -> Result<(), CommandError> {
        let Some(items) = self.mission_items.as_ref() else {
            return Err(deny("no mission loaded"));
        };
        let n = items.len();
        let first = first_flown_seq(items, &Envelope::default());
        // Item 0 of a mission with a home line means its first flown item (ArduPilot: 0 is home).
        let seq = if seq == 0 { first } else { seq };
        if seq as usize >= n {
            return Err(failed(format!("item {seq} does not exist: the mission has items 0..{}", n - 1)));
        }
        if !self.flying_mission() {
            self.mission_current = Some(seq);
            self.mission_finished_sent = false;
            self.last_reached = None;
            self.events.push(CoreEvent::MissionCurrent(seq));
            return Ok(());
        }
        if self.in_maneuver.is_some() || self.reference.is_some_and(|r| r.inverted) {
            return Err(temp(format!("item {seq}: not during an aerobatic maneuver or in inverted flight: try again after it")));
        }
        // From the current speed (decelerating along the track), not from a standstill here.
        let items = self.mission_items.as_deref().unwrap_or(&[]);
        let v = self.nav.vel_ned_m_s;
        let t = akro_traj::compile_mission_in_flight(items, seq, &self.start_state(), [v.x, v.y, v.z], &self.params, &self.mission_env())
            .map_err(|e| failed(format!("item {seq}: {e}")))?;
        self.fly_mission(t, seq);
        Ok(())
    }

    fn start_traj(&mut self, t: CompiledTrajectory, purpose: Purpose) {
        self.ground_z = if t.ends_on_ground {
            t.nodes.last().map(|n| n.pos_ned_m[2])
        } else {
            None
        };
        self.item_targets = t
            .item_end_node
            .iter()
            .filter_map(|&(seq, k)| t.nodes.get(k).map(|n| (seq, n.pos_ned_m)))
            .collect();
        let gen = TrajectoryGenerator::new(t, self.cfg.dt_s);
        self.activity = Activity::Traj {
            gen: Box::new(gen),
            purpose,
        };
        self.anchor_offset_m = nalgebra::Vector3::zeros();
        self.vane = Default::default();
        self.fading_out = false;
    }

    /// The current pose as the compiler's start.
    fn start_state(&self) -> StartState {
        let p = self.nav.pos_ned_m;
        StartState {
            pos_ned_m: [p.x, p.y, p.z],
            yaw_rad: heading_rad(&self.nav.q_eb),
            on_ground: !self.airborne(),
        }
    }

    /// Compile `items` from the current pose.
    pub(crate) fn compile_here(&self, items: &[MissionItem]) -> Result<CompiledTrajectory, CommandError> {
        compile(items, &self.start_state(), &self.params, &self.compile_env).map_err(|e| failed(e.to_string()))
    }

    /// Where MISSION_START begins: `seq` (0: the first flown item).
    fn select_first_item(&mut self, seq: u16) -> Result<(), CommandError> {
        self.set_mission_current(seq)
    }

    fn flying_mission(&self) -> bool {
        matches!(
            self.activity,
            Activity::Traj {
                purpose: Purpose::Mission,
                ..
            }
        )
    }

    fn ensure_not_flying_mission(&self) -> Result<(), CommandError> {
        if self.flying_mission() {
            Err(deny("the mission is being flown: switch out of AUTO first"))
        } else {
            Ok(())
        }
    }

    /// Plant-link supervision (see [`CoreCommand::PlantLink`]): only the flag and its events.
    fn plant_link(&mut self, ok: bool) {
        if self.failsafe.plant_link == !ok {
            return;
        }
        self.failsafe.plant_link = !ok;
        self.events.push(if ok {
            CoreEvent::FailsafeCleared(FailsafeKind::PlantLink)
        } else {
            CoreEvent::FailsafeTriggered(FailsafeKind::PlantLink)
        });
    }

    fn gcs_link(&mut self, connected: bool) {
        if connected {
            if self.failsafe.gcs_link {
                self.failsafe.gcs_link = false;
                self.events.push(CoreEvent::FailsafeCleared(FailsafeKind::GcsLink));
            }
            return;
        }
        if self.failsafe.gcs_link {
            return;
        }
        self.failsafe.gcs_link = true;
        self.events.push(CoreEvent::FailsafeTriggered(FailsafeKind::GcsLink));
        if !self.armed || !self.airborne() {
            return;
        }
        let (mode, what) = match self.gcs_loss_action {
            GcsLossAction::Continue => return,
            GcsLossAction::Hold => (FlightMode::Loiter, "holding position"),
            GcsLossAction::Rtl => (FlightMode::Rtl, "returning to launch"),
            GcsLossAction::Land => (FlightMode::Land, "landing"),
        };
        // Pilot modes keep the pilot in charge (the safety pilot has the sticks); an
        // autorotation has no power for another mode.
        if matches!(self.mode, FlightMode::Stabilize | FlightMode::Acro | FlightMode::Bypass | FlightMode::Autorotate) {
            return;
        }
        self.text(severity::CRITICAL, format!("GCS link lost: {what}"));
        if let Err(e) = self.set_mode(mode) {
            self.text(severity::ERROR, format!("GCS failsafe action failed: {}", e.reason));
            self.start_hold();
            self.set_mode_event(FlightMode::Loiter);
        }
    }
}
