//! Airframe parameters (thesis app. B plus the chosen values of NOTES §1).
//!
//! `params/akroheli.toml` is the single source of truth: the simulated plant, the flight core
//! (nominal controls, LPV plants for controller checks) and the Python synthesis tool all read it.
//! Every entry is `key = { value = …, unit = "…", source = "…" }`; the loader checks that every
//! declared key is present exactly once, that no unknown section or key appears, that the unit
//! string matches the declaration and that the value lies in its range. Errors name the key.

mod gps;
mod heli;
mod loader;

pub use gps::{GpsPreset, GpsType};
pub use heli::*;
pub use loader::{KeySpec, LoadError, SectionSpec};

/// The AkroHeli parameter file shipped with the product, embedded at compile time so that pure
/// code and tests need no file I/O.
pub const AKROHELI_TOML: &str = include_str!("../akroheli.toml");

impl HeliParams {
    /// The shipped AkroHeli parameters (`params/akroheli.toml`).
    pub fn akroheli() -> Self {
        Self::from_toml_str(AKROHELI_TOML).expect("params/akroheli.toml is valid")
    }
}

/// Why an airframe file could not be used: unreadable, or refused by the loader (which names
/// the key).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FileError {
    #[error("{path}: {reason}")]
    Read { path: String, reason: String },
    #[error("{path}: {source}")]
    Load { path: String, source: LoadError },
}

impl HeliParams {
    /// Reads and validates an airframe file in the format of `params/akroheli.toml` (e.g. a
    /// perturbed airframe for the simulated plant, or the output of an identification).
    pub fn from_file(path: &std::path::Path) -> Result<Self, FileError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| FileError::Read { path: p.clone(), reason: e.to_string() })?;
        Self::from_toml_str(&text).map_err(|source| FileError::Load { path: p, source })
    }
}

/// Standard gravity used by every model of the workspace [m/s²].
pub const G_M_S2: f64 = 9.80665;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_file_loads_with_thesis_values() {
        let p = HeliParams::akroheli();
        assert_eq!(p.roll.lp, -52.9499);
        assert_eq!(p.pitch.m_beta1c, 527.5696);
        assert_eq!(p.heave.zdcol, -1393.3);
        assert_eq!(p.sensors.gyro_range_rad_s, 2.12);
        assert_eq!(p.values().len(), SPEC.iter().map(|s| s.keys.len()).sum::<usize>());
    }

    #[test]
    fn unknown_key_is_named() {
        let text = AKROHELI_TOML.replace("[heave]", "[heave]\nzq = { value = 1.0, unit = \"1/s\", source = \"x\" }");
        assert_eq!(HeliParams::from_toml_str(&text), Err(LoadError::UnknownKey("heave.zq".into())));
        let text = format!("{AKROHELI_TOML}\n[rotr]\n");
        assert_eq!(HeliParams::from_toml_str(&text), Err(LoadError::UnknownSection("rotr".into())));
    }

    #[test]
    fn out_of_range_and_nan_are_named() {
        let text = AKROHELI_TOML.replace("value = 6.75,", "value = 600.0,");
        let err = HeliParams::from_toml_str(&text).unwrap_err();
        assert!(matches!(&err, LoadError::OutOfRange { key, .. } if key == "body.mass_kg"), "{err}");
        let text = AKROHELI_TOML.replace("value = 6.75,", "value = nan,");
        assert!(matches!(HeliParams::from_toml_str(&text), Err(LoadError::OutOfRange { .. })));
    }

    #[test]
    fn wrong_unit_missing_key_and_malformed_entry() {
        let text = AKROHELI_TOML.replace("unit = \"kg\",", "unit = \"g\",");
        assert!(matches!(HeliParams::from_toml_str(&text), Err(LoadError::WrongUnit { key, .. }) if key == "body.mass_kg"));
        let text: String = AKROHELI_TOML.lines().filter(|l| !l.starts_with("zaz")).collect::<Vec<_>>().join("\n");
        assert_eq!(HeliParams::from_toml_str(&text), Err(LoadError::MissingKey("heave.zaz".into())));
        let text = AKROHELI_TOML.replace("zw    = { value = -81.9500, unit = \"1/s^2\", source = \"app. B.2.3\" }", "zw = -81.95");
        assert!(matches!(HeliParams::from_toml_str(&text), Err(LoadError::Malformed { key, .. }) if key == "heave.zw"));
    }

    #[test]
    fn file_errors_name_the_file_and_the_key() {
        let dir = std::env::temp_dir().join(format!("akro-params-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.toml");
        std::fs::write(&good, AKROHELI_TOML.replace("value = 6.75,", "value = 7.5,")).unwrap();
        assert_eq!(HeliParams::from_file(&good).unwrap().body.mass_kg, 7.5);
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, AKROHELI_TOML.replace("value = 6.75,", "value = 600.0,")).unwrap();
        let e = HeliParams::from_file(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.toml") && e.contains("body.mass_kg"), "{e}");
        let e = HeliParams::from_file(&dir.join("missing.toml")).unwrap_err();
        assert!(matches!(&e, FileError::Read { path, .. } if path.ends_with("missing.toml")), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn set_checks_range() {
        let mut p = HeliParams::akroheli();
        p.set("roll", "lp", -60.0).unwrap();
        assert_eq!(p.roll.lp, -60.0);
        assert!(p.set("roll", "lp", 5.0).is_err());
        assert!(p.set("roll", "nope", 5.0).is_err());
    }
}
