//! Consistency: normalised estimation error squared of position, velocity and attitude over
//! 50 Monte Carlo seeds (hover with sway, the plant's SensorSuite), against the two-sided 95 %
//! chi-square bounds of the seed average.
use super::common;
use common::*;
use akro_nav::state::{ATT, POS, VEL};
use nalgebra::{SMatrix, SVector};

const SEEDS: u64 = 50;
const CHECK_TIMES_S: [f64; 6] = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0];

#[test]
fn average_nees_lies_within_the_chi_square_bounds() {
    // nees[time][group]: groups pos(3), vel(3), att(3), all(9)
    let mut sum = [[0.0f64; 4]; CHECK_TIMES_S.len()];
    for seed in 0..SEEDS {
        let segs = vec![Seg::Sway { dur_s: 70.0, rate_amp_rad_s: 0.1, accel_amp_m_s2: 0.5 }];
        let mut run = Run::new(segs, hover_at(20.0, 0.3 * seed as f64), 50.0, 1000 + seed);
        let mut k = 0;
        while k < CHECK_TIMES_S.len() {
            let (tick, _, sol) = run.step(&mut |_, _| {});
            if tick.truth.time_us != (CHECK_TIMES_S[k] * 1e6) as u64 {
                continue;
            }
            let e = error(&sol, &tick.truth);
            // Error convention of the filter: δx = truth − estimate.
            let mut dx = SVector::<f64, 9>::zeros();
            for i in 0..3 {
                dx[i] = -e.pos[i];
                dx[3 + i] = -e.vel[i];
                dx[6 + i] = e.att[i];
            }
            let p = run.ekf.covariance();
            let mut p9 = SMatrix::<f64, 9, 9>::zeros();
            let idx = [POS, POS + 1, POS + 2, VEL, VEL + 1, VEL + 2, ATT, ATT + 1, ATT + 2];
            for (a, &i) in idx.iter().enumerate() {
                for (b, &j) in idx.iter().enumerate() {
                    p9[(a, b)] = p[(i, j)];
                }
            }
            for g in 0..3 {
                let pg = p9.fixed_view::<3, 3>(3 * g, 3 * g).into_owned();
                let dg = dx.fixed_rows::<3>(3 * g).into_owned();
                sum[k][g] += (dg.transpose() * pg.try_inverse().unwrap() * dg)[0];
            }
            sum[k][3] += (dx.transpose() * p9.try_inverse().unwrap() * dx)[0];
            k += 1;
        }
    }
    let n = SEEDS as f64;
    let bounds = |dim: f64| (chi2_quantile(n * dim, -1.959964) / n, chi2_quantile(n * dim, 1.959964) / n);
    let (lo3, hi3) = bounds(3.0);
    let (lo9, hi9) = bounds(9.0);
    println!("95 % bounds of the {SEEDS}-seed average: dim 3 [{lo3:.2}, {hi3:.2}], dim 9 [{lo9:.2}, {hi9:.2}]");
    let mut inside = 0;
    let mut total = 0;
    for (k, t) in CHECK_TIMES_S.iter().enumerate() {
        let a = sum[k].map(|s| s / n);
        println!("t {t:>4.0} s: NEES pos {:.2}  vel {:.2}  att {:.2}  all-9 {:.2}", a[0], a[1], a[2], a[3]);
        for (g, v) in a.iter().enumerate() {
            let (lo, hi) = if g == 3 { (lo9, hi9) } else { (lo3, hi3) };
            total += 1;
            if *v >= lo && *v <= hi {
                inside += 1;
            }
            // Gross inconsistency (a factor 2 either way) fails outright.
            let dim = if g == 3 { 9.0 } else { 3.0 };
            assert!(*v > 0.5 * dim && *v < 2.0 * dim, "t {t}: group {g} average NEES {v}");
        }
    }
    println!("{inside}/{total} averages inside the 95 % bounds");
    // 95 % bounds: by chance alone ~1 in 20 falls outside; demand at least 90 %.
    assert!(inside as f64 >= 0.9 * total as f64, "{inside}/{total} inside the bounds");
}
