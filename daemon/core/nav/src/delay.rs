//! Delayed-horizon buffer: the inertial position/velocity increments accumulated since a past
//! time, so that a latent GPS fix is compared with the state at its time of validity.
//!
//! Stored are the running sums S_p = Σ Δp, S_v = Σ Δv of the strapdown propagation only
//! (corrections do not enter), so x̂(t_d) = x̂(t) − (S(t) − S(t_d)) stays right after fusions;
//! the first-order effect of the current error on that difference is in the measurement
//! Jacobian (retrodiction, see `gps.rs`).

use nalgebra::Vector3;

#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    time_us: u64,
    s_p: Vector3<f64>,
    s_v: Vector3<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct DelayBuffer {
    ring: Vec<Entry>,
    head: usize,
    len: usize,
    s_p: Vector3<f64>,
    s_v: Vector3<f64>,
}

impl DelayBuffer {
    /// Room for `span_s` of history at `rate_hz` (allocated once, here).
    pub fn new(span_s: f64, rate_hz: f64) -> Self {
        let cap = ((span_s * rate_hz).ceil() as usize + 4).max(8);
        let e = Entry { time_us: 0, s_p: Vector3::zeros(), s_v: Vector3::zeros() };
        Self { ring: vec![e; cap], head: 0, len: 0, s_p: Vector3::zeros(), s_v: Vector3::zeros() }
    }

    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
        self.s_p = Vector3::zeros();
        self.s_v = Vector3::zeros();
    }

    /// Records the state of the sums at `time_us`, after adding one step's increments.
    pub fn push(&mut self, time_us: u64, dp: &Vector3<f64>, dv: &Vector3<f64>) {
        self.s_p += dp;
        self.s_v += dv;
        let cap = self.ring.len();
        self.head = (self.head + 1) % cap;
        self.ring[self.head] = Entry { time_us, s_p: self.s_p, s_v: self.s_v };
        self.len = (self.len + 1).min(cap);
    }

    /// Position and velocity increments from `time_us` to the newest sample (linear
    /// interpolation between samples), or None if `time_us` is older than the buffer.
    pub fn since(&self, time_us: u64) -> Option<(Vector3<f64>, Vector3<f64>)> {
        if self.len == 0 {
            return None;
        }
        let cap = self.ring.len();
        let newest = self.ring[self.head];
        if time_us >= newest.time_us {
            return Some((Vector3::zeros(), Vector3::zeros()));
        }
        let mut later = newest;
        for k in 1..self.len {
            let e = self.ring[(self.head + cap - k) % cap];
            if e.time_us <= time_us {
                let span = (later.time_us - e.time_us) as f64;
                let a = if span > 0.0 { (time_us - e.time_us) as f64 / span } else { 0.0 };
                let s_p = e.s_p + (later.s_p - e.s_p) * a;
                let s_v = e.s_v + (later.s_v - e.s_v) * a;
                return Some((newest.s_p - s_p, newest.s_v - s_v));
            }
            later = e;
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn increments_since_a_past_time_interpolate() {
        let mut b = DelayBuffer::new(0.1, 100.0);
        for k in 1..=50u64 {
            b.push(k * 10_000, &Vector3::new(1.0, 0.0, 0.0), &Vector3::new(0.0, 2.0, 0.0));
        }
        // Newest at 0.5 s; since 0.45 s: 5 steps.
        let (dp, dv) = b.since(450_000).unwrap();
        assert!((dp.x - 5.0).abs() < 1e-12 && (dv.y - 10.0).abs() < 1e-12);
        let (dp, _) = b.since(455_000).unwrap();
        assert!((dp.x - 4.5).abs() < 1e-12);
        assert_eq!(b.since(600_000).unwrap().0, Vector3::zeros());
        // Older than the 14-entry ring: refused.
        assert!(b.since(100_000).is_none());
    }
}
