//! Identification sweep in the closed loop (thesis 5.2): GIVEN a core flying the simulated plant
//! WHEN `StartIdent` runs THEN Δu is added to the one channel only (u = u_mode + Δu, eq. 5.4),
//! the sweep ends at 2·t1, and it is refused on the ground / with bad parameters / during a
//! maneuver and aborted on LAND, disarm, failsafe and maneuver start.

use akro_core::traj::cmd;
use akro_core::{
    ChirpConfig, CoreCommand, CoreEvent, FlightCore, FlightMode, IdentChannel, LandedState, MissionItem, Refusal,
};
use akro_frames::ActuatorCmd;
use sim_plant::Plant;

use super::common;
use common::DT_S;

struct Rig {
    core: FlightCore,
    plant: Plant,
    cmd: ActuatorCmd,
    events: Vec<(f64, CoreEvent)>,
}

impl Rig {
    fn new() -> Self {
        let (core, plant) = common::core_and_plant();
        Rig { core, plant, cmd: ActuatorCmd::default(), events: vec![] }
    }

    fn t_s(&self) -> f64 {
        self.plant.time_us() as f64 * 1e-6
    }

    fn step(&mut self, n: usize) {
        for _ in 0..n {
            let f = self.plant.step(&self.cmd, DT_S).unwrap();
            self.cmd = self.core.step(&f);
            let t = self.t_s();
            self.events.extend(self.core.take_events().into_iter().map(|e| (t, e)));
        }
    }

    /// A command, with the events it raised recorded.
    fn command(&mut self, c: CoreCommand) -> Result<(), akro_core::CommandError> {
        let r = self.core.command(c);
        let t = self.t_s();
        self.events.extend(self.core.take_events().into_iter().map(|e| (t, e)));
        r
    }

    fn ready() -> Self {
        let mut r = Rig::new();
        for _ in 0..3000 {
            r.step(1);
            if r.core.status().prearm.all_ok() {
                break;
            }
        }
        assert!(r.core.status().prearm.all_ok());
        r
    }

    fn hovering(alt_m: f64) -> Self {
        let mut r = Rig::ready();
        r.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
        r.command(CoreCommand::Arm).unwrap();
        r.command(CoreCommand::Takeoff { alt_m }).unwrap();
        r.step(((alt_m + 10.0) / DT_S) as usize);
        assert_eq!(r.core.status().landed, LandedState::InAir);
        r.command(CoreCommand::SetMode(FlightMode::Loiter)).unwrap();
        r.step(50);
        r.events.clear();
        r
    }

    fn idents(&self) -> Vec<&CoreEvent> {
        self.events.iter().map(|(_, e)| e).filter(|e| matches!(e, CoreEvent::IdentStarted(_) | CoreEvent::IdentFinished { .. } | CoreEvent::IdentAborted { .. })).collect()
    }
}

fn chirp(channel: IdentChannel, t1_s: f64) -> ChirpConfig {
    ChirpConfig { channel, amplitude: 0.05, omega0_rad_s: 2.0, omega1_rad_s: 60.0, t1_s }
}

#[test]
fn delta_u_lands_on_the_one_channel_only() {
    // Two identical closed loops (same seed); one gets the sweep. The first sweep tick adds
    // Δu = A·sin 0 = 0, so the plant inputs are still identical at the second tick: there every
    // other servo must agree bit for bit and the chosen one differ by exactly Δu(dt).
    for ch in IdentChannel::ALL {
        let mut a = Rig::hovering(20.0);
        let mut b = Rig::hovering(20.0);
        assert_eq!(a.cmd, b.cmd);
        let c = chirp(ch, 5.0);
        a.command(CoreCommand::StartIdent(c)).unwrap();
        a.step(1);
        b.step(1);
        assert_eq!(a.cmd, b.cmd, "{ch}: Δu(0) = 0");
        let st = a.core.status().ident.expect("sweep running");
        assert_eq!((st.channel, st.delta_u, st.elapsed_s), (ch, 0.0, 0.0));
        a.step(1);
        b.step(1);
        let (ua, ub) = (a.cmd.as_array(), b.cmd.as_array());
        let du = a.core.status().ident.unwrap().delta_u;
        assert!((du - c.delta_u(DT_S)).abs() < 1e-15 && du > 0.0, "{ch}: Δu {du}");
        for i in 0..4 {
            if i == ch.index() {
                assert!(((ua[i] - ub[i]) as f64 - du).abs() < 1e-6, "{ch}: {} vs {} (Δu {du})", ua[i], ub[i]);
            } else {
                assert_eq!(ua[i], ub[i], "{ch}: channel {i} touched");
            }
        }
        assert!(b.core.status().ident.is_none());
    }
}

#[test]
fn in_bypass_the_sweep_rides_on_the_pilots_sticks() {
    // u = u_man + Δu (eq. 5.4): in BYPASS the servos are the sticks plus the sweep, exactly.
    let mut r = Rig::hovering(20.0);
    let u = r.cmd;
    let sticks = akro_core::Sticks { roll: u.d_lat, pitch: u.d_lon, throttle: (u.d_col + 1.0) / 2.0, yaw: u.d_yaw };
    r.command(CoreCommand::Sticks(sticks)).unwrap();
    r.command(CoreCommand::SetMode(FlightMode::Bypass)).unwrap();
    r.step(1);
    assert_eq!(r.core.status().landed, LandedState::InAir, "bypass knows it flies");
    let c = chirp(IdentChannel::Lon, 5.0);
    r.command(CoreCommand::StartIdent(c)).unwrap();
    let man = [sticks.roll as f64, sticks.pitch as f64, 2.0 * sticks.throttle as f64 - 1.0, sticks.yaw as f64];
    for k in 0..25 {
        r.step(1);
        let du = c.delta_u(k as f64 * DT_S);
        assert_eq!(r.core.status().ident.unwrap().delta_u, du);
        let got = r.cmd.as_array();
        for i in 0..4 {
            let want = if i == 1 { man[i] + du } else { man[i] };
            assert_eq!(got[i], want as f32, "tick {k} channel {i}");
        }
    }
}

#[test]
fn sweep_runs_2_t1_holds_the_hover_and_finishes() {
    let mut r = Rig::hovering(20.0);
    let p0 = r.core.status().nav.pos_ned_m;
    let c = chirp(IdentChannel::Lat, 4.0);
    let t0 = r.t_s();
    r.command(CoreCommand::StartIdent(c)).unwrap();
    let mut max_dev = 0.0f64;
    let mut peak = 0.0f64;
    for _ in 0..((2.0 * c.t1_s + 1.0) / DT_S) as usize {
        r.step(1);
        let st = r.core.status();
        if let Some(i) = st.ident {
            peak = peak.max(i.delta_u.abs());
            assert!((i.delta_u - c.delta_u(i.elapsed_s)).abs() < 1e-12);
        }
        let p = r.plant.truth().pos_ned_m;
        max_dev = max_dev.max(((p[0] - p0[0]).powi(2) + (p[1] - p0[1]).powi(2) + (p[2] - p0[2]).powi(2)).sqrt());
    }
    let done = r.events.iter().find(|(_, e)| matches!(e, CoreEvent::IdentFinished { channel: IdentChannel::Lat })).expect("finished");
    // The event arrives on the first tick at or after 2·t1 (t0 is the tick before the first).
    let t_done = done.0 - t0 - DT_S;
    assert!((t_done - 2.0 * c.t1_s).abs() <= DT_S + 1e-9, "done after {t_done} s");
    assert!(peak > 0.049 && peak <= 0.05, "peak Δu {peak}");
    assert!(r.core.status().ident.is_none());
    assert!(max_dev < 3.0, "hover deviation {max_dev:.2} m");
    assert!(matches!(r.idents()[0], CoreEvent::IdentStarted(s) if *s == c));
}

#[test]
fn refused_on_the_ground_with_bad_parameters_and_while_running() {
    let mut r = Rig::ready();
    let e = r.command(CoreCommand::StartIdent(chirp(IdentChannel::Lat, 5.0))).unwrap_err();
    assert_eq!(e.kind, Refusal::Denied);
    assert!(e.reason.contains("disarmed"), "{}", e.reason);
    r.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    r.command(CoreCommand::Arm).unwrap();
    let e = r.command(CoreCommand::StartIdent(chirp(IdentChannel::Lat, 5.0))).unwrap_err();
    assert!(e.kind == Refusal::Denied && e.reason.contains("on the ground"), "{e}");

    let mut r = Rig::hovering(15.0);
    let mut bad = chirp(IdentChannel::Col, 5.0);
    bad.amplitude = 0.5;
    let e = r.command(CoreCommand::StartIdent(bad)).unwrap_err();
    assert!(e.kind == Refusal::Failed && e.reason.contains("amplitude 0.5"), "{e}");
    bad = chirp(IdentChannel::Col, 1.0);
    assert!(r.command(CoreCommand::StartIdent(bad)).unwrap_err().reason.contains("t1"));
    bad = chirp(IdentChannel::Col, 5.0);
    bad.omega1_rad_s = 200.0;
    assert!(r.command(CoreCommand::StartIdent(bad)).unwrap_err().reason.contains("omega1"));
    assert!(r.idents().is_empty());
    r.command(CoreCommand::StartIdent(chirp(IdentChannel::Col, 5.0))).unwrap();
    let e = r.command(CoreCommand::StartIdent(chirp(IdentChannel::Lat, 5.0))).unwrap_err();
    assert!(e.reason.contains("running"), "{e}");
    r.step(10);
    r.command(CoreCommand::StopIdent).unwrap();
    assert!(matches!(r.idents().last(), Some(CoreEvent::IdentAborted { reason, .. }) if reason == "stopped by command"));
    r.step(1);
    assert!(r.core.status().ident.is_none());
    r.command(CoreCommand::StopIdent).unwrap();
}

#[test]
fn aborted_on_land_failsafe_and_disarm() {
    let abort_reason = |r: &Rig| match r.idents().last() {
        Some(CoreEvent::IdentAborted { reason, .. }) => reason.clone(),
        e => panic!("not aborted: {e:?}"),
    };
    let mut r = Rig::hovering(15.0);
    r.command(CoreCommand::StartIdent(chirp(IdentChannel::Lon, 20.0))).unwrap();
    r.step(20);
    r.command(CoreCommand::Land).unwrap();
    r.step(1);
    assert!(abort_reason(&r).contains("LAND"));
    assert!(r.core.status().ident.is_none());

    let mut r = Rig::hovering(15.0);
    r.command(CoreCommand::StartIdent(chirp(IdentChannel::Yaw, 20.0))).unwrap();
    r.step(20);
    r.command(CoreCommand::GcsLink { connected: false }).unwrap();
    r.step(1);
    assert!(abort_reason(&r).contains("failsafe"));

    let mut r = Rig::hovering(15.0);
    r.command(CoreCommand::StartIdent(chirp(IdentChannel::Yaw, 20.0))).unwrap();
    r.step(20);
    r.command(CoreCommand::ForceDisarm).unwrap();
    assert_eq!(abort_reason(&r), "disarmed");
    assert_eq!(r.idents().iter().filter(|e| matches!(e, CoreEvent::IdentAborted { .. })).count(), 1);
}

#[test]
fn a_maneuver_aborts_the_sweep_and_refuses_a_new_one() {
    let mut r = Rig::ready();
    let it = |seq, c, params, pos| MissionItem::new(seq, c).with_params(params).at(pos);
    let alt = 60.0; // the loop clears the compiler's aerobatic floor margin
    let items = vec![
        it(0, cmd::NAV_TAKEOFF, [0.0, 0.0, 0.0, f32::NAN], [f64::NAN, f64::NAN, -alt]),
        it(1, cmd::NAV_WAYPOINT, [0.0, 0.0, 0.0, f32::NAN], [50.0, 0.0, -alt]),
        it(2, cmd::LOOP, [0.0, 1.0, 0.0, 0.0], [f64::NAN; 3]),
        it(3, cmd::NAV_WAYPOINT, [0.0, 0.0, 0.0, f32::NAN], [700.0, 0.0, -alt]),
    ];
    r.command(CoreCommand::LoadMissionItems(items)).unwrap();
    r.command(CoreCommand::Arm).unwrap();
    r.command(CoreCommand::MissionStart { first_item: 0 }).unwrap();
    // Airborne in AUTO (the takeoff): the sweep is allowed on top of the mission.
    assert!(r.command(CoreCommand::StartIdent(chirp(IdentChannel::Yaw, 200.0))).is_err(), "on the ground");
    let mut started = false;
    let mut denied = false;
    for _ in 0..(200.0 / DT_S) as usize {
        r.step(1);
        if !started && r.core.status().landed == LandedState::InAir {
            let mut c = chirp(IdentChannel::Yaw, 200.0);
            c.amplitude = 0.01;
            r.command(CoreCommand::StartIdent(c)).unwrap();
            started = true;
        }
        if r.events.iter().any(|(_, e)| matches!(e, CoreEvent::ManeuverStarted { .. })) {
            let e = r.command(CoreCommand::StartIdent(chirp(IdentChannel::Lat, 5.0))).unwrap_err();
            assert!(e.reason.contains("maneuver"), "{e}");
            denied = true;
            break;
        }
    }
    assert!(started && denied, "started {started}, maneuver reached {denied}");
    let t_man = r.events.iter().find(|(_, e)| matches!(e, CoreEvent::ManeuverStarted { .. })).unwrap().0;
    let (t_ab, reason) = r
        .events
        .iter()
        .find_map(|(t, e)| if let CoreEvent::IdentAborted { reason, .. } = e { Some((*t, reason.clone())) } else { None })
        .expect("aborted");
    assert!(reason.contains("maneuver"), "{reason}");
    // Aborted no later than the tick the maneuver started (f_akro rises before it).
    assert!(t_ab <= t_man + 1e-9, "aborted at {t_ab}, maneuver at {t_man}");
    assert!(r.core.status().ident.is_none());
}

#[test]
fn default_sweeps_keep_the_hover_on_every_channel() {
    // The ID_* defaults (A 0.05, 2 → 60 rad/s, t1 30 s): the closed loop holds the point while the
    // sweep excites one channel (thesis 5.2: "keeping the helicopter close to the operating point").
    for ch in IdentChannel::ALL {
        let mut r = Rig::hovering(20.0);
        let p0 = r.plant.truth().pos_ned_m;
        r.command(CoreCommand::StartIdent(chirp(ch, 30.0))).unwrap();
        let mut max_dev = 0.0f64;
        let mut max_tilt = 0.0f64;
        while r.core.status().ident.is_some() || r.idents().len() < 2 {
            r.step(1);
            let t = r.plant.truth();
            let d = ((t.pos_ned_m[0] - p0[0]).powi(2) + (t.pos_ned_m[1] - p0[1]).powi(2) + (t.pos_ned_m[2] - p0[2]).powi(2)).sqrt();
            max_dev = max_dev.max(d);
            let q = t.q_eb;
            max_tilt = max_tilt.max((1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])).clamp(-1.0, 1.0).acos());
            assert!(r.t_s() < 200.0);
        }
        assert!(matches!(r.idents()[1], CoreEvent::IdentFinished { .. }), "{:?}", r.idents());
        println!("{ch}: largest distance from the hold point {max_dev:.2} m, largest tilt {:.1} deg", max_tilt.to_degrees());
        assert!(max_dev < 3.0, "{ch}: {max_dev:.2} m");
    }
}
