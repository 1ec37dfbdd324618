//! What the flight core does with the autorotation (`autorotation` has the controller): the
//! engine failure watch, the mode AUTOROTATE, the commands an autorotation refuses, and the
//! tick that flies it through the attitude and heave loops.

use crate::api::*;
use crate::autorotation::{ArCause, ArInputs, ArPhase, Autorotation};
use crate::flight_core::{Activity, FlightCore};
use crate::attitude::AttitudeInput;
use crate::rsc::RscMode;
use nalgebra::Vector3;

/// Lowest height above home a training autorotation is started from [m].
pub const TRAINING_MIN_HEIGHT_M: f64 = 60.0;

impl FlightCore {
    /// The site the autorotation under way (or the last one) glides to, north/east [m]; None
    /// when it glides straight ahead or none was flown.
    pub fn autorotation_site_ne_m(&self) -> Option<[f64; 2]> {
        self.ar_site.and_then(|s| s.target_ne_m())
    }

    pub(crate) fn autorotating(&self) -> bool {
        matches!(self.activity, Activity::Autorotation(_))
    }

    fn autorotation_cause(&self) -> Option<ArCause> {
        match &self.activity {
            Activity::Autorotation(a) => Some(a.cause),
            _ => None,
        }
    }

    /// With the engine out, nothing may hand the helicopter to a powered mode: the commands
    /// that would start another activity are DENIED with the reason (a training autorotation
    /// can be left: the bail-out, power back). Parameters, links and the rest pass.
    pub(crate) fn autorotation_refuses(&self, c: &CoreCommand) -> Option<CommandError> {
        if self.autorotation_cause() != Some(ArCause::EngineOut) {
            return None;
        }
        let what = match c {
            CoreCommand::SetMode(m) if *m != FlightMode::Autorotate => m.name(),
            CoreCommand::Takeoff { .. } => "takeoff",
            CoreCommand::Land => "LAND",
            CoreCommand::Rtl => "RTL",
            CoreCommand::MissionStart { .. } => "mission start",
            CoreCommand::SetMissionCurrent(_) => "mission item change",
            CoreCommand::Reposition { .. } => "reposition",
            CoreCommand::Orbit { .. } => "orbit",
            CoreCommand::StartIdent(_) => "identification sweep",
            _ => return None,
        };
        let n = self.rsc.rpm(self.time_us).map_or(String::new(), |r| format!(", rotor {:.0} rpm", r));
        Some(CommandError::new(Refusal::Denied, format!("{what} refused: autorotation, the engine is out{n}")))
    }

    /// Step 2c: the rotor below 90 % of its speed for 0.2 s in flight (the run-up complete): the
    /// engine has failed — autorotate (AROT_ENABLE 1), in any mode but BYPASS (the sticks go
    /// straight to the servos there: the safety pilot flies it).
    pub(crate) fn supervise_engine(&mut self) {
        let flying = self.armed && self.landed != LandedState::OnGround && self.rsc.runup_complete();
        let share = self.rsc.rpm(self.time_us).map(|r| r as f64 / self.rsc.config().nominal_rpm);
        let was = self.engine_out.implausible;
        let out = self.engine_out.update(share, flying, self.in_maneuver.is_some(), self.cfg.dt_s);
        if self.engine_out.implausible && !was && flying {
            let r = self.rsc.rpm(self.time_us).unwrap_or(f32::NAN);
            self.text(severity::CRITICAL, format!("RPM sensor: reading fell to {r:.0} rpm faster than a rotor can: sensor fault, not an engine failure (ignored until it reads again)"));
        }
        if !out || self.autorotating() || !self.cfg.autorotation.enabled || self.mode == FlightMode::Bypass {
            return;
        }
        self.start_autorotation(ArCause::EngineOut);
    }

    /// Mode AUTOROTATE selected: in flight with a motor channel, a training autorotation (the
    /// core idles the engine, as ArduPilot's tests do by cutting the motor interlock).
    pub(crate) fn start_training_autorotation(&mut self) -> Result<(), CommandError> {
        let deny = |r: &str| Err(CommandError::new(Refusal::Denied, format!("AUTOROTATE: {r}")));
        if self.autorotating() {
            return Ok(());
        }
        if !self.armed || self.landed == LandedState::OnGround {
            return deny("entered in flight only");
        }
        if self.rsc.config().mode == RscMode::Off {
            return deny("needs H_RSC_MODE 2 (with 0 the helicopter's own governor drives the rotor; the core cannot idle the engine)");
        }
        if self.in_maneuver.is_some() {
            return deny("not in a maneuver");
        }
        // A practice autorotation must be one the helicopter survives: the entry and the flare
        // need ≈ 45 m from a hover, and below 40 m a tenth of the campaign's runs touch down
        // faster than 1 m/s (docs/akrod.md "Autorotation").
        let h = self.ground_z.unwrap_or(0.0) - self.nav.pos_ned_m.z;
        if !(self.nav.valid.pos_vert && h >= TRAINING_MIN_HEIGHT_M) {
            return deny(&format!("training needs at least {TRAINING_MIN_HEIGHT_M:.0} m above home (here {h:.0} m)"));
        }
        self.start_autorotation(ArCause::Training);
        Ok(())
    }

    fn start_autorotation(&mut self, cause: ArCause) {
        let ground_z = self.ground_z.unwrap_or(0.0);
        let mut sites = vec![[0.0, 0.0]];
        sites.extend(self.rally_ned_m.iter().map(|r| [r[0], r[1]]));
        let i = self.ar_inputs(ground_z);
        let ar = Autorotation::start(self.cfg.autorotation, cause, self.cfg.dt_s, self.rsc.config().nominal_rpm, self.params.servo.limit, &i, &sites);
        self.ident_abort("autorotation");
        self.reset_loops();
        self.fading_out = false;
        self.ar_site = Some(ar.site);
        self.activity = Activity::Autorotation(Box::new(ar));
        self.land = crate::land_detector::LandDetector::supported_only();
        self.set_mode_event(FlightMode::Autorotate);
    }

    /// A training autorotation left for a powered mode: the loops start afresh, the rotor
    /// speed control brings the power back (its ramp).
    pub(crate) fn bail_out(&mut self, to: FlightMode) {
        if self.autorotation_cause() == Some(ArCause::Training) {
            self.text(severity::WARNING, format!("Autorotation: bail-out to {}, power back", to.name()));
            self.reset_loops();
            self.activity = Activity::Ground;
        }
    }

    fn ar_inputs(&self, ground_z: f64) -> ArInputs {
        ArInputs {
            pos_ned_m: self.nav.pos_ned_m,
            vel_ned_m_s: self.nav.vel_ned_m_s,
            q_eb: self.nav.q_eb,
            height_agl_m: ground_z - self.nav.pos_ned_m.z,
            rpm: self.rpm_this_tick,
            col_prev: self.actuators.d_col as f64,
        }
    }

    pub(crate) fn fly_autorotation(&mut self) -> [f64; 4] {
        let ground_z = self.ground_z.unwrap_or(0.0);
        let i = self.ar_inputs(ground_z);
        let Activity::Autorotation(ar) = &mut self.activity else { unreachable!() };
        let o = ar.update(&i);
        let phase = ar.phase();
        let texts = ar.take_events();
        for t in texts {
            let sev = if t.starts_with("Autorotation: engine out") { severity::CRITICAL } else { severity::WARNING };
            self.text(sev, t);
        }
        let vb = self.nav.q_eb.inverse() * self.nav.vel_ned_m_s;
        let a = self.attitude.update(&AttitudeInput {
            q_ref: o.q_ref,
            omega_ref_b_rad_s: o.omega_ref_b_rad_s,
            q_eb_hat: self.nav.q_eb,
            omega_b_hat_rad_s: self.nav.omega_b_rad_s.into(),
            vel_ref_b_m_s: [vb.x, vb.y],
            u_nom: [0.0; 3],
        });
        self.q_ref = o.q_ref;
        self.reference = None;
        let col = o.collective;
        match phase {
            ArPhase::Entry | ArPhase::Glide => self.set_landed(LandedState::InAir),
            ArPhase::Flare | ArPhase::Touchdown => self.set_landed(LandedState::Landing),
        }
        if phase == ArPhase::Touchdown {
            let li = self.land_inputs(Some(ground_z));
            if self.land.update(&li, self.cfg.dt_s).is_some() {
                let v = self.nav.vel_ned_m_s;
                let d = (self.nav.pos_ned_m - Vector3::zeros()).xy().norm();
                self.text(severity::INFO, format!("Autorotation: on the ground {d:.0} m from home, last speeds {:.1} m/s down, {:.1} m/s across", v.z, v.xy().norm()));
                self.touched_down();
                return [0.0; 4];
            }
        }
        [a.cmd[0], a.cmd[1], col, a.cmd[2]]
    }
}
