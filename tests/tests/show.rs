//! The show mission (straight flight, three circle types, pirouette, loop, aileron roll,
//! hammerhead, half loop into inverted hover and flight, pull-out, return) flies start to
//! finish, ends in hover over the start point, and is bit-identical across two runs with the
//! same seed, keeping near the planned path. Robustness: 50 Monte Carlo runs with the plant's
//! parameters perturbed ±20 %, calm and in light turbulence, different seeds: all complete and stay
//! above 15 m. The same Monte Carlo in turbulence over the 4-minute demo show of issue 6
//! (`akro_traj::demo::show_mission`, 102 m).

use akro_core::CoreEvent;
use akro_core::MissionItem;
use akro_lockstep::{show_mission, Sim, SimOptions, TraceView, SHOW_ALT_M};
use sim_plant::{Turbulence, WindConfig};
use std::time::Instant;

struct ShowFigures {
    finished_s: f64,
    end_err_h_m: f64,
    end_err_v_m: f64,
    /// Path RMS over the guided (f_akro = 0) parts [m].
    guided_path_rms_m: f64,
    guided_path_max_m: f64,
    /// RMS of estimate − reference over the guided parts (the loops' share; the rest is the
    /// navigation error) [m].
    guided_track_rms_m: f64,
    /// Largest attitude error w.r.t. q_ref inside the maneuvers [rad].
    maneuver_att_err_max_rad: f64,
    max_servo_step: f64,
    maneuvers: usize,
    /// Lowest true height above ground once the mission has reached its altitude [m].
    min_agl_m: f64,
}

/// A show to fly: its items, altitude, and the aerobatic items whose height is followed
/// (seq, name).
#[derive(Clone, Copy)]
struct Show {
    name: &'static str,
    items: fn() -> Vec<MissionItem>,
    alt_m: f64,
    tracked: &'static [(u16, &'static str)],
}

/// `akro_lockstep::show_mission` (105 m): three circle types, pirouette, loop → roll →
/// hammerhead, inverted hover and flight.
const LOCKSTEP_SHOW: Show = Show { name: "lockstep show", items: show_mission, alt_m: SHOW_ALT_M, tracked: &[(11, "loop"), (12, "aileron roll"), (13, "hammerhead")] };

/// `akro_traj::demo::show_mission` (102 m, ≈ 4 minutes): the roll entered level at 22 m/s, every
/// other maneuver at its planned entry.
const DEMO_SHOW: Show = Show {
    name: "demo show",
    items: akro_core::traj::demo::show_mission,
    alt_m: akro_core::traj::demo::SHOW_ALT_M,
    tracked: &[(5, "aileron roll"), (6, "hammerhead"), (7, "half loop"), (9, "pull-out"), (10, "loop")],
};

const DEMO_SHOW_ROLL_29: Show = Show { name: "demo show, roll at the default 29 m/s dive", items: akro_core::traj::demo::show_mission_roll_29, ..DEMO_SHOW };

/// Below this true height above ground the mission fails (the compiler's aerobatic floor is
/// 15 m, its lowest planned point in the show is ≈ 50 m) [m].
const MIN_AGL_M: f64 = 15.0;

fn figures(sim: &Sim, finished_s: f64, alt_m: f64) -> ShowFigures {
    let p = sim.truth().pos_ned_m;
    let all = sim.trace().all();
    let guided: Vec<_> = all
        .s
        .iter()
        .filter(|s| s.f_akro == 0.0 && s.ref_pos_ned_m.is_some() && s.t_s > 40.0)
        .copied()
        .collect();
    let gv = TraceView { s: &guided };
    let dmax = guided
        .iter()
        .map(|s| {
            let r = s.ref_pos_ned_m.unwrap();
            ((s.truth.pos_ned_m[0] - r[0]).powi(2) + (s.truth.pos_ned_m[1] - r[1]).powi(2) + (s.truth.pos_ned_m[2] - r[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    let trk = (guided
        .iter()
        .map(|s| {
            let r = s.ref_pos_ned_m.unwrap();
            (0..3).map(|k| (s.est_pos_ned_m[k] - r[k]).powi(2)).sum::<f64>()
        })
        .sum::<f64>()
        / guided.len().max(1) as f64)
        .sqrt();
    let man: Vec<_> = all.s.iter().filter(|s| s.f_akro == 1.0).copied().collect();
    let t_up = all.s.iter().find(|s| -s.truth.pos_ned_m[2] > 0.9 * alt_m).map_or(f64::INFINITY, |s| s.t_s);
    let min_agl_m = all
        .s
        .iter()
        .filter(|s| s.t_s >= t_up && s.t_s <= finished_s)
        .map(|s| -s.truth.pos_ned_m[2])
        .fold(f64::INFINITY, f64::min);
    ShowFigures {
        finished_s,
        end_err_h_m: p[0].hypot(p[1]),
        end_err_v_m: (p[2] + alt_m).abs(),
        guided_path_rms_m: gv.path_figures().path_rms_m,
        guided_path_max_m: dmax,
        guided_track_rms_m: trk,
        maneuver_att_err_max_rad: TraceView { s: &man }.att_err_max_rad(),
        max_servo_step: all.max_cmd_step(),
        maneuvers: sim
            .events()
            .iter()
            .filter(|(_, e)| matches!(e, CoreEvent::ManeuverFinished { .. }))
            .count(),
        min_agl_m,
    }
}

/// How far the flown (true) path keeps from the planned one (the compiled nodes as a polyline,
/// compiled from the start pose as the core does) between reaching the mission altitude and
/// the end, and the footprints: [north min, north max, east min, east max] [m].
struct OffPlan {
    worst_m: f64,
    t_worst_s: f64,
    flown: [f64; 4],
    planned: [f64; 4],
}

impl OffPlan {
    /// Whether the flown footprint lies within the planned one grown by `m` metres.
    fn flown_within_plan(&self, m: f64) -> bool {
        let (f, p) = (self.flown, self.planned);
        f[0] >= p[0] - m && f[1] <= p[1] + m && f[2] >= p[2] - m && f[3] <= p[3] + m
    }
}

fn footprint(pts: impl Iterator<Item = [f64; 3]>) -> [f64; 4] {
    pts.fold([f64::MAX, f64::MIN, f64::MAX, f64::MIN], |b, p| [b[0].min(p[0]), b[1].max(p[0]), b[2].min(p[1]), b[3].max(p[1])])
}

fn off_plan(sim: &Sim, mission: &[MissionItem], alt_m: f64, finished_s: f64) -> OffPlan {
    use akro_core::traj::{compile, Envelope, StartState};
    use nalgebra::Vector3;
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    let plan = compile(mission, &start, &akro_core::params::HeliParams::akroheli(), &Envelope::default()).unwrap();
    let pts: Vec<Vector3<f64>> = plan.nodes.iter().map(|n| Vector3::from(n.pos_ned_m)).collect();
    let dist = |p: &Vector3<f64>| {
        pts.windows(2)
            .map(|w| {
                let d = w[1] - w[0];
                let t = if d.norm_squared() > 0.0 { ((p - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
                (w[0] + d * t - p).norm()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let all = &sim.trace().samples;
    let t_up = all.iter().find(|s| -s.truth.pos_ned_m[2] > 0.9 * alt_m).map_or(f64::INFINITY, |s| s.t_s);
    let flown: Vec<_> = all.iter().filter(|s| s.t_s >= t_up && s.t_s <= finished_s).step_by(5).collect();
    let (mut worst_m, mut t_worst_s) = (0.0f64, 0.0);
    for s in &flown {
        let d = dist(&Vector3::from(s.truth.pos_ned_m));
        if d > worst_m {
            (worst_m, t_worst_s) = (d, s.t_s);
        }
    }
    OffPlan { worst_m, t_worst_s, flown: footprint(flown.iter().map(|s| s.truth.pos_ned_m)), planned: footprint(plan.nodes.iter().map(|n| n.pos_ned_m)) }
}

fn fly(o: SimOptions) -> (Sim, Result<f64, akro_lockstep::SimError>) {
    fly_show(o, &LOCKSTEP_SHOW)
}

fn fly_show(o: SimOptions, show: &Show) -> (Sim, Result<f64, akro_lockstep::SimError>) {
    let mut sim = Sim::with(o).unwrap();
    let r = sim.fly_mission((show.items)(), 900.0);
    if r.is_ok() {
        sim.run_seconds(10.0);
    }
    (sim, r)
}

#[test]
fn show_mission_flies_and_is_deterministic() {
    let t = Instant::now();
    let (a, ra) = fly(SimOptions::new(51));
    let wall = t.elapsed().as_secs_f64();
    let t_fin = ra.unwrap();
    let f = figures(&a, t_fin, SHOW_ALT_M);
    println!(
        "show: finished at {:.1} s ({} maneuvers), {wall:.2} s wall ({:.0}x real time); end {:.2} m / {:.2} m from the start point; \
         guided path rms {:.3} m (max {:.2}, estimate vs reference {:.3}); maneuver att err max {:.3} rad; max servo step {:.3}",
        f.finished_s,
        f.maneuvers,
        a.time_s() / wall,
        f.end_err_h_m,
        f.end_err_v_m,
        f.guided_path_rms_m,
        f.guided_path_max_m,
        f.guided_track_rms_m,
        f.maneuver_att_err_max_rad,
        f.max_servo_step
    );
    let o = off_plan(&a, &show_mission(), SHOW_ALT_M, t_fin);
    println!(
        "show: lowest {:.1} m above ground; flown path ≤ {:.2} m from the planned one (worst at t {:.1} s); \
         footprint N {:.0}..{:.0} E {:.0}..{:.0} m flown, N {:.0}..{:.0} E {:.0}..{:.0} m planned",
        f.min_agl_m, o.worst_m, o.t_worst_s, o.flown[0], o.flown[1], o.flown[2], o.flown[3], o.planned[0], o.planned[1], o.planned[2], o.planned[3]
    );
    assert!(o.worst_m < 10.0, "flown path {} m off the plan at t {}", o.worst_m, o.t_worst_s);
    assert!(o.flown_within_plan(10.0));
    assert!(f.min_agl_m >= MIN_AGL_M);
    assert_eq!(f.maneuvers, 5);
    // Ends in hover at the start point: the reference is there (the re-anchoring shifts are bled
    // off), the estimate holds it; the truth adds the navigation error (GPS bias σ 0.7 m per axis
    // and the decaying 5–10 m GPS step after aerobatics, NOTES §1: 1.6–2.7 m here).
    let last = *a.trace().samples.last().unwrap();
    let r = last.ref_pos_ned_m.unwrap();
    let (ref_err, est_err) = (r[0].hypot(r[1]), (last.est_pos_ned_m[0] - r[0]).hypot(last.est_pos_ned_m[1] - r[1]));
    let gps_step = a.plant().sensors().gps_aero_offset_m();
    println!(
        "show end: reference {ref_err:.2} m from the start point, estimate {est_err:.2} m from the reference, truth {:.2} m (GPS aerobatic step left {:.2} m)",
        f.end_err_h_m,
        gps_step[0].hypot(gps_step[1])
    );
    assert!(ref_err < 0.5 && est_err < 1.0);
    assert!(f.end_err_h_m < 3.5 && f.end_err_v_m < 1.0);
    let v = a.truth().vel_ned_m_s;
    assert!(v[0].hypot(v[1]) < 0.3 && v[2].abs() < 0.3, "not hovering at the end: {v:?}");
    assert!(f.guided_path_rms_m < 2.0);
    assert!(f.guided_track_rms_m < 1.0);
    assert!(f.max_servo_step <= 0.2);
    // same seed: bit-identical
    let (b, rb) = fly(SimOptions::new(51));
    assert_eq!(rb.unwrap(), t_fin);
    assert_eq!(a.trace().samples.len(), b.trace().samples.len());
    for (x, y) in a.trace().samples.iter().zip(&b.trace().samples) {
        assert_eq!(x.truth, y.truth);
        assert_eq!(x.cmd, y.cmd);
        assert_eq!(x.est_pos_ned_m, y.est_pos_ned_m);
    }
    // another seed: different noise, different trace
    let (c, _) = fly(SimOptions::new(52));
    assert_ne!(a.trace().samples[3000].truth, c.trace().samples[3000].truth);
}

/// Height per aerobatic item of the show: for each of loop, aileron roll, hammerhead (item seq
/// and name) the deficit below the plan at the start of its fade-in (what the guidance did not
/// win back after the previous maneuver) and the extra height it loses inside the item beyond its planned loss
/// (lowest point flown vs planned, less the start deficit) [m].
fn height_vs_plan(sim: &Sim, plan: &akro_core::CompiledTrajectory, tracked: &[(u16, &'static str)]) -> Vec<(&'static str, f64, f64)> {
    let mut out = Vec::new();
    for &(seq, name) in tracked {
        let pn: Vec<_> = plan.nodes.iter().filter(|n| n.item_seq == Some(seq)).collect();
        let fl: Vec<_> = sim.trace().samples.iter().filter(|s| s.item_seq == Some(seq)).collect();
        if pn.is_empty() || fl.is_empty() {
            out.push((name, f64::NAN, f64::NAN));
            continue;
        }
        let plan_low = pn.iter().map(|n| -n.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
        let flown_low = fl.iter().map(|s| -s.truth.pos_ned_m[2]).fold(f64::INFINITY, f64::min);
        // At the start of the fade-in: after the guided flight between the maneuvers.
        let (Some(p0), Some(f0)) = (pn.iter().find(|n| n.f_akro > 0.0), fl.iter().find(|s| s.f_akro > 0.0)) else {
            out.push((name, f64::NAN, f64::NAN));
            continue;
        };
        let start_deficit = -p0.pos_ned_m[2] + f0.truth.pos_ned_m[2];
        out.push((name, start_deficit, plan_low - flown_low - start_deficit));
    }
    out
}

fn show_plan(show: &Show) -> akro_core::CompiledTrajectory {
    use akro_core::traj::{compile, Envelope, StartState};
    let start = StartState { pos_ned_m: [0.0; 3], yaw_rad: 0.0, on_ground: true };
    compile(&(show.items)(), &start, &akro_core::params::HeliParams::akroheli(), &Envelope::default()).unwrap()
}

/// The lockstep show compiles bit for bit the same twice in one run
/// (`CompiledTrajectory::fingerprint`; see akro-traj's `fingerprints` for why no value is pinned
/// across machines).
#[test]
fn compiled_show_reproduced() {
    let (a, b) = (show_plan(&LOCKSTEP_SHOW).fingerprint(), show_plan(&LOCKSTEP_SHOW).fingerprint());
    println!("lockstep show fingerprint {a:#018x}");
    assert_eq!(a, b);
}

/// The 4-minute demo show of issue 6 (`akro_traj::demo`, 102 m, the aileron roll entered level at
/// 22 m/s, the others at their compiler-planned entry speed: hammerhead 19, half loop 20, loop
/// 18) flies closed-loop, within 7 m of its plan (the footprint is the plan's), and ends in hover
/// over the start point at the show altitude.
#[test]
fn demo_show_mission_flies_near_its_plan() {
    let show = DEMO_SHOW;
    let items = (show.items)();
    let t = Instant::now();
    let (sim, r) = fly_show(SimOptions::new(53), &show);
    let wall = t.elapsed().as_secs_f64();
    let t_fin = r.unwrap();
    let f = figures(&sim, t_fin, show.alt_m);
    let o = off_plan(&sim, &items, show.alt_m, t_fin);
    let plan = show_plan(&show);
    println!(
        "demo show: finished at {t_fin:.1} s (plan {:.1} s), {} maneuvers, {wall:.2} s wall ({:.0}x real time); flown path ≤ {:.2} m from the planned one \
         (worst at t {:.1} s); footprint N {:.0}..{:.0} E {:.0}..{:.0} m flown, N {:.0}..{:.0} E {:.0}..{:.0} m planned; lowest {:.1} m above ground; \
         end {:.2} m / {:.2} m from the start point",
        plan.duration_s(), f.maneuvers, sim.time_s() / wall, o.worst_m, o.t_worst_s, o.flown[0], o.flown[1], o.flown[2], o.flown[3],
        o.planned[0], o.planned[1], o.planned[2], o.planned[3], f.min_agl_m, f.end_err_h_m, f.end_err_v_m
    );
    println!(
        "demo show: guided path rms {:.3} m (max {:.2}, estimate vs reference {:.3}); maneuver att err max {:.3} rad; max servo step {:.3}",
        f.guided_path_rms_m, f.guided_path_max_m, f.guided_track_rms_m, f.maneuver_att_err_max_rad, f.max_servo_step
    );
    for (name, d, x) in height_vs_plan(&sim, &plan, show.tracked) {
        println!("  {name}: height deficit at its start {d:.1} m, loss beyond its plan {x:.1} m");
    }
    assert_eq!(f.maneuvers, 5);
    // ≈ 4 minutes from takeoff to the final hover.
    assert!(plan.duration_s() > 220.0 && plan.duration_s() < 260.0, "{}", plan.duration_s());
    assert!(o.worst_m < 7.0, "flown path {} m off the plan at t {}", o.worst_m, o.t_worst_s);
    assert!(o.flown_within_plan(7.0));
    assert!(f.min_agl_m >= MIN_AGL_M);
    assert!(f.end_err_h_m < 2.5 && f.end_err_v_m < 1.0, "{} {}", f.end_err_h_m, f.end_err_v_m);
    let v = sim.truth().vel_ned_m_s;
    assert!(v[0].hypot(v[1]) < 0.3 && v[2].abs() < 0.3, "not hovering at the end: {v:?}");
    assert!(f.guided_path_rms_m < 2.0 && f.guided_track_rms_m < 1.0 && f.max_servo_step <= 0.2);
}

/// A plant blow-up (not a flight-control failure): the simulated truth became non-finite.
fn plant_fault(sim: &Sim) -> Option<String> {
    if let Some((t, e)) = sim.plant_fault() {
        return Some(format!("t {t:.2} s: plant error: {e}"));
    }
    sim.trace().samples.iter().find_map(|s| {
        let finite = s
            .truth
            .pos_ned_m
            .iter()
            .chain(s.truth.vel_ned_m_s.iter())
            .chain(s.truth.omega_b_rad_s.iter())
            .all(|v| v.is_finite());
        (!finite).then(|| format!("t {:.2} s: non-finite truth", s.t_s))
    })
}

/// Robustness: 50 runs, plant parameters ±20 % (see `perturbed_params`), different seeds, calm.
#[test]
fn monte_carlo_50_runs_perturbed() {
    monte_carlo(false, &LOCKSTEP_SHOW);
}

/// The same 50 runs in light turbulence (Dryden, W20 = 7.7 m/s): all complete, none comes
/// below [`MIN_AGL_M`] (the aerobatic sequence's planned losses keep the compiler's floor margin,
/// and the height a maneuver loses beyond its plan is won back before the next one).
#[test]
fn monte_carlo_with_light_turbulence() {
    monte_carlo(true, &LOCKSTEP_SHOW);
}

/// The demo show's compact sequence (roll → hammerhead → half loop → pull-out → loop, the last
/// leg joined in flight and climbed at speed) in the same light turbulence, as shipped (the roll
/// entered at 22 m/s from level flight): the compiler's floor margins hold on all 50 plants.
#[test]
fn monte_carlo_demo_show_with_light_turbulence() {
    monte_carlo(true, &DEMO_SHOW);
}

/// The demo show as planned, its aileron roll at the compiler's 29 m/s dive entry, over the same
/// 50 perturbed plants: not robust. The dive is planned at δcol 0.85 on the nominal model; on
/// the weaker plants the collective saturates at 1.0 in the dive, the helicopter sinks below its
/// reference and does not recover before the open-loop roll (2/50 calm, 6/50 in turbulence
/// below 15 m, 4 to the ground). A steeper dive (δcol 0.75) needs the show 37 m higher.
#[test]
#[ignore = "the 29 m/s aileron roll's dive saturates the collective on 2/50 (calm) and 6/50 (turbulent) perturbed plants"]
fn monte_carlo_demo_show_roll_at_29_m_s() {
    monte_carlo(false, &DEMO_SHOW_ROLL_29);
    monte_carlo(true, &DEMO_SHOW_ROLL_29);
}

fn monte_carlo(turbulence: bool, show: &Show) {
    let t = Instant::now();
    let mut worst = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut failures = Vec::new();
    let mut faults = Vec::new();
    let mut n_perturbed = 0;
    let mut completed = 0;
    let mut lowest = (f64::INFINITY, 0u64);
    let plan = show_plan(show);
    // Per maneuver: worst start deficit, worst extra loss [m].
    let mut height: Vec<_> = show.tracked.iter().map(|&(_, name)| (name, f64::MIN, f64::MIN)).collect();
    for run in 0..50u64 {
        let mut o = SimOptions::new(1000 + run);
        let (p, n) = akro_lockstep::perturbed_params(run);
        n_perturbed = n;
        o.plant_params = p;
        if turbulence {
            o.wind = WindConfig {
                steady_ned_m_s: [0.0; 3],
                turbulence: Some(Turbulence { w20_m_s: 7.7 }),
            };
        }
        let (sim, r) = fly_show(o, show);
        if let Some(f) = plant_fault(&sim) {
            faults.push(format!(
                "run {run}: plant fault at {f} ({})",
                r.as_ref().err().map_or("completed".to_string(), |e| e.to_string())
            ));
            continue;
        }
        match r {
            Ok(t_fin) => {
                let f = figures(&sim, t_fin, show.alt_m);
                completed += 1;
                worst.0 = worst.0.max(f.guided_path_rms_m);
                worst.1 = worst.1.max(f.guided_path_max_m);
                worst.2 = worst.2.max(f.maneuver_att_err_max_rad);
                worst.3 = worst.3.max(f.max_servo_step);
                worst.4 = worst.4.max(f.end_err_h_m);
                worst.5 = worst.5.max(f.guided_track_rms_m);
                for (k, (name, d, x)) in height_vs_plan(&sim, &plan, show.tracked).into_iter().enumerate() {
                    height[k] = (name, height[k].1.max(d), height[k].2.max(x));
                }
                if f.min_agl_m < lowest.0 {
                    lowest = (f.min_agl_m, run);
                }
                if f.min_agl_m < MIN_AGL_M {
                    failures.push(format!("run {run}: down to {:.1} m above ground", f.min_agl_m));
                }
                if f.maneuvers != 5 {
                    failures.push(format!("run {run}: {} maneuvers", f.maneuvers));
                }
            }
            Err(e) => failures.push(format!("run {run}: {e}")),
        }
    }
    println!(
        "monte carlo, {}: 50 runs ({n_perturbed} independent factors ±20 %, turbulence {turbulence}), {:.1} s wall; {completed} completed, {} failed, \
         {} plant faults; worst: guided path rms {:.3} m (estimate vs reference {:.3}), guided path max {:.2} m, maneuver att err max {:.3} rad, \
         servo step {:.3}, end offset {:.2} m; lowest {:.1} m above ground (run {})",
        show.name,
        t.elapsed().as_secs_f64(),
        failures.len(),
        faults.len(),
        worst.0,
        worst.5,
        worst.1,
        worst.2,
        worst.3,
        worst.4,
        lowest.0,
        lowest.1
    );
    for (name, d, x) in height {
        println!("  {name}: worst height deficit at its start {d:.1} m, worst loss beyond its plan {x:.1} m");
    }
    for f in &faults {
        println!("  {f}");
    }
    for f in &failures {
        println!("  FAILED {f}");
    }
    assert_eq!(completed, 50, "{failures:#?} {faults:#?}");
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(faults.is_empty(), "plant faults: {faults:#?}");
    // Every run ends near the start point: the re-anchoring shifts are bled off in time.
    assert!(worst.4 < 4.0, "end offset {:.2} m", worst.4);
}
