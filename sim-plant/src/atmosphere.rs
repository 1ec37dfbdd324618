//! International Standard Atmosphere (app. B.4): the shared implementation of `akro-model`.

pub use akro_model::atmosphere::{density_kg_m3, isa, pressure_altitude_m, Isa};
