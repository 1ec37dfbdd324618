//! Test harness: scripted, kinematically consistent truth motions (body rate and NED
//! acceleration integrated to pos/vel/q; specific force = R_BE·(a − g)), sampled by the plant's
//! `SensorSuite`, fed to the EKF; error statistics against truth.
#![allow(dead_code)]

use akro_frames::{SensorFrame, TruthState};
use akro_nav::{Ekf, EkfConfig, GeoHome, NavSolution, RateAid};
use akro_params::{HeliParams, G_M_S2};
use nalgebra::{UnitQuaternion, Vector3};
use sim_plant::sensors::SensorSuite;

pub type V3 = Vector3<f64>;

/// Kinematic state of the scripted truth.
#[derive(Debug, Clone, Copy)]
pub struct Motion {
    pub pos: V3,
    pub vel: V3,
    pub q: UnitQuaternion<f64>,
}

/// Rate profile of a rotation segment.
#[derive(Debug, Clone, Copy)]
pub enum Profile {
    /// ω = peak·sin²(πτ/T): angle = peak·T/2.
    SinSq,
    /// Linear ramps of `ramp_s` at both ends: angle = peak·(T − ramp).
    Trapezoid { ramp_s: f64 },
}

/// One scripted piece: body rate and extra NED acceleration as functions of the local time.
#[derive(Debug, Clone, Copy)]
pub enum Seg {
    /// Constant velocity, constant attitude.
    Hold { dur_s: f64 },
    /// Smooth (sin²-shaped) NED acceleration with the given velocity change.
    Accel { dur_s: f64, dv_ned: [f64; 3] },
    /// Rotation about a body axis to `angle` with the given peak rate. `coordinated`: the
    /// velocity turns with the body (loops, pull-ups), otherwise it is unchanged.
    Rotate { axis_b: [f64; 3], angle_rad: f64, peak_rad_s: f64, profile: Profile, coordinated: bool },
    /// Hover wobble: small sinusoidal rates and accelerations (exercises observability).
    Sway { dur_s: f64, rate_amp_rad_s: f64, accel_amp_m_s2: f64 },
}

impl Seg {
    pub fn duration_s(&self) -> f64 {
        match *self {
            Seg::Hold { dur_s } | Seg::Accel { dur_s, .. } | Seg::Sway { dur_s, .. } => dur_s,
            Seg::Rotate { angle_rad, peak_rad_s, profile, .. } => match profile {
                Profile::SinSq => 2.0 * angle_rad.abs() / peak_rad_s,
                Profile::Trapezoid { ramp_s } => angle_rad.abs() / peak_rad_s + ramp_s,
            },
        }
    }

    /// (ω_b, a_NED) at local time τ for the motion state m.
    fn eval(&self, tau: f64, m: &Motion) -> (V3, V3) {
        let d = self.duration_s();
        match *self {
            Seg::Hold { .. } => (V3::zeros(), V3::zeros()),
            Seg::Accel { dv_ned, .. } => {
                let s = (std::f64::consts::PI * tau / d).sin();
                (V3::zeros(), V3::from(dv_ned) * (2.0 / d) * s * s)
            }
            Seg::Rotate { axis_b, angle_rad, peak_rad_s, profile, coordinated } => {
                let sign = angle_rad.signum();
                let rate = match profile {
                    Profile::SinSq => {
                        let s = (std::f64::consts::PI * tau / d).sin();
                        peak_rad_s * s * s
                    }
                    Profile::Trapezoid { ramp_s } => peak_rad_s * (tau / ramp_s).min(1.0).min((d - tau) / ramp_s).max(0.0),
                };
                let w = V3::from(axis_b).normalize() * rate * sign;
                let a = if coordinated { (m.q * w).cross(&m.vel) } else { V3::zeros() };
                (w, a)
            }
            Seg::Sway { rate_amp_rad_s, accel_amp_m_s2, .. } => {
                let w = V3::new(
                    rate_amp_rad_s * (0.9 * tau).sin(),
                    rate_amp_rad_s * (0.7 * tau + 1.0).sin(),
                    rate_amp_rad_s * (0.3 * tau + 2.0).sin(),
                );
                // cos: zero-mean velocity, bounded position.
                let a = V3::new(accel_amp_m_s2 * (0.5 * tau).cos(), accel_amp_m_s2 * (0.4 * tau).cos(), 0.5 * accel_amp_m_s2 * (0.6 * tau).cos());
                (w, a)
            }
        }
    }
}

/// Integrates a script and yields one IMU tick at a time.
pub struct Script {
    segs: Vec<Seg>,
    seg: usize,
    tau: f64,
    pub m: Motion,
    pub t_us: u64,
    pub dt_us: u64,
    substeps: usize,
    home: GeoHome,
    pub omega_now: V3,
    pub f_now: V3,
    /// Time at which each segment starts [s].
    pub seg_start_s: Vec<f64>,
}

/// One tick of truth: state at the end, interval means.
pub struct Tick {
    pub truth: TruthState,
    pub mean_omega_b: [f64; 3],
    pub mean_f_b: [f64; 3],
    /// Index of the segment active at the end of the tick (None after the script).
    pub seg: Option<usize>,
}

impl Script {
    pub fn new(segs: Vec<Seg>, start: Motion, rate_hz: f64) -> Self {
        let mut starts = Vec::new();
        let mut t = 0.0;
        for s in &segs {
            starts.push(t);
            t += s.duration_s();
        }
        Self {
            segs,
            seg: 0,
            tau: 0.0,
            m: start,
            t_us: 0,
            dt_us: (1e6 / rate_hz).round() as u64,
            substeps: 10,
            home: GeoHome::default(),
            omega_now: V3::zeros(),
            f_now: V3::new(0.0, 0.0, -G_M_S2),
            seg_start_s: starts,
        }
    }

    pub fn total_s(&self) -> f64 {
        self.segs.iter().map(|s| s.duration_s()).sum()
    }

    /// Body rate and acceleration the script would command at absolute time t (for the aid).
    pub fn omega_at(&self, t_s: f64) -> V3 {
        let mut t0 = 0.0;
        for s in &self.segs {
            let d = s.duration_s();
            if t_s < t0 + d {
                return s.eval((t_s - t0).max(0.0), &self.m).0;
            }
            t0 += d;
        }
        V3::zeros()
    }

    pub fn next(&mut self) -> Tick {
        let dt = self.dt_us as f64 * 1e-6;
        let h = dt / self.substeps as f64;
        let g = V3::new(0.0, 0.0, G_M_S2);
        let (mut sum_w, mut sum_f) = (V3::zeros(), V3::zeros());
        for _ in 0..self.substeps {
            // Midpoint of the substep.
            let (w, a) = self.eval_current(self.tau + 0.5 * h);
            let q_mid = self.m.q * UnitQuaternion::from_scaled_axis(w * 0.5 * h);
            sum_w += w;
            sum_f += q_mid.inverse() * (a - g);
            self.m.pos += self.m.vel * h + a * (0.5 * h * h);
            self.m.vel += a * h;
            self.m.q *= UnitQuaternion::from_scaled_axis(w * h);
            self.advance(h);
        }
        self.t_us += self.dt_us;
        let (w_end, a_end) = self.eval_current(self.tau);
        self.omega_now = w_end;
        self.f_now = self.m.q.inverse() * (a_end - g);
        let (lat, lon, alt) = self.home.to_geo([self.m.pos.x, self.m.pos.y, self.m.pos.z]);
        let q = self.m.q.quaternion();
        let truth = TruthState {
            time_us: self.t_us,
            pos_ned_m: self.m.pos.into(),
            vel_ned_m_s: self.m.vel.into(),
            q_eb: [q.w, q.i, q.j, q.k],
            omega_b_rad_s: w_end.into(),
            accel_b_m_s2: self.f_now.into(),
            lat_deg: lat,
            lon_deg: lon,
            alt_msl_m: alt,
            thrust_n: 0.0,
            on_ground: false,
        };
        let n = self.substeps as f64;
        Tick {
            truth,
            mean_omega_b: (sum_w / n).into(),
            mean_f_b: (sum_f / n).into(),
            seg: if self.seg < self.segs.len() { Some(self.seg) } else { None },
        }
    }

    fn eval_current(&self, tau: f64) -> (V3, V3) {
        match self.segs.get(self.seg) {
            Some(s) => s.eval(tau.min(s.duration_s()), &self.m),
            None => (V3::zeros(), V3::zeros()),
        }
    }

    fn advance(&mut self, h: f64) {
        self.tau += h;
        while let Some(s) = self.segs.get(self.seg) {
            let d = s.duration_s();
            if self.tau < d - 1e-12 {
                break;
            }
            self.tau -= d;
            self.seg += 1;
        }
    }
}

pub fn params() -> HeliParams {
    HeliParams::akroheli()
}

pub fn ekf_for(p: &HeliParams, rate_hz: f64) -> Ekf {
    let mut cfg = EkfConfig::from_params(p);
    cfg.imu_rate_hz = rate_hz;
    Ekf::new(cfg, GeoHome::DEFAULT)
}

pub fn hover_at(alt_m: f64, yaw_rad: f64) -> Motion {
    Motion { pos: V3::new(0.0, 0.0, -alt_m), vel: V3::zeros(), q: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_rad) }
}

/// Errors of one solution against truth.
#[derive(Debug, Clone, Copy)]
pub struct Err {
    pub pos: V3,
    pub vel: V3,
    /// Earth-frame attitude error δθ with q_true = exp(δθ) ⊗ q̂.
    pub att: V3,
    pub heading: f64,
}

pub fn q_of(t: &TruthState) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(t.q_eb[0], t.q_eb[1], t.q_eb[2], t.q_eb[3]))
}

pub fn error(sol: &NavSolution, t: &TruthState) -> Err {
    let qt = q_of(t);
    let dq = qt * sol.q_eb.inverse();
    let (_, _, yt) = qt.euler_angles();
    let mut dh = yt - sol.euler_rpy_rad[2];
    while dh > std::f64::consts::PI {
        dh -= std::f64::consts::TAU;
    }
    while dh < -std::f64::consts::PI {
        dh += std::f64::consts::TAU;
    }
    Err {
        pos: sol.pos_ned_m - V3::from(t.pos_ned_m),
        vel: sol.vel_ned_m_s - V3::from(t.vel_ned_m_s),
        att: dq.scaled_axis(),
        heading: dh,
    }
}

/// Sensors + EKF over a script, with a hook to modify each frame (glitches, dropouts, bad data)
/// and per-tick callback.
pub struct Run {
    pub script: Script,
    pub sensors: SensorSuite,
    pub ekf: Ekf,
    pub aid: Option<AidModel>,
}

/// How the commanded rate (the aid) differs from the true rate: the reference leads the
/// helicopter by `lead_s` and the attitude loop tracks it with a gain error.
#[derive(Debug, Clone, Copy)]
pub struct AidModel {
    pub lead_s: f64,
    pub scale: f64,
}

impl Run {
    pub fn new(segs: Vec<Seg>, start: Motion, rate_hz: f64, seed: u64) -> Self {
        let p = params();
        Self {
            script: Script::new(segs, start, rate_hz),
            sensors: SensorSuite::new(&p, seed, GeoHome::default()),
            ekf: ekf_for(&p, rate_hz),
            aid: None,
        }
    }

    /// One tick; `modify` may change the frame; returns (truth, frame as fed, solution).
    pub fn step(&mut self, modify: &mut dyn FnMut(f64, &mut SensorFrame)) -> (Tick, SensorFrame, NavSolution) {
        let tick = self.script.next();
        let mut frame = self.sensors.sample(&tick.truth, tick.mean_omega_b, tick.mean_f_b);
        let t_s = tick.truth.time_us as f64 * 1e-6;
        modify(t_s, &mut frame);
        let aid = self.aid.map(|a| RateAid { omega_b_rad_s: (self.script.omega_at(t_s + a.lead_s) * a.scale).into() });
        self.ekf.update(&frame, aid.as_ref());
        let sol = self.ekf.solution();
        (tick, frame, sol)
    }
}

pub fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// Wilson–Hilferty approximation of the chi-square quantile (accurate to < 0.1 % for k ≥ 100).
pub fn chi2_quantile(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    k * (1.0 - a + z * a.sqrt()).powi(3)
}

/// Segment list and the (first, last) segment index of each maneuver.
pub fn aero_script() -> (Vec<Seg>, [(usize, usize); 3]) {
    use std::f64::consts::{FRAC_PI_2, PI, TAU};
    let tr = Profile::Trapezoid { ramp_s: 0.4 };
    let segs = vec![
        Seg::Sway { dur_s: 40.0, rate_amp_rad_s: 0.05, accel_amp_m_s2: 0.2 }, // 0
        Seg::Accel { dur_s: 5.0, dv_ned: [15.0, 0.0, 0.0] },                  // 1
        Seg::Hold { dur_s: 1.0 },                                             // 2
        // Loop: 25 m diameter at 15 m/s, pitch rate 1.2 rad/s.
        Seg::Rotate { axis_b: [0.0, 1.0, 0.0], angle_rad: TAU, peak_rad_s: 1.2, profile: tr, coordinated: true }, // 3
        Seg::Hold { dur_s: 2.0 },                                             // 4
        Seg::Accel { dur_s: 5.0, dv_ned: [14.0, 0.0, 0.0] },                  // 5
        Seg::Hold { dur_s: 3.0 },                                             // 6
        // Aileron roll at 29 m/s, peak roll rate 2.6 rad/s (> 2.12: the gyro clips ~1.4 s).
        Seg::Rotate { axis_b: [1.0, 0.0, 0.0], angle_rad: TAU, peak_rad_s: 2.6, profile: Profile::SinSq, coordinated: true }, // 7
        Seg::Hold { dur_s: 3.0 },                                             // 8
        Seg::Accel { dur_s: 4.0, dv_ned: [-10.0, 0.0, 0.0] },                 // 9
        Seg::Hold { dur_s: 3.0 },                                             // 10
        // Hammerhead entered at 19 m/s: pull-up, climb and stop, 180° yaw turn at 3 rad/s, dive, pull-out.
        Seg::Rotate { axis_b: [0.0, 1.0, 0.0], angle_rad: FRAC_PI_2, peak_rad_s: 1.5, profile: Profile::SinSq, coordinated: true }, // 11
        Seg::Accel { dur_s: 2.0, dv_ned: [0.0, 0.0, 18.0] },                  // 12
        Seg::Rotate { axis_b: [0.0, 0.0, 1.0], angle_rad: PI, peak_rad_s: 3.0, profile: Profile::SinSq, coordinated: false }, // 13
        Seg::Accel { dur_s: 2.0, dv_ned: [0.0, 0.0, 16.0] },                  // 14
        Seg::Rotate { axis_b: [0.0, 1.0, 0.0], angle_rad: FRAC_PI_2, peak_rad_s: 1.5, profile: Profile::SinSq, coordinated: true }, // 15
        Seg::Hold { dur_s: 3.0 },                                             // 16
        Seg::Accel { dur_s: 5.0, dv_ned: [15.0, 0.0, 0.0] },                  // 17
        Seg::Sway { dur_s: 30.0, rate_amp_rad_s: 0.05, accel_amp_m_s2: 0.2 }, // 18
    ];
    (segs, [(3, 3), (7, 7), (11, 15)])
}

