//! Errors reported by the IDA wrapper, in engineering terms.

use std::ffi::c_int;

use sundials_sys as sys;

use super::ffi;

/// Why IDA (or the wrapper around it) could not do what was asked.
///
/// Times `t` are the simulated time in seconds at which the failure occurred
/// (IDA's current internal time, or the time at which a callback failed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IdaError {
    /// The step budget (`IdaOptions::max_num_steps`) was used up before
    /// reaching `tout` (`IDA_TOO_MUCH_WORK`).
    #[error(
        "too much work: step budget exhausted before reaching tout, at t = {t} s (IDA_TOO_MUCH_WORK)"
    )]
    TooMuchWork {
        /// Simulated time reached, s.
        t: f64,
    },
    /// The requested tolerances are too tight for machine precision
    /// (`IDA_TOO_MUCH_ACC`).
    #[error("tolerances too tight for machine precision at t = {t} s (IDA_TOO_MUCH_ACC)")]
    TooMuchAccuracy {
        /// Simulated time reached, s.
        t: f64,
    },
    /// The local error test failed repeatedly or with the minimum step size
    /// (`IDA_ERR_FAIL`); often a discontinuity or an inconsistent state.
    #[error(
        "error test failed repeatedly (discontinuity or inconsistent state?) at t = {t} s (IDA_ERR_FAIL)"
    )]
    ErrorTestFailures {
        /// Simulated time reached, s.
        t: f64,
    },
    /// The Newton iteration failed to converge repeatedly or with the minimum
    /// step size (`IDA_CONV_FAIL`, `IDA_NLS_FAIL`).
    #[error("Newton iteration failed to converge repeatedly at t = {t} s (IDA_CONV_FAIL)")]
    ConvergenceFailures {
        /// Simulated time reached, s.
        t: f64,
    },
    /// Setting up (factorising) the Newton matrix failed, e.g. a singular
    /// Jacobian (`IDA_LINIT_FAIL`, `IDA_LSETUP_FAIL`, `IDA_NLS_SETUP_FAIL`).
    #[error("linear solver setup failed (singular Jacobian?) at t = {t} s (IDA_LSETUP_FAIL)")]
    LinearSetupFailed {
        /// Simulated time reached, s.
        t: f64,
    },
    /// Solving with the Newton matrix failed (`IDA_LSOLVE_FAIL`).
    #[error("linear solve failed at t = {t} s (IDA_LSOLVE_FAIL)")]
    LinearSolveFailed {
        /// Simulated time reached, s.
        t: f64,
    },
    /// The problem's analytic Jacobian reported an unrecoverable error (a
    /// [`CallbackError::Fatal`](super::CallbackError::Fatal) from
    /// [`DaeProblem::jacobian`](super::DaeProblem::jacobian); IDA then
    /// returns `IDA_LSETUP_FAIL`).
    #[error("Jacobian failed at t = {t} s: {message}")]
    JacobianFailed {
        /// Simulated time at which the Jacobian failed, s.
        t: f64,
        /// The callback's message.
        message: String,
    },
    /// The problem's own linear solver reported an unrecoverable error, a
    /// [`CallbackError::Fatal`](super::CallbackError::Fatal)
    /// from [`DaeProblem::setup_linear`](super::DaeProblem::setup_linear) or
    /// [`DaeProblem::solve_linear`](super::DaeProblem::solve_linear) (IDA then
    /// returns `IDA_LSETUP_FAIL` or `IDA_LSOLVE_FAIL`; a panic there is
    /// [`CallbackPanicked`](Self::CallbackPanicked)).
    #[error("linear solver ({operation}) failed at t = {t} s: {message}")]
    LinearSolverFailed {
        /// Simulated time of the Newton iteration that failed, s.
        t: f64,
        /// The failing callback: `"setup_linear"` or `"solve_linear"`.
        operation: &'static str,
        /// The callback's message.
        message: String,
    },
    /// The residual reported an unrecoverable error (`IDA_RES_FAIL`, or a
    /// [`CallbackError::Fatal`](super::CallbackError::Fatal) from the residual).
    #[error("residual failed at t = {t} s: {message}")]
    ResidualFailed {
        /// Simulated time at which the residual failed, s.
        t: f64,
        /// The callback's message, or IDA's.
        message: String,
    },
    /// The residual failed at its very first evaluation (`IDA_FIRST_RES_FAIL`).
    #[error("residual failed at its first evaluation (IDA_FIRST_RES_FAIL)")]
    FirstResidualFailed,
    /// The residual kept reporting recoverable errors and IDA gave up
    /// (`IDA_REP_RES_ERR`).
    #[error("residual reported recoverable errors repeatedly at t = {t} s (IDA_REP_RES_ERR)")]
    RepeatedResidualErrors {
        /// Simulated time reached, s.
        t: f64,
    },
    /// The root (event) function reported an error (`IDA_RTFUNC_FAIL`).
    #[error("root function failed at t = {t} s (IDA_RTFUNC_FAIL)")]
    RootFunctionFailed {
        /// Simulated time reached, s.
        t: f64,
    },
    /// Inequality constraints could not be satisfied (`IDA_CONSTR_FAIL`).
    #[error("inequality constraints could not be met at t = {t} s (IDA_CONSTR_FAIL)")]
    ConstraintFailure {
        /// Simulated time reached, s.
        t: f64,
    },
    /// An input was rejected (`IDA_ILL_INPUT`), e.g. a negative tolerance or a
    /// `tout` behind the current time.
    #[error("illegal input: {message}")]
    IllegalInput {
        /// What was wrong, in IDA's words where available.
        message: String,
    },
    /// A user callback panicked; the panic was caught and integration stopped.
    #[error("callback panicked at t = {t} s: {message}")]
    CallbackPanicked {
        /// Simulated time of the callback evaluation that panicked, s.
        t: f64,
        /// The panic payload, if it was a string.
        message: String,
    },
    /// Any other SUNDIALS failure (catch-all, mostly setup calls).
    #[error("{function} failed with {name} ({flag}): {message}")]
    Sundials {
        /// The SUNDIALS function that failed.
        function: &'static str,
        /// Its return flag.
        flag: i32,
        /// The flag's symbolic name.
        name: String,
        /// SUNDIALS' error message, if it reported one.
        message: String,
    },
    /// A slice had the wrong number of entries.
    #[error("dimension mismatch: expected {expected} entries, found {found}")]
    DimensionMismatch {
        /// Expected number of entries.
        expected: usize,
        /// Number of entries given.
        found: usize,
    },
}

impl IdaError {
    /// Maps a negative `IDASolve` return flag to an error at time `t` (s).
    /// `message` is IDA's error message, if the error handler recorded one.
    pub(super) fn from_solve_flag(flag: c_int, t: f64, message: Option<String>) -> Self {
        let message_or_name = || message.clone().unwrap_or_else(|| ffi::flag_name(flag));
        match flag {
            sys::IDA_TOO_MUCH_WORK => Self::TooMuchWork { t },
            sys::IDA_TOO_MUCH_ACC => Self::TooMuchAccuracy { t },
            sys::IDA_ERR_FAIL => Self::ErrorTestFailures { t },
            sys::IDA_CONV_FAIL | sys::IDA_NLS_FAIL => Self::ConvergenceFailures { t },
            sys::IDA_LINIT_FAIL | sys::IDA_LSETUP_FAIL | sys::IDA_NLS_SETUP_FAIL => {
                Self::LinearSetupFailed { t }
            }
            sys::IDA_LSOLVE_FAIL => Self::LinearSolveFailed { t },
            sys::IDA_RES_FAIL => Self::ResidualFailed {
                t,
                message: message_or_name(),
            },
            sys::IDA_FIRST_RES_FAIL => Self::FirstResidualFailed,
            sys::IDA_REP_RES_ERR => Self::RepeatedResidualErrors { t },
            sys::IDA_RTFUNC_FAIL => Self::RootFunctionFailed { t },
            sys::IDA_CONSTR_FAIL => Self::ConstraintFailure { t },
            sys::IDA_ILL_INPUT | sys::IDA_BAD_T | sys::IDA_BAD_K | sys::IDA_BAD_DKY => {
                Self::IllegalInput {
                    message: message_or_name(),
                }
            }
            // IDA_LINESEARCH_FAIL, IDA_NO_RECOVERY (IDACalcIC only), IDA_NLS_INIT_FAIL,
            // IDA_MEM_NULL, IDA_MEM_FAIL, IDA_NO_MALLOC, IDA_BAD_EWT, IDA_VECTOROP_ERR,
            // IDA_CONTEXT_ERR, IDA_UNRECOGNIZED_ERROR and anything unknown.
            _ => Self::sundials("IDASolve", flag, message),
        }
    }

    /// Maps a failed setup call (`function` returned `flag`) to an error.
    pub(super) fn from_setup_flag(
        function: &'static str,
        flag: c_int,
        message: Option<String>,
    ) -> Self {
        match flag {
            sys::IDA_ILL_INPUT => Self::IllegalInput {
                message: match message {
                    Some(m) => m,
                    None => format!("{function} rejected its input"),
                },
            },
            _ => Self::sundials(function, flag, message),
        }
    }

    fn sundials(function: &'static str, flag: c_int, message: Option<String>) -> Self {
        Self::Sundials {
            function,
            flag,
            name: ffi::flag_name(flag),
            message: message.unwrap_or_default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_flags_map_to_engineering_variants() {
        let t = 1.5;
        assert_eq!(
            IdaError::from_solve_flag(sys::IDA_TOO_MUCH_WORK, t, None),
            IdaError::TooMuchWork { t }
        );
        assert_eq!(
            IdaError::from_solve_flag(sys::IDA_CONV_FAIL, t, None),
            IdaError::ConvergenceFailures { t }
        );
        assert_eq!(
            IdaError::from_solve_flag(sys::IDA_REP_RES_ERR, t, None),
            IdaError::RepeatedResidualErrors { t }
        );
        assert_eq!(
            IdaError::from_solve_flag(sys::IDA_ILL_INPUT, t, Some("bad tout".into())),
            IdaError::IllegalInput {
                message: "bad tout".into()
            }
        );
    }

    #[test]
    fn unknown_flags_use_the_catch_all_with_the_flag_name() {
        match IdaError::from_solve_flag(sys::IDA_BAD_EWT, 0.0, None) {
            IdaError::Sundials {
                function,
                flag,
                name,
                ..
            } => {
                assert_eq!(function, "IDASolve");
                assert_eq!(flag, sys::IDA_BAD_EWT);
                assert_eq!(name, "IDA_BAD_EWT");
            }
            other => panic!("unexpected {other:?}"),
        }
        match IdaError::from_setup_flag("IDAFoo", -1234, None) {
            IdaError::Sundials { flag, name, .. } => {
                assert_eq!(flag, -1234);
                assert!(!name.is_empty());
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}
