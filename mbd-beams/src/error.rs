//! Why an element's parameters are refused, in the model's own terms.

/// A force element that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ElementError {
    /// A parameter outside its physical range (or not finite).
    #[error("{kind} \"{name}\": {parameter} must be {requirement}, got {value}")]
    InvalidParameter {
        /// The kind of element ("beam", "bushing", ...).
        kind: &'static str,
        /// The element's name.
        name: String,
        /// The parameter with its unit, e.g. "Young's modulus E (Pa)".
        parameter: &'static str,
        /// What it must be, e.g. "positive and finite".
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// A characteristic table that is not a function of deflection.
    #[error("{kind} \"{name}\": force table: {source}")]
    InvalidTable {
        /// The kind of element.
        kind: &'static str,
        /// The element's name.
        name: String,
        /// What is wrong with it.
        #[source]
        source: mbd_core::function::FunctionError,
    },
    /// A flexible shaft whose stations and segments do not fit together.
    #[error("flexible shaft \"{name}\": {reason}")]
    InvalidShaft {
        /// The shaft's name.
        name: String,
        /// Why.
        reason: String,
    },
}

/// Checks for one element's parameters, naming it in every error.
pub(crate) struct Check<'a> {
    pub kind: &'static str,
    pub name: &'a str,
}

impl Check<'_> {
    fn fail(&self, parameter: &'static str, requirement: &'static str, value: f64) -> ElementError {
        ElementError::InvalidParameter {
            kind: self.kind,
            name: self.name.to_string(),
            parameter,
            requirement,
            value,
        }
    }

    /// `value > 0` and finite.
    pub fn positive(&self, parameter: &'static str, value: f64) -> Result<f64, ElementError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(self.fail(parameter, "positive and finite", value))
        }
    }

    /// `value >= 0` and finite.
    pub fn non_negative(&self, parameter: &'static str, value: f64) -> Result<f64, ElementError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(self.fail(parameter, "non-negative and finite", value))
        }
    }

    /// Finite.
    pub fn finite(&self, parameter: &'static str, value: f64) -> Result<f64, ElementError> {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(self.fail(parameter, "finite", value))
        }
    }

    /// `value >= min` and finite.
    pub fn at_least(
        &self,
        parameter: &'static str,
        requirement: &'static str,
        value: f64,
        min: f64,
    ) -> Result<f64, ElementError> {
        if value.is_finite() && value >= min {
            Ok(value)
        } else {
            Err(self.fail(parameter, requirement, value))
        }
    }
}
