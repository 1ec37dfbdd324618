//! MAVLink framing of the ground-station links: akro-hil's framer (`akro_hil::framing`, the one
//! framer of the project: bytes ⇄ v1/v2 frames, CRC with the dialect's CRC_EXTRA, byte-wise
//! resynchronisation, corrupt frames counted) handing out raw frames, so that the router can
//! forward them unchanged and decode on use. Messages outside the common dialect cannot be
//! CRC-checked and are dropped (counted as bad).

pub use akro_hil::framing::{encode_v1, encode_v2, FrameEncoder as Encoder, ParserStats, RawFrame, STX_V1, STX_V2};
use akro_hil::framing::StreamParser;

/// Incremental stream parser: feed bytes as they arrive, take whole CRC-valid frames out.
#[derive(Debug, Default, Clone)]
pub struct FrameParser {
    inner: StreamParser,
}

impl FrameParser {
    pub fn new() -> Self {
        Self::default()
    }

    /// Append bytes and return every complete valid frame now in the buffer.
    pub fn push(&mut self, data: &[u8]) -> Vec<RawFrame> {
        self.inner.push_raw(data)
    }

    /// Bytes held back waiting for the rest of a frame.
    pub fn pending(&self) -> usize {
        self.inner.pending()
    }

    /// The line went quiet inside a "frame": its start byte was noise. Skip that byte and return
    /// the frames found in the rest of what is buffered.
    pub fn resync(&mut self) -> Vec<RawFrame> {
        self.inner.resync_raw()
    }

    /// The end of a datagram: a partial frame left over was cut off (counted, dropped).
    pub fn finish(&mut self) {
        self.inner.finish()
    }

    /// What was thrown away (bad CRC, skipped bytes) and how many frames came out.
    pub fn stats(&self) -> &ParserStats {
        self.inner.stats()
    }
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
    use mavlink::dialects::common::{MavAutopilot, MavMessage, MavModeFlag, MavState, MavType, HEARTBEAT_DATA};
    use mavlink::MavlinkVersion;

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
        assert!(p.stats().bad_crc >= 2);
        // Truncated frame followed by a good one: the good one is still found.
        let mut s2 = good[..good.len() - 3].to_vec();
        s2.extend(&good);
        let mut p2 = FrameParser::new();
        assert_eq!(p2.push(&s2).len(), 1);
    }

    #[test]
    fn unbounded_garbage_does_not_grow_buffer() {
        let mut p = FrameParser::new();
        for _ in 0..100 {
            p.push(&[0x11u8; 1000]);
        }
        assert_eq!(p.stats().skipped_bytes, 100_000);
        // Still in sync afterwards.
        assert_eq!(p.push(&encode_v2(1, 1, 0, &hb())).len(), 1);
    }

    #[test]
    fn char_arrays() {
        let a: mavlink::types::CharArray<16> = char_array("AKRO_RATE_HZ");
        assert_eq!(from_char_array(&a), "AKRO_RATE_HZ");
        let full: mavlink::types::CharArray<4> = char_array("ABCDEFG");
        assert_eq!(from_char_array(&full), "ABCD");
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
        assert_eq!(p.stats().skipped_bytes, 6);
        assert!(p.resync().is_empty());
    }
}
