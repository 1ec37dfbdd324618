//! Tilt-angle law α_BX(β_BX, u_X) of steady flight (eqs. 5.16–5.18, app. B.3): the shared
//! implementation of `akro-model`.

pub use akro_model::tilt::tilt_angle_rad;
