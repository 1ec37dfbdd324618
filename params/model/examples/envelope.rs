//! Prints the level-flight collective over speed, the level-flight speed limit and the descent
//! angles the aerobatic entry speeds need (the figures of the akro-model docs).
use akro_model::HeliModel;
use akro_params::HeliParams;

fn main() {
    let m = HeliModel::at_params_altitude(&HeliParams::akroheli());
    for v in [0.0, 5.0, 10.0, 15.0, 18.0, 20.0, 22.0, 25.0, 29.0, 35.0] {
        let s = m.steady_flight(v, 0.0, false).unwrap();
        println!("level {v:5.1} m/s: d_col {:.3} tilt {:.3} rad", s.d_col, s.tilt_rad);
    }
    for lim in [0.9, 1.0] {
        println!("level speed limit for |d_col| <= {lim}: {:.2} m/s", m.level_speed_limit_m_s(lim).unwrap());
    }
    for v in [19.0, 22.0, 25.0, 29.0, 35.0] {
        println!("{v} m/s: min descent angle for 0.9: {:?}", m.min_descent_angle_rad(v, 0.9).unwrap());
    }
}
