//! MAVLink framing: bytes ⇄ frames (v1 and v2 in, v2 out), CRC with the dialect's CRC_EXTRA.
//!
//! Framing is done here rather than by rust-mavlink's readers so that the router can forward
//! raw frames unchanged and the daemon can count and skip corrupt frames without losing the byte
//! stream. Messages outside the common dialect cannot be CRC-checked and are dropped.

use mavlink::dialects::common::MavMessage;
use mavlink::{calculate_crc, Message, MavlinkVersion};

pub const STX_V1: u8 = 0xFE;
pub const STX_V2: u8 = 0xFD;
const V2_SIGNED: u8 = 0x01;

/// One received frame, CRC checked when the dialect knows the message.
#[derive(Debug, Clone, PartialEq)]
pub struct RawFrame {
    pub version: MavlinkVersion,
    pub seq: u8,
    pub sysid: u8,
    pub compid: u8,
    pub msgid: u32,
    /// Payload as sent (v2 may be truncated: trailing zeros removed).
    pub payload: Vec<u8>,
    /// The whole frame as received (for forwarding and the tlog).
    pub bytes: Vec<u8>,
    /// False when the dialect does not know `msgid` (CRC could not be checked).
    pub known: bool,
}

impl RawFrame {
    /// Payload padded with zeros to at least `n` bytes (MAVLink 2 truncation).
    pub fn padded(&self, n: usize) -> Vec<u8> {
        let mut p = self.payload.clone();
        if p.len() < n {
            p.resize(n, 0);
        }
        p
    }

    /// Decode with the common dialect (None for unknown ids or invalid enum values).
    pub fn decode(&self) -> Option<MavMessage> {
        if !self.known {
            return None;
        }
        MavMessage::parse(self.version, self.msgid, &self.payload).ok()
    }
}

/// Counters of what the parser threw away (SYS_STATUS errors_comm / drop_rate_comm).
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct ParseStats {
    pub frames: u64,
    pub bad_crc: u64,
    pub skipped_bytes: u64,
}

fn is_known(msgid: u32) -> bool {
    MavMessage::default_message_from_id(msgid).is_some()
}

/// Incremental stream parser: feed bytes as they arrive, take whole frames out.
#[derive(Debug, Default)]
pub struct FrameParser {
    buf: Vec<u8>,
    pub stats: ParseStats,
}

impl FrameParser {
    pub fn new() -> Self {
        Self::default()
    }

    /// Append bytes and return every complete valid frame now in the buffer.
    pub fn push(&mut self, data: &[u8]) -> Vec<RawFrame> {
        self.buf.extend_from_slice(data);
        let mut out = Vec::new();
        let mut start = 0usize;
        loop {
            // Resynchronise on the next start byte.
            while start < self.buf.len() && self.buf[start] != STX_V1 && self.buf[start] != STX_V2 {
                start += 1;
                self.stats.skipped_bytes += 1;
            }
            if start >= self.buf.len() {
                break;
            }
            match try_frame(&self.buf[start..]) {
                Parse::NeedMore => break,
                Parse::Bad => {
                    self.stats.bad_crc += 1;
                    self.stats.skipped_bytes += 1;
                    start += 1;
                }
                Parse::Frame(f, used) => {
                    self.stats.frames += 1;
                    start += used;
                    out.push(f);
                }
            }
        }
        self.buf.drain(..start);
        // A stream of garbage without start bytes must not grow the buffer without bound.
        if self.buf.len() > 4096 {
            let cut = self.buf.len() - 280;
            self.stats.skipped_bytes += cut as u64;
            self.buf.drain(..cut);
        }
        out
    }

    /// Bytes held back waiting for the rest of a frame.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// The line went quiet inside a "frame": its start byte was noise. Skip that byte and return
    /// the frames found in the rest of what is buffered.
    pub fn resync(&mut self) -> Vec<RawFrame> {
        if self.buf.is_empty() {
            return Vec::new();
        }
        self.buf.remove(0);
        self.stats.skipped_bytes += 1;
        self.push(&[])
    }
}

enum Parse {
    NeedMore,
    Bad,
    Frame(RawFrame, usize),
}

fn try_frame(b: &[u8]) -> Parse {
    if b.len() < 2 {
        return Parse::NeedMore;
    }
    let len = b[1] as usize;
    let (version, hdr, msgid, seq, sysid, compid, sig) = if b[0] == STX_V1 {
        if b.len() < 6 {
            return Parse::NeedMore;
        }
        (MavlinkVersion::V1, 6usize, b[5] as u32, b[2], b[3], b[4], 0usize)
    } else {
        if b.len() < 10 {
            return Parse::NeedMore;
        }
        let incompat = b[2];
        if incompat & !V2_SIGNED != 0 {
            return Parse::Bad; // unknown incompatibility flag: must be dropped (spec)
        }
        let sig = if incompat & V2_SIGNED != 0 { 13 } else { 0 };
        let msgid = b[7] as u32 | (b[8] as u32) << 8 | (b[9] as u32) << 16;
        (MavlinkVersion::V2, 10usize, msgid, b[4], b[5], b[6], sig)
    };
    let total = hdr + len + 2 + sig;
    if b.len() < total {
        return Parse::NeedMore;
    }
    // A frame whose CRC cannot be checked (message unknown to the dialect) is treated as
    // corrupt: accepting it would let line noise swallow the real frames that follow.
    if !is_known(msgid) {
        return Parse::Bad;
    }
    let known = true;
    let crc = calculate_crc(&b[1..hdr + len], MavMessage::extra_crc(msgid));
    let got = u16::from_le_bytes([b[hdr + len], b[hdr + len + 1]]);
    if crc != got {
        return Parse::Bad;
    }
    Parse::Frame(
        RawFrame {
            version,
            seq,
            sysid,
            compid,
            msgid,
            payload: b[hdr..hdr + len].to_vec(),
            bytes: b[..total].to_vec(),
            known,
        },
        total,
    )
}

/// Our identity on the wire plus the running sequence number.
#[derive(Debug, Clone)]
pub struct Encoder {
    pub sysid: u8,
    pub compid: u8,
    seq: u8,
}

impl Encoder {
    pub fn new(sysid: u8, compid: u8) -> Self {
        Self { sysid, compid, seq: 0 }
    }

    /// Serialise one message as a MAVLink 2 frame.
    pub fn encode(&mut self, msg: &MavMessage) -> Vec<u8> {
        let seq = self.seq;
        self.seq = self.seq.wrapping_add(1);
        encode_v2(self.sysid, self.compid, seq, msg)
    }
}

impl Encoder {
    /// A frame from a raw payload (messages the typed dialect cannot build).
    pub fn encode_raw(&mut self, msgid: u32, payload: &[u8]) -> Vec<u8> {
        let seq = self.seq;
        self.seq = self.seq.wrapping_add(1);
        let mut n = payload.len();
        while n > 1 && payload[n - 1] == 0 {
            n -= 1;
        }
        let mut out = Vec::with_capacity(12 + n);
        out.extend_from_slice(&[STX_V2, n as u8, 0, 0, seq, self.sysid, self.compid]);
        out.extend_from_slice(&[(msgid & 0xFF) as u8, (msgid >> 8 & 0xFF) as u8, (msgid >> 16 & 0xFF) as u8]);
        out.extend_from_slice(&payload[..n]);
        let crc = calculate_crc(&out[1..], MavMessage::extra_crc(msgid));
        out.extend_from_slice(&crc.to_le_bytes());
        out
    }
}

pub fn encode_v2(sysid: u8, compid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut payload = [0u8; 255];
    let n = msg.ser(MavlinkVersion::V2, &mut payload);
    // MAVLink 2 payload truncation: trailing zeros are not sent (at least one byte stays).
    let mut n = n;
    while n > 1 && payload[n - 1] == 0 {
        n -= 1;
    }
    let id = msg.message_id();
    let mut out = Vec::with_capacity(12 + n);
    out.extend_from_slice(&[STX_V2, n as u8, 0, 0, seq, sysid, compid]);
    out.extend_from_slice(&[(id & 0xFF) as u8, (id >> 8 & 0xFF) as u8, (id >> 16 & 0xFF) as u8]);
    out.extend_from_slice(&payload[..n]);
    let crc = calculate_crc(&out[1..], MavMessage::extra_crc(id));
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// MAVLink 1 encoding (tests: the daemon accepts v1 in).
pub fn encode_v1(sysid: u8, compid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut payload = [0u8; 255];
    let n = msg.ser(MavlinkVersion::V1, &mut payload);
    let id = msg.message_id();
    let mut out = vec![STX_V1, n as u8, seq, sysid, compid, id as u8];
    out.extend_from_slice(&payload[..n]);
    let crc = calculate_crc(&out[1..], MavMessage::extra_crc(id));
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Fixed-size text field from a str (MAVLink char arrays: NUL padded, not necessarily terminated).
pub fn char_array<const N: usize>(s: &str) -> mavlink::types::CharArray<N> {
    let mut a = [0u8; N];
    for (d, c) in a.iter_mut().zip(s.bytes()) {
        *d = c;
    }
    mavlink::types::CharArray::from(a)
}

/// A char array as a Rust string up to the first NUL.
pub fn from_char_array<const N: usize>(a: &mavlink::types::CharArray<N>) -> String {
    let bytes: &[u8] = &a[..];
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(N);
    String::from_utf8_lossy(&bytes[..end]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{HEARTBEAT_DATA, MavAutopilot, MavModeFlag, MavState, MavType};

    fn hb() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 3,
            mavtype: MavType::MAV_TYPE_HELICOPTER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        })
    }

    #[test]
    fn v2_round_trip_and_v1_accepted() {
        let mut p = FrameParser::new();
        let mut bytes = encode_v2(1, 1, 7, &hb());
        bytes.extend(encode_v1(255, 190, 8, &hb()));
        let frames = p.push(&bytes);
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0].version, MavlinkVersion::V2);
        assert_eq!(frames[1].version, MavlinkVersion::V1);
        assert_eq!((frames[1].sysid, frames[1].compid, frames[1].seq), (255, 190, 8));
        assert_eq!(frames[0].decode(), Some(hb()));
        assert_eq!(frames[1].decode(), Some(hb()));
    }

    #[test]
    fn garbage_bad_crc_and_split_input_are_survived() {
        let mut p = FrameParser::new();
        let good = encode_v2(1, 1, 0, &hb());
        let mut bad = good.clone();
        let last = bad.len() - 1;
        bad[last] ^= 0x55;
        let mut stream = vec![0x00, 0xFD, 0x13, 0xFE, 0x42];
        stream.extend(&bad);
        stream.extend(&good[..5]);
        assert!(p.push(&stream).is_empty());
        // The stray 0xFE above announces a 66-byte frame: the parser waits for it, then
        // resynchronises; the split good frame and the ones after it all come out.
        let mut rest = good[5..].to_vec();
        for _ in 0..4 {
            rest.extend(&good);
        }
        let frames = p.push(&rest);
        assert_eq!(frames.len(), 5);
        assert!(p.stats.bad_crc >= 2);
        // Truncated frame followed by a good one: the good one is still found.
        let mut s2 = good[..good.len() - 3].to_vec();
        s2.extend(&good);
        let mut p2 = FrameParser::new();
        assert_eq!(p2.push(&s2).len(), 1);
    }

    #[test]
    fn resync_frees_frames_held_behind_a_stray_start_byte() {
        // v1 start byte, "length" 0xFD, msgid 0xFD (STATUSTEXT, known): 261 bytes announced,
        // and the two good frames after it are only 42 bytes.
        let good = encode_v2(1, 1, 0, &hb());
        let mut stream = vec![0xFE, 0xFD, 0xFE, 0xFD, 0xFE, 0xFD];
        stream.extend(&good);
        stream.extend(&good);
        let mut p = FrameParser::new();
        assert!(p.push(&stream).is_empty());
        assert_eq!(p.pending(), stream.len());
        let mut frames = Vec::new();
        while p.pending() > 0 {
            frames.extend(p.resync());
        }
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0].decode(), Some(hb()));
        assert_eq!(p.stats.skipped_bytes, 6);
        assert!(p.resync().is_empty());
    }

    #[test]
    fn unbounded_garbage_does_not_grow_buffer() {
        let mut p = FrameParser::new();
        for _ in 0..100 {
            p.push(&[0x11u8; 1000]);
        }
        assert!(p.buf.len() <= 4096);
    }

    #[test]
    fn char_arrays() {
        let a: mavlink::types::CharArray<16> = char_array("AKRO_RATE_HZ");
        assert_eq!(from_char_array(&a), "AKRO_RATE_HZ");
        let full: mavlink::types::CharArray<4> = char_array("ABCDEFG");
        assert_eq!(from_char_array(&full), "ABCD");
    }
}
