//! Robustness runs: the airframe's dynamics perturbed by seeded random factors.

use akro_params::HeliParams;

/// splitmix64: a seeded, dependency-free generator for the parameter draws.
fn splitmix(x: &mut u64) -> f64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The airframe's dynamics perturbed by independent factors in [0.8, 1.2], drawn per run:
/// mass and inertias; rotor lift slope, collective gain and thrust lag; the roll and pitch
/// rotor–fuselage blocks (Lp, Lβ1s, Aβ1s) resp. (Mq, Mβ1c, Bβ1c) with ONE factor each (a ±20 %
/// change of the modes' time scale), their input gains and gain-scheduling slopes; the yaw
/// model's dynamics (A) and input gain (b) with one factor each; the heave model and the drag
/// (tilt) coefficients.
/// Why blocks: the flapping mode's damping Lp + Aβ1s = −7.67 1/s and its frequency
/// ω² = Lβ1s + Lp·Aβ1s = 1753 1/s² are small differences of large identified numbers (NOTES §1):
/// moving Lp or Aβ1s alone by 20 % makes the bare rotor unstable, Lβ1s alone −20 % moves the
/// 42 rad/s resonance to 31 rad/s — a different rotor, not a parameter error. The same holds for
/// the yaw stabiliser's internal matrix entries. Returns the parameters and the number of
/// independent factors.
pub fn perturbed_params(seed: u64) -> (HeliParams, usize) {
    perturbed_params_masked(seed, u64::MAX)
}

/// As [`perturbed_params`], applying only the groups whose bit is set in `mask` (diagnosis).
pub fn perturbed_params_masked(seed: u64, mask: u64) -> (HeliParams, usize) {
    let mut p = HeliParams::akroheli();
    let mut x = seed.wrapping_mul(7919).wrapping_add(17);
    let groups: &[&[(&str, &str)]] = &[
        &[("body", "mass_kg")],
        &[("body", "ixx_kg_m2")],
        &[("body", "iyy_kg_m2")],
        &[("body", "izz_kg_m2")],
        &[("rotor", "a0_per_rad")],
        &[("rotor", "k_col_rad")],
        &[("rotor", "thrust_lag_s")],
        &[("roll", "lp"), ("roll", "l_beta1s"), ("roll", "a_beta1s")],
        &[("roll", "a_dlat_star")],
        &[("roll", "k_up")],
        &[("roll", "k_vp")],
        &[("pitch", "mq"), ("pitch", "m_beta1c"), ("pitch", "b_beta1c")],
        &[("pitch", "b_dlon_star")],
        &[("pitch", "k_uq")],
        &[("pitch", "k_vq")],
        &[
            ("yaw", "a11"),
            ("yaw", "a12"),
            ("yaw", "a13"),
            ("yaw", "a21"),
            ("yaw", "a22"),
            ("yaw", "a23"),
            ("yaw", "a31"),
            ("yaw", "a32"),
            ("yaw", "a33"),
        ],
        &[("yaw", "b1"), ("yaw", "b2"), ("yaw", "b3")],
        &[("heave", "zw")],
        &[("heave", "zaz")],
        &[("heave", "zdcol")],
        &[("tilt", "c1_fwd")],
        &[("tilt", "c2_fwd")],
        &[("tilt", "c1_bwd")],
        &[("tilt", "c2_bwd")],
        &[("tilt", "c1_swd")],
        &[("tilt", "c2_swd")],
    ];
    let nominal = HeliParams::akroheli();
    let value = |sec: &str, key: &str| {
        nominal
            .values()
            .into_iter()
            .find(|(s, k, _)| *s == sec && *k == key)
            .map(|v| v.2)
            .unwrap()
    };
    for (i, g) in groups.iter().enumerate() {
        let f = 0.8 + 0.4 * splitmix(&mut x);
        if mask & (1 << i) == 0 {
            continue;
        }
        for (sec, key) in g.iter() {
            p.set(sec, key, value(sec, key) * f).unwrap_or_else(|e| panic!("{sec}.{key}: {e}"));
        }
    }
    (p, groups.len())
}
