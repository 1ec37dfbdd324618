//! MAVLink services: I/O-free state machines; `now` is always an argument.
pub mod command;
pub mod core_config;
pub mod fence;
pub mod ident;
pub mod mission;
pub mod modes;
pub mod param_table;
pub mod params;
pub mod reference;
pub mod sim_noise;
pub mod streams;
pub mod telemetry;

use crate::wire::char_array;
use mavlink::dialects::common::{MavMessage, MavSeverity, STATUSTEXT_DATA};

/// The `id` of a chunked text as the services make it: provisional, the same for all. The one
/// sender of a vehicle (the shell, `Shell::send`) gives each chunked text its own id as it goes
/// out, so that no counter is shared between vehicles (or tests) of one process.
pub const PROVISIONAL_TEXT_ID: u16 = 1;

/// A STATUSTEXT of at most 50 bytes (longer texts are cut: use [`status_texts`]).
pub fn status_text(severity: MavSeverity, text: &str) -> MavMessage {
    MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: char_array(text), id: 0, chunk_seq: 0 })
}

/// STATUSTEXT with MAVLink 2 chunking: a text longer than 50 bytes goes out in 50-byte chunks
/// sharing a non-zero `id` ([`PROVISIONAL_TEXT_ID`]) with increasing `chunk_seq` (the last chunk
/// is NUL-terminated).
pub fn status_texts(severity: MavSeverity, text: &str) -> Vec<MavMessage> {
    let b = text.as_bytes();
    if b.len() <= 50 {
        return vec![status_text(severity, text)];
    }
    let id = PROVISIONAL_TEXT_ID;
    let mut out = Vec::new();
    for (i, chunk) in b.chunks(50).enumerate() {
        let mut a = [0u8; 50];
        a[..chunk.len()].copy_from_slice(chunk);
        out.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: a.into(), id, chunk_seq: i as u8 }));
    }
    if b.len() % 50 == 0 {
        out.push(MavMessage::STATUSTEXT(STATUSTEXT_DATA { severity, text: [0u8; 50].into(), id, chunk_seq: (b.len() / 50) as u8 }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_texts_are_chunked() {
        let t = "item 2: below altitude floor: maneuver reaches 14.2 m, floor is 15.0 m above home";
        let v = status_texts(MavSeverity::MAV_SEVERITY_ERROR, t);
        assert_eq!(v.len(), 2);
        let mut joined = String::new();
        for (i, m) in v.iter().enumerate() {
            let MavMessage::STATUSTEXT(d) = m else { panic!() };
            assert_eq!(d.chunk_seq as usize, i);
            assert_ne!(d.id, 0);
            joined.push_str(&crate::wire::from_char_array(&d.text));
        }
        assert_eq!(joined, t);
        assert_eq!(status_texts(MavSeverity::MAV_SEVERITY_INFO, "armed").len(), 1);
    }
}
