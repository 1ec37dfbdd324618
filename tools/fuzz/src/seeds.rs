//! The seed inputs of every target, built from real messages and the repository's own files
//! (tests/data missions, params/*.toml). `cargo run --release -p akro-fuzz --bin write-seeds`
//! writes them to fuzz/corpus/<target>/ (committed); the smoke test runs that directory.

use crate::common::{cmd, param_set};
use crate::{command_kind as ck, mission_kind as mk, params_kind as pk, payload_of, record, SimDaemon};
use akrod::wire::RawFrame;
use akrod::wire::{char_array, encode_v1, encode_v2};
use mavlink::dialects::common::*;

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn file(rel: &str) -> Vec<u8> {
    std::fs::read(format!("{ROOT}/{rel}")).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn rec(out: &mut Vec<u8>, kind: u8, msg: &MavMessage) {
    record(out, kind, &payload_of(msg));
}

/// A record of a frame's payload (as sent: trailing zeros truncated).
fn recf(out: &mut Vec<u8>, kind: u8, f: RawFrame) {
    record(out, kind, &f.payload);
}

fn command_int(command: MavCmd, frame: MavFrame, x: i32, y: i32, z: f32) -> MavMessage {
    MavMessage::COMMAND_INT(COMMAND_INT_DATA {
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: f32::NAN,
        x,
        y,
        z,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        current: 0,
        autocontinue: 0,
    })
}

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn mission_count(count: u16, mt: MavMissionType) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA { count, target_system: 1, target_component: 1, mission_type: mt, ..Default::default() })
}

/// Home of the default configuration in 1e-7 degrees, and a point `dn_m` north of it.
fn home_e7(dn_m: f64) -> (i32, i32) {
    let h = akro_core::CoreConfig::default().home;
    (((h.lat_deg + dn_m / 111_195.0) * 1e7) as i32, (h.lon_deg * 1e7) as i32)
}

fn item_int(seq: u16, command: MavCmd, frame: MavFrame, x: i32, y: i32, z: f32, mt: MavMissionType) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        param1: 0.0,
        param2: 0.0,
        param3: 0.0,
        param4: 0.0,
        x,
        y,
        z,
        seq,
        command,
        target_system: 1,
        target_component: 1,
        frame,
        current: 0,
        autocontinue: 1,
        mission_type: mt,
    })
}

/// A three-item mission: takeoff, a waypoint 30 m north, land.
fn mission_items() -> Vec<MavMessage> {
    let (lat, lon) = home_e7(0.0);
    let (lat2, _) = home_e7(30.0);
    let f = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT;
    let m = MavMissionType::MAV_MISSION_TYPE_MISSION;
    vec![
        item_int(0, MavCmd::MAV_CMD_NAV_TAKEOFF, f, lat, lon, 10.0, m),
        item_int(1, MavCmd::MAV_CMD_NAV_WAYPOINT, f, lat2, lon, 10.0, m),
        item_int(2, MavCmd::MAV_CMD_NAV_LAND, f, lat2, lon, 0.0, m),
    ]
}

fn framer_seeds() -> Vec<(String, Vec<u8>)> {
    let msgs = vec![
        heartbeat(),
        cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).decode().unwrap(),
        param_set("WPNAV_SPEED", 7.5).decode().unwrap(),
        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 }),
        mission_count(3, MavMissionType::MAV_MISSION_TYPE_MISSION),
        mission_items().remove(1),
        command_int(MavCmd::MAV_CMD_NAV_LAND, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 900_000_000, 0, 0.0),
        MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            x: 5.0,
            y: 0.0,
            z: -10.0,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
            ..Default::default()
        }),
        MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity: MavSeverity::MAV_SEVERITY_INFO, text: char_array("hello"), ..Default::default() }),
    ];
    let mut all_v2 = vec![0x10u8];
    let mut v1_mix = vec![0x47u8];
    for (i, m) in msgs.iter().enumerate() {
        all_v2.extend(encode_v2(255, 190, i as u8, m));
        v1_mix.extend(encode_v1(255, 190, i as u8, m));
        v1_mix.extend([0x00, 0xFD, 0x55]); // noise between frames
    }
    let mut signed = vec![0xC0u8];
    let mut f = encode_v2(255, 190, 9, &heartbeat());
    f[2] = 0x01; // MAVLINK_IFLAG_SIGNED: 13 signature bytes follow (CRC now wrong: counted bad)
    f.extend([0u8; 13]);
    signed.extend(&f);
    signed.extend(encode_v2(255, 190, 10, &heartbeat()));
    vec![("v2_frames".into(), all_v2), ("v1_with_noise".into(), v1_mix), ("signed_flag".into(), signed)]
}

fn hil_seeds() -> Vec<(String, Vec<u8>)> {
    use akro_hil::codec::*;
    // Real frames from the embedded plant: a second on the ground.
    let mut d = SimDaemon::new(1);
    for _ in 0..60 {
        d.step();
    }
    let mut bytes = vec![0x20u8];
    let frame = akrod::vehicle::Vehicle::last_sensors(&d.v).expect("the plant stepped");
    let s = encode_sensor(&frame, true).expect("plant frame encodes");
    if let Some(g) = s.gps {
        bytes.extend(encode_v2(1, 1, 0, &MavMessage::HIL_GPS(g)));
    }
    bytes.extend(encode_v2(1, 1, 1, &MavMessage::HIL_SENSOR(s.sensor.clone())));
    let truth = akrod::vehicle::Vehicle::truth(&d.v).expect("embedded truth");
    bytes.extend(encode_v2(1, 1, 2, &MavMessage::HIL_STATE_QUATERNION(encode_truth(&truth).expect("truth encodes"))));
    let act = encode_actuators(frame.time_us, &akro_frames::ActuatorCmd::default(), ActuatorFlags { armed: true, lockstep: true }).unwrap();
    bytes.extend(encode_v2(1, 1, 3, &MavMessage::HIL_ACTUATOR_CONTROLS(act)));
    // A bare HIL_SENSOR payload (the target also reads its input as each HIL message's payload).
    let mut payload_only = vec![0x81u8];
    payload_only.extend(crate::payload_of(&MavMessage::HIL_SENSOR(s.sensor)));
    vec![("plant_frames".into(), bytes), ("sensor_payload".into(), payload_only)]
}

fn mission_seeds() -> Vec<(String, Vec<u8>)> {
    let items = mission_items();
    let mut upload = Vec::new();
    rec(&mut upload, mk::COUNT, &mission_count(items.len() as u16, MavMissionType::MAV_MISSION_TYPE_MISSION));
    for it in &items {
        rec(&mut upload, mk::ITEM_INT, it);
    }
    let mut download = upload.clone();
    rec(&mut download, mk::REQUEST_LIST, &MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA { target_system: 1, target_component: 1, ..Default::default() }));
    for seq in 0..items.len() as u16 {
        rec(&mut download, mk::REQUEST_INT, &MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA { seq, target_system: 1, target_component: 1, ..Default::default() }));
    }
    rec(&mut download, mk::ACK, &MavMessage::MISSION_ACK(MISSION_ACK_DATA { target_system: 1, target_component: 1, ..Default::default() }));
    rec(&mut download, mk::CLEAR_ALL, &MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA { target_system: 1, target_component: 1, ..Default::default() }));
    // An upload that stalls (timeouts and retries), a refused one and a second peer barging in.
    let mut stalled = Vec::new();
    rec(&mut stalled, mk::COUNT, &mission_count(2, MavMissionType::MAV_MISSION_TYPE_MISSION));
    rec(&mut stalled, mk::ITEM_INT, &items[0]);
    record(&mut stalled, mk::ADVANCE, &500u16.to_le_bytes());
    record(&mut stalled, mk::PEER, &[191]);
    rec(&mut stalled, mk::COUNT, &mission_count(1, MavMissionType::MAV_MISSION_TYPE_MISSION));
    record(&mut stalled, mk::ADVANCE, &5000u16.to_le_bytes());
    record(&mut stalled, mk::REFUSE, &[1]);
    record(&mut stalled, mk::PEER, &[190]);
    rec(&mut stalled, mk::COUNT, &mission_count(1, MavMissionType::MAV_MISSION_TYPE_MISSION));
    rec(&mut stalled, mk::ITEM_INT, &items[0]);
    // A fence (inclusion circle) and a rally point, in float MISSION_ITEMs.
    let (lat, lon) = home_e7(0.0);
    let mut fence = Vec::new();
    rec(&mut fence, mk::COUNT, &mission_count(1, MavMissionType::MAV_MISSION_TYPE_FENCE));
    let mut circle = item_int(0, MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, MavFrame::MAV_FRAME_GLOBAL, lat, lon, 0.0, MavMissionType::MAV_MISSION_TYPE_FENCE);
    if let MavMessage::MISSION_ITEM_INT(d) = &mut circle {
        d.param1 = 200.0;
    }
    rec(&mut fence, mk::ITEM_INT, &circle);
    rec(&mut fence, mk::COUNT, &mission_count(1, MavMissionType::MAV_MISSION_TYPE_RALLY));
    rec(
        &mut fence,
        mk::ITEM,
        &MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
            x: lat as f32 / 1e7,
            y: lon as f32 / 1e7,
            z: 20.0,
            command: MavCmd::MAV_CMD_NAV_RALLY_POINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_RALLY,
            ..Default::default()
        }),
    );
    rec(&mut fence, mk::REQUEST, &MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA { seq: 0, target_system: 1, target_component: 1, mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE }));
    vec![("upload".into(), upload), ("download_clear".into(), download), ("stalled_refused_two_peers".into(), stalled), ("fence_rally".into(), fence)]
}

fn params_seeds() -> Vec<(String, Vec<u8>)> {
    let mut a = Vec::new();
    rec(&mut a, pk::REQUEST_LIST, &MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 }));
    recf(&mut a, pk::SET, param_set("WPNAV_SPEED", 7.5));
    recf(&mut a, pk::SET, param_set("WPNAV_SPEED", 99.0));
    recf(&mut a, pk::SET, param_set("FENCE_ENABLE", f32::from_bits(1)));
    recf(&mut a, pk::SET, param_set("SIM_GPS_NOISE", 0.0));
    rec(&mut a, pk::REQUEST_READ, &MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA { param_index: -1, target_system: 1, target_component: 1, param_id: char_array("WPNAV_SPEED") }));
    rec(&mut a, pk::REQUEST_READ, &MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA { param_index: 3, target_system: 1, target_component: 1, param_id: char_array("") }));
    let mut b = Vec::new();
    record(&mut b, pk::REFUSE, &[1]);
    recf(&mut b, pk::SET, param_set("CTL_RATE_HZ", 100.0));
    record(&mut b, pk::REFUSE, &[0]);
    recf(&mut b, pk::SET, param_set("CTL_RATE_HZ", 100.0));
    recf(&mut b, pk::SET, param_set("FS_GCS_ACTION", 1.5));
    recf(&mut b, pk::SET, param_set("LIM_RATE_DPS", f32::NAN));
    vec![("list_set_read".into(), a), ("refused_then_applied".into(), b)]
}

fn commands_seeds() -> Vec<(String, Vec<u8>)> {
    let step = |out: &mut Vec<u8>, n: u8| record(out, ck::STEP, &[n]);
    // SET_MODE wire payload: custom_mode u32 (4 = ArduCopter GUIDED), target_system, base_mode (1 = custom mode enabled).
    let guided: [u8; 6] = [4, 0, 0, 0, 1, 1];
    let arm = cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let takeoff = cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, [0.0, 0.0, 0.0, f32::NAN, 0.0, 0.0, 10.0]);
    // On the ground: wait for the EKF, GUIDED, arm, take off, hover; a GCS heartbeat every
    // second throughout (without it the GCS-loss failsafe takes over).
    let mut hover = Vec::new();
    let wait = |out: &mut Vec<u8>, s: u32| {
        for _ in 0..s {
            rec(out, ck::HEARTBEAT, &heartbeat());
            step(out, 50);
        }
    };
    wait(&mut hover, 20);
    record(&mut hover, ck::SET_MODE, &guided);
    recf(&mut hover, ck::COMMAND_LONG, arm);
    recf(&mut hover, ck::COMMAND_LONG, takeoff);
    wait(&mut hover, 20);
    // Then the issue-17 traffic: out-of-range coordinates and infinite accelerations, then LAND.
    let mut wild = hover.clone();
    rec(&mut wild, ck::COMMAND_INT, &command_int(MavCmd::MAV_CMD_NAV_LAND, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 900_000_000, 0, 0.0));
    step(&mut wild, 10);
    let (lat, lon) = home_e7(20.0);
    rec(
        &mut wild,
        ck::SET_POSITION_TARGET_GLOBAL_INT,
        &MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            lat_int: -1_230_000_000,
            lon_int: lon,
            alt: 20.0,
            afx: f32::INFINITY,
            afy: f32::NEG_INFINITY,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            type_mask: PositionTargetTypemask::from_bits_truncate(0),
            ..Default::default()
        }),
    );
    step(&mut wild, 10);
    rec(
        &mut wild,
        ck::SET_POSITION_TARGET_GLOBAL_INT,
        &MavMessage::SET_POSITION_TARGET_GLOBAL_INT(SET_POSITION_TARGET_GLOBAL_INT_DATA {
            lat_int: lat,
            lon_int: lon,
            alt: 15.0,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0DF8),
            ..Default::default()
        }),
    );
    wait(&mut wild, 2);
    rec(
        &mut wild,
        ck::SET_POSITION_TARGET_LOCAL_NED,
        &MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            vx: 2.0,
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_BODY_NED,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0DC7),
            ..Default::default()
        }),
    );
    wait(&mut wild, 2);
    recf(&mut wild, ck::COMMAND_LONG, cmd(MavCmd::MAV_CMD_NAV_LAND, [0.0; 7]));
    wait(&mut wild, 4);
    // Sticks in LOITER (ArduCopter mode 5), a mission started from the air, RTL, a disarm.
    let mut sticks = hover.clone();
    recf(&mut sticks, ck::COMMAND_LONG, cmd(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    for r in [500i16, -1000, 32767] {
        rec(&mut sticks, ck::MANUAL_CONTROL, &MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA { x: r, y: -r, z: 500, r: r / 2, target: 1, ..Default::default() }));
        step(&mut sticks, 25);
    }
    rec(&mut sticks, ck::MISSION_COUNT, &mission_count(3, MavMissionType::MAV_MISSION_TYPE_MISSION));
    for it in mission_items() {
        rec(&mut sticks, ck::MISSION_ITEM_INT, &it);
    }
    rec(&mut sticks, ck::MISSION_SET_CURRENT, &MavMessage::MISSION_SET_CURRENT(MISSION_SET_CURRENT_DATA { seq: 1, target_system: 1, target_component: 1 }));
    recf(&mut sticks, ck::COMMAND_LONG, cmd(MavCmd::MAV_CMD_MISSION_START, [0.0; 7]));
    wait(&mut sticks, 4);
    recf(&mut sticks, ck::PARAM_SET, param_set("WPNAV_SPEED", 2.0));
    recf(&mut sticks, ck::COMMAND_LONG, cmd(MavCmd::MAV_CMD_NAV_RETURN_TO_LAUNCH, [0.0; 7]));
    wait(&mut sticks, 4);
    recf(&mut sticks, ck::COMMAND_LONG, cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, [0.0, 21196.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    wait(&mut sticks, 1);
    vec![("hover".into(), hover), ("issue17_wild_then_land".into(), wild), ("sticks_mission_rtl".into(), sticks)]
}

fn text_seeds(files: &[&str]) -> Vec<(String, Vec<u8>)> {
    files.iter().map(|f| (f.rsplit('/').next().unwrap().to_string(), file(f))).collect()
}

fn params_toml_seeds() -> Vec<(String, Vec<u8>)> {
    let mut s = akrod::services::params::ParamStore::new();
    for (n, v) in [("WPNAV_SPEED", 7.5), ("FENCE_ENABLE", 1.0), ("CTL_RATE_HZ", 100.0), ("SIM_GPS_NOISE", 2.5)] {
        s.set(n, v).expect("seed value in range");
    }
    vec![
        ("changed.toml".into(), s.to_toml().into_bytes()),
        ("integers_and_comments.toml".into(), b"# hand-written\nWPNAV_SPEED = 5\nFS_GCS_ACTION = 2 # RTL\n".to_vec()),
    ]
}

/// The seeds of target `name`: (file name, bytes).
pub fn seeds(name: &str) -> Vec<(String, Vec<u8>)> {
    match name {
        "framer" => framer_seeds(),
        "hil_codec" => hil_seeds(),
        "mission" => mission_seeds(),
        "params" => params_seeds(),
        "commands" | "commands_fake" => commands_seeds(),
        "wpl" => text_seeds(&[
            "tests/data/show_mission.waypoints",
            "tests/data/ardupilot/copter_mission_CHIAI.txt",
            "tests/data/ardupilot/copter_nav_delay.txt",
            "tests/data/ardupilot/copter_spline_mission.txt",
            "tests/data/ardupilot/copter_loiterturns_mission.txt",
        ]),
        "params_toml" => params_toml_seeds(),
        "controllers_toml" => text_seeds(&["params/controllers_50hz.toml", "params/controllers_200hz.toml"]),
        "heli_toml" => text_seeds(&["params/akroheli.toml"]),
        other => panic!("no target {other}"),
    }
}
