//! Smooth steps from `(x₀, h₀)` to `(x₁, h₁)`: the ADAMS cubic `STEP` and a quintic `STEP5`.

use super::{FunctionError, ScalarFunction, finite};

/// The validated ends of a transition, shared by [`Step`] and [`Step5`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ends {
    x0: f64,
    h0: f64,
    x1: f64,
    h1: f64,
}

impl Ends {
    fn new(
        function: &'static str,
        x0: f64,
        h0: f64,
        x1: f64,
        h1: f64,
    ) -> Result<Self, FunctionError> {
        let ends = Ends {
            x0: finite(function, "x0", x0)?,
            h0: finite(function, "h0", h0)?,
            x1: finite(function, "x1", x1)?,
            h1: finite(function, "h1", h1)?,
        };
        if x1 <= x0 {
            return Err(FunctionError::EmptyInterval { function, x0, x1 });
        }
        Ok(ends)
    }

    /// `Some((Δ, L))` inside `[x₀, x₁)`, `None` outside.
    fn local(&self, x: f64) -> Option<(f64, f64)> {
        let l = self.x1 - self.x0;
        (self.x0 <= x && x < self.x1).then(|| ((x - self.x0) / l, l))
    }

    /// The constant held outside `[x₀, x₁)`.
    fn outside(&self, x: f64) -> f64 {
        if x < self.x0 { self.h0 } else { self.h1 }
    }
}

/// The ADAMS `STEP(x, x₀, h₀, x₁, h₁)` cubic step, C1. With `a = h₁ − h₀`, `L = x₁ − x₀`,
/// `Δ = (x − x₀)/L`: `f = h₀` for `x < x₀`, `f = h₁` for `x ≥ x₁`, and in between
///
/// ```text
/// f = h₀ + a Δ²(3 − 2Δ)      f' = 6a Δ(1 − Δ)/L      f'' = 6a (1 − 2Δ)/L²
/// ```
///
/// Monotone between `x₀` and `x₁`; `f'` is continuous, `f''` jumps at the ends (from 0 to
/// `6a/L²` at `x₀`, from `−6a/L²` to 0 at `x₁`; the right-hand value is returned).
///
///
/// ```
/// use mbd_core::function::{ScalarFunction, Step};
/// // Ramp a torque from 0 to 120 N m between t = 0 s and t = 0.5 s.
/// let ramp = Step::new(0.0, 0.0, 0.5, 120.0)?;
/// assert_eq!(ramp.value(-1.0), 0.0);
/// assert_eq!(ramp.value(0.25), 60.0);
/// assert_eq!(ramp.derivative(0.25), 360.0); // N m/s: 6a·Δ(1 − Δ)/L = 6·120·0.25/0.5
/// assert_eq!(ramp.value(1.0), 120.0);
/// # Ok::<(), mbd_core::function::FunctionError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    ends: Ends,
}

impl Step {
    /// From `h₀` at `x₀` to `h₁` at `x₁` (`h` in the unit of `f`, `x` in the unit of the
    /// abscissa); fails unless all are finite and `x₁ > x₀`.
    pub fn new(x0: f64, h0: f64, x1: f64, h1: f64) -> Result<Self, FunctionError> {
        Ok(Step {
            ends: Ends::new("Step", x0, h0, x1, h1)?,
        })
    }
}

impl ScalarFunction for Step {
    fn value(&self, x: f64) -> f64 {
        let e = &self.ends;
        match e.local(x) {
            Some((d, _)) => e.h0 + (e.h1 - e.h0) * d * d * (3.0 - 2.0 * d),
            None => e.outside(x),
        }
    }
    fn derivative(&self, x: f64) -> f64 {
        let e = &self.ends;
        match e.local(x) {
            Some((d, l)) => 6.0 * (e.h1 - e.h0) * d * (1.0 - d) / l,
            None => 0.0,
        }
    }
    fn second_derivative(&self, x: f64) -> f64 {
        let e = &self.ends;
        match e.local(x) {
            Some((d, l)) => 6.0 * (e.h1 - e.h0) * (1.0 - 2.0 * d) / (l * l),
            None => 0.0,
        }
    }
}

/// The quintic step `STEP5(x, x₀, h₀, x₁, h₁)`, C2. With `a = h₁ − h₀`, `L = x₁ − x₀`,
/// `Δ = (x − x₀)/L`: `f = h₀` for `x < x₀`, `f = h₁` for `x ≥ x₁`, and in between
///
/// ```text
/// f = h₀ + a Δ³(10 − 15Δ + 6Δ²)      f' = 30a Δ²(1 − Δ)²/L      f'' = 60a Δ(1 − Δ)(1 − 2Δ)/L²
/// ```
///
/// Monotone between `x₀` and `x₁`; `f'` and `f''` vanish at both ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step5 {
    ends: Ends,
}

impl Step5 {
    /// From `h₀` at `x₀` to `h₁` at `x₁` (`h` in the unit of `f`, `x` in the unit of the
    /// abscissa); fails unless all are finite and `x₁ > x₀`.
    pub fn new(x0: f64, h0: f64, x1: f64, h1: f64) -> Result<Self, FunctionError> {
        Ok(Step5 {
            ends: Ends::new("Step5", x0, h0, x1, h1)?,
        })
    }
}

impl ScalarFunction for Step5 {
    fn value(&self, x: f64) -> f64 {
        let e = &self.ends;
        match e.local(x) {
            Some((d, _)) => e.h0 + (e.h1 - e.h0) * d * d * d * (10.0 + d * (-15.0 + 6.0 * d)),
            None => e.outside(x),
        }
    }
    fn derivative(&self, x: f64) -> f64 {
        let e = &self.ends;
        match e.local(x) {
            Some((d, l)) => 30.0 * (e.h1 - e.h0) * (d * (1.0 - d)).powi(2) / l,
            None => 0.0,
        }
    }
    fn second_derivative(&self, x: f64) -> f64 {
        let e = &self.ends;
        match e.local(x) {
            Some((d, l)) => 60.0 * (e.h1 - e.h0) * d * (1.0 - d) * (1.0 - 2.0 * d) / (l * l),
            None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::assert_derivatives_match_fd;
    use super::*;

    const X0: f64 = 0.1;
    const X1: f64 = 0.3;

    fn steps(h0: f64, h1: f64) -> [(&'static str, Box<dyn ScalarFunction>); 2] {
        [
            ("Step", Box::new(Step::new(X0, h0, X1, h1).unwrap())),
            ("Step5", Box::new(Step5::new(X0, h0, X1, h1).unwrap())),
        ]
    }

    #[test]
    fn equals_h0_before_and_h1_after() {
        for (name, f) in steps(-2.0, 5.0) {
            for x in [-10.0, 0.0, X0 - 1e-12] {
                assert_eq!(f.value(x), -2.0, "{name} at {x}");
                assert_eq!(
                    (f.derivative(x), f.second_derivative(x)),
                    (0.0, 0.0),
                    "{name}"
                );
            }
            for x in [X1, X1 + 1e-12, 7.0] {
                assert_eq!(f.value(x), 5.0, "{name} at {x}");
                assert_eq!(
                    (f.derivative(x), f.second_derivative(x)),
                    (0.0, 0.0),
                    "{name}"
                );
            }
            assert_eq!(f.value(X0), -2.0, "{name}");
            approx::assert_relative_eq!(f.value(0.5 * (X0 + X1)), 1.5, epsilon = 1e-14);
        }
    }

    #[test]
    fn monotone_between_the_ends() {
        for (h0, h1) in [(-2.0_f64, 5.0), (3.0, -1.0)] {
            let sign = (h1 - h0).signum();
            for (name, f) in steps(h0, h1) {
                let n = 1000;
                let xs = (0..=n).map(|k| X0 + (X1 - X0) * f64::from(k) / f64::from(n));
                let values: Vec<f64> = xs.clone().map(|x| f.value(x)).collect();
                for w in values.windows(2) {
                    assert!(sign * (w[1] - w[0]) >= 0.0, "{name}: not monotone {w:?}");
                }
                for x in xs {
                    assert!(
                        sign * f.derivative(x) >= 0.0,
                        "{name}: f'({x}) has the wrong sign"
                    );
                }
            }
        }
    }

    #[test]
    fn c1_at_both_ends_and_step5_c2() {
        let eps = 1e-8;
        for (name, f) in steps(-2.0, 5.0) {
            for (x, h) in [(X0, -2.0), (X1, 5.0)] {
                // value and slope approach the held constant from inside: |f − h| = O(ε²), f' = O(ε)
                for xi in [x - eps, x + eps] {
                    assert!((f.value(xi) - h).abs() < 1e-10, "{name}: f({xi}) jumps");
                    assert!(f.derivative(xi).abs() < 1e-4, "{name}: f'({xi}) jumps");
                }
            }
        }
        let s5 = Step5::new(X0, -2.0, X1, 5.0).unwrap();
        for x in [X0 - eps, X0, X0 + eps, X1 - eps, X1 + eps] {
            assert!(
                s5.second_derivative(x).abs() < 1e-3,
                "Step5: f''({x}) jumps"
            );
        }
        // The cubic STEP is only C1: f'' jumps from 0 to 6a/L² at x0.
        let s = Step::new(X0, -2.0, X1, 5.0).unwrap();
        approx::assert_relative_eq!(s.second_derivative(X0), 6.0 * 7.0 / 0.04, epsilon = 1e-10);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        for (name, f) in steps(-2.0, 5.0) {
            assert_derivatives_match_fd(name, f.as_ref(), &[0.0, 0.12, 0.17, 0.2, 0.26, 0.29, 0.5]);
        }
    }

    #[test]
    fn constructor_errors() {
        let e = Step::new(0.3, 0.0, 0.3, 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Step: expected x1 > x0, found x0 = 0.3, x1 = 0.3"
        );
        let e = Step5::new(1.0, 0.0, -1.0, 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Step5: expected x1 > x0, found x0 = 1, x1 = -1"
        );
        let e = Step::new(0.0, f64::NAN, 1.0, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "Step: expected a finite h0, found NaN");
        let e = Step5::new(0.0, 0.0, f64::INFINITY, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "Step5: expected a finite x1, found inf");
        let e = Step::new(f64::NAN, 0.0, 1.0, 1.0).unwrap_err();
        assert_eq!(e.to_string(), "Step: expected a finite x0, found NaN");
        let e = Step::new(0.0, 0.0, 1.0, f64::NEG_INFINITY).unwrap_err();
        assert_eq!(e.to_string(), "Step: expected a finite h1, found -inf");
    }
}
