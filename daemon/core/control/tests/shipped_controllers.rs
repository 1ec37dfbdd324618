//! The shipped controller files against the Rust design plants: stability of the sampled closed
//! loops over the LPV envelope and the tool's step-response prediction.

use akro_control::closed_loop::{closed_loop_spectral_radius, overshoot_pct, rise_time_s, step_response};
use akro_control::plants::{self, design_plant, PlantKind};
use akro_control::{ControllerSet, DiscreteSs, LOOP_NAMES};
use akro_params::HeliParams;

fn sets() -> Vec<ControllerSet> {
    [50, 100, 200].iter().map(|&r| ControllerSet::shipped(r).unwrap()).collect()
}

#[test]
fn shipped_files_load_with_wired_signals() {
    for set in sets() {
        for name in LOOP_NAMES {
            let l = set.get(name).unwrap();
            assert_eq!(l.rate_hz, set.rate_hz);
            assert_eq!(l.ss.n_inputs(), l.inputs.len());
            assert_eq!(l.ss.n_outputs(), 1);
            assert!(l.ss.order() <= l.order_full, "{name}: reduced order above full order");
            assert!(l.gamma > 0.5 && l.gamma < 1.5, "{name}: γ = {}", l.gamma);
            assert!(l.inputs.iter().all(|s| s.starts_with("e_")), "{name}: inputs are errors");
        }
        let roll = set.get("roll").unwrap();
        assert_eq!(roll.inputs, ["e_phi_rad", "e_p_rad_s"]);
        assert_eq!(roll.outputs, ["d_lat"]);
        assert_eq!(roll.frame, "B");
        assert_eq!(set.get("heave").unwrap().outputs, ["d_col"]);
        assert_eq!(set.get("vel_1x").unwrap().outputs, ["d_theta_rad"]);
        assert_eq!(set.get("pos_3x").unwrap().frame, "X");
    }
}

#[test]
fn rust_plants_equal_the_tools_design_plants() {
    // One source of truth: the tool read the same params/akroheli.toml.
    let p = HeliParams::akroheli();
    for set in sets() {
        for l in set.iter() {
            let g = design_plant(l.design_plant.kind, &p, 0.0, 0.0);
            for (x, y) in [(&g.a, &l.design_plant.a), (&g.b, &l.design_plant.b), (&g.c, &l.design_plant.c)] {
                assert!((x - y).amax() < 1e-12, "{}: plant differs from the file (stale?)", l.name);
            }
        }
    }
}

/// The controller with the gain-scheduling law applied to its output (eqs. 7.54, 7.55).
fn scheduled(ss: &DiscreteSs, factor: f64) -> DiscreteSs {
    DiscreteSs::new(ss.a().clone(), ss.b().clone(), ss.c() / factor, ss.d() / factor).unwrap()
}

#[test]
fn closed_loops_are_stable_over_the_lpv_envelope() {
    let p = HeliParams::akroheli();
    for set in sets() {
        let dt = 1.0 / set.rate_hz;
        for l in set.iter() {
            for speed in [0.0, 10.0, 20.0, 35.0] {
                for (u, v) in [(speed, 0.0), (0.0, speed), (speed * 0.7, speed * 0.7)] {
                    let g = design_plant(l.design_plant.kind, &p, u, v).zoh(dt);
                    let factor = match l.design_plant.kind {
                        PlantKind::Roll => plants::roll_input_gain_factor(&p, u, v),
                        PlantKind::Pitch => plants::pitch_input_gain_factor(&p, u, v),
                        _ => 1.0,
                    };
                    let rho = closed_loop_spectral_radius(&g, &scheduled(&l.ss, factor));
                    assert!(rho < 1.0, "{} at {} Hz, u={u} v={v}: spectral radius {rho}", l.name, set.rate_hz);
                }
            }
        }
    }
}

#[test]
fn unscheduled_attitude_loops_survive_the_envelope_too() {
    // Without the schedule the loop gain grows by 1 + k|u| (≤ 2.75 at 35 m/s); the gain margins
    // (> 20 dB roll/pitch) keep the loops stable even then.
    let p = HeliParams::akroheli();
    let set = ControllerSet::shipped(50).unwrap();
    for name in ["roll", "pitch"] {
        let l = set.get(name).unwrap();
        assert!(l.margins.gain_margin_db > 20.0, "{name}: {:?}", l.margins);
        let g = design_plant(l.design_plant.kind, &p, 35.0, 35.0).zoh(0.02);
        assert!(closed_loop_spectral_radius(&g, &l.ss) < 1.0);
    }
}

#[test]
fn step_response_matches_the_tools_prediction() {
    let p = HeliParams::akroheli();
    for set in sets() {
        let dt = 1.0 / set.rate_hz;
        for l in set.iter() {
            let g = design_plant(l.design_plant.kind, &p, 0.0, 0.0).zoh(dt);
            let mut ss = l.ss.clone();
            let y = step_response(&g, &mut ss, l.step.n_sim).unwrap();
            let rise = rise_time_s(&y, l.step.y_final, dt);
            let over = overshoot_pct(&y, l.step.y_final);
            let ctx = format!("{} at {} Hz", l.name, set.rate_hz);
            assert!((rise - l.step.rise_time_s).abs() <= 0.01 * l.step.rise_time_s, "{ctx}: rise {rise} vs {}", l.step.rise_time_s);
            // 1 % of the overshoot, or 0.01 points when it is (nearly) zero
            assert!((over - l.step.overshoot_pct).abs() <= (0.01 * l.step.overshoot_pct).max(0.01), "{ctx}: overshoot {over} vs {}", l.step.overshoot_pct);
            for (i, want) in l.step.samples.iter().enumerate() {
                let got = y[i * l.step.stride];
                assert!((got - want).abs() <= 1e-6 * (1.0 + want.abs()), "{ctx}: sample {i}: {got} vs {want}");
            }
            // near the reference at the end of the window (the attitude loops keep a slow
            // few-per-cent tail from the quasi-integrating low-frequency weights)
            assert!((y[y.len() - 1] - l.step.y_final).abs() < 0.1, "{ctx}: not settled");
        }
    }
}

#[test]
fn rise_times_follow_the_loop_bandwidths() {
    // Cascade sanity: attitude (≈1 s) faster than velocity (≈2.3 s) faster than position (≥3 s).
    let set = ControllerSet::shipped(50).unwrap();
    let rise = |n: &str| set.get(n).unwrap().step.rise_time_s;
    for a in ["roll", "pitch", "yaw"] {
        assert!(rise(a) < 1.5, "{a}: {}", rise(a));
        assert!(rise(a) < rise("vel_1x") && rise(a) < rise("vel_2x"));
    }
    for v in ["vel_1x", "vel_2x"] {
        assert!(rise(v) < rise("pos_1x") && rise(v) < rise("pos_2x"));
    }
}
