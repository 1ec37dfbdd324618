//! What the daemon's integration tests share: frames a ground station would send, a fake clock
//! that follows the sensor clock, and the services wired to the embedded simulation.
#![allow(dead_code)]

use akro_core::CoreConfig;
use akrod::autopilot::{Autopilot, Clock, Out};
use akrod::services::core_config;
use akrod::services::param_table::ParamValues;
use akrod::services::params::ParamStore;
use akrod::sim::Helicopter;
use akrod::wire::{char_array, encode_v2, FrameParser, RawFrame};
use mavlink::dialects::common::*;

/// `msg` as a parsed MAVLink 2 frame from a GCS (sysid 255, compid 190).
pub fn frame(msg: MavMessage) -> RawFrame {
    FrameParser::new().push(&encode_v2(255, 190, 0, &msg)).remove(0)
}

/// COMMAND_LONG to the vehicle (1, 1).
pub fn cmd(command: MavCmd, p: [f32; 7]) -> RawFrame {
    frame(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: 1,
        target_component: 1,
        confirmation: 0,
    }))
}

/// PARAM_SET of a REAL32 parameter on the vehicle (1, 1).
pub fn param_set(name: &str, v: f32) -> RawFrame {
    frame(MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: v,
        target_system: 1,
        target_component: 1,
        param_id: char_array(name),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    }))
}

/// Fake clock at sensor time `t_s` [s]: boot and wall time are the sensor time.
pub fn clock_at(t_s: f64) -> Clock {
    clock_at_us((t_s * 1e6) as u64)
}

pub fn clock_at_us(us: u64) -> Clock {
    Clock { boot_us: us, wall_us: us, unix_us: 1_700_000_000_000_000 + us }
}

/// The daemon as `run` builds it (core configured from the default parameters) around the
/// embedded simulation (real flight core and plant), no sockets; its clock is the sensor clock.
pub struct SimDaemon {
    pub ap: Autopilot,
    pub v: Helicopter,
}

impl SimDaemon {
    pub fn new(seed: u64) -> Self {
        let values = ParamValues::default();
        let cfg = CoreConfig { limits: core_config::limits(&values), failsafe: core_config::failsafe(&values), ..CoreConfig::default() };
        let controllers = akro_core::ControllerSet::from_toml_str(akro_core::ControllerSet::SHIPPED_50HZ).unwrap();
        let v = Helicopter::new(cfg, &akro_params::HeliParams::akroheli(), controllers, seed).unwrap();
        SimDaemon { ap: Autopilot::new(1, ParamStore::new()), v }
    }

    pub fn now(&self) -> Clock {
        clock_at_us(self.v.time_us())
    }

    /// A frame from the GCS; the services' answers.
    pub fn send(&mut self, f: &RawFrame) -> Vec<Out> {
        let now = self.now();
        self.ap.handle(now, f, &mut self.v)
    }

    /// One control step of the simulation, then the services' tick.
    pub fn step(&mut self) {
        self.v.step().unwrap();
        let now = self.now();
        self.ap.tick(now, &mut self.v);
    }
}

/// A helicopter hovering in GUIDED at 50 m above home.
pub fn hovering(seed: u64) -> SimDaemon {
    let mut d = SimDaemon::new(seed);
    for _ in 0..3000 {
        d.step();
        if akrod::vehicle::Vehicle::status(&d.v).prearm.all_ok() {
            break;
        }
    }
    d.send(&cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    d.send(&cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    d.send(&cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 50.0]));
    for _ in 0..(50 * 40) {
        d.step();
    }
    let t = akrod::vehicle::Vehicle::truth(&d.v).unwrap();
    assert!(akrod::vehicle::Vehicle::status(&d.v).armed && -t.pos_ned_m[2] > 45.0, "takeoff to 50 m: at {:.1} m", -t.pos_ned_m[2]);
    d
}

