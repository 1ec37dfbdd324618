//! Declaration-driven loader: the declarations in `heli.rs` generate both the typed struct and
//! the specification checked here, so a key cannot exist in one and not the other.

use std::collections::BTreeMap;

/// One declared parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeySpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub min: f64,
    pub max: f64,
    pub doc: &'static str,
}

/// One declared section (`[roll]`, `[sensors]` …).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionSpec {
    pub name: &'static str,
    pub keys: &'static [KeySpec],
}

/// Why a parameter file was refused. Every variant names the offending key as `section.key`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    #[error("parameter file is not valid TOML: {0}")]
    Syntax(String),
    #[error("unknown section [{0}]")]
    UnknownSection(String),
    #[error("unknown key {0}")]
    UnknownKey(String),
    #[error("missing key {0}")]
    MissingKey(String),
    #[error("{key}: expected {{ value = <number>, unit = \"{unit}\", source = \"…\" }}: {reason}")]
    Malformed { key: String, unit: &'static str, reason: String },
    #[error("{key}: unit \"{found}\" does not match the declared unit \"{expected}\"")]
    WrongUnit { key: String, found: String, expected: &'static str },
    #[error("{key} = {value} is out of range [{min}, {max}] {unit}")]
    OutOfRange { key: String, value: f64, min: f64, max: f64, unit: &'static str },
}

/// Parses and validates `text` against `spec`, returning `section -> key -> value`.
pub(crate) fn load_values(
    text: &str,
    spec: &'static [SectionSpec],
) -> Result<BTreeMap<&'static str, BTreeMap<&'static str, f64>>, LoadError> {
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| LoadError::Syntax(e.to_string()))?;
    for (sec_name, sec_val) in &table {
        let Some(sec) = spec.iter().find(|s| s.name == sec_name) else {
            return Err(LoadError::UnknownSection(sec_name.clone()));
        };
        let Some(sec_table) = sec_val.as_table() else {
            return Err(LoadError::UnknownKey(sec_name.clone()));
        };
        for key in sec_table.keys() {
            if !sec.keys.iter().any(|k| k.name == key) {
                return Err(LoadError::UnknownKey(format!("{sec_name}.{key}")));
            }
        }
    }
    let mut out = BTreeMap::new();
    for sec in spec {
        let mut values = BTreeMap::new();
        let sec_table = table.get(sec.name).and_then(|v| v.as_table());
        for k in sec.keys {
            let full = format!("{}.{}", sec.name, k.name);
            let entry = sec_table
                .and_then(|t| t.get(k.name))
                .ok_or_else(|| LoadError::MissingKey(full.clone()))?;
            let value = parse_entry(&full, k, entry)?;
            values.insert(k.name, value);
        }
        out.insert(sec.name, values);
    }
    Ok(out)
}

fn parse_entry(full: &str, k: &KeySpec, entry: &toml::Value) -> Result<f64, LoadError> {
    let malformed = |reason: &str| LoadError::Malformed {
        key: full.to_string(),
        unit: k.unit,
        reason: reason.to_string(),
    };
    let t = entry.as_table().ok_or_else(|| malformed("not an inline table"))?;
    for field in t.keys() {
        if !matches!(field.as_str(), "value" | "unit" | "source") {
            return Err(malformed(&format!("unexpected field `{field}`")));
        }
    }
    let value = match t.get("value") {
        Some(toml::Value::Float(f)) => *f,
        Some(toml::Value::Integer(i)) => *i as f64,
        Some(_) => return Err(malformed("`value` is not a number")),
        None => return Err(malformed("`value` missing")),
    };
    let unit = t
        .get("unit")
        .and_then(|u| u.as_str())
        .ok_or_else(|| malformed("`unit` missing or not a string"))?;
    if t.get("source").and_then(|s| s.as_str()).is_none() {
        return Err(malformed("`source` missing or not a string"));
    }
    if unit != k.unit {
        return Err(LoadError::WrongUnit { key: full.to_string(), found: unit.to_string(), expected: k.unit });
    }
    // NaN fails both comparisons, so it is reported as out of range as well.
    if !(value >= k.min && value <= k.max) {
        return Err(LoadError::OutOfRange { key: full.to_string(), value, min: k.min, max: k.max, unit: k.unit });
    }
    Ok(value)
}
