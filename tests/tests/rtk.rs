//! Issue 15, RTK-class GPS (SIM_GPS_TYPE rtk_fixed): GIVEN the plant's receiver reporting RTK
//! fixed (fix type 6, σ 1.5 cm white + 1 cm slow, 5 Hz) and the EKF taking its GPS noise from
//! that fix type, WHEN the helicopter hovers 120 s at 10 m or flies a straight leg at 10 m/s,
//! THEN truth (from the plant) stays within centimetres; WHEN the receiver drops to RTK float
//! and then to a 3D fix mid-hover THEN the estimate does not step.

use akro_lockstep::{Sim, SimOptions};
use akro_params::GpsType;

fn rtk_sim(seed: u64) -> Sim {
    let mut o = SimOptions::new(seed);
    o.gps_type = GpsType::RtkFixed;
    Sim::with(o).unwrap()
}

#[test]
fn rtk_fixed_hover_120_s() {
    for seed in [7u64, 8, 9] {
        let f = rtk_sim(seed).hover_hold(10.0, 10.0, 120.0).unwrap();
        let off_h = f.mean_offset_m[0].hypot(f.mean_offset_m[1]);
        println!(
            "seed {seed} RTK fixed: truth RMS about the mean horizontal {:.3} m (N {:.3}, E {:.3}), vertical {:.3} m; mean offset {:.3?} m (horizontal {off_h:.3}); \
             attitude error RMS {:.4} rad (control {:.4}, navigation {:.4}); control error RMS h {:.3} v {:.3} m; navigation error RMS h {:.3} v {:.3} m; NEES h {:.2} v {:.2}",
            f.rms_h_m, f.rms_n_m, f.rms_e_m, f.rms_v_m, f.mean_offset_m, f.att_rms_rad, f.att_ctrl_rms_rad, f.att_nav_rms_rad, f.ctrl_rms_h_m, f.ctrl_rms_v_m, f.nav_rms_h_m, f.nav_rms_v_m, f.nees_h, f.nees_v
        );
        assert!(f.rms_h_m <= 0.05, "seed {seed}: {f:?}");
        assert!(f.rms_v_m <= 0.05, "seed {seed}: {f:?}");
        assert!(off_h <= 0.05 && f.mean_offset_m[2].abs() <= 0.05, "seed {seed}: {f:?}");
        // Attitude judged like the position: the loops' part against the 0.01 rad; the
        // whole angle (with the magnetometer's heading error) as a regression bound.
        assert!(f.att_ctrl_rms_rad <= 0.01, "seed {seed}: {f:?}");
        assert!(f.att_rms_rad <= RTK_HOVER_ATT_RMS_RAD, "seed {seed}: {f:?}");
        // The filter knows it is on RTK: its σ matches its error (dim 2 / 1, wide per seed).
        assert!(f.nees_h > 0.2 && f.nees_h < 8.0 && f.nees_v < 6.0, "seed {seed}: {f:?}");
    }
}

/// Regression bound on the whole attitude angle, truth vs q_ref (measured 0.0057–0.0130 rad,
/// of which the attitude control error is 0.0033–0.0037 rad; docs/akrod.md "Position hold figures").
const RTK_HOVER_ATT_RMS_RAD: f64 = 0.015;

#[test]
fn rtk_fixed_straight_flight_10_m_s() {
    for seed in [7u64, 8, 9] {
        let (f, cruise_s) = rtk_sim(seed).straight_leg(10.0, 400.0, 10.0, 0.0, 200.0).unwrap();
        println!(
            "seed {seed} RTK fixed, 10 m/s: cruise {:.1} s, cross-track RMS {:.3} m (mean {:.3}), altitude RMS {:.3} m, attitude RMS {:.4} rad",
            cruise_s,
            f.xtrack_rms_m,
            f.xtrack_mean_m,
            f.alt_rms_m,
            f.att_rms_rad
        );
        assert!(cruise_s > 10.0);
        assert!(f.xtrack_rms_m <= 0.1, "seed {seed}: {f:?}");
    }
}

/// RTK fixed → float (at 40 s of hover) → 3D fix (at 70 s): no tick moves the estimate by more
/// than the truth moved plus 0.1 m, and the estimate's error against the truth changes by
/// ≤ 0.1 m over the first second after each drop (one fix period of the 3D receiver). Later
/// the error grows smoothly, within the filter's growing σ, as the position loses the RTK's
/// absolute reference (printed: the change over 5 s, and |error|/σ at its end).
#[test]
fn rtk_drop_to_float_and_to_3d_fix_without_a_step() {
    for seed in [7u64, 8, 9] {
        let mut sim = rtk_sim(seed);
        sim.wait_nav_ready(60.0).unwrap();
        sim.takeoff(10.0, 40.0).unwrap();
        sim.run_seconds(20.0);
        for (t, class) in [(20.0, GpsType::RtkFloat), (30.0, GpsType::Sbas)] {
            sim.run_seconds(t);
            let err = |s: &Sim| {
                let (e, x) = (s.status().nav.pos_ned_m, s.truth().pos_ned_m);
                [e[0] - x[0], e[1] - x[1], e[2] - x[2]]
            };
            let before = err(&sim);
            let changes0 = sim.core().ekf_status().counters.gps_class_changes;
            sim.plant_mut().set_gps_type(class);
            let (mut worst, mut worst_1s, mut worst_tick) = (0.0f64, 0.0f64, 0.0f64);
            let mut prev = (sim.status().nav.pos_ned_m, sim.truth().pos_ned_m);
            for k in 0..250 {
                sim.tick();
                let e = err(&sim);
                worst = worst.max((e[0] - before[0]).hypot(e[1] - before[1]).hypot(e[2] - before[2]));
                if k < 50 {
                    worst_1s = worst;
                }
                let (pe, px) = (sim.status().nav.pos_ned_m, sim.truth().pos_ned_m);
                let d = |a: [f64; 3], b: [f64; 3]| (a[0] - b[0]).hypot(a[1] - b[1]).hypot(a[2] - b[2]);
                worst_tick = worst_tick.max(d(pe, prev.0) - d(px, prev.1));
                prev = (pe, px);
            }
            let changes = sim.core().ekf_status().counters.gps_class_changes - changes0;
            let (e, sd) = (err(&sim), sim.status().nav.pos_std_m);
            let z = (0..3).map(|k| (e[k] / sd[k]).abs()).fold(0.0, f64::max);
            println!(
                "seed {seed} drop to {}: navigation error change over 1 s {worst_1s:.3} m, over 5 s {worst:.3} m (then |error|/σ ≤ {z:.2} per axis), \
                 largest tick step beyond the truth's {worst_tick:.4} m, class changes {changes}",
                class.name()
            );
            assert_eq!(changes, 1, "the EKF took up the new fix type");
            assert!(worst_1s <= 0.1, "seed {seed} {}: {worst_1s}", class.name());
            assert!(z < 3.5, "seed {seed} {}: error {e:?} σ {sd:?}", class.name());
            assert!(worst_tick <= 0.1, "seed {seed} {}: {worst_tick}", class.name());
        }
    }
}
