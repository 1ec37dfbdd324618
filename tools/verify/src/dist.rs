//! The declared distribution of a campaign and the draw of one run: a pure function of
//! (distribution, seed, mission duration). Every random number of a run comes from its seed:
//! the airframe's factors (`perturbed_params_spread(seed, …)`), the sensor noise and turbulence
//! (the plant's streams of `SimConfig::seed = seed`), and the wind and GPS faults drawn here from
//! a ChaCha8 stream of their own.

use akro_lockstep::{perturbed_params_spread, SimOptions};
use akro_params::GpsType;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sim_plant::{GpsFault, GpsFaultKind, Turbulence, WindConfig};

/// A closed interval `A..B` of a command-line option (`3` alone is `3..3`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Span {
    pub lo: f64,
    pub hi: f64,
}

impl std::str::FromStr for Span {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let num = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}")).and_then(|x| if x.is_finite() { Ok(x) } else { Err(format!("{v:?} is not finite")) });
        let (lo, hi) = match s.split_once("..") {
            Some((a, b)) => (num(a)?, num(b)?),
            None => (num(s)?, num(s)?),
        };
        if lo > hi {
            return Err(format!("{s}: the lower end is above the upper one"));
        }
        Ok(Span { lo, hi })
    }
}

impl std::fmt::Display for Span {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}..{}", self.lo, self.hi)
    }
}

impl Span {
    /// lo + (hi − lo)·u: one uniform draw is used even for a point (the stream keeps its places).
    fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        let u: f64 = rng.gen();
        self.lo + (self.hi - self.lo) * u
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
pub enum TurbulenceLevel {
    None,
    /// Dryden, W20 = 7.7 m/s (MIL-F-8785C "light"; the closed-loop tests' level).
    Light,
    /// Dryden, W20 = 15.4 m/s ("moderate").
    Moderate,
}

impl TurbulenceLevel {
    pub fn w20_m_s(self) -> Option<f64> {
        match self {
            Self::None => None,
            Self::Light => Some(7.7),
            Self::Moderate => Some(15.4),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum GpsClass {
    Sbas,
    RtkFloat,
    RtkFixed,
}

impl GpsClass {
    pub fn gps_type(self) -> GpsType {
        match self {
            Self::Sbas => GpsType::Sbas,
            Self::RtkFloat => GpsType::RtkFloat,
            Self::RtkFixed => GpsType::RtkFixed,
        }
    }
}

/// What a campaign varies, and how a run is judged (the options that go into every replay
/// command).
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct Distribution {
    /// Plant parameter groups each scaled by an independent factor in [1 − x, 1 + x]
    /// (akro_lockstep::perturbed_params_spread; 0 = the nominal airframe).
    #[arg(long, default_value_t = 0.2)]
    pub plant_spread: f64,
    /// Steady wind speed [m/s], drawn uniformly in A..B.
    #[arg(long, default_value = "0..0")]
    pub wind_mps: Span,
    /// Direction the steady wind blows FROM [deg, 0 = north], drawn uniformly in A..B; default:
    /// any direction.
    #[arg(long, default_value = "0..360")]
    pub wind_dir_deg: Span,
    #[arg(long, value_enum, default_value_t = TurbulenceLevel::None)]
    pub turbulence: TurbulenceLevel,
    /// GPS receiver class (SIM_GPS_TYPE).
    #[arg(long, value_enum, default_value_t = GpsClass::Sbas)]
    pub gps: GpsClass,
    /// GPS faults per minute at random times (a Poisson process over the mission): half of them
    /// dropouts of 2–10 s, half glitches of 5–20 m in a random direction for 1–5 s.
    #[arg(long, default_value_t = 0.0)]
    pub gps_glitch_rate: f64,
    /// Fail the engine once per run at a random time (uniform over the mission from 30 s after
    /// the fault window opens): the rotor speed then decays (sim-plant's shaft model).
    #[arg(long, default_value_t = false)]
    pub engine_failure: bool,
    /// Control rate [Hz] (the shipped controller file of that rate).
    #[arg(long, default_value_t = 50)]
    pub rate_hz: u32,
    /// Lowest true height above ground allowed once the flight has climbed past it [m].
    #[arg(long, default_value_t = 15.0)]
    pub floor_m: f64,
    /// Simulated time a run may take from arming to the mission's end [s].
    #[arg(long, default_value_t = 900.0)]
    pub max_seconds: f64,
    /// Maneuver guidance (the core's AKRO_GUIDE): 0 the thesis's open-loop maneuvers, 1 the
    /// reference tracked through them (and the compiler's margins for that mode).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=1))]
    pub akro_guide: u8,
}

impl Default for Distribution {
    fn default() -> Self {
        Self {
            plant_spread: 0.2,
            wind_mps: Span { lo: 0.0, hi: 0.0 },
            wind_dir_deg: Span { lo: 0.0, hi: 360.0 },
            turbulence: TurbulenceLevel::None,
            gps: GpsClass::Sbas,
            gps_glitch_rate: 0.0,
            engine_failure: false,
            rate_hz: 50,
            floor_m: 15.0,
            max_seconds: 900.0,
            akro_guide: 0,
        }
    }
}

/// Seconds after the start of a run from which GPS faults are placed (the EKF aligns and the
/// pre-arm checks pass within ≈ 20 s on the ground).
pub const FAULT_WINDOW_START_S: f64 = 20.0;

/// What was drawn for one run (recorded with its figures).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Draw {
    pub wind_m_s: f64,
    pub wind_from_deg: f64,
    pub turbulence_w20_m_s: Option<f64>,
    /// Factors of the airframe's mass, collective gain, lift slope and heave input gain (the
    /// groups that decide the collective's reserve).
    pub mass_f: f64,
    pub k_col_f: f64,
    pub a0_f: f64,
    pub zdcol_f: f64,
    pub gps_faults: Vec<FaultRecord>,
    /// Time of the engine failure [s] (`--engine-failure`); None: the engine runs.
    #[serde(default)]
    pub engine_failure_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultRecord {
    pub start_s: f64,
    pub duration_s: f64,
    /// Glitch offset (north, east) [m]; None: a dropout.
    pub glitch_ne_m: Option<[f64; 2]>,
}

impl Distribution {
    /// Every value in range, or which is not.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.plant_spread.is_finite() && (0.0..0.9).contains(&self.plant_spread)) {
            return Err(format!("--plant-spread {}: want 0 <= x < 0.9", self.plant_spread));
        }
        if self.wind_mps.lo < 0.0 || self.wind_mps.hi > 40.0 {
            return Err(format!("--wind-mps {}: want speeds in 0..40 m/s", self.wind_mps));
        }
        if !(self.gps_glitch_rate.is_finite() && (0.0..=60.0).contains(&self.gps_glitch_rate)) {
            return Err(format!("--gps-glitch-rate {}: want 0..60 per minute", self.gps_glitch_rate));
        }
        if ![50, 100, 200].contains(&self.rate_hz) {
            return Err(format!("--rate-hz {}: the shipped controller files are for 50, 100 and 200 Hz", self.rate_hz));
        }
        if !(self.floor_m.is_finite() && self.floor_m >= 0.0) {
            return Err(format!("--floor-m {}: want a height >= 0", self.floor_m));
        }
        if !(self.max_seconds.is_finite() && self.max_seconds > 0.0) {
            return Err(format!("--max-seconds {}: want a positive time", self.max_seconds));
        }
        Ok(())
    }

    /// The options as a command line (every one spelled out, so a replay does not depend on
    /// the defaults of another version).
    pub fn to_args(&self) -> Vec<String> {
        let turb = match self.turbulence {
            TurbulenceLevel::None => "none",
            TurbulenceLevel::Light => "light",
            TurbulenceLevel::Moderate => "moderate",
        };
        let gps = match self.gps {
            GpsClass::Sbas => "sbas",
            GpsClass::RtkFloat => "rtk_float",
            GpsClass::RtkFixed => "rtk_fixed",
        };
        [
            ("--plant-spread", self.plant_spread.to_string()),
            ("--wind-mps", self.wind_mps.to_string()),
            ("--wind-dir-deg", self.wind_dir_deg.to_string()),
            ("--turbulence", turb.to_string()),
            ("--gps", gps.to_string()),
            ("--gps-glitch-rate", self.gps_glitch_rate.to_string()),
            ("--rate-hz", self.rate_hz.to_string()),
            ("--floor-m", self.floor_m.to_string()),
            ("--max-seconds", self.max_seconds.to_string()),
            ("--akro-guide", self.akro_guide.to_string()),
        ]
        .into_iter()
        .flat_map(|(k, v)| [k.to_string(), v])
        .chain(self.engine_failure.then(|| "--engine-failure".to_string()))
        .collect()
    }

    /// The draw of run `seed`; GPS faults are placed over `window_s` seconds from
    /// [`FAULT_WINDOW_START_S`] (the planned mission duration).
    pub fn draw(&self, seed: u64, window_s: f64) -> Draw {
        // A stream of its own ("VERIFY" in ASCII): independent of the plant's noise streams.
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5645_5249_4659);
        let wind_m_s = self.wind_mps.draw(&mut rng);
        let wind_from_deg = self.wind_dir_deg.draw(&mut rng).rem_euclid(360.0);
        let mut gps_faults = Vec::new();
        let per_s = self.gps_glitch_rate / 60.0;
        if per_s > 0.0 {
            let mut t = FAULT_WINDOW_START_S;
            loop {
                let u: f64 = rng.gen();
                t += -(1.0 - u).ln() / per_s;
                if t > FAULT_WINDOW_START_S + window_s {
                    break;
                }
                let dropout = rng.gen::<f64>() < 0.5;
                let f = if dropout {
                    FaultRecord { start_s: t, duration_s: 2.0 + 8.0 * rng.gen::<f64>(), glitch_ne_m: None }
                } else {
                    let (d, size, dir) = (1.0 + 4.0 * rng.gen::<f64>(), 5.0 + 15.0 * rng.gen::<f64>(), std::f64::consts::TAU * rng.gen::<f64>());
                    FaultRecord { start_s: t, duration_s: d, glitch_ne_m: Some([size * dir.cos(), size * dir.sin()]) }
                };
                gps_faults.push(f);
            }
        }
        // Drawn after the faults, only when asked: the other draws stay those of the same seed.
        let engine_failure_s = self.engine_failure.then(|| FAULT_WINDOW_START_S + 30.0 + (window_s - 30.0).max(0.0) * rng.gen::<f64>());
        let (p, _) = perturbed_params_spread(seed, self.plant_spread, u64::MAX);
        let nominal = akro_params::HeliParams::akroheli();
        let factor = |sec: &str, key: &str| {
            let get = |h: &akro_params::HeliParams| h.values().into_iter().find(|(s, k, _)| *s == sec && *k == key).map(|v| v.2).unwrap_or(f64::NAN);
            get(&p) / get(&nominal)
        };
        Draw {
            wind_m_s,
            wind_from_deg,
            turbulence_w20_m_s: self.turbulence.w20_m_s(),
            mass_f: factor("body", "mass_kg"),
            k_col_f: factor("rotor", "k_col_rad"),
            a0_f: factor("rotor", "a0_per_rad"),
            zdcol_f: factor("heave", "zdcol"),
            gps_faults,
            engine_failure_s,
        }
    }

    /// The simulation options of run `seed` with `draw` (the mission's home applied).
    pub fn sim_options(&self, seed: u64, draw: &Draw, home: Option<[f64; 3]>) -> Result<SimOptions, String> {
        let mut o = SimOptions::new(seed);
        o.plant_params = perturbed_params_spread(seed, self.plant_spread, u64::MAX).0;
        o.set_control_rate(self.rate_hz)?;
        if let Some(h) = home {
            o.core.home = akro_core::frames::GeoHome { lat_deg: h[0], lon_deg: h[1], alt_msl_m: h[2] };
        }
        // The air moves toward the opposite of where the wind comes from.
        let from = draw.wind_from_deg.to_radians();
        o.wind = WindConfig {
            steady_ned_m_s: [-draw.wind_m_s * from.cos(), -draw.wind_m_s * from.sin(), 0.0],
            turbulence: draw.turbulence_w20_m_s.map(|w20_m_s| Turbulence { w20_m_s }),
        };
        o.gps_type = self.gps.gps_type();
        o.gps_faults = draw
            .gps_faults
            .iter()
            .map(|f| GpsFault {
                start_s: f.start_s,
                duration_s: f.duration_s,
                kind: f.glitch_ne_m.map_or(GpsFaultKind::Dropout, |offset_ne_m| GpsFaultKind::Glitch { offset_ne_m }),
            })
            .collect();
        o.engine_failure_at_s = draw.engine_failure_s;
        // One trace sample per 20 ms whatever the control rate (the figures' resolution).
        o.trace_every = (self.rate_hz / 50).max(1) as usize;
        o.core.limits.maneuver_tracking = self.akro_guide == 1;
        Ok(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_parse_and_refuse() {
        assert_eq!("2..5".parse::<Span>().unwrap(), Span { lo: 2.0, hi: 5.0 });
        assert_eq!("3".parse::<Span>().unwrap(), Span { lo: 3.0, hi: 3.0 });
        assert!("5..2".parse::<Span>().is_err());
        assert!("a..2".parse::<Span>().is_err());
        assert!("nan".parse::<Span>().is_err());
        let s = Span { lo: 0.5, hi: 7.25 };
        assert_eq!(s.to_string().parse::<Span>().unwrap(), s);
    }

    #[test]
    fn the_draw_is_a_pure_function_of_the_seed() {
        let d = Distribution { wind_mps: Span { lo: 2.0, hi: 8.0 }, gps_glitch_rate: 2.0, turbulence: TurbulenceLevel::Light, ..Default::default() };
        let a = d.draw(17, 240.0);
        assert_eq!(a, d.draw(17, 240.0));
        assert_ne!(a, d.draw(18, 240.0));
        assert!((2.0..=8.0).contains(&a.wind_m_s) && (0.0..360.0).contains(&a.wind_from_deg));
        assert!((0.8..=1.2).contains(&a.mass_f) && (0.8..=1.2).contains(&a.zdcol_f), "{a:?}");
        // 2 faults a minute over 4 minutes: ≈ 8; every one inside the window, with its duration.
        let n: usize = (0..50).map(|s| d.draw(s, 240.0).gps_faults.len()).sum();
        assert!((300..500).contains(&n), "{n} faults in 50 draws, expected ≈ 400");
        for f in &a.gps_faults {
            assert!(f.start_s >= FAULT_WINDOW_START_S && f.start_s <= FAULT_WINDOW_START_S + 240.0);
            match f.glitch_ne_m {
                None => assert!((2.0..=10.0).contains(&f.duration_s)),
                Some(g) => assert!((1.0..=5.0).contains(&f.duration_s) && (5.0..=20.0).contains(&g[0].hypot(g[1]))),
            }
        }
        // The same draw gives the same simulation options; no wind range: no wind.
        let o = d.sim_options(17, &a, None).unwrap();
        assert_eq!(o.plant_params.values(), d.sim_options(17, &a, None).unwrap().plant_params.values());
        assert_eq!(o.gps_faults.len(), a.gps_faults.len());
        let calm = Distribution::default();
        let c = calm.draw(17, 240.0);
        assert_eq!((c.wind_m_s, c.gps_faults.len(), c.turbulence_w20_m_s), (0.0, 0, None));
        let w = calm.sim_options(17, &c, None).unwrap().wind;
        assert!(w.steady_ned_m_s.iter().all(|v| *v == 0.0) && w.turbulence.is_none(), "{w:?}");
    }

    #[test]
    fn wind_from_the_west_blows_east_and_options_round_trip() {
        let d = Distribution { wind_mps: Span { lo: 5.0, hi: 5.0 }, wind_dir_deg: Span { lo: 270.0, hi: 270.0 }, ..Default::default() };
        let dr = d.draw(1, 100.0);
        let w = d.sim_options(1, &dr, None).unwrap().wind.steady_ned_m_s;
        assert!(w[0].abs() < 1e-9 && (w[1] - 5.0).abs() < 1e-9, "{w:?}");
        // to_args parses back into the same distribution.
        use clap::Parser;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            d: Distribution,
        }
        let d2 = Distribution { turbulence: TurbulenceLevel::Moderate, gps: GpsClass::RtkFixed, gps_glitch_rate: 1.5, rate_hz: 100, floor_m: 5.0, akro_guide: 1, ..d.clone() };
        let args = std::iter::once("x".to_string()).chain(d2.to_args());
        assert_eq!(Cli::parse_from(args).d, d2);
        assert!(d2.sim_options(1, &dr, None).unwrap().core.limits.maneuver_tracking);
        assert!(Cli::try_parse_from(["x", "--akro-guide", "2"]).is_err());
        let d3 = Distribution { engine_failure: true, ..d2.clone() };
        assert_eq!(Cli::parse_from(std::iter::once("x".to_string()).chain(d3.to_args())).d, d3);
        // The engine failure is drawn in the mission window, after the same other draws.
        let (e, n) = (d3.draw(9, 200.0), d2.draw(9, 200.0));
        let t = e.engine_failure_s.unwrap();
        assert!((FAULT_WINDOW_START_S + 30.0..=FAULT_WINDOW_START_S + 200.0).contains(&t), "{t}");
        assert_eq!((e.wind_m_s, e.gps_faults.clone(), n.engine_failure_s), (n.wind_m_s, n.gps_faults.clone(), None));
        assert_eq!(d3.sim_options(9, &e, None).unwrap().engine_failure_at_s, Some(t));
        assert!(Distribution { rate_hz: 60, ..Default::default() }.validate().is_err());
        assert!(Distribution { plant_spread: 1.0, ..Default::default() }.validate().is_err());
    }
}
