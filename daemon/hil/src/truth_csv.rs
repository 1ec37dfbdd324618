//! Truth log: one `TruthState` per plant step as a CSV line, written by whichever side owns the
//! plant (`akrod --sim --truth-csv`, `sim-plant --truth-csv`), so that two runs can be compared
//! bit for bit. Numbers are printed in Rust's shortest round-trip form: equal text ⇔ equal bits.

use akro_frames::TruthState;

/// The header line (no newline).
pub const HEADER: &str = "time_us,pos_n_m,pos_e_m,pos_d_m,vel_n_m_s,vel_e_m_s,vel_d_m_s,q_w,q_x,q_y,q_z,\
p_rad_s,q_rad_s,r_rad_s,acc_x_m_s2,acc_y_m_s2,acc_z_m_s2,lat_deg,lon_deg,alt_msl_m,thrust_n,on_ground";

/// One line (no newline) in the order of [`HEADER`].
pub fn row(t: &TruthState) -> String {
    let mut s = t.time_us.to_string();
    let nums = t
        .pos_ned_m
        .iter()
        .chain(&t.vel_ned_m_s)
        .chain(&t.q_eb)
        .chain(&t.omega_b_rad_s)
        .chain(&t.accel_b_m_s2)
        .chain([&t.lat_deg, &t.lon_deg, &t.alt_msl_m, &t.thrust_n]);
    for x in nums {
        s.push(',');
        s.push_str(&x.to_string());
    }
    s.push_str(if t.on_ground { ",1" } else { ",0" });
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_round_trip_every_bit() {
        let t = TruthState {
            time_us: 123_456_789,
            pos_ned_m: [0.1 + 0.2, -1e-300, 5e300],
            vel_ned_m_s: [f64::MIN_POSITIVE, -0.0, 1.0 / 3.0],
            q_eb: [0.7071067811865476, 1e-17, -0.7071067811865475, 0.0],
            omega_b_rad_s: [2.12, -2.12, std::f64::consts::PI],
            accel_b_m_s2: [0.0, 0.0, -9.80665],
            lat_deg: 47.397742,
            lon_deg: 8.545594,
            alt_msl_m: 488.0,
            thrust_n: -123.456,
            on_ground: true,
        };
        let line = row(&t);
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), HEADER.split(',').count());
        assert_eq!(f[0], "123456789");
        assert_eq!(f[21], "1");
        let back: Vec<f64> = f[1..21].iter().map(|x| x.parse().unwrap()).collect();
        let orig: Vec<f64> = t.pos_ned_m.iter().chain(&t.vel_ned_m_s).chain(&t.q_eb).chain(&t.omega_b_rad_s).chain(&t.accel_b_m_s2).chain([&t.lat_deg, &t.lon_deg, &t.alt_msl_m, &t.thrust_n]).copied().collect();
        for (a, b) in back.iter().zip(&orig) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
        }
        // One ulp apart prints differently.
        let mut u = t;
        u.pos_ned_m[0] = f64::from_bits(t.pos_ned_m[0].to_bits() + 1);
        assert_ne!(row(&u), line);
    }
}
