#![doc = include_str!("../README.md")]

pub mod atmosphere;
pub mod config;
pub mod drag;
pub mod ground;
pub mod linear;
pub mod math;
pub mod model;
pub mod plant;
pub mod rotor;
pub mod rotor_speed;
pub mod sensors;
pub mod servo;
pub mod trim;
pub mod wind;

pub use config::{validate_home, GpsFault, GpsFaultKind, ModelSwitches, PlantError, SimConfig};
pub use plant::{InitialState, Plant};
pub use trim::{Trim, TrimError};
pub use wind::{Turbulence, WindConfig};
