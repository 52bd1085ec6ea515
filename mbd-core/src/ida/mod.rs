//! Safe wrapper around SUNDIALS IDA (variable-order BDF for `F(t, y, y') = 0`).
//!
//! Implement [`DaeProblem`] for the system, build an [`Ida`] from a consistent
//! initial state and call [`Ida::solve`] for each output time. IDA uses a dense
//! matrix and a dense LU solver, with the problem's analytic Jacobian if it
//! provides one ([`DaeProblem::has_jacobian`]) and its internal
//! difference-quotient Jacobian otherwise; or, if the problem has its own
//! linear solver ([`DaeProblem::has_linear_solver`], e.g. a sparse LU), that
//! solver, driven by IDA exactly like its own dense one.
//! SUNDIALS' own printing is disabled; its messages end up in [`IdaError`].
//!
//! ```no_run
//! use mbd_core::ida::{CallbackError, DaeProblem, Ida, IdaOptions};
//!
//! /// x' = v, v' = -x.
//! struct Oscillator;
//! impl DaeProblem for Oscillator {
//!     fn len(&self) -> usize { 2 }
//!     fn residual(&mut self, _t: f64, y: &[f64], yp: &[f64], r: &mut [f64])
//!         -> Result<(), CallbackError> {
//!         r[0] = yp[0] - y[1];
//!         r[1] = yp[1] + y[0];
//!         Ok(())
//!     }
//! }
//! let mut ida = Ida::new(Oscillator, 0.0, &[1.0, 0.0], &[0.0, -1.0], &[true, true],
//!                        &IdaOptions::default())?;
//! ida.solve(1.0)?;
//! println!("x(1) = {}", ida.y()[0]);
//! # Ok::<(), mbd_core::ida::IdaError>(())
//! ```

mod callbacks;
mod error;
mod ffi;

use std::ffi::{c_int, c_long};

use sundials_sys as sys;

pub use callbacks::NEWTON_RATE_FLOOR;
pub use error::IdaError;

use callbacks::{Failure, Origin, UserData};

/// Error a user callback reports to IDA.
#[derive(Debug, Clone, PartialEq)]
pub enum CallbackError {
    /// IDA may recover, e.g. by retrying with a smaller step (residual and
    /// Jacobian; for root functions it is treated as fatal).
    Recoverable,
    /// Integration must stop; the message ends up in the returned [`IdaError`].
    Fatal(String),
}

/// A DAE `F(t, y, y') = 0` of fixed size, with optional root (event) functions.
pub trait DaeProblem {
    /// Number of components of `y` (and of `y'` and the residual).
    fn len(&self) -> usize;

    /// Returns `true` if the problem has no components (never valid for IDA).
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Evaluates the residual `r = F(t, y, y')` at time `t` (s).
    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError>;

    /// Per component, the least absolute tolerance the problem's conditioning allows (in the
    /// component's unit), or `None` for none. IDA's error weights become
    /// `1/max(rtol min(|y_i|, cap_i) + atol_i, floor_i)`, in its local error test and its
    /// Newton convergence test alike: a component whose Newton solution is uncertain by more
    /// than its tolerance (round-off amplified by a nearly singular iteration matrix) is
    /// judged at that uncertainty instead of failing every step. Read at the start of every
    /// step (IDA computes its weights there), so it may change between steps; a length other
    /// than [`len`](Self::len) is ignored. Must not panic (read inside the weight callback).
    fn tolerance_floor(&self) -> Option<&[f64]> {
        None
    }

    /// True if [`tolerance_floor`](Self::tolerance_floor) may ever give a floor (IDA then
    /// computes its error weights through the crate's weight function).
    fn has_tolerance_floor(&self) -> bool {
        false
    }

    /// Told, each time IDA computes its error weights, the largest ratio of a component's
    /// [`tolerance_floor`](Self::tolerance_floor) to its tolerance (0 without floors; above
    /// 1 where a floor raised a tolerance), so that the floors' estimate can be made less
    /// often while they are far below every tolerance. Must not panic.
    fn note_tolerance_floor_ratio(&mut self, _ratio: f64) {}

    /// Drop the current [`tolerance_floor`](Self::tolerance_floor), so that the next
    /// setup estimates a new one. Called by [`Ida::reinit`]: a floor estimated at another
    /// state (before a re-basing of the angles, say) must not weigh the restart's first
    /// step. Must not panic.
    fn forget_tolerance_floor(&mut self) {}

    /// Number of root functions `g_i(t, y, y')`. Default: none.
    fn n_roots(&self) -> usize {
        0
    }

    /// Evaluates the root functions into `g` (length `n_roots()`); IDA stops
    /// where one of them changes sign.
    fn roots(
        &mut self,
        _t: f64,
        _y: &[f64],
        _yp: &[f64],
        _g: &mut [f64],
    ) -> Result<(), CallbackError> {
        Ok(())
    }

    /// Direction of root crossings to report, one per root: -1 decreasing,
    /// +1 increasing, 0 both. Default: all 0.
    fn root_directions(&self) -> Vec<i32> {
        vec![0; self.n_roots()]
    }

    /// Whether [`jacobian`](Self::jacobian) is implemented; when false IDA
    /// uses its internal difference quotients. Read once, by [`Ida::new`].
    fn has_jacobian(&self) -> bool {
        false
    }

    /// The iteration matrix `J = ∂F/∂y + c_j ∂F/∂y'` at `(t, y, y')`, with
    /// `r = F(t, y, y')` the residual there, into `jac` (dense, column-major,
    /// `n x n`; zeroed before the call): `J[(i, j)] = ∂F_i/∂y_j + c_j ∂F_i/∂y'_j`.
    ///
    /// Only called when [`has_jacobian`](Self::has_jacobian) returns true.
    /// [`CallbackError::Recoverable`] makes IDA retry with a smaller step;
    /// [`CallbackError::Fatal`] stops with [`IdaError::JacobianFailed`].
    fn jacobian(
        &mut self,
        _t: f64,
        _c_j: f64,
        _y: &[f64],
        _yp: &[f64],
        _r: &[f64],
        _jac: &mut DenseJacobian<'_>,
    ) -> Result<(), CallbackError> {
        Err(CallbackError::Fatal("no Jacobian".into()))
    }

    /// Whether the problem solves IDA's linear systems itself, through
    /// [`setup_linear`](Self::setup_linear) and
    /// [`solve_linear`](Self::solve_linear) (e.g. with a sparse LU). Read
    /// once, by [`Ida::new`]; when true, [`jacobian`](Self::jacobian) is never
    /// called (whatever [`has_jacobian`](Self::has_jacobian) says) and there
    /// are no difference-quotient residual evaluations.
    ///
    /// IDA treats such a solver exactly like its own dense direct solver (it
    /// is attached as a matrix-based direct SUNDIALS solver with a matrix
    /// that holds nothing): same decisions on when to form a new matrix, same
    /// Newton iteration, so the same steps up to round-off.
    fn has_linear_solver(&self) -> bool {
        false
    }

    /// Form and factor the iteration matrix `J = ∂F/∂y + c_j ∂F/∂y'` at
    /// `(t, y, y')`; `r` is `F(t, y, y')` there. `t` is the time of the step
    /// IDA is attempting (s), `(y, y')` its current Newton iterate (the
    /// predictor on a step's first iteration).
    ///
    /// Called whenever IDA would evaluate the Jacobian of its dense solver
    /// (it is IDA's Jacobian callback): on the first step (also after
    /// [`Ida::reinit`]), when `c_j` has moved outside `[0.6, 1/0.6]` times
    /// the `c_j` of the last factorization, when a Newton iteration with an
    /// old matrix failed, and on the retry after a failed step. Between calls
    /// IDA reuses the solver (modified Newton) through
    /// [`solve_linear`](Self::solve_linear), which answers for `c_j` changes.
    ///
    /// [`CallbackError::Recoverable`] makes IDA retry the step with a smaller
    /// step size (and this method is called again); [`CallbackError::Fatal`]
    /// stops with [`IdaError::LinearSolverFailed`].
    fn setup_linear(
        &mut self,
        _t: f64,
        _c_j: f64,
        _y: &[f64],
        _yp: &[f64],
        _r: &[f64],
    ) -> Result<(), CallbackError> {
        Err(CallbackError::Fatal("no linear solver".into()))
    }

    /// Solve `J x = b` in place (`b` has length [`len`](Self::len); on entry
    /// the right-hand side, on return `x`), where `J` is the iteration matrix
    /// at IDA's current Newton iterate `at` (the point of the last
    /// [`residual`](Self::residual) call). Called once per Newton iteration,
    /// always after a successful [`setup_linear`](Self::setup_linear).
    ///
    /// An approximate `J` is allowed (IDA's Newton iteration is a modified
    /// one): the simplest answer uses the last factorization, made at
    /// `c_j,f`, and scales the solution by `2 / (1 + c_j / c_j,f)` as IDA's
    /// own direct solvers do (IDA's scaling is switched off for a problem's
    /// own solver); a problem may also refactor here when it judges the old
    /// matrix too far off.
    ///
    /// [`CallbackError::Recoverable`] makes IDA retry: with a new
    /// [`setup_linear`](Self::setup_linear) if the factorization is an old
    /// one, otherwise with a smaller step size;
    /// [`CallbackError::Fatal`] stops with [`IdaError::LinearSolverFailed`].
    fn solve_linear(
        &mut self,
        _at: &NewtonIterate<'_>,
        _b: &mut [f64],
    ) -> Result<(), CallbackError> {
        Err(CallbackError::Fatal("no linear solver".into()))
    }
}

/// IDA's current Newton iterate, as handed to [`DaeProblem::solve_linear`].
#[derive(Debug, Clone, Copy)]
pub struct NewtonIterate<'a> {
    /// Time of the step being attempted, s.
    pub t: f64,
    /// Coefficient of `y'` in the iteration matrix `∂F/∂y + c_j ∂F/∂y'`.
    pub c_j: f64,
    /// The iterate `y`.
    pub y: &'a [f64],
    /// The iterate `y'`.
    pub yp: &'a [f64],
}

/// A dense `n x n` matrix stored column-major, as handed to
/// [`DaeProblem::jacobian`]: entry `(row, col)` is at `row + col * n`.
///
/// The accessors panic on out-of-range indices (a panic inside the Jacobian
/// callback is caught and reported as [`IdaError::CallbackPanicked`]).
#[derive(Debug)]
pub struct DenseJacobian<'a> {
    n: usize,
    data: &'a mut [f64],
}

impl<'a> DenseJacobian<'a> {
    /// Views `data` (length `n * n`, column-major) as an `n x n` matrix.
    ///
    /// # Panics
    /// If `data.len() != n * n`.
    pub fn new(n: usize, data: &'a mut [f64]) -> Self {
        assert_eq!(
            Some(data.len()),
            n.checked_mul(n),
            "a dense {n} x {n} matrix needs {n}² entries"
        );
        Self { n, data }
    }

    /// Number of rows (= number of columns).
    pub fn n(&self) -> usize {
        self.n
    }

    fn index(&self, row: usize, col: usize) -> usize {
        assert!(
            row < self.n && col < self.n,
            "Jacobian entry ({row}, {col}) out of range for a {n} x {n} matrix",
            n = self.n
        );
        row + col * self.n
    }

    /// Entry `(row, col)`.
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.data[self.index(row, col)]
    }

    /// Sets entry `(row, col)` to `value`.
    pub fn set(&mut self, row: usize, col: usize, value: f64) {
        let i = self.index(row, col);
        self.data[i] = value;
    }

    /// Adds `value` to entry `(row, col)`.
    pub fn add(&mut self, row: usize, col: usize, value: f64) {
        let i = self.index(row, col);
        self.data[i] += value;
    }

    /// All `n²` entries, column-major.
    pub fn as_slice(&self) -> &[f64] {
        self.data
    }

    /// All `n²` entries, column-major, mutably.
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        self.data
    }

    /// Column `col` (`n` entries, row 0 first), mutably.
    pub fn column_mut(&mut self, col: usize) -> &mut [f64] {
        let start = self.index(0, col);
        &mut self.data[start..start + self.n]
    }
}

/// Integrator settings.
#[derive(Debug, Clone)]
pub struct IdaOptions {
    /// Relative tolerance (dimensionless).
    pub rtol: f64,
    /// Absolute tolerance per component, in the component's unit; empty means
    /// `1e-8` for every component, otherwise its length must equal the
    /// problem length.
    pub atol: Vec<f64>,
    /// Largest step size, s. `None`: unlimited.
    pub max_step: Option<f64>,
    /// First step size to try, s. `None`: IDA estimates it.
    pub init_step: Option<f64>,
    /// Largest BDF order, 1..=5. `None`: 5.
    pub max_order: Option<usize>,
    /// Newton iterations allowed per step before a convergence failure (IDASetMaxNonlinIters).
    /// `None`: IDA's default, 4.
    pub max_nonlinear_iterations: Option<usize>,
    /// Largest number of internal steps per `solve` call. `None`: IDA's
    /// default (500); the `Default` options use 100 000.
    pub max_num_steps: Option<usize>,
    /// Per component, the largest `|y|` the relative tolerance applies to: the error weight
    /// is `1/(rtol min(|y|, cap) + atol)`. For coordinates whose magnitude means nothing
    /// beyond some size, such as the angle of a shaft that has turned a hundred radians,
    /// whose error would otherwise be allowed to grow with the angle. Empty: no caps.
    pub magnitude_cap: Vec<f64>,
    /// With the problem's own linear solver: stop a modified Newton iteration
    /// with an old matrix as soon as it is on course to fail IDA's convergence
    /// test, so that IDA forms a new matrix and restarts the step's iteration
    /// at once rather than after its last allowed iteration (see
    /// [`Statistics::newton_early_restarts`]).
    pub watch_newton: bool,
    /// The least `s = ρ/(1 − ρ)` with which Newton's first correction of a step is judged
    /// when the iteration matrix is from an earlier attempt (see [`NEWTON_RATE_FLOOR`], the
    /// default). `Some(0.0)` is IDA's own test, computed here; `None` leaves IDA's own
    /// convergence test in place (the two agree to the digit: see the tests).
    pub newton_rate_floor: Option<f64>,
    /// Leave algebraic components (`differential[i] == false`) out of the
    /// local error test (IDASetSuppressAlg).
    pub suppress_algebraic_error_test: bool,
    /// Time IDA must not step past, s (consumed once reached; see
    /// [`Ida::set_stop_time`]).
    pub stop_time: Option<f64>,
}

impl Default for IdaOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: Vec::new(),
            max_step: None,
            init_step: None,
            max_order: None,
            max_nonlinear_iterations: None,
            max_num_steps: Some(100_000),
            magnitude_cap: Vec::new(),
            watch_newton: true,
            newton_rate_floor: Some(NEWTON_RATE_FLOOR),
            suppress_algebraic_error_test: false,
            stop_time: None,
        }
    }
}

/// Absolute tolerance used for every component when `IdaOptions::atol` is empty.
pub const DEFAULT_ATOL: f64 = 1e-8;

/// How a successful [`Ida::solve`] call ended. Times in s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// `tout` was reached.
    Reached {
        /// Time reached (= `tout`), s.
        t: f64,
    },
    /// A root function crossed zero at `t`; see [`Ida::root_info`].
    Root {
        /// Time of the root, s.
        t: f64,
    },
    /// The stop time was reached before `tout`.
    StopTime {
        /// The stop time, s.
        t: f64,
    },
}

/// Solver counters, cumulative since construction or the last [`Ida::reinit`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Statistics {
    /// Internal steps taken.
    pub steps: u64,
    /// Residual evaluations by the integrator (excluding the Jacobian's).
    pub residual_evals: u64,
    /// Jacobian evaluations (with the problem's own linear solver: calls of
    /// [`DaeProblem::setup_linear`]).
    pub jacobian_evals: u64,
    /// Residual evaluations for the difference-quotient Jacobian.
    pub linear_residual_evals: u64,
    /// Linear-solver setups (IDAGetNumLinSolvSetups, one Jacobian or
    /// [`DaeProblem::setup_linear`] call each, including failed ones).
    pub linear_setups: u64,
    /// Linear solves: the Newton iterations (IDA solves once per iteration,
    /// with the problem's own solver one [`DaeProblem::solve_linear`] call).
    pub linear_solves: u64,
    /// Newton iterations.
    pub newton_iterations: u64,
    /// Newton convergence failures (the early restarts included).
    pub newton_failures: u64,
    /// Newton iterations with an old matrix stopped early because they were
    /// on course to fail (with [`IdaOptions::watch_newton`]); IDA counts each
    /// as a convergence failure and forms a new matrix for the same step.
    pub newton_early_restarts: u64,
    /// Local error test failures.
    pub error_test_failures: u64,
    /// BDF order used on the last step.
    pub last_order: i32,
    /// Size of the last step, s.
    pub last_step: f64,
    /// IDA's internal time, s (may be ahead of [`Ida::t`]).
    pub current_time: f64,
}

/// An IDA integrator owning its problem `P`.
pub struct Ida<P: DaeProblem> {
    // Fields drop top to bottom, and the order is load-bearing: IDA memory
    // holds pointers to the linear solver, the matrix and the user data, so it
    // is freed first; every SUNDIALS object was created from the context, so
    // the context goes last.
    mem: ffi::IdaMem,
    /// IDA's Newton solver with our convergence test (`callbacks::NewtonTest`), whose data
    /// is the user data: freed before it. `None`: IDA's own solver and test.
    _newton: Option<ffi::NewtonSolver>,
    // The problem's own solver's content is the user data: freed before it.
    _linear_solver: ffi::LinearSolver,
    /// Dense, or an empty shell with the problem's own linear solver.
    _matrix: ffi::Matrix,
    y: ffi::NVector,
    yp: ffi::NVector,
    /// Holds IDA's error weights for the Newton watch (see `UserData::newton`).
    _weights: ffi::NVector,
    user: ffi::OwnedBox<UserData<P>>,
    ctx: ffi::Context,
    t: f64,
    root_info: Vec<i32>,
    /// Re-initialized and not solved since: IDAReInit zeroes IDA's counters but the linear
    /// solver interface's (Jacobian and difference-quotient residual evaluations) only at
    /// the next solve, so until then those read as zero here too.
    reinit_pending: bool,
}

fn check_len(expected: usize, found: usize) -> Result<(), IdaError> {
    if expected == found {
        Ok(())
    } else {
        Err(IdaError::DimensionMismatch { expected, found })
    }
}

fn setup(ctx: &ffi::Context, function: &'static str, flag: c_int) -> Result<(), IdaError> {
    if flag == 0 {
        Ok(())
    } else {
        Err(IdaError::from_setup_flag(
            function,
            flag,
            ctx.take_message(),
        ))
    }
}

impl<P: DaeProblem> Ida<P> {
    /// Creates an integrator at time `t0` (s) from a consistent state
    /// (`F(t0, y0, yp0) = 0`; no initial-condition correction is done).
    ///
    /// `differential[i]` is true for differential components (IDASetId 1.0)
    /// and false for algebraic ones (0.0).
    pub fn new(
        problem: P,
        t0: f64,
        y0: &[f64],
        yp0: &[f64],
        differential: &[bool],
        options: &IdaOptions,
    ) -> Result<Self, IdaError> {
        let n = problem.len();
        if n == 0 {
            return Err(IdaError::IllegalInput {
                message: "the DAE has no components".into(),
            });
        }
        check_len(n, y0.len())?;
        check_len(n, yp0.len())?;
        check_len(n, differential.len())?;
        let atol = if options.atol.is_empty() {
            vec![DEFAULT_ATOL; n]
        } else {
            check_len(n, options.atol.len())?;
            options.atol.clone()
        };
        if !options.magnitude_cap.is_empty() {
            check_len(n, options.magnitude_cap.len())?;
        }
        if let Some(floor) = options.newton_rate_floor
            && !(floor.is_finite() && floor >= 0.0)
        {
            return Err(IdaError::IllegalInput {
                message: format!("newton_rate_floor must be finite and at least 0, got {floor}"),
            });
        }
        let n_roots = problem.n_roots();
        let has_tolerance_floor = problem.has_tolerance_floor();
        let has_linear_solver = problem.has_linear_solver();
        let has_jacobian = problem.has_jacobian() && !has_linear_solver;
        let mut directions = problem.root_directions();
        check_len(n_roots, directions.len())?;
        let max_order = match options.max_order {
            None => None,
            Some(k @ 1..=5) => Some(k as c_int),
            Some(k) => {
                return Err(IdaError::IllegalInput {
                    message: format!("max_order must be in 1..=5, got {k}"),
                });
            }
        };

        // Declaration order = reverse drop order on early return, as in `Ida`.
        let ctx = ffi::Context::new()?;
        let y = ffi::NVector::from_slice(y0, &ctx)?;
        let yp = ffi::NVector::from_slice(yp0, &ctx)?;
        // IDA's error weights are copied here for the Newton watch.
        let weights = ffi::NVector::from_slice(y0, &ctx)?;
        let mut user = ffi::OwnedBox::new(UserData {
            problem,
            len: n,
            n_roots,
            failure: None,
            ida_mem: std::ptr::null_mut(),
            weights: if options.magnitude_cap.iter().any(|c| c.is_finite()) || has_tolerance_floor {
                Some(callbacks::WeightRule {
                    rtol: options.rtol,
                    atol: atol.clone(),
                    cap: if options.magnitude_cap.is_empty() {
                        vec![f64::INFINITY; n]
                    } else {
                        options.magnitude_cap.clone()
                    },
                })
            } else {
                None
            },
            newton: callbacks::NewtonWatch::new(
                has_linear_solver && options.watch_newton,
                options.max_nonlinear_iterations.unwrap_or(4),
                weights.as_raw(),
            ),
            test: callbacks::NewtonTest::new(options.newton_rate_floor.unwrap_or(0.0)),
        });
        let (matrix, linear_solver) = if has_linear_solver {
            let matrix = ffi::Matrix::shell(&ctx)?;
            (matrix, ffi::LinearSolver::problem(&mut user, &ctx)?)
        } else {
            let matrix = ffi::Matrix::dense(n, &ctx)?;
            let solver = ffi::LinearSolver::dense(&y, &matrix, &ctx)?;
            (matrix, solver)
        };
        let mut newton = match options.newton_rate_floor {
            Some(_) => Some(ffi::NewtonSolver::new(&y, &ctx)?),
            None => None,
        };
        let mut mem = ffi::IdaMem::new(&ctx)?;

        mem.init(&mut user, t0, &y, &yp)
            .map_err(|(function, flag)| {
                IdaError::from_setup_flag(function, flag, ctx.take_message())
            })?;
        let atol = ffi::NVector::from_slice(&atol, &ctx)?;
        setup(
            &ctx,
            "IDASVtolerances",
            mem.set_tolerances(options.rtol, &atol),
        )?;
        if user.get().weights.is_some() {
            setup(&ctx, "IDAWFtolerances", mem.set_weight_function::<P>())?;
        }
        setup(
            &ctx,
            "IDASetLinearSolver",
            mem.set_linear_solver(&linear_solver, &matrix),
        )?;
        // After IDASetLinearSolver (which resets the Jacobian to the
        // difference quotients) and IDASetUserData (which IDASetJacFn copies
        // as the Jacobian's user data), both done above.
        if has_linear_solver {
            setup(&ctx, "IDASetJacFn", mem.set_linear_setup::<P>())?;
            setup(
                &ctx,
                "IDASetLinearSolutionScaling",
                mem.set_linear_solution_scaling(false),
            )?;
        } else if has_jacobian {
            setup(&ctx, "IDASetJacFn", mem.set_jacobian::<P>())?;
        }
        let id: Vec<f64> = differential
            .iter()
            .map(|&d| if d { 1.0 } else { 0.0 })
            .collect();
        setup(
            &ctx,
            "IDASetId",
            mem.set_id(&ffi::NVector::from_slice(&id, &ctx)?),
        )?;
        if let Some(nls) = newton.as_mut() {
            // IDASetNonlinearSolver installs IDA's convergence test; ours replaces it after.
            setup(&ctx, "IDASetNonlinearSolver", mem.set_newton_solver(nls))?;
            setup(
                &ctx,
                "SUNNonlinSolSetConvTestFn",
                nls.use_own_test(&mut user),
            )?;
        }
        if options.suppress_algebraic_error_test {
            setup(&ctx, "IDASetSuppressAlg", mem.set_suppress_alg(true))?;
        }
        if let Some(h) = options.max_step {
            setup(&ctx, "IDASetMaxStep", mem.set_max_step(h))?;
        }
        if let Some(h) = options.init_step {
            setup(&ctx, "IDASetInitStep", mem.set_init_step(h))?;
        }
        if let Some(k) = max_order {
            setup(&ctx, "IDASetMaxOrd", mem.set_max_order(k))?;
        }
        if let Some(k) = options.max_nonlinear_iterations {
            let k = c_int::try_from(k).unwrap_or(c_int::MAX);
            setup(
                &ctx,
                "IDASetMaxNonlinIters",
                mem.set_max_nonlinear_iterations(k),
            )?;
        }
        if let Some(steps) = options.max_num_steps {
            let steps = c_long::try_from(steps).unwrap_or(c_long::MAX);
            setup(&ctx, "IDASetMaxNumSteps", mem.set_max_num_steps(steps))?;
        }
        if let Some(t) = options.stop_time {
            setup(&ctx, "IDASetStopTime", mem.set_stop_time(t))?;
        }
        if n_roots > 0 {
            let count = c_int::try_from(n_roots).map_err(|_| IdaError::IllegalInput {
                message: format!("too many root functions: {n_roots}"),
            })?;
            setup(&ctx, "IDARootInit", mem.root_init::<P>(count))?;
            setup(
                &ctx,
                "IDASetRootDirection",
                mem.set_root_direction(&mut directions),
            )?;
        }

        Ok(Self {
            mem,
            _newton: newton,
            _linear_solver: linear_solver,
            _matrix: matrix,
            y,
            yp,
            _weights: weights,
            user,
            ctx,
            t: t0,
            root_info: vec![0; n_roots],
            reinit_pending: false,
        })
    }

    /// Advances to `tout` (s) in IDA_NORMAL mode (interpolating at `tout`).
    ///
    /// Returns early with [`StepOutcome::Root`] when a root function crosses
    /// zero (then [`root_info`](Self::root_info) tells which) or with
    /// [`StepOutcome::StopTime`] at the stop time. Afterwards [`t`](Self::t),
    /// [`y`](Self::y), [`yp`](Self::yp) hold the returned solution; after an
    /// error they hold the solution at the time IDA got to.
    pub fn solve(&mut self, tout: f64) -> Result<StepOutcome, IdaError> {
        self.reinit_pending = false;
        self.user.get_mut().failure = None;
        let _stale = self.ctx.take_message();
        let (flag, t) = self
            .mem
            .solve(&mut self.user, tout, self.t, &mut self.y, &mut self.yp);
        self.t = t;
        self.root_info.fill(0);
        match flag {
            sys::IDA_ROOT_RETURN => {
                setup(
                    &self.ctx,
                    "IDAGetRootInfo",
                    self.mem.root_info(&mut self.root_info),
                )?;
                Ok(StepOutcome::Root { t })
            }
            sys::IDA_TSTOP_RETURN => Ok(StepOutcome::StopTime { t }),
            f if f >= 0 => Ok(StepOutcome::Reached { t }),
            f => Err(self.solve_error(f, t)),
        }
    }

    fn solve_error(&mut self, flag: c_int, t: f64) -> IdaError {
        let message = self.ctx.take_message();
        match self.user.get_mut().failure.take() {
            Some(Failure::Panicked { t, message }) => IdaError::CallbackPanicked { t, message },
            Some(Failure::Fatal {
                origin: Origin::Residual,
                t,
                message,
            }) => IdaError::ResidualFailed { t, message },
            Some(Failure::Fatal {
                origin: Origin::Roots,
                t,
                ..
            }) => IdaError::RootFunctionFailed { t },
            Some(Failure::Fatal {
                origin: Origin::Jacobian,
                t,
                message,
            }) => IdaError::JacobianFailed { t, message },
            Some(Failure::Fatal {
                origin: Origin::LinearSetup,
                t,
                message,
            }) => IdaError::LinearSolverFailed {
                t,
                operation: "setup_linear",
                message,
            },
            Some(Failure::Fatal {
                origin: Origin::LinearSolve,
                t,
                message,
            }) => IdaError::LinearSolverFailed {
                t,
                operation: "solve_linear",
                message,
            },
            None => IdaError::from_solve_flag(flag, t, message),
        }
    }

    /// Which roots fired at the last [`StepOutcome::Root`]: one entry per root
    /// function, 0 none, +1 increasing, -1 decreasing. All 0 after any other
    /// outcome.
    pub fn root_info(&self) -> Vec<i32> {
        self.root_info.clone()
    }

    /// Restarts from a new consistent state at `t0` (s), e.g. after an event
    /// (IDAReInit). Options and root functions are kept; statistics restart
    /// from zero. A stop time already reached must be set again.
    pub fn reinit(&mut self, t0: f64, y0: &[f64], yp0: &[f64]) -> Result<(), IdaError> {
        let n = self.user.get().len;
        check_len(n, y0.len())?;
        check_len(n, yp0.len())?;
        // IDAReInit reads the state from `y`, `yp`: on failure they get the old state back.
        let (old_y, old_yp) = (self.y.as_slice().to_vec(), self.yp.as_slice().to_vec());
        self.y.as_mut_slice().copy_from_slice(y0);
        self.yp.as_mut_slice().copy_from_slice(yp0);
        if let Err(e) = setup(
            &self.ctx,
            "IDAReInit",
            self.mem.reinit(t0, &self.y, &self.yp),
        ) {
            self.y.as_mut_slice().copy_from_slice(&old_y);
            self.yp.as_mut_slice().copy_from_slice(&old_yp);
            return Err(e);
        }
        self.t = t0;
        self.root_info.fill(0);
        self.user.get_mut().newton.reset_counters();
        self.user.get_mut().test.reset();
        self.user.get_mut().problem.forget_tolerance_floor();
        self.reinit_pending = true;
        Ok(())
    }

    /// Time of the last returned solution, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// State `y` at [`t`](Self::t).
    pub fn y(&self) -> &[f64] {
        self.y.as_slice()
    }

    /// Derivative `y'` at [`t`](Self::t).
    pub fn yp(&self) -> &[f64] {
        self.yp.as_slice()
    }

    /// The problem.
    pub fn problem(&self) -> &P {
        &self.user.get().problem
    }

    /// The problem, mutably (e.g. to change parameters at an event; call
    /// [`reinit`](Self::reinit) afterwards if that makes the state jump).
    pub fn problem_mut(&mut self) -> &mut P {
        &mut self.user.get_mut().problem
    }

    /// Solver counters.
    pub fn statistics(&self) -> Statistics {
        let s = self.mem.stats();
        let count = |c: c_long| u64::try_from(c).unwrap_or(0);
        let linear = |c: c_long| if self.reinit_pending { 0 } else { count(c) };
        Statistics {
            steps: count(s.steps),
            residual_evals: count(s.residual_evals),
            jacobian_evals: linear(s.jacobian_evals),
            linear_residual_evals: linear(s.linear_residual_evals),
            linear_setups: count(s.linear_setups),
            linear_solves: count(s.newton_iterations),
            newton_iterations: count(s.newton_iterations),
            newton_failures: count(s.newton_failures),
            newton_early_restarts: self.user.get().newton.restarts,
            error_test_failures: count(s.error_test_failures),
            last_order: s.last_order,
            last_step: s.last_step,
            current_time: s.current_time,
        }
    }

    /// Sets the largest step size `h` (s); `0.0` means unlimited.
    pub fn set_max_step(&mut self, h: f64) -> Result<(), IdaError> {
        setup(&self.ctx, "IDASetMaxStep", self.mem.set_max_step(h))
    }

    /// Sets the first step size `h` (s) of the next integration from an initial or
    /// re-initialized state; `0.0` lets IDA estimate it.
    pub fn set_init_step(&mut self, h: f64) -> Result<(), IdaError> {
        setup(&self.ctx, "IDASetInitStep", self.mem.set_init_step(h))
    }

    /// Changes the relative tolerance and the absolute tolerances (one per component, in the
    /// components' units) from the next internal step on, without a restart: IDA recomputes
    /// its error weights at the start of every step and keeps its order, step size and
    /// history (after a tightening the next steps fail their error test and shorten, as
    /// after any change of conditions).
    ///
    /// Only with the crate's error-weight rule (installed when some cap of
    /// [`IdaOptions::magnitude_cap`] is finite or the problem has a
    /// [`DaeProblem::tolerance_floor`]), whose weight function reads the tolerances from the
    /// user data: IDASVtolerances and
    /// IDAWFtolerances clear IDA's pointer to the weight function's data, which IDA sets only
    /// in the setup of its first step, so neither may be called during a run (the next step
    /// would dereference a null pointer). Without the rule: [`IdaError::IllegalInput`].
    pub fn set_tolerances(&mut self, rtol: f64, atol: &[f64]) -> Result<(), IdaError> {
        check_len(self.user.get().len, atol.len())?;
        if !(rtol.is_finite() && rtol >= 0.0) || atol.iter().any(|a| !(a.is_finite() && *a >= 0.0))
        {
            return Err(IdaError::IllegalInput {
                message: format!(
                    "tolerances must be finite and at least 0 (rtol {rtol:e}, atol from {:e} to {:e})",
                    atol.iter().copied().fold(f64::INFINITY, f64::min),
                    atol.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                ),
            });
        }
        match self.user.get_mut().weights.as_mut() {
            Some(rule) => {
                rule.rtol = rtol;
                rule.atol.copy_from_slice(atol);
                Ok(())
            }
            None => Err(IdaError::IllegalInput {
                message: "the tolerances can change during a run only with the error-weight \
                          rule (IdaOptions::magnitude_cap with a finite cap, or a problem with a \
                          tolerance floor)"
                    .into(),
            }),
        }
    }

    /// Sets a time `t` (s) IDA must not step past; `solve` then returns
    /// [`StepOutcome::StopTime`] there. It is consumed once reached.
    pub fn set_stop_time(&mut self, t: f64) -> Result<(), IdaError> {
        setup(&self.ctx, "IDASetStopTime", self.mem.set_stop_time(t))
    }
}

#[cfg(test)]
mod tests;
