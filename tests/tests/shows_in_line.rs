//! GIVEN issue 16's show in line: loop → aileron roll (22 m/s) → hammerhead, each maneuver at the
//! waypoint before it, 350 m legs, 110 m (`akro_lockstep::joins::loop_roll_hammerhead_350`)
//! WHEN it is flown in lockstep on the nominal plant in calm air and on three ±20 % plants in
//! light turbulence (W20 7.7 m/s, seeds 1000–1002), with the thesis's open-loop maneuvers
//! (AKRO_GUIDE 0) and with the reference tracked (AKRO_GUIDE 1) THEN the maneuvers and legs are
//! joined in flight: no hover stop (true speed < 1 m/s for ≥ 1 s) from the first maneuver's start
//! to the last one's end, no height climbed back in hover, nothing flown past a waypoint and back
//! or away from it before reaching it; every run completes, above 15 m. Before (the compiler
//! stopped at each waypoint before a maneuver, and after one whose exit left the next waypoint
//! within its stopping distance), nominal plant: 5 hover stops (up to 8.8 s), 7.8 m climbed in
//! hover, 59 m past the waypoint after the loop and back, 68 m away from the one after the roll
//! (it had turned round at the stop and rolled the wrong way); 396 s instead of 223 s
//! (`akro-join-table`, docs/akrod.md "Shows in line").

use akro_lockstep::joins::{fly_in_line, InLineRun};
use akro_lockstep::maneuver::options;

/// The mission's altitude [m]: at 90 m (open-loop margins) the hammerhead, entered with what the
/// roll's climb back could not win back on its 350 m leg, is below its floor margin joined in
/// flight and the compiler stops before it to climb in hover; at 100 m it compiles joined.
const ALT_M: f64 = 110.0;

/// Farthest flown past a waypoint and back, or away from it, before reaching it [m]: measured
/// ≤ 0.5 m / ≤ 0.1 m over 20 ±20 % plants per mode (`akro-join-table --runs 20`): the heave
/// and along-track error at the final stop, nothing planned.
const BACK_MAX_M: f64 = 1.0;

/// Farthest past a waypoint when it is reached [m], open loop / tracked: a waypoint between two
/// maneuvers is passed in flight, and the path is still shifted by what the re-anchoring after
/// the maneuver before it took up (7.3; bled off at ≤ 1 m/s): the open-loop maneuver's
/// along-track error. Measured over 20 plants per mode: 13.7 / 3.7 m.
const PAST_MAX_M: [f64; 2] = [15.0, 5.0];

fn runs(tracking: bool) -> Vec<InLineRun> {
    // The nominal plant in calm air, then three ±20 % plants in turbulence.
    let opts = [options(0, false, false, tracking), options(0, true, true, tracking), options(1, true, true, tracking), options(2, true, true, tracking)];
    opts.into_iter()
        .enumerate()
        .map(|(k, o)| fly_in_line(ALT_M, o).unwrap_or_else(|e| panic!("AKRO_GUIDE {} run {k}: {e}", tracking as u8)))
        .collect()
}

fn check(tracking: bool) {
    for (k, r) in runs(tracking).iter().enumerate() {
        let j = &r.joins;
        println!(
            "AKRO_GUIDE {} run {k}: {} maneuvers, hover stops {:?}, climbed in hover {:.2} m, past {:?} m, past and back {:?} m, away {:?} m, lowest {:.1} m, finished {:.1} s",
            tracking as u8, j.maneuvers, j.stops, j.hover_climb_m, j.overshoot_m, j.back_m, j.away_m, r.lowest_agl_m, r.finished_s
        );
        assert_eq!(j.maneuvers, 3, "run {k}");
        assert!(j.stops.is_empty(), "run {k}: hover stops between the maneuvers {:?}", j.stops);
        assert!(j.hover_climb_m < 0.3, "run {k}: climbed {:.1} m in hover", j.hover_climb_m);
        assert_eq!(j.overshoot_m.len(), 4, "run {k}: every waypoint reached {:?}", j.overshoot_m);
        assert!(j.worst_back_m() <= BACK_MAX_M, "run {k}: {:.1} m past a waypoint and back {:?}", j.worst_back_m(), j.back_m);
        assert!(j.worst_away_m() <= BACK_MAX_M, "run {k}: {:.1} m away from a waypoint {:?}", j.worst_away_m(), j.away_m);
        let past_max = PAST_MAX_M[tracking as usize];
        assert!(j.worst_overshoot_m() <= past_max, "run {k}: {:.1} m past a waypoint {:?}", j.worst_overshoot_m(), j.overshoot_m);
        assert!(r.lowest_agl_m > 15.0, "run {k}: lowest {:.1} m", r.lowest_agl_m);
    }
}

#[test]
fn loop_roll_hammerhead_joined_in_flight_open_loop() {
    check(false);
}

#[test]
fn loop_roll_hammerhead_joined_in_flight_tracked() {
    check(true);
}

/// GIVEN issue 16's five maneuvers at 50 m AGL: the mission above (loop, aileron roll entered
/// level at 22 m/s, hammerhead) followed by a back flip and a funnel (10 m, 45°) from hover at
/// its last waypoint WHEN it is compiled with the thesis's open-loop margins THEN it is refused at
/// the hammerhead (it plans 22 m below its entry; 10 m + 40 % of its span above the floor); WHEN
/// flown with the reference tracked (AKRO_GUIDE 1, the margins measured for that mode) on the
/// nominal plant in calm air and three ±20 % plants in light turbulence THEN every run flies all
/// five maneuvers to the mission's end and stays above the 15 m floor. (The issue asks for the
/// roll at the thesis's 29 m/s entry: that dive does not fit at 50 m, docs/akrod.md.) Measured
/// over 50 plants (`akro-verify … --akro-guide 1 --turbulence light`): 50/50, lowest 22.6 m AGL
/// (median 26.6 m), path RMS ≤ 2.14 m.
#[test]
fn five_maneuvers_at_50_m_fly_tracked_and_are_refused_open_loop() {
    use akro_lockstep::items::{flip, funnel};
    use akro_lockstep::joins::{fly_joined, loop_roll_hammerhead_350};
    let mut items = loop_roll_hammerhead_350(50.0);
    items.push(flip(8, 1.0));
    items.push(funnel(9, 10.0, 45.0, 1.0, 1.0));
    let e = fly_joined(items.clone(), options(0, false, false, false)).expect_err("open loop at 50 m refused");
    assert!(e.contains("item 6") && e.contains("raise the entry"), "{e}");
    let opts = [options(0, false, false, true), options(0, true, true, true), options(1, true, true, true), options(2, true, true, true)];
    for (k, o) in opts.into_iter().enumerate() {
        let r = fly_joined(items.clone(), o).unwrap_or_else(|e| panic!("run {k}: {e}"));
        println!("five maneuvers at 50 m, tracked, run {k}: {} maneuvers, lowest {:.1} m AGL, finished {:.1} s", r.joins.maneuvers, r.lowest_agl_m, r.finished_s);
        assert_eq!(r.joins.maneuvers, 5, "run {k}");
        assert!(r.lowest_agl_m > 15.0, "run {k}: lowest {:.1} m", r.lowest_agl_m);
    }
}
