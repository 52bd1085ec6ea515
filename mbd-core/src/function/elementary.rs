//! Closed-form functions: constant, linear, polynomial, harmonic.

use super::{FunctionError, ScalarFunction, finite};

/// `f(x) = c`, `f' = f'' = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    c: f64,
}

impl Constant {
    /// The constant `c` (unit of `f`); fails if `c` is not finite.
    pub fn new(c: f64) -> Result<Self, FunctionError> {
        Ok(Constant {
            c: finite("Constant", "value", c)?,
        })
    }

    /// The constant `c`.
    pub fn c(&self) -> f64 {
        self.c
    }
}

impl ScalarFunction for Constant {
    fn value(&self, _x: f64) -> f64 {
        self.c
    }
    fn derivative(&self, _x: f64) -> f64 {
        0.0
    }
    fn second_derivative(&self, _x: f64) -> f64 {
        0.0
    }
}

/// `f(x) = a + b x`, `f' = b`, `f'' = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    a: f64,
    b: f64,
}

impl Linear {
    /// Intercept `a` (unit of `f`) and slope `b` (`[f]/[x]`, e.g. rad/s for a constant-speed
    /// angle of time); fails if either is not finite.
    pub fn new(a: f64, b: f64) -> Result<Self, FunctionError> {
        Ok(Linear {
            a: finite("Linear", "intercept", a)?,
            b: finite("Linear", "slope", b)?,
        })
    }

    /// Intercept `a = f(0)`.
    pub fn intercept(&self) -> f64 {
        self.a
    }

    /// Slope `b = f'`.
    pub fn slope(&self) -> f64 {
        self.b
    }
}

impl ScalarFunction for Linear {
    fn value(&self, x: f64) -> f64 {
        self.a + self.b * x
    }
    fn derivative(&self, _x: f64) -> f64 {
        self.b
    }
    fn second_derivative(&self, _x: f64) -> f64 {
        0.0
    }
}

/// `f(x) = c₀ + c₁ x + c₂ x² + … + cₙ xⁿ`, evaluated with its derivatives by Horner's scheme.
#[derive(Debug, Clone, PartialEq)]
pub struct Polynomial {
    /// `c₀ … cₙ`, ascending powers; `cₖ` in `[f]/[x]ᵏ`.
    coefficients: Vec<f64>,
}

impl Polynomial {
    /// Coefficients in ascending powers, `[c₀, c₁, …, cₙ]` (`cₖ` in `[f]/[x]ᵏ`); fails if there
    /// is none or one is not finite.
    pub fn new(coefficients: impl Into<Vec<f64>>) -> Result<Self, FunctionError> {
        let coefficients = coefficients.into();
        if coefficients.is_empty() {
            return Err(FunctionError::TooFew {
                function: "Polynomial",
                what: "coefficient",
                expected: 1,
                found: 0,
            });
        }
        if let Some((index, &value)) = coefficients
            .iter()
            .enumerate()
            .find(|(_, c)| !c.is_finite())
        {
            return Err(FunctionError::NotFinite {
                function: "Polynomial",
                what: "coefficient",
                index: Some(index),
                value,
            });
        }
        Ok(Polynomial { coefficients })
    }

    /// The coefficients `[c₀, …, cₙ]`, ascending powers.
    pub fn coefficients(&self) -> &[f64] {
        &self.coefficients
    }

    /// `(f, f', f'')` at `x` in one Horner pass.
    fn evaluate(&self, x: f64) -> (f64, f64, f64) {
        let (mut p, mut dp, mut half_ddp) = (0.0, 0.0, 0.0);
        for &c in self.coefficients.iter().rev() {
            half_ddp = half_ddp * x + dp;
            dp = dp * x + p;
            p = p * x + c;
        }
        (p, dp, 2.0 * half_ddp)
    }
}

impl ScalarFunction for Polynomial {
    fn value(&self, x: f64) -> f64 {
        self.evaluate(x).0
    }
    fn derivative(&self, x: f64) -> f64 {
        self.evaluate(x).1
    }
    fn second_derivative(&self, x: f64) -> f64 {
        self.evaluate(x).2
    }
}

/// `f(x) = A sin(ω x + φ) + offset`;
/// `f' = A ω cos(ω x + φ)`, `f'' = −A ω² sin(ω x + φ)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// `A`, unit of `f`.
    amplitude: f64,
    /// `ω`, rad per unit of `x` (rad/s for a function of time).
    omega: f64,
    /// `φ`, rad.
    phase: f64,
    /// Mean value, unit of `f`.
    offset: f64,
}

impl Harmonic {
    /// Amplitude `A` (unit of `f`), angular frequency `ω` (rad per unit of `x`, rad/s for a
    /// function of time), phase `φ` (rad) and offset (unit of `f`); fails if any is not finite.
    pub fn new(amplitude: f64, omega: f64, phase: f64, offset: f64) -> Result<Self, FunctionError> {
        const F: &str = "Harmonic";
        Ok(Harmonic {
            amplitude: finite(F, "amplitude", amplitude)?,
            omega: finite(F, "angular frequency", omega)?,
            phase: finite(F, "phase", phase)?,
            offset: finite(F, "offset", offset)?,
        })
    }

    /// Amplitude `A`.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }

    /// Angular frequency `ω`, rad per unit of `x`.
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Phase `φ`, rad.
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Offset (mean value).
    pub fn offset(&self) -> f64 {
        self.offset
    }
}

impl ScalarFunction for Harmonic {
    fn value(&self, x: f64) -> f64 {
        self.amplitude * (self.omega * x + self.phase).sin() + self.offset
    }
    fn derivative(&self, x: f64) -> f64 {
        self.amplitude * self.omega * (self.omega * x + self.phase).cos()
    }
    fn second_derivative(&self, x: f64) -> f64 {
        -self.amplitude * self.omega * self.omega * (self.omega * x + self.phase).sin()
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::assert_derivatives_match_fd;
    use super::*;

    const XS: [f64; 6] = [-2.3, -0.4, 0.0, 0.37, 1.1, 2.9];

    #[test]
    fn derivatives_match_finite_differences() {
        assert_derivatives_match_fd("Constant", &Constant::new(4.5).unwrap(), &XS);
        assert_derivatives_match_fd("Linear", &Linear::new(-1.0, 314.0).unwrap(), &XS);
        let p = Polynomial::new([1.0, -2.0, 0.5, 0.3, -0.05]).unwrap();
        assert_derivatives_match_fd("Polynomial", &p, &XS);
        let h = Harmonic::new(2.0, 3.0, 0.4, -1.0).unwrap();
        assert_derivatives_match_fd("Harmonic", &h, &XS);
    }

    #[test]
    fn closed_forms_hold() {
        let c = Constant::new(4.5).unwrap();
        assert_eq!(
            (c.value(9.0), c.derivative(9.0), c.second_derivative(9.0)),
            (4.5, 0.0, 0.0)
        );
        let l = Linear::new(-1.0, 2.0).unwrap();
        assert_eq!(
            (l.value(3.0), l.derivative(3.0), l.second_derivative(3.0)),
            (5.0, 2.0, 0.0)
        );
        // 1 − 2x + 0.5x² + 0.3x³ at x = 2: 1 − 4 + 2 + 2.4; f' = −2 + x + 0.9x²; f'' = 1 + 1.8x.
        let p = Polynomial::new(vec![1.0, -2.0, 0.5, 0.3]).unwrap();
        approx::assert_relative_eq!(p.value(2.0), 1.4, epsilon = 1e-14);
        approx::assert_relative_eq!(p.derivative(2.0), 3.6, epsilon = 1e-14);
        approx::assert_relative_eq!(p.second_derivative(2.0), 4.6, epsilon = 1e-14);
        let constant_poly = Polynomial::new([7.0]).unwrap();
        assert_eq!(constant_poly.value(3.0), 7.0);
        assert_eq!(constant_poly.second_derivative(3.0), 0.0);
        let h = Harmonic::new(2.0, 3.0, 0.4, -1.0).unwrap();
        approx::assert_relative_eq!(h.value(0.5), 2.0 * 1.9_f64.sin() - 1.0, epsilon = 1e-14);
    }

    #[test]
    fn constructor_errors() {
        let e = Constant::new(f64::NAN).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Constant: expected a finite value, found NaN"
        );
        let e = Linear::new(0.0, f64::INFINITY).unwrap_err();
        assert_eq!(e.to_string(), "Linear: expected a finite slope, found inf");
        let e = Linear::new(f64::NEG_INFINITY, 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Linear: expected a finite intercept, found -inf"
        );
        let e = Polynomial::new(Vec::new()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Polynomial: expected at least 1 coefficient, found 0"
        );
        let e = Polynomial::new([1.0, 2.0, f64::NAN]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Polynomial: expected a finite coefficient, found coefficient[2] = NaN"
        );
        let e = Harmonic::new(1.0, f64::NAN, 0.0, 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "Harmonic: expected a finite angular frequency, found NaN"
        );
        for (args, what) in [
            ([f64::NAN, 1.0, 0.0, 0.0], "amplitude"),
            ([1.0, 1.0, f64::NAN, 0.0], "phase"),
            ([1.0, 1.0, 0.0, f64::NAN], "offset"),
        ] {
            let e = Harmonic::new(args[0], args[1], args[2], args[3]).unwrap_err();
            assert_eq!(
                e.to_string(),
                format!("Harmonic: expected a finite {what}, found NaN")
            );
        }
    }
}
