//! International Standard Atmosphere, troposphere (app. B.4: ρ = 1.167 kg/m³ at 500 m).

/// Sea-level ISA values and the tropospheric lapse rate.
const P0_PA: f64 = 101_325.0;
const T0_K: f64 = 288.15;
const LAPSE_K_M: f64 = 0.0065;
const R_AIR: f64 = 287.052_87;
const G0: f64 = 9.80665;

/// ISA state at one altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Isa {
    pub pressure_pa: f64,
    pub temperature_k: f64,
    pub density_kg_m3: f64,
}

/// ISA at `alt_msl_m` (valid in the troposphere, below 11 km).
pub fn isa(alt_msl_m: f64) -> Isa {
    let t = T0_K - LAPSE_K_M * alt_msl_m;
    let p = P0_PA * (t / T0_K).powf(G0 / (R_AIR * LAPSE_K_M));
    Isa { pressure_pa: p, temperature_k: t, density_kg_m3: p / (R_AIR * t) }
}

/// ISA density at `alt_msl_m` [kg/m³].
pub fn density_kg_m3(alt_msl_m: f64) -> f64 {
    isa(alt_msl_m).density_kg_m3
}

/// Pressure altitude [m] of a static pressure (inverse of [`isa`]).
pub fn pressure_altitude_m(pressure_pa: f64) -> f64 {
    T0_K / LAPSE_K_M * (1.0 - (pressure_pa / P0_PA).powf(R_AIR * LAPSE_K_M / G0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_at_500_m_is_app_b4_value() {
        assert!((isa(500.0).density_kg_m3 - 1.167).abs() < 5e-4);
        assert!((isa(0.0).density_kg_m3 - 1.225).abs() < 1e-3);
        assert!((isa(0.0).temperature_k - 288.15).abs() < 1e-12);
        assert!((pressure_altitude_m(isa(488.0).pressure_pa) - 488.0).abs() < 1e-6);
    }
}
