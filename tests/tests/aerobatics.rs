//! GIVEN straight flight WHEN the mission flies an aerobatic maneuver (entered at the speed the
//! compiler planned, guidance faded out, attitude-only control, re-anchoring afterwards) THEN
//! the maneuver completes, the attitude passes through the planned extremes, the exit attitude
//! error is ≤ 0.1 rad, the height loss stays within the planned envelope and the guidance
//! re-engages without a servo step > 0.2 per tick (thesis Fig. 8.24).

use akro_core::{CoreEvent, MissionItem};
use akro_lockstep::{items, uq, Sim};

pub struct Figures {
    pub max_step: f64,
    pub exit_att_err: f64,
    pub truth_pitch: (f64, f64),
    pub truth_roll: (f64, f64),
    pub ref_pitch: (f64, f64),
    pub ref_roll: (f64, f64),
    pub truth_h: (f64, f64),
    pub ref_h: (f64, f64),
    pub att_err_max: f64,
    /// Largest nominal collective of the compiled trajectory before and during the maneuver.
    pub u_col_max: f64,
    pub tilt_max: f64,
    pub ref_tilt_max: f64,
}

pub fn fly(name: &str, maneuver: MissionItem, seed: u64) -> Figures {
    // 50 m: the aerobatic floor (15 m) plus the compiler's flown-loss margin under the roll.
    fly_at(name, maneuver, 50.0, seed)
}

fn ref_ranges(w: &akro_lockstep::TraceView) -> ((f64, f64), (f64, f64), (f64, f64)) {
    let mut r = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    for s in w.s {
        let (ro, pi, _) = uq(s.ref_q_eb).euler_angles();
        r.0 = (r.0 .0.min(ro), r.0 .1.max(ro));
        r.1 = (r.1 .0.min(pi), r.1 .1.max(pi));
        let h = -s.ref_pos_ned_m.map_or(f64::NAN, |p| p[2]);
        r.2 = (r.2 .0.min(h), r.2 .1.max(h));
    }
    r
}

/// Fly `maneuver` as item 2 between two straight legs at `alt` m.
pub fn fly_at(name: &str, maneuver: MissionItem, alt: f64, seed: u64) -> Figures {
    let mut sim = Sim::new(seed).unwrap();
    let m = vec![
        items::takeoff(0, alt),
        items::waypoint(1, [50.0, 0.0, -alt], 0.0, f32::NAN),
        maneuver,
        items::waypoint(3, [700.0, 0.0, -alt], 0.0, f32::NAN),
    ];
    let t_end = sim.fly_mission(m, 400.0).unwrap_or_else(|e| panic!("{name}: {e}"));
    let t_start = sim
        .event_time(|e| matches!(e, CoreEvent::ManeuverStarted { .. }))
        .unwrap_or_else(|| panic!("{name}: no maneuver"));
    let t_stop = sim
        .event_time(|e| matches!(e, CoreEvent::ManeuverFinished { .. }))
        .unwrap_or_else(|| panic!("{name}: maneuver never finished"));
    let w = sim.trace().between(t_start - 2.0, t_stop + 5.0);
    let m = sim.trace().between(t_start, t_stop);
    let exit = sim.trace().between(t_stop, t_stop + 1.0);
    let (rr, rp, rh) = ref_ranges(&m);
    let u_col_max = sim
        .trace()
        .between(t_start - 15.0, t_stop)
        .s
        .iter()
        .map(|s| s.u_nom_col)
        .fold(f64::NEG_INFINITY, f64::max);
    let f = Figures {
        max_step: w.max_cmd_step(),
        exit_att_err: exit.att_err_max_rad(),
        truth_pitch: m.euler_range(1),
        truth_roll: m.euler_range(0),
        ref_pitch: rp,
        ref_roll: rr,
        truth_h: m.height_range(),
        ref_h: rh,
        att_err_max: m.att_err_max_rad(),
        u_col_max,
        tilt_max: m.max_tilt_rad(),
        ref_tilt_max: m
            .s
            .iter()
            .map(|s| (uq(s.ref_q_eb) * nalgebra::Vector3::z()).z.clamp(-1.0, 1.0).acos())
            .fold(0.0, f64::max),
    };
    println!(
        "{name}: maneuver {t_start:.1}-{t_stop:.1} s (mission end {t_end:.1}); servo step max {:.3}; exit att err {:.3} rad; att err max in maneuver {:.3}; \
         pitch truth {:.2?} ref {:.2?}; roll truth {:.2?} ref {:.2?}; height truth {:.1?} ref {:.1?}; max tilt {:.2} (planned {:.2}); max nominal collective {:.3}",
        f.max_step, f.exit_att_err, f.att_err_max, f.truth_pitch, f.ref_pitch, f.truth_roll, f.ref_roll, f.truth_h, f.ref_h, f.tilt_max, f.ref_tilt_max, f.u_col_max
    );
    f
}

fn check(f: &Figures) {
    assert!(f.max_step <= 0.2, "servo step {}", f.max_step);
    assert!(f.exit_att_err <= 0.1, "exit attitude error {}", f.exit_att_err);
    // The attitude passes through the planned extremes: it stays within 0.15 rad of the plan at
    // every tick (quaternion angle, no Euler singularity at ±90° pitch), and the largest tilt
    // (angle of the body z axis from down: π = inverted) matches the planned one.
    assert!(f.att_err_max <= 0.15, "attitude error in the maneuver {}", f.att_err_max);
    assert!(
        (f.tilt_max - f.ref_tilt_max).abs() <= 0.15,
        "max tilt {} vs planned {}",
        f.tilt_max,
        f.ref_tilt_max
    );
    // height envelope: never more than 3 m below the planned lowest point
    assert!(f.truth_h.0 >= f.ref_h.0 - 3.0, "height {:?} vs planned {:?}", f.truth_h, f.ref_h);
    // the compiled trajectory itself stays inside the collective range
    assert!(f.u_col_max < 1.0, "nominal collective {}", f.u_col_max);
}

#[test]
fn loop_() {
    check(&fly("loop", items::loop_(2, 0.0), 31));
}

// Entered at 22 m/s: akro-traj refuses its default 28 m/s speed gain (nominal δcol 1.29 > 1).
#[test]
fn aileron_roll_right() {
    check(&fly("aileron roll right", items::aileron_roll(2, 22.0, 1.0), 32));
}

#[test]
fn aileron_roll_left() {
    check(&fly("aileron roll left", items::aileron_roll(2, 22.0, -1.0), 33));
}

#[test]
fn hammerhead_right() {
    check(&fly_at("hammerhead right", items::hammerhead(2, 0.0, 1.0), 85.0, 34));
}

#[test]
fn hammerhead_left() {
    check(&fly_at("hammerhead left", items::hammerhead(2, 0.0, -1.0), 85.0, 35));
}
