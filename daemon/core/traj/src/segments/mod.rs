//! Segment library (thesis 6.3, 6.4): each function appends its 50 Hz samples to the builder,
//! starting from the builder's last sample, so consecutive segments join continuously.

pub mod accel;
pub mod aerobatic;
pub mod climb;
pub mod curve;
pub mod hover;
pub mod straight;
pub mod vertical;

/// Wraps an angle to (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let mut x = a % std::f64::consts::TAU;
    if x > std::f64::consts::PI {
        x -= std::f64::consts::TAU;
    } else if x <= -std::f64::consts::PI {
        x += std::f64::consts::TAU;
    }
    x
}
