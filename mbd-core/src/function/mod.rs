//! Scalar functions `f(x)` with exact first and second derivatives: functions of time (s),
//! of a crank angle (rad) and of a speed (rad/s), read by applied forces, motions and the
//! engine models (a measured cylinder-pressure trace over 720° of crank angle, a
//! starter-motor torque-speed curve, a load torque).
//!
//! Units are SI throughout. The abscissa `x` has the unit of whatever drives the function
//! (s, rad, rad/s); `f'` is in `[f]/[x]` and `f''` in `[f]/[x]²`. Angles are radians; a
//! constructor that takes degrees says so in its name ([`PeriodicSpline::from_degrees`]).
//!
//! | type | `f(x)` | smoothness |
//! |---|---|---|
//! | [`Constant`] | `c` | C∞ |
//! | [`Linear`] | `a + b x` | C∞ |
//! | [`Polynomial`] | `c₀ + c₁ x + … + cₙ xⁿ` | C∞ |
//! | [`Harmonic`] | `A sin(ω x + φ) + offset` | C∞ |
//! | [`Step`] | ADAMS `STEP`: cubic from `(x₀, h₀)` to `(x₁, h₁)` | C1 |
//! | [`Step5`] | quintic step from `(x₀, h₀)` to `(x₁, h₁)` | C2 |
//! | [`PiecewiseLinear`] | linear interpolation in a table | C0 |
//! | [`CubicSpline`] | natural or clamped cubic spline through a table | C2 |
//! | [`PeriodicSpline`] | periodic cubic spline over a period `P` | C2, periodic |
//!
//! Where a derivative jumps (a knot of a [`PiecewiseLinear`] table, the ends of a [`Step`]
//! for `f''`, the ends of a table with constant extrapolation), every type returns the
//! right-hand value: derivatives are right-continuous.
//!
//! Every constructor validates its data and returns a [`FunctionError`] that says what was
//! expected and what was found.
//!
//! ```
//! use mbd_core::function::{PeriodicSpline, ScalarFunction};
//! // A cylinder-pressure-like trace over 720° of crank angle, sampled every 10° (0..=710°).
//! let deg: Vec<f64> = (0..72).map(|k| 10.0 * f64::from(k)).collect();
//! let bar: Vec<f64> = deg.iter().map(|d| 1.0 + 0.5 * (d.to_radians() / 2.0).cos()).collect();
//! let p = PeriodicSpline::from_degrees(&deg[..], bar, 720.0)?;
//! let four_pi = 4.0 * std::f64::consts::PI;
//! // The trace repeats every 4π rad: crank angle 4π + 0.3 rad reads the same as 0.3 rad.
//! approx::assert_relative_eq!(p.value(four_pi + 0.3), p.value(0.3), epsilon = 1e-14);
//! // Derivatives are per radian: d/dθ [1 + 0.5 cos(θ/2)] = −0.25 sin(θ/2).
//! approx::assert_relative_eq!(p.derivative(1.0), -0.25 * 0.5_f64.sin(), epsilon = 1e-4);
//! # Ok::<(), mbd_core::function::FunctionError>(())
//! ```

mod elementary;
mod spline;
mod step;
mod table;

pub use elementary::{Constant, Harmonic, Linear, Polynomial};
pub use spline::{CubicSpline, PeriodicSpline};
pub use step::{Step, Step5};
pub use table::PiecewiseLinear;

use std::sync::Arc;

/// A scalar function of one variable with its first and second derivatives.
///
/// `x` is in the unit of the driving quantity (s, rad, rad/s); [`derivative`](Self::derivative)
/// is `df/dx` in `[f]/[x]` and [`second_derivative`](Self::second_derivative) is `d²f/dx²` in
/// `[f]/[x]²`. Motions need all three (position, velocity and acceleration level).
pub trait ScalarFunction: Send + Sync {
    /// `f(x)`.
    fn value(&self, x: f64) -> f64;
    /// `f'(x) = df/dx`, in `[f]/[x]`.
    fn derivative(&self, x: f64) -> f64;
    /// `f''(x) = d²f/dx²`, in `[f]/[x]²`.
    fn second_derivative(&self, x: f64) -> f64;
}

impl<F: ScalarFunction + ?Sized> ScalarFunction for &F {
    fn value(&self, x: f64) -> f64 {
        (**self).value(x)
    }
    fn derivative(&self, x: f64) -> f64 {
        (**self).derivative(x)
    }
    fn second_derivative(&self, x: f64) -> f64 {
        (**self).second_derivative(x)
    }
}

impl<F: ScalarFunction + ?Sized> ScalarFunction for Box<F> {
    fn value(&self, x: f64) -> f64 {
        (**self).value(x)
    }
    fn derivative(&self, x: f64) -> f64 {
        (**self).derivative(x)
    }
    fn second_derivative(&self, x: f64) -> f64 {
        (**self).second_derivative(x)
    }
}

impl<F: ScalarFunction + ?Sized> ScalarFunction for Arc<F> {
    fn value(&self, x: f64) -> f64 {
        (**self).value(x)
    }
    fn derivative(&self, x: f64) -> f64 {
        (**self).derivative(x)
    }
    fn second_derivative(&self, x: f64) -> f64 {
        (**self).second_derivative(x)
    }
}

/// What a table-based function does outside its table `[x₀, xₙ]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extrapolation {
    /// Hold the end value: `f = y₀` for `x < x₀`, `f = yₙ` for `x ≥ xₙ`; `f' = f'' = 0` there.
    Constant,
    /// Continue along the end tangent: `f = yₙ + f'(xₙ)·(x − xₙ)` (and likewise before `x₀`);
    /// `f''= 0` there. For a cubic spline this keeps `f` C1 across the table ends.
    Linear,
}

/// Invalid data given to a function constructor.
///
/// Indices are 0-based positions in the slice passed to the constructor; values are in the
/// units the constructor was given (degrees for a `from_degrees` constructor).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FunctionError {
    /// Not enough points (or coefficients).
    #[error("{function}: expected at least {expected} {what}, found {found}")]
    TooFew {
        /// The function type being built.
        function: &'static str,
        /// "points" or "coefficient".
        what: &'static str,
        /// The minimum number.
        expected: usize,
        /// The number given.
        found: usize,
    },
    /// Abscissae and ordinates of different lengths.
    #[error(
        "{function}: expected one ordinate per abscissa ({expected} ordinates), found {found} ordinates"
    )]
    LengthMismatch {
        /// The function type being built.
        function: &'static str,
        /// The number of abscissae.
        expected: usize,
        /// The number of ordinates.
        found: usize,
    },
    /// A NaN or infinite input.
    #[error("{function}: expected a finite {what}, found {}", located(.what, .index, *.value))]
    NotFinite {
        /// The function type being built.
        function: &'static str,
        /// The quantity, e.g. "abscissa", "ordinate", "amplitude".
        what: &'static str,
        /// Position in the table, for table entries.
        index: Option<usize>,
        /// The value found.
        value: f64,
    },
    /// Abscissae that do not increase strictly.
    #[error(
        "{function}: expected strictly increasing abscissae, found x[{index}] = {value} after x[{}] = {previous}",
        .index - 1
    )]
    NotIncreasing {
        /// The function type being built.
        function: &'static str,
        /// Index of the offending abscissa (its predecessor is `index − 1`).
        index: usize,
        /// The abscissa at `index − 1`.
        previous: f64,
        /// The abscissa at `index`.
        value: f64,
    },
    /// A step whose end does not lie after its start.
    #[error("{function}: expected x1 > x0, found x0 = {x0}, x1 = {x1}")]
    EmptyInterval {
        /// The function type being built.
        function: &'static str,
        /// Start of the transition.
        x0: f64,
        /// End of the transition.
        x1: f64,
    },
    /// A period that is not finite and positive.
    #[error("{function}: expected a finite period > 0, found {found}")]
    InvalidPeriod {
        /// The function type being built.
        function: &'static str,
        /// The period given.
        found: f64,
    },
    /// A periodic table reaching or passing the end of its period.
    #[error(
        "{function}: expected every abscissa before x[0] + period = {end} (the closing point (x[0] + period, y[0]) is added by the constructor), found x[{index}] = {value}"
    )]
    BeyondPeriod {
        /// The function type being built.
        function: &'static str,
        /// `x[0] + period`.
        end: f64,
        /// Index of the offending abscissa.
        index: usize,
        /// The abscissa found.
        value: f64,
    },
}

fn located(what: &str, index: &Option<usize>, value: f64) -> String {
    match index {
        Some(i) => format!("{what}[{i}] = {value}"),
        None => format!("{value}"),
    }
}

/// `Ok(v)` if `v` is finite, else [`FunctionError::NotFinite`] for the scalar `what`.
fn finite(function: &'static str, what: &'static str, value: f64) -> Result<f64, FunctionError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(FunctionError::NotFinite {
            function,
            what,
            index: None,
            value,
        })
    }
}

/// Checks a table: equal lengths, at least `min_points`, finite entries, strictly increasing
/// abscissae (in that order, so each error reports the first defect found).
fn validate_table(
    function: &'static str,
    x: &[f64],
    y: &[f64],
    min_points: usize,
) -> Result<(), FunctionError> {
    if x.len() != y.len() {
        return Err(FunctionError::LengthMismatch {
            function,
            expected: x.len(),
            found: y.len(),
        });
    }
    if x.len() < min_points {
        return Err(FunctionError::TooFew {
            function,
            what: "points",
            expected: min_points,
            found: x.len(),
        });
    }
    for (what, values) in [("abscissa", x), ("ordinate", y)] {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FunctionError::NotFinite {
                function,
                what,
                index: Some(index),
                value,
            });
        }
    }
    if let Some(k) = x.windows(2).position(|w| w[1] <= w[0]) {
        return Err(FunctionError::NotIncreasing {
            function,
            index: k + 1,
            previous: x[k],
            value: x[k + 1],
        });
    }
    Ok(())
}

/// Index `i` of the interval `[x[i], x[i+1])` holding `x`, clamped to `0..x.len() − 1`.
fn interval(knots: &[f64], x: f64) -> usize {
    knots
        .partition_point(|&k| k <= x)
        .saturating_sub(1)
        .min(knots.len() - 2)
}

#[cfg(test)]
pub(crate) mod testing {
    //! Finite-difference check shared by the tests of every function file.

    use super::ScalarFunction;

    /// Central-difference step, in the unit of `x`.
    pub const FD_STEP: f64 = 1e-5;
    /// Allowed mismatch, relative to `1 + |exact|`.
    pub const FD_TOL: f64 = 1e-6;

    /// Asserts `f' ≈ [f(x+h) − f(x−h)]/2h` and `f'' ≈ [f'(x+h) − f'(x−h)]/2h` at every `x`
    /// (`h` = [`FD_STEP`], tolerance [`FD_TOL`]·(1 + |exact|)). The points must lie at least
    /// `h` away from any break point of the function.
    pub fn assert_derivatives_match_fd(name: &str, f: &dyn ScalarFunction, xs: &[f64]) {
        let h = FD_STEP;
        for &x in xs {
            let fd1 = (f.value(x + h) - f.value(x - h)) / (2.0 * h);
            let fd2 = (f.derivative(x + h) - f.derivative(x - h)) / (2.0 * h);
            let (d1, d2) = (f.derivative(x), f.second_derivative(x));
            assert!(
                (d1 - fd1).abs() <= FD_TOL * (1.0 + d1.abs()),
                "{name}: f'({x}) = {d1}, central difference {fd1}"
            );
            assert!(
                (d2 - fd2).abs() <= FD_TOL * (1.0 + d2.abs()),
                "{name}: f''({x}) = {d2}, central difference {fd2}"
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_errors_name_what_was_expected_and_found() {
        let e = validate_table("T", &[0.0, 1.0], &[0.0], 2).unwrap_err();
        assert_eq!(
            e.to_string(),
            "T: expected one ordinate per abscissa (2 ordinates), found 1 ordinates"
        );
        let e = validate_table("T", &[0.0], &[0.0], 2).unwrap_err();
        assert_eq!(e.to_string(), "T: expected at least 2 points, found 1");
        let e = validate_table("T", &[0.0, f64::NAN], &[0.0, 1.0], 2).unwrap_err();
        assert_eq!(
            e.to_string(),
            "T: expected a finite abscissa, found abscissa[1] = NaN"
        );
        let e = validate_table("T", &[0.0, 1.0], &[f64::INFINITY, 1.0], 2).unwrap_err();
        assert_eq!(
            e.to_string(),
            "T: expected a finite ordinate, found ordinate[0] = inf"
        );
        let e = validate_table("T", &[0.0, 1.0, 1.0], &[0.0; 3], 2).unwrap_err();
        assert_eq!(
            e.to_string(),
            "T: expected strictly increasing abscissae, found x[2] = 1 after x[1] = 1"
        );
        assert!(validate_table("T", &[0.0, 1.0], &[5.0, 6.0], 2).is_ok());
    }

    #[test]
    fn interval_is_right_continuous_and_clamped() {
        let k = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(interval(&k, -5.0), 0);
        assert_eq!(interval(&k, 0.0), 0);
        assert_eq!(interval(&k, 1.0), 1);
        assert_eq!(interval(&k, 2.5), 2);
        assert_eq!(interval(&k, 3.0), 2);
        assert_eq!(interval(&k, 9.0), 2);
    }

    #[test]
    fn smart_pointers_and_references_forward_to_the_function() {
        let f: Arc<dyn ScalarFunction> = Arc::new(Harmonic::new(2.0, 3.0, 0.5, 1.0).unwrap());
        let b: Box<dyn ScalarFunction> = Box::new(Harmonic::new(2.0, 3.0, 0.5, 1.0).unwrap());
        let r = &b;
        for x in [-1.0, 0.0, 0.7] {
            assert_eq!(f.value(x), b.value(x));
            assert_eq!(f.derivative(x), r.derivative(x));
            assert_eq!(f.second_derivative(x), r.second_derivative(x));
        }
    }
}
