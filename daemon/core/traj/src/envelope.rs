//! Flight envelope and synthesis limits the compiler enforces (NOTES §3, thesis ch. 6).

/// Limits of the flight envelope and the parameters of the connecting segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// Forward speed limit [m/s] (NOTES §3: 35). Not reachable in level flight: the nominal
    /// collective reaches its 0.9 margin at 26.7 m/s in steady level flight (akro-model; 28.1 m/s
    /// at the full servo range), so the compiler also refuses cruise speeds above its level
    /// cruise limit (25.6 m/s, including the acceleration to it); 35 m/s needs a ≈32° dive.
    pub max_fwd_speed_m_s: f64,
    /// Sideways speed limit [m/s] (10).
    pub max_side_speed_m_s: f64,
    /// Backward speed limit [m/s] (10).
    pub max_back_speed_m_s: f64,
    /// Bank-angle limit in curves [rad].
    pub max_bank_rad: f64,
    /// Bank-angle limit of the FUNNEL maneuver (31007) [rad]: a nose-in circle flown with the
    /// aerobatic collective, above the curves' limit.
    pub funnel_max_bank_rad: f64,
    /// Largest nominal body rate [rad/s]: the 2.12 rad/s gyro range with margin.
    pub max_rate_rad_s: f64,
    /// Horizontal acceleration limit of the 5th-order law (eqs. 6.18–6.21) [m/s²].
    pub max_accel_m_s2: f64,
    /// Default cruise speed along legs [m/s].
    pub cruise_speed_m_s: f64,
    /// Highest cruise speed a DO_CHANGE_SPEED may set [m/s]: `compiler::cruise_speed_limit_m_s`
    /// of the airframe compiled for and of this envelope's `max_accel_m_s2` (25.6 m/s for the
    /// AkroHeli at 3 m/s²), computed once by whoever fixes both ([`Envelope::with_cruise_limit`];
    /// the flight core at its start). None: each compile computes it when a DO_CHANGE_SPEED
    /// needs it (21 trial syntheses, more than the rest of the demo show's compile).
    pub cruise_speed_limit_m_s: Option<f64>,
    /// Climb and descent rate limits [m/s] and vertical acceleration [m/s²] (6.3.3).
    pub max_climb_m_s: f64,
    pub max_descent_m_s: f64,
    pub max_vert_accel_m_s2: f64,
    /// Final descent rate for touchdown [m/s].
    pub touchdown_m_s: f64,
    /// Yaw rate and yaw acceleration in hover rotations (eqs. 6.5–6.6) [rad/s, rad/s²].
    pub hover_yaw_rate_rad_s: f64,
    pub hover_yaw_accel_rad_s2: f64,
    /// Roll rate with which the bank of a curve is established (6.3.5, the ω̇_max of the bank law).
    pub bank_rate_rad_s: f64,
    /// Altitude floor above ground for regular flight [m].
    pub floor_agl_m: f64,
    /// Altitude floor above ground for aerobatic maneuvers [m].
    pub aerobatic_floor_agl_m: f64,
    /// The maneuvers are flown with their reference tracked (the core's AKRO_GUIDE 1): the
    /// margin above `aerobatic_floor_agl_m` is the one measured for that mode
    /// (`compiler::aero::floor_margin_m`).
    pub maneuvers_tracked: bool,
    /// Ground level (NED down) [m]; None: the home altitude if `home_ned_m` is set, else the
    /// start altitude if on the ground, else NED 0.
    pub ground_down_m: Option<f64>,
    /// Home (launch point) for NAV_RETURN_TO_LAUNCH, local NED [m]; None: the NED origin (home
    /// of the local frame), whatever the start point.
    pub home_ned_m: Option<[f64; 3]>,
    /// Rally points (north, east, local NED) [m]: NAV_RETURN_TO_LAUNCH returns to the nearest of
    /// home and these (ArduPilot Copter RTL with rally points). Empty: home.
    pub rally_ne_m: Vec<[f64; 2]>,
    /// Horizontal distance from the start point the trajectory may never exceed [m].
    pub max_range_m: f64,
    /// Height above ground no point may exceed [m] (a climb is sampled: a takeoff to 10⁵ m would
    /// take a gigabyte).
    pub ceiling_agl_m: f64,
    /// Fading time of f_akro before and after aerobatics (eq. 7.9) [s].
    pub fade_s: f64,
    /// Straight flight after an aerobatic maneuver before the next connecting segment [s].
    pub recovery_s: f64,
}

impl Default for Envelope {
    fn default() -> Self {
        Self {
            max_fwd_speed_m_s: 35.0,
            max_side_speed_m_s: 10.0,
            max_back_speed_m_s: 10.0,
            max_bank_rad: 45f64.to_radians(),
            funnel_max_bank_rad: 60f64.to_radians(),
            max_rate_rad_s: 0.85 * 2.12,
            max_accel_m_s2: 3.0,
            cruise_speed_m_s: 8.0,
            cruise_speed_limit_m_s: None,
            max_climb_m_s: 2.0,
            max_descent_m_s: 1.5,
            max_vert_accel_m_s2: 1.0,
            touchdown_m_s: 0.5,
            hover_yaw_rate_rad_s: 0.8,
            hover_yaw_accel_rad_s2: 0.8,
            bank_rate_rad_s: 0.35,
            floor_agl_m: 3.0,
            aerobatic_floor_agl_m: 15.0,
            maneuvers_tracked: false,
            ground_down_m: None,
            home_ned_m: None,
            rally_ne_m: Vec::new(),
            max_range_m: 1500.0,
            ceiling_agl_m: 1000.0,
            fade_s: 2.0,
            recovery_s: 3.0,
        }
    }
}

impl Envelope {
    /// Checks that every limit is finite and positive (floors may be any finite value).
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("max_fwd_speed_m_s", self.max_fwd_speed_m_s),
            ("max_side_speed_m_s", self.max_side_speed_m_s),
            ("max_back_speed_m_s", self.max_back_speed_m_s),
            ("max_bank_rad", self.max_bank_rad),
            ("funnel_max_bank_rad", self.funnel_max_bank_rad),
            ("max_rate_rad_s", self.max_rate_rad_s),
            ("max_accel_m_s2", self.max_accel_m_s2),
            ("cruise_speed_m_s", self.cruise_speed_m_s),
            ("max_climb_m_s", self.max_climb_m_s),
            ("max_descent_m_s", self.max_descent_m_s),
            ("max_vert_accel_m_s2", self.max_vert_accel_m_s2),
            ("touchdown_m_s", self.touchdown_m_s),
            ("hover_yaw_rate_rad_s", self.hover_yaw_rate_rad_s),
            ("hover_yaw_accel_rad_s2", self.hover_yaw_accel_rad_s2),
            ("bank_rate_rad_s", self.bank_rate_rad_s),
            ("max_range_m", self.max_range_m),
            ("ceiling_agl_m", self.ceiling_agl_m),
            ("fade_s", self.fade_s),
            ("recovery_s", self.recovery_s),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("envelope {name} = {v} must be finite and > 0"));
            }
        }
        for (name, v) in [("max_bank_rad", self.max_bank_rad), ("funnel_max_bank_rad", self.funnel_max_bank_rad)] {
            if v >= std::f64::consts::FRAC_PI_2 {
                return Err(format!("envelope {name} = {v} must be < π/2"));
            }
        }
        if let Some(v) = self.cruise_speed_limit_m_s.filter(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(format!("envelope cruise_speed_limit_m_s = {v} must be finite and ≥ 0"));
        }
        for (name, v) in [("floor_agl_m", self.floor_agl_m), ("aerobatic_floor_agl_m", self.aerobatic_floor_agl_m)] {
            if !v.is_finite() {
                return Err(format!("envelope {name} = {v} must be finite"));
            }
        }
        Ok(())
    }

    /// Speed limit along a track flown at sideslip β (eq. 5.17's sectors): forward, backward and
    /// sideways limits blended as an ellipse in the body axes.
    pub fn speed_limit_m_s(&self, beta_rad: f64) -> f64 {
        let (s, c) = beta_rad.sin_cos();
        let along = if c >= 0.0 { self.max_fwd_speed_m_s } else { self.max_back_speed_m_s };
        1.0 / ((c / along).powi(2) + (s / self.max_side_speed_m_s).powi(2)).sqrt()
    }
}
