//! The persisted mission: QGC WPL 110 text (what MAVProxy `wp save` writes), one item a line:
//! `seq current frame command p1 p2 p3 p4 x y z autocontinue` with x/y in degrees or metres.

use crate::decode::{int_to_float, frame_is_local, ItemWire};

pub fn to_wpl(items: &[ItemWire]) -> String {
    let mut s = String::from("QGC WPL 110\n");
    for it in items {
        let (x, y) = if frame_is_local(it.frame) { (it.x as f64 / 1e4, it.y as f64 / 1e4) } else { (it.x as f64 / 1e7, it.y as f64 / 1e7) };
        s.push_str(&format!(
            "{}\t{}\t{}\t{}\t{:?}\t{:?}\t{:?}\t{:?}\t{:.7}\t{:.7}\t{:?}\t{}\n",
            it.seq, it.current, it.frame, it.command, it.params[0], it.params[1], it.params[2], it.params[3], x, y, it.z, it.autocontinue
        ));
    }
    let _ = int_to_float; // (float conversion is for MISSION_ITEM; the file keeps full precision)
    s
}

pub fn from_wpl(text: &str) -> Result<Vec<ItemWire>, String> {
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h.trim_start().starts_with("QGC WPL") => {}
        _ => return Err("not a QGC WPL file".into()),
    }
    let mut out = Vec::new();
    for (n, line) in lines.enumerate() {
        // Comments (`#`, as MAVProxy's reader skips them: the state files' integrity line).
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 12 {
            return Err(format!("line {}: expected 12 fields", n + 2));
        }
        let num = |i: usize| f[i].parse::<f64>().map_err(|_| format!("line {}: field {} `{}` is not a number", n + 2, i + 1, f[i]));
        // Strict order: item k has sequence number k (two swapped lines would otherwise answer a
        // request for item 2 with item 3).
        let seq = num(0)?;
        if seq != out.len() as f64 {
            return Err(format!("line {}: sequence number {} where {} was expected", n + 2, f[0], out.len()));
        }
        let frame = num(2)? as u8;
        let scale = if frame_is_local(frame) { 1e4 } else { 1e7 };
        out.push(ItemWire {
            seq: num(0)? as u16,
            current: num(1)? as u8,
            frame,
            command: num(3)? as u16,
            params: [num(4)? as f32, num(5)? as f32, num(6)? as f32, num(7)? as f32],
            x: (num(8)? * scale).round() as i32,
            y: (num(9)? * scale).round() as i32,
            z: num(10)? as f32,
            autocontinue: num(11)? as u8,
            mission_type: 0,
            target_system: 0,
            target_component: 0,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_items() {
        let it = ItemWire { seq: 0, frame: 3, command: 16, current: 0, autocontinue: 1, params: [1.0, 0.0, 0.0, f32::NAN], x: 473977420, y: 85455940, z: 30.0, mission_type: 0, target_system: 0, target_component: 0 };
        let local = ItemWire { seq: 1, frame: 1, x: 123456, y: -5000, ..it };
        let back = from_wpl(&to_wpl(&[it, local])).unwrap();
        assert_eq!((back[0].x, back[0].y, back[0].z, back[0].command), (it.x, it.y, it.z, 16));
        assert!(back[0].params[3].is_nan());
        assert_eq!((back[1].x, back[1].y), (123456, -5000));
        assert!(from_wpl("hello\n").is_err());
        assert!(from_wpl("QGC WPL 110\n0 1 2\n").is_err());
        // `#` comments are skipped; sequence numbers must run 0, 1, 2…
        let text = to_wpl(&[it, local]);
        let commented = text.replacen('\n', "\n# a comment\n", 1);
        assert_eq!(from_wpl(&commented).unwrap().len(), 2);
        let mut lines: Vec<&str> = text.lines().collect();
        lines.swap(1, 2);
        assert_eq!(from_wpl(&lines.join("\n")).unwrap_err(), "line 2: sequence number 1 where 0 was expected");
    }
}
