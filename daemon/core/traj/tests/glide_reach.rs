//! The autorotation's reach along a compiled mission (issue 20): which stretches of a flight an
//! engine failure could not glide to home or a rally point from, and the announcement.

use super::common;
use akro_traj::*;
use common::*;

fn compiled(items: Vec<MissionItem>) -> CompiledTrajectory {
    compile(&items, &ground_start(), &params(), &Envelope::default()).expect("compiles")
}

#[test]
fn reach_is_the_height_above_the_reserve_times_the_glide_ratio() {
    assert_eq!(glide_reach_m(10.0), 0.0);
    assert!((glide_reach_m(100.0) - 85.0 * 1.2).abs() < 1e-12);
}

#[test]
fn a_flight_near_home_high_enough_is_in_reach_throughout() {
    // 100 m up, 60 m out and back: reach 102 m over the legs.
    let t = compiled(vec![takeoff(0, 100.0), wp(1, 60.0, 0.0, 100.0), wp(2, 0.0, 0.0, 100.0), land(3)]);
    let r = glide_reach(&t, &[[0.0, 0.0]], 0.0);
    assert!(r.gaps.is_empty(), "{r:?}");
    assert_eq!(r.out_of_reach_s, 0.0);
    assert_eq!(r.summary(), None);
}

#[test]
fn a_leg_beyond_the_reach_is_named_with_its_items_and_worst_point() {
    // 40 m up (reach 30 m), a leg to 300 m north and back: out of reach from ≈ 30 m out.
    let t = compiled(vec![takeoff(0, 40.0), wp(1, 300.0, 0.0, 40.0), wp(2, 0.0, 0.0, 40.0), land(3)]);
    let r = glide_reach(&t, &[[0.0, 0.0]], 0.0);
    assert_eq!(r.gaps.len(), 1, "{r:?}");
    let g = &r.gaps[0];
    assert_eq!(g.items, Some((1, 2)), "{g:?}");
    assert!((g.worst_distance_m - 300.0).abs() < 1.0 && (g.worst_reach_m - 30.0).abs() < 0.5, "{g:?}");
    assert!(r.out_of_reach_s > 20.0 && r.out_of_reach_s < r.duration_s, "{r:?}");
    let s = r.summary().unwrap();
    assert!(s.starts_with("Autorotation: no landing site in gliding reach for ") && s.contains("(items 1–2); worst at item ") && s.ends_with(": 300 m to the nearest site, reach 30 m: add a rally point or fly higher"), "{s}");
    // A rally point at the far end closes the far end (and the hover there): the middle of the
    // legs remains, two stretches, none farther than half the leg from a site.
    let r2 = glide_reach(&t, &[[0.0, 0.0], [300.0, 0.0]], 0.0);
    assert!(r2.gaps.len() == 2 && r2.out_of_reach_s < r.out_of_reach_s, "{r2:?}");
    assert!(r2.gaps.iter().all(|g| g.worst_distance_m <= 150.5), "{r2:?}");
    // Home on ground 20 m higher than the trajectory's zero (z −20 m): less height, less reach.
    let r3 = glide_reach(&t, &[[0.0, 0.0], [300.0, 0.0]], -20.0);
    assert!(r3.out_of_reach_s > r2.out_of_reach_s, "{r3:?}");
}
