//! Servos: saturation to ±limit, transport delay, slew-rate limit (params.servo), updated once per
//! integration step and held constant over it.

use akro_params::ServoParams;

#[derive(Debug, Clone, PartialEq)]
pub struct Servos {
    limit: f64,
    max_step: f64,
    /// Ring buffer of saturated commands, `delay` integration steps long.
    delay_line: Vec<[f64; 4]>,
    head: usize,
    /// Current servo positions (δlat, δlon, δcol, δyaw).
    pub pos: [f64; 4],
}

impl Servos {
    /// `h_s`: the integration step.
    pub fn new(p: &ServoParams, h_s: f64) -> Self {
        let n = (p.delay_s / h_s).round() as usize;
        Self { limit: p.limit, max_step: p.rate_limit_per_s * h_s, delay_line: vec![[0.0; 4]; n], head: 0, pos: [0.0; 4] }
    }

    /// Puts every servo at rest at `pos` with the same command in the delay line.
    pub fn reset(&mut self, pos: [f64; 4]) {
        let pos = pos.map(|x| x.clamp(-self.limit, self.limit));
        self.delay_line.iter_mut().for_each(|s| *s = pos);
        self.pos = pos;
    }

    /// One integration step with command `cmd` (finite, checked by the caller).
    #[inline]
    pub fn update(&mut self, cmd: [f64; 4]) -> [f64; 4] {
        let sat = cmd.map(|x| x.clamp(-self.limit, self.limit));
        let target = if self.delay_line.is_empty() {
            sat
        } else {
            let out = self.delay_line[self.head];
            self.delay_line[self.head] = sat;
            self.head += 1;
            if self.head == self.delay_line.len() {
                self.head = 0;
            }
            out
        };
        for (pos, t) in self.pos.iter_mut().zip(target) {
            *pos += (t - *pos).clamp(-self.max_step, self.max_step);
        }
        self.pos
    }

    /// Number of integration steps of transport delay.
    pub fn delay_steps(&self) -> usize {
        self.delay_line.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use akro_params::HeliParams;

    #[test]
    fn saturation_delay_and_rate_limit() {
        let p = HeliParams::akroheli().servo;
        let mut s = Servos::new(&p, 0.002);
        assert_eq!(s.delay_steps(), 10);
        // The command appears after 20 ms, then moves at 10 /s = 0.02 per step, up to +1.
        for _ in 0..10 {
            assert_eq!(s.update([5.0, 0.0, 0.0, 0.0])[0], 0.0);
        }
        assert!((s.update([5.0, 0.0, 0.0, 0.0])[0] - 0.02).abs() < 1e-12);
        for _ in 0..200 {
            s.update([5.0, 0.0, 0.0, 0.0]);
        }
        assert_eq!(s.pos[0], 1.0);
    }
}
