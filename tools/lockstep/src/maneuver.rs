//! One aerobatic maneuver flown as a mission item between two straight legs, and the figures
//! issue 16 asks for: path deviation from R* inside the maneuver, height lost beyond the plan,
//! exit attitude error, largest servo step, completion. Used by `akro-maneuver-table` (the
//! 50-run Monte Carlo over ±20 % plants) and the short closed-loop tests.

use crate::{items, perturbed_params, Sim, SimOptions};
use akro_core::traj::{cmd, compile, Envelope, StartState};
use akro_core::{CoreEvent, MissionItem};
use nalgebra::Vector3;
use sim_plant::{Turbulence, WindConfig};

/// A maneuver to fly: its name, the item (seq 2) and the altitude of the legs [m AGL].
#[derive(Debug, Clone, Copy)]
pub struct ManeuverCase {
    pub name: &'static str,
    pub item: fn() -> MissionItem,
    pub alt_m: f64,
}

/// The maneuvers of the table: loop, aileron roll entered level at 22 m/s and at the thesis's
/// 29 m/s (a dive), hammerhead both ways, flip in place both ways, funnel (10 m, 45°, one turn).
/// The legs are high enough for the open-loop mode's losses (the figures are about tracking,
/// not about the compiler's floor).
pub const CASES: [ManeuverCase; 8] = [
    ManeuverCase { name: "loop", item: || items::loop_(2, 0.0), alt_m: 80.0 },
    ManeuverCase { name: "aileron roll 22 m/s", item: || items::aileron_roll(2, 22.0, 1.0), alt_m: 80.0 },
    ManeuverCase { name: "aileron roll 29 m/s", item: || items::aileron_roll(2, 29.0, -1.0), alt_m: 100.0 },
    ManeuverCase { name: "hammerhead right", item: || items::hammerhead(2, 0.0, 1.0), alt_m: 100.0 },
    ManeuverCase { name: "hammerhead left", item: || items::hammerhead(2, 0.0, -1.0), alt_m: 100.0 },
    ManeuverCase { name: "flip back", item: || items::flip(2, 1.0), alt_m: 60.0 },
    ManeuverCase { name: "flip front", item: || items::flip(2, -1.0), alt_m: 60.0 },
    ManeuverCase { name: "funnel 10 m 45°", item: || items::funnel(2, 0.0, 0.0, 0.0, 0.0), alt_m: 60.0 },
];

/// Figures of one flight of one maneuver.
#[derive(Debug, Clone, Copy)]
pub struct ManeuverFigures {
    /// |true position − R*| over the aerobatic part (f_akro = 1 nodes, before any re-anchoring):
    /// RMS and max [m].
    pub path_rms_m: f64,
    pub path_max_m: f64,
    /// Height lost inside the item beyond its plan: planned lowest point − flown lowest point,
    /// less the deficit at the start of the fade-in (as `tests/tests/show.rs` measures it) [m].
    pub loss_beyond_plan_m: f64,
    /// Largest attitude error (true vs q_ref) over the first second after the maneuver [rad].
    pub exit_att_err_rad: f64,
    /// Largest servo command change between ticks, 2 s before to 5 s after the maneuver.
    pub max_servo_step: f64,
    /// Lowest true height above ground in the item [m].
    pub lowest_agl_m: f64,
    /// Horizontal distance the flight went past the last waypoint along the leg, beyond the
    /// waypoint (0 if it never did) [m].
    pub overshoot_m: f64,
}

/// Options of one run: seed `seed`, plant perturbed by `perturbed_params(run)` when `perturb`,
/// light turbulence (Dryden W20 = 7.7 m/s) when `turbulence`, maneuver tracking on or off.
pub fn options(run: u64, perturb: bool, turbulence: bool, tracking: bool) -> SimOptions {
    let mut o = SimOptions::new(1000 + run);
    if perturb {
        o.plant_params = perturbed_params(run).0;
    }
    if turbulence {
        o.wind = WindConfig { steady_ned_m_s: [0.0; 3], turbulence: Some(Turbulence { w20_m_s: 7.7 }) };
    }
    o.core.limits.maneuver_tracking = tracking;
    o
}

/// The mission of a case: takeoff, a waypoint 50 m north, the maneuver, a waypoint 700 m north.
/// Before a loop, roll or hammerhead the first waypoint holds 1 s, so that the maneuver starts
/// from hover, as when the table's figures were first taken: without it the maneuver is entered
/// in line, its speed gain from the cruise speed along the leg (the compiler's joined plan,
/// measured by `akro-join-table`), and starts ≈ 7 s sooner, in another stretch of the
/// turbulence. FLIP and FUNNEL start from hover anyway.
pub fn mission(case: &ManeuverCase) -> Vec<MissionItem> {
    let alt = case.alt_m;
    let item = (case.item)();
    let hold_s = if matches!(item.command, cmd::LOOP | cmd::AILERON_ROLL | cmd::HAMMERHEAD) { 1.0 } else { 0.0 };
    vec![
        items::takeoff(0, alt),
        items::waypoint(1, [50.0, 0.0, -alt], hold_s, f32::NAN),
        item,
        items::waypoint(3, [700.0, 0.0, -alt], 0.0, f32::NAN),
    ]
}

/// Flies `case` with options `o`; the figures, or why the run failed.
pub fn fly(case: &ManeuverCase, o: SimOptions) -> Result<ManeuverFigures, String> {
    let m = mission(case);
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    let plan = compile(&m, &start, &o.core_params, &Envelope::default()).map_err(|e| format!("refused: {e}"))?;
    let mut sim = Sim::with(o).map_err(|e| e.to_string())?;
    let r = sim.fly_mission(m, 400.0);
    figures(&sim, &plan, r.map(|_| ()).map_err(|e| e.to_string()))
}

/// The figures of a flown case (`fly`), from its trace and plan.
pub fn figures(sim: &Sim, plan: &akro_core::CompiledTrajectory, r: Result<(), String>) -> Result<ManeuverFigures, String> {
    if let Some((t, e)) = sim.plant_fault() {
        return Err(format!("plant fault at {t:.1} s: {e:?}"));
    }
    r?;
    let t_start = sim.event_time(|e| matches!(e, CoreEvent::ManeuverStarted { .. })).ok_or("no maneuver")?;
    let t_stop = sim.event_time(|e| matches!(e, CoreEvent::ManeuverFinished { .. })).ok_or("maneuver never finished")?;
    let tr = sim.trace();
    let aero: Vec<_> = tr.between(t_start, t_stop).s.iter().filter(|s| s.f_akro >= 1.0).collect();
    let dev: Vec<f64> = aero
        .iter()
        .filter_map(|s| s.ref_pos_ned_m.map(|r| (Vector3::from(s.truth.pos_ned_m) - Vector3::from(r)).norm()))
        .collect();
    let n = dev.len().max(1) as f64;
    let path_rms_m = (dev.iter().map(|d| d * d).sum::<f64>() / n).sqrt();
    let path_max_m = dev.iter().copied().fold(0.0, f64::max);
    // Height beyond the plan over the whole item (speed gain, fade-in, maneuver, recovery).
    let pn: Vec<_> = plan.nodes.iter().filter(|n| n.item_seq == Some(2)).collect();
    let fl: Vec<_> = tr.samples.iter().filter(|s| s.item_seq == Some(2)).collect();
    let plan_low = pn.iter().map(|n| -n.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
    let flown_low = fl.iter().map(|s| -s.truth.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
    let (Some(p0), Some(f0)) = (pn.iter().find(|n| n.f_akro > 0.0), fl.iter().find(|s| s.f_akro > 0.0)) else {
        return Err("no fade-in".into());
    };
    let start_deficit = -p0.pos_ned_m[2] + f0.truth.pos_ned_m[2];
    let wp_n = 700.0;
    let overshoot_m = tr.samples.iter().map(|s| s.truth.pos_ned_m[0] - wp_n).fold(0.0, f64::max);
    Ok(ManeuverFigures {
        path_rms_m,
        path_max_m,
        loss_beyond_plan_m: plan_low - flown_low - start_deficit,
        exit_att_err_rad: tr.between(t_stop, t_stop + 1.0).att_err_max_rad(),
        max_servo_step: tr.between(t_start - 2.0, t_stop + 5.0).max_cmd_step(),
        lowest_agl_m: flown_low,
        overshoot_m,
    })
}

/// Worst figures over a set of runs, and how many completed.
#[derive(Debug, Clone, Copy, Default)]
pub struct Worst {
    pub runs: usize,
    pub completed: usize,
    pub path_rms_m: f64,
    pub path_max_m: f64,
    pub loss_beyond_plan_m: f64,
    pub exit_att_err_rad: f64,
    pub max_servo_step: f64,
    pub lowest_agl_m: f64,
    pub overshoot_m: f64,
    /// The run with the largest path deviation (index of `add` calls).
    pub worst_path_run: usize,
    /// Runs that meet issue 16's figures in the maneuver: path deviation RMS ≤ 2 m and max ≤ 5 m,
    /// height lost beyond plan ≤ 3 m, exit attitude error ≤ 0.1 rad, servo step ≤ 0.2.
    pub within: usize,
}

impl Worst {
    pub fn new() -> Self {
        Self { lowest_agl_m: f64::INFINITY, ..Default::default() }
    }
    pub fn add(&mut self, r: &Result<ManeuverFigures, String>) {
        self.runs += 1;
        let Ok(f) = r else { return };
        self.completed += 1;
        if f.path_rms_m <= 2.0 && f.path_max_m <= 5.0 && f.loss_beyond_plan_m <= 3.0 && f.exit_att_err_rad <= 0.1 && f.max_servo_step <= 0.2 {
            self.within += 1;
        }
        if f.path_max_m > self.path_max_m {
            self.worst_path_run = self.runs - 1;
        }
        self.path_rms_m = self.path_rms_m.max(f.path_rms_m);
        self.path_max_m = self.path_max_m.max(f.path_max_m);
        self.loss_beyond_plan_m = self.loss_beyond_plan_m.max(f.loss_beyond_plan_m);
        self.exit_att_err_rad = self.exit_att_err_rad.max(f.exit_att_err_rad);
        self.max_servo_step = self.max_servo_step.max(f.max_servo_step);
        self.lowest_agl_m = self.lowest_agl_m.min(f.lowest_agl_m);
        self.overshoot_m = self.overshoot_m.max(f.overshoot_m);
    }
}

/// The Monte Carlo options the table tools share (`akro-maneuver-table`, `akro-join-table`):
/// `--runs N`, `--mode 0|1|both` (AKRO_GUIDE), `--calm` (no turbulence), `--nominal` (no
/// perturbed plants).
#[derive(Debug, Clone)]
pub struct McArgs {
    pub runs: u64,
    /// AKRO_GUIDE modes to fly (false: open loop, true: tracked).
    pub modes: Vec<bool>,
    pub turbulence: bool,
    pub perturb: bool,
}

impl McArgs {
    /// Both modes, ±20 % plants, light turbulence, `runs` runs.
    pub fn new(runs: u64) -> Self {
        Self { runs, modes: vec![false, true], turbulence: true, perturb: true }
    }

    /// Reads the option at `args[i]` if it is one of these: Some(Ok(words used)), Some(Err(()))
    /// for a bad value, None for another option.
    pub fn take(&mut self, args: &[String], i: usize) -> Option<Result<usize, ()>> {
        let v = args.get(i + 1).map(String::as_str);
        Some(match (args[i].as_str(), v) {
            ("--runs", Some(n)) => match n.parse::<u64>() {
                Ok(n) if n >= 1 => {
                    self.runs = n;
                    Ok(2)
                }
                _ => Err(()),
            },
            ("--mode", Some(m)) => {
                self.modes = match m {
                    "0" => vec![false],
                    "1" => vec![true],
                    "both" => vec![false, true],
                    _ => return Some(Err(())),
                };
                Ok(2)
            }
            ("--calm", _) => {
                self.turbulence = false;
                Ok(1)
            }
            ("--nominal", _) => {
                self.perturb = false;
                Ok(1)
            }
            ("--runs" | "--mode", None) => Err(()),
            _ => return None,
        })
    }

    /// The heading line of a table: runs, plants and air.
    pub fn describe(&self) -> String {
        format!(
            "{} runs, plants {}, {}",
            self.runs,
            if self.perturb { "±20 %" } else { "nominal" },
            if self.turbulence { "light turbulence (W20 7.7 m/s)" } else { "calm" }
        )
    }
}
