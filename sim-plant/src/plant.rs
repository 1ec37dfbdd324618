//! The simulated helicopter a controller drives: servos → RK4-integrated model → sensors.

use akro_frames::{ActuatorCmd, SensorFrame, TruthState};
use akro_params::{HeliParams, G_M_S2};

use crate::atmosphere::isa;
use crate::config::{PlantError, SimConfig};
use crate::math::{mat_t_vec, norm, q_norm, q_normalised, q_to_dcm, sub, V3};
use crate::model::{idx, Model, State, N_STATE};
use crate::rotor_speed::Drive;
use crate::sensors::SensorSuite;
use crate::servo::Servos;
use crate::trim::{self, Trim, TrimError};
use crate::wind::Wind;

/// A state to place the helicopter in (tests, starting in the air).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialState {
    pub pos_ned_m: [f64; 3],
    pub vel_ned_m_s: [f64; 3],
    /// q_EB, scalar first; normalised on use.
    pub q_eb: [f64; 4],
    pub omega_b_rad_s: [f64; 3],
}

impl Default for InitialState {
    /// At rest on the ground at home, level, heading north.
    fn default() -> Self {
        Self { pos_ned_m: [0.0; 3], vel_ned_m_s: [0.0; 3], q_eb: [1.0, 0.0, 0.0, 0.0], omega_b_rad_s: [0.0; 3] }
    }
}

/// The simulated AkroHeli.
#[derive(Debug, Clone)]
pub struct Plant {
    model: Model,
    rho_kg_m3: f64,
    cfg: SimConfig,
    h_s: f64,
    steps: u64,
    x: State,
    servos: Servos,
    wind: Wind,
    sensors: SensorSuite,
    /// Warm start of the inflow solution.
    vi: f64,
    accel_b: V3,
    touching: bool,
    /// The motor channel of the last step (`None`: no motor channel, the ideal governor).
    motor: Option<f64>,
    /// The engine has failed (SIM_ENGINE_FAIL, `SimConfig::engine_failure_at_s`): no torque.
    engine_failed: bool,
}

impl Plant {
    /// A plant at rest on the ground at `cfg.home`, servos centred, rotor without thrust.
    pub fn new(params: &HeliParams, cfg: SimConfig) -> Result<Plant, PlantError> {
        crate::config::validate_home(&cfg.home)?;
        cfg.wind.validate().map_err(PlantError::BadConfig)?;
        for f in &cfg.gps_faults {
            f.validate().map_err(PlantError::BadConfig)?;
        }
        let rate = cfg.rate_hz.unwrap_or(params.sim.rate_hz);
        let imu = params.sensors.imu_rate_hz;
        let ratio = rate / imu;
        if !(rate.is_finite() && rate >= imu && rate <= 100_000.0 && (ratio - ratio.round()).abs() < 1e-9) {
            return Err(PlantError::BadConfig(format!("integration rate {rate} Hz must be an integer multiple of the IMU rate {imu} Hz")));
        }
        let gps_rate = cfg.gps_rate_hz.unwrap_or(params.sensors.gps_rate_hz);
        if !(gps_rate.is_finite() && gps_rate > 0.0 && gps_rate <= imu) {
            return Err(PlantError::BadConfig(format!("GPS rate {gps_rate} Hz must be in (0, {imu}] Hz")));
        }
        let h_s = 1.0 / rate;
        let rho = isa(cfg.home.alt_msl_m).density_kg_m3;
        let mut plant = Plant {
            model: Model::new(params, rho, cfg.switches),
            rho_kg_m3: rho,
            h_s,
            steps: 0,
            x: [0.0; N_STATE],
            servos: Servos::new(&params.servo, h_s),
            wind: Wind::new(cfg.wind, cfg.seed),
            sensors: SensorSuite::with_gps_rate(params, cfg.seed, cfg.home, gps_rate).with_gps_faults(cfg.gps_faults.clone()),
            vi: 0.0,
            accel_b: [0.0; 3],
            touching: false,
            motor: None,
            engine_failed: false,
            cfg,
        };
        plant.set_state(&InitialState::default())?;
        Ok(plant)
    }

    /// Advance by dt_s (an integer multiple of 1/rate_hz, typically 1/imu_rate = 20 ms) holding
    /// `cmd`, and return the sensor frame at the end of the interval. IMU values are the mean over
    /// the interval (delta-angle/delta-velocity like a real IMU), then clipped.
    /// NaN/∞ in `cmd` → Err(PlantError::BadActuator) and the state is untouched. If an integration
    /// step would leave the finite numbers (never seen from the physical envelope; e.g. from a
    /// state placed at 1e150 m/s) → Err(PlantError::NonFinite) and the state before the call is kept.
    pub fn step(&mut self, cmd: &ActuatorCmd, dt_s: f64) -> Result<SensorFrame, PlantError> {
        let a = cmd.as_array();
        if !a.iter().all(|v| v.is_finite()) {
            return Err(PlantError::BadActuator(a));
        }
        let n = (dt_s / self.h_s).round();
        if !(dt_s.is_finite() && (1.0..1e9).contains(&n) && (n * self.h_s - dt_s).abs() <= 1e-9 + 1e-6 * self.h_s) {
            return Err(PlantError::BadStep { dt_s, h_s: self.h_s });
        }
        let motor = match cmd.motor {
            Some(m) if !m.is_finite() => return Err(PlantError::BadActuator(a)),
            m => m.map(|v| (v as f64).clamp(0.0, 1.0)),
        };
        let cmd = a.map(|v| v as f64);
        // Last good state: restored if the integration leaves the finite numbers.
        let saved = (self.x, self.servos.clone(), self.wind.clone(), self.vi, self.steps, self.motor, self.engine_failed);
        self.motor = motor;
        let (mut sum_omega, mut sum_f) = ([0.0; 3], [0.0; 3]);
        for _ in 0..n as u64 {
            let servo = self.servos.update(cmd);
            if let Some(t) = self.cfg.engine_failure_at_s {
                self.engine_failed |= self.time_us() as f64 * 1e-6 >= t;
            }
            let drive = self.drive();
            if drive == Drive::Ideal {
                // The ideal governor: the speed is the nominal one (also after a run with the
                // engine, whatever the speed had become).
                self.x[idx::OMEGA_MR] = self.model.rotor_speed.omega_nom_rad_s;
            }
            if !self.wind.is_calm() {
                // The Dryden field is frozen in the mean wind: it passes at the speed relative to
                // the steady wind (not to the gusty air, which would feed the gust back into its
                // own time scale).
                let speed = norm(sub([self.x[3], self.x[4], self.x[5]], self.wind.steady_ned_m_s()));
                self.wind.step(self.h_s, -self.x[2], speed);
            }
            let (x, om, f) = self.model.rk4(&self.x, &servo, drive, self.wind.velocity_ned_m_s(), &mut self.vi, self.h_s);
            if !(x.iter().chain(&om).chain(&f).all(|v| v.is_finite()) && self.vi.is_finite()) {
                let time_us = self.time_us();
                (self.x, self.servos, self.wind, self.vi, self.steps, self.motor, self.engine_failed) = saved;
                return Err(PlantError::NonFinite { time_us });
            }
            self.x = x;
            for i in 0..3 {
                sum_omega[i] += om[i];
                sum_f[i] += f[i];
            }
            self.steps += 1;
        }
        self.refresh_outputs();
        let mean_omega = sum_omega.map(|v| v / n);
        let mean_f = sum_f.map(|v| v / n);
        let truth = self.truth();
        let mut frame = self.sensors.sample(&truth, mean_omega, mean_f);
        frame.rpm = self.sensors.sample_rpm(truth.time_us, self.x[idx::OMEGA_MR]);
        Ok(frame)
    }

    /// The true state now.
    pub fn truth(&self) -> TruthState {
        let x = &self.x;
        let pos = [x[0], x[1], x[2]];
        let (lat, lon, alt) = self.cfg.home.to_geo(pos);
        TruthState {
            time_us: self.time_us(),
            pos_ned_m: pos,
            vel_ned_m_s: [x[3], x[4], x[5]],
            q_eb: [x[6], x[7], x[8], x[9]],
            omega_b_rad_s: [x[10], x[11], x[12]],
            accel_b_m_s2: self.accel_b,
            lat_deg: lat,
            lon_deg: lon,
            alt_msl_m: alt,
            thrust_n: if self.model.thrust_lag_s > 0.0 { x[idx::THRUST] } else { self.model_thrust_qs() },
            on_ground: self.touching,
        }
    }

    /// What turns the rotor now: the ideal governor without a motor channel (unless the engine
    /// failed: then the engine model without torque), else the engine at the motor command.
    fn drive(&self) -> Drive {
        match (self.motor, self.engine_failed) {
            (None, false) => Drive::Ideal,
            (m, failed) => Drive::Engine { throttle: m.unwrap_or(self.model.rotor_speed.set_speed_throttle_nominal()), failed },
        }
    }

    /// Main rotor speed Ω [rad/s].
    pub fn rotor_speed_rad_s(&self) -> f64 {
        self.x[idx::OMEGA_MR]
    }

    /// Torques on the rotor shaft now (engine, main and tail rotor) [N m].
    pub fn shaft_balance(&self) -> crate::rotor_speed::ShaftBalance {
        let mut vi = self.vi;
        self.model.derivative(&self.x, &self.servos.pos, self.drive(), self.wind.velocity_ned_m_s(), &mut vi).1.shaft
    }

    /// Fail the engine (no torque from the next step on) or repair it.
    pub fn set_engine_failed(&mut self, failed: bool) {
        self.engine_failed = failed;
    }

    /// Whether the engine has failed.
    pub fn engine_failed(&self) -> bool {
        self.engine_failed
    }

    /// Plant clock [µs].
    pub fn time_us(&self) -> u64 {
        (self.steps as f64 * self.h_s * 1e6).round() as u64
    }

    /// Place the helicopter in a given state (tests, starting in the air): position/velocity NED,
    /// attitude, body rates; internal rotor/flapping/servo states set to the matching trim.
    ///
    /// Matching trim: flapping at the equilibrium of the given rates (ṗ = q̇ = 0), cyclic and pedal
    /// holding them, yaw-stabiliser states at their steady state, and — in the air — the thrust
    /// whose vertical component carries the weight (regular or inverted by the sign of the body
    /// z axis) with the collective producing it at the given airspeed; on the ground at rest,
    /// servos centred and no thrust.
    pub fn set_state(&mut self, s: &InitialState) -> Result<(), PlantError> {
        let finite = s.pos_ned_m.iter().chain(&s.vel_ned_m_s).chain(&s.q_eb).chain(&s.omega_b_rad_s).all(|v| v.is_finite());
        if !finite {
            return Err(PlantError::BadState(format!("{s:?} is not finite")));
        }
        if (q_norm(s.q_eb) - 1.0).abs() > 0.1 {
            return Err(PlantError::BadState(format!("quaternion {:?} is not of unit norm", s.q_eb)));
        }
        if s.pos_ned_m[2] > 0.01 {
            return Err(PlantError::BadState(format!("position {:?} is below the ground (z > 0)", s.pos_ned_m)));
        }
        let q = q_normalised(s.q_eb);
        let [p, qr, r] = s.omega_b_rad_s;
        let resting = s.pos_ned_m[2] > -0.05 && norm(s.vel_ned_m_s) < 0.01 && norm(s.omega_b_rad_s) < 0.01;
        let mut x = [0.0; N_STATE];
        x[0..3].copy_from_slice(&s.pos_ned_m);
        x[3..6].copy_from_slice(&s.vel_ned_m_s);
        x[6..10].copy_from_slice(&q);
        x[10..13].copy_from_slice(&s.omega_b_rad_s);
        let mut servo = [0.0; 4];
        let mut vi = 0.0;
        // At rest the rotor stands; in the air it turns at the nominal speed.
        x[idx::OMEGA_MR] = if resting { 0.0 } else { self.model.rotor_speed.omega_nom_rad_s };
        if !resting {
            let m = &self.model;
            let r_eb = q_to_dcm(q);
            let v_air_b = mat_t_vec(&r_eb, sub(s.vel_ned_m_s, self.wind.velocity_ned_m_s()));
            let (a_lat, b_lon) = m.input_gains(v_air_b[0], v_air_b[1]);
            let (lp, l_b1s, a_b1s) = m.roll_coefficients();
            let (mq, m_b1c, b_b1c) = m.pitch_coefficients();
            // ṗ = 0: Lβ1s·β1s = −Lp·p; β̇1s = 0: Aδlat·δlat = p − Aβ1s·β1s (same for pitch).
            x[idx::BETA1S] = -lp * p / l_b1s;
            x[idx::BETA1C] = -mq * qr / m_b1c;
            servo[0] = (p - a_b1s * x[idx::BETA1S]) / a_lat;
            servo[1] = (qr - b_b1c * x[idx::BETA1C]) / b_lon;
            let (x1, x2, d_yaw) = yaw_steady_state(&m.yaw_a, &m.yaw_b, r);
            x[idx::XYAW1] = x1;
            x[idx::XYAW2] = x2;
            servo[3] = d_yaw;
            // Thrust whose vertical component carries the weight (tilt up to 60°).
            let sign = if r_eb[2][2] >= 0.0 { 1.0 } else { -1.0 };
            let weight = m.mass_kg * G_M_S2 / r_eb[2][2].abs().max(0.5);
            let (d_col, thrust, v) = collective_for_thrust(m, sign * weight, v_air_b);
            servo[2] = d_col;
            x[idx::THRUST] = thrust;
            vi = v;
            if !servo.iter().all(|v| v.is_finite() && v.abs() <= 1.0) {
                return Err(PlantError::BadState(format!("the matching trim {servo:?} exceeds the servo range")));
            }
        }
        self.x = x;
        self.vi = vi;
        self.servos.reset(servo);
        if !resting {
            // The governor's integrator at the torque the rotors take: with the motor at the
            // governed throttle the speed starts steady.
            let mut v = self.vi;
            let (_, aux) = self.model.derivative(&self.x, &self.servos.pos, Drive::Ideal, self.wind.velocity_ned_m_s(), &mut v);
            self.x[idx::GOV_I] = aux.shaft.q_engine_nm;
        }
        self.refresh_outputs();
        Ok(())
    }

    /// Hover trim at this plant's air density (the home altitude).
    pub fn hover_trim(&self, inverted: bool) -> Result<Trim, TrimError> {
        self.level_flight_trim(0.0, [1.0, 0.0], inverted)
    }

    /// Level-flight trim at this plant's air density (see [`trim::level_flight_trim`]).
    pub fn level_flight_trim(&self, speed_m_s: f64, dir_b: [f64; 2], inverted: bool) -> Result<Trim, TrimError> {
        let mut m = self.model.clone();
        m.switches.ground = false;
        trim::solve_level(&m, self.rho_kg_m3, speed_m_s, dir_b, inverted)
    }

    /// Change the sensor noise levels from the next step on (akrod's SIM_* parameters).
    pub fn set_sensor_noise(&mut self, n: &crate::sensors::SensorNoise) -> Result<(), PlantError> {
        self.sensors.set_noise(n)
    }

    /// Switch the GPS receiver class (SIM_GPS_TYPE, `sim-plant --gps-type`) from the next fix on.
    pub fn set_gps_type(&mut self, t: akro_params::GpsType) {
        self.sensors.set_gps_type(t);
    }

    /// The sensor models (true biases for estimator tests).
    pub fn sensors(&self) -> &SensorSuite {
        &self.sensors
    }

    /// Current servo positions (δlat, δlon, δcol, δyaw) after saturation, delay and rate limit.
    pub fn servo_positions(&self) -> [f64; 4] {
        self.servos.pos
    }

    /// Flapping angles (β1s, β1c) and yaw-stabiliser states (x_yaw1, x_yaw2).
    pub fn rotor_states(&self) -> [f64; 4] {
        [self.x[idx::BETA1S], self.x[idx::BETA1C], self.x[idx::XYAW1], self.x[idx::XYAW2]]
    }

    /// Air density of the rotor model [kg/m³].
    pub fn air_density_kg_m3(&self) -> f64 {
        self.rho_kg_m3
    }

    /// Integration step [s].
    pub fn step_size_s(&self) -> f64 {
        self.h_s
    }

    /// Air velocity (steady wind + gust) in NED [m/s].
    pub fn wind_ned_m_s(&self) -> [f64; 3] {
        self.wind.velocity_ned_m_s()
    }

    fn model_thrust_qs(&self) -> f64 {
        let mut vi = self.vi;
        let (_, aux) = self.model.derivative(&self.x, &self.servos.pos, self.drive(), self.wind.velocity_ned_m_s(), &mut vi);
        aux.thrust_qs_n
    }

    /// Specific force and contact flag at the current state.
    fn refresh_outputs(&mut self) {
        let mut vi = self.vi;
        let (_, aux) = self.model.derivative(&self.x, &self.servos.pos, self.drive(), self.wind.velocity_ned_m_s(), &mut vi);
        self.accel_b = aux.specific_force_b;
        self.touching = aux.touching;
    }
}

/// Steady state of the yaw model at rate r: A·[r, x1, x2] + b·δ = 0 for (x1, x2, δ) (Cramer).
fn yaw_steady_state(a: &[[f64; 3]; 3], b: &[f64; 3], r: f64) -> (f64, f64, f64) {
    let m = [[a[0][1], a[0][2], b[0]], [a[1][1], a[1][2], b[1]], [a[2][1], a[2][2], b[2]]];
    let rhs = [-a[0][0] * r, -a[1][0] * r, -a[2][0] * r];
    let det3 = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det3(&m);
    let col = |k: usize| {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = rhs[i];
        }
        det3(&mk) / d
    };
    (col(0), col(1), col(2))
}

/// Collective giving quasi-static thrust `thrust_n` at body air velocity `v_air_b`: the inflow
/// follows from momentum (eq. 4.64) alone, then eq. 4.59 is linear in θ0.
fn collective_for_thrust(m: &Model, thrust_n: f64, v_air_b: V3) -> (f64, f64, f64) {
    let rt = &m.rotor;
    let v2 = v_air_b[0] * v_air_b[0] + v_air_b[1] * v_air_b[1];
    let mut vi: f64 = thrust_n.signum() * (thrust_n.abs() / rt.two_rho_a).sqrt();
    for _ in 0..50 {
        let s = (v2 + vi * vi).sqrt();
        let f = rt.two_rho_a * vi * s - thrust_n;
        let df = rt.two_rho_a * (s + if s > 0.0 { vi * vi / s } else { 0.0 });
        if df <= 0.0 {
            break;
        }
        let step = f / df;
        vi -= step;
        if step.abs() < 1e-13 * (1.0 + vi.abs()) {
            break;
        }
    }
    // T = k(ΩRθ0/3 + w/2) − ½k·vi  ⇒  θ0.
    let theta0 = ((thrust_n + 0.5 * rt.k_bet * vi) / rt.k_bet - 0.5 * v_air_b[2]) * 3.0 / rt.tip_speed_m_s;
    (theta0 / rt.k_col_rad, thrust_n, vi)
}
