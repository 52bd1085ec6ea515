//! The overall correlation coefficient of two sets of force channels (seed 000, Hoffman and
//! Dowling 2001, Part II, eq 2):
//!
//! ```text
//!         Σ_ij (1/τ) ∫₀^τ F_m,ij F_p,ij dt
//! C = ───────────────────────────────────────────────────────
//!     [Σ_ij (1/τ) ∫₀^τ F_m,ij² dt]^½ [Σ_ij (1/τ) ∫₀^τ F_p,ij² dt]^½
//! ```
//!
//! over the channels `ij` (direction i, mount j: nine for three three-axis mounts) and a
//! window `τ` of whole engine cycles (seven in the paper). `C` is 1 for identical histories,
//! −1 for opposite ones, and insensitive to a common scale of either set; it weighs each
//! channel by its power, so the dominant forces decide it, as the paper intended ("a
//! particular emphasis on matching the dominant mount forces").
//!
//! Both sets are sampled at the same instants (equal spacing); the integrals are sums over
//! the samples of the window, whose length the caller chooses as whole cycles (a partial
//! cycle biases `C` by the unmatched part of the cycle). The mean is *not* removed: the
//! paper's static load is in both its measured and predicted forces alike; pass
//! mean-removed channels to compare the vibration alone.

/// Why two channel sets cannot be correlated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CorrelationError {
    /// The sets differ in channel count or a channel in length, or are empty.
    #[error("correlation: {0}")]
    Shape(String),
    /// A set has no power (every sample zero) or a value is not finite.
    #[error("correlation: {0}")]
    Degenerate(String),
}

/// `C` of eq 2 between `measured` and `predicted` (module docs): one slice per channel,
/// channels in the same order, samples at the same instants.
pub fn correlation_coefficient<A: AsRef<[f64]>, B: AsRef<[f64]>>(
    measured: &[A],
    predicted: &[B],
) -> Result<f64, CorrelationError> {
    if measured.is_empty() || measured.len() != predicted.len() {
        return Err(CorrelationError::Shape(format!(
            "{} measured against {} predicted channels",
            measured.len(),
            predicted.len()
        )));
    }
    let (mut cross, mut pm, mut pp) = (0.0, 0.0, 0.0);
    for (k, (m, p)) in measured.iter().zip(predicted).enumerate() {
        let (m, p) = (m.as_ref(), p.as_ref());
        if m.is_empty() || m.len() != p.len() {
            return Err(CorrelationError::Shape(format!(
                "channel {}: {} measured against {} predicted samples",
                k + 1,
                m.len(),
                p.len()
            )));
        }
        if m.iter().chain(p).any(|v| !v.is_finite()) {
            return Err(CorrelationError::Degenerate(format!(
                "channel {} has a value that is not finite",
                k + 1
            )));
        }
        // (1/τ)∫ over the channel's window: the sample mean.
        let n = m.len() as f64;
        cross += m.iter().zip(p).map(|(a, b)| a * b).sum::<f64>() / n;
        pm += m.iter().map(|a| a * a).sum::<f64>() / n;
        pp += p.iter().map(|b| b * b).sum::<f64>() / n;
    }
    if pm == 0.0 || pp == 0.0 {
        return Err(CorrelationError::Degenerate(
            "a channel set is zero throughout".into(),
        ));
    }
    Ok(cross / (pm.sqrt() * pp.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sine(n: usize, cycles: f64, phase: f64, amp: f64) -> Vec<f64> {
        (0..n)
            .map(|i| amp * (2.0 * PI * cycles * i as f64 / n as f64 + phase).sin())
            .collect()
    }

    /// Closed forms over whole periods (sample sums of sines over whole periods are exact
    /// to round-off): identical 1, negated −1, scaled 1, in quadrature 0, and two channels
    /// one matching and one in quadrature with equal power: 1/2.
    #[test]
    fn closed_forms() {
        let a = [sine(720, 3.0, 0.0, 2.0), sine(720, 1.0, 0.3, 5.0)];
        let neg: Vec<Vec<f64>> = a.iter().map(|c| c.iter().map(|v| -v).collect()).collect();
        let big: Vec<Vec<f64>> = a
            .iter()
            .map(|c| c.iter().map(|v| 7.0 * v).collect())
            .collect();
        assert!((correlation_coefficient(&a, &a).unwrap() - 1.0).abs() < 1e-14);
        assert!((correlation_coefficient(&a, &neg).unwrap() + 1.0).abs() < 1e-14);
        assert!((correlation_coefficient(&a, &big).unwrap() - 1.0).abs() < 1e-14);
        let quad = [
            sine(720, 3.0, PI / 2.0, 2.0),
            sine(720, 1.0, 0.3 + PI / 2.0, 5.0),
        ];
        assert!(correlation_coefficient(&a, &quad).unwrap().abs() < 1e-14);
        let m = [sine(720, 1.0, 0.0, 1.0), sine(720, 1.0, 0.0, 1.0)];
        let p = [sine(720, 1.0, 0.0, 1.0), sine(720, 1.0, PI / 2.0, 1.0)];
        assert!((correlation_coefficient(&m, &p).unwrap() - 0.5).abs() < 1e-14);
        // A phase lag φ on every channel: cos φ.
        let lag = [sine(720, 3.0, 0.4, 2.0), sine(720, 1.0, 0.7, 5.0)];
        let lag_1 = [sine(720, 3.0, 0.0, 2.0), sine(720, 1.0, 0.3, 5.0)];
        assert!((correlation_coefficient(&lag_1, &lag).unwrap() - 0.4f64.cos()).abs() < 1e-13);
    }

    #[test]
    fn mismatched_or_empty_sets_are_refused() {
        let a = [vec![1.0, 2.0]];
        let b = [vec![1.0]];
        assert!(matches!(
            correlation_coefficient(&a, &b),
            Err(CorrelationError::Shape(_))
        ));
        let z = [vec![0.0, 0.0]];
        assert!(matches!(
            correlation_coefficient(&a, &z),
            Err(CorrelationError::Degenerate(_))
        ));
        let none: [Vec<f64>; 0] = [];
        assert!(correlation_coefficient(&none, &none).is_err());
    }
}
