//! Touchdown in every heading: the helicopter lands, disarms and stays upright on its skids.
//! (Regression: after touchdowns heading east the plant rolled onto its side and kept spinning.)

use akro_lockstep::{items::*, Sim};

fn quat_roll_pitch(q: [f64; 4]) -> (f64, f64) {
    let [w, x, y, z] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

#[test]
fn lands_upright_in_every_heading() {
    for (k, yaw_deg) in [0.0f32, 90.0, 180.0, 270.0, 45.0].into_iter().enumerate() {
        let mut sim = Sim::new(40 + k as u64).unwrap();
        sim.wait_nav_ready(60.0).unwrap();
        let wp = [20.0 * (yaw_deg as f64).to_radians().cos(), 20.0 * (yaw_deg as f64).to_radians().sin(), -10.0];
        let mission = vec![
            takeoff(0, 10.0),
            waypoint(1, wp, 0.0, yaw_deg),
            land(2, [wp[0], wp[1], 0.0]),
        ];
        sim.fly_mission(mission, 120.0).unwrap();
        sim.run_seconds(10.0);
        let t = sim.truth();
        let (roll, pitch) = quat_roll_pitch(t.q_eb);
        let rate = t.omega_b_rad_s.iter().map(|w| w * w).sum::<f64>().sqrt();
        println!("heading {yaw_deg}: roll {roll:.3} pitch {pitch:.3} |omega| {rate:.3} on_ground {} armed {}", t.on_ground, sim.status().armed);
        assert!(t.on_ground, "heading {yaw_deg}: not on the ground");
        assert!(!sim.status().armed, "heading {yaw_deg}: still armed");
        assert!(roll.abs() < 0.15 && pitch.abs() < 0.15, "heading {yaw_deg}: tipped over: roll {roll:.3} pitch {pitch:.3}");
        assert!(rate < 0.05, "heading {yaw_deg}: still rotating at {rate:.3} rad/s");
    }
}
