//! Recorded traces of a lockstep run and the figures the acceptance tests report.

use akro_core::{CoreStatus, FlightMode, LandedState};
use akro_frames::{ActuatorCmd, TruthState};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::io::{self, Write};

/// One recorded tick: truth, estimate, reference and servo command.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    pub t_s: f64,
    pub truth: TruthState,
    pub est_pos_ned_m: [f64; 3],
    pub est_vel_ned_m_s: [f64; 3],
    pub est_q_eb: [f64; 4],
    /// The EKF's one-sigma position uncertainty (NED) [m].
    pub est_pos_std_m: [f64; 3],
    /// Reference (None in pilot modes / on the ground).
    pub ref_pos_ned_m: Option<[f64; 3]>,
    pub ref_vel_ned_m_s: [f64; 3],
    pub ref_q_eb: [f64; 4],
    pub q_ref: [f64; 4],
    pub f_akro: f64,
    /// Nominal collective u*_3 of the reference.
    pub u_nom_col: f64,
    pub inverted: bool,
    pub item_seq: Option<u16>,
    pub cmd: ActuatorCmd,
    pub mode: FlightMode,
    pub landed: LandedState,
    pub armed: bool,
}

impl Sample {
    pub fn new(t_s: f64, truth: TruthState, st: &CoreStatus, cmd: ActuatorCmd) -> Self {
        let r = st.reference;
        Self {
            t_s,
            truth,
            est_pos_ned_m: st.nav.pos_ned_m,
            est_vel_ned_m_s: st.nav.vel_ned_m_s,
            est_q_eb: st.nav.q_eb,
            est_pos_std_m: st.nav.pos_std_m,
            ref_pos_ned_m: r.map(|r| r.pos_ned_m),
            ref_vel_ned_m_s: r.map_or([0.0; 3], |r| r.vel_ned_m_s),
            ref_q_eb: r.map_or([1.0, 0.0, 0.0, 0.0], |r| r.q_eb),
            q_ref: r.map_or([1.0, 0.0, 0.0, 0.0], |r| r.q_ref),
            f_akro: r.map_or(0.0, |r| r.f_akro),
            u_nom_col: r.map_or(f64::NAN, |r| r.u_nom[2]),
            inverted: r.map_or(false, |r| r.inverted),
            item_seq: r.and_then(|r| r.item_seq),
            cmd,
            mode: st.mode,
            landed: st.landed,
            armed: st.armed,
        }
    }
}

pub fn uq(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// The whole recording.
#[derive(Debug, Clone, Default)]
pub struct Trace {
    pub samples: Vec<Sample>,
}

impl Trace {
    pub fn push(&mut self, s: Sample) {
        self.samples.push(s);
    }
    pub fn all(&self) -> TraceView<'_> {
        TraceView { s: &self.samples }
    }
    /// Samples with t ≥ t0.
    pub fn since(&self, t0: f64) -> TraceView<'_> {
        self.between(t0, f64::INFINITY)
    }
    /// Samples with t0 ≤ t < t1.
    pub fn between(&self, t0: f64, t1: f64) -> TraceView<'_> {
        let a = self.samples.partition_point(|s| s.t_s < t0);
        let b = self.samples.partition_point(|s| s.t_s < t1);
        TraceView {
            s: &self.samples[a..b.max(a)],
        }
    }

    /// CSV of time, reference, estimate, truth and servo commands (one line per sample).
    pub fn write_csv(&self, mut w: impl Write) -> io::Result<()> {
        writeln!(
            w,
            "t_s,mode,armed,item,f_akro,inverted,ref_n,ref_e,ref_d,ref_vn,ref_ve,ref_vd,ref_roll,ref_pitch,ref_yaw,\
             est_n,est_e,est_d,est_vn,est_ve,est_vd,est_roll,est_pitch,est_yaw,\
             true_n,true_e,true_d,true_vn,true_ve,true_vd,true_roll,true_pitch,true_yaw,true_p,true_q,true_r,\
             d_lat,d_lon,d_col,d_yaw"
        )?;
        for s in &self.samples {
            let rp = s.ref_pos_ned_m.unwrap_or([f64::NAN; 3]);
            let (rr, rpi, ry) = uq(s.q_ref).euler_angles();
            let (er, ep, ey) = uq(s.est_q_eb).euler_angles();
            let (tr, tp, ty) = uq(s.truth.q_eb).euler_angles();
            let t = &s.truth;
            writeln!(
                w,
                "{:.2},{},{},{},{:.3},{},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
                s.t_s,
                s.mode.name(),
                s.armed as u8,
                s.item_seq.map_or(-1, |v| v as i32),
                s.f_akro,
                s.inverted as u8,
                rp[0],
                rp[1],
                rp[2],
                s.ref_vel_ned_m_s[0],
                s.ref_vel_ned_m_s[1],
                s.ref_vel_ned_m_s[2],
                rr,
                rpi,
                ry,
                s.est_pos_ned_m[0],
                s.est_pos_ned_m[1],
                s.est_pos_ned_m[2],
                s.est_vel_ned_m_s[0],
                s.est_vel_ned_m_s[1],
                s.est_vel_ned_m_s[2],
                er,
                ep,
                ey,
                t.pos_ned_m[0],
                t.pos_ned_m[1],
                t.pos_ned_m[2],
                t.vel_ned_m_s[0],
                t.vel_ned_m_s[1],
                t.vel_ned_m_s[2],
                tr,
                tp,
                ty,
                t.omega_b_rad_s[0],
                t.omega_b_rad_s[1],
                t.omega_b_rad_s[2],
                s.cmd.d_lat,
                s.cmd.d_lon,
                s.cmd.d_col,
                s.cmd.d_yaw
            )?;
        }
        Ok(())
    }
}

/// Figures of a hover phase.
#[derive(Debug, Clone, Copy)]
pub struct HoverFigures {
    /// RMS of the true position about its mean, horizontal and vertical [m].
    pub rms_h_m: f64,
    pub rms_v_m: f64,
    /// Per-axis RMS about the mean, north and east [m].
    pub rms_n_m: f64,
    pub rms_e_m: f64,
    /// RMS of the navigation error (estimate − truth) about its mean, horizontal [m]: the part
    /// of the motion the loops cannot see.
    pub nav_err_rms_h_m: f64,
    /// Mean of truth − setpoint [m] (NED).
    pub mean_offset_m: [f64; 3],
    /// RMS of the angle between true attitude and q_ref [rad].
    pub att_rms_rad: f64,
    /// That angle in its two parts, as the position is judged: the attitude control error
    /// (estimate vs q_ref, what the attitude loops act on) and the attitude navigation error
    /// (truth vs estimate; in a hover mostly the magnetometer's heading) [rad].
    pub att_ctrl_rms_rad: f64,
    pub att_nav_rms_rad: f64,
    /// Control error: RMS of the navigation solution about the reference (estimate − setpoint),
    /// horizontal and vertical [m]: what the loops see and act on.
    pub ctrl_rms_h_m: f64,
    pub ctrl_rms_v_m: f64,
    /// Navigation error: RMS of estimate − truth (not about its mean), horizontal and vertical [m].
    pub nav_rms_h_m: f64,
    pub nav_rms_v_m: f64,
    /// Time means of the normalised estimation error squared of the position against the EKF's
    /// own σ (per axis, correlations left out): horizontal (2 axes, expected 2) and vertical
    /// (expected 1) for a consistent filter.
    pub nees_h: f64,
    pub nees_v: f64,
}

/// Figures of a path-following phase.
#[derive(Debug, Clone, Copy)]
pub struct PathFigures {
    /// RMS of the cross-track error (horizontal, perpendicular to the reference velocity) about
    /// its mean, and its mean [m].
    pub xtrack_rms_m: f64,
    pub xtrack_mean_m: f64,
    /// RMS of |truth − reference| (3-D) [m].
    pub path_rms_m: f64,
    /// Max | |v_h true| − |v_h ref| | [m/s].
    pub speed_err_max_m_s: f64,
    /// RMS of the vertical error [m].
    pub alt_rms_m: f64,
    pub att_rms_rad: f64,
}

/// A window of the trace.
#[derive(Debug, Clone, Copy)]
pub struct TraceView<'a> {
    pub s: &'a [Sample],
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut n, mut acc) = (0usize, 0.0);
    for x in v {
        n += 1;
        acc += x * x;
    }
    if n == 0 {
        f64::NAN
    } else {
        (acc / n as f64).sqrt()
    }
}

impl<'a> TraceView<'a> {
    pub fn len(&self) -> usize {
        self.s.len()
    }
    pub fn is_empty(&self) -> bool {
        self.s.is_empty()
    }

    pub fn mean_truth_pos(&self) -> [f64; 3] {
        let n = self.s.len().max(1) as f64;
        let mut m = [0.0; 3];
        for s in self.s {
            for k in 0..3 {
                m[k] += s.truth.pos_ned_m[k] / n;
            }
        }
        m
    }

    /// RMS of the angle between the true attitude and the commanded q_ref.
    pub fn att_rms_rad(&self) -> f64 {
        rms(self.s.iter().map(|s| uq(s.truth.q_eb).angle_to(&uq(s.q_ref))))
    }

    /// Largest angle between true attitude and q_ref.
    pub fn att_err_max_rad(&self) -> f64 {
        self.s.iter().map(|s| uq(s.truth.q_eb).angle_to(&uq(s.q_ref))).fold(0.0, f64::max)
    }

    pub fn hover_figures(&self, setpoint_ned_m: [f64; 3]) -> HoverFigures {
        let m = self.mean_truth_pos();
        let rms_h = rms(self
            .s
            .iter()
            .map(|s| (s.truth.pos_ned_m[0] - m[0]).hypot(s.truth.pos_ned_m[1] - m[1])));
        let rms_v = rms(self.s.iter().map(|s| s.truth.pos_ned_m[2] - m[2]));
        let n = self.s.len().max(1) as f64;
        let mut me = [0.0; 2];
        for s in self.s {
            for k in 0..2 {
                me[k] += (s.est_pos_ned_m[k] - s.truth.pos_ned_m[k]) / n;
            }
        }
        let nav = rms(self
            .s
            .iter()
            .map(|s| (s.est_pos_ned_m[0] - s.truth.pos_ned_m[0] - me[0]).hypot(s.est_pos_ned_m[1] - s.truth.pos_ned_m[1] - me[1])));
        let ctrl = |s: &Sample| {
            let r = s.ref_pos_ned_m.unwrap_or(setpoint_ned_m);
            [0, 1, 2].map(|k| s.est_pos_ned_m[k] - r[k])
        };
        let nav_e = |s: &Sample| [0, 1, 2].map(|k| s.est_pos_ned_m[k] - s.truth.pos_ned_m[k]);
        let nees = |s: &Sample, k: usize| (nav_e(s)[k] / s.est_pos_std_m[k]).powi(2);
        HoverFigures {
            ctrl_rms_h_m: rms(self.s.iter().map(|s| ctrl(s)[0].hypot(ctrl(s)[1]))),
            ctrl_rms_v_m: rms(self.s.iter().map(|s| ctrl(s)[2])),
            nav_rms_h_m: rms(self.s.iter().map(|s| nav_e(s)[0].hypot(nav_e(s)[1]))),
            nav_rms_v_m: rms(self.s.iter().map(|s| nav_e(s)[2])),
            nees_h: self.s.iter().map(|s| nees(s, 0) + nees(s, 1)).sum::<f64>() / n,
            nees_v: self.s.iter().map(|s| nees(s, 2)).sum::<f64>() / n,
            rms_h_m: rms_h,
            rms_v_m: rms_v,
            rms_n_m: rms(self.s.iter().map(|s| s.truth.pos_ned_m[0] - m[0])),
            rms_e_m: rms(self.s.iter().map(|s| s.truth.pos_ned_m[1] - m[1])),
            nav_err_rms_h_m: nav,
            mean_offset_m: [m[0] - setpoint_ned_m[0], m[1] - setpoint_ned_m[1], m[2] - setpoint_ned_m[2]],
            att_rms_rad: self.att_rms_rad(),
            att_ctrl_rms_rad: rms(self.s.iter().map(|s| uq(s.est_q_eb).angle_to(&uq(s.q_ref)))),
            att_nav_rms_rad: rms(self.s.iter().map(|s| uq(s.truth.q_eb).angle_to(&uq(s.est_q_eb)))),
        }
    }

    pub fn path_figures(&self) -> PathFigures {
        let mut xt = Vec::with_capacity(self.s.len());
        let mut d3 = Vec::with_capacity(self.s.len());
        let mut dz = Vec::with_capacity(self.s.len());
        let mut sp: f64 = 0.0;
        for s in self.s {
            let Some(r) = s.ref_pos_ned_m else { continue };
            let e = Vector3::from(s.truth.pos_ned_m) - Vector3::from(r);
            let v = Vector3::new(s.ref_vel_ned_m_s[0], s.ref_vel_ned_m_s[1], 0.0);
            let x = if v.norm() > 0.5 {
                let t = v.normalize();
                // signed: positive to the right of the track
                t.x * e.y - t.y * e.x
            } else {
                e.xy().norm()
            };
            xt.push(x);
            d3.push(e.norm());
            dz.push(e.z);
            let vt = Vector3::from(s.truth.vel_ned_m_s).xy().norm();
            sp = sp.max((vt - v.norm()).abs());
        }
        let n = xt.len().max(1) as f64;
        let mean = xt.iter().sum::<f64>() / n;
        PathFigures {
            xtrack_rms_m: rms(xt.iter().map(|x| x - mean)),
            xtrack_mean_m: mean,
            path_rms_m: rms(d3.into_iter()),
            speed_err_max_m_s: sp,
            alt_rms_m: rms(dz.into_iter()),
            att_rms_rad: self.att_rms_rad(),
        }
    }

    /// Largest change of any servo command between consecutive samples.
    pub fn max_cmd_step(&self) -> f64 {
        self.s
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0].cmd.as_array(), w[1].cmd.as_array());
                (0..4).map(|k| (a[k] - b[k]).abs() as f64).fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    }

    /// (min, max) of the true Euler angle `k` (0 roll, 1 pitch, 2 yaw).
    pub fn euler_range(&self, k: usize) -> (f64, f64) {
        self.s.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            let (r, p, y) = uq(s.truth.q_eb).euler_angles();
            let v = [r, p, y][k];
            (lo.min(v), hi.max(v))
        })
    }

    /// (min, max) of the true height above home [m].
    pub fn height_range(&self) -> (f64, f64) {
        self.s.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(-s.truth.pos_ned_m[2]), hi.max(-s.truth.pos_ned_m[2]))
        })
    }

    /// Largest angle between body z axis and NED down (0 upright, π inverted).
    pub fn max_tilt_rad(&self) -> f64 {
        self.s
            .iter()
            .map(|s| (uq(s.truth.q_eb) * Vector3::z()).z.clamp(-1.0, 1.0).acos())
            .fold(0.0, f64::max)
    }

    /// True horizontal speed statistics (mean, min, max) [m/s].
    pub fn speed_stats(&self) -> (f64, f64, f64) {
        let v: Vec<f64> = self
            .s
            .iter()
            .map(|s| s.truth.vel_ned_m_s[0].hypot(s.truth.vel_ned_m_s[1]))
            .collect();
        let n = v.len().max(1) as f64;
        (
            v.iter().sum::<f64>() / n,
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(0.0, f64::max),
        )
    }
}
