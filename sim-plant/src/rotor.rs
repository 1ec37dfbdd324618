//! Main-rotor thrust (eqs. 4.59–4.66): the shared implementation of `akro-model`, so the plant
//! and the trajectory compiler's nominal collective use one model.

pub use akro_model::rotor::{CollectiveSolution, Rotor, RotorSolution};
