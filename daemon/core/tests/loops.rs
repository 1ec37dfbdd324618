//! The shipped synthesised controllers wired into the core's loops, closed around the LPV models
//! of NOTES §1 (thesis eqs. 4.83, 4.87, 4.91, 4.92): step responses, gain scheduling, the heave
//! sign change, and refusal of miswired or mismatched controller files.

use akro_core::attitude::{AttitudeConfig, AttitudeController, AttitudeInput};
use akro_core::controllers::Loops;
use akro_core::geometry::axis_rotation;
use akro_core::heave::{HeaveController, HeaveRegime};
use akro_core::{ControllerSet, CoreConfig, CoreError, FlightCore};
use akro_params::HeliParams;
use nalgebra::{DMatrix, DVector, UnitQuaternion};

fn loops() -> Loops {
    Loops::from_set(&ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap(), 0.02).unwrap()
}

/// Continuous LTI ẋ = A x + B u integrated with RK4 (20 substeps per 20 ms tick), u held.
struct Lpv {
    a: DMatrix<f64>,
    b: DVector<f64>,
    x: DVector<f64>,
}

impl Lpv {
    fn step(&mut self, u: f64) {
        let h = 0.02 / 20.0;
        for _ in 0..20 {
            let f = |x: &DVector<f64>| &self.a * x + &self.b * u;
            let k1 = f(&self.x);
            let k2 = f(&(&self.x + &k1 * (h / 2.0)));
            let k3 = f(&(&self.x + &k2 * (h / 2.0)));
            let k4 = f(&(&self.x + &k3 * h));
            self.x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
    }
}

fn roll_plant(p: &HeliParams, u_b: f64) -> Lpv {
    let r = &p.roll;
    Lpv {
        a: DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, r.lp, r.l_beta1s, 0.0, -1.0, r.a_beta1s]),
        b: DVector::from_vec(vec![0.0, 0.0, r.a_dlat_star * (1.0 + r.k_up * u_b.abs())]),
        x: DVector::zeros(3),
    }
}

fn pitch_plant(p: &HeliParams) -> Lpv {
    let q = &p.pitch;
    Lpv {
        a: DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, q.mq, q.m_beta1c, 0.0, -1.0, q.b_beta1c]),
        b: DVector::from_vec(vec![0.0, 0.0, q.b_dlon_star]),
        x: DVector::zeros(3),
    }
}

/// Yaw: states [ψ, r, x1, x2] — the 3-state model of app. B.2.4 (r, x1, x2) plus the angle.
fn yaw_plant(p: &HeliParams) -> Lpv {
    let y = &p.yaw;
    Lpv {
        a: DMatrix::from_row_slice(
            4,
            4,
            &[
                0.0, 1.0, 0.0, 0.0, 0.0, y.a11, y.a12, y.a13, 0.0, y.a21, y.a22, y.a23, 0.0, y.a31, y.a32, y.a33,
            ],
        ),
        b: DVector::from_vec(vec![0.0, y.b1, y.b2, y.b3]),
        x: DVector::zeros(4),
    }
}

/// One attitude axis (`axis` 0 roll, 1 pitch, 2 yaw) stepping to `target` rad; returns the angle
/// history (plant at `u_b` m/s, scheduling at `sched_u_b`).
fn attitude_step(axis: usize, target: f64, u_b: f64, sched_u_b: f64, n: usize) -> Vec<f64> {
    let p = HeliParams::akroheli();
    let l = loops();
    let mut c = AttitudeController::new(AttitudeConfig::from_params(&p), l.roll, l.pitch, l.yaw).unwrap();
    let mut plant = match axis {
        0 => roll_plant(&p, u_b),
        1 => pitch_plant(&p),
        _ => yaw_plant(&p),
    };
    let q_ref = axis_rotation(axis, target);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let mut w = [0.0; 3];
        w[axis] = plant.x[1];
        let o = c.update(&AttitudeInput {
            q_ref,
            omega_ref_b_rad_s: [0.0; 3],
            q_eb_hat: axis_rotation(axis, plant.x[0]),
            omega_b_hat_rad_s: w,
            vel_ref_b_m_s: [sched_u_b, 0.0],
            u_nom: [0.0; 3],
        });
        plant.step(o.cmd[axis]);
        out.push(plant.x[0]);
    }
    out
}

fn rise_time_and_overshoot(y: &[f64], target: f64) -> (f64, f64) {
    let t10 = y.iter().position(|v| *v >= 0.1 * target).unwrap_or(y.len()) as f64 * 0.02;
    let t90 = y.iter().position(|v| *v >= 0.9 * target).unwrap_or(y.len()) as f64 * 0.02;
    let peak = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (t90 - t10, (peak / target - 1.0).max(0.0) * 100.0)
}

#[test]
fn attitude_steps_match_the_synthesis_prediction() {
    // The wiring (correction angles of eq. 7.46, rate errors, scheduling, servo clipping) closed
    // around the LPV models must reproduce the step response tools/synth predicts for each
    // controller against its design plant ([loops.*.step] of the controller file).
    let set = ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap();
    for (axis, name) in [(0, "roll"), (1, "pitch"), (2, "yaw")] {
        let pred = &set.get(name).unwrap().step;
        let target = 0.2;
        let y = attitude_step(axis, target, 0.0, 0.0, pred.n_sim);
        let (tr, os) = rise_time_and_overshoot(&y, target);
        let mut dev: f64 = 0.0;
        for (j, want) in pred.samples.iter().enumerate() {
            let k = j * pred.stride;
            let got = if k == 0 { 0.0 } else { y[k - 1] / target };
            dev = dev.max((got - want).abs());
        }
        println!(
            "{name}: rise {tr:.3} s (predicted {:.3}), overshoot {os:.2} % (predicted {:.2}), max deviation from the predicted response {dev:.4}",
            pred.rise_time_s, pred.overshoot_pct
        );
        assert!(dev < 0.01, "{name}: deviates {dev} from the synthesis prediction");
        assert!((tr - pred.rise_time_s).abs() <= 0.01 * pred.rise_time_s + 0.02, "{name}: rise {tr}");
    }
}

#[test]
fn gain_scheduling_keeps_the_roll_loop_at_speed() {
    // (eq. 7.56) with the synthesised controller: plant at 20 m/s, scheduling from 20 m/s,
    // reproduces the hover response; without scheduling the input gain is 2× and it differs.
    let hover = attitude_step(0, 0.2, 0.0, 0.0, 150);
    let fast = attitude_step(0, 0.2, 20.0, 20.0, 150);
    let unscheduled = attitude_step(0, 0.2, 20.0, 0.0, 150);
    let d = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    println!(
        "scheduled deviation {:.2e} rad, unscheduled {:.3} rad",
        d(&hover, &fast),
        d(&hover, &unscheduled)
    );
    assert!(d(&hover, &fast) < 1e-9);
    assert!(d(&hover, &unscheduled) > 0.005);
}

#[test]
fn heave_loop_on_the_identified_model_regular_and_inverted() {
    // Heave model (app. B.2.3): ẇ = a, ȧ = Zw·w + Zaz·a + Zδcol·δcol (DC −17 m/s per unit).
    let p = HeliParams::akroheli();
    for (regime, sign) in [(HeaveRegime::Regular, 1.0), (HeaveRegime::Inverted, -1.0)] {
        let mut h = HeaveController::new(loops().heave, 1.0).unwrap();
        let h_p = &p.heave;
        // inverted: the thrust (and so the collective's effect) points the other way
        let mut plant = Lpv {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, h_p.zw, h_p.zaz]),
            b: DVector::from_vec(vec![0.0, sign * h_p.zdcol]),
            x: DVector::zeros(2),
        };
        let mut w = Vec::new();
        for _ in 0..500 {
            let o = h.update(-1.0, plant.x[0], 0.0, regime, 0.0);
            plant.step(o.d_col);
            w.push(plant.x[0]);
        }
        let (tr, os) = rise_time_and_overshoot(&w.iter().map(|v| -v).collect::<Vec<_>>(), 1.0);
        println!(
            "heave {regime:?}: climb 1 m/s: rise {tr:.2} s overshoot {os:.1} %, after 10 s {:.4} m/s",
            w[499]
        );
        assert!((w[499] + 1.0).abs() < 0.02, "{regime:?}: {}", w[499]);
    }
}

#[test]
fn miswired_or_mismatched_controllers_are_refused() {
    let p = HeliParams::akroheli();
    let swapped = ControllerSet::SHIPPED_50HZ.replacen(
        r#"inputs = ["e_phi_rad", "e_p_rad_s"]"#,
        r#"inputs = ["e_p_rad_s", "e_phi_rad"]"#,
        1,
    );
    assert_ne!(swapped, ControllerSet::SHIPPED_50HZ, "fixture did not apply");
    if let Ok(set) = ControllerSet::from_toml_str(&swapped) {
        let e = FlightCore::new(CoreConfig::default(), &p, set)
            .err()
            .expect("miswired roll accepted");
        assert!(matches!(&e, CoreError::BadController { name, .. } if name == "roll"), "{e}");
    }
    // 100 Hz controllers in a 50 Hz core
    let set = ControllerSet::from_toml_str(ControllerSet::SHIPPED_100HZ).unwrap();
    let e = FlightCore::new(CoreConfig::default(), &p, set)
        .err()
        .expect("rate mismatch accepted");
    assert!(e.to_string().contains("Hz"), "{e}");
    // … but fine at 100 Hz
    let set = ControllerSet::from_toml_str(ControllerSet::SHIPPED_100HZ).unwrap();
    assert!(FlightCore::new(
        CoreConfig {
            dt_s: 0.01,
            ..CoreConfig::default()
        },
        &p,
        set
    )
    .is_ok());
}

#[test]
fn bad_config_is_refused_with_the_key() {
    let p = HeliParams::akroheli();
    let set = || ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap();
    for (cfg, key) in [
        (
            CoreConfig {
                dt_s: f64::NAN,
                ..CoreConfig::default()
            },
            "dt_s",
        ),
        (
            CoreConfig {
                dt_s: 0.0,
                ..CoreConfig::default()
            },
            "dt_s",
        ),
        (
            CoreConfig {
                home: akro_frames::GeoHome {
                    lat_deg: 91.0,
                    ..Default::default()
                },
                ..CoreConfig::default()
            },
            "home.lat_deg",
        ),
        (
            CoreConfig {
                limits: akro_core::LimitsConfig {
                    cruise_speed_m_s: f64::INFINITY,
                    ..Default::default()
                },
                ..CoreConfig::default()
            },
            "limits.cruise_speed_m_s",
        ),
    ] {
        match FlightCore::new(cfg, &p, set()) {
            Err(CoreError::BadConfig { key: k, .. }) => assert_eq!(k, key),
            other => panic!("{key}: {:?}", other.err()),
        }
    }
}

#[test]
fn core_on_the_ground_commands_nothing_and_reports_prearm() {
    let p = HeliParams::akroheli();
    let mut core = FlightCore::new(
        CoreConfig::default(),
        &p,
        ControllerSet::from_toml_str(ControllerSet::SHIPPED_50HZ).unwrap(),
    )
    .unwrap();
    let st = core.status();
    assert!(!st.armed);
    assert!(!st.prearm.all_ok());
    assert_eq!(st.prearm.first_failure().unwrap(), "sensors: no sensor data yet");
    let f = akro_frames::SensorFrame {
        time_us: 20_000,
        ..Default::default()
    };
    let c = core.step(&f);
    assert_eq!(c.as_array(), [0.0; 4]);
    let _ = UnitQuaternion::<f64>::identity();
}
