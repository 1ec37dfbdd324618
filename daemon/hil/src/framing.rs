//! MAVLink byte framing, the one framer of akro (the plant link here, akrod's ground-station
//! links through `akrod::wire`): an incremental parser (bytes in; CRC-checked raw frames or typed
//! messages out; byte-wise resynchronisation after garbage, every rejected candidate counted) and
//! a MAVLink 2 encoder with its own sequence. Message coding and CRC are rust-mavlink's.
//!
//! Hand-written rather than rust-mavlink's readers: those (mavlink 0.21 `read_v2_raw_message`,
//! `PeekReader`) pull from a blocking `Read` and skip frames with a bad CRC silently, while both
//! link ends here are pure (the shell feeds whatever bytes arrived) and SYS_STATUS must count
//! the corrupt frames; rust-mavlink's incremental `FrameDecoder` is crate-private.

use mavlink::dialects::common::MavMessage;
use mavlink::{calculate_crc, MavlinkVersion, Message};

pub const STX_V1: u8 = 0xFE;
pub const STX_V2: u8 = 0xFD;
const INCOMPAT_SIGNED: u8 = 0x01;
const SIGNATURE_LEN: usize = 13;
/// Bytes kept while hunting for a frame start in a stream of garbage (largest frame is 280).
const MAX_BUFFER: usize = 4096;

/// Who sent a message (MAVLink header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sender {
    pub sysid: u8,
    pub compid: u8,
    pub seq: u8,
}

/// One CRC-valid frame as received (what a router forwards and a tlog records, unchanged).
#[derive(Debug, Clone, PartialEq)]
pub struct RawFrame {
    pub version: MavlinkVersion,
    pub seq: u8,
    pub sysid: u8,
    pub compid: u8,
    pub msgid: u32,
    /// Payload as sent (MAVLink 2 may be truncated: trailing zeros removed).
    pub payload: Vec<u8>,
    /// The whole frame as received.
    pub bytes: Vec<u8>,
}

impl RawFrame {
    pub fn sender(&self) -> Sender {
        Sender { sysid: self.sysid, compid: self.compid, seq: self.seq }
    }

    /// Payload padded with zeros to at least `n` bytes (MAVLink 2 truncation).
    pub fn padded(&self, n: usize) -> Vec<u8> {
        let mut p = self.payload.clone();
        if p.len() < n {
            p.resize(n, 0);
        }
        p
    }

    /// Decode with the common dialect (None for invalid enum values and the like).
    pub fn decode(&self) -> Option<MavMessage> {
        MavMessage::parse(self.version, self.msgid, &self.payload).ok()
    }
}

/// What the parser threw away; the link adds them to its SYS_STATUS error counters.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct ParserStats {
    /// Frames with a valid CRC (raw frames handed out, or decoded / undecodable messages).
    pub frames: u64,
    /// Frames with a valid CRC that decoded into a message (typed parsing only).
    pub messages: u64,
    /// Candidate frames whose CRC failed (or whose message id the dialect does not know).
    pub bad_crc: u64,
    /// Frames with a valid CRC whose payload did not decode (e.g. invalid enum value).
    pub undecodable: u64,
    /// Bytes skipped while resynchronising.
    pub skipped_bytes: u64,
    /// Stretches of skipped bytes (noise, corrupt or cut frames), each ended by a valid frame or
    /// still going: how many packets were lost to corruption, whatever their length (SYS_STATUS
    /// `errors_comm`). A stretch split over several pushes counts once.
    pub corrupt_runs: u64,
}

/// Incremental MAVLink v1/v2 stream parser.
#[derive(Debug, Default, Clone)]
pub struct StreamParser {
    buf: Vec<u8>,
    stats: ParserStats,
    /// Inside a stretch of skipped bytes (since the last valid frame).
    in_noise: bool,
}

enum Candidate {
    NeedMore,
    Bad,
    Frame { sender: Sender, version: MavlinkVersion, msgid: u32, payload: (usize, usize), len: usize },
}

impl StreamParser {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn stats(&self) -> &ParserStats {
        &self.stats
    }

    /// Forget buffered partial frames (a new connection starts a new byte stream).
    pub fn reset(&mut self) {
        self.buf.clear();
        self.in_noise = false;
    }

    /// Bytes held back waiting for the rest of a frame.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// The end of a unit that carries whole frames (a UDP datagram): a partial frame still
    /// buffered was cut off. It is dropped and counted as skipped (a corrupt stretch).
    pub fn finish(&mut self) {
        let n = self.buf.len() as u64;
        self.buf.clear();
        self.skipped(n);
        self.in_noise = false;
    }

    /// The line went quiet inside a "frame": its start byte was noise (a serial line that
    /// stalls). Skip that byte and return the raw frames found in the rest of the buffer.
    pub fn resync_raw(&mut self) -> Vec<RawFrame> {
        if self.buf.is_empty() {
            return Vec::new();
        }
        self.buf.remove(0);
        self.skipped(1);
        self.push_raw(&[])
    }

    /// Append `data` and return every complete, CRC-valid message now buffered, in order.
    pub fn push(&mut self, data: &[u8]) -> Vec<(Sender, MavMessage)> {
        let mut out = Vec::new();
        self.push_with(data, |s, m| out.push((s, m)));
        out
    }

    /// As [`push`](Self::push), handing each message to `f` (no allocation per call).
    pub fn push_with(&mut self, data: &[u8], mut f: impl FnMut(Sender, MavMessage)) {
        self.scan(data, |stats, frame| {
            let p = &frame.bytes[frame.payload.0..frame.payload.1];
            match MavMessage::parse(frame.version, frame.msgid, p) {
                Ok(msg) => {
                    stats.messages += 1;
                    f(frame.sender, msg);
                }
                Err(_) => stats.undecodable += 1,
            }
        });
    }

    /// Append `data` and return every complete, CRC-valid frame now buffered, undecoded.
    pub fn push_raw(&mut self, data: &[u8]) -> Vec<RawFrame> {
        let mut out = Vec::new();
        self.scan(data, |_, c| {
            out.push(RawFrame {
                version: c.version,
                seq: c.sender.seq,
                sysid: c.sender.sysid,
                compid: c.sender.compid,
                msgid: c.msgid,
                payload: c.bytes[c.payload.0..c.payload.1].to_vec(),
                bytes: c.bytes.to_vec(),
            })
        });
        out
    }

    /// The one scanning loop: resynchronise on start bytes, hand out CRC-valid frames.
    fn scan(&mut self, data: &[u8], mut f: impl FnMut(&mut ParserStats, FrameRef<'_>)) {
        self.buf.extend_from_slice(data);
        let mut at = 0usize;
        loop {
            let from = at;
            while at < self.buf.len() && self.buf[at] != STX_V1 && self.buf[at] != STX_V2 {
                at += 1;
            }
            self.skipped((at - from) as u64);
            if at >= self.buf.len() {
                break;
            }
            match candidate(&self.buf[at..]) {
                Candidate::NeedMore => break,
                Candidate::Bad => {
                    // Not a frame after all: skip its start byte and hunt on.
                    self.stats.bad_crc += 1;
                    self.skipped(1);
                    at += 1;
                }
                Candidate::Frame { sender, version, msgid, payload, len } => {
                    self.stats.frames += 1;
                    self.in_noise = false;
                    f(&mut self.stats, FrameRef { sender, version, msgid, payload, bytes: &self.buf[at..at + len] });
                    at += len;
                }
            }
        }
        self.buf.drain(..at);
        if self.buf.len() > MAX_BUFFER {
            let cut = self.buf.len() - 280;
            self.skipped(cut as u64);
            self.buf.drain(..cut);
        }
    }

    /// `n` bytes were not part of a frame: count them, and a new corrupt stretch if one starts.
    fn skipped(&mut self, n: u64) {
        if n > 0 {
            self.stats.skipped_bytes += n;
            if !self.in_noise {
                self.in_noise = true;
                self.stats.corrupt_runs += 1;
            }
        }
    }
}

/// A CRC-valid frame inside the parser's buffer.
struct FrameRef<'a> {
    sender: Sender,
    version: MavlinkVersion,
    msgid: u32,
    /// Payload range within `bytes`.
    payload: (usize, usize),
    bytes: &'a [u8],
}

fn candidate(b: &[u8]) -> Candidate {
    if b.len() < 2 {
        return Candidate::NeedMore;
    }
    let len = b[1] as usize;
    let (version, hdr, msgid, sender, sig) = if b[0] == STX_V1 {
        if b.len() < 6 {
            return Candidate::NeedMore;
        }
        (MavlinkVersion::V1, 6, b[5] as u32, Sender { seq: b[2], sysid: b[3], compid: b[4] }, 0)
    } else {
        if b.len() < 10 {
            return Candidate::NeedMore;
        }
        if b[2] & !INCOMPAT_SIGNED != 0 {
            return Candidate::Bad; // unknown incompatibility flag: the spec says drop
        }
        let sig = if b[2] & INCOMPAT_SIGNED != 0 { SIGNATURE_LEN } else { 0 };
        let msgid = b[7] as u32 | (b[8] as u32) << 8 | (b[9] as u32) << 16;
        (MavlinkVersion::V2, 10, msgid, Sender { seq: b[4], sysid: b[5], compid: b[6] }, sig)
    };
    // Unknown ids cannot be CRC-checked; treating them as frames would let noise swallow the
    // real frames that follow, so they count as corrupt.
    if MavMessage::default_message_from_id(msgid).is_none() {
        return Candidate::Bad;
    }
    let total = hdr + len + 2 + sig;
    if b.len() < total {
        return Candidate::NeedMore;
    }
    let crc = calculate_crc(&b[1..hdr + len], MavMessage::extra_crc(msgid));
    if crc != u16::from_le_bytes([b[hdr + len], b[hdr + len + 1]]) {
        return Candidate::Bad;
    }
    Candidate::Frame { sender, version, msgid, payload: (hdr, hdr + len), len: total }
}

/// Append one MAVLink 2 frame of `payload` (truncated per spec: trailing zeros dropped, one
/// byte kept) to `out`.
fn frame_v2_into(sysid: u8, compid: u8, seq: u8, msgid: u32, payload: &[u8], out: &mut Vec<u8>) {
    let mut n = payload.len();
    while n > 1 && payload[n - 1] == 0 {
        n -= 1;
    }
    let start = out.len();
    out.extend_from_slice(&[STX_V2, n as u8, 0, 0, seq, sysid, compid]);
    out.extend_from_slice(&[(msgid & 0xFF) as u8, (msgid >> 8 & 0xFF) as u8, (msgid >> 16 & 0xFF) as u8]);
    out.extend_from_slice(&payload[..n]);
    let crc = calculate_crc(&out[start + 1..], MavMessage::extra_crc(msgid));
    out.extend_from_slice(&crc.to_le_bytes());
}

/// One message as a MAVLink 2 frame.
pub fn encode_v2(sysid: u8, compid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
    let mut payload = [0u8; 255];
    let n = msg.ser(MavlinkVersion::V2, &mut payload);
    let mut out = Vec::with_capacity(12 + n);
    frame_v2_into(sysid, compid, seq, msg.message_id(), &payload[..n], &mut out);
    out
}

/// One message as a MAVLink 1 frame (tests: MAVLink 1 is accepted on input).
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

/// MAVLink 2 encoder for one (sysid, compid) with a running sequence number.
#[derive(Debug, Clone)]
pub struct FrameEncoder {
    pub sysid: u8,
    pub compid: u8,
    seq: u8,
}

impl FrameEncoder {
    pub fn new(sysid: u8, compid: u8) -> Self {
        Self { sysid, compid, seq: 0 }
    }

    fn next_seq(&mut self) -> u8 {
        let s = self.seq;
        self.seq = self.seq.wrapping_add(1);
        s
    }

    /// Append one MAVLink 2 frame (payload truncated per spec) to `out`.
    pub fn encode_into(&mut self, msg: &MavMessage, out: &mut Vec<u8>) {
        let mut payload = [0u8; 255];
        let n = msg.ser(MavlinkVersion::V2, &mut payload);
        let seq = self.next_seq();
        frame_v2_into(self.sysid, self.compid, seq, msg.message_id(), &payload[..n], out);
    }

    /// One MAVLink 2 frame as a new buffer.
    pub fn encode(&mut self, msg: &MavMessage) -> Vec<u8> {
        let mut out = Vec::with_capacity(64);
        self.encode_into(msg, &mut out);
        out
    }

    /// A frame from a raw payload (what the typed dialect cannot build, e.g. a COMMAND_ACK for
    /// a command id it does not know); the CRC_EXTRA is the dialect's for `msgid`.
    pub fn encode_raw(&mut self, msgid: u32, payload: &[u8]) -> Vec<u8> {
        let seq = self.next_seq();
        let mut out = Vec::with_capacity(12 + payload.len());
        frame_v2_into(self.sysid, self.compid, seq, msgid, payload, &mut out);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::HIL_ACTUATOR_CONTROLS_DATA;

    fn msg(t: u64) -> MavMessage {
        MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA { time_usec: t, ..Default::default() })
    }

    #[test]
    fn frames_survive_garbage_corruption_and_splitting() {
        let mut enc = FrameEncoder::new(7, 9);
        let good = enc.encode(&msg(42));
        let mut corrupt = enc.encode(&msg(43));
        let k = corrupt.len() - 1;
        corrupt[k] ^= 0xA5;
        let mut stream = vec![0x00, 0x13, 0xFD, 0x55, 0xFE, 0x01];
        stream.extend(&corrupt);
        stream.extend(&good);
        stream.extend(&good);
        let mut p = StreamParser::new();
        let mut got = Vec::new();
        for chunk in stream.chunks(3) {
            got.extend(p.push(chunk));
        }
        assert_eq!(got.len(), 2);
        assert_eq!(got[0].0, Sender { sysid: 7, compid: 9, seq: 0 });
        assert_eq!(got[0].1, msg(42));
        assert!(p.stats().bad_crc >= 1);
        assert!(p.stats().skipped_bytes >= 6);
    }

    #[test]
    fn corrupt_stretches_count_once_however_long_or_split() {
        let mut enc = FrameEncoder::new(7, 9);
        let good = enc.encode(&msg(1));
        let mut bad = enc.encode(&msg(2));
        bad[12] ^= 0x01; // payload bit: CRC fails
        // clean, [bad CRC + 50 noise bytes], clean, [200 noise bytes split over 3 pushes], clean
        let mut p = StreamParser::new();
        assert_eq!(p.push(&good).len(), 1);
        assert_eq!(p.stats().corrupt_runs, 0, "a clean stream has none");
        let noise: Vec<u8> = (0..250u32).map(|i| (i * 37 % 251) as u8 & 0x7F).collect();
        assert_eq!(p.push(&[bad.clone(), noise[..50].to_vec(), good.clone()].concat()).len(), 1);
        assert_eq!(p.stats().corrupt_runs, 1, "the bad frame and the noise after it: one stretch");
        for part in noise[50..].chunks(70) {
            assert!(p.push(part).is_empty());
        }
        assert_eq!(p.push(&good).len(), 1);
        assert_eq!(p.stats().corrupt_runs, 2);
        assert_eq!(p.stats().frames, 3);
        assert!(p.stats().bad_crc >= 1);
        // A datagram cut inside a frame: the rest is one stretch (finish), the next unit starts clean.
        let mut d = StreamParser::new();
        assert_eq!(d.push(&[good.clone(), good[..7].to_vec()].concat()).len(), 1);
        assert_eq!(d.stats().corrupt_runs, 0, "a partial frame may still complete");
        d.finish();
        assert_eq!((d.stats().corrupt_runs, d.stats().skipped_bytes, d.pending()), (1, 7, 0));
        d.finish();
        assert_eq!(d.stats().corrupt_runs, 1, "nothing buffered: nothing cut");
        // A new connection starts clean: noise right after it is a new stretch.
        assert!(p.push(&noise[..10]).is_empty());
        assert_eq!(p.stats().corrupt_runs, 3);
        p.reset();
        assert!(p.push(&noise[..10]).is_empty());
        assert_eq!(p.stats().corrupt_runs, 4);
    }

    #[test]
    fn sequence_numbers_wrap_and_garbage_does_not_grow_the_buffer() {
        let mut enc = FrameEncoder::new(1, 1);
        let mut last = 0;
        for _ in 0..300 {
            last = enc.encode(&msg(1))[4];
        }
        assert_eq!(last, (299 % 256) as u8);
        let mut p = StreamParser::new();
        for _ in 0..100 {
            assert!(p.push(&[0x42u8; 1000]).is_empty());
        }
        assert!(p.buf.len() <= MAX_BUFFER);
        assert_eq!(p.stats().skipped_bytes, 100_000);
    }

    #[test]
    fn raw_frames_keep_the_bytes_and_both_versions() {
        use mavlink::dialects::common::{MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA};
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 3,
            mavtype: MavType::MAV_TYPE_HELICOPTER,
            autopilot: MavAutopilot::MAV_AUTOPILOT_GENERIC,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_STANDBY,
            mavlink_version: 3,
        });
        let v2 = encode_v2(1, 1, 7, &hb);
        let v1 = encode_v1(255, 190, 8, &hb);
        let mut p = StreamParser::new();
        let frames = p.push_raw(&[v2.clone(), v1.clone()].concat());
        assert_eq!(frames.len(), 2);
        assert_eq!((frames[0].version, frames[0].bytes.clone()), (MavlinkVersion::V2, v2.clone()));
        assert_eq!((frames[1].version, frames[1].sender()), (MavlinkVersion::V1, Sender { sysid: 255, compid: 190, seq: 8 }));
        assert_eq!(frames[0].decode(), Some(hb.clone()));
        assert_eq!(frames[1].decode(), Some(hb.clone()));
        assert_eq!(p.stats().frames, 2);
        // The encoder and the free function agree; raw payloads are framed the same way.
        let mut enc = FrameEncoder::new(1, 1);
        for _ in 0..7 {
            enc.encode(&hb);
        }
        assert_eq!(enc.encode(&hb), v2);
        let mut enc = FrameEncoder::new(1, 1);
        let mut payload = [0u8; 255];
        let n = hb.ser(MavlinkVersion::V2, &mut payload);
        assert_eq!(StreamParser::new().push(&enc.encode_raw(0, &payload[..n])), vec![(Sender { sysid: 1, compid: 1, seq: 0 }, hb)]);
    }

    #[test]
    fn v1_and_signed_v2_frames_are_accepted() {
        let m = msg(77);
        // v1: STX, len, seq, sys, comp, id, payload, crc (no truncation).
        let mut payload = [0u8; 255];
        let n = m.ser(MavlinkVersion::V1, &mut payload);
        let mut v1 = vec![STX_V1, n as u8, 5, 3, 4, m.message_id() as u8];
        v1.extend_from_slice(&payload[..n]);
        let crc = calculate_crc(&v1[1..], MavMessage::extra_crc(m.message_id()));
        v1.extend_from_slice(&crc.to_le_bytes());
        // Signed v2: incompat flag 1, 13 signature bytes after the CRC (not checked here).
        let mut signed = FrameEncoder::new(8, 1).encode(&m);
        signed[2] = INCOMPAT_SIGNED;
        let crc = calculate_crc(&signed[1..signed.len() - 2], MavMessage::extra_crc(m.message_id()));
        let k = signed.len();
        signed[k - 2..].copy_from_slice(&crc.to_le_bytes());
        signed.extend_from_slice(&[0xAB; SIGNATURE_LEN]);
        let mut p = StreamParser::new();
        let mut bytes = v1;
        bytes.extend(&signed);
        bytes.extend(FrameEncoder::new(9, 1).encode(&m));
        let got = p.push(&bytes);
        assert_eq!(got.iter().map(|(s, _)| s.sysid).collect::<Vec<_>>(), vec![3, 8, 9]);
        assert!(got.iter().all(|(_, g)| *g == m));
        // An unknown incompatibility flag makes the frame invalid (spec).
        let mut bad = FrameEncoder::new(1, 1).encode(&m);
        bad[2] = 0x02;
        assert!(StreamParser::new().push(&bad).is_empty());
    }
}
