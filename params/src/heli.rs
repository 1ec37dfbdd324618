//! The declaration of every airframe parameter: name, unit, range, meaning. The macro generates
//! one struct per section, `HeliParams`, the loader specification and generic get/set access
//! (used by Monte Carlo perturbation and identification tools).

use crate::loader::{load_values, KeySpec, LoadError, SectionSpec};

macro_rules! declare_params {
    ($( $sec:ident : $Sec:ident { $( $key:ident : $unit:literal, [$min:expr, $max:expr], $doc:literal; )* } )*) => {
        $(
            #[doc = concat!("Section `[", stringify!($sec), "]` of the airframe parameter file.")]
            #[derive(Debug, Clone, PartialEq)]
            pub struct $Sec {
                $( #[doc = $doc] #[doc = concat!("\n\nUnit: `", $unit, "`.")] pub $key: f64, )*
            }
        )*

        /// Every airframe parameter of the AkroHeli (thesis app. B and NOTES §1).
        #[derive(Debug, Clone, PartialEq)]
        pub struct HeliParams { $( pub $sec: $Sec, )* }

        /// The declaration the loader checks files against.
        pub const SPEC: &[SectionSpec] = &[
            $( SectionSpec { name: stringify!($sec), keys: &[
                $( KeySpec { name: stringify!($key), unit: $unit, min: $min, max: $max, doc: $doc }, )*
            ] }, )*
        ];

        impl HeliParams {
            /// Parses and validates a parameter file (see the crate docs for the format).
            pub fn from_toml_str(text: &str) -> Result<Self, LoadError> {
                let v = load_values(text, SPEC)?;
                Ok(Self { $( $sec: $Sec { $( $key: v[stringify!($sec)][stringify!($key)], )* }, )* })
            }

            /// All values as `(section, key, value)` in declaration order.
            pub fn values(&self) -> Vec<(&'static str, &'static str, f64)> {
                let mut out = Vec::new();
                $( $( out.push((stringify!($sec), stringify!($key), self.$sec.$key)); )* )*
                out
            }

            /// Sets one value by name, with the same range check as the loader.
            pub fn set(&mut self, section: &str, key: &str, value: f64) -> Result<(), LoadError> {
                let spec = Self::spec(section, key)
                    .ok_or_else(|| LoadError::UnknownKey(format!("{section}.{key}")))?;
                if !(value >= spec.min && value <= spec.max) {
                    return Err(LoadError::OutOfRange {
                        key: format!("{section}.{key}"), value, min: spec.min, max: spec.max, unit: spec.unit,
                    });
                }
                $( $( if section == stringify!($sec) && key == stringify!($key) { self.$sec.$key = value; } )* )*
                Ok(())
            }

            /// The declaration of one key.
            pub fn spec(section: &str, key: &str) -> Option<&'static KeySpec> {
                SPEC.iter().find(|s| s.name == section)?.keys.iter().find(|k| k.name == key)
            }
        }
    };
}

declare_params! {
    body: BodyParams {
        mass_kg: "kg", [0.5, 100.0], "Mass of the helicopter m (app. B.1).";
        ixx_kg_m2: "kg m^2", [0.001, 10.0], "Roll moment of inertia (chosen: X-Cell 60 scaled to 6.75 kg, NOTES §1).";
        iyy_kg_m2: "kg m^2", [0.001, 10.0], "Pitch moment of inertia (chosen, NOTES §1).";
        izz_kg_m2: "kg m^2", [0.001, 10.0], "Yaw moment of inertia (chosen, NOTES §1).";
    }
    rotor: RotorParams {
        a0_per_rad: "1/rad", [1.0, 10.0], "Main rotor blade lift curve slope a0 (app. B.1).";
        chord_m: "m", [0.01, 0.5], "Main rotor blade chord c (app. B.1).";
        solidity: "-", [0.001, 0.5], "Main rotor solidity s (app. B.1).";
        blade_area_m2: "m^2", [0.001, 2.0], "Main rotor blade area Ab (app. B.1).";
        disc_area_m2: "m^2", [0.1, 20.0], "Main rotor disc area Amr (app. B.1).";
        blades: "-", [1.0, 8.0], "Number of main rotor blades Nb (app. B.1).";
        radius_m: "m", [0.1, 5.0], "Main rotor radius Rmr (app. B.1).";
        omega_rad_s: "rad/s", [10.0, 1000.0], "Main rotor speed Ωmr (app. B.1).";
        tail_radius_m: "m", [0.01, 1.0], "Tail rotor radius Rtr (app. B.1).";
        tail_disc_area_m2: "m^2", [0.001, 1.0], "Tail rotor disc area Atr (app. B.1).";
        k_col_rad: "rad", [0.01, 1.0], "Collective mapping θ0 = K_col·δcol (derived, NOTES §1: matches −Zδcol/Zaz).";
        thrust_lag_s: "s", [0.0, 0.5], "First-order thrust lag τ = 1/|Zaz| (derived, NOTES §1).";
    }
    roll: RollParams {
        lp: "1/s", [-1000.0, 0.0], "Roll damping Lp (app. B.2.1, eq. 4.83).";
        l_beta1s: "1/s^2", [0.0, 100000.0], "Flapping-to-roll moment Lβ1s (app. B.2.1).";
        a_beta1s: "1/s", [-1000.0, 1000.0], "Lateral flapping coefficient Aβ1s, signed as in NOTES §1 (app. B.2.1).";
        a_dlat_star: "rad/s", [0.0, 100.0], "Lateral input gain A*δlat at zero speed (app. B.2.1, eq. 4.84).";
        k_up: "s/m", [0.0, 1.0], "Velocity dependence of Aδlat on |uB| (app. B.2.1, eq. 4.84).";
        k_vp: "s/m", [0.0, 1.0], "Velocity dependence of Aδlat on |vB| (app. B.2.1, eq. 4.84).";
    }
    pitch: PitchParams {
        mq: "1/s", [-1000.0, 0.0], "Pitch damping Mq (app. B.2.2, eq. 4.87).";
        m_beta1c: "1/s^2", [0.0, 100000.0], "Flapping-to-pitch moment Mβ1c (app. B.2.2).";
        b_beta1c: "1/s", [-1000.0, 1000.0], "Longitudinal flapping coefficient Bβ1c, signed as in NOTES §1 (app. B.2.2).";
        b_dlon_star: "rad/s", [0.0, 100.0], "Longitudinal input gain B*δlon at zero speed (app. B.2.2, eq. 4.88).";
        k_uq: "s/m", [0.0, 1.0], "Velocity dependence of Bδlon on |uB| (app. B.2.2, eq. 4.88).";
        k_vq: "s/m", [0.0, 1.0], "Velocity dependence of Bδlon on |vB| (app. B.2.2, eq. 4.88).";
    }
    yaw: YawParams {
        a11: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a11 (app. B.2.4, eq. 4.91).";
        a12: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a12 (app. B.2.4).";
        a13: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a13 (app. B.2.4).";
        a21: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a21 (app. B.2.4).";
        a22: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a22 (app. B.2.4).";
        a23: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a23 (app. B.2.4).";
        a31: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a31 (app. B.2.4).";
        a32: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a32 (app. B.2.4).";
        a33: "1/s", [-1000.0, 1000.0], "Yaw grey-box model entry a33 (app. B.2.4).";
        b1: "rad/s^2", [-10000.0, 10000.0], "Yaw input gain b1 onto ṙ per unit δyaw (app. B.2.4).";
        b2: "1/s", [-10000.0, 10000.0], "Yaw input gain b2 onto the stabiliser state xyaw1 (app. B.2.4).";
        b3: "1/s", [-10000.0, 10000.0], "Yaw input gain b3 onto the stabiliser state xyaw2 (app. B.2.4).";
    }
    heave: HeaveParams {
        zw: "1/s^2", [-10000.0, 0.0], "Heave model Zw (app. B.2.3, eq. 4.92).";
        zaz: "1/s", [-1000.0, 0.0], "Heave model Zaz (app. B.2.3, eq. 4.92).";
        zdcol: "m/s^3", [-100000.0, 0.0], "Heave model Zδcol per unit collective (app. B.2.3, eq. 4.92).";
    }
    tilt: TiltParams {
        c1_fwd: "rad s/m", [-1.0, 1.0], "Tilt-angle law, forward, linear coefficient (app. B.3, eq. 5.16).";
        c2_fwd: "rad s^2/m^2", [-1.0, 1.0], "Tilt-angle law, forward, quadratic coefficient (app. B.3).";
        c1_bwd: "rad s/m", [-1.0, 1.0], "Tilt-angle law, backward, linear coefficient (app. B.3, eq. 5.17).";
        c2_bwd: "rad s^2/m^2", [-1.0, 1.0], "Tilt-angle law, backward, quadratic coefficient (app. B.3).";
        c1_swd: "rad s/m", [-1.0, 1.0], "Tilt-angle law, sideways, linear coefficient (app. B.3, eq. 5.18).";
        c2_swd: "rad s^2/m^2", [-1.0, 1.0], "Tilt-angle law, sideways, quadratic coefficient (app. B.3).";
    }
    servo: ServoParams {
        limit: "-", [0.1, 1.0], "Servo command saturation ±limit (normalised units).";
        rate_limit_per_s: "1/s", [0.5, 1000.0], "Servo slew-rate limit in normalised units per second (chosen).";
        delay_s: "s", [0.0, 0.1], "Servo transport delay (chosen, ≤ 20 ms, NOTES §1).";
    }
    atmosphere: AtmosphereParams {
        altitude_m: "m", [-500.0, 6000.0], "Altitude of the ISA atmosphere used by the rotor model (app. B.4).";
    }
    sensors: SensorParams {
        imu_rate_hz: "Hz", [10.0, 1000.0], "IMU sample rate (thesis ch. 2: 50 Hz).";
        gyro_range_rad_s: "rad/s", [0.5, 40.0], "Gyro saturation ± (thesis ch. 2: 2.12 rad/s).";
        gyro_noise_rad_s: "rad/s", [0.0, 1.0], "Gyro white noise σ per sample (chosen, NOTES §1).";
        gyro_bias_rw_rad_s_sqrt_s: "rad/s/sqrt(s)", [0.0, 0.1], "Gyro bias random walk (chosen, NOTES §1).";
        gyro_bias_init_rad_s: "rad/s", [0.0, 0.5], "Gyro turn-on bias σ (chosen).";
        accel_range_m_s2: "m/s^2", [10.0, 2000.0], "Accelerometer saturation ± (thesis ch. 2: 10 g).";
        accel_noise_m_s2: "m/s^2", [0.0, 5.0], "Accelerometer white noise σ per sample (chosen, NOTES §1).";
        accel_bias_rw_m_s2_sqrt_s: "m/s^2/sqrt(s)", [0.0, 0.1], "Accelerometer bias random walk (chosen).";
        accel_bias_init_m_s2: "m/s^2", [0.0, 2.0], "Accelerometer turn-on bias σ (chosen).";
        gps_rate_hz: "Hz", [0.1, 20.0], "GPS fix rate (thesis ch. 2: 1 Hz).";
        gps_h_noise_m: "m", [0.0, 50.0], "GPS horizontal white noise σ per axis (chosen, NOTES §1).";
        gps_h_bias_m: "m", [0.0, 50.0], "GPS horizontal Gauss-Markov bias σ per axis (chosen, NOTES §1).";
        gps_bias_tau_s: "s", [1.0, 10000.0], "GPS bias correlation time (chosen, NOTES §1).";
        gps_v_noise_m: "m", [0.0, 50.0], "GPS vertical white noise σ (chosen, NOTES §1).";
        gps_vel_noise_m_s: "m/s", [0.0, 5.0], "GPS velocity white noise σ per axis (chosen, NOTES §1).";
        gps_latency_s: "s", [0.0, 1.0], "GPS solution latency (chosen, NOTES §1).";
        gps_aero_rate_rad_s: "rad/s", [0.1, 40.0], "Angular rate above which the GPS solution degrades (chosen; thesis 7.3).";
        gps_aero_step_min_m: "m", [0.0, 100.0], "Smallest position step after aerobatics (thesis 7.3: 5 m).";
        gps_aero_step_max_m: "m", [0.0, 100.0], "Largest position step after aerobatics (thesis 7.3: 10 m).";
        gps_aero_recovery_s: "s", [0.0, 600.0], "Time constant with which the post-aerobatic step decays (chosen).";
        baro_noise_m: "m", [0.0, 10.0], "Barometric altitude white noise σ (chosen, NOTES §1).";
        baro_drift_m_sqrt_s: "m/sqrt(s)", [0.0, 1.0], "Barometric altitude random-walk drift (chosen).";
        mag_noise: "-", [0.0, 1.0], "Magnetometer white noise σ, normalised to the field strength (chosen, NOTES §1).";
        mag_field_gauss: "G", [0.1, 1.0], "Earth field strength at home (chosen: Zurich ≈ 0.48 G).";
        mag_inclination_deg: "deg", [-90.0, 90.0], "Field inclination, positive down (chosen: Zurich ≈ 63.5°).";
        mag_declination_deg: "deg", [-180.0, 180.0], "Field declination, positive east (chosen: Zurich ≈ 3°).";
    }
    ground: GroundParams {
        skid_x_m: "m", [0.05, 1.0], "Half length of the skid contact rectangle along xB (chosen; the body origin is at skid level).";
        skid_y_m: "m", [0.05, 1.0], "Half width of the skid contact rectangle along yB (chosen).";
        omega_n_rad_s: "rad/s", [20.0, 1000.0], "Natural frequency of the skid spring-damper on the total mass (chosen: sag g/ω² = 0.16 mm).";
        damping_ratio: "-", [0.3, 5.0], "Damping ratio of the skid spring-damper (chosen: 1, critical, no bounce).";
        friction_mu: "-", [0.0, 2.0], "Skid–ground Coulomb friction coefficient (chosen: skids on grass).";
    }
    engine: EngineParams {
        rotor_inertia_kg_m2: "kg m^2", [0.001, 10.0], "Rotating inertia at the main shaft: main rotor, flybar, tail rotor and engine through their gear ratios (chosen, see akroheli.toml).";
        cd0: "-", [0.001, 0.1], "Blade profile drag coefficient Cd0 of main and tail rotor (profile power σ·Cd0/8·ρA(ΩR)³, chosen: typical 0.008–0.012).";
        kappa_induced: "-", [1.0, 2.0], "Induced power factor κ (non-uniform inflow, tip losses; chosen: typical 1.15).";
        tail_arm_m: "m", [0.1, 5.0], "Distance main shaft – tail rotor hub (chosen: R + R_tr + clearance).";
        tail_gear_ratio: "-", [0.5, 20.0], "Tail rotor speed / main rotor speed (chosen: typical for this size).";
        tail_solidity: "-", [0.01, 0.5], "Tail rotor solidity σ_tr (chosen: typical for this size).";
        power_max_w: "W", [10.0, 100000.0], "Engine maximum shaft power (thesis ch. 2: 15 cm^3 two-stroke, 3.1 hp).";
        gov_kp_nm_s: "N m s", [0.0, 1000.0], "Governor proportional gain: engine torque per rad/s of rotor speed error (chosen).";
        gov_ti_s: "s", [0.01, 100.0], "Governor integral time (chosen).";
        gov_throttle: "-", [0.05, 1.0], "Throttle at which the governor holds the nominal rotor speed; the set speed is proportional to the throttle (an ESC/governor in governor mode; ArduPilot's H_RSC_SETPOINT).";
        ct_sigma_max: "-", [0.05, 0.5], "Blade loading limit C_T/σ (stall) of the rotor-speed model: |T| ≤ C_T/σ·σρA(ΩR)² (chosen: typical 0.12; 354 N = 5.4 g at the nominal speed, the thesis's ±5 g, ch. 2).";
        rpm_rate_hz: "Hz", [0.1, 1000.0], "Rate of the rotor speed sensor readings (chosen: one per 50 Hz IMU sample at most).";
        rpm_noise_rpm: "rpm", [0.0, 1000.0], "White noise σ of the rotor speed sensor (chosen: magnetic pickup, a few rpm).";
    }
    sim: SimParams {
        rate_hz: "Hz", [50.0, 10000.0], "Integration rate of the simulated plant (RK4); an integer multiple of the control rate.";
    }
}
