//! The one physics model of the AkroHeli (Gerig, ETH 2008, "the thesis", with NOTES §1), shared
//! by the simulated plant (`sim-plant`) and the trajectory compiler (`akro-traj`), so that the
//! nominal controls the compiler plans are the controls the plant needs.
//!
//! Pure code (no I/O, no clocks), f64:
//! - [`atmosphere`]: ISA troposphere (app. B.4).
//! - [`rotor`]: main-rotor thrust from blade elements + momentum inflow with Glauert's correction
//!   (eqs. 4.59–4.66), valid for negative thrust, and its inversion (collective for a thrust).
//! - [`drag`]: body-axis fuselage drag reproducing the tilt-angle law (eqs. 5.16–5.18).
//! - [`tilt`]: the tilt-angle law itself (eq. 5.17), for the reference attitude.
//! - [`lpv`]: the speed-dependent cyclic input gains (eqs. 4.84, 4.88).
//! - [`steady`]: steady straight flight, level or descending, regular or inverted (trim).
//!
//! Forward-flight collective: the disc tilted into the flow (wB = −V·sin α) gives δcol 0.278 /
//! 0.259 / 0.333 at 5 / 10 / 15 m/s; NOTES §1's 0.27 / 0.21 / 0.19 hold only with the disc
//! edge-on (wB = 0), which ignores that the drag power must be paid.

pub mod atmosphere;
pub mod drag;
mod error;
pub mod lpv;
pub mod rotor;
pub mod steady;
pub mod tilt;

pub use drag::Drag;
pub use error::ModelError;
pub use lpv::InputGains;
pub use rotor::{CollectiveSolution, Rotor, RotorSolution};
pub use steady::SteadyFlight;

use akro_params::HeliParams;

/// Rotor, drag and mass at one air density: what force balances need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeliModel {
    pub mass_kg: f64,
    pub rho_kg_m3: f64,
    pub rotor: Rotor,
    pub drag: Drag,
    pub gains: InputGains,
}

impl HeliModel {
    /// The model at air density `rho_kg_m3`.
    pub fn new(p: &HeliParams, rho_kg_m3: f64) -> Self {
        Self { mass_kg: p.body.mass_kg, rho_kg_m3, rotor: Rotor::new(&p.rotor, rho_kg_m3), drag: Drag::new(p), gains: InputGains::new(&p.roll, &p.pitch) }
    }

    /// The model at the ISA density of `p.atmosphere.altitude_m` (app. B.4: 500 m, 1.167 kg/m³).
    pub fn at_params_altitude(p: &HeliParams) -> Self {
        Self::new(p, atmosphere::density_kg_m3(p.atmosphere.altitude_m))
    }
}
