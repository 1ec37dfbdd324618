//! What the flight core does with the geofence (`geofence` has the geometry): the per-step
//! check and the action on a new breach, the fence/rally commands, and the RTL target.

use crate::api::*;
use crate::flight_core::FlightCore;
use crate::geofence::{FenceAction, FenceConfig, FenceGeometry};

impl FlightCore {
    /// Step 2a: check the EKF position; a new breach while armed is reported once and acted on
    /// once (FENCE_ACTION), in the navigated modes only. The pilot modes (STABILIZE, ACRO,
    /// BYPASS) are not overridden (ArduPilot switches those too; here the pilot has the sticks
    /// and the aerobatic modes must not be cut by a mode change), nor an RTL/LAND under way.
    pub(crate) fn supervise_fence(&mut self) {
        let p = self.nav.pos_ned_m;
        if !self.nav.valid.pos_horiz {
            return;
        }
        let Some(b) = self.fence.update(self.time_us, [p.x, p.y, p.z], self.armed) else { return };
        let in_air = self.landed != LandedState::OnGround;
        // An autorotation has no power for a fence action: it lands where it can.
        let pilot = matches!(self.mode, FlightMode::Stabilize | FlightMode::Acro | FlightMode::Bypass | FlightMode::Autorotate);
        let action = self.fence.config.action;
        let (taken, verb) = if !in_air || pilot || action == FenceAction::Report {
            (None, "reported")
        } else {
            match action {
                FenceAction::RtlOrLand if !matches!(self.mode, FlightMode::Rtl | FlightMode::Land) => (Some(FlightMode::Rtl), "RTL"),
                FenceAction::Land if self.mode != FlightMode::Land => (Some(FlightMode::Land), "LAND"),
                _ => (None, "already returning/landing"),
            }
        };
        // The action first: a long reason is chunked, the first STATUSTEXT says what happens.
        self.text(severity::CRITICAL, format!("fence breach, {verb}: {}", b.text));
        if let Some(m) = taken {
            self.fence_mode(m);
        }
    }

    /// A fence's mode change; refused (e.g. RTL with no trajectory to compile): land here instead
    /// (FENCE_ACTION 1).
    fn fence_mode(&mut self, m: FlightMode) {
        if let Err(e) = self.set_mode(m) {
            self.text(severity::ERROR, format!("fence: {} refused ({}), landing", m.name(), e.reason));
            if let Err(e) = self.set_mode(FlightMode::Land) {
                self.text(severity::ERROR, format!("fence: LAND refused too: {}", e.reason));
            }
        }
    }

    /// Step 2b: the altitude floor (FENCE_ALT_MIN) of AUTO/GUIDED flight, ArduPilot's minimum
    /// altitude fence as akro had it in the daemon: it counts once the helicopter climbed 1 m
    /// above it after arming; below it in AUTO or GUIDED, and not on a LAND or RTL item, it
    /// switches to RTL, once until the helicopter is above it again.
    pub(crate) fn supervise_alt_floor(&mut self) {
        let floor_m = self.fence.config.alt_min_m;
        if floor_m <= 0.0 || !self.armed || self.landed != LandedState::InAir || !self.nav.valid.pos_vert {
            return;
        }
        let alt_m = -self.nav.pos_ned_m.z;
        if alt_m > floor_m + 1.0 {
            self.floor_armed = true;
        }
        let landing_item = self
            .mission_current
            .and_then(|c| self.mission_items.as_ref()?.iter().find(|it| it.seq == c))
            .is_some_and(|it| it.command == akro_traj::cmd::NAV_LAND || it.command == akro_traj::cmd::NAV_RETURN_TO_LAUNCH);
        if self.floor_armed && alt_m < floor_m && matches!(self.mode, FlightMode::Auto | FlightMode::Guided) && !landing_item {
            self.floor_armed = false;
            self.text(severity::CRITICAL, format!("fence: altitude {alt_m:.1} m below floor {floor_m:.1} m, RTL"));
            self.fence_mode(FlightMode::Rtl);
        }
    }

    pub(crate) fn set_fence(&mut self, g: FenceGeometry) -> Result<(), CommandError> {
        g.validate().map_err(|e| CommandError::new(Refusal::Failed, format!("fence {e}")))?;
        self.fence.geometry = g;
        Ok(())
    }

    pub(crate) fn set_fence_config(&mut self, c: FenceConfig) -> Result<(), CommandError> {
        c.validate().map_err(|e| CommandError::new(Refusal::Failed, format!("fence config {e}")))?;
        self.fence.config = c;
        Ok(())
    }

    pub(crate) fn set_rally_points(&mut self, r: Vec<[f64; 3]>) -> Result<(), CommandError> {
        if let Some(i) = r.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(CommandError::new(Refusal::Failed, format!("rally point {i} not finite")));
        }
        self.rally_ned_m = r;
        Ok(())
    }

    /// The altitude of the RTL leg (NED z): the current one, but below an enabled maximum-altitude
    /// fence (by its margin), so that the return after a ceiling breach does not fly above it.
    pub(crate) fn rtl_z_ned_m(&self, z_now: f64) -> f64 {
        let c = &self.fence.config;
        if c.enabled && c.types & crate::geofence::fence_type::ALT_MAX != 0 {
            z_now.max(-(c.alt_max_m - c.margin_m))
        } else {
            z_now
        }
    }

    /// Where RTL lands (north, east): the nearest of home and the rally points (ArduPilot).
    pub(crate) fn rtl_target_ne(&self) -> [f64; 2] {
        let p = self.nav.pos_ned_m;
        let d = |t: [f64; 2]| (p.x - t[0]).hypot(p.y - t[1]);
        self.rally_ned_m.iter().map(|r| [r[0], r[1]]).fold([0.0, 0.0], |best, r| if d(r) < d(best) { r } else { best })
    }
}
