//! Rotor speed in closed loop (lockstep, EKF navigation).
//!
//! GIVEN H_RSC_MODE 2 (the core's motor output to the plant's governor) WHEN armed in GUIDED
//! THEN a takeoff is refused during the run-up with the seconds left, accepted after it, and the
//! hover holds the nominal rotor speed within 1 %; an AUTO mission started during the run-up
//! waits for it. GIVEN an engine failure in hover with no autorotation mode (the baseline of
//! issue 20) THEN the figures of the rotor speed decay and the descent are reported.

use akro_core::{CoreCommand, CoreEvent, FlightMode, LandedState, Refusal, RscConfig, RscMode};
use akro_lockstep::items;
use akro_lockstep::{Sim, SimOptions};

const OMEGA_NOM: f64 = 172.8;

fn with_rsc(seed: u64) -> SimOptions {
    let mut o = SimOptions::new(seed);
    o.core.rsc = RscConfig { mode: RscMode::Setpoint, runup_time_s: 6.0, ..RscConfig::DEFAULT };
    o
}

fn runup_done_at(sim: &Sim) -> Option<f64> {
    sim.event_time(|e| matches!(e, CoreEvent::StatusText { text, .. } if text == "Rotor run-up complete"))
}

#[test]
fn guided_takeoff_waits_for_the_run_up_and_hovers_at_nominal_speed() {
    let mut sim = Sim::with(with_rsc(3)).unwrap();
    sim.wait_nav_ready(60.0).unwrap();
    assert!(sim.plant().rotor_speed_rad_s() < 1.0, "disarmed, motor at idle: the rotor stands");
    sim.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    sim.command(CoreCommand::Arm).unwrap();
    let t_arm = sim.time_s();
    sim.run_seconds(2.0);
    let e = sim.command(CoreCommand::Takeoff { alt_m: 10.0 }).unwrap_err();
    assert_eq!(e.kind, Refusal::TemporarilyRejected);
    assert!(e.reason.starts_with("Takeoff refused: rotor run-up 4.0 s left"), "{}", e.reason);
    let om_2s = sim.plant().rotor_speed_rad_s();
    assert!(sim.run_until(10.0, |s| runup_done_at(s).is_some()), "run-up never completed");
    let t_done = runup_done_at(&sim).unwrap() - t_arm;
    let om_done = sim.plant().rotor_speed_rad_s();
    sim.command(CoreCommand::Takeoff { alt_m: 10.0 }).unwrap();
    let ok = sim.run_until(40.0, |s| s.status().landed == LandedState::InAir && (s.status().nav.pos_ned_m[2] + 10.0).abs() < 0.5);
    assert!(ok, "no takeoff");
    sim.run_seconds(10.0);
    let mut dev: f64 = 0.0;
    let mut min_om = f64::INFINITY;
    let n = (20.0 / sim.dt_s()) as usize;
    for _ in 0..n {
        sim.tick();
        let om = sim.plant().rotor_speed_rad_s();
        dev = dev.max((om / OMEGA_NOM - 1.0).abs());
        min_om = min_om.min(om);
    }
    let st = sim.status();
    println!(
        "run-up: rotor {:.1} rad/s 2 s after arming, complete at {t_done:.2} s ({om_done:.1} rad/s); hover 20 s: rotor speed within {:.3} % of nominal (RPM reading {:?})",
        om_2s,
        100.0 * dev,
        st.rotor.rpm
    );
    assert!((t_done - 6.0).abs() < 0.05, "{t_done}");
    assert!(om_2s > 0.5 * OMEGA_NOM && om_done > 0.98 * OMEGA_NOM, "{om_2s} {om_done}");
    assert!(dev < 0.01, "hover holds the nominal speed within 1 %: {dev}");
    assert!(st.rotor.rpm.is_some_and(|r| (r as f64 - 1650.0).abs() < 30.0), "{:?}", st.rotor);
}

#[test]
fn auto_mission_started_during_the_run_up_waits_for_it() {
    let mut sim = Sim::with(with_rsc(4)).unwrap();
    let m = vec![items::takeoff(0, 10.0), items::land(1, [0.0, 0.0, 0.0])];
    let t_end = sim.fly_mission(m, 120.0).unwrap();
    let t_done = runup_done_at(&sim).expect("run-up announced");
    let t_armed = sim.event_time(|e| *e == CoreEvent::Armed).unwrap();
    let t_lift = sim.trace().all().s.iter().find(|s| s.truth.pos_ned_m[2] < -0.2).map(|s| s.t_s).unwrap();
    let waited = sim.events().iter().any(|(_, e)| matches!(e, CoreEvent::StatusText { text, .. } if text.starts_with("AUTO: mission starts after the rotor run-up")));
    println!("AUTO: armed {t_armed:.2} s, run-up complete {t_done:.2} s, lift-off {t_lift:.2} s, mission finished {t_end:.2} s");
    assert!(waited);
    assert!(t_lift > t_done && t_done - t_armed > 5.9, "lift-off only after the run-up");
    // Landed and disarmed: the output at idle, the rotor spools down.
    let om0 = sim.plant().rotor_speed_rad_s();
    sim.run_seconds(10.0);
    let om1 = sim.plant().rotor_speed_rad_s();
    println!("spool-down after the landing: {om0:.1} → {om1:.1} rad/s in 10 s");
    assert!(!sim.status().armed && om1 < 0.8 * om0);
}

#[test]
fn engine_failure_in_hover_without_autorotation_baseline() {
    // The baseline for the autorotation work (AROT_ENABLE 0): the core does nothing about the
    // engine; its heave loop keeps asking for hover thrust, which the slowing rotor cannot give.
    let mut o = SimOptions::new(5);
    o.core.autorotation.enabled = false;
    let mut sim = Sim::with(o).unwrap();
    sim.hover_hold(30.0, 5.0, 1.0).unwrap();
    let t0 = sim.time_s();
    sim.plant_mut().set_engine_failed(true);
    let (mut t85, mut t50) = (None, None);
    let mut max_sink: f64 = 0.0;
    let mut om_min = OMEGA_NOM;
    // The velocity of the last tick in the air (the contact tick already has the impact in it).
    let mut v_air = [0.0; 3];
    let done = sim.run_until(60.0, |s| {
        let (t, om) = (s.truth(), s.plant().rotor_speed_rad_s());
        if !t.on_ground {
            v_air = t.vel_ned_m_s;
        }
        let dt = s.time_s() - t0;
        om_min = om_min.min(om);
        max_sink = max_sink.max(t.vel_ned_m_s[2]);
        if t85.is_none() && om < 0.85 * OMEGA_NOM {
            t85 = Some(dt);
        }
        if t50.is_none() && om < 0.5 * OMEGA_NOM {
            t50 = Some(dt);
        }
        t.on_ground
    });
    let touch = Some((sim.time_s() - t0, v_air)).filter(|_| done);
    let t = sim.truth();
    let (t_touch, v_touch) = touch.unwrap_or_else(|| {
        panic!("not on the ground after 60 s: height {:.1} m, vz {:.1} m/s, rotor {:.1} rad/s, plant fault {:?}, mode {:?}", -t.pos_ned_m[2], t.vel_ned_m_s[2], sim.plant().rotor_speed_rad_s(), sim.plant_fault(), sim.status().mode)
    });
    println!(
        "engine failure in hover at 30 m, no autorotation: rotor below 85 % after {:.2} s, below 50 % after {:?} s, lowest {:.0} %; \
         largest sink {max_sink:.1} m/s; ground after {t_touch:.1} s at vertical {:.1} m/s, horizontal {:.1} m/s",
        t85.unwrap_or(f64::NAN),
        t50,
        100.0 * om_min / OMEGA_NOM,
        v_touch[2],
        v_touch[0].hypot(v_touch[1])
    );
    // The core tells the ground station (STATUSTEXT CRITICAL) 0.5 s after the reading fell
    // below 90 %.
    let told = sim.event_time(|e| matches!(e, CoreEvent::StatusText { text, .. } if text.starts_with("Rotor underspeed"))).map(|t| t - t0);
    println!("underspeed announced {told:?} s after the failure");
    assert!(told.is_some_and(|t| t > 0.5 && t < 1.5), "{told:?}");
    assert!(t85.is_some_and(|t| t < 2.0), "the rotor decays within seconds: {t85:?}");
    assert!(done && t_touch < 30.0);
    assert!(v_touch[2] > 3.0, "without autorotation the touchdown is hard: {v_touch:?}");
}
