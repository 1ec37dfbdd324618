//! Shows in line (issue 16): a sequence of maneuvers and legs joined in flight. From a lockstep
//! run, how far the helicopter went past each waypoint before it reached it (the overshoot of a
//! stop-and-return), the hover stops between the first maneuver and the last, and the height it
//! climbed back in hover after the first maneuver. `akro-fly` prints them; the closed-loop test
//! `tests/tests/shows_in_line.rs` asserts on them.

use crate::Sim;
use akro_core::traj::{cmd, MissionItem};
use akro_core::CoreEvent;

/// Below this true speed the helicopter hovers [m/s] (issue 16: "hover stops (speed < 1 m/s)").
pub const HOVER_SPEED_M_S: f64 = 1.0;
/// A hover stop lasts at least this long [s] (a pass through zero speed, as at the top of a
/// hammerhead, is no stop).
pub const MIN_STOP_S: f64 = 1.0;

/// The join figures of one flight.
#[derive(Debug, Clone, Default)]
pub struct JoinFigures {
    /// Per NAV_WAYPOINT (seq, metres): how far the true position went past the waypoint,
    /// horizontally along the direction from where the item before it was reached to the
    /// waypoint, before the waypoint was reached (0: never past it). A stop-and-return after a
    /// maneuver is the distance flown past and back; a waypoint passed in flight is passed
    /// ahead of the plan by what the re-anchoring after an open-loop maneuver left (7.3).
    pub overshoot_m: Vec<(u16, f64)>,
    /// Per NAV_WAYPOINT (seq, metres): how far the helicopter came back along that direction,
    /// from the farthest point before reaching the waypoint to where it reached it: past and
    /// back (0 for a waypoint passed in flight, or approached without overshoot).
    pub back_m: Vec<(u16, f64)>,
    /// Per NAV_WAYPOINT (seq, metres): how much farther from the waypoint (horizontally) the
    /// helicopter got than it was where the item before it was reached, before it reached the
    /// waypoint: a maneuver that left away from the waypoint, flown on and back.
    pub away_m: Vec<(u16, f64)>,
    /// Hover stops (true speed < [`HOVER_SPEED_M_S`] for ≥ [`MIN_STOP_S`]) between the first
    /// maneuver's start and the last maneuver's end: (start [s], duration [s]).
    pub stops: Vec<(f64, f64)>,
    /// Height the reference climbed while hovering (its horizontal speed < [`HOVER_SPEED_M_S`],
    /// guided: f_akro = 0, so not the vertical line of a hammerhead) from the first maneuver's
    /// start to the last item reached [m]: the planned climbs in hover and the re-anchoring
    /// shift bled off in hover (the flown height also carries ≈ 1 m of heave error in
    /// turbulence at a stop).
    pub hover_climb_m: f64,
    /// Maneuvers started and finished.
    pub maneuvers: usize,
}

impl JoinFigures {
    /// The largest overshoot past any waypoint [m].
    pub fn worst_overshoot_m(&self) -> f64 {
        self.overshoot_m.iter().map(|o| o.1).fold(0.0, f64::max)
    }
    /// The farthest flown past a waypoint and back before reaching it [m].
    pub fn worst_back_m(&self) -> f64 {
        self.back_m.iter().map(|o| o.1).fold(0.0, f64::max)
    }
    /// The largest distance flown away from a waypoint before reaching it [m].
    pub fn worst_away_m(&self) -> f64 {
        self.away_m.iter().map(|o| o.1).fold(0.0, f64::max)
    }
}

/// The join figures of a run that flew `items` (the mission's seqs).
pub fn figures(sim: &Sim, items: &[MissionItem]) -> JoinFigures {
    let s = &sim.trace().samples;
    let ev = sim.events();
    let reached: Vec<(f64, u16)> = ev.iter().filter_map(|(t, e)| if let CoreEvent::ItemReached(q) = e { Some((*t, *q)) } else { None }).collect();
    let starts: Vec<f64> = ev.iter().filter(|(_, e)| matches!(e, CoreEvent::ManeuverStarted { .. })).map(|(t, _)| *t).collect();
    let ends: Vec<f64> = ev.iter().filter(|(_, e)| matches!(e, CoreEvent::ManeuverFinished { .. })).map(|(t, _)| *t).collect();
    let at = |t: f64| s[s.partition_point(|x| x.t_s < t).min(s.len() - 1)].truth.pos_ned_m;
    let (mut overshoot_m, mut back_m, mut away_m) = (Vec::new(), Vec::new(), Vec::new());
    for it in items.iter().filter(|it| it.command == cmd::NAV_WAYPOINT && it.pos_ned_m[0].is_finite()) {
        let Some(&(t_r, _)) = reached.iter().find(|r| r.1 == it.seq) else { continue };
        // Where the item before it was reached (else the start of the run).
        let t0 = reached.iter().rfind(|r| r.0 < t_r && r.1 != it.seq).map_or(s[0].t_s, |r| r.0);
        let (p0, wp) = (at(t0), it.pos_ned_m);
        let (dx, dy) = (wp[0] - p0[0], wp[1] - p0[1]);
        let d = dx.hypot(dy);
        if d < 1.0 {
            continue;
        }
        let e = (dx / d, dy / d);
        let leg = &s[s.partition_point(|x| x.t_s < t0)..s.partition_point(|x| x.t_s <= t_r)];
        let rel = |x: &crate::Sample| (x.truth.pos_ned_m[0] - wp[0], x.truth.pos_ned_m[1] - wp[1]);
        let along = |x: &crate::Sample| rel(x).0 * e.0 + rel(x).1 * e.1;
        let past = leg.iter().map(along).fold(0.0, f64::max);
        let at_reach = leg.last().map_or(0.0, along);
        let farthest = leg.iter().map(rel).map(|r| r.0.hypot(r.1)).fold(0.0, f64::max);
        overshoot_m.push((it.seq, past));
        back_m.push((it.seq, (past - at_reach.max(0.0)).max(0.0)));
        away_m.push((it.seq, (farthest - d).max(0.0)));
    }
    let (mut stops, mut hover_climb_m) = (Vec::new(), 0.0);
    if let (Some(&t_first), Some(&t_last)) = (starts.first(), ends.last()) {
        let mut run: Option<f64> = None;
        for x in s.iter().filter(|x| x.t_s >= t_first && x.t_s <= t_last) {
            let v = x.truth.vel_ned_m_s;
            let slow = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() < HOVER_SPEED_M_S;
            match (slow, run) {
                (true, None) => run = Some(x.t_s),
                (false, Some(t0)) => {
                    if x.t_s - t0 >= MIN_STOP_S {
                        stops.push((t0, x.t_s - t0));
                    }
                    run = None;
                }
                _ => {}
            }
        }
        if let Some(t0) = run.filter(|t0| t_last - t0 >= MIN_STOP_S) {
            stops.push((t0, t_last - t0));
        }
        let t_end = reached.last().map_or(f64::INFINITY, |r| r.0);
        let after = &s[s.partition_point(|x| x.t_s < t_first)..s.partition_point(|x| x.t_s <= t_end)];
        hover_climb_m = after
            .windows(2)
            .filter(|w| w[1].f_akro == 0.0 && w[1].ref_vel_ned_m_s[0].hypot(w[1].ref_vel_ned_m_s[1]) < HOVER_SPEED_M_S)
            .filter_map(|w| Some((w[0].ref_pos_ned_m?[2] - w[1].ref_pos_ned_m?[2]).max(0.0)))
            .sum();
    }
    JoinFigures { overshoot_m, back_m, away_m, stops, hover_climb_m, maneuvers: starts.len().min(ends.len()) }
}

/// Issue 16's show in line: take off to `alt_m`, a waypoint 350 m north, LOOP (its default
/// 18 m/s entry), a waypoint 350 m further, AILERON_ROLL to the right entered at 22 m/s (level:
/// the demo show's entry, robust on the ±20 % plants), a waypoint 350 m further, HAMMERHEAD
/// (right, default 19 m/s), and back 350 m south to the waypoint before it (the mission's end).
/// Each maneuver starts at the waypoint before it.
pub fn loop_roll_hammerhead_350(alt_m: f64) -> Vec<MissionItem> {
    use crate::items::*;
    let z = -alt_m;
    vec![
        takeoff(0, alt_m),
        waypoint(1, [350.0, 0.0, z], 0.0, f32::NAN),
        loop_(2, 0.0),
        waypoint(3, [700.0, 0.0, z], 0.0, f32::NAN),
        aileron_roll(4, 22.0, 1.0),
        waypoint(5, [1050.0, 0.0, z], 0.0, f32::NAN),
        hammerhead(6, 0.0, 1.0),
        waypoint(7, [700.0, 0.0, z], 0.0, f32::NAN),
    ]
}

/// One flight of a mission joined in flight ([`fly_joined`], [`fly_in_line`]).
#[derive(Debug, Clone)]
pub struct InLineRun {
    pub joins: JoinFigures,
    /// Lowest true height above ground after the first maneuver's start [m].
    pub lowest_agl_m: f64,
    /// When the mission finished [s].
    pub finished_s: f64,
}

/// Flies [`loop_roll_hammerhead_350`] at `alt_m` with options `o` to its end: its figures, or
/// why the run failed (refused, a plant fault, not finished within 600 s).
pub fn fly_in_line(alt_m: f64, o: crate::SimOptions) -> Result<InLineRun, String> {
    fly_joined(loop_roll_hammerhead_350(alt_m), o)
}

/// Flies the mission `items` with options `o` to its end, as [`fly_in_line`].
pub fn fly_joined(items: Vec<MissionItem>, o: crate::SimOptions) -> Result<InLineRun, String> {
    let mut sim = Sim::with(o).map_err(|e| e.to_string())?;
    let finished_s = sim.fly_mission(items.clone(), 600.0).map_err(|e| e.to_string())?;
    if let Some((t, e)) = sim.plant_fault() {
        return Err(format!("plant fault at {t:.1} s: {e:?}"));
    }
    let joins = figures(&sim, &items);
    let t0 = sim.event_time(|e| matches!(e, CoreEvent::ManeuverStarted { .. })).ok_or("no maneuver")?;
    let lowest_agl_m = sim.trace().since(t0).s.iter().map(|s| -s.truth.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
    Ok(InLineRun { joins, lowest_agl_m, finished_s })
}
