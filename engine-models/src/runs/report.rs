//! What every example's `summary.json` says about the solver.

use mbd_core::ida::Statistics;

/// Wall time and IDA's counters, flattened into a summary (`#[serde(flatten)]`).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct SolverReport {
    /// Wall time of the run, s.
    pub wall_time_s: f64,
    /// Internal steps.
    pub steps: u64,
    /// Residual evaluations.
    pub residual_evals: u64,
    /// Jacobian evaluations (iteration-matrix factorizations).
    pub jacobian_evals: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Local error test failures.
    pub error_test_failures: u64,
    /// Newton convergence failures.
    pub newton_failures: u64,
}

impl SolverReport {
    /// The report of a run that took `wall_time_s` with counters `stats`.
    pub fn new(stats: &Statistics, wall_time_s: f64) -> Self {
        SolverReport {
            wall_time_s,
            steps: stats.steps,
            residual_evals: stats.residual_evals,
            jacobian_evals: stats.jacobian_evals,
            newton_iterations: stats.newton_iterations,
            error_test_failures: stats.error_test_failures,
            newton_failures: stats.newton_failures,
        }
    }
}
