//! Plant-link supervision: `CoreCommand::PlantLink` raises/clears `FailsafeKind::PlantLink`
//! (status flag, events once per change) and the "plant_link" pre-arm check refuses arming,
//! also in BYPASS; in the air only the flag changes (the core cannot fly without frames).

use akro_core::{CoreCommand, CoreEvent, FailsafeKind, FlightCore, FlightMode, LandedState, Refusal};
use akro_frames::ActuatorCmd;
use sim_plant::Plant;

use super::common;
use common::DT_S;

struct Rig {
    core: FlightCore,
    plant: Plant,
    cmd: ActuatorCmd,
}

impl Rig {
    /// On the ground, ticked until every pre-arm check passes.
    fn ready() -> Self {
        let (core, plant) = common::core_and_plant();
        let mut r = Rig { core, plant, cmd: ActuatorCmd::default() };
        for _ in 0..3000 {
            r.step(1);
            if r.core.status().prearm.all_ok() {
                break;
            }
        }
        assert!(r.core.status().prearm.all_ok(), "{:?}", r.core.status().prearm.first_failure());
        r.core.take_events();
        r
    }

    fn step(&mut self, n: usize) {
        for _ in 0..n {
            let f = self.plant.step(&self.cmd, DT_S).unwrap();
            self.cmd = self.core.step(&f);
        }
    }
}

#[test]
fn lost_plant_link_refuses_arming_until_it_is_back() {
    let mut r = Rig::ready();
    r.core.command(CoreCommand::PlantLink { ok: false }).unwrap();
    // A second report of the same state is not a new event.
    r.core.command(CoreCommand::PlantLink { ok: false }).unwrap();
    assert_eq!(r.core.take_events(), vec![CoreEvent::FailsafeTriggered(FailsafeKind::PlantLink)]);
    let st = r.core.status();
    assert!(st.failsafe.plant_link);
    assert_eq!(st.prearm.first_failure().as_deref(), Some("plant_link: plant link lost (no sensor frames)"));
    for mode in [FlightMode::Guided, FlightMode::Bypass] {
        r.core.command(CoreCommand::SetMode(mode)).unwrap();
        let e = r.core.command(CoreCommand::Arm).unwrap_err();
        assert_eq!(e.kind, Refusal::Denied, "{mode}");
        assert_eq!(e.reason, "PreArm: plant_link: plant link lost (no sensor frames)", "{mode}");
        assert!(!r.core.status().armed);
    }
    r.core.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    r.core.take_events();
    r.core.command(CoreCommand::PlantLink { ok: true }).unwrap();
    r.core.command(CoreCommand::PlantLink { ok: true }).unwrap();
    assert_eq!(r.core.take_events(), vec![CoreEvent::FailsafeCleared(FailsafeKind::PlantLink)]);
    assert!(!r.core.status().failsafe.plant_link);
    assert!(r.core.status().prearm.all_ok());
    r.core.command(CoreCommand::Arm).unwrap();
    assert!(r.core.status().armed);
}

#[test]
fn in_the_air_the_flag_changes_nothing_else() {
    let mut r = Rig::ready();
    r.core.command(CoreCommand::SetMode(FlightMode::Guided)).unwrap();
    r.core.command(CoreCommand::Arm).unwrap();
    r.core.command(CoreCommand::Takeoff { alt_m: 5.0 }).unwrap();
    r.step((12.0 / DT_S) as usize);
    assert_eq!(r.core.status().landed, LandedState::InAir);
    r.core.take_events();
    r.core.command(CoreCommand::PlantLink { ok: false }).unwrap();
    let st = r.core.status();
    assert!(st.failsafe.plant_link && st.armed);
    assert_eq!(st.mode, FlightMode::Guided);
    // Frames come back: the flight goes on where it was.
    r.core.command(CoreCommand::PlantLink { ok: true }).unwrap();
    r.step(50);
    let st = r.core.status();
    assert!(!st.failsafe.plant_link && st.armed);
    assert!((-st.nav.pos_ned_m[2] - 5.0).abs() < 1.0, "altitude {}", -st.nav.pos_ned_m[2]);
    let fs: Vec<CoreEvent> = r.core.take_events().into_iter().filter(|e| matches!(e, CoreEvent::FailsafeTriggered(_) | CoreEvent::FailsafeCleared(_))).collect();
    assert_eq!(fs, vec![CoreEvent::FailsafeTriggered(FailsafeKind::PlantLink), CoreEvent::FailsafeCleared(FailsafeKind::PlantLink)]);
}
