//! Golden tests against the thesis figures: acceleration of Fig. 6.6, 40° curve of Fig. 6.5,
//! pirouette rates of Fig. 6.4.

use super::common;
use akro_traj::builder::Builder;
use akro_traj::segments::{accel, curve, straight};
use akro_traj::*;
use common::*;
use nalgebra::Vector3;

fn flying_builder<'a>(p: &'a akro_params::HeliParams, env: &'a Envelope, u: f64) -> Builder<'a> {
    let mut b = Builder::new(p, env, Vector3::new(0.0, 0.0, -20.0), 0.0, MoveKind::Straight);
    b.samples[0].vel = Vector3::new(u, 0.0, 0.0);
    b.samples[0].u_x = u;
    // Re-create the start sample with the steady attitude of that speed.
    b.restart_inverted(false);
    b
}

#[test]
fn fig_6_6_acceleration_0_to_10_in_5_s() {
    let p = params();
    let env = Envelope::default();
    let mut b = flying_builder(&p, &env, 0.0);
    b.hold_samples(50);
    let d = accel::change_speed(&mut b, 10.0, 5.0, MoveKind::Accelerate);
    b.hold_samples(100);
    assert!((d - 25.0).abs() < 1e-9, "distance {d}");
    let s = b.samples.clone();
    let pitch_x = s.iter().map(|x| x.q_xe.euler_angles().1).fold(0.0, f64::min);
    let pitch_b = s.iter().map(|x| x.q_eb.euler_angles().1).fold(0.0, f64::min);
    let end = s.last().unwrap();
    println!("Fig 6.6: peak pitch of X {pitch_x:.3} rad, of the body {pitch_b:.3} rad, final body pitch {:.3}", end.q_eb.euler_angles().1);
    // eq. 6.21 at the peak acceleration 1.875·10/5 = 3.75 m/s²: −atan(3.75/g) = −0.365 rad.
    assert!((pitch_x + (3.75f64 / 9.80665).atan()).abs() < 1e-3);
    // Thesis: peak pitch ≈ −0.3 rad (figure axis −0.3 … −0.4).
    assert!(pitch_b < -0.3 && pitch_b > -0.42, "{pitch_b}");
    // Steady 10 m/s: tilt −0.075 rad (app. B.3).
    assert!((end.q_eb.euler_angles().1 + 0.075).abs() < 1e-9);
    let nodes = b.finish();
    let lon: Vec<f64> = nodes.iter().map(|n| n.u_nom[1]).collect();
    let col: Vec<f64> = nodes.iter().map(|n| n.u_nom[2]).collect();
    let lon_range = (lon.iter().cloned().fold(f64::MAX, f64::min), lon.iter().cloned().fold(f64::MIN, f64::max));
    println!("Fig 6.6: δlon {lon_range:?}, δcol hover {:.3} → 10 m/s {:.3}", col[0], col.last().unwrap());
    // Thesis Fig. 6.6: δlon within ±0.1, first negative (nose down) then positive.
    assert!(lon_range.0 > -0.1 && lon_range.1 < 0.1 && lon_range.0 < -0.02 && lon_range.1 > 0.02);
    let first_neg = lon.iter().position(|&x| x < -0.02).unwrap();
    let first_pos = lon.iter().position(|&x| x > 0.02).unwrap();
    assert!(first_neg < first_pos);
    // Translational lift: less collective at 10 m/s than in hover (Fig. 6.6: 0.25 → 0.15).
    assert!(col.last().unwrap() < &(col[0] - 0.05));
}

#[test]
fn fig_6_5_curve_left_at_40_deg_bank() {
    let p = params();
    let env = Envelope::default();
    let u = 20.0;
    let mut b = flying_builder(&p, &env, u);
    b.hold_samples(10);
    curve::curve(&mut b, -std::f64::consts::PI, 40f64.to_radians());
    b.hold_samples(10);
    let s = b.samples.clone();
    let bank = s.iter().map(|x| x.q_xe.euler_angles().0).fold(0.0, f64::min);
    let end = s.last().unwrap();
    let (_, _, yaw_end) = end.q_xe.euler_angles();
    // X-frame rates: p_X = dΦ/dt and r_X = χ̇ = g tan Φ / u (eq. 6.17).
    let mut p_x: f64 = 0.0;
    let mut r_x: f64 = 0.0;
    for w in s.windows(2) {
        let d = (w[0].q_xe.inverse() * w[1].q_xe).scaled_axis() / DT_SAMPLE_S;
        p_x = p_x.max(d.x.abs());
        r_x = r_x.max(Vector3::new(0.0, 0.0, 1.0).dot(&(w[0].q_xe * d)).abs());
    }
    println!("Fig 6.5: bank {bank:.3} rad, track change to {yaw_end:.4}, peak p_X {p_x:.3}, peak r_X {r_x:.3} rad/s, duration {:.1} s", end.t);
    assert!((bank + 40f64.to_radians()).abs() < 2e-3, "{bank}");
    assert!((yaw_end.abs() - std::f64::consts::PI).abs() < 1e-6, "{yaw_end}");
    let r_expected = 9.80665 * 40f64.to_radians().tan() / u;
    assert!((r_x - r_expected).abs() < 0.01, "{r_x} vs {r_expected}");
    // Fig. 6.5 shows rates within ±0.4 rad/s.
    assert!(p_x <= env.bank_rate_rad_s + 1e-3 && r_x < 0.45);
    // Roll-out ends level on the new track: velocity reversed.
    assert!((end.vel.x + u).abs() < 1e-6 && end.vel.y.abs() < 1e-6);
}

#[test]
fn fig_6_4_pirouette_rates_at_8_m_s() {
    let p = params();
    let env = Envelope::default();
    let mut b = flying_builder(&p, &env, 8.0);
    b.hold_samples(20);
    straight::pirouette(&mut b, 1.0, 0.8, 0.8);
    b.hold_samples(20);
    let rates = b.samples_with_rates();
    let pk = |i: usize| rates.iter().map(|x| x.1[i]).fold((f64::MAX, f64::MIN), |a, v| (a.0.min(v), a.1.max(v)));
    let (pp, qq, rr) = (pk(0), pk(1), pk(2));
    println!("Fig 6.4: p {pp:.3?} q {qq:.3?} r {rr:.3?} rad/s");
    // Thesis Fig. 6.4: r rises to ≈0.8 rad/s, p and q oscillate within ≈ ±0.1 / −0.2…0.1.
    assert!((rr.1 - 0.8).abs() < 0.02 && rr.0 > -0.01);
    assert!(pp.0 > -0.25 && pp.1 < 0.25 && pp.1 > 0.02);
    assert!(qq.0 > -0.25 && qq.1 < 0.25 && qq.0 < -0.02);
    // The heading turned by exactly one full turn: final β = initial β − 2π.
    let end = rates.last().unwrap().0;
    assert!((end.alpha_bx[1] + std::f64::consts::TAU).abs() < 1e-9);
}
