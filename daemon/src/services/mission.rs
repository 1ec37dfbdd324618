//! Mission protocol server (mavlink.io "Mission Protocol"), vehicle side, as an I/O-free state
//! machine: `handle(now, from, frame)` and `poll(now)` return the messages to send. Time is
//! injected (µs, monotonic) so that timeouts and retries are tested with a fake clock.
//!
//! Upload is atomic: items are collected into a new list and only replace the stored mission once
//! the whole list arrived and the injected `accept` hook (compile + load into the core) agreed.
//! A refused or aborted upload leaves the previous mission untouched.
//!
//! The geofence (MAV_MISSION_TYPE_FENCE) and the rally points (_RALLY) are two more lists with
//! the same transfer, stored independently and atomically: a complete list replaces the stored
//! one only when `services::fence` validates it (its id then changes, and the autopilot hands
//! the zones to the core); a refusal keeps the old list and never touches the mission.

use crate::decode::{self, ItemWire, MISSION_TYPE_ALL, MISSION_TYPE_FENCE, MISSION_TYPE_MISSION, MISSION_TYPE_RALLY};
use crate::wire::RawFrame;
use mavlink::dialects::common::*;
use num_traits::FromPrimitive;

/// Who we are talking to (system, component).
pub type Peer = (u8, u8);

/// MAV_MISSION_RESULT codes (the one table: `akro_traj::results`).
pub mod result {
    pub use akro_traj::results::mission::*;

    /// The code for a position the geodetic check refused: the field at fault (x latitude,
    /// y longitude, z altitude), as ArduPilot answers MAV_MISSION_INVALID_PARAM5_X/6_Y/7.
    pub fn for_geo(e: &akro_nav::geo::GeoError) -> u8 {
        use akro_nav::geo::GeoError;
        match e {
            GeoError::LatitudeOutOfRange(_) => INVALID_PARAM5_X,
            GeoError::LongitudeOutOfRange(_) => INVALID_PARAM6_Y,
            GeoError::AltitudeOutOfRange(_) => INVALID_PARAM7,
            GeoError::NotFinite => INVALID,
        }
    }
}

/// Why the `accept` hook refused a complete mission.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MissionRefusal {
    /// MAV_MISSION_RESULT.
    pub code: u8,
    /// STATUSTEXT naming the item and the reason.
    pub text: String,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionConfig {
    /// Re-request an item after this long without an answer [µs].
    pub retry_timeout_us: u64,
    /// Give up (and keep the old mission) after this many unanswered re-requests.
    pub max_retries: u32,
    /// Largest accepted mission.
    pub max_items: u16,
    /// After a finished upload, a repeated last item (our ACK was lost) is re-acknowledged for this long [µs].
    pub ack_linger_us: u64,
}

impl Default for MissionConfig {
    fn default() -> Self {
        Self { retry_timeout_us: 400_000, max_retries: 10, max_items: 1000, ack_linger_us: 5_000_000 }
    }
}

/// A message to send and to whom (None = broadcast).
#[derive(Debug, Clone, PartialEq)]
pub struct Reply {
    pub to: Option<Peer>,
    pub msg: MavMessage,
}

#[derive(Debug, Clone)]
struct Upload {
    peer: Peer,
    /// MAV_MISSION_TYPE of this transfer.
    mission_type: u8,
    count: u16,
    items: Vec<ItemWire>,
    /// The GCS speaks MISSION_ITEM (float): request with MISSION_REQUEST.
    float_items: bool,
    last_tx_us: u64,
    retries: u32,
}

#[derive(Debug, Clone)]
struct Finished {
    peer: Peer,
    mission_type: u8,
    count: u16,
    code: u8,
    at_us: u64,
}

/// The mission server.
#[derive(Debug, Clone)]
pub struct MissionServer {
    cfg: MissionConfig,
    items: Vec<ItemWire>,
    upload: Option<Upload>,
    finished: Option<Finished>,
    /// Incremented at every accepted change (MISSION_CURRENT.mission_id, opaque_id).
    pub mission_id: u32,
    fence: Vec<ItemWire>,
    rally: Vec<ItemWire>,
    /// Incremented at every accepted fence / rally change (opaque_id of those types).
    pub fence_id: u32,
    pub rally_id: u32,
}

fn ack(to: Peer, code: u8, mission_type: u8, opaque_id: u32) -> Reply {
    Reply {
        to: Some(to),
        msg: MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: to.0,
            target_component: to.1,
            mavtype: MavMissionResult::from_u8(code).unwrap_or(MavMissionResult::MAV_MISSION_ERROR),
            mission_type: MavMissionType::from_u8(mission_type).unwrap_or(MavMissionType::MAV_MISSION_TYPE_MISSION),
            opaque_id,
        }),
    }
}

fn mtype(t: u8) -> MavMissionType {
    MavMissionType::from_u8(t).unwrap_or(MavMissionType::MAV_MISSION_TYPE_MISSION)
}

impl MissionServer {
    pub fn new(cfg: MissionConfig) -> Self {
        Self { cfg, items: Vec::new(), upload: None, finished: None, mission_id: 0, fence: Vec::new(), rally: Vec::new(), fence_id: 0, rally_id: 0 }
    }

    /// The stored geofence items (MAV_MISSION_TYPE_FENCE).
    pub fn fence(&self) -> &[ItemWire] {
        &self.fence
    }

    /// The stored rally points (MAV_MISSION_TYPE_RALLY).
    pub fn rally(&self) -> &[ItemWire] {
        &self.rally
    }

    /// Install a fence or rally list without the protocol (restored from the state directory),
    /// validated like an upload.
    pub fn set_plan(&mut self, mission_type: u8, mut items: Vec<ItemWire>) -> Result<(), MissionRefusal> {
        validate_plan(mission_type, &items)?;
        for it in &mut items {
            it.mission_type = mission_type;
        }
        self.store_plan(mission_type, items);
        Ok(())
    }

    fn store_plan(&mut self, mission_type: u8, items: Vec<ItemWire>) {
        if mission_type == MISSION_TYPE_FENCE {
            self.fence = items;
            self.fence_id = self.fence_id.wrapping_add(1);
        } else {
            self.rally = items;
            self.rally_id = self.rally_id.wrapping_add(1);
        }
    }

    fn list(&self, mission_type: u8) -> &[ItemWire] {
        match mission_type {
            MISSION_TYPE_FENCE => &self.fence,
            MISSION_TYPE_RALLY => &self.rally,
            _ => &self.items,
        }
    }

    fn list_id(&self, mission_type: u8) -> u32 {
        match mission_type {
            MISSION_TYPE_FENCE => self.fence_id,
            MISSION_TYPE_RALLY => self.rally_id,
            _ => self.mission_id,
        }
    }

    /// The stored mission.
    pub fn items(&self) -> &[ItemWire] {
        &self.items
    }

    /// Install a mission without the protocol (restored from the state directory).
    pub fn set_items(&mut self, items: Vec<ItemWire>) {
        self.items = items;
        self.mission_id = self.mission_id.wrapping_add(1);
    }

    pub fn upload_in_progress(&self) -> bool {
        self.upload.is_some()
    }

    /// Handle one mission-protocol frame from `from`. `our` = (sysid, compid) for target checks.
    /// `accept` is called with a complete new mission (compile + load), and with no items on
    /// MISSION_CLEAR_ALL or an upload of 0 items (clear; `Vehicle::load_mission`'s contract).
    pub fn handle<A>(&mut self, now_us: u64, from: Peer, f: &RawFrame, accept: &mut A) -> Vec<Reply>
    where
        A: FnMut(&[ItemWire]) -> Result<(), MissionRefusal>,
    {
        let mut out = Vec::new();
        match f.msgid {
            decode::ID_MISSION_COUNT => {
                let (count, mt, _, _) = decode::mission_count(f);
                self.on_count(now_us, from, count, mt, accept, &mut out);
            }
            decode::ID_MISSION_ITEM | decode::ID_MISSION_ITEM_INT => {
                if let Some(it) = decode::mission_item(f) {
                    self.on_item(now_us, from, it, f.msgid == decode::ID_MISSION_ITEM, accept, &mut out);
                }
            }
            decode::ID_MISSION_REQUEST_LIST => {
                let (mt, _, _) = decode::mission_list(f);
                let count = match mt {
                    MISSION_TYPE_MISSION | MISSION_TYPE_FENCE | MISSION_TYPE_RALLY => self.list(mt).len() as u16,
                    _ => {
                        out.push(ack(from, result::UNSUPPORTED, mt, 0));
                        return out;
                    }
                };
                out.push(Reply {
                    to: Some(from),
                    msg: MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                        count,
                        target_system: from.0,
                        target_component: from.1,
                        mission_type: mtype(mt),
                        opaque_id: self.list_id(mt),
                    }),
                });
            }
            decode::ID_MISSION_REQUEST | decode::ID_MISSION_REQUEST_INT => {
                let (seq, mt, _, _) = decode::mission_request(f);
                if !matches!(mt, MISSION_TYPE_MISSION | MISSION_TYPE_FENCE | MISSION_TYPE_RALLY) {
                    out.push(ack(from, result::INVALID_SEQUENCE, mt, 0));
                } else if let Some(it) = self.list(mt).get(seq as usize) {
                    out.push(Reply { to: Some(from), msg: item_message(it, from, f.msgid == decode::ID_MISSION_REQUEST) });
                } else {
                    out.push(ack(from, result::INVALID_SEQUENCE, mt, 0));
                }
            }
            decode::ID_MISSION_CLEAR_ALL => {
                let (mt, _, _) = decode::mission_list(f);
                match mt {
                    MISSION_TYPE_MISSION | MISSION_TYPE_ALL => match accept(&[]) {
                        Ok(()) => {
                            self.items.clear();
                            self.mission_id = self.mission_id.wrapping_add(1);
                            if mt == MISSION_TYPE_ALL {
                                // ALL: the fence and the rally points too (ArduPilot).
                                self.store_plan(MISSION_TYPE_FENCE, Vec::new());
                                self.store_plan(MISSION_TYPE_RALLY, Vec::new());
                            }
                            out.push(ack(from, result::ACCEPTED, mt, self.mission_id));
                        }
                        Err(r) => {
                            out.push(ack(from, r.code, mt, 0));
                            out.extend(statustext(&r.text));
                        }
                    },
                    MISSION_TYPE_FENCE | MISSION_TYPE_RALLY => {
                        self.store_plan(mt, Vec::new());
                        out.push(ack(from, result::ACCEPTED, mt, self.list_id(mt)));
                    }
                    _ => out.push(ack(from, result::UNSUPPORTED, mt, 0)),
                }
            }
            // The end of a download (or a GCS cancelling our upload).
            decode::ID_MISSION_ACK => {
                if self.upload.as_ref().is_some_and(|u| u.peer == from) {
                    self.upload = None;
                }
            }
            _ => {}
        }
        out
    }

    fn on_count<A>(&mut self, now_us: u64, from: Peer, count: u16, mt: u8, accept: &mut A, out: &mut Vec<Reply>)
    where
        A: FnMut(&[ItemWire]) -> Result<(), MissionRefusal>,
    {
        if let Some(u) = &self.upload {
            if u.peer != from {
                // A second uploader while one is in progress: refused, the first one continues.
                out.push(ack(from, result::DENIED, mt, 0));
                out.extend(statustext("mission upload refused: another upload is in progress"));
                return;
            }
        }
        match mt {
            MISSION_TYPE_MISSION => {}
            MISSION_TYPE_FENCE | MISSION_TYPE_RALLY => {
                if count > self.cfg.max_items {
                    self.upload = None;
                    out.push(ack(from, result::NO_SPACE, mt, 0));
                    out.extend(statustext(&format!("{} of {count} items refused: at most {}", type_name(mt), self.cfg.max_items)));
                    return;
                }
                self.finished = None;
                if count == 0 {
                    // An empty upload clears the list (spec).
                    self.upload = None;
                    self.store_plan(mt, Vec::new());
                    out.push(ack(from, result::ACCEPTED, mt, self.list_id(mt)));
                    return;
                }
                self.upload = Some(Upload { peer: from, mission_type: mt, count, items: Vec::with_capacity(count as usize), float_items: false, last_tx_us: now_us, retries: 0 });
                out.push(self.request_next(now_us));
                return;
            }
            _ => {
                out.push(ack(from, result::UNSUPPORTED, mt, 0));
                return;
            }
        }
        if count > self.cfg.max_items {
            self.upload = None;
            out.push(ack(from, result::NO_SPACE, mt, 0));
            out.extend(statustext(&format!("mission of {count} items refused: at most {}", self.cfg.max_items)));
            return;
        }
        self.finished = None;
        if count == 0 {
            // An empty upload clears the mission (spec).
            self.upload = None;
            match accept(&[]) {
                Ok(()) => {
                    self.items.clear();
                    self.mission_id = self.mission_id.wrapping_add(1);
                    out.push(ack(from, result::ACCEPTED, mt, self.mission_id));
                }
                Err(r) => {
                    out.push(ack(from, r.code, mt, 0));
                    out.extend(statustext(&r.text));
                }
            }
            return;
        }
        self.upload = Some(Upload { peer: from, mission_type: mt, count, items: Vec::with_capacity(count as usize), float_items: false, last_tx_us: now_us, retries: 0 });
        out.push(self.request_next(now_us));
    }

    fn request_next(&mut self, now_us: u64) -> Reply {
        let u = self.upload.as_mut().expect("upload in progress");
        u.last_tx_us = now_us;
        let seq = u.items.len() as u16;
        let (ts, tc) = u.peer;
        let mission_type = mtype(u.mission_type);
        let msg = if u.float_items {
            MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA { seq, target_system: ts, target_component: tc, mission_type })
        } else {
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA { seq, target_system: ts, target_component: tc, mission_type })
        };
        Reply { to: Some(u.peer), msg }
    }

    fn on_item<A>(&mut self, now_us: u64, from: Peer, it: ItemWire, is_float: bool, accept: &mut A, out: &mut Vec<Reply>)
    where
        A: FnMut(&[ItemWire]) -> Result<(), MissionRefusal>,
    {
        let Some(u) = self.upload.as_mut().filter(|u| u.peer == from) else {
            // Our final ACK was lost: the GCS repeats the last item. Answer the same again.
            if let Some(fin) = &self.finished {
                if fin.peer == from && it.seq as u32 + 1 == fin.count as u32 && fin.mission_type == it.mission_type && now_us.saturating_sub(fin.at_us) < self.cfg.ack_linger_us {
                    out.push(ack(from, fin.code, fin.mission_type, self.list_id(fin.mission_type)));
                    return;
                }
            }
            // Items without an upload (or from someone else's): spec answer is an error ACK.
            if self.upload.is_none() {
                out.push(ack(from, result::ERROR, it.mission_type, 0));
            }
            return;
        };
        if it.mission_type != u.mission_type {
            out.push(ack(from, result::INVALID, it.mission_type, 0));
            out.extend(statustext(&format!("item {} is of mission type {}, the upload is {}", it.seq, it.mission_type, type_name(u.mission_type))));
            return;
        }
        u.float_items = is_float;
        let expected = u.items.len() as u16;
        if it.seq != expected {
            // Out of order or a duplicate after a lost request: ask again for the one we need.
            out.push(self.request_next(now_us));
            return;
        }
        u.items.push(it);
        u.retries = 0;
        if u.items.len() < u.count as usize {
            out.push(self.request_next(now_us));
            return;
        }
        // Complete: compile and load (fence/rally: validate), then replace (atomic).
        let u = self.upload.take().expect("upload");
        let mt = u.mission_type;
        let (code, text) = if mt == MISSION_TYPE_MISSION {
            match accept(&u.items) {
                Ok(()) => {
                    self.items = u.items;
                    self.mission_id = self.mission_id.wrapping_add(1);
                    (result::ACCEPTED, None)
                }
                Err(r) => (r.code, Some(r.text)),
            }
        } else {
            match validate_plan(mt, &u.items) {
                Ok(()) => {
                    self.store_plan(mt, u.items);
                    (result::ACCEPTED, None)
                }
                Err(r) => (r.code, Some(format!("{} refused, previous kept: {}", type_name(mt), r.text))),
            }
        };
        self.finished = Some(Finished { peer: from, mission_type: mt, count: u.count, code, at_us: now_us });
        if let Some(t) = text {
            out.extend(statustext(&t));
        }
        out.push(ack(from, code, mt, if code == result::ACCEPTED { self.list_id(mt) } else { 0 }));
    }

    /// Timeouts: re-request the awaited item, abort after `max_retries` (old mission stays).
    pub fn poll(&mut self, now_us: u64) -> Vec<Reply> {
        let mut out = Vec::new();
        let Some(u) = self.upload.as_mut() else { return out };
        if now_us.saturating_sub(u.last_tx_us) < self.cfg.retry_timeout_us {
            return out;
        }
        if u.retries >= self.cfg.max_retries {
            let peer = u.peer;
            let got = u.items.len();
            let count = u.count;
            let mt = u.mission_type;
            self.upload = None;
            out.push(ack(peer, result::OPERATION_CANCELLED, mt, 0));
            let what = type_name(mt);
            out.extend(statustext(&format!("{what} upload timed out at item {got} of {count}; previous {what} kept")));
            return out;
        }
        u.retries += 1;
        out.push(self.request_next(now_us));
        out
    }
}

/// A fence or rally list as `services::fence` validates it.
fn validate_plan(mission_type: u8, items: &[ItemWire]) -> Result<(), MissionRefusal> {
    if mission_type == MISSION_TYPE_FENCE {
        crate::services::fence::validate_fence(items)
    } else {
        crate::services::fence::validate_rally(items)
    }
}

/// What a mission type is called in STATUSTEXTs.
fn type_name(mission_type: u8) -> &'static str {
    match mission_type {
        MISSION_TYPE_FENCE => "fence",
        MISSION_TYPE_RALLY => "rally",
        _ => "mission",
    }
}

/// The stored item as MISSION_ITEM_INT (or MISSION_ITEM for a float download).
pub fn item_message(it: &ItemWire, to: Peer, float: bool) -> MavMessage {
    let command = MavCmd::from_u16(it.command).unwrap_or(MavCmd::MAV_CMD_NAV_WAYPOINT);
    let frame = MavFrame::from_u8(it.frame).unwrap_or(MavFrame::MAV_FRAME_GLOBAL);
    if float {
        MavMessage::MISSION_ITEM(MISSION_ITEM_DATA {
            param1: it.params[0],
            param2: it.params[1],
            param3: it.params[2],
            param4: it.params[3],
            x: decode::int_to_float(it.frame, it.x),
            y: decode::int_to_float(it.frame, it.y),
            z: it.z,
            seq: it.seq,
            command,
            target_system: to.0,
            target_component: to.1,
            frame,
            current: it.current,
            autocontinue: it.autocontinue,
            mission_type: mtype(it.mission_type),
        })
    } else {
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            param1: it.params[0],
            param2: it.params[1],
            param3: it.params[2],
            param4: it.params[3],
            x: it.x,
            y: it.y,
            z: it.z,
            seq: it.seq,
            command,
            target_system: to.0,
            target_component: to.1,
            frame,
            current: it.current,
            autocontinue: it.autocontinue,
            mission_type: mtype(it.mission_type),
        })
    }
}

/// STATUSTEXT broadcast (refusals are errors), chunked when long.
pub fn statustext(text: &str) -> Vec<Reply> {
    crate::services::status_texts(MavSeverity::MAV_SEVERITY_ERROR, text).into_iter().map(|msg| Reply { to: None, msg }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{encode_v2, FrameParser};

    const GCS: Peer = (255, 190);
    const OTHER: Peer = (254, 1);

    fn frame(from: Peer, msg: MavMessage) -> RawFrame {
        FrameParser::new().push(&encode_v2(from.0, from.1, 0, &msg)).remove(0)
    }
    fn count(n: u16, mt: MavMissionType) -> MavMessage {
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA { count: n, target_system: 1, target_component: 1, mission_type: mt, opaque_id: 0 })
    }
    fn item(seq: u16) -> MavMessage {
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            seq,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
            x: 473977420 + seq as i32 * 1000,
            y: 85455940,
            z: 20.0 + seq as f32,
            target_system: 1,
            target_component: 1,
            autocontinue: 1,
            ..Default::default()
        })
    }
    fn requested(r: &[Reply]) -> Vec<u16> {
        r.iter()
            .filter_map(|r| match &r.msg {
                MavMessage::MISSION_REQUEST_INT(d) => Some(d.seq),
                MavMessage::MISSION_REQUEST(d) => Some(d.seq),
                _ => None,
            })
            .collect()
    }
    fn acks(r: &[Reply]) -> Vec<MavMissionResult> {
        r.iter()
            .filter_map(|r| match &r.msg {
                MavMessage::MISSION_ACK(d) => Some(d.mavtype),
                _ => None,
            })
            .collect()
    }
    fn texts(r: &[Reply]) -> Vec<String> {
        r.iter()
            .filter_map(|r| match &r.msg {
                MavMessage::STATUSTEXT(d) => Some(crate::wire::from_char_array(&d.text)),
                _ => None,
            })
            .collect()
    }

    struct Harness {
        s: MissionServer,
        now: u64,
        accepted: Vec<usize>,
        refuse: Option<MissionRefusal>,
    }
    impl Harness {
        fn new() -> Self {
            Self { s: MissionServer::new(MissionConfig::default()), now: 0, accepted: vec![], refuse: None }
        }
        fn send(&mut self, from: Peer, m: MavMessage) -> Vec<Reply> {
            let f = frame(from, m);
            let refuse = self.refuse.clone();
            let accepted = &mut self.accepted;
            let mut acc = |items: &[ItemWire]| match &refuse {
                Some(r) => Err(r.clone()),
                None => {
                    accepted.push(items.len());
                    Ok(())
                }
            };
            self.s.handle(self.now, from, &f, &mut acc)
        }
        fn upload(&mut self, n: u16) -> Vec<Reply> {
            let mut r = self.send(GCS, count(n, MavMissionType::MAV_MISSION_TYPE_MISSION));
            for seq in 0..n {
                assert_eq!(requested(&r), vec![seq]);
                r = self.send(GCS, item(seq));
            }
            r
        }
    }

    #[test]
    fn upload_then_download_round_trip() {
        let mut h = Harness::new();
        let r = h.upload(300);
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert_eq!(h.accepted, vec![300]);
        assert_eq!(h.s.items().len(), 300);
        let r = h.send(GCS, MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA { target_system: 1, target_component: 1, mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION }));
        let MavMessage::MISSION_COUNT(c) = &r[0].msg else { panic!() };
        assert_eq!(c.count, 300);
        for seq in [0u16, 17, 299] {
            let r = h.send(GCS, MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA { seq, target_system: 1, target_component: 1, mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION }));
            let MavMessage::MISSION_ITEM_INT(d) = &r[0].msg else { panic!() };
            let MavMessage::MISSION_ITEM_INT(orig) = item(seq) else { panic!() };
            assert_eq!((d.seq, d.x, d.y, d.z, d.command), (orig.seq, orig.x, orig.y, orig.z, orig.command));
            assert_eq!((d.target_system, d.target_component), GCS);
        }
        // Float download of the same item: degrees.
        let r = h.send(GCS, MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA { seq: 1, target_system: 1, target_component: 1, mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION }));
        let MavMessage::MISSION_ITEM(d) = &r[0].msg else { panic!() };
        assert!((d.x - 47.397842).abs() < 1e-5);
        // Beyond the end: INVALID_SEQUENCE.
        let r = h.send(GCS, MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA { seq: 300, target_system: 1, target_component: 1, mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION }));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_INVALID_SEQUENCE]);
    }

    #[test]
    fn refused_mission_keeps_previous_and_names_reason() {
        let mut h = Harness::new();
        h.upload(3);
        h.refuse = Some(MissionRefusal { code: result::INVALID, text: "item 1: bad param1".into() });
        let r = h.upload(5);
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_INVALID]);
        assert_eq!(texts(&r), vec!["item 1: bad param1".to_string()]);
        assert_eq!(h.s.items().len(), 3);
    }

    #[test]
    fn out_of_order_and_duplicates_are_re_requested() {
        let mut h = Harness::new();
        h.send(GCS, count(3, MavMissionType::MAV_MISSION_TYPE_MISSION));
        assert_eq!(requested(&h.send(GCS, item(2))), vec![0]);
        assert_eq!(requested(&h.send(GCS, item(0))), vec![1]);
        assert_eq!(requested(&h.send(GCS, item(0))), vec![1]);
        assert_eq!(requested(&h.send(GCS, item(1))), vec![2]);
        assert_eq!(acks(&h.send(GCS, item(2))), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
    }

    #[test]
    fn lost_items_are_retried_then_upload_aborts_keeping_old_mission() {
        let mut h = Harness::new();
        h.upload(2);
        h.send(GCS, count(4, MavMissionType::MAV_MISSION_TYPE_MISSION));
        h.send(GCS, item(0));
        // No answer: re-requests at every timeout, seq 1 each time.
        h.now += 100_000;
        assert!(h.s.poll(h.now).is_empty(), "not before the timeout");
        let mut retries = 0;
        let mut aborted = None;
        for _ in 0..20 {
            h.now += 400_000;
            let r = h.s.poll(h.now);
            if !acks(&r).is_empty() {
                aborted = Some(r);
                break;
            }
            assert_eq!(requested(&r), vec![1]);
            retries += 1;
        }
        assert_eq!(retries, 10);
        let r = aborted.expect("aborted");
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_OPERATION_CANCELLED]);
        assert_eq!(h.s.items().len(), 2);
        assert!(!h.s.upload_in_progress());
    }

    #[test]
    fn lost_final_ack_is_repeated() {
        let mut h = Harness::new();
        h.upload(3);
        h.now += 500_000;
        let r = h.send(GCS, item(2));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert_eq!(h.accepted, vec![3], "not compiled twice");
    }

    #[test]
    fn second_uploader_is_denied_first_continues() {
        let mut h = Harness::new();
        h.send(GCS, count(2, MavMissionType::MAV_MISSION_TYPE_MISSION));
        let r = h.send(OTHER, count(5, MavMissionType::MAV_MISSION_TYPE_MISSION));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_DENIED]);
        assert_eq!(r[0].to, Some(OTHER));
        assert!(h.send(OTHER, item(0)).is_empty(), "the other's items are ignored");
        assert_eq!(requested(&h.send(GCS, item(0))), vec![1]);
        assert_eq!(acks(&h.send(GCS, item(1))), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
    }

    #[test]
    fn huge_count_fence_rally_and_clear() {
        let mut h = Harness::new();
        h.upload(2);
        let r = h.send(GCS, count(65535, MavMissionType::MAV_MISSION_TYPE_MISSION));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_NO_SPACE]);
        assert_eq!(h.s.items().len(), 2);
        let r = h.send(GCS, count(0, MavMissionType::MAV_MISSION_TYPE_RALLY));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        let r = h.send(GCS, MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA { target_system: 1, target_component: 1, mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE }));
        let MavMessage::MISSION_COUNT(c) = &r[0].msg else { panic!() };
        assert_eq!((c.count, c.mission_type), (0, MavMissionType::MAV_MISSION_TYPE_FENCE));
        assert_eq!(h.s.items().len(), 2);
        let r = h.send(GCS, MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA { target_system: 1, target_component: 1, mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION }));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert!(h.s.items().is_empty());
    }

    fn fence_item(seq: u16, command: MavCmd, p1: f32, lat: i32, lon: i32, mt: MavMissionType) -> MavMessage {
        MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
            seq,
            command,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            param1: p1,
            x: lat,
            y: lon,
            target_system: 1,
            target_component: 1,
            mission_type: mt,
            ..Default::default()
        })
    }
    fn square(mt: MavMissionType) -> Vec<MavMessage> {
        let v = MavCmd::MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION;
        [(473970000, 85450000), (473980000, 85450000), (473980000, 85460000), (473970000, 85460000)]
            .iter()
            .enumerate()
            .map(|(i, &(a, b))| fence_item(i as u16, v, 4.0, a, b, mt))
            .collect()
    }
    fn upload_plan(h: &mut Harness, mt: MavMissionType, items: Vec<MavMessage>) -> Vec<Reply> {
        let mut r = h.send(GCS, count(items.len() as u16, mt));
        for (seq, it) in items.into_iter().enumerate() {
            assert_eq!(requested(&r), vec![seq as u16]);
            let MavMessage::MISSION_REQUEST_INT(q) = &r[0].msg else { panic!("{r:?}") };
            assert_eq!(q.mission_type, mt);
            r = h.send(GCS, it);
        }
        r
    }

    #[test]
    fn fence_and_rally_upload_download_refuse_clear_independently() {
        let fence_t = MavMissionType::MAV_MISSION_TYPE_FENCE;
        let rally_t = MavMissionType::MAV_MISSION_TYPE_RALLY;
        let mut h = Harness::new();
        h.upload(3);
        let mut f = square(fence_t);
        f.push(fence_item(4, MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 10.0, 473975000, 85455000, fence_t));
        let r = upload_plan(&mut h, fence_t, f);
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        let MavMessage::MISSION_ACK(a) = &r[0].msg else { panic!() };
        assert_eq!((a.mission_type, a.opaque_id), (fence_t, h.s.fence_id));
        assert_eq!((h.s.fence().len(), h.s.items().len()), (5, 3));
        assert_eq!(h.accepted, vec![3], "the mission hook is not called for a fence");
        let rally = vec![fence_item(0, MavCmd::MAV_CMD_NAV_RALLY_POINT, 0.0, 473990000, 85470000, rally_t)];
        assert_eq!(acks(&upload_plan(&mut h, rally_t, rally)), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        // Download of the fence: count, then items with their type.
        let r = h.send(GCS, MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA { target_system: 1, target_component: 1, mission_type: fence_t }));
        let MavMessage::MISSION_COUNT(c) = &r[0].msg else { panic!() };
        assert_eq!((c.count, c.mission_type), (5, fence_t));
        let r = h.send(GCS, MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA { seq: 4, target_system: 1, target_component: 1, mission_type: fence_t }));
        let MavMessage::MISSION_ITEM_INT(d) = &r[0].msg else { panic!() };
        assert_eq!((d.command, d.param1, d.mission_type), (MavCmd::MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, 10.0, fence_t));
        // A bad fence (3-vertex count on 4 items, item 3 mismatched) is refused naming the item;
        // the old fence, the rally points and the mission stay.
        let mut bad = square(fence_t);
        if let MavMessage::MISSION_ITEM_INT(d) = &mut bad[3] {
            d.param1 = 3.0;
        }
        let id = h.s.fence_id;
        let r = upload_plan(&mut h, fence_t, bad);
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_INVALID]);
        assert!(texts(&r).concat().contains("fence item 3"), "{:?}", texts(&r));
        assert_eq!((h.s.fence().len(), h.s.fence_id, h.s.rally().len(), h.s.items().len()), (5, id, 1, 3));
        // An item of the wrong type inside a fence upload: INVALID, the upload goes on.
        h.send(GCS, count(1, rally_t));
        let r = h.send(GCS, fence_item(0, MavCmd::MAV_CMD_NAV_RALLY_POINT, 0.0, 473990000, 85470000, fence_t));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_INVALID]);
        let r = h.send(GCS, fence_item(0, MavCmd::MAV_CMD_NAV_RALLY_POINT, 0.0, 473991000, 85470000, rally_t));
        assert_eq!(acks(&r), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert_eq!(h.s.rally()[0].x, 473991000);
        // Clear per type, then ALL.
        let clear = |mt| MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA { target_system: 1, target_component: 1, mission_type: mt });
        assert_eq!(acks(&h.send(GCS, clear(rally_t))), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert_eq!((h.s.fence().len(), h.s.rally().len(), h.s.items().len()), (5, 0, 3));
        assert_eq!(acks(&h.send(GCS, clear(MavMissionType::MAV_MISSION_TYPE_ALL))), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert_eq!((h.s.fence().len(), h.s.rally().len(), h.s.items().len()), (0, 0, 0));
    }

    #[test]
    fn fence_upload_timeout_keeps_old_fence() {
        let fence_t = MavMissionType::MAV_MISSION_TYPE_FENCE;
        let mut h = Harness::new();
        upload_plan(&mut h, fence_t, square(fence_t));
        h.send(GCS, count(4, fence_t));
        let mut last = vec![];
        for _ in 0..20 {
            h.now += 400_000;
            last = h.s.poll(h.now);
            if !acks(&last).is_empty() {
                break;
            }
        }
        assert_eq!(acks(&last), vec![MavMissionResult::MAV_MISSION_OPERATION_CANCELLED]);
        let MavMessage::MISSION_ACK(a) = &last[0].msg else { panic!() };
        assert_eq!(a.mission_type, fence_t);
        assert!(texts(&last).concat().contains("previous fence kept"), "{:?}", texts(&last));
        assert_eq!(h.s.fence().len(), 4);
    }

    #[test]
    fn item_without_upload_gets_error() {
        let mut h = Harness::new();
        assert_eq!(acks(&h.send(GCS, item(0))), vec![MavMissionResult::MAV_MISSION_ERROR]);
    }

    /// Found by the mission fuzz target (tools/fuzz): after a finished upload, an item with
    /// seq 65535 from the same GCS overflowed `seq + 1` in the "repeated last item" check (a
    /// panic wherever overflow checks are on: debug builds, the fuzz build). It is an item
    /// without an upload: error ACK, the mission kept.
    #[test]
    fn item_seq_65535_after_an_upload_gets_error() {
        let mut h = Harness::new();
        assert_eq!(acks(&h.upload(2)), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
        assert_eq!(acks(&h.send(GCS, item(u16::MAX))), vec![MavMissionResult::MAV_MISSION_ERROR]);
        assert_eq!(h.s.items().len(), 2);
        // The lost-ACK repeat of the real last item is still answered with the result.
        assert_eq!(acks(&h.send(GCS, item(1))), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
    }
}
