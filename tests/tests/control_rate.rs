//! GIVEN the flight core at a control rate of 100 or 200 Hz (the shipped controller file of that
//! rate, dt = 1/rate, the IMU at the same rate) WHEN it takes off to 10 m and holds position for
//! 60 s THEN it hovers within the bounds of `hover.rs` (50 Hz, the thesis rate, flown alongside).

use akro_lockstep::{Sim, SimOptions};

/// Hover RMS (horizontal, north, east, vertical) [m] and attitude error RMS [rad].
fn hover_at(rate_hz: u32, seed: u64) -> [f64; 5] {
    let mut o = SimOptions::new(seed);
    o.set_control_rate(rate_hz).unwrap();
    let f = Sim::with(o).unwrap().hover_hold(10.0, 10.0, 60.0).unwrap();
    [f.rms_h_m, f.rms_n_m, f.rms_e_m, f.rms_v_m, f.att_rms_rad]
}

#[test]
fn hover_at_50_100_and_200_hz() {
    for rate in [50u32, 100, 200] {
        let f @ [h, n, e, v, att] = hover_at(rate, 7);
        println!("{rate} Hz: hover RMS horizontal {h:.3} m (north {n:.3}, east {e:.3}), vertical {v:.3} m; attitude error RMS {att:.4} rad");
        assert!(n <= 0.5 && e <= 0.8, "{rate} Hz: {f:?}");
        assert!(h <= 0.9, "{rate} Hz: {f:?}");
        assert!(v <= 0.3, "{rate} Hz: {f:?}");
        assert!(att <= 0.02, "{rate} Hz: {f:?}");
    }
}
