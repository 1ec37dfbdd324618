//! Parameter protocol server (mavlink.io "Parameter Protocol"): PARAM_REQUEST_LIST,
//! PARAM_REQUEST_READ, PARAM_SET → PARAM_VALUE. Range-checked; a refused set echoes the old value
//! plus a STATUSTEXT. Changed values are persisted by the caller (`to_toml`), I/O-free here.

use super::param_table::{index_of, Kind, ParamValues, PARAMS};
use super::status_texts;
use crate::decode;
use crate::wire::{char_array, RawFrame};
use mavlink::dialects::common::*;
use num_traits::FromPrimitive;

/// What a handled frame produced: messages to send (all broadcast: every GCS must see a
/// changed value) and whether a value changed (persist and apply).
#[derive(Debug, Default, Clone, PartialEq)]
pub struct ParamOutcome {
    pub send: Vec<MavMessage>,
    pub changed: Option<usize>,
}

#[derive(Debug, Clone, Default)]
pub struct ParamStore {
    pub values: ParamValues,
}

/// Problems in a persisted parameter file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamFileError {
    #[error("{file}: not TOML: {reason}")]
    Syntax { file: String, reason: String },
    #[error("{file}: {key}: {reason}")]
    Key { file: String, key: String, reason: String },
}

impl ParamStore {
    pub fn new() -> Self {
        Self::default()
    }

    fn value_msg(&self, i: usize) -> MavMessage {
        let p = &PARAMS[i];
        MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
            param_value: self.values.get(i).unwrap_or(p.default),
            param_count: PARAMS.len() as u16,
            param_index: i as u16,
            param_id: char_array(p.name),
            param_type: MavParamType::from_u8(p.kind.mav_param_type()).unwrap_or(MavParamType::MAV_PARAM_TYPE_REAL32),
        })
    }

    /// An INT32 value a client sent bytewise (the int's bytes in the float field: MAVSDK for any
    /// autopilot but ArduPilot, PX4's encoding), recognised by a float no C-cast integer gives: a
    /// non-zero subnormal (0 < |n| < 2^23) or a NaN (small negative ints). `None`: C-cast.
    fn bytewise_int(i: usize, v: f32) -> Option<f32> {
        let subnormal = v != 0.0 && v.abs() < f32::MIN_POSITIVE;
        (PARAMS[i].kind == Kind::Int && (subnormal || v.is_nan())).then(|| v.to_bits() as i32 as f32)
    }

    /// Check a candidate value against the declaration.
    pub fn check(i: usize, v: f32) -> Result<(), String> {
        let p = &PARAMS[i];
        if !v.is_finite() {
            return Err(format!("{}: {v} is not a number", p.name));
        }
        if v < p.min || v > p.max {
            return Err(format!("{}: {v} outside {}..{}", p.name, p.min, p.max));
        }
        if p.kind == Kind::Int && v.fract() != 0.0 {
            return Err(format!("{}: {v} is not an integer", p.name));
        }
        if !p.choices.is_empty() && !p.choices.contains(&v) {
            let list = p.choices.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ");
            return Err(format!("{}: {v} is not one of {list}", p.name));
        }
        Ok(())
    }

    /// Set by name (from a PARAM_SET or a file), range-checked.
    pub fn set(&mut self, name: &str, v: f32) -> Result<usize, String> {
        let i = index_of(name).ok_or_else(|| format!("{name}: unknown parameter"))?;
        Self::check(i, v)?;
        self.values.put(i, v);
        Ok(i)
    }

    pub fn handle(&mut self, f: &RawFrame, our: (u8, u8)) -> ParamOutcome {
        self.handle_with(f, our, |_, _| Ok(()))
    }

    /// As [`Self::handle`], but a range-checked PARAM_SET that changes a value is first offered to
    /// `apply` (candidate values, parameter index), which makes it take effect (e.g. in the flight
    /// core); `Err(reason)` refuses it like a range error: old value kept and echoed, STATUSTEXT.
    pub fn handle_with(&mut self, f: &RawFrame, our: (u8, u8), mut apply: impl FnMut(&ParamValues, usize) -> Result<(), String>) -> ParamOutcome {
        let mut out = ParamOutcome::default();
        let for_us = |ts: u8, tc: u8| (ts == our.0 || ts == 0) && (tc == our.1 || tc == 0);
        match f.msgid {
            decode::ID_PARAM_REQUEST_LIST => {
                let (ts, tc) = decode::param_request_list(f);
                if for_us(ts, tc) {
                    out.send = (0..PARAMS.len()).map(|i| self.value_msg(i)).collect();
                }
            }
            decode::ID_PARAM_REQUEST_READ => {
                let (name, idx, ts, tc) = decode::param_request_read(f);
                if !for_us(ts, tc) {
                    return out;
                }
                // index −1: look up by name (spec); unknown names/indices get no answer.
                let i = if idx >= 0 { Some(idx as usize).filter(|&i| i < PARAMS.len()) } else { index_of(&name) };
                if let Some(i) = i {
                    out.send.push(self.value_msg(i));
                }
            }
            decode::ID_PARAM_SET => {
                let (name, v, _ty, ts, tc) = decode::param_set(f);
                if !for_us(ts, tc) {
                    return out;
                }
                // A bytewise INT32 is taken as its integer; the echo then goes out in both
                // encodings, bytewise first (the setter compares the echo with what it sent), then
                // C-cast (the value every other GCS keeps).
                let bytewise = index_of(&name).and_then(|i| Self::bytewise_int(i, v));
                let v = bytewise.unwrap_or(v);
                match index_of(&name) {
                    None => out.send.extend(status_texts(MavSeverity::MAV_SEVERITY_WARNING, &format!("PARAM_SET {name}: unknown parameter"))),
                    Some(i) => match Self::check(i, v) {
                        Ok(()) => {
                            let old = self.values.get(i);
                            if old != Some(v) {
                                let mut candidate = self.values;
                                candidate.put(i, v);
                                if let Err(reason) = apply(&candidate, i) {
                                    out.send.extend(status_texts(MavSeverity::MAV_SEVERITY_ERROR, &format!("PARAM_SET refused: {name}: {reason}")));
                                    out.send.push(self.value_msg(i));
                                    return out;
                                }
                                self.values = candidate;
                                out.changed = Some(i);
                            }
                            if bytewise.is_some() {
                                let mut echo = self.value_msg(i);
                                if let MavMessage::PARAM_VALUE(d) = &mut echo {
                                    d.param_value = f32::from_bits(v as i32 as u32);
                                }
                                out.send.push(echo);
                            }
                            out.send.push(self.value_msg(i));
                            if PARAMS[i].reboot && out.changed.is_some() {
                                out.send.extend(status_texts(MavSeverity::MAV_SEVERITY_INFO, &format!("{name} takes effect after a restart")));
                            }
                        }
                        Err(reason) => {
                            out.send.extend(status_texts(MavSeverity::MAV_SEVERITY_ERROR, &format!("PARAM_SET refused: {reason}")));
                            out.send.push(self.value_msg(i));
                        }
                    },
                }
            }
            _ => {}
        }
        out
    }

    /// Values that differ from the defaults, as TOML (`NAME = value` lines, sorted by table order).
    pub fn to_toml(&self) -> String {
        let mut s = String::from("# akrod parameters changed from their defaults (written by akrod)\n");
        for (i, p) in PARAMS.iter().enumerate() {
            let v = self.values.get(i).unwrap_or(p.default);
            if v != p.default {
                s.push_str(&format!("{} = {:?}\n", p.name, v as f64));
            }
        }
        s
    }

    /// Load persisted values; any bad key refuses the whole file (named key and reason).
    pub fn load_toml(&mut self, file: &str, text: &str) -> Result<(), ParamFileError> {
        let mut next = self.clone();
        match next.load_toml_keys(file, text)?.into_iter().next() {
            Some(e) => Err(e),
            None => {
                *self = next;
                Ok(())
            }
        }
    }

    /// Load persisted values key by key (the daemon's start): a file that is not TOML is an Err
    /// and changes nothing; a bad key (unknown, not a number, refused by the table) keeps that
    /// parameter's current value and is listed, the other keys are taken.
    pub fn load_toml_keys(&mut self, file: &str, text: &str) -> Result<Vec<ParamFileError>, ParamFileError> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| ParamFileError::Syntax { file: file.into(), reason: e.message().to_string() })?;
        let mut bad = Vec::new();
        for (k, v) in table {
            let x = match v {
                toml::Value::Float(f) => f as f32,
                toml::Value::Integer(n) => n as f32,
                other => {
                    bad.push(ParamFileError::Key { file: file.into(), key: k, reason: format!("expected a number, found {}", other.type_str()) });
                    continue;
                }
            };
            if let Err(reason) = self.set(&k, x) {
                bad.push(ParamFileError::Key { file: file.into(), key: k, reason });
            }
        }
        Ok(bad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::{encode_v2, from_char_array, FrameParser};

    fn frame(msg: MavMessage) -> RawFrame {
        FrameParser::new().push(&encode_v2(255, 190, 0, &msg)).remove(0)
    }
    fn set(name: &str, v: f32) -> RawFrame {
        frame(MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 1,
            target_component: 1,
            param_id: char_array(name),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }))
    }
    fn values(o: &ParamOutcome) -> Vec<(String, f32)> {
        o.send
            .iter()
            .filter_map(|m| match m {
                MavMessage::PARAM_VALUE(d) => Some((from_char_array(&d.param_id), d.param_value)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn list_read_set_and_refusals() {
        let mut s = ParamStore::new();
        let o = s.handle(&frame(MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA { target_system: 1, target_component: 1 })), (1, 1));
        assert_eq!(values(&o).len(), PARAMS.len());
        let o = s.handle(&set("WPNAV_SPEED", 7.5), (1, 1));
        assert_eq!(values(&o), vec![("WPNAV_SPEED".into(), 7.5)]);
        assert_eq!(o.changed, index_of("WPNAV_SPEED"));
        assert_eq!(s.values.wpnav_speed_m_s, 7.5);
        // Out of range, NaN, non-integer for an Int: old value echoed, STATUSTEXT, no change.
        for bad in [("WPNAV_SPEED", 99.0), ("WPNAV_SPEED", f32::NAN), ("FS_GCS_ACTION", 1.5)] {
            let o = s.handle(&set(bad.0, bad.1), (1, 1));
            assert_eq!(o.changed, None);
            let old = if bad.0 == "WPNAV_SPEED" { 7.5 } else { 1.0 };
            assert_eq!(values(&o), vec![(bad.0.to_string(), old)]);
            assert!(o.send.iter().any(|m| matches!(m, MavMessage::STATUSTEXT(_))));
        }
        // An INT32 sent bytewise (MAVSDK, non-ArduPilot autopilot): taken as its integer; echoed
        // bytewise (for the setter) then C-cast. A bytewise value out of range is refused.
        let o = s.handle(&set("FENCE_ENABLE", f32::from_bits(1)), (1, 1));
        assert_eq!(o.changed, index_of("FENCE_ENABLE"));
        assert_eq!(s.values.fence_enable, 1.0);
        assert_eq!(values(&o), vec![("FENCE_ENABLE".into(), f32::from_bits(1)), ("FENCE_ENABLE".into(), 1.0)]);
        let o = s.handle(&set("FENCE_ENABLE", f32::from_bits(7)), (1, 1));
        assert_eq!((o.changed, s.values.fence_enable), (None, 1.0));
        assert_eq!(values(&o), vec![("FENCE_ENABLE".into(), 1.0)]);
        // Read by name and by index.
        let o = s.handle(&frame(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA { param_index: -1, target_system: 1, target_component: 1, param_id: char_array("WPNAV_SPEED") })), (1, 1));
        assert_eq!(values(&o), vec![("WPNAV_SPEED".into(), 7.5)]);
        let o = s.handle(&frame(MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA { param_index: 0, target_system: 1, target_component: 1, param_id: char_array("") })), (1, 1));
        assert_eq!(values(&o)[0].0, PARAMS[0].name);
        // Another system's request is not ours.
        let o = s.handle(&set("WPNAV_SPEED", 6.0), (2, 1));
        assert!(o.send.is_empty());
    }

    #[test]
    fn ctl_rate_takes_one_of_its_rates_after_a_restart() {
        let mut s = ParamStore::new();
        let o = s.handle(&set("CTL_RATE_HZ", 100.0), (1, 1));
        assert_eq!(values(&o), vec![("CTL_RATE_HZ".into(), 100.0)]);
        assert_eq!(o.changed, index_of("CTL_RATE_HZ"));
        let texts: Vec<String> = o.send.iter().filter_map(|m| match m { MavMessage::STATUSTEXT(t) => Some(from_char_array(&t.text)), _ => None }).collect();
        assert_eq!(texts, vec!["CTL_RATE_HZ takes effect after a restart".to_string()]);
        // Inside 50…200 but not a shipped rate: refused, old value echoed.
        for bad in [75.0, 150.0, 49.0, 400.0] {
            let o = s.handle(&set("CTL_RATE_HZ", bad), (1, 1));
            assert_eq!(o.changed, None, "{bad}");
            assert_eq!(values(&o), vec![("CTL_RATE_HZ".into(), 100.0)]);
        }
        assert_eq!(ParamStore::check(index_of("CTL_RATE_HZ").unwrap(), 75.0).unwrap_err(), "CTL_RATE_HZ: 75 is not one of 50, 100, 200");
        assert!(ParamStore::new().load_toml("p.toml", "CTL_RATE_HZ = 120\n").is_err(), "a hand-edited file is checked too");
    }

    #[test]
    fn toml_round_trip_and_bad_files() {
        let mut s = ParamStore::new();
        s.set("SR_POSITION", 10.0).unwrap();
        s.set("FS_GCS_ACTION", 2.0).unwrap();
        let text = s.to_toml();
        let mut t = ParamStore::new();
        t.load_toml("params.toml", &text).unwrap();
        assert_eq!(t.values, s.values);
        let e = t.load_toml("p.toml", "WPNAV_SPEED = 500.0\n").unwrap_err();
        assert!(e.to_string().contains("WPNAV_SPEED"), "{e}");
        assert_eq!(t.values, s.values, "a bad file changes nothing");
        assert!(t.load_toml("p.toml", "NOPE = 1\n").is_err());
        assert!(t.load_toml("p.toml", "WPNAV_SPEED = \"fast\"\n").is_err());
        assert!(t.load_toml("p.toml", "= =").is_err());
        // Key by key: the good keys are taken, each bad one is named and keeps its value.
        let bad = t.load_toml_keys("p.toml", "WPNAV_SPEED = 7.0\nNOPE = 1\nSR_POSITION = 500\nLIM_VZ = \"x\"\n").unwrap();
        let keys: Vec<String> = bad.iter().map(|e| e.to_string()).collect();
        assert_eq!(keys.len(), 3, "{keys:?}");
        assert!(keys.iter().any(|k| k.contains("NOPE")) && keys.iter().any(|k| k.contains("SR_POSITION")) && keys.iter().any(|k| k.contains("LIM_VZ")), "{keys:?}");
        assert_eq!((t.values.wpnav_speed_m_s, t.values.sr_position_hz), (7.0, 10.0));
    }
}
