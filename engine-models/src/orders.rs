//! Order analysis: a channel resampled from time to crank angle and Fourier-analysed over
//! whole engine cycles (720° for a four-stroke), amplitudes and phases at half-order
//! multiples of the crank speed (DESIGN.md §8).
//!
//! For a signal `v(α)` over `n` whole cycles sampled uniformly at `α_k`, order `o` (per
//! crank revolution) has the complex amplitude `c_o = (2/N) Σ v(α_k) e^(−i o α_k)`, i.e.
//! `v ≈ mean + Σ |c_o| cos(o α + arg c_o)`. Whole cycles make every half order an exact
//! harmonic of the window, so there is no leakage between them.

use std::f64::consts::PI;

/// Amplitudes and phases of a channel at half orders.
#[derive(Debug, Clone, PartialEq)]
pub struct OrderSpectrum {
    /// Orders (per crank revolution): 0.5, 1, 1.5, ...
    pub orders: Vec<f64>,
    /// Amplitude of each order, in the channel's unit.
    pub amplitude: Vec<f64>,
    /// Phase of each order, rad (`v ≈ mean + Σ a cos(o α + phase)`).
    pub phase: Vec<f64>,
    /// Mean over the window.
    pub mean: f64,
    /// Crank-angle window analysed, rad: (start, end).
    pub window: (f64, f64),
}

impl OrderSpectrum {
    /// Amplitude at `order` (the nearest half order).
    pub fn amplitude_at(&self, order: f64) -> Option<f64> {
        let k = self.orders.iter().position(|o| (o - order).abs() < 1e-9)?;
        Some(self.amplitude[k])
    }
}

/// Why an order analysis cannot be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OrderError {
    /// Too few samples or mismatched lengths.
    #[error(
        "order analysis needs matching crank-angle and value series of at least 2 samples (got {angles} and {values})"
    )]
    BadInput {
        /// Angle samples.
        angles: usize,
        /// Value samples.
        values: usize,
    },
    /// The crank angle does not increase.
    #[error("the crank angle must increase strictly; it does not at sample {index}")]
    NotIncreasing {
        /// Sample index.
        index: usize,
    },
    /// The record is shorter than the cycles asked for.
    #[error(
        "{requested} cycles of {cycle_deg}° asked for, but the record covers only {covered_deg:.1}° of crank angle"
    )]
    TooShort {
        /// Cycles requested.
        requested: usize,
        /// Cycle length, degrees.
        cycle_deg: f64,
        /// Crank angle covered, degrees.
        covered_deg: f64,
    },
}

/// Order spectrum of `values` against the unwrapped crank angle `angles` (rad, increasing),
/// over the last `cycles` whole cycles of `cycle` rad (4π for a four-stroke), at half orders up
/// to `max_order`, resampled at 720 points per revolution by linear interpolation.
pub fn order_spectrum(
    angles: &[f64],
    values: &[f64],
    cycle: f64,
    cycles: usize,
    max_order: f64,
) -> Result<OrderSpectrum, OrderError> {
    if angles.len() != values.len() || angles.len() < 2 {
        return Err(OrderError::BadInput {
            angles: angles.len(),
            values: values.len(),
        });
    }
    // `partial_cmp` so that a NaN counts as not increasing.
    let increasing =
        |k: usize| angles[k].partial_cmp(&angles[k - 1]) == Some(std::cmp::Ordering::Greater);
    if let Some(index) = (1..angles.len()).find(|&k| !increasing(k)) {
        return Err(OrderError::NotIncreasing { index });
    }
    let end = angles[angles.len() - 1];
    let start = end - cycles as f64 * cycle;
    if cycles == 0 || start < angles[0] {
        return Err(OrderError::TooShort {
            requested: cycles,
            cycle_deg: cycle.to_degrees(),
            covered_deg: (end - angles[0]).to_degrees(),
        });
    }
    let per_rev = 720usize;
    let n = ((end - start) / (2.0 * PI) * per_rev as f64).round() as usize;
    let mut samples = Vec::with_capacity(n);
    let mut j = 0;
    for k in 0..n {
        let a = start + (end - start) * k as f64 / n as f64;
        while angles[j + 1] < a {
            j += 1;
        }
        let s = (a - angles[j]) / (angles[j + 1] - angles[j]);
        samples.push((a, values[j] + s * (values[j + 1] - values[j])));
    }
    let mean = samples.iter().map(|(_, v)| v).sum::<f64>() / n as f64;
    let mut orders = Vec::new();
    let (mut amplitude, mut phase) = (Vec::new(), Vec::new());
    let mut o = 0.5;
    while o <= max_order + 1e-9 {
        let (mut re, mut im) = (0.0, 0.0);
        for (a, v) in &samples {
            let (s, c) = (o * (a - start)).sin_cos();
            re += (v - mean) * c;
            im -= (v - mean) * s;
        }
        re *= 2.0 / n as f64;
        im *= 2.0 / n as f64;
        orders.push(o);
        amplitude.push(re.hypot(im));
        // Phase relative to α = 0 rather than to the window start.
        phase.push(wrap_pi(im.atan2(re) - o * start));
        o += 0.5;
    }
    Ok(OrderSpectrum {
        orders,
        amplitude,
        phase,
        mean,
        window: (start, end),
    })
}

/// The phase-vector sum `Σ_j w_j e^(i o φ_j)` of cylinders firing at crank angles `φ_j`
/// (rad) with weights `w_j`, at order `o` (per crank revolution): the analytic order content
/// of seed 002, eqs 1-5, for cylinders with identical pressure harmonics. Weights of 1 give the
/// resultant gas torque (eqs 1-2); weights equal to each cylinder's lever `L_j` along the shaft
/// (from the shaft's centre, signed) give the torsion-deflection (eqs 3-5). Returns the
/// magnitude and the phase (rad).
pub fn phase_vector_sum(order: f64, firing: &[f64], weights: &[f64]) -> (f64, f64) {
    let (mut re, mut im) = (0.0, 0.0);
    for (phi, w) in firing.iter().zip(weights) {
        let (s, c) = (order * phi).sin_cos();
        re += w * c;
        im += w * s;
    }
    (re.hypot(im), im.atan2(re))
}

fn wrap_pi(a: f64) -> f64 {
    (a + PI).rem_euclid(2.0 * PI) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_amplitudes_and_phases_of_a_synthetic_signal() {
        // 3 + 2 cos(2α + 0.3) + 0.5 cos(0.5α − 1), sampled non-uniformly over 12 cycles.
        let angles: Vec<f64> = (0..40_000)
            .map(|k| k as f64 * 0.0019 + 1e-4 * (k as f64 * 0.37).sin())
            .collect();
        let values: Vec<f64> = angles
            .iter()
            .map(|a| 3.0 + 2.0 * (2.0 * a + 0.3).cos() + 0.5 * (0.5 * a - 1.0).cos())
            .collect();
        let s = order_spectrum(&angles, &values, 4.0 * PI, 5, 6.0).unwrap();
        assert!((s.mean - 3.0).abs() < 1e-5, "{}", s.mean);
        // Linear interpolation at 0.5° spacing: amplitude error ≲ (Δα)² o²/8 ≈ 4e-5 at order 2.
        assert!((s.amplitude_at(2.0).unwrap() - 2.0).abs() < 1e-4);
        assert!((s.amplitude_at(0.5).unwrap() - 0.5).abs() < 1e-5);
        assert!((s.phase[s.orders.iter().position(|o| *o == 2.0).unwrap()] - 0.3).abs() < 1e-4);
        assert!((s.phase[0] + 1.0).abs() < 1e-4);
        for o in [1.0, 1.5, 3.0, 4.0] {
            assert!(
                s.amplitude_at(o).unwrap() < 1e-4,
                "order {o}: {}",
                s.amplitude_at(o).unwrap()
            );
        }
    }

    /// Seed 002 section 2 for a four-cylinder four-stroke engine firing 1-3-4-2 (firing TDCs
    /// at 0, 540, 180 and 360 degrees): with identical cylinders the resultant torque has only
    /// the orders 2, 4, 6, ... (eq 2, magnitude 4 = n cylinders), while the torsion-deflection,
    /// weighted by the levers (1.5, 0.5, −0.5, −1.5), loses the whole orders and keeps the half
    /// orders (eqs 4-5).
    #[test]
    fn analytic_order_content_of_a_four_cylinder_engine() {
        let firing = [0f64, 540.0, 180.0, 360.0].map(f64::to_radians);
        for k in 1..=16 {
            let o = 0.5 * k as f64;
            let (torque, _) = phase_vector_sum(o, &firing, &[1.0; 4]);
            let (twist, _) = phase_vector_sum(o, &firing, &[1.5, 0.5, -0.5, -1.5]);
            let even = k % 4 == 0;
            assert!(
                (torque - if even { 4.0 } else { 0.0 }).abs() < 1e-12,
                "order {o}: torque {torque}"
            );
            if k % 2 == 0 {
                assert!(
                    twist < 1e-12,
                    "order {o}: whole orders vanish in the twist, got {twist}"
                );
            } else {
                assert!(
                    twist > 1.0,
                    "order {o}: half orders remain in the twist, got {twist}"
                );
            }
        }
    }

    #[test]
    fn refuses_short_or_bad_records() {
        let a = [0.0, 1.0, 2.0];
        assert!(matches!(
            order_spectrum(&a, &[1.0, 2.0, 3.0], 4.0 * PI, 1, 4.0),
            Err(OrderError::TooShort { .. })
        ));
        assert!(matches!(
            order_spectrum(&[0.0, 1.0, 1.0], &[1.0, 2.0, 3.0], 0.5, 1, 4.0),
            Err(OrderError::NotIncreasing { index: 2 })
        ));
        assert!(matches!(
            order_spectrum(&a, &[1.0], 0.5, 1, 4.0),
            Err(OrderError::BadInput { .. })
        ));
    }
}
