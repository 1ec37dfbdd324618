//! Issue 15, wind estimate (WIND_COV): GIVEN a steady wind of 5 or 10 m/s from the north or the
//! east WHEN the helicopter hovers at 10 m (EKF navigation, default GPS) THEN the core's wind
//! estimate from the attitude its loops need points the right way and has about the right
//! speed after a minute; in calm air it reports little wind.

use akro_lockstep::{Sim, SimOptions};
use sim_plant::WindConfig;

fn estimate(seed: u64, wind_ne: [f64; 2]) -> ([f64; 2], f64) {
    let mut o = SimOptions::new(seed);
    o.wind = WindConfig { steady_ned_m_s: [wind_ne[0], wind_ne[1], 0.0], turbulence: None };
    let mut sim = Sim::with(o).unwrap();
    sim.hover_hold(10.0, 40.0, 60.0).unwrap();
    let w = sim.status().wind;
    println!("seed {seed} wind {wind_ne:?}: estimate {:.2?} m/s, σ {:.2} m/s", w.wind_ne_m_s, w.var_horiz_m2_s2.sqrt());
    assert!(w.valid);
    (w.wind_ne_m_s, w.var_horiz_m2_s2.sqrt())
}

#[test]
fn hover_wind_estimate_follows_the_steady_wind() {
    for seed in [1u64, 2, 3] {
        for wind in [[0.0, 0.0], [-5.0, 0.0], [-10.0, 0.0], [0.0, -5.0], [0.0, -10.0]] {
            let (est, _) = estimate(seed, wind);
            let err = (est[0] - wind[0]).hypot(est[1] - wind[1]);
            let speed = wind[0].hypot(wind[1]);
            assert!(err <= 2.0 + 0.3 * speed, "seed {seed} wind {wind:?}: estimate {est:?}");
        }
    }
}
