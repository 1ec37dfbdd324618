//! Engine-failure scenarios for the autorotation (issue 20): a hover at 100 m AGL and a 10 m/s
//! cruise at 60 m AGL, the failure injected in the plant, flown until the core has disarmed on
//! the ground; the figures from the truth. Used by the closed-loop tests and
//! `akro-autorotation-table`.

use crate::{items, Sim, SimError, SimOptions};
use akro_core::{ArPhase, CoreCommand, CoreEvent, FlightMode};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// What an autorotation did, from the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArFigures {
    /// Failure → mode AUTOROTATE [s].
    pub detected_after_s: f64,
    /// Lowest rotor speed share in the entry (from the detection), and in the glide (NaN:
    /// no glide, the flare came in the entry).
    pub entry_n_min: f64,
    pub glide_n_min: f64,
    pub glide_n_max: f64,
    /// Lowest share from the failure to the touchdown.
    pub n_min: f64,
    /// Truth at the last step in the air.
    pub touchdown_vz_m_s: f64,
    pub touchdown_vh_m_s: f64,
    pub touchdown_tilt_deg: f64,
    /// Touchdown point from the site the core chose (home or a rally point), or from home when it
    /// glided straight ahead [m], and whether a site was chosen.
    pub landing_error_m: f64,
    pub site_chosen: bool,
    /// Height at which the flare began [m], failure → skids [s].
    pub flare_height_m: f64,
    pub time_to_ground_s: f64,
    pub disarmed: bool,
}

const OMEGA_NOM_RAD_S: f64 = 172.8;

/// Fail the engine now; fly until the skids are on the ground and the core has disarmed (≤ 120 s).
pub fn engine_failure_now(sim: &mut Sim) -> Result<ArFigures, SimError> {
    let t0 = sim.time_s();
    sim.plant_mut().set_engine_failed(true);
    let (mut entry_min, mut gmin, mut gmax, mut nmin) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
    let mut air = sim.truth();
    let mut flare_h = f64::NAN;
    let done = sim.run_until(120.0, |s| {
        let t = s.truth();
        let n = s.plant().rotor_speed_rad_s() / OMEGA_NOM_RAD_S;
        nmin = nmin.min(n);
        match s.status().autorotation {
            Some(ArPhase::Entry) => entry_min = entry_min.min(n),
            Some(ArPhase::Glide) => {
                gmin = gmin.min(n);
                gmax = gmax.max(n);
            }
            Some(ArPhase::Flare) if flare_h.is_nan() => flare_h = -t.pos_ned_m[2],
            _ => {}
        }
        if !t.on_ground {
            air = t;
        }
        t.on_ground && !s.status().armed
    });
    if !done {
        let t = sim.truth();
        return Err(SimError::Timeout(120.0, format!("autorotation: not down: h {:.1} m, v {:?}", -t.pos_ned_m[2], t.vel_ned_m_s)));
    }
    let detected = sim
        .event_time(|e| matches!(e, CoreEvent::ModeChanged(FlightMode::Autorotate)))
        .map(|t| t - t0)
        .ok_or_else(|| SimError::Timeout(120.0, "no autorotation".into()))?;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(air.q_eb[0], air.q_eb[1], air.q_eb[2], air.q_eb[3]));
    let tilt = (q * Vector3::z()).z.clamp(-1.0, 1.0).acos().to_degrees();
    let site = sim.core().autorotation_site_ne_m();
    let target = site.unwrap_or([0.0, 0.0]);
    let nan_if_none = |x: f64| if x.is_finite() { x } else { f64::NAN };
    Ok(ArFigures {
        detected_after_s: detected,
        entry_n_min: nan_if_none(entry_min),
        glide_n_min: nan_if_none(gmin),
        glide_n_max: nan_if_none(gmax),
        n_min: nmin,
        touchdown_vz_m_s: air.vel_ned_m_s[2],
        touchdown_vh_m_s: air.vel_ned_m_s[0].hypot(air.vel_ned_m_s[1]),
        touchdown_tilt_deg: tilt,
        landing_error_m: (air.pos_ned_m[0] - target[0]).hypot(air.pos_ned_m[1] - target[1]),
        site_chosen: site.is_some(),
        flare_height_m: flare_h,
        time_to_ground_s: sim.time_s() - t0,
        disarmed: !sim.status().armed,
    })
}

/// Engine failure in a GUIDED hover 100 m above home, 5 s after reaching it.
pub fn hover_case(o: SimOptions) -> Result<ArFigures, SimError> {
    hover_at_case(o, 100.0)
}

/// Engine failure in a GUIDED hover `alt_m` above home, 5 s after reaching it (below ≈ 40 m
/// there is no height for the glide speed: how low a failure is survivable).
pub fn hover_at_case(o: SimOptions, alt_m: f64) -> Result<ArFigures, SimError> {
    let mut sim = Sim::with(o)?;
    sim.wait_nav_ready(60.0)?;
    sim.takeoff(alt_m, 90.0)?;
    sim.run_seconds(5.0);
    engine_failure_now(&mut sim)
}

/// Engine failure at 10 m/s 60 m above home, 120 m north of it and flying away (home behind,
/// out of reach: straight ahead).
pub fn cruise_case(o: SimOptions) -> Result<ArFigures, SimError> {
    cruise_away_case(o, 60.0, 120.0)
}

/// Engine failure at 10 m/s 100 m above home, 60 m north of it and flying away: home is behind
/// and within reach — the glide turns back to it.
pub fn turnback_case(o: SimOptions) -> Result<ArFigures, SimError> {
    cruise_away_case(o, 100.0, 60.0)
}

/// Engine failure at 10 m/s `alt_m` above home, flying north, once `north_m` from it.
fn cruise_away_case(o: SimOptions, alt_m: f64, north_m: f64) -> Result<ArFigures, SimError> {
    let mut sim = Sim::with(o)?;
    sim.wait_nav_ready(60.0)?;
    let m = vec![items::takeoff(0, alt_m), items::speed(1, 10.0), items::waypoint(2, [400.0, 0.0, -alt_m], 0.0, f32::NAN)];
    sim.command(CoreCommand::LoadMissionItems(m))?;
    sim.command(CoreCommand::SetMode(FlightMode::Auto))?;
    sim.command(CoreCommand::Arm)?;
    if !sim.run_until(120.0, |s| s.truth().pos_ned_m[0] > north_m) {
        return Err(SimError::Timeout(120.0, format!("cruise: never {north_m} m north")));
    }
    engine_failure_now(&mut sim)
}

/// Engine failure in a hover 100 m above a point 150 m south of home, a rally point 70 m east
/// of it: home is out of reach (102 m), the glide goes to the rally point.
pub fn rally_case(o: SimOptions) -> Result<ArFigures, SimError> {
    let mut sim = Sim::with(o)?;
    sim.wait_nav_ready(60.0)?;
    let m = vec![items::takeoff(0, 100.0), items::speed(1, 8.0), items::waypoint(2, [-150.0, 0.0, -100.0], 0.0, f32::NAN)];
    sim.command(CoreCommand::SetRallyPoints(vec![[-150.0, 70.0, 0.0]]))?;
    sim.command(CoreCommand::LoadMissionItems(m))?;
    sim.command(CoreCommand::SetMode(FlightMode::Auto))?;
    sim.command(CoreCommand::Arm)?;
    if !sim.run_until(150.0, |s| s.truth().pos_ned_m[0] < -149.0 && s.truth().vel_ned_m_s[0].abs() < 0.5) {
        return Err(SimError::Timeout(150.0, "rally: never over the last waypoint".into()));
    }
    sim.run_seconds(3.0);
    engine_failure_now(&mut sim)
}
