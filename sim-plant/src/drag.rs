//! Fuselage drag reproducing the tilt-angle law (eqs. 5.16–5.18): the shared implementation of
//! `akro-model`.

pub use akro_model::drag::{Drag, V_FIT_M_S};
