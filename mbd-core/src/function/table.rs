//! Linear interpolation in a table.

use super::{Extrapolation, FunctionError, ScalarFunction, interval, validate_table};

/// Linear interpolation in a table `(xᵢ, yᵢ)` with strictly increasing `xᵢ`:
///
/// ```text
/// f(x) = yᵢ + sᵢ (x − xᵢ),   sᵢ = (yᵢ₊₁ − yᵢ)/(xᵢ₊₁ − xᵢ),   x ∈ [xᵢ, xᵢ₊₁)
/// f'(x) = sᵢ,   f''(x) = 0
/// ```
///
/// `f'` is piecewise constant and right-continuous (at a knot it is the slope of the interval
/// to the right); `f''` is zero everywhere (the impulses at the knots are not represented).
/// Outside `[x₀, xₙ]` the table is extended by the chosen [`Extrapolation`]: with
/// [`Extrapolation::Constant`] `f' = 0` from `xₙ` on, with [`Extrapolation::Linear`] `f' = sₙ₋₁`.
///
/// ```
/// use mbd_core::function::{Extrapolation, PiecewiseLinear, ScalarFunction};
/// // Starter-motor torque (N m) against speed (rad/s): stall torque falling to zero at 300 rad/s.
/// let starter = PiecewiseLinear::new([0.0, 150.0, 300.0], [40.0, 25.0, 0.0], Extrapolation::Constant)?;
/// assert_eq!(starter.value(75.0), 32.5);
/// assert_eq!(starter.derivative(75.0), -0.1); // N m per rad/s
/// assert_eq!(starter.value(400.0), 0.0);
/// # Ok::<(), mbd_core::function::FunctionError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseLinear {
    /// Abscissae `xᵢ`, strictly increasing, unit of `x`.
    x: Vec<f64>,
    /// Ordinates `yᵢ`, unit of `f`.
    y: Vec<f64>,
    /// Slopes `sᵢ` of the `n − 1` intervals, `[f]/[x]`.
    slope: Vec<f64>,
    extrapolation: Extrapolation,
}

impl PiecewiseLinear {
    /// A table of abscissae `x` (strictly increasing, unit of the argument) and ordinates `y`
    /// (unit of `f`), at least 2 points, all finite.
    pub fn new(
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        extrapolation: Extrapolation,
    ) -> Result<Self, FunctionError> {
        let (x, y) = (x.into(), y.into());
        validate_table("PiecewiseLinear", &x, &y, 2)?;
        let slope = x
            .windows(2)
            .zip(y.windows(2))
            .map(|(x, y)| (y[1] - y[0]) / (x[1] - x[0]))
            .collect();
        Ok(PiecewiseLinear {
            x,
            y,
            slope,
            extrapolation,
        })
    }

    /// The abscissae `xᵢ`.
    pub fn knots(&self) -> &[f64] {
        &self.x
    }

    /// The ordinates `yᵢ`.
    pub fn ordinates(&self) -> &[f64] {
        &self.y
    }

    /// The extrapolation outside `[x₀, xₙ]`.
    pub fn extrapolation(&self) -> Extrapolation {
        self.extrapolation
    }

    /// Slope of the piece holding `x`: its interval inside the table, the extrapolation outside.
    fn slope_at(&self, x: f64) -> f64 {
        let n = self.x.len();
        let outside = x < self.x[0] || x >= self.x[n - 1];
        match (outside, self.extrapolation) {
            (true, Extrapolation::Constant) => 0.0,
            _ => self.slope[interval(&self.x, x)],
        }
    }
}

impl ScalarFunction for PiecewiseLinear {
    fn value(&self, x: f64) -> f64 {
        let n = self.x.len();
        if self.extrapolation == Extrapolation::Constant {
            if x <= self.x[0] {
                return self.y[0];
            }
            if x >= self.x[n - 1] {
                return self.y[n - 1];
            }
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1] + self.slope[n - 2] * (x - self.x[n - 1]);
        }
        let i = interval(&self.x, x);
        self.y[i] + self.slope[i] * (x - self.x[i])
    }
    fn derivative(&self, x: f64) -> f64 {
        self.slope_at(x)
    }
    fn second_derivative(&self, _x: f64) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::assert_derivatives_match_fd;
    use super::*;

    const X: [f64; 4] = [0.0, 1.0, 3.0, 3.5];
    const Y: [f64; 4] = [2.0, 4.0, 3.0, -1.0];

    #[test]
    fn interpolates_and_extrapolates() {
        let c = PiecewiseLinear::new(X, Y, Extrapolation::Constant).unwrap();
        let l = PiecewiseLinear::new(X.to_vec(), Y.to_vec(), Extrapolation::Linear).unwrap();
        for (x, y) in X.iter().zip(Y) {
            assert_eq!(c.value(*x), y);
            assert_eq!(l.value(*x), y);
        }
        assert_eq!(c.value(2.0), 3.5);
        assert_eq!(c.derivative(2.0), -0.5);
        // knots are right-continuous: the slope of the interval to the right
        assert_eq!(c.derivative(1.0), -0.5);
        assert_eq!(c.derivative(0.0), 2.0);
        assert_eq!((c.value(-1.0), c.derivative(-1.0)), (2.0, 0.0));
        assert_eq!((c.value(5.0), c.derivative(5.0)), (-1.0, 0.0));
        assert_eq!(c.derivative(3.5), 0.0);
        assert_eq!((l.value(-1.0), l.derivative(-1.0)), (0.0, 2.0));
        assert_eq!((l.value(4.0), l.derivative(4.0)), (-5.0, -8.0));
        assert_eq!(l.derivative(3.5), -8.0);
        assert_eq!(l.second_derivative(2.0), 0.0);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let xs = [-0.7, 0.3, 0.9, 1.5, 2.8, 3.2, 4.1];
        for e in [Extrapolation::Constant, Extrapolation::Linear] {
            let f = PiecewiseLinear::new(X, Y, e).unwrap();
            assert_derivatives_match_fd(&format!("PiecewiseLinear {e:?}"), &f, &xs);
        }
    }

    #[test]
    fn constructor_errors() {
        let e = PiecewiseLinear::new([0.0], [1.0], Extrapolation::Constant).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PiecewiseLinear: expected at least 2 points, found 1"
        );
        let e = PiecewiseLinear::new([0.0, 1.0, 0.5], [0.0; 3], Extrapolation::Linear).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PiecewiseLinear: expected strictly increasing abscissae, found x[2] = 0.5 after x[1] = 1"
        );
        let e =
            PiecewiseLinear::new([0.0, 1.0], [0.0, 1.0, 2.0], Extrapolation::Linear).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PiecewiseLinear: expected one ordinate per abscissa (2 ordinates), found 3 ordinates"
        );
        let e =
            PiecewiseLinear::new([0.0, 1.0], [0.0, f64::NAN], Extrapolation::Linear).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PiecewiseLinear: expected a finite ordinate, found ordinate[1] = NaN"
        );
    }
}
