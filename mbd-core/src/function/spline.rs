//! Cubic splines on a table: natural, clamped, and periodic.

use super::{Extrapolation, FunctionError, ScalarFunction, interval, validate_table};

/// The cubic pieces of a spline: knots and per-interval coefficients.
#[derive(Debug, Clone, PartialEq)]
struct Pieces {
    /// Knots `x₀ < … < xₙ`, unit of `x`.
    x: Vec<f64>,
    /// `[a, b, c, d]` of `S = a + b t + c t² + d t³` on each of the `n` intervals.
    coef: Vec<[f64; 4]>,
}

impl Pieces {
    /// Pieces through `(xᵢ, yᵢ)` with knot second derivatives `m`.
    fn from_moments(x: Vec<f64>, y: &[f64], m: &[f64]) -> Self {
        let coef = (0..x.len() - 1)
            .map(|i| {
                let h = x[i + 1] - x[i];
                let delta = (y[i + 1] - y[i]) / h;
                [
                    y[i],
                    delta - h * (2.0 * m[i] + m[i + 1]) / 6.0,
                    0.5 * m[i],
                    (m[i + 1] - m[i]) / (6.0 * h),
                ]
            })
            .collect();
        Pieces { x, coef }
    }

    /// `[S, S', S'']` on interval `i` at `t = x − xᵢ`.
    fn eval(&self, i: usize, t: f64) -> [f64; 3] {
        let [a, b, c, d] = self.coef[i];
        [
            a + t * (b + t * (c + t * d)),
            b + t * (2.0 * c + t * 3.0 * d),
            2.0 * c + t * 6.0 * d,
        ]
    }

    /// `[S, S', S'']` at `x`, on the interval holding it (the end pieces beyond the knots).
    fn at(&self, x: f64) -> [f64; 3] {
        let i = interval(&self.x, x);
        self.eval(i, x - self.x[i])
    }

    /// `[S, S', S'']` at the last knot, from the last piece.
    fn at_end(&self) -> [f64; 3] {
        let n = self.coef.len();
        self.eval(n - 1, self.x[n] - self.x[n - 1])
    }
}

/// Solves `sub[i]·m[i−1] + diag[i]·m[i] + sup[i]·m[i+1] = rhs[i]` (Thomas algorithm; `sub[0]`
/// and `sup[n−1]` are ignored). The matrix must be diagonally dominant.
fn solve_tridiagonal(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[f64]) -> Vec<f64> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    c[0] = sup[0] / diag[0];
    d[0] = rhs[0] / diag[0];
    for i in 1..n {
        let denom = diag[i] - sub[i] * c[i - 1];
        c[i] = sup[i] / denom;
        d[i] = (rhs[i] - sub[i] * d[i - 1]) / denom;
    }
    let mut m = d;
    for i in (0..n - 1).rev() {
        m[i] -= c[i] * m[i + 1];
    }
    m
}

/// Solves the cyclic system of [`solve_tridiagonal`] whose row 0 also holds `sub[0]` in
/// column `n − 1` and row `n − 1` holds `sup[n−1]` in column 0 (`n ≥ 3`), by Sherman–Morrison.
fn solve_cyclic(sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[f64]) -> Vec<f64> {
    let n = diag.len();
    let (beta, alpha) = (sub[0], sup[n - 1]);
    let gamma = -diag[0];
    let mut bb = diag.to_vec();
    bb[0] -= gamma;
    bb[n - 1] -= alpha * beta / gamma;
    let mut m = solve_tridiagonal(sub, &bb, sup, rhs);
    let mut u = vec![0.0; n];
    u[0] = gamma;
    u[n - 1] = alpha;
    let z = solve_tridiagonal(sub, &bb, sup, &u);
    let fact = (m[0] + beta * m[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
    for (mi, zi) in m.iter_mut().zip(&z) {
        *mi -= fact * zi;
    }
    m
}

/// Interval widths `hᵢ` and divided differences `δᵢ` of a table.
fn widths_and_slopes(x: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta = y
        .windows(2)
        .zip(&h)
        .map(|(w, h)| (w[1] - w[0]) / h)
        .collect();
    (h, delta)
}

/// End conditions of a non-periodic spline.
#[derive(Debug, Clone, Copy)]
enum Ends {
    Natural,
    Clamped { start: f64, end: f64 },
}

/// A cubic spline (C2) interpolating a table `(xᵢ, yᵢ)` with strictly increasing `xᵢ`, with
/// natural (`S'' = 0`) or clamped (given `S'`) ends; `S`, `S'` and `S''` are exact derivatives
/// of the piecewise cubic.
///
/// On interval `i` (`xᵢ ≤ x < xᵢ₊₁`, `hᵢ = xᵢ₊₁ − xᵢ`, `t = x − xᵢ`, `δᵢ = (yᵢ₊₁ − yᵢ)/hᵢ`), with
/// the knot second derivatives (moments) `Mᵢ = S''(xᵢ)`:
///
/// ```text
/// S(x) = yᵢ + bᵢ t + Mᵢ/2 t² + (Mᵢ₊₁ − Mᵢ)/(6hᵢ) t³,    bᵢ = δᵢ − hᵢ (2Mᵢ + Mᵢ₊₁)/6
/// ```
///
/// and continuity of `S'` at the interior knots gives the tridiagonal system
///
/// ```text
/// hᵢ₋₁ Mᵢ₋₁ + 2(hᵢ₋₁ + hᵢ) Mᵢ + hᵢ Mᵢ₊₁ = 6(δᵢ − δᵢ₋₁)
/// ```
///
/// closed by `M₀ = Mₙ = 0` (natural), by `2h₀M₀ + h₀M₁ = 6(δ₀ − s₀)` and
/// `hₙ₋₁Mₙ₋₁ + 2hₙ₋₁Mₙ = 6(sₙ − δₙ₋₁)` (clamped end slopes `s₀`, `sₙ`), or by wrapping the
/// indices around the period (periodic: `Mₙ = M₀`, `hₙ₋₁`, `δₙ₋₁` precede knot 0), which makes the
/// system cyclic tridiagonal. Every system is strictly diagonally dominant, so it is solved
/// without pivoting (Thomas; Sherman–Morrison for the cyclic corners).
///
/// Outside `[x₀, xₙ]` the spline is extended by the chosen [`Extrapolation`]:
/// [`Extrapolation::Linear`] continues along the end tangent (C1 across the ends, and C2 for a
/// natural spline), [`Extrapolation::Constant`] holds `y₀`/`yₙ` with `S' = S'' = 0` (a jump in
/// `S'` unless the end slope is zero). Derivatives are right-continuous at `x₀` and `xₙ`.
///
/// ```
/// use mbd_core::function::{CubicSpline, Extrapolation, ScalarFunction};
/// // Load torque (N m) against speed (rad/s).
/// let load = CubicSpline::natural([0.0, 100.0, 200.0, 400.0], [0.0, 8.0, 30.0, 120.0], Extrapolation::Linear)?;
/// assert_eq!(load.value(200.0), 30.0);
/// assert_eq!(load.second_derivative(0.0), 0.0); // natural end
/// # Ok::<(), mbd_core::function::FunctionError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    pieces: Pieces,
    /// `y₀`, `yₙ`: the end ordinates, returned exactly at and beyond the ends.
    y_ends: [f64; 2],
    /// `S'(x₀)`, `S'(xₙ)`: the end slopes used by linear extrapolation, `[f]/[x]`.
    slope_ends: [f64; 2],
    extrapolation: Extrapolation,
}

impl CubicSpline {
    /// Natural spline (`S''(x₀) = S''(xₙ) = 0`) through abscissae `x` (strictly increasing,
    /// unit of the argument) and ordinates `y` (unit of `f`): at least 2 points, all finite.
    pub fn natural(
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        extrapolation: Extrapolation,
    ) -> Result<Self, FunctionError> {
        Self::build(x.into(), y.into(), Ends::Natural, extrapolation)
    }

    /// Clamped spline with end slopes `S'(x₀) = slope_start`, `S'(xₙ) = slope_end` (`[f]/[x]`)
    /// through abscissae `x` (strictly increasing) and ordinates `y`: at least 2 points, all
    /// finite. A clamped spline reproduces any cubic polynomial given its end slopes.
    pub fn clamped(
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        slope_start: f64,
        slope_end: f64,
        extrapolation: Extrapolation,
    ) -> Result<Self, FunctionError> {
        let start = super::finite("CubicSpline", "start slope", slope_start)?;
        let end = super::finite("CubicSpline", "end slope", slope_end)?;
        Self::build(
            x.into(),
            y.into(),
            Ends::Clamped { start, end },
            extrapolation,
        )
    }

    fn build(
        x: Vec<f64>,
        y: Vec<f64>,
        ends: Ends,
        extrapolation: Extrapolation,
    ) -> Result<Self, FunctionError> {
        validate_table("CubicSpline", &x, &y, 2)?;
        let n = x.len() - 1; // intervals
        let (h, delta) = widths_and_slopes(&x, &y);
        let (mut sub, mut diag, mut sup, mut rhs) = (
            vec![0.0; n + 1],
            vec![0.0; n + 1],
            vec![0.0; n + 1],
            vec![0.0; n + 1],
        );
        for i in 1..n {
            sub[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            sup[i] = h[i];
            rhs[i] = 6.0 * (delta[i] - delta[i - 1]);
        }
        match ends {
            Ends::Natural => {
                diag[0] = 1.0;
                diag[n] = 1.0;
            }
            Ends::Clamped { start, end } => {
                diag[0] = 2.0 * h[0];
                sup[0] = h[0];
                rhs[0] = 6.0 * (delta[0] - start);
                sub[n] = h[n - 1];
                diag[n] = 2.0 * h[n - 1];
                rhs[n] = 6.0 * (end - delta[n - 1]);
            }
        }
        let m = solve_tridiagonal(&sub, &diag, &sup, &rhs);
        let y_ends = [y[0], y[n]];
        let pieces = Pieces::from_moments(x, &y, &m);
        let slope_ends = [pieces.coef[0][1], pieces.at_end()[1]];
        Ok(CubicSpline {
            pieces,
            y_ends,
            slope_ends,
            extrapolation,
        })
    }

    /// The knots `xᵢ`.
    pub fn knots(&self) -> &[f64] {
        &self.pieces.x
    }

    /// The extrapolation outside `[x₀, xₙ]`.
    pub fn extrapolation(&self) -> Extrapolation {
        self.extrapolation
    }

    /// `[S, S', S'']` at `x`, extrapolated outside the table.
    fn evaluate(&self, x: f64) -> [f64; 3] {
        let knots = &self.pieces.x;
        let (x_end, side) = if x < knots[0] {
            (knots[0], 0)
        } else if x >= knots[knots.len() - 1] {
            (knots[knots.len() - 1], 1)
        } else {
            return self.pieces.at(x);
        };
        let (y, s) = (self.y_ends[side], self.slope_ends[side]);
        match self.extrapolation {
            Extrapolation::Constant => [y, 0.0, 0.0],
            Extrapolation::Linear => [y + s * (x - x_end), s, 0.0],
        }
    }
}

impl ScalarFunction for CubicSpline {
    fn value(&self, x: f64) -> f64 {
        self.evaluate(x)[0]
    }
    fn derivative(&self, x: f64) -> f64 {
        self.evaluate(x)[1]
    }
    fn second_derivative(&self, x: f64) -> f64 {
        self.evaluate(x)[2]
    }
}

/// A periodic cubic spline (C2 everywhere, including across the period) of period `P`, e.g.
/// a cylinder-pressure trace over 720° = 4π rad of crank angle.
///
/// The table gives one period, `x₀ < x₁ < … < xₙ₋₁ < x₀ + P`, **without** the closing point:
/// the constructor closes the period itself with `(x₀ + P, y₀)`, so the first and last
/// ordinates match by construction (a table whose last abscissa reaches `x₀ + P` is rejected
/// with [`FunctionError::BeyondPeriod`]). At any `x` the spline reads the wrapped abscissa
/// `x₀ + (x − x₀).rem_euclid(P)`; `S`, `S'` and `S''` are exact derivatives of the periodic
/// piecewise cubic (the pieces and the cyclic system are those of [`CubicSpline`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicSpline {
    /// `n + 1` knots including the closing knot `x₀ + P`.
    pieces: Pieces,
    /// `P`, unit of `x` (rad for a crank angle).
    period: f64,
}

impl PeriodicSpline {
    /// One period of a table: abscissae `x` (strictly increasing, all before `x[0] + period`,
    /// unit of the argument) and ordinates `y` (unit of `f`), at least 2 points, all finite;
    /// `period > 0` in the unit of `x`. The closing point `(x[0] + period, y[0])` is added here.
    pub fn new(
        x: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        period: f64,
    ) -> Result<Self, FunctionError> {
        let (x, y) = (x.into(), y.into());
        Self::validate(&x, &y, period)?;
        Ok(Self::build(x, y, period))
    }

    /// As [`new`](Self::new), with the abscissae and the period in **degrees** (e.g. crank angle
    /// 0°…719° with `period_deg = 720`). They are converted to radians: the spline's argument is
    /// in rad, and its derivatives are per rad and per rad². Errors report the degrees given.
    pub fn from_degrees(
        x_deg: impl Into<Vec<f64>>,
        y: impl Into<Vec<f64>>,
        period_deg: f64,
    ) -> Result<Self, FunctionError> {
        let (x_deg, y) = (x_deg.into(), y.into());
        Self::validate(&x_deg, &y, period_deg)?;
        let x: Vec<f64> = x_deg.iter().map(|d| d.to_radians()).collect();
        let period = period_deg.to_radians();
        // Rounding to radians cannot reorder the table, but could merge two abscissae closer
        // than an ulp; that (only) would be reported here, in radians.
        Self::validate(&x, &y, period)?;
        Ok(Self::build(x, y, period))
    }

    fn validate(x: &[f64], y: &[f64], period: f64) -> Result<(), FunctionError> {
        const F: &str = "PeriodicSpline";
        if !(period.is_finite() && period > 0.0) {
            return Err(FunctionError::InvalidPeriod {
                function: F,
                found: period,
            });
        }
        validate_table(F, x, y, 2)?;
        let (last, end) = (x.len() - 1, x[0] + period);
        if x[last] >= end {
            return Err(FunctionError::BeyondPeriod {
                function: F,
                end,
                index: last,
                value: x[last],
            });
        }
        Ok(())
    }

    /// Builds from a validated table (without its closing point).
    fn build(mut x: Vec<f64>, mut y: Vec<f64>, period: f64) -> Self {
        x.push(x[0] + period);
        y.push(y[0]);
        let n = x.len() - 1; // intervals = unknown moments M₀…Mₙ₋₁ (Mₙ = M₀)
        let (h, delta) = widths_and_slopes(&x, &y);
        let prev = |i: usize| (i + n - 1) % n;
        let sub: Vec<f64> = (0..n).map(|i| h[prev(i)]).collect();
        let sup: Vec<f64> = h.clone();
        let diag: Vec<f64> = (0..n).map(|i| 2.0 * (h[prev(i)] + h[i])).collect();
        let rhs: Vec<f64> = (0..n).map(|i| 6.0 * (delta[i] - delta[prev(i)])).collect();
        let mut m = if n == 2 {
            // Both neighbours of each knot are the other knot: a dense 2×2 system.
            let (a, b) = (diag[0], sub[0] + sup[0]);
            let (c, d) = (sub[1] + sup[1], diag[1]);
            let det = a * d - b * c;
            vec![
                (rhs[0] * d - b * rhs[1]) / det,
                (a * rhs[1] - c * rhs[0]) / det,
            ]
        } else {
            solve_cyclic(&sub, &diag, &sup, &rhs)
        };
        m.push(m[0]);
        PeriodicSpline {
            pieces: Pieces::from_moments(x, &y, &m),
            period,
        }
    }

    /// The period `P`, unit of `x` (rad for [`from_degrees`](Self::from_degrees)).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// The knots of one period, `x₀ … xₙ₋₁` and the closing knot `x₀ + P` (unit of `x`).
    pub fn knots(&self) -> &[f64] {
        &self.pieces.x
    }

    /// `x` wrapped into `[x₀, x₀ + P]` (`x` itself if already in `[x₀, x₀ + P)`; rounding in
    /// `rem_euclid` may land exactly on `x₀ + P`, which the last piece covers).
    fn wrap(&self, x: f64) -> f64 {
        let x0 = self.pieces.x[0];
        if x0 <= x && x < x0 + self.period {
            x
        } else {
            x0 + (x - x0).rem_euclid(self.period)
        }
    }

    /// `[S, S', S'']` at the wrapped abscissa.
    fn evaluate(&self, x: f64) -> [f64; 3] {
        self.pieces.at(self.wrap(x))
    }
}

impl ScalarFunction for PeriodicSpline {
    fn value(&self, x: f64) -> f64 {
        self.evaluate(x)[0]
    }
    fn derivative(&self, x: f64) -> f64 {
        self.evaluate(x)[1]
    }
    fn second_derivative(&self, x: f64) -> f64 {
        self.evaluate(x)[2]
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::assert_derivatives_match_fd;
    use super::*;
    use std::f64::consts::{PI, TAU};

    /// A non-uniform table.
    const X: [f64; 7] = [-1.0, -0.3, 0.4, 1.0, 1.9, 2.2, 3.0];
    const Y: [f64; 7] = [0.5, -1.2, 0.3, 2.0, 1.1, 1.4, -0.6];

    /// `p(x) = 1 − 2x + 0.5x² + 0.3x³` and its derivatives.
    fn cubic(x: f64) -> [f64; 3] {
        [
            1.0 - 2.0 * x + 0.5 * x * x + 0.3 * x * x * x,
            -2.0 + x + 0.9 * x * x,
            1.0 + 1.8 * x,
        ]
    }

    fn splines() -> Vec<(&'static str, CubicSpline)> {
        vec![
            (
                "natural",
                CubicSpline::natural(X, Y, Extrapolation::Linear).unwrap(),
            ),
            (
                "clamped",
                CubicSpline::clamped(X, Y, 3.0, -2.0, Extrapolation::Constant).unwrap(),
            ),
        ]
    }

    #[test]
    fn spline_interpolates_its_knots() {
        for (name, s) in splines() {
            for (i, (&x, &y)) in X.iter().zip(&Y).enumerate() {
                assert!(
                    (s.value(x) - y).abs() <= 1e-14,
                    "{name}: S(x[{i}]) = {}",
                    s.value(x)
                );
                if i > 0 {
                    // the piece to the left ends on the knot too
                    let left = s.pieces.eval(i - 1, x - X[i - 1])[0];
                    assert!((left - y).abs() <= 1e-14, "{name}: S(x[{i}]⁻) = {left}");
                }
            }
        }
    }

    #[test]
    fn spline_is_c2_at_interior_knots() {
        for (name, s) in splines() {
            for i in 1..X.len() - 1 {
                let left = s.pieces.eval(i - 1, X[i] - X[i - 1]);
                let right = s.pieces.eval(i, 0.0);
                for k in 0..3 {
                    assert!(
                        (left[k] - right[k]).abs() <= 1e-12,
                        "{name}: S^({k}) jumps at x[{i}]"
                    );
                }
            }
        }
    }

    #[test]
    fn clamped_spline_reproduces_a_cubic() {
        let y: Vec<f64> = X.iter().map(|&x| cubic(x)[0]).collect();
        let (s0, sn) = (cubic(X[0])[1], cubic(X[6])[1]);
        let s = CubicSpline::clamped(X, y.clone(), s0, sn, Extrapolation::Linear).unwrap();
        let mut worst = 0.0_f64;
        // over [x₀, xₙ): at xₙ itself the (right-continuous) extrapolation takes over
        for k in 0..400 {
            let x = -1.0 + 4.0 * f64::from(k) / 400.0;
            let exact = cubic(x);
            let got = [s.value(x), s.derivative(x), s.second_derivative(x)];
            for j in 0..3 {
                worst = worst.max((got[j] - exact[j]).abs());
            }
        }
        let end = [s.value(3.0), s.derivative(3.0)];
        worst = worst.max((end[0] - cubic(3.0)[0]).abs());
        worst = worst.max((end[1] - cubic(3.0)[1]).abs());
        assert!(worst <= 1e-12, "clamped spline misses the cubic by {worst}");
        // The natural spline cannot (p'' ≠ 0 at the ends): the check above can fail.
        let natural = CubicSpline::natural(X, y, Extrapolation::Linear).unwrap();
        assert!((natural.value(-0.8) - cubic(-0.8)[0]).abs() > 1e-3);
    }

    #[test]
    fn ends_and_extrapolation() {
        let natural = CubicSpline::natural(X, Y, Extrapolation::Linear).unwrap();
        assert_eq!(natural.second_derivative(X[0]), 0.0);
        assert_eq!(natural.second_derivative(3.0), 0.0);
        assert!(natural.pieces.at_end()[2].abs() < 1e-12);
        let s3 = natural.derivative(3.0);
        approx::assert_relative_eq!(natural.value(4.0), Y[6] + s3, epsilon = 1e-14);
        // linear extrapolation is C1 across both ends
        for x_end in [X[0], X[6]] {
            let inside = if x_end < 0.0 {
                x_end + 1e-9
            } else {
                x_end - 1e-9
            };
            let outside = if x_end < 0.0 {
                x_end - 1e-9
            } else {
                x_end + 1e-9
            };
            assert!((natural.value(inside) - natural.value(outside)).abs() < 1e-8);
            assert!((natural.derivative(inside) - natural.derivative(outside)).abs() < 1e-8);
        }
        let clamped = CubicSpline::clamped(X, Y, 3.0, -2.0, Extrapolation::Linear).unwrap();
        approx::assert_relative_eq!(clamped.derivative(X[0]), 3.0, epsilon = 1e-12);
        approx::assert_relative_eq!(clamped.derivative(X[6] - 1e-12), -2.0, epsilon = 1e-9);
        approx::assert_relative_eq!(clamped.value(5.0), Y[6] - 2.0 * 2.0, epsilon = 1e-12);
        let held = CubicSpline::clamped(X, Y, 3.0, -2.0, Extrapolation::Constant).unwrap();
        assert_eq!(
            [
                held.value(-5.0),
                held.derivative(-5.0),
                held.second_derivative(-5.0)
            ],
            [Y[0], 0.0, 0.0]
        );
        assert_eq!([held.value(3.0), held.derivative(3.0)], [Y[6], 0.0]);
        // two points: the natural spline is the chord
        let chord = CubicSpline::natural([0.0, 2.0], [1.0, 5.0], Extrapolation::Linear).unwrap();
        assert_eq!([chord.value(0.5), chord.derivative(0.5)], [2.0, 2.0]);
    }

    /// One period of `sin` on `n` uniform knots starting at `x0 = 1` (where `sin'' ≠ 0`, so a
    /// non-periodic end condition would show).
    fn periodic_sin(n: u32) -> (PeriodicSpline, f64) {
        let x0 = 1.0;
        let h = TAU / f64::from(n);
        let x: Vec<f64> = (0..n).map(|i| x0 + h * f64::from(i)).collect();
        let y: Vec<f64> = x.iter().map(|x| x.sin()).collect();
        (PeriodicSpline::new(x, y, TAU).unwrap(), h)
    }

    #[test]
    fn periodic_spline_of_sin_is_within_the_h4_h3_bounds() {
        // n = 32 knots, h = 2π/32 ≈ 0.196; ‖sin⁗‖ = 1. Hall & Meyer bounds:
        // |S − f| ≤ 5/384 h⁴ ≈ 1.9e-5, |S' − f'| ≤ h³/24 ≈ 3.2e-4, |S'' − f''| ≤ 3/8 h² ≈ 1.4e-2.
        let (s, h) = periodic_sin(32);
        let bounds = [5.0 / 384.0 * h.powi(4), h.powi(3) / 24.0, 3.0 / 8.0 * h * h];
        let mut worst = [0.0_f64; 3];
        for k in 0..32 * 64 {
            let x = 1.0 + TAU * f64::from(k) / (32.0 * 64.0);
            let exact = [x.sin(), x.cos(), -x.sin()];
            let got = [s.value(x), s.derivative(x), s.second_derivative(x)];
            for j in 0..3 {
                worst[j] = worst[j].max((got[j] - exact[j]).abs());
            }
        }
        eprintln!("periodic sin, h = {h}: max errors {worst:?}, bounds {bounds:?}");
        for j in 0..3 {
            assert!(
                worst[j] <= bounds[j],
                "S^({j}) error {} > bound {}",
                worst[j],
                bounds[j]
            );
        }
        // halving h divides the value error by about 16 (fourth order)
        let (s2, _) = periodic_sin(64);
        let worst2 = (0..64 * 64)
            .map(|k| 1.0 + TAU * f64::from(k) / (64.0 * 64.0))
            .map(|x| (s2.value(x) - x.sin()).abs())
            .fold(0.0, f64::max);
        let ratio = worst[0] / worst2;
        eprintln!("value error ratio h/(h/2) = {ratio}");
        assert!(
            (12.0..20.0).contains(&ratio),
            "value error ratio {ratio} for h → h/2"
        );
    }

    #[test]
    fn periodic_spline_is_periodic_across_the_wrap() {
        let uniform = periodic_sin(32).0;
        let x = [0.0, 0.4, 1.5, 2.1, 3.3, 4.0, 5.2];
        let y = [1.0, 3.0, 2.0, -1.0, 0.5, 0.0, 2.5];
        let uneven = PeriodicSpline::new(x, y, 2.0 * PI).unwrap();
        for (name, s) in [("uniform sin", uniform), ("uneven", uneven)] {
            let x0 = s.knots()[0];
            let end = x0 + s.period();
            let first = s.pieces.eval(0, 0.0);
            // The last piece at t = hₙ₋₁ (the left limit at x₀ + P) equals the first at t = 0:
            // S, S', S'' are continuous across the wrap to 1e-14.
            let seam = s.pieces.at_end();
            for k in 0..3 {
                assert!(
                    (seam[k] - first[k]).abs() <= 1e-14,
                    "{name}: S^({k}) jumps at the wrap: {seam:?} vs {first:?}"
                );
            }
            // Through the public API: one ulp before x₀ + P reads the last piece. Allow the
            // one-ulp Taylor step |S^(k+1)|·ulp on top of the 1e-14.
            let ulp = end - f64::from_bits(end.to_bits() - 1);
            let third = 6.0 * s.pieces.coef.last().unwrap()[3];
            let third_max = s
                .pieces
                .coef
                .iter()
                .map(|c| 6.0 * c[3].abs())
                .fold(0.0, f64::max);
            let slopes = [first[1], first[2], third];
            let before = f64::from_bits(end.to_bits() - 1);
            let left = [
                s.value(before),
                s.derivative(before),
                s.second_derivative(before),
            ];
            let right = [s.value(x0), s.derivative(x0), s.second_derivative(x0)];
            assert_eq!(right, first);
            for k in 0..3 {
                let tol = 1e-14 + 2.0 * slopes[k].abs() * ulp;
                assert!(
                    (left[k] - right[k]).abs() <= tol,
                    "{name}: S^({k}) left of the wrap {left:?} vs {right:?}"
                );
            }
            // Whole periods away the abscissa wraps onto the same point, to a few ulps.
            for xi in [0.3, 1.7, 4.4, 6.1] {
                for k in [-2.0, -1.0, 1.0, 2.0] {
                    let xs = xi + k * s.period();
                    let xw = s.wrap(xs);
                    let (xi_w, ulp_xs) = (s.wrap(xi), xs.abs() * f64::EPSILON);
                    assert!(
                        (xw - xi_w).abs() <= 4.0 * ulp_xs,
                        "{name}: {xs} wraps to {xw}, not {xi_w}"
                    );
                    let (a, b) = (s.evaluate(xi), s.evaluate(xs));
                    let lipschitz = [a[1], a[2], third_max];
                    for j in 0..3 {
                        let tol = 1e-14 + 2.0 * lipschitz[j].abs() * (xw - xi_w).abs();
                        assert!(
                            (a[j] - b[j]).abs() <= tol,
                            "{name}: S^({j})({xi}) vs S^({j})({xs})"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn periodic_spline_with_two_points() {
        // y = cos over [0, 2π) sampled at 0 and π: symmetric moments M₀ = −M₁.
        let s = PeriodicSpline::new([0.0, PI], [1.0, -1.0], TAU).unwrap();
        assert_eq!(s.value(0.0), 1.0);
        assert!((s.value(PI) + 1.0).abs() < 1e-15);
        assert!((s.value(TAU) - 1.0).abs() < 1e-15);
        approx::assert_relative_eq!(
            s.second_derivative(0.0),
            -s.second_derivative(PI),
            epsilon = 1e-12
        );
        assert!(s.derivative(0.0).abs() < 1e-15);
    }

    #[test]
    fn from_degrees_takes_degrees_and_works_in_radians() {
        // p(θ) = 1 + 0.5 cos(θ/2) over 720° of crank angle, sampled every 5° (0° … 715°)
        let deg: Vec<f64> = (0..144).map(|k| 5.0 * f64::from(k)).collect();
        let p: Vec<f64> = deg
            .iter()
            .map(|d| 1.0 + 0.5 * (d.to_radians() / 2.0).cos())
            .collect();
        let s = PeriodicSpline::from_degrees(deg, p, 720.0).unwrap();
        approx::assert_relative_eq!(s.period(), 4.0 * PI, epsilon = 1e-15);
        for theta in [0.2, 2.0, 7.0, 12.0] {
            approx::assert_relative_eq!(
                s.value(theta),
                1.0 + 0.5 * (theta / 2.0).cos(),
                epsilon = 1e-8
            );
            // per rad, not per degree
            approx::assert_relative_eq!(
                s.derivative(theta),
                -0.25 * (theta / 2.0).sin(),
                epsilon = 1e-6
            );
            approx::assert_relative_eq!(
                s.second_derivative(theta),
                -0.125 * (theta / 2.0).cos(),
                epsilon = 1e-3
            );
        }
        // 725° reads like 5°
        approx::assert_relative_eq!(
            s.value(725.0_f64.to_radians()),
            s.value(5.0_f64.to_radians()),
            epsilon = 1e-14
        );
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let xs = [-1.5, -0.7, 0.1, 0.65, 1.4, 2.0, 2.6, 3.7];
        for (name, s) in splines() {
            assert_derivatives_match_fd(name, &s, &xs);
        }
        let (p, _) = periodic_sin(20);
        assert_derivatives_match_fd("periodic", &p, &[-3.0, 0.05, 1.1, 2.5, 4.2, 7.0, 15.0]);
    }

    #[test]
    fn constructor_errors() {
        let lin = Extrapolation::Linear;
        let e = CubicSpline::natural([1.0], [1.0], lin).unwrap_err();
        assert_eq!(
            e.to_string(),
            "CubicSpline: expected at least 2 points, found 1"
        );
        let e = CubicSpline::natural([0.0, 2.0, 1.0], [1.0, 2.0, 3.0], lin).unwrap_err();
        assert_eq!(
            e.to_string(),
            "CubicSpline: expected strictly increasing abscissae, found x[2] = 1 after x[1] = 2"
        );
        let e = CubicSpline::clamped([0.0, 1.0], [1.0], 0.0, 0.0, lin).unwrap_err();
        assert_eq!(
            e.to_string(),
            "CubicSpline: expected one ordinate per abscissa (2 ordinates), found 1 ordinates"
        );
        let e = CubicSpline::natural([0.0, f64::INFINITY], [1.0, 2.0], lin).unwrap_err();
        assert_eq!(
            e.to_string(),
            "CubicSpline: expected a finite abscissa, found abscissa[1] = inf"
        );
        let e = CubicSpline::clamped([0.0, 1.0], [1.0, 2.0], f64::NAN, 0.0, lin).unwrap_err();
        assert_eq!(
            e.to_string(),
            "CubicSpline: expected a finite start slope, found NaN"
        );
        let e = CubicSpline::clamped([0.0, 1.0], [1.0, 2.0], 0.0, f64::NAN, lin).unwrap_err();
        assert_eq!(
            e.to_string(),
            "CubicSpline: expected a finite end slope, found NaN"
        );

        let e = PeriodicSpline::new([0.0, 1.0], [1.0, 2.0], 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected a finite period > 0, found 0"
        );
        let e = PeriodicSpline::new([0.0, 1.0], [1.0, 2.0], -TAU).unwrap_err();
        assert!(matches!(e, FunctionError::InvalidPeriod { found, .. } if found == -TAU));
        let e = PeriodicSpline::new([0.0, 1.0], [1.0, 2.0], f64::NAN).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected a finite period > 0, found NaN"
        );
        let e = PeriodicSpline::new([0.0], [1.0], 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected at least 2 points, found 1"
        );
        let e = PeriodicSpline::new([0.0, 1.0, 1.0], [1.0, 2.0, 3.0], 4.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected strictly increasing abscissae, found x[2] = 1 after x[1] = 1"
        );
        let e = PeriodicSpline::new([0.0, 1.0], [1.0, 2.0, 3.0], 4.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected one ordinate per abscissa (2 ordinates), found 3 ordinates"
        );
        let e = PeriodicSpline::new([0.0, 1.0], [1.0, f64::NAN], 4.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected a finite ordinate, found ordinate[1] = NaN"
        );
        // the closing point is added by the constructor: giving it is an error, in degrees
        let deg: Vec<f64> = (0..=72).map(|k| 10.0 * f64::from(k)).collect();
        let e = PeriodicSpline::from_degrees(deg, vec![1.0; 73], 720.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected every abscissa before x[0] + period = 720 (the closing point \
             (x[0] + period, y[0]) is added by the constructor), found x[72] = 720"
        );
        let e = PeriodicSpline::from_degrees([10.0, 20.0], [1.0, 2.0], -720.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "PeriodicSpline: expected a finite period > 0, found -720"
        );
    }
}
