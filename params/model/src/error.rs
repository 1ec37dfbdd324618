//! Typed errors of the model's checked entry points.

/// Why a model evaluation was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("{0} is not finite")]
    NonFinite(&'static str),
    #[error("{name} = {value} is outside {range}")]
    OutOfRange { name: &'static str, value: f64, range: &'static str },
    #[error("steady flight at {speed_m_s} m/s, path angle {gamma_rad} rad did not converge")]
    NoConvergence { speed_m_s: f64, gamma_rad: f64 },
}

pub(crate) fn finite(name: &'static str, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ModelError::NonFinite(name))
    }
}
