//! Autorotation in closed loop (lockstep, EKF navigation, truth from the plant).
//!
//! GIVEN an engine failure (the plant's engine gives no torque) in hover at 100 m AGL or in
//! 10 m/s cruise at 60 m AGL WHEN AROT_ENABLE is 1 (the default) THEN the core detects it from
//! the RPM reading within a second, enters the autorotation, glides with the rotor speed held,
//! flares and touches down upright, slowly, and disarms. The 50-run campaigns (±20 % plants,
//! turbulence) are `akro-autorotation-table`'s.

use akro_core::{CoreEvent, FlightMode};
use akro_lockstep::autorotation::{cruise_case, hover_case, rally_case, turnback_case, ArFigures};
use akro_lockstep::{perturbed_params, Sim, SimOptions};
use sim_plant::{Turbulence, WindConfig};

/// What every run must show: detected within 0.5 s (the decay rule: ≈ 0.25 s from a hover),
/// on the skids upright, slowly, disarmed, the rotor never below 40 %, and not below 75 % before
/// the flare (the entry's physical floor is ≈ 83 %, docs/akrod.md "Autorotation"). Vertical < 1.0
/// m/s and horizontal < 2 m/s as the issue asks.
fn check(what: &str, f: &ArFigures) {
    println!("{what}: {f:?}");
    assert!(f.detected_after_s < 0.5, "{what}: {f:?}");
    assert!(f.entry_n_min > 0.75 && (f.glide_n_min.is_nan() || f.glide_n_min >= 0.85), "{what}: rotor before the flare {f:?}");
    assert!(f.disarmed, "{what}: {f:?}");
    assert!(f.touchdown_vz_m_s < 1.0, "{what}: vertical at touchdown {f:?}");
    assert!(f.touchdown_vh_m_s < 2.0, "{what}: horizontal at touchdown {f:?}");
    assert!(f.touchdown_tilt_deg < 15.0, "{what}: upright {f:?}");
    assert!(f.n_min > 0.4, "{what}: the rotor kept turning {f:?}");
}

#[test]
fn engine_failure_in_hover_at_100_m_lands_upright_and_slowly() {
    for seed in [5, 6, 7] {
        let f = hover_case(SimOptions::new(seed)).unwrap();
        check(&format!("hover seed {seed}"), &f);
        // The glide (once the entry has the rotor back above 88 %) holds it near 91 %.
        assert!(f.glide_n_min > 0.85 && f.glide_n_max < 1.0, "seed {seed}: {f:?}");
        assert!(f.site_chosen, "home is in reach below");
        // Home right below: overflown at the least glide speed the flare is safe from (8 m/s;
        // at 11 m/s it landed 76–85 m beyond it); the campaign's median / worst is 56 / 74 m.
        assert!(f.landing_error_m < 75.0, "seed {seed}: landed {:.1} m from home", f.landing_error_m);
    }
}

#[test]
fn engine_failure_in_cruise_at_60_m_lands_upright_and_slowly() {
    for seed in [5, 6, 7] {
        let f = cruise_case(SimOptions::new(seed)).unwrap();
        check(&format!("cruise seed {seed}"), &f);
        assert!(!f.site_chosen, "home is behind, out of reach: straight ahead");
    }
}

#[test]
fn engine_failure_with_home_behind_or_a_rally_point_in_reach_glides_to_it() {
    // 100 m up, 60 m past home flying away at 10 m/s: the glide turns back (the stop and the
    // reversal cost height: it lands 35–60 m short of home in the campaign, 100+ m nearer than
    // straight on). In a hover 150 m from home (out of reach), a rally point 70 m away.
    let f = turnback_case(SimOptions::new(5)).unwrap();
    check("turn-back", &f);
    assert!(f.site_chosen && f.landing_error_m < 65.0, "turn-back: {f:?}");
    let f = rally_case(SimOptions::new(5)).unwrap();
    check("rally", &f);
    assert!(f.site_chosen && f.landing_error_m < 20.0, "rally: {f:?}");
}

#[test]
fn engine_failure_on_perturbed_plants_in_turbulence() {
    // Three ±20 % plants in light turbulence (the campaign's first runs).
    for run in 0..3 {
        let mut o = SimOptions::new(1000 + run);
        o.plant_params = perturbed_params(run).0;
        o.wind = WindConfig { steady_ned_m_s: [0.0; 3], turbulence: Some(Turbulence { w20_m_s: 7.7 }) };
        let f = hover_case(o).unwrap();
        println!("perturbed run {run}: {f:?}");
        assert!(f.disarmed && f.touchdown_tilt_deg < 15.0, "run {run}: {f:?}");
        // The campaign's worst over 50 runs is 0.97 m/s vertical, 1.46 m/s horizontal.
        assert!(f.touchdown_vz_m_s < 1.0 && f.touchdown_vh_m_s < 2.0, "run {run}: {f:?}");
    }
}

#[test]
fn without_autorotation_the_same_failure_lands_hard() {
    // AROT_ENABLE 0, the hover case: what the autorotation buys.
    let mut o = SimOptions::new(5);
    o.core.autorotation.enabled = false;
    let mut sim = Sim::with(o).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.takeoff(100.0, 90.0).unwrap();
    sim.run_seconds(5.0);
    sim.plant_mut().set_engine_failed(true);
    let mut v_air = [0.0; 3];
    assert!(sim.run_until(120.0, |s| {
        let t = s.truth();
        if !t.on_ground {
            v_air = t.vel_ned_m_s;
        }
        t.on_ground
    }));
    println!("AROT_ENABLE 0: ground at {v_air:?} m/s");
    assert!(v_air[2] > 5.0, "{v_air:?}");
    assert!(sim.event_time(|e| matches!(e, CoreEvent::ModeChanged(FlightMode::Autorotate))).is_none());
}

#[test]
fn an_rpm_sensor_that_drops_to_zero_is_a_sensor_fault_not_an_engine_failure() {
    // GIVEN a 30 m hover WHEN the RPM pickup reads 0 from one reading to the next (the engine
    // runs) THEN no autorotation: a STATUSTEXT names the sensor fault, the hover goes on.
    let mut sim = Sim::new(5).unwrap();
    sim.hover_hold(30.0, 5.0, 1.0).unwrap();
    let t0 = sim.time_s();
    while sim.time_s() < t0 + 10.0 {
        if let Some(r) = sim.next_frame_mut().rpm.as_mut() {
            *r = 0.0;
        }
        sim.tick();
    }
    let told = sim.event_time(|e| matches!(e, CoreEvent::StatusText { text, .. } if text.starts_with("RPM sensor: reading fell to 0 rpm")));
    assert!(told.is_some_and(|t| t - t0 < 0.5), "{told:?}");
    assert!(sim.event_time(|e| matches!(e, CoreEvent::ModeChanged(FlightMode::Autorotate))).is_none());
    let t = sim.truth();
    assert!((t.pos_ned_m[2] + 30.0).abs() < 1.5 && sim.status().mode == FlightMode::Guided, "{:?} {:?}", t.pos_ned_m, sim.status().mode);
}

/// H_RSC_MODE 2 (the core's motor output to the plant's governor), a 100 m hover after the run-up.
fn hover_with_motor_channel(seed: u64) -> Sim {
    hover_with_motor_channel_at(seed, 100.0)
}

fn hover_with_motor_channel_at(seed: u64, alt_m: f64) -> Sim {
    let mut o = SimOptions::new(seed);
    o.core.rsc = akro_core::RscConfig { mode: akro_core::RscMode::Setpoint, runup_time_s: 6.0, ..akro_core::RscConfig::DEFAULT };
    let mut sim = Sim::with(o).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.command(akro_core::CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    sim.command(akro_core::CoreCommand::Arm).unwrap();
    assert!(sim.run_until(10.0, |s| s.status().rotor.runup_complete));
    sim.command(akro_core::CoreCommand::Takeoff { alt_m }).unwrap();
    assert!(sim.run_until(90.0, |s| (s.status().nav.pos_ned_m[2] + alt_m).abs() < 0.5 && s.status().nav.vel_ned_m_s[2].abs() < 0.2));
    sim.run_seconds(5.0);
    sim
}

#[test]
fn training_autorotation_idles_the_engine_and_lands() {
    // GIVEN H_RSC_MODE 2 and a 100 m hover WHEN AUTOROTATE is selected (training) THEN the motor
    // output goes to idle, the rotor is held by the descent, and the helicopter lands and disarms
    // as after an engine failure (the plant's engine is healthy throughout).
    let mut sim = hover_with_motor_channel(5);
    sim.command(akro_core::CoreCommand::SetMode(FlightMode::Autorotate)).unwrap();
    sim.run_seconds(1.0);
    assert_eq!(sim.status().mode, FlightMode::Autorotate);
    let idle = sim.last_cmd().motor;
    assert_eq!(idle, Some(0.0), "motor output at H_RSC_IDLE");
    let mut air = sim.truth();
    assert!(sim.run_until(60.0, |s| {
        if !s.truth().on_ground {
            air = s.truth();
        }
        s.truth().on_ground && !s.status().armed
    }));
    let vh = air.vel_ned_m_s[0].hypot(air.vel_ned_m_s[1]);
    println!("training autorotation: touchdown {:.2} m/s vertical, {vh:.2} m/s horizontal", air.vel_ned_m_s[2]);
    assert!(air.vel_ned_m_s[2] < 1.0 && vh < 2.0, "{:?}", air.vel_ned_m_s);
    assert_eq!(sim.status().mode, FlightMode::Loiter);
}

#[test]
fn training_autorotation_bail_out_brings_the_power_back() {
    // GIVEN a training autorotation WHEN LOITER is selected 4 s into it (≈ 30 m lower) THEN the
    // motor output ramps back, the rotor returns to its speed and the helicopter holds a hover.
    let mut sim = hover_with_motor_channel(6);
    sim.command(akro_core::CoreCommand::SetMode(FlightMode::Autorotate)).unwrap();
    sim.run_seconds(4.0);
    let h_bail = -sim.truth().pos_ned_m[2];
    sim.command(akro_core::CoreCommand::SetMode(FlightMode::Loiter)).unwrap();
    let mut h_min = h_bail;
    sim.run_until(20.0, |s| {
        h_min = h_min.min(-s.truth().pos_ned_m[2]);
        false
    });
    let om = sim.plant().rotor_speed_rad_s() / 172.8;
    let vz = sim.truth().vel_ned_m_s[2];
    println!("bail-out at {h_bail:.1} m: lowest {h_min:.1} m, 20 s later rotor {:.1} %, vz {vz:.2} m/s", 100.0 * om);
    assert!(sim.status().armed && sim.status().mode == FlightMode::Loiter);
    assert!(h_min > 10.0, "the bail-out holds height: lowest {h_min:.1} m");
    assert!((om - 1.0).abs() < 0.03 && vz.abs() < 0.5, "{om} {vz}");
}

#[test]
fn with_the_engine_out_powered_modes_are_refused() {
    let mut sim = Sim::new(5).unwrap();
    sim.hover_hold(60.0, 2.0, 1.0).unwrap();
    sim.plant_mut().set_engine_failed(true);
    assert!(sim.run_until(2.0, |s| s.status().mode == FlightMode::Autorotate));
    for c in [
        akro_core::CoreCommand::SetMode(FlightMode::Loiter),
        akro_core::CoreCommand::Rtl,
        akro_core::CoreCommand::Land,
        akro_core::CoreCommand::Takeoff { alt_m: 50.0 },
        akro_core::CoreCommand::Disarm,
    ] {
        let e = sim.command(c.clone()).unwrap_err();
        assert_eq!(e.kind, akro_core::Refusal::Denied, "{c:?}: {e:?}");
    }
    // The GCS link lost (FS_GCS_ACTION hold by default) changes nothing either.
    sim.command(akro_core::CoreCommand::GcsLink { connected: false }).unwrap();
    sim.run_seconds(0.5);
    assert_eq!(sim.status().mode, FlightMode::Autorotate);
}

#[test]
fn training_autorotation_is_refused_below_60_m() {
    let mut sim = hover_with_motor_channel_at(7, 30.0);
    let e = sim.command(akro_core::CoreCommand::SetMode(FlightMode::Autorotate)).unwrap_err();
    assert_eq!(e.kind, akro_core::Refusal::Denied);
    assert!(e.reason.contains("training needs at least 60 m above home (here 30 m)"), "{}", e.reason);
    sim.run_seconds(1.0);
    assert_eq!(sim.status().mode, FlightMode::Guided);
}

#[test]
fn a_mission_out_of_gliding_reach_is_announced_at_upload() {
    use akro_lockstep::items;
    use akro_core::CoreCommand;
    let said = |sim: &Sim| {
        sim.events()
            .iter()
            .filter_map(|(_, e)| match e {
                CoreEvent::StatusText { text, .. } if text.starts_with("Autorotation: no landing site in gliding reach") => Some(text.clone()),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
    let far = vec![items::takeoff(0, 40.0), items::waypoint(1, [300.0, 0.0, -40.0], 0.0, f32::NAN)];
    let mut sim = Sim::new(5).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    // Near home and high: nothing to tell.
    sim.command(CoreCommand::LoadMissionItems(vec![items::takeoff(0, 100.0), items::waypoint(1, [60.0, 0.0, -100.0], 0.0, f32::NAN)])).unwrap();
    assert!(said(&sim).is_empty(), "{:?}", said(&sim));
    // 300 m out at 40 m (reach 30 m): told, with the item and the figures; the mission is loaded.
    sim.command(CoreCommand::LoadMissionItems(far.clone())).unwrap();
    let t = said(&sim);
    assert_eq!(t.len(), 1, "{t:?}");
    assert!(t[0].contains("(item 1); worst at item 1: 300 m to the nearest site, reach 30 m"), "{t:?}");
    // A rally point at the far end: only the middle of the leg is left.
    sim.command(CoreCommand::SetRallyPoints(vec![[300.0, 0.0, 0.0]])).unwrap();
    sim.command(CoreCommand::LoadMissionItems(far.clone())).unwrap();
    let t = said(&sim);
    assert!(t.len() == 2 && t[1].contains(": 149 m to the nearest site"), "{t:?}");
    // AROT_ENABLE 0: no autorotation to plan for.
    let mut o = SimOptions::new(5);
    o.core.autorotation.enabled = false;
    let mut sim = Sim::with(o).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    sim.command(CoreCommand::LoadMissionItems(far)).unwrap();
    assert!(said(&sim).is_empty());
}
