//! Steady level-flight collective vs speed from the nominal-control model (development aid).
use akro_params::HeliParams;
use akro_traj::*;
fn main() {
    let p = HeliParams::akroheli();
    let c = NominalControls::new(&p);
    for v in [0.0, 5.0, 10.0, 15.0, 18.0, 20.0, 22.0, 25.0, 29.0, 35.0] {
        let a = tilt_angle_rad(&p.tilt, 0.0, v);
        let f = 9.80665 / a.cos();
        let vb = [v * a.cos(), 0.0, v * a.sin()];
        println!("{v:5.1} m/s tilt {a:.3} rad  w_B {:.2}  δcol {:.3}", vb[2], c.delta_col(f, vb));
    }
}
