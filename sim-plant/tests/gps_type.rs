//! SIM_GPS_TYPE: the RTK classes report their fix type, rate and error level; switching class
//! changes only scales (the default class's frames are the same before and after a round trip).

use akro_frames::TruthState;
use akro_params::{GpsType, HeliParams};
use sim_plant::sensors::SensorSuite;

fn rest(k: u64) -> TruthState {
    let home = akro_frames::GeoHome::DEFAULT;
    TruthState {
        time_us: 20_000 * k,
        q_eb: [1.0, 0.0, 0.0, 0.0],
        accel_b_m_s2: [0.0, 0.0, -9.81],
        lat_deg: home.lat_deg,
        lon_deg: home.lon_deg,
        alt_msl_m: home.alt_msl_m,
        ..Default::default()
    }
}

/// (fix types seen, fixes, horizontal error RMS about zero [m]) over `secs` at rest.
fn run(s: &mut SensorSuite, from: u64, secs: u64) -> (Vec<u8>, usize, f64) {
    let home = akro_frames::GeoHome::DEFAULT;
    let (mut types, mut n, mut acc) = (Vec::new(), 0, 0.0);
    for k in from..from + 50 * secs {
        let t = rest(k);
        if let Some(g) = s.sample(&t, [0.0; 3], t.accel_b_m_s2).gps {
            let z = home.to_ned(g.lat_e7 as f64 * 1e-7, g.lon_e7 as f64 * 1e-7, g.alt_mm as f64 * 1e-3);
            if !types.contains(&g.fix_type) {
                types.push(g.fix_type);
            }
            n += 1;
            acc += z[0] * z[0] + z[1] * z[1];
        }
    }
    (types, n, (acc / n.max(1) as f64).sqrt())
}

#[test]
fn rtk_fixed_reports_fix_type_6_at_5_hz_with_centimetre_error_and_back() {
    let p = HeliParams::akroheli();
    let mut s = SensorSuite::new(&p, 3, akro_frames::GeoHome::DEFAULT);
    let (t0, n0, e0) = run(&mut s, 1, 60);
    s.set_gps_type(GpsType::RtkFixed);
    assert_eq!(s.noise().gps_type, GpsType::RtkFixed);
    let (t1, n1, e1) = run(&mut s, 1 + 50 * 60, 60);
    s.set_gps_type(GpsType::RtkFloat);
    let (t2, _, e2) = run(&mut s, 1 + 50 * 120, 60);
    println!("sbas: {n0} fixes, error {e0:.3} m; rtk_fixed: {n1} fixes, error {e1:.4} m; rtk_float: error {e2:.3} m");
    assert_eq!((t0, t1, t2), (vec![3], vec![6], vec![5]));
    assert!((59..=61).contains(&n0) && (295..=305).contains(&n1), "{n0} {n1}");
    assert!(e1 < 0.06 && e1 < e2 && e2 < e0, "{e0} {e1} {e2}");
}

#[test]
fn switching_class_and_back_before_a_fix_changes_nothing() {
    let p = HeliParams::akroheli();
    let home = akro_frames::GeoHome::DEFAULT;
    let mut a = SensorSuite::new(&p, 5, home);
    let mut b = SensorSuite::new(&p, 5, home);
    for k in 1..=3000u64 {
        if k == 1000 {
            b.set_gps_type(GpsType::RtkFixed);
            b.set_gps_type(GpsType::Sbas);
        }
        let t = rest(k);
        let (fa, fb) = (a.sample(&t, [0.0; 3], t.accel_b_m_s2), b.sample(&t, [0.0; 3], t.accel_b_m_s2));
        assert_eq!(fa.gps, fb.gps, "tick {k}");
    }
}
