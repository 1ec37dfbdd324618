//! The one sensors-in / actuators-out interface between the flight core and any plant: the
//! embedded simulator, the `sim-plant` process or a serial flight board.
//!
//! Sensor values are `f32` in the units of MAVLink's HIL_SENSOR / HIL_GPS, so that the embedded
//! path carries bit for bit the values a HIL link would carry. Truth is `f64` (simulation only).
//!
//! [`geo`]: the home point every layer shares ([`GeoHome`]) and the one WGS-84 ↔ local NED
//! conversion (plant truth and GPS, HIL codec, navigation, missions, command line).

pub mod geo;
pub use geo::{GeoError, GeoHome};

/// One inertial sample, delivered at the IMU rate; the core ticks on it.
/// Fields as MAVLink HIL_SENSOR (body frame B: x forward, y right, z down).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImuSample {
    /// Specific force (accelerometer reading) in B [m/s²]; ≈ (0, 0, −9.81) at rest, level.
    pub accel_b_m_s2: [f32; 3],
    /// Angular rate of B relative to the earth, in B [rad/s]; saturates at the gyro range.
    pub gyro_b_rad_s: [f32; 3],
}

/// Barometer sample (HIL_SENSOR abs_pressure, pressure_alt, temperature).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BaroSample {
    pub abs_pressure_hpa: f32,
    /// Pressure altitude above mean sea level [m] (ISA).
    pub pressure_alt_m: f32,
    pub temperature_degc: f32,
}

/// A GPS fix (fields and integer units of MAVLink HIL_GPS).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GpsFix {
    /// Time of validity of the solution on the plant clock [µs]; arrives `latency` later.
    pub time_us: u64,
    /// 0-1: no fix, 2: 2D, 3: 3D.
    pub fix_type: u8,
    pub lat_e7: i32,
    pub lon_e7: i32,
    /// Altitude above mean sea level [mm].
    pub alt_mm: i32,
    /// Horizontal / vertical dilution of precision × 100 (HIL_GPS eph/epv).
    pub eph_cm: u16,
    pub epv_cm: u16,
    /// Ground speed [cm/s].
    pub vel_cm_s: u16,
    pub vn_cm_s: i16,
    pub ve_cm_s: i16,
    pub vd_cm_s: i16,
    /// Course over ground [cdeg], 0..35999.
    pub cog_cdeg: u16,
    pub satellites_visible: u8,
}

/// Everything the plant reports at one IMU instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorFrame {
    /// Plant clock at the IMU sample [µs]; in simulation this is the daemon's clock (lockstep).
    pub time_us: u64,
    pub imu: ImuSample,
    /// Magnetometer in B [gauss], when a new sample is available.
    pub mag_b_gauss: Option<[f32; 3]>,
    pub baro: Option<BaroSample>,
    /// A GPS fix that became available since the previous frame.
    pub gps: Option<GpsFix>,
    /// Main rotor speed reading [rpm] (RPM sensor), when a new one is available (RAW_RPM on a
    /// HIL link).
    pub rpm: Option<f32>,
}

/// Servo commands, normalised to [−1, 1] (HIL_ACTUATOR_CONTROLS controls[0..3]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorCmd {
    /// Lateral cyclic δlat (positive rolls right).
    pub d_lat: f32,
    /// Longitudinal cyclic δlon (positive pitches nose up).
    pub d_lon: f32,
    /// Collective δcol (positive increases thrust, i.e. climbs in regular flight).
    pub d_col: f32,
    /// Tail rotor / yaw δyaw (positive yaws right).
    pub d_yaw: f32,
    /// Motor / engine throttle in [0, 1] to the governor (HIL_ACTUATOR_CONTROLS controls[7], the
    /// heli motor channel; ArduPilot's RSC output). `None`: the board has no motor channel and the
    /// plant's ideal governor holds the nominal rotor speed (the thesis model).
    pub motor: Option<f32>,
}

impl ActuatorCmd {
    /// Servos centred, motor output off: what a board sends before its first control step.
    pub const POWER_UP: ActuatorCmd = ActuatorCmd { d_lat: 0.0, d_lon: 0.0, d_col: 0.0, d_yaw: 0.0, motor: Some(0.0) };

    pub fn as_array(&self) -> [f32; 4] {
        [self.d_lat, self.d_lon, self.d_col, self.d_yaw]
    }
    pub fn from_array(a: [f32; 4]) -> Self {
        Self { d_lat: a[0], d_lon: a[1], d_col: a[2], d_yaw: a[3], motor: None }
    }
}

/// The true state of a simulated plant (SIM_STATE / HIL_STATE_QUATERNION, tests).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TruthState {
    pub time_us: u64,
    /// Position relative to home in the earth frame E (NED) [m].
    pub pos_ned_m: [f64; 3],
    pub vel_ned_m_s: [f64; 3],
    /// Attitude quaternion q_EB (rotates B vectors into E), scalar first [w, x, y, z].
    pub q_eb: [f64; 4],
    pub omega_b_rad_s: [f64; 3],
    /// Specific force in B [m/s²] (what an ideal accelerometer reads).
    pub accel_b_m_s2: [f64; 3],
    /// Geodetic position: latitude, longitude [deg], altitude above MSL [m].
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_msl_m: f64,
    /// Main rotor thrust along −zB [N] (negative in inverted flight).
    pub thrust_n: f64,
    /// True when the skids touch the ground.
    pub on_ground: bool,
}
