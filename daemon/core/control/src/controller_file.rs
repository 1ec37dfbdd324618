//! Loader of the controller files written by tools/synth (`params/controllers_<rate>hz.toml`).
//! Every malformed entry (missing key, wrong type or dimension, NaN/∞, an unstable controller)
//! is a [`ControllerFileError`] naming the key and the reason; the daemon adds the file name and
//! refuses to start.

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use thiserror::Error;
use toml::{Table, Value};

use crate::discrete_ss::DiscreteSs;
use crate::plants::PlantKind;

/// The loops every controller file must contain (thesis ch. 7).
pub const LOOP_NAMES: [&str; 9] = ["pos_1x", "pos_2x", "pos_3x", "vel_1x", "vel_2x", "roll", "pitch", "yaw", "heave"];

/// Highest controller format this loader reads.
pub const FORMAT_VERSION: i64 = 1;

/// A malformed controller file: `key` is the dotted TOML path (e.g. `loops.roll.a`).
#[derive(Debug, Clone, PartialEq, Error)]
#[error("key `{key}`: {reason}")]
pub struct ControllerFileError {
    pub key: String,
    pub reason: String,
}

fn err(key: impl Into<String>, reason: impl Into<String>) -> ControllerFileError {
    ControllerFileError { key: key.into(), reason: reason.into() }
}

/// Margins of the reduced discrete controller against the sampled full-order plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Margins {
    pub gain_margin_db: f64,
    pub phase_margin_deg: f64,
    pub crossover_rad_s: f64,
    pub stability_margin: f64,
}

/// The tool's prediction of the discrete closed-loop unit-step response.
#[derive(Debug, Clone, PartialEq)]
pub struct StepPrediction {
    pub rise_time_s: f64,
    pub overshoot_pct: f64,
    pub y_final: f64,
    /// Samples simulated for rise time and overshoot.
    pub n_sim: usize,
    /// `samples[i]` is the response at sample `i * stride`.
    pub stride: usize,
    pub samples: Vec<f64>,
}

/// The design plant recorded in the file (continuous, physical units, u = v = 0).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignPlantRecord {
    pub kind: PlantKind,
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
}

/// One synthesised loop with the description of its signals.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopController {
    pub name: String,
    /// Error signals e = reference − measurement, e.g. `["e_phi_rad", "e_p_rad_s"]`.
    pub inputs: Vec<String>,
    pub input_units: Vec<String>,
    /// Commands, e.g. `["d_lat"]`.
    pub outputs: Vec<String>,
    pub output_units: Vec<String>,
    /// Frame of the signals: "X" (tracking-error frame) or "B" (body).
    pub frame: String,
    pub rate_hz: f64,
    /// γ achieved by the H∞ synthesis (scaled problem).
    pub gamma: f64,
    pub order_full: usize,
    pub ss: DiscreteSs,
    pub margins: Margins,
    pub step: StepPrediction,
    pub design_plant: DesignPlantRecord,
}

/// All loops of one control rate.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSet {
    pub rate_hz: f64,
    loops: BTreeMap<String, LoopController>,
}

fn get<'a>(t: &'a Table, path: &str, key: &str) -> Result<&'a Value, ControllerFileError> {
    t.get(key).ok_or_else(|| err(format!("{path}.{key}"), "missing"))
}

fn table<'a>(t: &'a Table, path: &str, key: &str) -> Result<&'a Table, ControllerFileError> {
    get(t, path, key)?.as_table().ok_or_else(|| err(format!("{path}.{key}"), "expected a table"))
}

fn num(v: &Value, key: &str) -> Result<f64, ControllerFileError> {
    let x = match v {
        Value::Float(f) => *f,
        Value::Integer(i) => *i as f64,
        _ => return Err(err(key, "expected a number")),
    };
    Ok(x)
}

fn finite(t: &Table, path: &str, key: &str) -> Result<f64, ControllerFileError> {
    let k = format!("{path}.{key}");
    let x = num(get(t, path, key)?, &k)?;
    if !x.is_finite() {
        return Err(err(k, format!("{x} is not finite")));
    }
    Ok(x)
}

/// A number that may be +∞ (gain margin of a loop whose phase never reaches −180°), never NaN.
fn number_or_inf(t: &Table, path: &str, key: &str) -> Result<f64, ControllerFileError> {
    let k = format!("{path}.{key}");
    let x = num(get(t, path, key)?, &k)?;
    if x.is_nan() || x == f64::NEG_INFINITY {
        return Err(err(k, format!("{x} is not a valid margin")));
    }
    Ok(x)
}

fn count(t: &Table, path: &str, key: &str) -> Result<usize, ControllerFileError> {
    let k = format!("{path}.{key}");
    match get(t, path, key)? {
        Value::Integer(i) if *i >= 0 => Ok(*i as usize),
        _ => Err(err(k, "expected a non-negative integer")),
    }
}

fn string(t: &Table, path: &str, key: &str) -> Result<String, ControllerFileError> {
    get(t, path, key)?.as_str().map(str::to_owned).ok_or_else(|| err(format!("{path}.{key}"), "expected a string"))
}

fn strings(t: &Table, path: &str, key: &str) -> Result<Vec<String>, ControllerFileError> {
    let k = format!("{path}.{key}");
    let arr = get(t, path, key)?.as_array().ok_or_else(|| err(&k, "expected an array of strings"))?;
    arr.iter().map(|v| v.as_str().map(str::to_owned).ok_or_else(|| err(&k, "expected an array of strings"))).collect()
}

fn numbers(t: &Table, path: &str, key: &str) -> Result<Vec<f64>, ControllerFileError> {
    let k = format!("{path}.{key}");
    let arr = get(t, path, key)?.as_array().ok_or_else(|| err(&k, "expected an array of numbers"))?;
    arr.iter()
        .enumerate()
        .map(|(i, v)| {
            let x = num(v, &format!("{k}[{i}]"))?;
            if x.is_finite() { Ok(x) } else { Err(err(format!("{k}[{i}]"), format!("{x} is not finite"))) }
        })
        .collect()
}

/// A matrix written as an array of rows, checked against the expected shape.
fn matrix(t: &Table, path: &str, key: &str, rows: usize, cols: usize) -> Result<DMatrix<f64>, ControllerFileError> {
    let k = format!("{path}.{key}");
    let arr = get(t, path, key)?.as_array().ok_or_else(|| err(&k, "expected an array of rows"))?;
    if arr.len() != rows && !(rows == 0 && arr.is_empty()) {
        return Err(err(&k, format!("has {} rows, expected {rows} ({rows}x{cols})", arr.len())));
    }
    let mut m = DMatrix::zeros(rows, cols);
    for (i, row) in arr.iter().enumerate() {
        let row = row.as_array().ok_or_else(|| err(format!("{k}[{i}]"), "expected an array of numbers"))?;
        if row.len() != cols {
            return Err(err(format!("{k}[{i}]"), format!("has {} columns, expected {cols} ({rows}x{cols})", row.len())));
        }
        for (j, v) in row.iter().enumerate() {
            let x = num(v, &format!("{k}[{i}][{j}]"))?;
            if !x.is_finite() {
                return Err(err(format!("{k}[{i}][{j}]"), format!("{x} is not finite")));
            }
            m[(i, j)] = x;
        }
    }
    Ok(m)
}

fn parse_loop(name: &str, t: &Table, rate_hz: f64) -> Result<LoopController, ControllerFileError> {
    let path = format!("loops.{name}");
    let p = path.as_str();
    let inputs = strings(t, p, "inputs")?;
    let outputs = strings(t, p, "outputs")?;
    let input_units = strings(t, p, "input_units")?;
    let output_units = strings(t, p, "output_units")?;
    if inputs.is_empty() || outputs.is_empty() {
        return Err(err(format!("{p}.inputs"), "a controller needs at least one input and one output"));
    }
    if input_units.len() != inputs.len() {
        return Err(err(format!("{p}.input_units"), format!("{} units for {} inputs", input_units.len(), inputs.len())));
    }
    if output_units.len() != outputs.len() {
        return Err(err(format!("{p}.output_units"), format!("{} units for {} outputs", output_units.len(), outputs.len())));
    }
    let frame = string(t, p, "frame")?;
    if frame != "X" && frame != "B" {
        return Err(err(format!("{p}.frame"), format!("{frame:?} is neither \"X\" nor \"B\"")));
    }
    let loop_rate = finite(t, p, "rate_hz")?;
    if loop_rate != rate_hz {
        return Err(err(format!("{p}.rate_hz"), format!("{loop_rate} Hz differs from the file's meta.rate_hz = {rate_hz} Hz")));
    }
    let gamma = finite(t, p, "gamma")?;
    if gamma <= 0.0 {
        return Err(err(format!("{p}.gamma"), format!("{gamma} is not positive")));
    }
    let order = count(t, p, "order")?;
    let order_full = count(t, p, "order_full")?;
    let (ni, no) = (inputs.len(), outputs.len());
    let a = matrix(t, p, "a", order, order)?;
    let b = matrix(t, p, "b", order, ni)?;
    let c = matrix(t, p, "c", no, order)?;
    let d = matrix(t, p, "d", no, ni)?;
    let ss = DiscreteSs::new(a, b, c, d).map_err(|e| err(p, e.to_string()))?;
    let rho = ss.spectral_radius();
    if rho.is_nan() || rho >= 1.0 {
        return Err(err(format!("{p}.a"), format!("controller is unstable: spectral radius {rho:.6} >= 1")));
    }

    let mp = format!("{p}.margins");
    let mt = table(t, p, "margins")?;
    let margins = Margins {
        gain_margin_db: number_or_inf(mt, &mp, "gain_margin_db")?,
        phase_margin_deg: number_or_inf(mt, &mp, "phase_margin_deg")?,
        crossover_rad_s: finite(mt, &mp, "crossover_rad_s")?,
        stability_margin: finite(mt, &mp, "stability_margin")?,
    };

    let sp = format!("{p}.step");
    let st = table(t, p, "step")?;
    let step = StepPrediction {
        rise_time_s: finite(st, &sp, "rise_time_s")?,
        overshoot_pct: finite(st, &sp, "overshoot_pct")?,
        y_final: finite(st, &sp, "y_final")?,
        n_sim: count(st, &sp, "n_sim")?,
        stride: count(st, &sp, "stride")?,
        samples: numbers(st, &sp, "samples")?,
    };
    if step.stride == 0 || step.samples.len() * step.stride != step.n_sim {
        return Err(err(format!("{sp}.samples"), "samples.len() * stride must equal n_sim (stride > 0)"));
    }

    let pp = format!("{p}.design_plant");
    let pt = table(t, p, "design_plant")?;
    let kind_name = string(pt, &pp, "kind")?;
    let kind = PlantKind::from_name(&kind_name).ok_or_else(|| err(format!("{pp}.kind"), format!("unknown plant {kind_name:?}")))?;
    let n = strings(pt, &pp, "states")?.len();
    let design_plant = DesignPlantRecord {
        kind,
        a: matrix(pt, &pp, "a", n, n)?,
        b: matrix(pt, &pp, "b", n, 1)?,
        c: matrix(pt, &pp, "c", ni, n)?,
    };

    Ok(LoopController {
        name: name.to_owned(),
        inputs,
        input_units,
        outputs,
        output_units,
        frame,
        rate_hz,
        gamma,
        order_full,
        ss,
        margins,
        step,
        design_plant,
    })
}

impl ControllerSet {
    /// `params/controllers_50hz.toml`, embedded at compile time.
    pub const SHIPPED_50HZ: &'static str = include_str!("../../../../params/controllers_50hz.toml");
    /// `params/controllers_100hz.toml`, embedded at compile time.
    pub const SHIPPED_100HZ: &'static str = include_str!("../../../../params/controllers_100hz.toml");
    /// `params/controllers_200hz.toml`, embedded at compile time.
    pub const SHIPPED_200HZ: &'static str = include_str!("../../../../params/controllers_200hz.toml");

    /// Parses and validates a controller file.
    pub fn from_toml_str(text: &str) -> Result<ControllerSet, ControllerFileError> {
        let root: Table = text.parse().map_err(|e: toml::de::Error| err("<file>", format!("not valid TOML: {}", e.message())))?;
        let meta = table(&root, "", "meta").map_err(|e| err("meta", e.reason))?;
        let version = match meta.get("format_version") {
            Some(Value::Integer(v)) => *v,
            Some(_) => return Err(err("meta.format_version", "expected an integer")),
            None => return Err(err("meta.format_version", "missing")),
        };
        if version < 1 || version > FORMAT_VERSION {
            return Err(err("meta.format_version", format!("version {version} is not supported (this build reads 1..={FORMAT_VERSION})")));
        }
        let rate_hz = finite(meta, "meta", "rate_hz")?;
        if rate_hz <= 0.0 {
            return Err(err("meta.rate_hz", format!("{rate_hz} is not positive")));
        }
        let loops_t = root.get("loops").and_then(Value::as_table).ok_or_else(|| err("loops", "missing table"))?;
        let mut loops = BTreeMap::new();
        for name in LOOP_NAMES {
            let t = loops_t
                .get(name)
                .ok_or_else(|| err(format!("loops.{name}"), "missing"))?
                .as_table()
                .ok_or_else(|| err(format!("loops.{name}"), "expected a table"))?;
            loops.insert(name.to_owned(), parse_loop(name, t, rate_hz)?);
        }
        if let Some(extra) = loops_t.keys().find(|k| !LOOP_NAMES.contains(&k.as_str())) {
            return Err(err(format!("loops.{extra}"), "unknown loop"));
        }
        Ok(ControllerSet { rate_hz, loops })
    }

    /// The shipped controllers for a control rate of 50, 100 or 200 Hz.
    pub fn shipped(rate_hz: u32) -> Option<ControllerSet> {
        let text = match rate_hz {
            50 => Self::SHIPPED_50HZ,
            100 => Self::SHIPPED_100HZ,
            200 => Self::SHIPPED_200HZ,
            _ => return None,
        };
        Some(Self::from_toml_str(text).expect("shipped controller files are valid (tested)"))
    }

    /// The loop by name (see [`LOOP_NAMES`]).
    pub fn get(&self, name: &str) -> Option<&LoopController> {
        self.loops.get(name)
    }

    /// Mutable access, e.g. to step or fade a controller's state.
    pub fn get_mut(&mut self, name: &str) -> Option<&mut LoopController> {
        self.loops.get_mut(name)
    }

    /// All loops, ordered by name.
    pub fn iter(&self) -> impl Iterator<Item = &LoopController> {
        self.loops.values()
    }
}
