//! Trim points against the thesis and NOTES §1: hover collective, inverted mirror, tilt-angle law
//! (eqs. 5.16–5.18), translational lift in forward flight.

use akro_params::HeliParams;
use sim_plant::trim::{hover_trim, level_flight_trim, TrimError};

#[test]
fn hover_trim_collective_and_inverted_mirror() {
    let p = HeliParams::akroheli();
    let up = hover_trim(&p, false).unwrap();
    let inv = hover_trim(&p, true).unwrap();
    println!("hover δcol {:.4} (θ0 {:.4} rad), inverted δcol {:.4}, T {:.2} / {:.2} N", up.d_col, up.d_col * p.rotor.k_col_rad, inv.d_col, up.thrust_n, inv.thrust_n);
    assert!((0.30..=0.40).contains(&up.d_col));
    // NOTES §1: θ0 = 0.0578 rad.
    assert!((up.d_col * p.rotor.k_col_rad - 0.0578).abs() < 0.0005);
    assert!(inv.d_col < 0.0 && inv.thrust_n < 0.0);
    assert!((inv.d_col / -up.d_col - 1.0).abs() < 0.10);
    assert!((inv.thrust_n / -up.thrust_n - 1.0).abs() < 0.10);
    assert!(up.tilt_rad.abs() < 1e-9 && inv.tilt_rad.abs() < 1e-9);
    // Weight carried: m·g within 1e-6.
    assert!((up.thrust_n - p.body.mass_kg * akro_params::G_M_S2).abs() < 1e-6);
}

#[test]
fn level_flight_tilt_follows_identified_law() {
    let p = HeliParams::akroheli();
    let t = &p.tilt;
    let cases = [
        ("forward", [1.0, 0.0], (t.c1_fwd, t.c2_fwd)),
        ("backward", [-1.0, 0.0], (t.c1_bwd, t.c2_bwd)),
        ("right", [0.0, 1.0], (t.c1_swd, t.c2_swd)),
        ("left", [0.0, -1.0], (t.c1_swd, t.c2_swd)),
    ];
    for inverted in [false, true] {
        for (name, dir, c) in cases {
            for v in [5.0, 10.0, 15.0] {
                let trim = level_flight_trim(&p, v, dir, inverted).unwrap();
                let law = -(c.0 * v + c.1 * v * v);
                println!("{name:8} inv={inverted} {v:4} m/s: tilt {:.4} rad (law {law:.4}), δcol {:.4}", trim.tilt_rad, trim.d_col);
                assert!((trim.tilt_rad - law).abs() < (0.10 * law).max(0.01), "{name} {v}: {} vs {law}", trim.tilt_rad);
            }
        }
    }
}

#[test]
fn forward_flight_collective_shows_translational_lift() {
    let p = HeliParams::akroheli();
    let hover = hover_trim(&p, false).unwrap();
    // NOTES §1 quotes δcol ≈ 0.27 (5 m/s), 0.21 (10), 0.19 (15), computed with T = m·g and the
    // disc edge-on to the flow. Eq. 4.59 with the body-axis wB of the trimmed (nose-down) plant
    // adds the propulsive inflow V·sin α and T = m·g/cos α, which the NOTES figures omit, so the
    // plant needs more: 0.278, 0.259, 0.333 (the usual power bucket). Checked here: translational
    // lift at 5 and 10 m/s (below hover), the bucket (15 m/s above 10 m/s) and the values.
    let d: Vec<f64> = [5.0, 10.0, 15.0].iter().map(|&v| level_flight_trim(&p, v, [1.0, 0.0], false).unwrap().d_col).collect();
    println!("forward δcol: 5 m/s {:.4}, 10 m/s {:.4}, 15 m/s {:.4} (hover {:.4})", d[0], d[1], d[2], hover.d_col);
    assert!(d[0] < hover.d_col && d[1] < d[0] && d[2] > d[1]);
    for (got, want) in d.iter().zip([0.278, 0.259, 0.333]) {
        assert!((got - want).abs() < 0.002, "{got} vs {want}");
    }
    // The trim satisfies eq. 4.59 with wB = −V·sin α and the Glauert inflow (eq. 4.64).
    let t = level_flight_trim(&p, 10.0, [1.0, 0.0], false).unwrap();
    let rho = t.rho_kg_m3;
    let r = &p.rotor;
    let k = 0.5 * rho * r.chord_m * r.a0_per_rad * r.blades * r.omega_rad_s * r.radius_m * r.radius_m;
    let (vh, wb) = (10.0 * t.tilt_rad.cos(), -10.0 * t.tilt_rad.sin());
    let bet = k * (r.omega_rad_s * r.radius_m * t.d_col * r.k_col_rad / 3.0 - (t.inflow_m_s - wb) / 2.0);
    let mom = 2.0 * rho * r.disc_area_m2 * t.inflow_m_s * (vh * vh + t.inflow_m_s * t.inflow_m_s).sqrt();
    let weight = p.body.mass_kg * akro_params::G_M_S2;
    assert!((bet - t.thrust_n).abs() < 1e-6 && (mom - t.thrust_n).abs() < 1e-6);
    assert!((t.thrust_n * t.tilt_rad.cos() - weight).abs() < 1e-6);
}

#[test]
fn bad_trim_requests_are_typed_errors() {
    let p = HeliParams::akroheli();
    assert!(matches!(level_flight_trim(&p, f64::NAN, [1.0, 0.0], false), Err(TrimError::BadRequest(_))));
    assert!(matches!(level_flight_trim(&p, 5.0, [1.0, 1.0], false), Err(TrimError::BadRequest(_))));
    assert!(matches!(level_flight_trim(&p, -1.0, [1.0, 0.0], false), Err(TrimError::BadRequest(_))));
}
