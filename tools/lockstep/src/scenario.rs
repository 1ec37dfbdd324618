//! Scenario steps that read like a specification: wait for navigation, arm, take off, fly a
//! mission, each waiting in simulated time with a timeout.

use crate::sim::{Sim, SimError};
use crate::trace::{HoverFigures, PathFigures};
use akro_core::traj::{cmd, frame, MissionItem};
use akro_core::{CoreCommand, CoreEvent, LandedState};

impl Sim {
    /// Wait until the pre-arm checks pass (EKF aligned, GPS position valid).
    pub fn wait_nav_ready(&mut self, max_s: f64) -> Result<(), SimError> {
        if self.run_until(max_s, |s| s.status().prearm.all_ok()) {
            Ok(())
        } else {
            Err(SimError::Timeout(max_s, self.status().prearm.first_failure().unwrap_or_default()))
        }
    }

    /// Arm and take off vertically to `alt_m` above home; returns when hovering there.
    pub fn takeoff(&mut self, alt_m: f64, max_s: f64) -> Result<(), SimError> {
        self.command(CoreCommand::SetMode(akro_core::FlightMode::Guided))?;
        self.command(CoreCommand::Arm)?;
        self.command(CoreCommand::Takeoff { alt_m })?;
        // Done when the core hovers at the altitude by its own estimate (truth carries the
        // navigation error).
        let ok = self.run_until(max_s, |s| {
            let st = s.status();
            st.landed == LandedState::InAir && (st.nav.pos_ned_m[2] + alt_m).abs() < 0.5 && st.nav.vel_ned_m_s[2].abs() < 0.2
        });
        if ok {
            Ok(())
        } else {
            Err(SimError::Timeout(
                max_s,
                format!("takeoff: height {:.2} m", -self.truth().pos_ned_m[2]),
            ))
        }
    }

    /// From the ground: wait for navigation (≤ 60 s), take off to `alt_m` (≤ 40 s), settle for
    /// `settle_s`, then hold position for `hold_s`; the hover figures of the hold about its
    /// reference point.
    pub fn hover_hold(&mut self, alt_m: f64, settle_s: f64, hold_s: f64) -> Result<HoverFigures, SimError> {
        self.wait_nav_ready(60.0)?;
        self.takeoff(alt_m, 40.0)?;
        self.run_seconds(settle_s);
        let t0 = self.time_s();
        self.run_seconds(hold_s);
        let w = self.trace().since(t0);
        // After a takeoff the core holds a hover trajectory: every sample carries its reference.
        let setpoint = w.s[0].ref_pos_ned_m.expect("a hover reference after the takeoff");
        Ok(w.hover_figures(setpoint))
    }

    /// From the ground: take off to `alt_m`, fly a straight leg of `len_m` north at `speed_m_s`
    /// (nose `yaw_deg`, NaN = along the track) as a mission; the path figures of its
    /// constant-speed part (reference speed within 1 %, from 3 s after reaching it) and that
    /// part's duration [s].
    pub fn straight_leg(&mut self, alt_m: f64, len_m: f64, speed_m_s: f32, yaw_deg: f32, max_s: f64) -> Result<(PathFigures, f64), SimError> {
        let m = vec![items::takeoff(0, alt_m), items::speed(1, speed_m_s), items::waypoint(2, [len_m, 0.0, -alt_m], 0.0, yaw_deg)];
        self.fly_mission(m, max_s)?;
        let v = self.trace().all();
        let sp = speed_m_s as f64;
        let cruise: Vec<f64> = v.s.iter().filter(|s| (s.ref_vel_ned_m_s[0].hypot(s.ref_vel_ned_m_s[1]) - sp).abs() < 0.01 * sp).map(|s| s.t_s).collect();
        let (Some(first), Some(last)) = (cruise.first(), cruise.last()) else {
            return Err(SimError::Timeout(max_s, "straight leg: never at the cruise speed".into()));
        };
        let (c0, c1) = (first + 3.0, *last);
        Ok((self.trace().between(c0, c1).path_figures(), c1 - c0))
    }

    /// From the ground: wait for navigation, load `items`, arm in AUTO, fly until the mission
    /// finishes (and, if it ends on the ground, until disarmed). Returns the finish time.
    pub fn fly_mission(&mut self, items: Vec<MissionItem>, max_s: f64) -> Result<f64, SimError> {
        self.wait_nav_ready(120.0)?;
        self.command(CoreCommand::LoadMissionItems(items))?;
        self.command(CoreCommand::SetMode(akro_core::FlightMode::Auto))?;
        self.command(CoreCommand::Arm)?;
        self.wait_finished(max_s)
    }

    /// Wait for MissionFinished; returns its time.
    pub fn wait_finished(&mut self, max_s: f64) -> Result<f64, SimError> {
        let n0 = self.events().len();
        let done = self.run_until(max_s, |s| s.events()[n0..].iter().any(|(_, e)| *e == CoreEvent::MissionFinished));
        if !done {
            return Err(SimError::Timeout(
                max_s,
                format!("mission not finished; current item {:?}", self.status().mission_current),
            ));
        }
        Ok(self.events()[n0..]
            .iter()
            .find(|(_, e)| *e == CoreEvent::MissionFinished)
            .map(|(t, _)| *t)
            .unwrap_or(self.time_s()))
    }

    /// Time of the first event matching `pred`.
    pub fn event_time(&self, mut pred: impl FnMut(&CoreEvent) -> bool) -> Option<f64> {
        self.events().iter().find(|(_, e)| pred(e)).map(|(t, _)| *t)
    }
}

/// Mission item builders (NED positions; `seq` in order).
pub mod items {
    use super::*;

    fn item(seq: u16, command: u16, params: [f32; 4], pos: [f64; 3]) -> MissionItem {
        // NAV commands carry a position frame even when the position is "here" (NaN).
        let nav = matches!(
            command,
            cmd::NAV_WAYPOINT | cmd::NAV_LOITER_TURNS | cmd::NAV_LOITER_TIME | cmd::NAV_RETURN_TO_LAUNCH | cmd::NAV_LAND | cmd::NAV_TAKEOFF
        );
        let fr = if nav { frame::LOCAL_NED } else { frame::MISSION };
        MissionItem {
            seq,
            command,
            frame: fr,
            params,
            pos_ned_m: pos,
            autocontinue: true,
        }
    }
    const NO_POS: [f64; 3] = [f64::NAN; 3];

    pub fn takeoff(seq: u16, alt_m: f64) -> MissionItem {
        item(seq, cmd::NAV_TAKEOFF, [0.0, 0.0, 0.0, f32::NAN], [f64::NAN, f64::NAN, -alt_m])
    }
    /// Fly to `pos`; `yaw_deg` NaN = nose along the track.
    pub fn waypoint(seq: u16, pos: [f64; 3], hold_s: f32, yaw_deg: f32) -> MissionItem {
        item(seq, cmd::NAV_WAYPOINT, [hold_s, 0.0, 0.0, yaw_deg], pos)
    }
    pub fn loiter_time(seq: u16, pos: [f64; 3], t_s: f32) -> MissionItem {
        item(seq, cmd::NAV_LOITER_TIME, [t_s, 0.0, 0.0, f32::NAN], pos)
    }
    /// Circle: `heading_mode` 0 nose forward, 1 nose-in, 2 tail-in, 3 constant heading.
    pub fn circle(seq: u16, center: [f64; 3], turns: f32, radius_m: f32, heading_mode: f32) -> MissionItem {
        item(seq, cmd::NAV_LOITER_TURNS, [turns, heading_mode, radius_m, f32::NAN], center)
    }
    pub fn speed(seq: u16, speed_m_s: f32) -> MissionItem {
        item(seq, cmd::DO_CHANGE_SPEED, [0.0, speed_m_s, -1.0, 0.0], NO_POS)
    }
    pub fn land(seq: u16, pos: [f64; 3]) -> MissionItem {
        item(seq, cmd::NAV_LAND, [0.0, 0.0, 0.0, f32::NAN], pos)
    }
    pub fn loop_(seq: u16, entry_m_s: f32) -> MissionItem {
        item(seq, cmd::LOOP, [entry_m_s, 1.0, 0.0, 0.0], NO_POS)
    }
    pub fn aileron_roll(seq: u16, entry_m_s: f32, dir: f32) -> MissionItem {
        item(seq, cmd::AILERON_ROLL, [entry_m_s, dir, 1.0, 0.0], NO_POS)
    }
    pub fn hammerhead(seq: u16, entry_m_s: f32, dir: f32) -> MissionItem {
        item(seq, cmd::HAMMERHEAD, [entry_m_s, dir, 0.0, 0.0], NO_POS)
    }
    pub fn to_inverted(seq: u16) -> MissionItem {
        item(seq, cmd::TO_INVERTED, [0.0; 4], NO_POS)
    }
    pub fn to_regular(seq: u16) -> MissionItem {
        item(seq, cmd::TO_REGULAR, [0.0; 4], NO_POS)
    }
    pub fn pirouette(seq: u16, turns: f32, max_rate_deg_s: f32) -> MissionItem {
        item(seq, cmd::PIROUETTE, [turns, max_rate_deg_s, 0.0, 0.0], NO_POS)
    }
    /// Flip in place: `dir` +1 back flip, −1 front flip.
    pub fn flip(seq: u16, dir: f32) -> MissionItem {
        item(seq, cmd::FLIP, [dir, 0.0, 0.0, 0.0], NO_POS)
    }
    /// Funnel about the point `radius_m` ahead of the nose (0: defaults 10 m, 45°, 1 turn, +1).
    pub fn funnel(seq: u16, radius_m: f32, bank_deg: f32, turns: f32, dir: f32) -> MissionItem {
        item(seq, cmd::FUNNEL, [radius_m, bank_deg, turns, dir], NO_POS)
    }
}

/// Altitude of the show mission [m]: the loop → aileron roll → hammerhead sequence is planned
/// to lose ≈ 44 m (lowest 61.0 m; 55 m before the hammerhead was pulled out level), and the
/// compiler wants the lowest point ≥ the aerobatic floor (15 m) + the flown-loss margin (10 m +
/// 40 % of the maneuver's span). Kept at 105 m so that the show's figures stay comparable.
pub const SHOW_ALT_M: f64 = 105.0;

/// The show mission: straight flight at 10 m/s, nose, tail and constant-heading circles (10 m/s,
/// 30° bank), a backward-to-forward pirouette at 8 m/s, loop, aileron roll, hammerhead, half loop
/// into inverted hover and inverted flight at 5 m/s, pull-out, and back to hover over the start
/// point (NED origin at [`SHOW_ALT_M`]).
pub fn show_mission() -> Vec<MissionItem> {
    use items::*;
    let h = SHOW_ALT_M;
    let r = 17.7;
    let mut m = vec![
        takeoff(0, h),
        speed(0, 10.0),
        waypoint(0, [100.0, 0.0, -h], 0.0, f32::NAN),
        circle(0, [100.0, r, -h], 1.0, r as f32, 1.0),
        circle(0, [100.0, r, -h], 1.0, r as f32, 2.0),
        circle(0, [100.0, r, -h], 1.0, r as f32, 3.0),
        speed(0, 8.0),
        waypoint(0, [100.0, 40.0, -h], 0.0, 270.0),
        pirouette(0, 1.5, 90.0),
        waypoint(0, [100.0, 180.0, -h], 0.0, f32::NAN),
        waypoint(0, [100.0, 200.0, -h], 0.0, f32::NAN),
        loop_(0, 0.0),
        aileron_roll(0, 22.0, 1.0),
        hammerhead(0, 0.0, -1.0),
        to_inverted(0),
        loiter_time(0, [f64::NAN; 3], 5.0),
        speed(0, 5.0),
        waypoint(0, [40.0, 250.0, -h], 0.0, f32::NAN),
        to_regular(0),
        speed(0, 10.0),
        waypoint(0, [0.0, 0.0, -h], 0.0, f32::NAN),
    ];
    for (i, it) in m.iter_mut().enumerate() {
        it.seq = i as u16;
    }
    m
}
