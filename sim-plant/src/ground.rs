//! Ground contact of the skids on flat ground at NED z = 0: four contact points, each a stiff,
//! critically damped spring-damper that only acts while the point is below the ground, with
//! regularised Coulomb friction.
//!
//! Chosen (the thesis has no ground model; values in `params.ground`): contact points at
//! (±skid_x, ±skid_y, 0) in B, i.e. the body origin is at skid level, so the helicopter rests at
//! z = 0 (sag g/ω²: 0.16 mm at ω = 250 rad/s; ω·h = 0.5 at 500 Hz keeps RK4 stable and accurate),
//! damping ratio 1 (no bounce on touchdown), friction μ regularised by a 20 ms viscous slope
//! below sliding.

use akro_params::GroundParams;

use crate::math::{add, cross, mat_t_vec, mat_vec, V3};

const FRICTION_TAU_S: f64 = 0.02;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// Points of the skids in B [m].
    pub contacts_b: [V3; 4],
    /// Farther than this above the ground no contact point can touch [m].
    pub reach_m: f64,
    mu: f64,
    k_n_m: f64,
    c_n_s_m: f64,
    c_t_n_s_m: f64,
}

/// Contact force and moment about the body origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact {
    pub force_ned_n: V3,
    pub moment_b_nm: V3,
    pub touching: bool,
}

impl Ground {
    pub fn new(g: &GroundParams, mass_kg: f64) -> Self {
        let (x, y) = (g.skid_x_m, g.skid_y_m);
        let per_point = mass_kg / 4.0;
        Self {
            contacts_b: [[x, y, 0.0], [x, -y, 0.0], [-x, y, 0.0], [-x, -y, 0.0]],
            reach_m: x.hypot(y) + 1e-3,
            mu: g.friction_mu,
            k_n_m: per_point * g.omega_n_rad_s * g.omega_n_rad_s,
            c_n_s_m: 2.0 * g.damping_ratio * g.omega_n_rad_s * per_point,
            c_t_n_s_m: per_point / FRICTION_TAU_S,
        }
    }

    /// Contact of the skids for body position/velocity (NED), attitude R_EB and rate ω_B.
    #[inline]
    pub fn contact(&self, pos_ned: V3, vel_ned: V3, r_eb: &[[f64; 3]; 3], omega_b: V3) -> Contact {
        let mut out = Contact::default();
        if pos_ned[2] < -self.reach_m {
            return out;
        }
        let mut moment_ned = [0.0; 3];
        for r_b in self.contacts_b {
            // Depth first (one row of R): most points are clear of the ground most of the time.
            let depth = pos_ned[2] + r_eb[2][0] * r_b[0] + r_eb[2][1] * r_b[1] + r_eb[2][2] * r_b[2];
            if depth <= 0.0 {
                continue;
            }
            let r_e = mat_vec(r_eb, r_b);
            let v_pt = add(vel_ned, mat_vec(r_eb, cross(omega_b, r_b)));
            // The damper acts in both directions while the skid touches (a skid gear is a
            // spring-damper between body and skid): a clamped, push-only damper would release the
            // body with 13.5 % restitution at the end of a critically damped impact.
            let normal = self.k_n_m * depth + self.c_n_s_m * v_pt[2];
            out.touching = true;
            let (vx, vy) = (v_pt[0], v_pt[1]);
            let speed = (vx * vx + vy * vy).sqrt();
            let friction = (self.c_t_n_s_m * speed).min(self.mu * normal.max(0.0));
            let (fx, fy) = if speed > 1e-12 { (-friction * vx / speed, -friction * vy / speed) } else { (0.0, 0.0) };
            let f = [fx, fy, -normal];
            out.force_ned_n = add(out.force_ned_n, f);
            moment_ned = add(moment_ned, cross(r_e, f));
        }
        out.moment_b_nm = mat_t_vec(r_eb, moment_ned);
        out
    }
}
