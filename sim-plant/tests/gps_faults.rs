//! Scheduled GPS faults (`SimConfig::gps_faults`): a dropout delivers no fix while it lasts and
//! leaves every other fix as in the unfaulted run; a glitch offsets the fixes it covers by its
//! offset and nothing else; a bad fault is refused by `Plant::new`.

use akro_frames::{ActuatorCmd, GpsFix};
use akro_params::HeliParams;
use sim_plant::{GpsFault, GpsFaultKind, Plant, PlantError, SimConfig};

/// The GPS fixes of 20 s on the ground (delivery time [us], fix), with `faults`.
fn fixes(faults: Vec<GpsFault>) -> Vec<(u64, GpsFix)> {
    let mut plant = Plant::new(&HeliParams::akroheli(), SimConfig { seed: 3, gps_faults: faults, ..Default::default() }).unwrap();
    let cmd = ActuatorCmd::default();
    (0..1000)
        .filter_map(|_| {
            let f = plant.step(&cmd, 0.02).unwrap();
            f.gps.map(|g| (f.time_us, g))
        })
        .collect()
}

#[test]
fn a_dropout_withholds_its_fixes_and_leaves_the_others_alone() {
    let clean = fixes(vec![]);
    let out = fixes(vec![GpsFault { start_s: 5.0, duration_s: 3.0, kind: GpsFaultKind::Dropout }]);
    // The delivery times of the withheld fixes: exactly those in [5, 8) s.
    let in_window = |t: u64| (5_000_000..8_000_000).contains(&t);
    let lost: Vec<_> = clean.iter().filter(|(t, _)| in_window(*t)).collect();
    // The default receiver delivers 1 fix/s.
    assert!(lost.len() >= 3, "a 3 s window holds the fixes of 3 s: {}", lost.len());
    assert!(out.iter().all(|(t, _)| !in_window(*t)));
    let kept: Vec<_> = clean.iter().filter(|(t, _)| !in_window(*t)).cloned().collect();
    assert_eq!(out, kept, "the other fixes are the unfaulted run's, bit for bit");
}

#[test]
fn a_glitch_offsets_the_fixes_it_covers() {
    let home = akro_frames::GeoHome::DEFAULT;
    let clean = fixes(vec![]);
    let out = fixes(vec![GpsFault { start_s: 4.0, duration_s: 2.0, kind: GpsFaultKind::Glitch { offset_ne_m: [30.0, -20.0] } }]);
    assert_eq!(clean.len(), out.len());
    let ned = |g: &GpsFix| home.to_ned(g.lat_e7 as f64 * 1e-7, g.lon_e7 as f64 * 1e-7, g.alt_mm as f64 * 1e-3);
    let mut shifted = 0;
    for ((t, a), (_, b)) in clean.iter().zip(&out) {
        let (pa, pb) = (ned(a), ned(b));
        let d = [pb[0] - pa[0], pb[1] - pa[1]];
        // A fix describes the state one latency before it is delivered: the glitch covers fixes
        // computed in [4, 6) s, delivered up to the latency later.
        if (d[0] - 30.0).abs() < 0.05 && (d[1] + 20.0).abs() < 0.05 {
            shifted += 1;
            assert!((4_000_000..6_000_000).contains(&b.time_us), "shifted fix measured at {} us", b.time_us);
        } else {
            assert_eq!(a, b, "unshifted fix at {t} us differs");
        }
    }
    assert_eq!(shifted, 2, "the fixes of 2 s at 1 fix/s");
}

#[test]
fn a_bad_fault_is_refused() {
    for f in [
        GpsFault { start_s: f64::NAN, duration_s: 1.0, kind: GpsFaultKind::Dropout },
        GpsFault { start_s: 1.0, duration_s: -1.0, kind: GpsFaultKind::Dropout },
        GpsFault { start_s: 1.0, duration_s: 1.0, kind: GpsFaultKind::Glitch { offset_ne_m: [f64::INFINITY, 0.0] } },
    ] {
        let r = Plant::new(&HeliParams::akroheli(), SimConfig { gps_faults: vec![f], ..Default::default() });
        assert!(matches!(r, Err(PlantError::BadConfig(_))), "{f:?}: {:?}", r.err());
    }
}
