//! Geofence and rally points in closed loop: a GUIDED goto out of an inclusion polygon, above the
//! maximum altitude and into an exclusion circle each trigger FENCE_ACTION (RTL) once, and the
//! truth goes no more than the braking distance from cruise speed past the fence; RTL lands at the nearest rally point;
//! arming is refused outside the fence; report-only does not change the mode.

use akro_core::geofence::{breach, fence_type};
use akro_core::{CoreCommand, FenceAction, FenceCircle, FenceConfig, FenceGeometry, FencePolygon, FlightMode, Refusal};
use akro_lockstep::Sim;

fn square(half_m: f64) -> FencePolygon {
    FencePolygon { inclusion: true, vertices_ne_m: vec![[-half_m, -half_m], [half_m, -half_m], [half_m, half_m], [-half_m, half_m]] }
}

fn fenced(seed: u64, geometry: FenceGeometry, types: u8, action: FenceAction, alt_max_m: f64) -> Sim {
    let mut sim = Sim::new(seed).unwrap();
    sim.command(CoreCommand::SetFence(geometry)).unwrap();
    sim.command(CoreCommand::SetFenceConfig(FenceConfig { enabled: true, action, types, alt_max_m, margin_m: 2.0, ..Default::default() })).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.takeoff(10.0, 40.0).unwrap();
    sim
}

fn goto(sim: &mut Sim, pos_ned_m: [f64; 3]) {
    sim.command(CoreCommand::Reposition { pos_ned_m, yaw_rad: f64::NAN }).unwrap();
}

/// Run until disarmed on the ground (≤ `max_s`); the largest value of `f(truth position)` seen.
fn max_until_landed(sim: &mut Sim, max_s: f64, f: impl Fn([f64; 3]) -> f64) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    let landed = sim.run_until(max_s, |s| {
        worst = worst.max(f(s.truth().pos_ned_m));
        !s.status().armed
    });
    assert!(landed, "not landed: {:?} mode {:?}", sim.truth().pos_ned_m, sim.status().mode);
    worst
}

#[test]
fn guided_goto_out_of_the_polygon_returns_and_lands_home() {
    let mut sim = fenced(11, FenceGeometry { polygons: vec![square(40.0)], circles: vec![] }, fence_type::POLYGON, FenceAction::RtlOrLand, 100.0);
    goto(&mut sim, [0.0, 80.0, -10.0]);
    assert!(sim.run_until(40.0, |s| s.status().mode == FlightMode::Rtl), "no RTL: {:?}", sim.truth().pos_ned_m);
    let st = sim.status().fence;
    assert_eq!((st.breach_count, st.last_breach), (1, breach::POLYGON));
    let past = max_until_landed(&mut sim, 120.0, |p| p[1] - 40.0);
    let p = sim.truth().pos_ned_m;
    println!("polygon: at most {past:.2} m past the east edge; landed at {p:.2?}");
    // Measured 5.8 m (seed 11): the breach is declared 2 m (FENCE_MARGIN) inside the edge at
    // 5 m/s, and the RTL leg starts from rest at the breach point, so the helicopter brakes
    // through the margin and about 6 m beyond (see docs/akrod.md "Geofence").
    assert!(past < 7.5, "{past:.2} m past the fence");
    assert!(p[0].hypot(p[1]) < 2.5, "landed {p:?} away from home");
    assert_eq!(sim.status().fence.breach_count, 1, "one action per breach");
}

#[test]
fn climb_above_the_maximum_altitude_returns() {
    let mut sim = fenced(12, FenceGeometry::default(), fence_type::ALT_MAX, FenceAction::RtlOrLand, 20.0);
    goto(&mut sim, [0.0, 0.0, -40.0]);
    assert!(sim.run_until(60.0, |s| s.status().mode == FlightMode::Rtl), "no RTL at {:?}", sim.truth().pos_ned_m);
    assert_eq!(sim.status().fence.last_breach, breach::ALT_MAX);
    let top = max_until_landed(&mut sim, 120.0, |p| -p[2]);
    println!("altitude: highest {top:.2} m, fence 20 m");
    assert!(top < 22.0, "climbed to {top:.2} m");
}

#[test]
fn rtl_after_a_ceiling_breach_returns_below_the_ceiling() {
    // 40 m east at 30 m with the fence off, then a 20 m ceiling is enabled: breached at 30 m,
    // RTL descends to 18 m (ceiling − margin) first and flies home there, not at 30 m.
    let mut sim = fenced(18, FenceGeometry::default(), fence_type::ALT_MAX, FenceAction::RtlOrLand, 100.0);
    goto(&mut sim, [0.0, 40.0, -30.0]);
    assert!(sim.run_until(60.0, |s| (s.truth().pos_ned_m[1] - 40.0).abs() < 1.5 && (s.truth().pos_ned_m[2] + 30.0).abs() < 1.0));
    let ceiling = FenceConfig { enabled: true, types: fence_type::ALT_MAX, alt_max_m: 20.0, margin_m: 2.0, ..Default::default() };
    sim.command(CoreCommand::SetFenceConfig(ceiling)).unwrap();
    assert!(sim.run_until(5.0, |s| s.status().mode == FlightMode::Rtl), "no RTL at {:?}", sim.truth().pos_ned_m);
    assert_eq!(sim.status().fence.last_breach, breach::ALT_MAX);
    let at_breach = sim.truth().pos_ned_m;
    // The return leg is flown below the ceiling (by the margin): the height on arrival over home.
    let mut over_home = None;
    assert!(sim.run_until(120.0, |s| {
        let p = s.truth().pos_ned_m;
        if over_home.is_none() && p[0].hypot(p[1]) < 2.0 {
            over_home = Some(-p[2]);
        }
        !s.status().armed
    }));
    let over_home = over_home.expect("RTL came home");
    println!("ceiling RTL: breach at {at_breach:.1?}, over home at {over_home:.2} m, ceiling 20 m");
    assert!((over_home - 18.0).abs() < 1.5, "came home at {over_home:.2} m, not under the ceiling");
    assert!(at_breach[1] > 35.0, "breached away from home: {at_breach:?}");
}

#[test]
fn an_exclusion_circle_on_the_way_is_not_entered() {
    let g = FenceGeometry { polygons: vec![], circles: vec![FenceCircle { inclusion: false, center_ne_m: [0.0, 40.0], radius_m: 10.0 }] };
    let mut sim = fenced(13, g, fence_type::POLYGON, FenceAction::RtlOrLand, 100.0);
    goto(&mut sim, [0.0, 80.0, -10.0]);
    assert!(sim.run_until(40.0, |s| s.status().mode == FlightMode::Rtl));
    let depth = max_until_landed(&mut sim, 120.0, |p| 10.0 - p[0].hypot(p[1] - 40.0));
    println!("exclusion circle: at most {depth:.2} m inside");
    // Measured 6.7 m (seed 13): braking from 5 m/s as at the polygon, on a curved boundary.
    assert!(depth < 8.5, "{depth:.2} m into the exclusion circle");
}

#[test]
fn rtl_lands_at_the_nearest_rally_point() {
    let mut sim = Sim::new(14).unwrap();
    sim.command(CoreCommand::SetRallyPoints(vec![[30.0, 30.0, -10.0], [-100.0, 0.0, -10.0]])).unwrap();
    assert_eq!(sim.command(CoreCommand::SetRallyPoints(vec![[f64::NAN, 0.0, 0.0]])).unwrap_err().kind, Refusal::Failed);
    sim.wait_nav_ready(60.0).unwrap();
    sim.takeoff(10.0, 40.0).unwrap();
    goto(&mut sim, [20.0, 15.0, -10.0]);
    assert!(sim.run_until(40.0, |s| {
        let p = s.truth().pos_ned_m;
        (p[0] - 20.0).hypot(p[1] - 15.0) < 1.5
    }));
    sim.command(CoreCommand::Rtl).unwrap();
    max_until_landed(&mut sim, 120.0, |_| 0.0);
    let p = sim.truth().pos_ned_m;
    println!("rally RTL landed at {p:.2?} (rally point 30, 30)");
    assert!((p[0] - 30.0).hypot(p[1] - 30.0) < 2.5, "landed {p:?}, not at the rally point");
    assert!(sim.truth().on_ground);
}

#[test]
fn arming_outside_the_fence_is_refused_and_report_only_keeps_the_mode() {
    // Home outside an inclusion square north of it: pre-arm refuses with the reason.
    let north = FencePolygon { inclusion: true, vertices_ne_m: vec![[20.0, -10.0], [60.0, -10.0], [60.0, 10.0], [20.0, 10.0]] };
    let mut sim = Sim::new(15).unwrap();
    sim.command(CoreCommand::SetFence(FenceGeometry { polygons: vec![north], circles: vec![] })).unwrap();
    sim.command(CoreCommand::SetFenceConfig(FenceConfig { enabled: true, types: fence_type::POLYGON, ..Default::default() })).unwrap();
    let bad = FenceGeometry { polygons: vec![FencePolygon { inclusion: true, vertices_ne_m: vec![[0.0, 0.0], [1.0, 1.0]] }], circles: vec![] };
    assert_eq!(sim.command(CoreCommand::SetFence(bad)).unwrap_err().kind, Refusal::Failed);
    let _ = sim.wait_nav_ready(30.0);
    sim.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    let e = sim.command(CoreCommand::Arm).unwrap_err();
    assert_eq!(e.kind, Refusal::Denied);
    assert!(e.reason.contains("fence") && e.reason.contains("inclusion polygon 0"), "{e}");
    // Report only: the breach is counted and told, the goto goes on.
    let mut sim = fenced(16, FenceGeometry { polygons: vec![square(30.0)], circles: vec![] }, fence_type::POLYGON, FenceAction::Report, 100.0);
    goto(&mut sim, [0.0, 50.0, -10.0]);
    assert!(sim.run_until(40.0, |s| s.truth().pos_ned_m[1] > 45.0));
    assert_eq!(sim.status().mode, FlightMode::Guided);
    assert_eq!(sim.status().fence.breach_count, 1);
    assert_eq!(sim.status().fence.breaches, breach::POLYGON);
}

#[test]
fn a_breach_in_a_pilot_mode_is_reported_not_acted_on() {
    let mut sim = Sim::new(17).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.takeoff(10.0, 40.0).unwrap();
    sim.command(CoreCommand::SetMode(FlightMode::Stabilize)).unwrap();
    sim.command(CoreCommand::Sticks(akro_core::Sticks { roll: 0.0, pitch: 0.0, throttle: 0.5, yaw: 0.0 })).unwrap();
    // A 5 m ceiling while at 10 m: breached at once.
    sim.command(CoreCommand::SetFenceConfig(FenceConfig { enabled: true, types: fence_type::ALT_MAX, alt_max_m: 5.0, ..Default::default() })).unwrap();
    sim.run_seconds(1.0);
    assert_eq!(sim.status().mode, FlightMode::Stabilize, "the pilot keeps the helicopter");
    assert_eq!(sim.status().fence.breach_count, 1);
    let told = sim.events().iter().any(|(_, e)| matches!(e, akro_core::CoreEvent::StatusText { text, .. } if text.starts_with("fence breach, reported: altitude")));
    assert!(told, "{:?}", sim.events().iter().rev().take(5).collect::<Vec<_>>());
}

/// FENCE_ALT_MIN (in the core since issue 18; FENCE_ENABLE off: the floor counts on its own):
/// not while climbing out below it, then a descent below it in GUIDED switches to RTL, once.
#[test]
fn the_altitude_floor_counts_once_climbed_above_and_returns_below_it() {
    use akro_core::CoreEvent;
    let mut sim = Sim::new(13).unwrap();
    sim.command(CoreCommand::SetFenceConfig(FenceConfig { alt_min_m: 25.0, ..Default::default() })).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.takeoff(10.0, 40.0).unwrap();
    sim.run_seconds(5.0);
    assert_eq!(sim.status().mode, FlightMode::Guided, "below the floor since the takeoff: it does not count yet");
    goto(&mut sim, [0.0, 0.0, -40.0]);
    assert!(sim.run_until(40.0, |s| -s.status().nav.pos_ned_m[2] > 38.0), "climb to 40 m");
    goto(&mut sim, [0.0, 0.0, -15.0]);
    assert!(sim.run_until(40.0, |s| s.status().mode == FlightMode::Rtl), "no RTL below the floor: {:?}", sim.truth().pos_ned_m);
    let said = sim.events().iter().any(|(_, e)| matches!(e, CoreEvent::StatusText { text, .. } if text.contains("below floor 25.0 m, RTL")));
    assert!(said, "the breach is announced");
    let alt = -sim.status().nav.pos_ned_m[2];
    println!("floor 25 m: RTL at {alt:.2} m");
    assert!((23.0..25.0).contains(&alt), "RTL at {alt:.2} m, just below the floor");
    // The RTL lands at home: the floor does not fight the landing.
    assert!(sim.run_until(120.0, |s| !s.status().armed), "RTL lands: {:?}", sim.truth().pos_ned_m);
}
