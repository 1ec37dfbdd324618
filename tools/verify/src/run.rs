//! One run of a campaign: fly the mission in lockstep with the run's draw, judge it, and reduce
//! the trace to the figures recorded for it.

use crate::dist::{Distribution, Draw};
use crate::mission::Mission;
use akro_core::geofence::{fence_type, Geofence};
use akro_core::{CoreCommand, CoreEvent, FenceConfig, FlightMode};
use akro_lockstep::{Sample, Sim};
use serde::{Deserialize, Serialize};

/// Why a run failed (the first failure in simulated time; a timeout only if nothing else).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailKind {
    /// The mission did not finish within `--max-seconds`, or the core never got ready.
    Timeout,
    /// Below the floor after having climbed past it.
    Floor,
    /// The true position left the mission's fence.
    Fence,
    /// Ground contact at speed (> 3 m/s), or disarmed in the air.
    Crash,
    /// The core refused the mission or a command (it names the reason).
    Refused,
    /// The simulated plant's state became non-finite.
    PlantFault,
    /// After the engine failure the autorotation touched down harder than the figures
    /// (vertical > 1.0 m/s, horizontal > 2 m/s or tilted ≥ 15°), or did not disarm.
    HardAutorotation,
}

/// An engine failure's end: the autorotation down on the skids.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AutorotationLanding {
    /// Failure → mode AUTOROTATE [s] (None: the core never autorotated).
    pub detected_after_s: Option<f64>,
    /// Truth at the last sample in the air.
    pub touchdown_vz_m_s: f64,
    pub touchdown_vh_m_s: f64,
    pub touchdown_tilt_deg: f64,
    /// On the ground and disarmed when the run ended.
    pub disarmed: bool,
    /// Distance from the site the autorotation chose (home or a rally point) [m]; None when it
    /// glided straight ahead (nothing in reach).
    pub site_error_m: Option<f64>,
}

/// The touchdown figures: ≤ 1.0 m/s vertical, ≤ 2 m/s horizontal, upright.
pub const AR_VZ_MAX_M_S: f64 = 1.0;
pub const AR_VH_MAX_M_S: f64 = 2.0;
pub const AR_TILT_MAX_DEG: f64 = 15.0;

impl AutorotationLanding {
    pub fn soft(&self) -> bool {
        self.disarmed && self.touchdown_vz_m_s <= AR_VZ_MAX_M_S && self.touchdown_vh_m_s <= AR_VH_MAX_M_S && self.touchdown_tilt_deg < AR_TILT_MAX_DEG
    }
}

/// The figures of one maneuver at its exit (guidance re-engaged, `ManeuverFinished`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManeuverExit {
    pub seq: u16,
    pub name: String,
    /// |truth − reference| (3-D) [m].
    pub exit_err_m: f64,
    /// True height − reference height (negative: below the plan) [m].
    pub exit_height_err_m: f64,
}

/// The record of one run (a JSON line of the campaign file). Everything in it is a function of
/// (mission, distribution, seed): no wall time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub seed: u64,
    /// Finished, and no floor, fence or crash failure; or, after an engine failure, autorotated
    /// and landed within the touchdown figures (`autorotation`).
    pub ok: bool,
    pub finished: bool,
    pub fail: Option<FailKind>,
    pub reason: Option<String>,
    /// Simulated time of the arm command and of the mission's end [s].
    pub t_arm_s: Option<f64>,
    pub finished_s: Option<f64>,
    /// From arming to the mission's end [s].
    pub duration_s: Option<f64>,
    /// Lowest true height above ground between first climbing past the floor and the end of
    /// the flight at height (the mission's end, or its final descent through the floor) [m].
    pub min_agl_m: Option<f64>,
    pub t_min_agl_s: Option<f64>,
    /// |truth − reference| over the guided flight (f_akro = 0, in the air): RMS and max [m].
    pub path_rms_m: Option<f64>,
    pub path_max_m: Option<f64>,
    pub maneuvers: Vec<ManeuverExit>,
    /// The engine failed and the run ended in an autorotation (None: the engine ran, or failed
    /// after the mission's end).
    #[serde(default)]
    pub autorotation: Option<AutorotationLanding>,
    pub draw: Draw,
}

/// A run's figures and, for the report, its track.
pub struct Flown {
    pub record: RunRecord,
    /// The trace from arming on (every 20 ms).
    pub samples: Vec<Sample>,
}

fn dist3(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn speed(v: [f64; 3]) -> f64 {
    dist3(v, [0.0; 3])
}

/// Fly run `seed` of `mission` over `d`.
pub fn fly(mission: &Mission, d: &Distribution, seed: u64) -> Flown {
    let window_s = mission.planned_s.unwrap_or(d.max_seconds).min(d.max_seconds);
    let draw = d.draw(seed, window_s);
    let mut rec = RunRecord {
        seed,
        ok: false,
        finished: false,
        fail: None,
        reason: None,
        t_arm_s: None,
        finished_s: None,
        duration_s: None,
        min_agl_m: None,
        t_min_agl_s: None,
        path_rms_m: None,
        path_max_m: None,
        maneuvers: Vec::new(),
        autorotation: None,
        draw: draw.clone(),
    };
    let fail = |mut rec: RunRecord, kind, why: String| {
        rec.fail = Some(kind);
        rec.reason = Some(why);
        Flown { record: rec, samples: Vec::new() }
    };
    let opts = match d.sim_options(seed, &draw, mission.home) {
        Ok(o) => o,
        Err(e) => return fail(rec, FailKind::Refused, e),
    };
    let mut sim = match Sim::with(opts) {
        Ok(s) => s,
        Err(e) => return fail(rec, FailKind::Refused, e.to_string()),
    };
    if let Err(e) = sim.wait_nav_ready(120.0) {
        return fail(rec, FailKind::Timeout, format!("not ready to arm: {e}"));
    }
    for c in [CoreCommand::LoadMissionItems(mission.items.clone()), CoreCommand::SetMode(FlightMode::Auto), CoreCommand::Arm] {
        if let Err(e) = sim.command(c) {
            return fail(rec, FailKind::Refused, format!("refused: {e}"));
        }
    }
    let t_arm = sim.time_s();
    rec.t_arm_s = Some(t_arm);
    let n_ev = sim.events().len();
    let n_tr = sim.trace().samples.len();
    // Stop early at a crash: nothing after it is worth simulating.
    let mut crash: Option<(f64, String)> = None;
    let mut was_in_air = false;
    // After an engine failure the run ends on the ground, disarmed (the autorotation's end).
    let mut ar_down = false;
    let mut last_air = sim.truth();
    let finished = sim.run_until(d.max_seconds, |s| {
        if s.events()[n_ev..].iter().any(|(_, e)| *e == CoreEvent::MissionFinished) {
            return true;
        }
        let failed = draw.engine_failure_s.is_some_and(|t| s.time_s() >= t);
        if failed && s.truth().on_ground && !s.status().armed && was_in_air {
            ar_down = true;
            return true;
        }
        if !s.truth().on_ground {
            last_air = s.truth();
        }
        if s.plant_fault().is_some() {
            return true;
        }
        let t = s.truth();
        let agl = -t.pos_ned_m[2];
        was_in_air |= agl > 1.0;
        let st = s.status();
        if was_in_air && agl < 0.3 && speed(t.vel_ned_m_s) > 3.0 {
            crash = Some((s.time_s(), format!("ground contact at {:.1} m/s", speed(t.vel_ned_m_s))));
        } else if !st.armed && agl > 1.0 {
            crash = Some((s.time_s(), format!("disarmed {agl:.1} m above ground")));
        }
        crash.is_some()
    }) && crash.is_none()
        && sim.plant_fault().is_none()
        && !ar_down;
    if ar_down {
        let t_fail = draw.engine_failure_s.unwrap_or(0.0);
        let detected = sim.events()[n_ev..]
            .iter()
            .find(|(t, e)| *t >= t_fail && *e == CoreEvent::ModeChanged(FlightMode::Autorotate))
            .map(|(t, _)| t - t_fail);
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(last_air.q_eb[0], last_air.q_eb[1], last_air.q_eb[2], last_air.q_eb[3]));
        let tilt = (q * nalgebra::Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees();
        let [vn, ve, vd] = last_air.vel_ned_m_s;
        let p = last_air.pos_ned_m;
        rec.autorotation = Some(AutorotationLanding {
            detected_after_s: detected,
            touchdown_vz_m_s: vd,
            touchdown_vh_m_s: vn.hypot(ve),
            touchdown_tilt_deg: tilt,
            disarmed: !sim.status().armed,
            site_error_m: sim.core().autorotation_site_ne_m().map(|t| (p[0] - t[0]).hypot(p[1] - t[1])),
        });
    }
    let finished_s = finished.then(|| sim.events()[n_ev..].iter().find(|(_, e)| *e == CoreEvent::MissionFinished).map_or(sim.time_s(), |(t, _)| *t));
    rec.finished = finished;
    rec.finished_s = finished_s;
    rec.duration_s = finished_s.map(|t| t - t_arm);
    let samples: Vec<Sample> = sim.trace().samples[n_tr..].to_vec();
    // An autorotation descends through the floor by design: the flight at height ends at the
    // engine failure.
    let t_end = match (&rec.autorotation, draw.engine_failure_s) {
        (Some(_), Some(t)) => t,
        _ => finished_s.unwrap_or(sim.time_s()),
    };
    let flight: Vec<&Sample> = samples.iter().filter(|s| s.t_s <= t_end).collect();

    // Floor: from the first sample at or above it to the end of the flight at height (the
    // start of a final NAV_LAND/RTL item, or the last sample at or above the floor). The lowest
    // point: over the same span from the end of the takeoff on (the climb is not a low point).
    let agl = |s: &Sample| -s.truth.pos_ned_m[2];
    let command = |s: &Sample| s.item_seq.and_then(|q| mission.items.iter().find(|i| i.seq == q)).map(|i| i.command);
    let mut floor_breach = None;
    if let Some(first) = flight.iter().position(|s| agl(s) >= d.floor_m) {
        use akro_core::traj::cmd;
        let descent = flight[first..].iter().position(|s| matches!(command(s), Some(cmd::NAV_LAND | cmd::NAV_RETURN_TO_LAUNCH))).map(|i| first + i);
        let last = match descent {
            Some(i) => i.saturating_sub(1).max(first),
            None if finished => flight.iter().rposition(|s| agl(s) >= d.floor_m).unwrap_or(first),
            None => flight.len() - 1,
        };
        let w = &flight[first..=last];
        let climbed = w.iter().position(|s| command(s).is_some_and(|c| c != cmd::NAV_TAKEOFF)).unwrap_or(0);
        if let Some(low) = w[climbed..].iter().min_by(|a, b| agl(a).total_cmp(&agl(b))) {
            rec.min_agl_m = Some(agl(low));
            rec.t_min_agl_s = Some(low.t_s);
        }
        floor_breach = w.iter().find(|s| agl(s) < d.floor_m).map(|s| {
            let low = w.iter().map(|s| agl(s)).fold(f64::INFINITY, f64::min);
            let item = s.item_seq.map_or(String::new(), |q| format!(" in item {q} ({})", mission.item_name(q)));
            (s.t_s, format!("below the {} m floor at t {:.1} s{item}, lowest {low:.1} m above ground", d.floor_m, s.t_s))
        });
    }
    // Fence: the true position against the mission's zones, without margin.
    let mut fence_breach = None;
    if !mission.fence.is_empty() {
        let mut g = Geofence::default();
        g.config = FenceConfig { enabled: true, types: fence_type::POLYGON, margin_m: 0.0, ..Default::default() };
        g.geometry = mission.fence.clone();
        fence_breach = flight.iter().find_map(|s| match g.check(s.truth.pos_ned_m) {
            (0, _) => None,
            (_, why) => Some((s.t_s, format!("outside the fence at t {:.1} s: {}", s.t_s, why.unwrap_or_default()))),
        });
    }
    // Path deviation over the guided flight in the air.
    let guided: Vec<f64> = flight
        .iter()
        .filter(|s| s.f_akro == 0.0 && s.landed == akro_core::LandedState::InAir)
        .filter_map(|s| s.ref_pos_ned_m.map(|r| dist3(s.truth.pos_ned_m, r)))
        .collect();
    if !guided.is_empty() {
        rec.path_rms_m = Some((guided.iter().map(|e| e * e).sum::<f64>() / guided.len() as f64).sqrt());
        rec.path_max_m = Some(guided.iter().copied().fold(0.0, f64::max));
    }
    // Each maneuver at its exit.
    for (t, e) in &sim.events()[n_ev..] {
        if let CoreEvent::ManeuverFinished { item_seq } = e {
            let i = samples.partition_point(|s| s.t_s < *t);
            if let Some(s) = samples.get(i) {
                if let Some(r) = s.ref_pos_ned_m {
                    rec.maneuvers.push(ManeuverExit {
                        seq: *item_seq,
                        name: mission.item_name(*item_seq),
                        exit_err_m: dist3(s.truth.pos_ned_m, r),
                        exit_height_err_m: r[2] - s.truth.pos_ned_m[2],
                    });
                }
            }
        }
    }
    // The first failure in time.
    let plant = sim.plant_fault().map(|(t, e)| (*t, FailKind::PlantFault, format!("plant fault at t {t:.2} s: {e}")));
    let mut fails: Vec<(f64, FailKind, String)> = [
        plant,
        crash.map(|(t, w)| (t, FailKind::Crash, format!("crash at t {t:.1} s: {w}"))),
        floor_breach.map(|(t, w)| (t, FailKind::Floor, w)),
        fence_breach.map(|(t, w)| (t, FailKind::Fence, w)),
    ]
    .into_iter()
    .flatten()
    .collect();
    fails.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((_, k, w)) = fails.into_iter().next() {
        rec.fail = Some(k);
        rec.reason = Some(w);
    } else if let Some(a) = &rec.autorotation {
        let how = format!(
            "engine failure at t {:.1} s: autorotated{} and landed at {:.2} m/s down, {:.2} m/s across, tilt {:.1}°{}",
            draw.engine_failure_s.unwrap_or(0.0),
            a.detected_after_s.map_or(String::new(), |t| format!(" ({t:.2} s to detect)")),
            a.touchdown_vz_m_s,
            a.touchdown_vh_m_s,
            a.touchdown_tilt_deg,
            a.site_error_m.map_or(", straight ahead (no site in reach)".to_string(), |e| format!(", {e:.0} m from the site"))
        );
        if !a.soft() {
            rec.fail = Some(FailKind::HardAutorotation);
        }
        rec.reason = Some(how);
    } else if !finished {
        rec.fail = Some(FailKind::Timeout);
        rec.reason = Some(format!("mission not finished {:.0} s after arming; current item {:?}", d.max_seconds, sim.status().mission_current));
    }
    rec.ok = rec.fail.is_none();
    Flown { record: rec, samples }
}
