//! Workspace-level validation tests against analytic solutions and published references
//! (DESIGN.md §9). The tests live in `tests/`; this library holds the reference formulas
//! they share, each tested against known values.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod spectrum;

use std::f64::consts::PI;

/// Complete elliptic integral of the first kind `K(k)` (modulus `k`, `0 <= k < 1`), by the
/// arithmetic-geometric mean: `K = π / (2 AGM(1, sqrt(1 − k²)))`.
pub fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..60 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
        if (a - b).abs() < 1e-16 * a {
            break;
        }
    }
    PI / (2.0 * a)
}

/// Exact period of a pendulum with `omega0 = sqrt(m g l / I_o)` released from rest at
/// amplitude `theta0` (rad): `T = 4 K(sin(θ0/2)) / ω0`.
pub fn pendulum_period(omega0: f64, theta0: f64) -> f64 {
    4.0 * elliptic_k((0.5 * theta0).sin()) / omega0
}

/// Times at which `values` crosses zero in the direction `sign` (+1 upward, −1 downward),
/// by linear interpolation between samples.
pub fn zero_crossings(times: &[f64], values: &[f64], sign: f64) -> Vec<f64> {
    let mut out = Vec::new();
    for k in 1..values.len() {
        let (a, b) = (values[k - 1], values[k]);
        if sign * a < 0.0 && sign * b >= 0.0 {
            let s = a / (a - b);
            out.push(times[k - 1] + s * (times[k] - times[k - 1]));
        }
    }
    out
}

/// Mean spacing of successive event times.
pub fn mean_period(events: &[f64]) -> Option<f64> {
    (events.len() >= 2).then(|| (events[events.len() - 1] - events[0]) / (events.len() - 1) as f64)
}

/// Period of the torque-free motion of a rigid body with principal moments `i1 < i2 < i3`,
/// kinetic energy `e` (J) and angular momentum magnitude `m` (N m s) (Landau & Lifshitz,
/// Mechanics §37): the angular velocity components are periodic with
/// `T = 4 K(k) sqrt(I1 I2 I3 / ((I3 − I2)(M² − 2 E I1)))` for `M² > 2 E I2` (indices 1 and 3
/// exchanged otherwise).
pub fn torque_free_period(i1: f64, i2: f64, i3: f64, e: f64, m: f64) -> f64 {
    let m2 = m * m;
    let (a, c) = if m2 > 2.0 * e * i2 {
        (i1, i3)
    } else {
        (i3, i1)
    };
    let k2 = (i2 - a) * (2.0 * e * c - m2) / ((c - i2) * (m2 - 2.0 * e * a));
    let rate2 = (c - i2) * (m2 - 2.0 * e * a) / (i1 * i2 * i3);
    4.0 * elliptic_k(k2.sqrt()) / rate2.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn elliptic_k_matches_tables() {
        // Abramowitz & Stegun Table 17.1: K(m = 0) = π/2, K(m = 0.5) = 1.854 074 677 3.
        assert_relative_eq!(elliptic_k(0.0), PI / 2.0, epsilon = 1e-15);
        assert_relative_eq!(
            elliptic_k(0.5f64.sqrt()),
            1.854_074_677_301_372,
            epsilon = 1e-13
        );
    }

    #[test]
    fn pendulum_period_at_90_degrees() {
        // T / T0 = 2 K(sin 45°) / π = 1.180 340 599 ...
        assert_relative_eq!(
            pendulum_period(1.0, PI / 2.0) / (2.0 * PI),
            1.180_340_599_016_1,
            epsilon = 1e-12
        );
    }

    #[test]
    fn zero_crossings_of_a_sine() {
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * 1e-2).collect();
        let v: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        let up = zero_crossings(&t, &v, 1.0);
        assert_relative_eq!(mean_period(&up).unwrap(), 2.0 * PI, epsilon = 1e-5);
    }

    #[test]
    fn torque_free_period_near_an_axis_tends_to_small_oscillation() {
        // Spin Ω about the minor axis: small wobble frequency Ω sqrt((I2−I1)(I3−I1)/(I2 I3)).
        let (i1, i2, i3, w): (f64, f64, f64, f64) = (1.0, 2.0, 3.0, 1.0);
        let eps: f64 = 1e-4;
        let om = [w, eps, 0.0];
        let e = 0.5 * (i1 * om[0] * om[0] + i2 * om[1] * om[1] + i3 * om[2] * om[2]);
        let m = ((i1 * om[0]).powi(2) + (i2 * om[1]).powi(2) + (i3 * om[2]).powi(2)).sqrt();
        let expected = 2.0 * PI / (w * ((i2 - i1) * (i3 - i1) / (i2 * i3)).sqrt());
        assert_relative_eq!(
            torque_free_period(i1, i2, i3, e, m),
            expected,
            max_relative = 1e-6
        );
    }
}
