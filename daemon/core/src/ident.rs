//! Identification excitation: the sine sweep ("chirp") of thesis 5.2 (eqs. 5.4–5.7), added to one
//! servo channel on top of whatever the active mode commands (u = u_man + Δu, eq. 5.4).
//!
//! The sweep starts at ω0, rises exponentially to ω1 at t1 (eq. 5.7), then falls back to ω0 over
//! another t1 with a continuous phase (the thesis: "once the highest frequency ω1 is reached, the
//! frequency decreases again to the lower limit"); it is done at 2·t1. The phase is evaluated in
//! closed form from the tick count, so it carries no accumulated rounding error however long the
//! sweep.

use std::fmt;

/// The servo channel the chirp excites (the index j of eq. 5.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum IdentChannel {
    /// Lateral cyclic δlat (u1).
    Lat,
    /// Longitudinal cyclic δlon (u2).
    Lon,
    /// Collective δcol (u3).
    Col,
    /// Tail rotor δyaw (u4).
    Yaw,
}

impl IdentChannel {
    pub const ALL: [IdentChannel; 4] = [IdentChannel::Lat, IdentChannel::Lon, IdentChannel::Col, IdentChannel::Yaw];

    /// Index into the control vector [δlat, δlon, δcol, δyaw] (0..3).
    pub fn index(self) -> usize {
        match self {
            IdentChannel::Lat => 0,
            IdentChannel::Lon => 1,
            IdentChannel::Col => 2,
            IdentChannel::Yaw => 3,
        }
    }

    /// The thesis's channel number i = 1..4 (also the `ID_AXIS` parameter and AKRO_IDENT param2).
    pub fn number(self) -> u8 {
        self.index() as u8 + 1
    }

    /// Channel from its number 1..4.
    pub fn from_number(n: u8) -> Option<IdentChannel> {
        Self::ALL.get((n as usize).wrapping_sub(1)).copied()
    }

    pub fn name(self) -> &'static str {
        match self {
            IdentChannel::Lat => "d_lat",
            IdentChannel::Lon => "d_lon",
            IdentChannel::Col => "d_col",
            IdentChannel::Yaw => "d_yaw",
        }
    }
}

impl fmt::Display for IdentChannel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Configuration of one sweep (eqs. 5.6, 5.7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChirpConfig {
    pub channel: IdentChannel,
    /// Amplitude A_i of the sweep [servo units, −1…1 full deflection].
    pub amplitude: f64,
    /// Lowest frequency ω0 [rad/s].
    pub omega0_rad_s: f64,
    /// Highest frequency ω1 [rad/s], reached at t1.
    pub omega1_rad_s: f64,
    /// Duration of the rising half t1 [s]; the whole sweep lasts 2·t1.
    pub t1_s: f64,
}

/// Largest amplitude accepted: the chirp rides on the controller's or pilot's command and must
/// leave it authority (thesis Fig. 5.2: ≈ 0.05).
pub const MAX_AMPLITUDE: f64 = 0.3;
/// ω1 must stay below this fraction of the Nyquist frequency π/dt, so that the sampled sweep is
/// still a sweep.
pub const NYQUIST_FRACTION: f64 = 0.9;
/// Range of t1 [s].
pub const T1_MIN_S: f64 = 2.0;
pub const T1_MAX_S: f64 = 300.0;

/// Why a chirp configuration was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChirpError {
    #[error("amplitude {0} is outside (0, {MAX_AMPLITUDE}]")]
    Amplitude(f64),
    #[error("omega0 {0} rad/s must be finite and > 0")]
    Omega0(f64),
    #[error("omega1 {omega1} rad/s must be finite, above omega0 {omega0} rad/s and at most {max:.1} rad/s (0.9 x Nyquist at dt {dt_s} s)")]
    Omega1 { omega0: f64, omega1: f64, max: f64, dt_s: f64 },
    #[error("t1 {0} s is outside [{T1_MIN_S}, {T1_MAX_S}]")]
    T1(f64),
    #[error("control period {0} s must be finite and > 0")]
    Dt(f64),
}

impl ChirpConfig {
    /// Range check against the control period `dt_s` (ω1 ≤ 0.9·π/dt).
    pub fn validate(&self, dt_s: f64) -> Result<(), ChirpError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ChirpError::Dt(dt_s));
        }
        if !(self.amplitude.is_finite() && self.amplitude > 0.0 && self.amplitude <= MAX_AMPLITUDE) {
            return Err(ChirpError::Amplitude(self.amplitude));
        }
        if !(self.omega0_rad_s.is_finite() && self.omega0_rad_s > 0.0) {
            return Err(ChirpError::Omega0(self.omega0_rad_s));
        }
        let max = NYQUIST_FRACTION * std::f64::consts::PI / dt_s;
        if !(self.omega1_rad_s.is_finite() && self.omega1_rad_s > self.omega0_rad_s && self.omega1_rad_s <= max) {
            return Err(ChirpError::Omega1 { omega0: self.omega0_rad_s, omega1: self.omega1_rad_s, max, dt_s });
        }
        if !(self.t1_s.is_finite() && (T1_MIN_S..=T1_MAX_S).contains(&self.t1_s)) {
            return Err(ChirpError::T1(self.t1_s));
        }
        Ok(())
    }

    /// ln(ω1/ω0), the exponent rate of eq. 5.7.
    fn log_ratio(&self) -> f64 {
        (self.omega1_rad_s / self.omega0_rad_s).ln()
    }

    /// Phase φ(t) [rad]: eq. 5.7 on [0, t1], φ(t) = ω0·t1/ln(ω1/ω0)·(exp(ln(ω1/ω0)·t/t1) − 1);
    /// on [t1, 2·t1] the frequency falls back along the mirrored exponential, phase continuous:
    /// φ(t) = φ(t1) + ω1·t1/ln(ω1/ω0)·(1 − exp(−ln(ω1/ω0)·(t − t1)/t1)). Clamped to [0, 2·t1].
    pub fn phase_rad(&self, t_s: f64) -> f64 {
        let (w0, w1, t1, l) = (self.omega0_rad_s, self.omega1_rad_s, self.t1_s, self.log_ratio());
        let t = t_s.clamp(0.0, 2.0 * t1);
        if t <= t1 {
            w0 * t1 / l * ((l * t / t1).exp_m1())
        } else {
            let phi_t1 = w0 * t1 / l * (w1 / w0 - 1.0);
            phi_t1 - w1 * t1 / l * (-l * (t - t1) / t1).exp_m1()
        }
    }

    /// Instantaneous frequency dφ/dt [rad/s]: ω0·exp(ln(ω1/ω0)·t/t1) rising, mirrored falling.
    pub fn frequency_rad_s(&self, t_s: f64) -> f64 {
        let (w0, t1, l) = (self.omega0_rad_s, self.t1_s, self.log_ratio());
        let t = t_s.clamp(0.0, 2.0 * t1);
        let tau = if t <= t1 { t } else { 2.0 * t1 - t };
        w0 * (l * tau / t1).exp()
    }

    /// Δu_i(t) = A_i·sin φ(t) (eq. 5.6) on the chosen channel.
    pub fn delta_u(&self, t_s: f64) -> f64 {
        self.amplitude * self.phase_rad(t_s).sin()
    }

    /// Total duration 2·t1 [s].
    pub fn duration_s(&self) -> f64 {
        2.0 * self.t1_s
    }
}

/// What one chirp tick produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChirpOutput {
    /// Δu on the chirp's channel for this tick.
    Running(f64),
    /// The sweep has reached 2·t1 (Δu = 0 from now on).
    Done,
}

/// The sweep generator, stepped once per control tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Chirp {
    cfg: ChirpConfig,
    dt_s: f64,
    /// Ticks since the start (t = ticks·dt).
    ticks: u64,
    last_du: f64,
}

impl Chirp {
    pub fn new(cfg: ChirpConfig, dt_s: f64) -> Result<Self, ChirpError> {
        cfg.validate(dt_s)?;
        Ok(Self { cfg, dt_s, ticks: 0, last_du: 0.0 })
    }

    pub fn config(&self) -> &ChirpConfig {
        &self.cfg
    }

    /// Time of the next tick since the start [s].
    pub fn elapsed_s(&self) -> f64 {
        self.ticks as f64 * self.dt_s
    }

    /// Δu of the last tick (0 before the first and once done).
    pub fn last_delta_u(&self) -> f64 {
        self.last_du
    }

    /// One tick: Δu at t = k·dt (k = 0 at the first call), or `Done` once t ≥ 2·t1.
    pub fn update(&mut self) -> ChirpOutput {
        let t = self.elapsed_s();
        // Half a tick of tolerance: 2·t1/dt need not be an integer.
        if t >= self.cfg.duration_s() - 0.5 * self.dt_s {
            self.last_du = 0.0;
            return ChirpOutput::Done;
        }
        self.ticks += 1;
        self.last_du = self.cfg.delta_u(t);
        ChirpOutput::Running(self.last_du)
    }

    /// Back to t = 0.
    pub fn reset(&mut self) {
        self.ticks = 0;
        self.last_du = 0.0;
    }

    /// Δu as a control vector [δlat, δlon, δcol, δyaw]: only the chirp's channel is non-zero
    /// (eq. 5.5/5.6).
    pub fn delta_u_vector(&self, du: f64) -> [f64; 4] {
        let mut v = [0.0; 4];
        v[self.cfg.channel.index()] = du;
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 0.02;

    fn cfg() -> ChirpConfig {
        ChirpConfig { channel: IdentChannel::Lat, amplitude: 0.05, omega0_rad_s: 2.0, omega1_rad_s: 60.0, t1_s: 30.0 }
    }

    /// Central difference of φ.
    fn dphi(c: &ChirpConfig, t: f64) -> f64 {
        let h = 1e-5;
        let (a, b) = ((t - h).max(0.0), (t + h).min(2.0 * c.t1_s));
        (c.phase_rad(b) - c.phase_rad(a)) / (b - a)
    }

    #[test]
    fn phase_follows_eq_5_7() {
        let c = cfg();
        let l = (60.0f64 / 2.0).ln();
        // φ(t1) = ω0·t1/ln(ω1/ω0)·(ω1/ω0 − 1) = 2·30/3.4012·29 = 511.58 rad.
        let phi_t1 = 2.0 * 30.0 / l * 29.0;
        assert!((c.phase_rad(30.0) - phi_t1).abs() < 1e-9, "{}", c.phase_rad(30.0));
        assert!((phi_t1 - 511.58).abs() < 0.01);
        assert_eq!(c.phase_rad(0.0), 0.0);
        // A point inside against the printed formula.
        let t = 12.3;
        assert!((c.phase_rad(t) - 2.0 * 30.0 / l * ((l * t / 30.0).exp() - 1.0)).abs() < 1e-9);
        // The falling half mirrors the rising one: φ(2·t1) = 2·φ(t1).
        assert!((c.phase_rad(60.0) - 2.0 * phi_t1).abs() < 1e-9);
    }

    #[test]
    fn instantaneous_frequency_is_the_derivative_of_the_phase() {
        let c = cfg();
        let w_half = 2.0 * (30.0f64).sqrt(); // ω0·(ω1/ω0)^(1/2) = 10.954 rad/s
        for (t, w) in [(0.0, 2.0), (15.0, w_half), (30.0, 60.0), (45.0, w_half), (60.0, 2.0)] {
            assert!((c.frequency_rad_s(t) - w).abs() < 1e-9, "ω({t}) = {}", c.frequency_rad_s(t));
            assert!((dphi(&c, t) - w).abs() < 1e-3 * w, "dφ/dt({t}) = {} vs {w}", dphi(&c, t));
        }
    }

    #[test]
    fn phase_and_frequency_are_continuous_at_t1() {
        let c = cfg();
        let e = 1e-7;
        assert!((c.phase_rad(30.0 - e) - c.phase_rad(30.0 + e)).abs() < 1e-4);
        assert!((c.frequency_rad_s(30.0 - e) - c.frequency_rad_s(30.0 + e)).abs() < 1e-4);
        // The left and right slopes agree with ω1.
        let left = (c.phase_rad(30.0) - c.phase_rad(30.0 - 1e-4)) / 1e-4;
        let right = (c.phase_rad(30.0 + 1e-4) - c.phase_rad(30.0)) / 1e-4;
        assert!((left - 60.0).abs() < 0.01 && (right - 60.0).abs() < 0.01, "{left} {right}");
    }

    #[test]
    fn amplitude_one_channel_and_done_at_two_t1() {
        let mut c = cfg();
        c.channel = IdentChannel::Col;
        c.t1_s = 5.0;
        let mut ch = Chirp::new(c, DT).unwrap();
        let mut max = 0.0f64;
        let mut n = 0u64;
        while let ChirpOutput::Running(du) = ch.update() {
            assert!((du - c.delta_u(n as f64 * DT)).abs() < 1e-15);
            max = max.max(du.abs());
            let v = ch.delta_u_vector(du);
            assert_eq!((v[0], v[1], v[3]), (0.0, 0.0, 0.0));
            assert_eq!(v[2], du);
            n += 1;
            assert!(n < 100_000);
        }
        // Done at 2·t1 ± dt: 500 ticks of 20 ms = 10 s.
        let t_done = n as f64 * DT;
        assert!((t_done - 10.0).abs() <= DT, "done at {t_done}");
        assert!(max <= 0.05 + 1e-15 && max > 0.0499, "peak {max}");
        assert_eq!(ch.update(), ChirpOutput::Done);
        assert_eq!(ch.last_delta_u(), 0.0);
        ch.reset();
        assert_eq!(ch.update(), ChirpOutput::Running(0.0));
    }

    #[test]
    fn configuration_is_range_checked() {
        let ok = cfg();
        assert!(ok.validate(DT).is_ok());
        let with = |f: &dyn Fn(&mut ChirpConfig)| {
            let mut c = ok;
            f(&mut c);
            c.validate(DT)
        };
        assert_eq!(with(&|c| c.amplitude = 0.0), Err(ChirpError::Amplitude(0.0)));
        assert_eq!(with(&|c| c.amplitude = 0.31), Err(ChirpError::Amplitude(0.31)));
        assert!(with(&|c| c.amplitude = 0.3).is_ok());
        assert!(matches!(with(&|c| c.amplitude = f64::NAN), Err(ChirpError::Amplitude(_))));
        assert_eq!(with(&|c| c.omega0_rad_s = -1.0), Err(ChirpError::Omega0(-1.0)));
        assert!(matches!(with(&|c| c.omega1_rad_s = 1.0), Err(ChirpError::Omega1 { .. })), "ω1 < ω0");
        assert!(matches!(with(&|c| c.omega1_rad_s = 2.0), Err(ChirpError::Omega1 { .. })), "ω1 = ω0");
        // 0.9·π/0.02 = 141.37 rad/s.
        assert!(with(&|c| c.omega1_rad_s = 141.0).is_ok());
        let e = with(&|c| c.omega1_rad_s = 142.0).unwrap_err();
        assert!(e.to_string().contains("141.4"), "{e}");
        assert_eq!(with(&|c| c.t1_s = 1.9), Err(ChirpError::T1(1.9)));
        assert_eq!(with(&|c| c.t1_s = 301.0), Err(ChirpError::T1(301.0)));
        assert!(matches!(with(&|c| c.t1_s = f64::INFINITY), Err(ChirpError::T1(_))));
        assert!(Chirp::new(ok, 0.0).is_err());
    }

    #[test]
    fn channel_numbers() {
        for (i, c) in IdentChannel::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
            assert_eq!(IdentChannel::from_number(c.number()), Some(*c));
        }
        assert_eq!(IdentChannel::from_number(0), None);
        assert_eq!(IdentChannel::from_number(5), None);
    }
}
