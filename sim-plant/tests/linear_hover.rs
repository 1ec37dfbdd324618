//! The numerical linearisation of the NONLINEAR plant about hover reproduces the NOTES §1 table
//! (eigenvalues, peak frequencies and DC gains of the identified models, within 5 %).

use akro_params::HeliParams;
use nalgebra::Complex;
use sim_plant::linear::{linearise, Linearisation};
use sim_plant::trim::hover_trim;

fn lin(inverted: bool) -> Linearisation {
    let p = HeliParams::akroheli();
    linearise(&p, &hover_trim(&p, inverted).unwrap())
}

fn assert_has_eigenvalue(l: &Linearisation, want: Complex<f64>) {
    let eig = l.eigenvalues();
    let best = eig.iter().map(|e| (e - want).norm() / want.norm()).fold(f64::INFINITY, f64::min);
    println!("eigenvalue {want}: closest relative distance {best:.4}");
    assert!(best < 0.05, "no eigenvalue within 5 % of {want}: {eig:?}");
}

fn within(got: f64, want: f64, rel: f64) {
    assert!((got / want - 1.0).abs() < rel, "{got} vs {want}");
}

#[test]
fn roll_pitch_yaw_heave_eigenvalues() {
    for inverted in [false, true] {
        let l = lin(inverted);
        assert_has_eigenvalue(&l, Complex::new(-3.835, 41.69));
        assert_has_eigenvalue(&l, Complex::new(-3.156, 13.83));
        assert_has_eigenvalue(&l, Complex::new(-5.470, 7.674));
        assert_has_eigenvalue(&l, Complex::new(-9.720, 0.0));
        assert_has_eigenvalue(&l, Complex::new(-2.525, 0.0));
        assert_has_eigenvalue(&l, Complex::new(-32.455, 0.0));
    }
}

#[test]
fn peak_frequencies_and_dc_gains() {
    let l = lin(false);
    let (p, q, r, vd) = (l.state("p").unwrap(), l.state("q").unwrap(), l.state("r").unwrap(), l.state("vel_d").unwrap());
    let (lat, lon, col, yaw) = (l.input("d_lat").unwrap(), l.input("d_lon").unwrap(), l.input("d_col").unwrap(), l.input("d_yaw").unwrap());
    let (w_roll, _) = l.peak(p, lat, 3.0, 200.0);
    let (w_pitch, _) = l.peak(q, lon, 3.0, 200.0);
    let (w_yaw, _) = l.peak(r, yaw, 1.0, 100.0);
    println!("peaks: roll {w_roll:.2}, pitch {w_pitch:.2}, yaw {w_yaw:.2} rad/s");
    within(w_roll, 41.4, 0.05);
    within(w_pitch, 13.5, 0.05);
    within(w_yaw, 7.5, 0.05);
    // DC gains, evaluated at 1e-4 rad/s (A has integrators: position, attitude).
    let dc = |y, u| l.frequency_response(y, u, 1e-4);
    let (g_roll, g_pitch, g_yaw, g_heave) = (dc(p, lat), dc(q, lon), dc(r, yaw), dc(vd, col));
    println!("DC: roll {g_roll:.4}, pitch {g_pitch:.4}, yaw {g_yaw:.4}, heave {g_heave:.3}");
    within(g_roll.re, 2.514, 0.05);
    within(g_pitch.re, 2.572, 0.05);
    // Positive δyaw yaws right (akro_frames::ActuatorCmd): positive DC gain.
    within(g_yaw.re, 6.838, 0.05);
    within(g_heave.re, -17.0, 0.05);
    for g in [g_roll, g_pitch, g_yaw, g_heave] {
        assert!(g.im.abs() < 1e-2 * g.re.abs());
    }
}

#[test]
fn vertical_damping_is_identified_value() {
    let p = HeliParams::akroheli();
    let l = lin(false);
    let (vd, t) = (l.state("vel_d").unwrap(), l.state("thrust").unwrap());
    // Quasi-static damping −∂T/∂w / m = τ·(∂Ṫ/∂w)/m: NOTES §1: 2.34 1/s (= −Zw/Zaz).
    let damping = l.a[(t, vd)] * p.rotor.thrust_lag_s / p.body.mass_kg;
    println!("vertical damping {damping:.4} 1/s");
    within(damping, 2.34, 0.10);
}

#[test]
fn forward_flight_linearisation_shows_velocity_dependent_input_gains() {
    let p = HeliParams::akroheli();
    let trim = sim_plant::trim::level_flight_trim(&p, 10.0, [1.0, 0.0], false).unwrap();
    let l = linearise(&p, &trim);
    let (b1s, b1c) = (l.state("beta1s").unwrap(), l.state("beta1c").unwrap());
    let u_b = 10.0 * trim.tilt_rad.cos();
    // Eq. 4.84/4.88: Aδlat = A*(1 + kup|u|), Bδlon = B*(1 + kuq|u|) at u = 10 m/s forward.
    let a_lat = p.roll.a_dlat_star * (1.0 + p.roll.k_up * u_b);
    let b_lon = p.pitch.b_dlon_star * (1.0 + p.pitch.k_uq * u_b);
    within(l.b[(b1s, l.input("d_lat").unwrap())], a_lat, 1e-4);
    within(l.b[(b1c, l.input("d_lon").unwrap())], b_lon, 1e-4);
    // Rotor dynamics are speed independent: the roll pair is unchanged.
    assert_has_eigenvalue(&l, Complex::new(-3.835, 41.69));
    // Forward speed stability from drag: ∂u̇/∂u < 0.
    let vn = l.state("vel_n").unwrap();
    assert!(l.a[(vn, vn)] < 0.0);
}
