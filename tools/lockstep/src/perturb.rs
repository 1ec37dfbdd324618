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
    perturbed_params_spread(seed, 0.2, mask)
}

/// As [`perturbed_params_masked`] with factors in [1 − spread, 1 + spread] (`akro-verify
/// --plant-spread`). The factor is (1 − s) + 2s·u for the same uniform draw u of each group,
/// so at s = 0.2 (1 − 0.2 and 2·0.2 are exactly 0.8 and 0.4 in f64) the parameters are
/// [`perturbed_params`]'s bit for bit; spread 0 gives the nominal airframe.
pub fn perturbed_params_spread(seed: u64, spread: f64, mask: u64) -> (HeliParams, usize) {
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
        let f = (1.0 - spread) + 2.0 * spread * splitmix(&mut x);
        if mask & (1 << i) == 0 {
            continue;
        }
        for (sec, key) in g.iter() {
            p.set(sec, key, value(sec, key) * f).unwrap_or_else(|e| panic!("{sec}.{key}: {e}"));
        }
    }
    (p, groups.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_0_2_is_the_shipped_draw_bit_for_bit() {
        // The historical formula 0.8 + 0.4·u: the same bits as (1 − 0.2) + 2·0.2·u.
        assert_eq!(1.0 - 0.2, 0.8);
        assert_eq!(2.0 * 0.2, 0.4);
        for seed in [0u64, 7, 1234] {
            let (a, n) = perturbed_params(seed);
            let (b, _) = perturbed_params_spread(seed, 0.2, u64::MAX);
            assert_eq!(a.values(), b.values());
            // The first group (mass) against the historical formula itself.
            let mut x = seed.wrapping_mul(7919).wrapping_add(17);
            let f = 0.8 + 0.4 * splitmix(&mut x);
            let nominal = HeliParams::akroheli().body.mass_kg;
            assert_eq!(a.body.mass_kg, nominal * f);
            assert_eq!(n, 26);
        }
        let (nominal, _) = perturbed_params_spread(5, 0.0, u64::MAX);
        assert_eq!(nominal.values(), HeliParams::akroheli().values());
        let (wide, _) = perturbed_params_spread(5, 0.4, u64::MAX);
        let f = wide.body.mass_kg / HeliParams::akroheli().body.mass_kg;
        assert!((0.6..=1.4).contains(&f), "{f}");
    }
}
