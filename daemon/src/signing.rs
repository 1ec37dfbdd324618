//! MAVLink 2 message signing of the ground-station links (MAVLink "Message Signing", ArduPilot's
//! GCS_Signing), I/O-free: the shell feeds it frames, the clock and the file text.
//!
//! - SETUP_SIGNING sets the 32-byte secret key and the initial timestamp; an all-zero key turns
//!   signing off. The key and the timestamp live in `signing.key` in the state directory (mode
//!   0600, written by the shell); the timestamp is saved every 30 s and advanced by one minute on
//!   start (ArduPilot: together they close the window for replaying frames signed before a
//!   restart), and never goes backwards.
//! - With a key, every frame sent to a ground station is signed (link id = our link number), and
//!   a received frame is accepted only if its signature is right and its timestamp newer than the
//!   last one of its stream (link, signature link id, sysid, compid), or, for a stream not seen
//!   before, at most one minute older than our timestamp (the spec). Unsigned or badly signed
//!   frames are dropped and counted, except RADIO_STATUS (ArduPilot's accept list; its other entry,
//!   RADIO, is not in the common dialect and is dropped by the framer anyway).
//! - Difference to ArduPilot: ArduPilot accepts everything unsigned on channel 0 (USB, assumed
//!   private). akrod's links are UDP/TCP/serial without such a private channel, so none is exempt:
//!   once a key is set, SETUP_SIGNING itself must come signed (a new key or the zero key from a GCS
//!   that has the key); without the key, deleting `signing.key` while akrod is stopped is the way
//!   back (local access to the state directory).
//!
//! The signature itself (SHA-256 of key ‖ frame from the STX to the CRC ‖ link id ‖ timestamp,
//! first 6 bytes) is rust-mavlink's (`mav2-message-signing`, `MAVLinkV2MessageRaw::
//! calculate_signature`). Its `SigningData` (the stream table and timestamp policy) does not fit:
//! it reads the system clock itself, keeps its timestamp private (it cannot be persisted or
//! advanced on start) and has one table per connection, while here the shell owns the clock and
//! the files and the table is per link.

use crate::link::LinkId;
use crate::wire::{RawFrame, STX_V2};
use mavlink::dialects::common::MavMessage;
use mavlink::{calculate_crc, MAVLinkV2MessageRaw, MavlinkVersion, Message};
use std::collections::HashMap;

/// The key file in the state directory.
pub const KEY_FILE: &str = "signing.key";
/// SETUP_SIGNING message id.
pub const ID_SETUP_SIGNING: u32 = 256;
/// Accepted unsigned (ArduPilot's accept list): RADIO_STATUS, injected by radio modems.
pub const ACCEPTED_UNSIGNED: &[u32] = &[109];
/// Signature block: link id (1), timestamp (6), signature (6).
pub const SIGNATURE_LEN: usize = 13;
/// One minute in signing timestamp units (10 µs).
pub const ONE_MINUTE: u64 = 60 * 100_000;
/// The timestamp is saved at least this often while it advances [µs of wall time].
pub const SAVE_PERIOD_US: u64 = 30_000_000;
const INCOMPAT_SIGNED: u8 = 0x01;
/// 2015-01-01 00:00:00 UTC as Unix time [s]: the signing timestamp epoch.
const EPOCH_2015_S: u64 = 1_420_070_400;
/// rust-mavlink's raw frame buffer size.
const MAX_FRAME: usize = mavlink::consts::MAX_FRAME_SIZE;

/// Unix time [µs] → signing timestamp [10 µs since 2015-01-01].
pub fn timestamp_of_unix_us(unix_us: u64) -> u64 {
    unix_us.saturating_sub(EPOCH_2015_S * 1_000_000) / 10
}

/// What `check` decided for a received frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    Accept,
    /// Not signed (MAVLink 1, or MAVLink 2 without the signed flag).
    Unsigned,
    BadSignature,
    /// Timestamp not newer than the last of its stream, or a new stream over a minute old.
    Replay,
}

/// Frames dropped by signing, by reason.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Rejected {
    pub unsigned: u64,
    pub bad_signature: u64,
    pub replay: u64,
}

impl Rejected {
    pub fn total(&self) -> u64 {
        self.unsigned + self.bad_signature + self.replay
    }
}

#[derive(Debug, Clone, Default)]
pub struct Signing {
    key: Option<[u8; 32]>,
    /// Our timestamp [10 µs since 2015]: the next outgoing frame's, and the reference of the
    /// "new stream at most a minute old" rule.
    timestamp: u64,
    /// The timestamp in the key file.
    saved: u64,
    /// Last accepted timestamp per (our link, signature link id, sysid, compid).
    streams: HashMap<(LinkId, u8, u8, u8), u64>,
    pub rejected: Rejected,
}

/// The signature of a signed MAVLink 2 frame (its signature value bytes are not read).
fn signature_of(key: &[u8; 32], frame: &[u8]) -> [u8; 6] {
    let mut buf = [0u8; MAX_FRAME];
    let n = frame.len().min(MAX_FRAME);
    buf[..n].copy_from_slice(&frame[..n]);
    let raw = MAVLinkV2MessageRaw::from_bytes_unparsed(buf);
    let mut sig = [0u8; 6];
    raw.calculate_signature(key, &mut sig);
    sig
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex32(s: &str) -> Option<[u8; 32]> {
    if s.len() != 64 || !s.is_ascii() {
        return None;
    }
    let mut k = [0u8; 32];
    for (i, b) in k.iter_mut().enumerate() {
        *b = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).ok()?;
    }
    Some(k)
}

impl Signing {
    /// No key: everything accepted, nothing signed.
    pub fn disabled() -> Self {
        Self::default()
    }

    pub fn enabled(&self) -> bool {
        self.key.is_some()
    }

    pub fn timestamp(&self) -> u64 {
        self.timestamp
    }

    /// The key file as written by `to_text`; the timestamp is advanced by one minute (frames
    /// signed after the last save cannot be replayed to us, ours are newer than any we sent).
    pub fn from_text(text: &str) -> Result<Self, String> {
        #[derive(serde::Deserialize)]
        #[serde(deny_unknown_fields)]
        struct File {
            key: String,
            timestamp: u64,
        }
        let f: File = toml::from_str(text).map_err(|e| e.message().to_string())?;
        let key = unhex32(&f.key).ok_or("key: not 64 hex digits")?;
        let timestamp = f.timestamp.checked_add(ONE_MINUTE).filter(|t| *t < 1 << 48).ok_or("timestamp: out of range (48 bits)")?;
        Ok(Self { key: (key != [0; 32]).then_some(key), timestamp, saved: f.timestamp, ..Self::default() })
    }

    /// The key file (an all-zero key = signing off, the timestamp kept so that it never goes back).
    pub fn to_text(&self) -> String {
        format!(
            "# akrod MAVLink 2 signing (SETUP_SIGNING); keep private. All-zero key: signing off.\nkey = \"{}\"\ntimestamp = {}\n",
            hex(&self.key.unwrap_or([0; 32])),
            self.timestamp
        )
    }

    /// SETUP_SIGNING: a new key (streams start afresh) or, all zero, signing off. The timestamp
    /// becomes the initial one unless ours is newer.
    pub fn setup(&mut self, key: [u8; 32], initial_timestamp: u64) {
        self.key = (key != [0; 32]).then_some(key);
        self.timestamp = self.timestamp.max(initial_timestamp.min((1 << 48) - 1));
        self.streams.clear();
    }

    /// The clock moved on (our timestamp follows Unix time, never backwards).
    pub fn advance(&mut self, unix_us: u64) {
        self.timestamp = self.timestamp.max(timestamp_of_unix_us(unix_us));
    }

    /// The timestamp advanced past the saved one (save it, then `saved_now`).
    pub fn needs_save(&self) -> bool {
        self.timestamp > self.saved
    }

    pub fn saved_now(&mut self) {
        self.saved = self.timestamp;
    }

    /// May a frame received on `link` be used? Rejections are counted.
    pub fn check(&mut self, link: LinkId, f: &RawFrame) -> Verdict {
        let Some(key) = self.key else { return Verdict::Accept };
        let b = &f.bytes;
        let signed = f.version == MavlinkVersion::V2 && b.len() > 2 + SIGNATURE_LEN && b[2] & INCOMPAT_SIGNED != 0;
        let verdict = if !signed {
            Verdict::Unsigned
        } else {
            let s = b.len() - SIGNATURE_LEN;
            let link_id = b[s];
            let mut ts = [0u8; 8];
            ts[..6].copy_from_slice(&b[s + 1..s + 7]);
            let ts = u64::from_le_bytes(ts);
            let stream = (link, link_id, f.sysid, f.compid);
            if signature_of(&key, b) != b[s + 7..] {
                Verdict::BadSignature
            } else if self.streams.get(&stream).map_or(ts + ONE_MINUTE < self.timestamp, |&last| ts <= last) {
                Verdict::Replay
            } else {
                self.streams.insert(stream, ts);
                self.timestamp = self.timestamp.max(ts);
                Verdict::Accept
            }
        };
        if verdict != Verdict::Accept && ACCEPTED_UNSIGNED.contains(&f.msgid) {
            return Verdict::Accept;
        }
        match verdict {
            Verdict::Unsigned => self.rejected.unsigned += 1,
            Verdict::BadSignature => self.rejected.bad_signature += 1,
            Verdict::Replay => self.rejected.replay += 1,
            Verdict::Accept => {}
        }
        verdict
    }

    /// An unsigned MAVLink 2 frame signed for `link` at Unix time `unix_us` (the signed flag
    /// changes the header, so the CRC is computed again); anything else is returned unchanged.
    /// Each signed frame takes the next timestamp: the clock's, or one more than the last if
    /// that is not newer (so the timestamp runs ahead of the clock only above 100 000 frames/s).
    pub fn sign(&mut self, link: LinkId, frame: &[u8], unix_us: u64) -> Vec<u8> {
        let Some(key) = self.key else { return frame.to_vec() };
        self.advance(unix_us);
        if frame.len() < 12 || frame[0] != STX_V2 || frame[2] & INCOMPAT_SIGNED != 0 {
            return frame.to_vec();
        }
        let end = 10 + frame[1] as usize;
        if frame.len() != end + 2 {
            return frame.to_vec();
        }
        let msgid = frame[7] as u32 | (frame[8] as u32) << 8 | (frame[9] as u32) << 16;
        let mut out = Vec::with_capacity(frame.len() + SIGNATURE_LEN);
        out.extend_from_slice(&frame[..end]);
        out[2] |= INCOMPAT_SIGNED;
        let crc = calculate_crc(&out[1..end], MavMessage::extra_crc(msgid));
        out.extend_from_slice(&crc.to_le_bytes());
        out.push(link as u8);
        out.extend_from_slice(&self.timestamp.to_le_bytes()[..6]);
        self.timestamp += 1;
        out.extend_from_slice(&[0; 6]);
        let sig = signature_of(&key, &out);
        let n = out.len();
        out[n - 6..].copy_from_slice(&sig);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{encode_v1, encode_v2, FrameParser};
    use mavlink::dialects::common::{MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA, RADIO_STATUS_DATA};

    /// pymavlink 2.4 (`mav.signing`): key = sha256("akro"), link id 3, timestamp
    /// 0x1234_5678_9abc, a HEARTBEAT (GCS type) from 255/190 with sequence 7.
    const PYMAVLINK_KEY: &str = "02e46f038c034a3cf39b726bff8cfc5ec29e9d11701526391082d3ad7046d253";
    const PYMAVLINK_FRAME: &str = "fd09010007ffbe000000000000000608000003f86103bc9a78563412b7f092edb985";

    fn key() -> [u8; 32] {
        unhex32(PYMAVLINK_KEY).unwrap()
    }

    fn unhex(s: &str) -> Vec<u8> {
        (0..s.len()).step_by(2).map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap()).collect()
    }

    fn gcs_heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 0,
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            base_mode: MavModeFlag::empty(),
            system_status: MavState::MAV_STATE_UNINIT,
            mavlink_version: 3,
        })
    }

    fn frame(bytes: &[u8]) -> RawFrame {
        let mut f = FrameParser::new().push(bytes);
        assert_eq!(f.len(), 1, "one valid frame");
        f.remove(0)
    }

    fn enabled_at(ts: u64) -> Signing {
        let mut s = Signing::disabled();
        s.setup(key(), ts);
        s
    }

    #[test]
    fn pymavlink_vector_is_verified_and_reproduced() {
        let py = unhex(PYMAVLINK_FRAME);
        // Ours, from the unsigned frame with the same link id and timestamp: byte for byte.
        let mut s = enabled_at(0x1234_5678_9abc);
        let ours = s.sign(3, &encode_v2(255, 190, 7, &gcs_heartbeat()), 0);
        assert_eq!(hex(&ours), hex(&py));
        // And pymavlink's is accepted by `check`.
        let mut s = enabled_at(0x1234_5678_9abc);
        assert_eq!(s.check(0, &frame(&py)), Verdict::Accept);
        assert_eq!(s.rejected, Rejected::default());
    }

    #[test]
    fn unsigned_bad_and_replayed_frames_are_rejected_radio_status_accepted() {
        let t0 = 500_000_000;
        let mut gcs = enabled_at(t0);
        let mut ap = enabled_at(t0);
        let hb = encode_v2(255, 190, 0, &gcs_heartbeat());
        let signed = gcs.sign(0, &hb, 0);
        assert_eq!(ap.check(1, &frame(&signed)), Verdict::Accept);
        // The same frame again: a replay. On another of our links it is a new stream.
        assert_eq!(ap.check(1, &frame(&signed)), Verdict::Replay);
        assert_eq!(ap.check(2, &frame(&signed)), Verdict::Accept);
        // Newer frames pass.
        assert_eq!(ap.check(1, &frame(&gcs.sign(0, &hb, 0))), Verdict::Accept);
        // Unsigned v2 and v1.
        assert_eq!(ap.check(1, &frame(&hb)), Verdict::Unsigned);
        assert_eq!(ap.check(1, &frame(&encode_v1(255, 190, 0, &gcs_heartbeat()))), Verdict::Unsigned);
        // A wrong key; a flipped signature bit (the CRC does not cover the signature).
        let mut other = Signing::disabled();
        other.setup([7; 32], t0 + 10);
        assert_eq!(ap.check(1, &frame(&other.sign(0, &hb, 0))), Verdict::BadSignature);
        let mut bad = gcs.sign(0, &hb, 0);
        let n = bad.len();
        bad[n - 1] ^= 1;
        assert_eq!(ap.check(1, &frame(&bad)), Verdict::BadSignature);
        // A new stream (other link id) signed more than a minute before our timestamp.
        let mut old = enabled_at(0);
        old.timestamp = t0 - ONE_MINUTE - 1;
        assert_eq!(ap.check(1, &frame(&old.sign(9, &hb, 0))), Verdict::Replay);
        assert_eq!(ap.rejected, Rejected { unsigned: 2, bad_signature: 2, replay: 2 });
        // RADIO_STATUS unsigned is fine.
        let rs = encode_v2(51, 68, 0, &MavMessage::RADIO_STATUS(RADIO_STATUS_DATA::default()));
        assert_eq!(ap.check(1, &frame(&rs)), Verdict::Accept);
        assert_eq!(ap.rejected.total(), 6);
    }

    #[test]
    fn signing_off_accepts_everything_and_signs_nothing() {
        let mut s = Signing::disabled();
        let hb = encode_v2(255, 190, 0, &gcs_heartbeat());
        assert_eq!(s.check(0, &frame(&hb)), Verdict::Accept);
        assert_eq!(s.sign(0, &hb, 0), hb);
        s.setup(key(), 1000);
        assert!(s.enabled());
        s.setup([0; 32], 0);
        assert!(!s.enabled());
        assert_eq!(s.timestamp(), 1000, "the timestamp never goes back");
        assert_eq!(s.sign(0, &hb, 0), hb);
    }

    #[test]
    fn outgoing_timestamps_increase_and_follow_the_clock() {
        let mut s = enabled_at(100);
        let hb = encode_v2(1, 1, 0, &gcs_heartbeat());
        let ts = |f: &[u8]| {
            let s = f.len() - SIGNATURE_LEN;
            let mut t = [0u8; 8];
            t[..6].copy_from_slice(&f[s + 1..s + 7]);
            (f[s], u64::from_le_bytes(t))
        };
        assert_eq!(ts(&s.sign(4, &hb, 0)), (4, 100));
        assert_eq!(ts(&s.sign(4, &hb, 0)), (4, 101));
        // 2026-01-01 00:00:00 UTC: 11 years after 2015 (3 leap days) in 10 µs.
        let unix_2026_us = 1_767_225_600u64 * 1_000_000;
        let t2026 = (4018 * 86_400) * 100_000;
        assert_eq!(ts(&s.sign(0, &hb, unix_2026_us)).1, t2026);
        assert_eq!(ts(&s.sign(0, &hb, unix_2026_us)).1, t2026 + 1, "within the same 10 µs: one more");
        assert_eq!(ts(&s.sign(0, &hb, unix_2026_us + 1000)).1, t2026 + 100, "the clock again");
        s.advance(0);
        assert!(ts(&s.sign(0, &hb, 0)).1 > t2026 + 100, "never backwards");
        // What we sign, a peer with the key accepts (CRC recomputed: the parser takes it).
        let mut peer = enabled_at(0);
        assert_eq!(peer.check(0, &frame(&s.sign(0, &hb, 0))), Verdict::Accept);
    }

    #[test]
    fn key_file_round_trip_advances_a_minute() {
        let mut s = enabled_at(123_456);
        assert!(s.needs_save());
        let text = s.to_text();
        s.saved_now();
        assert!(!s.needs_save());
        let back = Signing::from_text(&text).unwrap();
        assert!(back.enabled());
        assert_eq!(back.timestamp(), 123_456 + ONE_MINUTE);
        assert!(back.needs_save());
        // Off, but the timestamp kept.
        s.setup([0; 32], 0);
        let off = Signing::from_text(&s.to_text()).unwrap();
        assert!(!off.enabled());
        assert_eq!(off.timestamp(), 123_456 + ONE_MINUTE);
        for bad in ["", "key = \"00\"\ntimestamp = 1\n", "key = 5\ntimestamp = 1\n", &text.replace("timestamp = 123456", "timestamp = -1"), &format!("{text}extra = 1\n")] {
            assert!(Signing::from_text(bad).is_err(), "{bad:?}");
        }
    }
}
