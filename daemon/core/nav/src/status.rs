//! Telemetry view of the filter: innovations, test ratios, flags, rejection counters
//! (the content of MAVLink EKF_STATUS_REPORT and ESTIMATOR_STATUS).

/// What the filter is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EkfMode {
    /// Averaging accelerometer and magnetometer for the initial attitude.
    #[default]
    Aligning,
    /// Attitude aligned, waiting for the first GPS fix (position/velocity unknown).
    AttitudeOnly,
    /// GPS aided.
    Navigating,
    /// No GPS position fused for `gps_timeout_s`: inertial dead reckoning.
    DeadReckoning,
    /// No GPS position or velocity fused for `dead_reckoning_max_s` (or σ_h too large):
    /// position invalid until the GPS returns (then reset to it).
    PositionLost,
}

/// Why a measurement or sample was not used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RejectReason {
    /// NaN or ∞ in the sample.
    NotFinite,
    /// A value outside the physically possible range (absurd).
    OutOfRange,
    /// The GPS reports no 3D fix.
    NoFix,
    /// Time of validity older than the delayed-state buffer.
    Stale,
    /// The innovation failed the gate (test ratio > 1).
    InnovationGate,
    /// The filter is not yet in a state to use it (aligning / not initialised).
    NotReady,
    /// The update would have produced a non-finite or non-positive covariance.
    Numerical,
}

/// What happened to one measurement in one tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Outcome {
    /// No such measurement in this frame.
    #[default]
    Absent,
    /// Fused normally.
    Fused,
    /// Fused with inflated noise (glitch recovery or step limiting).
    FusedSoft,
    /// Used to (re)initialise states.
    Initialised,
    Rejected(RejectReason),
}

/// What `Ekf::update` did with each input of the frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TickReport {
    pub imu: Outcome,
    pub gps_pos: Outcome,
    pub gps_vel: Outcome,
    pub baro: Outcome,
    pub mag: Outcome,
}

/// Counters since construction / the last `reset` (telemetry, tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EkfCounters {
    pub ticks: u64,
    /// Frames refused because their time did not advance.
    pub time_faults: u64,
    /// IMU gaps longer than `max_imu_gap_s` (each re-aligns the filter).
    pub imu_gaps: u64,
    /// IMU samples refused (NaN/∞/absurd); the last good sample was held.
    pub imu_rejected: u64,
    /// IMU samples with at least one clipped gyro axis, and how many of them used the rate aid.
    pub gyro_clipped: u64,
    pub gyro_aided: u64,
    pub gps_fused: u64,
    pub gps_bad: u64,
    pub gps_no_fix: u64,
    pub gps_stale: u64,
    pub gps_pos_gated: u64,
    pub gps_vel_gated: u64,
    pub gps_soft: u64,
    /// Changes of the receiver class (fix type 3 ↔ 5 ↔ 6) taken up.
    pub gps_class_changes: u64,
    pub pos_resets: u64,
    pub baro_fused: u64,
    pub baro_bad: u64,
    pub baro_gated: u64,
    /// Baro initialisations that trusted the baro's reference (offset 0 ± `baro_offset_init_m`);
    /// the others took the offset from the GPS height.
    pub baro_referenced: u64,
    pub mag_fused: u64,
    pub mag_bad: u64,
    pub mag_gated: u64,
    /// Covariance repairs (non-finite or negative variance found and reset).
    pub cov_repairs: u64,
    pub alignments: u64,
}

/// Innovations (measurement − prediction) and their variances of the latest fusion of each kind.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Innovations {
    pub gps_pos_ned_m: [f64; 3],
    pub gps_pos_var_m2: [f64; 3],
    pub gps_vel_ned_m_s: [f64; 3],
    pub gps_vel_var: [f64; 3],
    pub baro_m: f64,
    pub baro_var_m2: f64,
    /// Normalised field, body axes.
    pub mag_b: [f64; 3],
    pub mag_var: [f64; 3],
}

/// EKF_STATUS_FLAGS bits (MAVLink common.xml).
pub mod ekf_flags {
    pub const ATTITUDE: u16 = 1;
    pub const VELOCITY_HORIZ: u16 = 2;
    pub const VELOCITY_VERT: u16 = 4;
    pub const POS_HORIZ_REL: u16 = 8;
    pub const POS_HORIZ_ABS: u16 = 16;
    pub const POS_VERT_ABS: u16 = 32;
    pub const POS_VERT_AGL: u16 = 64;
    pub const CONST_POS_MODE: u16 = 128;
    pub const PRED_POS_HORIZ_REL: u16 = 256;
    pub const PRED_POS_HORIZ_ABS: u16 = 512;
    pub const UNINITIALIZED: u16 = 1024;
    pub const GPS_GLITCH: u16 = 32768;
}

/// ESTIMATOR_STATUS_FLAGS bits (MAVLink common.xml, ESTIMATOR_STATUS.flags).
pub mod estimator_flags {
    pub const ATTITUDE: u16 = 1;
    pub const VELOCITY_HORIZ: u16 = 2;
    pub const VELOCITY_VERT: u16 = 4;
    pub const POS_HORIZ_REL: u16 = 8;
    pub const POS_HORIZ_ABS: u16 = 16;
    pub const POS_VERT_ABS: u16 = 32;
    pub const POS_VERT_AGL: u16 = 64;
    pub const CONST_POS_MODE: u16 = 128;
    pub const PRED_POS_HORIZ_REL: u16 = 256;
    pub const PRED_POS_HORIZ_ABS: u16 = 512;
    pub const GPS_GLITCH: u16 = 1024;
    pub const ACCEL_ERROR: u16 = 2048;
}

/// The filter's health for telemetry and failsafes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EkfStatus {
    pub time_us: u64,
    pub mode: EkfMode,
    /// Test ratios ν²/(gate²·S) of the last fusion (max over axes); > 1 means rejected.
    pub vel_test_ratio: f64,
    pub pos_horiz_test_ratio: f64,
    pub pos_vert_test_ratio: f64,
    pub mag_test_ratio: f64,
    pub baro_test_ratio: f64,
    /// Innovation ratios |ν|/√S of the last fusion (max over axes), in σ.
    pub vel_innov_ratio: f64,
    pub pos_horiz_innov_ratio: f64,
    pub pos_vert_innov_ratio: f64,
    pub mag_innov_ratio: f64,
    pub baro_innov_ratio: f64,
    pub innovations: Innovations,
    /// EKF_STATUS_FLAGS bits (see [`ekf_flags`]).
    pub ekf_flags: u16,
    /// ESTIMATOR_STATUS_FLAGS bits (see [`estimator_flags`]).
    pub estimator_flags: u16,
    /// The GPS position is currently failing the gate.
    pub gps_glitch: bool,
    /// A gyro axis is clipped, and whether the commanded-rate aid is in use.
    pub gyro_clipped: bool,
    pub gyro_aided: bool,
    /// Seconds since the last GPS position fusion (∞ before the first).
    pub time_since_gps_s: f64,
    pub counters: EkfCounters,
    pub last_tick: TickReport,
}

impl EkfStatus {
    /// EKF_STATUS_REPORT fields (ArduPilot convention: √ of the test ratios; < 1 is healthy):
    /// (velocity_variance, pos_horiz_variance, pos_vert_variance, compass_variance).
    pub fn ekf_status_report_variances(&self) -> [f32; 4] {
        [
            self.vel_test_ratio.sqrt() as f32,
            self.pos_horiz_test_ratio.sqrt() as f32,
            self.pos_vert_test_ratio.max(self.baro_test_ratio).sqrt() as f32,
            self.mag_test_ratio.sqrt() as f32,
        ]
    }
}
