//! Continuous angles from samples in `(−π, π]`.

use std::f64::consts::PI;

/// Accumulates a continuous angle from successive wrapped samples (each step under π).
#[derive(Debug, Clone, Copy, Default)]
pub struct AngleUnwrap {
    total: f64,
    last: Option<f64>,
}

impl AngleUnwrap {
    /// Feed the next wrapped angle (rad); returns the continuous angle.
    pub fn update(&mut self, raw: f64) -> f64 {
        match self.last {
            None => self.total = raw,
            Some(last) => {
                let mut d = raw - last;
                d -= 2.0 * PI * (d / (2.0 * PI)).round();
                self.total += d;
            }
        }
        self.last = Some(raw);
        self.total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwraps_across_the_cut() {
        let mut u = AngleUnwrap::default();
        let mut out = 0.0;
        for k in 0..100 {
            let a = 0.3 * k as f64;
            out = u.update((a + PI).rem_euclid(2.0 * PI) - PI);
        }
        assert!((out - 0.3 * 99.0).abs() < 1e-12);
    }
}
