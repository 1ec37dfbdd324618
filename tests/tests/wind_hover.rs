//! Issue 15, hover in wind: GIVEN steady wind and Dryden turbulence (MIL-F-8785C light, W20
//! 7.7 m/s) WHEN the helicopter hovers at 10 m (40 s settle, 120 s hold; seeds 1–3) THEN the
//! truth RMS about the mean stays within regression bounds set from the akro-wind-table figures
//! (docs/akrod.md "Position hold figures"; bound ≈ the worst seed there + 25 %).

use akro_lockstep::{Sim, SimOptions};
use akro_params::GpsType;
use sim_plant::{Turbulence, WindConfig};

struct Case {
    gps: GpsType,
    wind_ne_m_s: [f64; 2],
    w20_m_s: Option<f64>,
    vane: bool,
    max_rms_h_m: f64,
}

fn check(c: &Case) {
    for seed in [1u64, 2, 3] {
        let mut o = SimOptions::new(seed);
        o.gps_type = c.gps;
        o.wind = WindConfig { steady_ned_m_s: [c.wind_ne_m_s[0], c.wind_ne_m_s[1], 0.0], turbulence: c.w20_m_s.map(|w20_m_s| Turbulence { w20_m_s }) };
        o.core.limits.weathervane_gain = if c.vane { 1.0 } else { 0.0 };
        let f = Sim::with(o).unwrap().hover_hold(10.0, 40.0, 120.0).unwrap();
        println!(
            "seed {seed} {} wind {:?} W20 {:?} vane {}: RMS h {:.3} m v {:.3} m, mean offset {:.2?} m",
            c.gps.name(),
            c.wind_ne_m_s,
            c.w20_m_s,
            c.vane,
            f.rms_h_m,
            f.rms_v_m,
            f.mean_offset_m
        );
        assert!(f.rms_h_m <= c.max_rms_h_m, "seed {seed}: {f:?}");
    }
}

#[test]
fn hover_in_steady_wind_and_light_turbulence() {
    let cases = [
        // Headwind 10 m/s, calm: RTK 0.043–0.046 m in the table (HOLD_VEL_GAIN 1: 0.057–0.061 m).
        Case { gps: GpsType::RtkFixed, wind_ne_m_s: [-10.0, 0.0], w20_m_s: None, vane: false, max_rms_h_m: 0.06 },
        // Crosswind 10 m/s, calm: RTK 0.29–0.31 m (gain 1: 0.48–0.49 m).
        Case { gps: GpsType::RtkFixed, wind_ne_m_s: [0.0, -10.0], w20_m_s: None, vane: false, max_rms_h_m: 0.4 },
        // Headwind 5 m/s, light turbulence, default GPS: 0.57–0.75 m (gain 1: 0.83 (0.89) m).
        Case { gps: GpsType::Sbas, wind_ne_m_s: [-5.0, 0.0], w20_m_s: Some(7.7), vane: false, max_rms_h_m: 0.95 },
        // Crosswind 10 m/s, light turbulence, weathervane on: 0.47–0.59 m RTK (gain 1: 0.95 (1.02) m),
        // against 5.9 (9.6) m without.
        Case { gps: GpsType::RtkFixed, wind_ne_m_s: [0.0, -10.0], w20_m_s: Some(7.7), vane: true, max_rms_h_m: 0.75 },
    ];
    for c in &cases {
        check(c);
    }
}

/// A hold out of bank says so: GIVEN a 10 m/s crosswind in moderate turbulence with the heading
/// held (beyond the side drag the 26° correction can hold, docs/akrod.md) WHEN the helicopter
/// hovers THEN a WARNING "Hold: bank correction at its limit …" names WVANE_GAIN; GIVEN the same
/// steady crosswind in calm air THEN no such warning.
#[test]
fn a_hold_out_of_bank_warns_once_and_a_calm_crosswind_does_not() {
    let run = |w20: Option<f64>| {
        let mut o = SimOptions::new(1);
        o.wind = WindConfig { steady_ned_m_s: [0.0, -10.0, 0.0], turbulence: w20.map(|w20_m_s| Turbulence { w20_m_s }) };
        let mut sim = Sim::with(o).unwrap();
        let f = sim.hover_hold(10.0, 10.0, 60.0).unwrap();
        let warnings: Vec<String> = sim
            .events()
            .iter()
            .filter_map(|(_, e)| match e {
                akro_core::CoreEvent::StatusText { severity: 4, text } if text.starts_with("Hold: bank correction") => Some(text.clone()),
                _ => None,
            })
            .collect();
        println!("W20 {w20:?}: RMS h {:.2} m, mean offset {:.1?} m, warnings {warnings:?}", f.rms_h_m, f.mean_offset_m);
        warnings
    };
    let gusty = run(Some(15.4));
    assert!(!gusty.is_empty() && gusty.len() <= 3, "{gusty:?}");
    assert!(gusty[0].contains("WVANE_GAIN"), "{gusty:?}");
    assert!(run(None).is_empty());
}
