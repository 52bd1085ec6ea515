//! `extern "C"` trampolines through which SUNDIALS calls back into Rust.
//!
//! No panic may unwind into C: every trampoline that calls the problem runs it inside
//! `catch_unwind`, records the failure in [`UserData`] and returns a flag (the Newton
//! convergence test calls no problem code and cannot panic; the error-weight function's
//! calls of the problem's tolerance floor are caught but not recorded: IDA then stops with
//! its error-weight failure).
#![allow(unsafe_code)]

use std::any::Any;
use std::cell::RefCell;
use std::ffi::{CStr, c_char, c_int, c_long, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use sundials_sys as sys;

use super::{CallbackError, DaeProblem, DenseJacobian};

/// Which user callback failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Origin {
    Residual,
    Roots,
    Jacobian,
    /// `DaeProblem::setup_linear`.
    LinearSetup,
    /// `DaeProblem::solve_linear`.
    LinearSolve,
}

/// An unrecoverable callback failure, recorded for `Ida::solve`.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Failure {
    /// The callback returned `CallbackError::Fatal(message)`.
    Fatal {
        origin: Origin,
        t: f64,
        message: String,
    },
    /// The callback panicked with `message`.
    Panicked { t: f64, message: String },
}

/// What IDA's user-data pointer designates.
pub(super) struct UserData<P> {
    pub(super) problem: P,
    /// Problem size (length of y, y', residual).
    pub(super) len: usize,
    /// Number of root functions.
    pub(super) n_roots: usize,
    /// First unrecoverable failure since the last `solve` started.
    pub(super) failure: Option<Failure>,
    /// The IDA memory the user data is attached to (set by `IdaMem::init`;
    /// NULL before). The problem's linear solve reads IDA's current time
    /// from it to date a failure, the Newton test `c_j` and the count of setups.
    pub(super) ida_mem: *mut c_void,
    /// The watch on the modified Newton iteration (problem's own solver).
    pub(super) newton: NewtonWatch,
    /// The error weights, when some components leave out the relative tolerance.
    pub(super) weights: Option<WeightRule>,
    /// The Newton convergence test (both linear-solver paths).
    pub(super) test: NewtonTest,
}

/// IDA's Newton convergence test, without trusting an old rate for a first correction.
///
/// IDA's test (idaNlsConvTest, with IDA's epcon 0.33): after correction `m` (from 0) of
/// weighted RMS norm `‖δ_m‖`, the rate is `ρ = (‖δ_m‖/‖δ_0‖)^(1/m)` and the iteration has
/// converged when `s ‖δ_m‖ ≤ 0.33`, `s = ρ/(1 − ρ)`; `ρ > 0.9` is divergence. At `m = 0`
/// there is no rate yet, and IDA uses the `s` left by the last attempt that iterated more
/// than once (20 after a new matrix, 100 after a change of `c_j`). A rate measured with a
/// matrix just formed is tiny (the matrix is exact), so the following steps accept their
/// first correction almost whatever its size, while the matrix ages and its true rate grows.
/// Measured on the clutch engine (`mbd-bench --case clutch-whoop`, IDA's test): 5 700 of its
/// 11 579 steps were accepted after one correction of norm 1 to 30 tolerances or more, and
/// 101 of its 210 error-test failures came right after one above 30.
///
/// Here a first correction is judged with `max(s, floor)` (the options'
/// `newton_rate_floor`, by default [`NEWTON_RATE_FLOOR`]) unless the matrix was formed for
/// this very attempt (then `s` is IDA's 20); everything else is IDA's test, and a floor of 0
/// is IDA's test exactly (the same steps, iterations, failures and solution to the digit:
/// the test `a_zero_rate_floor_is_idas_own_test` on the dense path; measured with a
/// temporary switch on every `mbd-bench` case with the sparse path).
/// A new matrix is recognized by IDA's count of linear-solver setups, so the dense path
/// tests the same way.
pub(super) struct NewtonTest {
    /// The least `s` a first correction with an old matrix is judged with.
    floor: f64,
    /// IDA's `s`, carried from attempt to attempt.
    s: f64,
    /// Norm of the attempt's first correction.
    first_norm: f64,
    /// `c_j` of the last attempt.
    last_c_j: f64,
    /// IDA's count of linear-solver setups at the last attempt.
    setups: c_long,
}

/// The default least `s = ρ/(1 − ρ)` a first correction with an old matrix is judged with:
/// `ρ ≥ 0.048`, a first correction of at most 6.6 tolerances accepted (IDA: any size after a
/// fast-converging step). Measured, `mbd-bench` against IDA's test (floor 0), wall time and
/// check:
/// - 0.05: the slider-crank 0.058 s (0.060), 3.7e-5 rad; the rigid crank train 0.086 s
///   (0.123), speed error 8.6e-5 (2.6e-4); the elastic crank train 0.200 s (0.231); the seed
///   engine 0.401 s (0.386); the clutch engine at `--rtol 2e-7` 0.813 s (0.817) with 2
///   error-test failures (210); chain-100 0.47 s (0.61), links 2.6e-5 m (6.4e-5);
///   chain-1000 with body-size tolerances 1.22 s (1.31); chain-1000 at orders up to 2
///   1.55 s (1.94).
/// - 0.1: much the same, the rigid crank train 0.079 s, but the seed and clutch engines 11
///   and 8 % slower.
/// - 0.2 and above: chain-1000 with body-size tolerances takes 8-10 s (its old matrices,
///   honestly tested, need a new one at most steps).
///
/// And the seed engine's run-up no longer locks at BDF order 1 (`flywheel-whirl --rtol 1e-5`:
/// 1.07 s, 6 763 steps, no step caps, against 5.4 s and 95 caps with IDA's test).
pub const NEWTON_RATE_FLOOR: f64 = 0.05;

impl NewtonTest {
    pub(super) fn new(floor: f64) -> Self {
        NewtonTest {
            floor,
            s: 20.0,
            first_norm: 0.0,
            last_c_j: f64::NAN,
            setups: -1,
        }
    }

    /// Forget the past: the next attempt starts as IDA's first step does.
    pub(super) fn reset(&mut self) {
        *self = NewtonTest::new(self.floor);
    }

    /// The outcome of correction `m` (from 0) of norm `norm`, at `c_j`, with IDA's count of
    /// setups `setups` and tolerance `tol`: `SUN_SUCCESS`, `SUN_NLS_CONTINUE` or
    /// `SUN_NLS_CONV_RECVR`.
    pub(super) fn check(
        &mut self,
        m: usize,
        norm: f64,
        c_j: f64,
        setups: c_long,
        tol: f64,
    ) -> c_int {
        if m == 0 {
            // IDA: 20 after a setup, else 100 after a change of `c_j`.
            let fresh = setups != self.setups;
            if fresh {
                self.s = 20.0;
            } else if c_j != self.last_c_j {
                self.s = 100.0;
            }
            self.setups = setups;
            self.last_c_j = c_j;
            self.first_norm = norm;
            // IDA: converged outright below 1e-4 of its `toldel` (itself 1e-4 of `tol`).
            if norm <= 1e-8 * tol {
                return sys::SUN_SUCCESS as c_int;
            }
            let s = if fresh {
                self.s
            } else {
                self.s.max(self.floor)
            };
            if s * norm <= tol {
                return sys::SUN_SUCCESS as c_int;
            }
        } else {
            let Some((_, s)) = rate_estimate(norm, self.first_norm, m) else {
                return sys::SUN_NLS_CONV_RECVR as c_int;
            };
            self.s = s;
            if s * norm <= tol {
                return sys::SUN_SUCCESS as c_int;
            }
        }
        sys::SUN_NLS_CONTINUE as c_int
    }
}

/// The Newton solver's convergence test (SUNNonlinSolSetConvTestFn): [`NewtonTest`].
/// Returns its outcome, or −1 (IDA stops) if IDA's counters cannot be read.
///
/// # Safety
/// `nls` must be the live Newton solver attached to the user data's IDA memory, `data` the
/// live `UserData<P>` (no other reference during the call), `del` and `ewt` distinct live
/// serial vectors of the problem's length.
pub(super) unsafe extern "C" fn newton_convergence_test<P: DaeProblem>(
    nls: sys::SUNNonlinearSolver,
    _ycor: sys::N_Vector,
    del: sys::N_Vector,
    tol: sys::sunrealtype,
    ewt: sys::N_Vector,
    data: *mut c_void,
) -> c_int {
    // SAFETY: as documented.
    let data = unsafe { &mut *data.cast::<UserData<P>>() };
    let n = data.len;
    let (mut m, mut c_j, mut setups): (c_int, f64, c_long) = (0, f64::NAN, 0);
    // SAFETY: as documented; the out pointers are valid.
    let (del, ewt, flags) = unsafe {
        (
            slice(del, n),
            slice(ewt, n),
            [
                sys::SUNNonlinSolGetCurIter(nls, &mut m),
                sys::IDAGetCurrentCj(data.ida_mem, &mut c_j),
                sys::IDAGetNumLinSolvSetups(data.ida_mem, &mut setups),
            ],
        )
    };
    if flags.iter().any(|&f| f != 0) || m < 0 {
        return -1;
    }
    data.test
        .check(m as usize, wrms(del, ewt), c_j, setups, tol)
}

/// IDA's error weights `w_i = 1/(rtol min(|y_i|, cap_i) + atol_i)`.
pub(super) struct WeightRule {
    pub(super) rtol: f64,
    pub(super) atol: Vec<f64>,
    pub(super) cap: Vec<f64>,
}

/// IDA's error-weight function (IDAWFtolerances): the weights of the user data's
/// [`WeightRule`] at `y`, each tolerance raised to the problem's
/// [`DaeProblem::tolerance_floor`] where that is larger. Returns 0, or −1 if `y` is not
/// finite, a weight would not be positive and finite (IDA then stops with IDA_ILL_INPUT), or
/// one of the problem's floor methods panicked (recorded as the callbacks' panics are, so
/// that [`super::Ida::solve`] reports [`super::IdaError::CallbackPanicked`]).
///
/// # Safety
/// `user` must be the live `UserData<P>` (no other reference during the call), its
/// `ida_mem` NULL or the live IDA memory, and `y`, `ewt` distinct live serial vectors of the
/// problem's length.
pub(super) unsafe extern "C" fn error_weights<P: DaeProblem>(
    y: sys::N_Vector,
    ewt: sys::N_Vector,
    user: *mut c_void,
) -> c_int {
    // SAFETY: as documented.
    let data = unsafe { &mut *user.cast::<UserData<P>>() };
    let Some(rule) = &data.weights else {
        return -1;
    };
    let n = data.len;
    // SAFETY: as documented; `ewt` is written only here.
    let (y, w) = unsafe { (slice(y, n), slice_mut(ewt, n)) };
    for (((w, y), a), cap) in w.iter_mut().zip(y).zip(&rule.atol).zip(&rule.cap) {
        *w = 1.0 / (rule.rtol * y.abs().min(*cap) + a);
        if !(y.is_finite() && w.is_finite() && *w > 0.0) {
            return -1;
        }
    }
    let floor = match catch_unwind(AssertUnwindSafe(|| data.problem.tolerance_floor())) {
        Ok(floor) => floor,
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            // SAFETY: `ida_mem` is NULL or the live IDA memory (caller contract).
            let t = unsafe { current_time(data.ida_mem) };
            data.record(Failure::Panicked { t, message });
            return -1;
        }
    };
    // No floor applied: reported as infinite, so that the next setup estimates one.
    let mut ratio = f64::INFINITY;
    if let Some(floor) = floor.filter(|f| f.len() == n) {
        ratio = 0.0;
        for (w, f) in w.iter_mut().zip(floor) {
            // A floor that is not finite is no floor.
            if f.is_finite() {
                ratio = ratio.max(*f * *w);
                if *f * *w > 1.0 {
                    *w = 1.0 / f;
                }
            }
        }
    }
    let problem = &mut data.problem;
    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| {
        problem.note_tolerance_floor_ratio(ratio)
    })) {
        let message = panic_message(payload.as_ref());
        // SAFETY: `ida_mem` is NULL or the live IDA memory (caller contract).
        let t = unsafe { current_time(data.ida_mem) };
        data.record(Failure::Panicked { t, message });
        return -1;
    }
    0
}

/// IDA's Newton convergence constant `epcon` (IDASetNonlinConvCoef; not changed here): a
/// step's iteration has converged when `ρ/(1 − ρ) ‖δ_m‖ ≤ 0.33`, `ρ` the convergence rate
/// and `‖δ_m‖` the weighted RMS norm of the last correction.
const NEWTON_EPSILON: f64 = 0.33;

/// IDA's divergence limit on the Newton convergence rate (RATEMAX in ida_nls.c).
const NEWTON_RATE_MAX: f64 = 0.9;

/// IDA's rate estimate after correction `m` ≥ 1 of norm `norm`, the first's being `first`:
/// `(ρ, s)` with `ρ = (norm/first)^(1/m)` and `s = ρ/(1 − ρ)`, or `None` when the iteration
/// diverges (`ρ` above [`NEWTON_RATE_MAX`] or not a number).
fn rate_estimate(norm: f64, first: f64, m: usize) -> Option<(f64, f64)> {
    let rate = (norm / first).powf(1.0 / m as f64);
    (rate <= NEWTON_RATE_MAX).then(|| (rate, rate / (1.0 - rate)))
}

/// A watch on IDA's modified Newton iteration, for the problem's own linear solver.
///
/// IDA reuses an iteration matrix over many steps and forms a new one only when `c_j` has
/// moved by more than 25 % or after the iteration failed with an old matrix; then its
/// Newton solver sets up a new matrix and restarts the step's iteration. In a crank train
/// the matrix goes stale within a few steps as the shaft turns (its constraint Jacobians
/// rotate with it): measured, 20-30 % of all steps needed that restart, each after up to
/// four wasted iterations. The watch repeats IDA's own convergence test after every
/// correction: rate `ρ = (‖δ_m‖/‖δ_0‖)^(1/m)`, converged when `ρ/(1 − ρ) ‖δ_m‖ ≤ 0.33`,
/// divergent when `ρ > 0.9`, failed after the last allowed iteration. When the geometric
/// projection of the rate says an iteration with an old matrix will not pass in time, the
/// solve reports a recoverable failure at once, and IDA forms the new matrix and restarts
/// (its bookkeeping of `c_j`, the rate and the matrix age stays its own).
pub(super) struct NewtonWatch {
    enabled: bool,
    /// Newton iterations IDA allows per step.
    max_iterations: usize,
    /// IDA's error weights of the current step: a serial vector owned by `Ida`.
    weights: sys::N_Vector,
    /// Time of the step attempt being watched (NaN: none yet, or restarted).
    attempt_t: f64,
    /// Corrections seen in this attempt.
    iteration: usize,
    /// Norm of the attempt's first correction.
    first_norm: f64,
    /// Whether IDA formed a matrix since the last solve.
    just_set_up: bool,
    /// Whether this attempt iterates with a matrix IDA formed for it.
    fresh_matrix: bool,
    /// Early restarts since construction or the last reinitialization.
    pub(super) restarts: u64,
}

impl NewtonWatch {
    pub(super) fn new(enabled: bool, max_iterations: usize, weights: sys::N_Vector) -> Self {
        NewtonWatch {
            enabled,
            max_iterations: max_iterations.max(1),
            weights,
            attempt_t: f64::NAN,
            iteration: 0,
            first_norm: 0.0,
            just_set_up: false,
            fresh_matrix: false,
            restarts: 0,
        }
    }

    pub(super) fn reset_counters(&mut self) {
        self.restarts = 0;
        self.attempt_t = f64::NAN;
    }

    /// IDA formed a new matrix: its Newton iteration starts afresh with it.
    fn set_up(&mut self) {
        self.attempt_t = f64::NAN;
        self.just_set_up = true;
    }

    /// Whether the iteration, at correction `m` (from 0) of norm `norm`, will fail IDA's
    /// test: divergent, or not converged by the last allowed iteration if the rate holds.
    fn will_fail(&self, norm: f64) -> bool {
        let m = self.iteration;
        if m == 0 || self.first_norm.is_nan() || self.first_norm <= 0.0 {
            return false;
        }
        let Some((rate, s)) = rate_estimate(norm, self.first_norm, m) else {
            return true;
        };
        if s * norm <= NEWTON_EPSILON {
            return false;
        }
        // Corrections still needed: s ‖δ_m‖ ρ^k ≤ ε.
        let needed = ((NEWTON_EPSILON / (s * norm)).ln() / rate.ln()).ceil();
        m as f64 + needed > (self.max_iterations - 1) as f64
    }
}

/// Weighted RMS norm `sqrt(Σ (x_i w_i)² / n)`, as IDA's N_VWrmsNorm.
fn wrms(x: &[f64], w: &[f64]) -> f64 {
    let sum: f64 = x.iter().zip(w).map(|(x, w)| (x * w) * (x * w)).sum();
    (sum / x.len().max(1) as f64).sqrt()
}

impl<P> UserData<P> {
    fn record(&mut self, failure: Failure) {
        self.failure.get_or_insert(failure);
    }

    /// IDA's return flag for the outcome of the user callback `origin` at time `t`: 0 on
    /// success, `recoverable` for [`CallbackError::Recoverable`], −1 after recording a fatal
    /// error or a panic.
    fn flag(
        &mut self,
        origin: Origin,
        t: f64,
        outcome: std::thread::Result<Result<(), CallbackError>>,
        recoverable: c_int,
    ) -> c_int {
        match outcome {
            Ok(Ok(())) => 0,
            Ok(Err(CallbackError::Recoverable)) => recoverable,
            Ok(Err(CallbackError::Fatal(message))) => {
                self.record(Failure::Fatal { origin, t, message });
                -1
            }
            Err(payload) => {
                let message = panic_message(payload.as_ref());
                self.record(Failure::Panicked { t, message });
                -1
            }
        }
    }
}

/// Last error message reported through the SUNDIALS error handler.
#[derive(Debug, Default)]
pub(super) struct ErrorLog(RefCell<Option<String>>);

impl ErrorLog {
    pub(super) fn take(&self) -> Option<String> {
        self.0.try_borrow_mut().ok().and_then(|mut m| m.take())
    }

    fn set(&self, message: String) {
        if let Ok(mut slot) = self.0.try_borrow_mut() {
            *slot = Some(message);
        }
    }
}

fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_owned()
    }
}

/// Borrows a serial vector's data as a slice of `len` values.
///
/// # Safety
/// `v` must be a live serial `N_Vector` of length `len`, not mutated through
/// any other path while the slice lives.
unsafe fn slice<'a>(v: sys::N_Vector, len: usize) -> &'a [f64] {
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(v), len) }
}

/// Mutable variant of [`slice()`].
///
/// # Safety
/// As for [`slice()`], and no other reference to the data may exist.
unsafe fn slice_mut<'a>(v: sys::N_Vector, len: usize) -> &'a mut [f64] {
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(v), len) }
}

/// IDA residual `F(t, y, y') -> r`. Returns 0 on success, 1 for a recoverable
/// error (IDA retries with a smaller step), -1 for a fatal error or panic.
///
/// # Safety
/// `user` must point to a live `UserData<P>` with no other reference to it,
/// and `yy`, `yp`, `rr` must be distinct serial vectors of length `len`.
pub(super) unsafe extern "C" fn residual<P: DaeProblem>(
    t: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    user: *mut c_void,
) -> c_int {
    // SAFETY: IDA passes back the pointer installed by `IdaMem::init::<P>`;
    // `IdaMem::solve` holds `&mut` to it, so this is the only reference.
    let data = unsafe { &mut *user.cast::<UserData<P>>() };
    let n = data.len;
    // SAFETY: IDA calls the residual with three distinct vectors cloned from
    // y0 (length n); `rr` is written only through `r`.
    let (y, yp, r) = unsafe { (slice(yy, n), slice(yp, n), slice_mut(rr, n)) };
    let problem = &mut data.problem;
    let outcome = catch_unwind(AssertUnwindSafe(|| problem.residual(t, y, yp, r)));
    data.flag(Origin::Residual, t, outcome, 1)
}

/// IDA root function `g(t, y, y')`. Returns 0 on success and -1 on any error
/// (IDA cannot recover from root-function failures) or panic.
///
/// # Safety
/// `user` as for [`residual`]; `y`, `yp` serial vectors of length `len`, and
/// `gout` an array of `n_roots` values.
pub(super) unsafe extern "C" fn roots<P: DaeProblem>(
    t: sys::sunrealtype,
    y: sys::N_Vector,
    yp: sys::N_Vector,
    gout: *mut sys::sunrealtype,
    user: *mut c_void,
) -> c_int {
    // SAFETY: as in `residual`.
    let data = unsafe { &mut *user.cast::<UserData<P>>() };
    let n = data.len;
    // SAFETY: IDA passes vectors of length n and an array of nrtfn = n_roots
    // values that nothing else accesses during the call.
    let (y, yp, g) = unsafe {
        (
            slice(y, n),
            slice(yp, n),
            std::slice::from_raw_parts_mut(gout, data.n_roots),
        )
    };
    let problem = &mut data.problem;
    let outcome = catch_unwind(AssertUnwindSafe(|| problem.roots(t, y, yp, g)));
    // A root function cannot recover: IDA takes any nonzero flag as a failure.
    data.flag(Origin::Roots, t, outcome, -1)
}

/// IDA dense Jacobian `J = ∂F/∂y + c_j ∂F/∂y'` into `jac`. Returns 0 on
/// success, 1 for a recoverable error (IDA retries with a smaller step), -1
/// for a fatal error or panic (IDA then stops with `IDA_LSETUP_FAIL`).
///
/// # Safety
/// `user` as for [`residual`]; `yy`, `yp`, `rr` serial vectors of length
/// `len`, and `jac` a dense SUNMatrix that nothing else accesses during the
/// call (the wrapper only ever attaches an `n x n` `SUNDenseMatrix`).
pub(super) unsafe extern "C" fn jacobian<P: DaeProblem>(
    t: sys::sunrealtype,
    c_j: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    jac: sys::SUNMatrix,
    user: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: IDASetJacFn copied the user-data pointer installed by
    // `IdaMem::init::<P>`; `IdaMem::solve` holds `&mut` to it, so this is the
    // only reference.
    let data = unsafe { &mut *user.cast::<UserData<P>>() };
    let n = data.len;
    // SAFETY: IDA passes its current y, y' and residual (length n), which it
    // does not modify while the Jacobian runs; we only read them.
    let (y, yp, r) = unsafe { (slice(yy, n), slice(yp, n), slice(rr, n)) };
    // SAFETY: `jac` is the live matrix attached by `set_linear_solver`.
    let id = unsafe { sys::SUNMatGetID(jac) };
    let values = if id == sys::SUNMatrix_ID_SUNMATRIX_DENSE {
        // SAFETY: `jac` is a live dense matrix, so the dense accessors may
        // read its content.
        let (rows, cols, values) = unsafe {
            (
                sys::SUNDenseMatrix_Rows(jac),
                sys::SUNDenseMatrix_Columns(jac),
                sys::SUNDenseMatrix_Data(jac),
            )
        };
        let size = |k: sys::sunindextype| usize::try_from(k).ok() == Some(n);
        Some(values).filter(|v| size(rows) && size(cols) && !v.is_null())
    } else {
        None
    };
    let Some(values) = values else {
        data.record(Failure::Fatal {
            origin: Origin::Jacobian,
            t,
            message: format!("internal error: the Newton matrix is not a dense {n} x {n} matrix"),
        });
        return -1;
    };
    // SAFETY: a dense n x n SUNMatrix stores its n² entries contiguously,
    // column-major (leading dimension = rows = n), at `values`; IDA does not
    // touch them during the call, and this slice is the only reference.
    let entries = unsafe { std::slice::from_raw_parts_mut(values, n * n) };
    entries.fill(0.0);
    let problem = &mut data.problem;
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let mut view = DenseJacobian::new(n, entries);
        problem.jacobian(t, c_j, y, yp, r, &mut view)
    }));
    data.flag(Origin::Jacobian, t, outcome, 1)
}

/// Jacobian callback used with the problem's own linear solver: IDA asks for
/// a new iteration matrix `J = ∂F/∂y + c_j ∂F/∂y'` at `(t, y, y')` (its
/// `tn`, `cj`, current iterate and residual), and the problem forms and
/// factors it in `DaeProblem::setup_linear`. The shell matrix IDA passes
/// holds nothing and is ignored. Returns 0 on success, 1 for a recoverable
/// error (IDA retries with a smaller step), -1 for a fatal error or panic
/// (IDA then stops with `IDA_LSETUP_FAIL`).
///
/// # Safety
/// As for [`jacobian`] (except that `jac` is not accessed).
pub(super) unsafe extern "C" fn linear_setup_jacobian<P: DaeProblem>(
    t: sys::sunrealtype,
    c_j: sys::sunrealtype,
    yy: sys::N_Vector,
    yp: sys::N_Vector,
    rr: sys::N_Vector,
    _jac: sys::SUNMatrix,
    user: *mut c_void,
    _tmp1: sys::N_Vector,
    _tmp2: sys::N_Vector,
    _tmp3: sys::N_Vector,
) -> c_int {
    // SAFETY: as in `jacobian`.
    let data = unsafe { &mut *user.cast::<UserData<P>>() };
    let n = data.len;
    // SAFETY: as in `jacobian`: IDA's current y, y' and residual, read only.
    let (y, yp, r) = unsafe { (slice(yy, n), slice(yp, n), slice(rr, n)) };
    data.newton.set_up();
    let problem = &mut data.problem;
    let outcome = catch_unwind(AssertUnwindSafe(|| problem.setup_linear(t, c_j, y, yp, r)));
    data.flag(Origin::LinearSetup, t, outcome, 1)
}

/// Return code of the linear solve for a recoverable failure. idaLsSolve
/// (ida_ls.c) maps only a few positive codes to "recoverable" and treats any
/// other positive value as success, so the value matters.
const LS_RECOVERABLE: c_int = sys::SUNLS_PACKAGE_FAIL_REC as c_int;

/// Return code for an unrecoverable failure: one of the negative codes
/// idaLsSolve maps to failure (an unlisted negative code counts as success).
const LS_UNRECOVERABLE: c_int = sys::SUN_ERR_EXT_FAIL;

/// `gettype` of the problem's linear solver: a matrix-based direct solver,
/// so that IDA decides when to set it up and retries a failed Newton
/// iteration with a fresh matrix (its solution scaling for a changed `c_j` is
/// switched off: the problem answers for it).
pub(super) extern "C" fn linear_solver_type(
    _solver: sys::SUNLinearSolver,
) -> sys::SUNLinearSolver_Type {
    sys::SUNLinearSolver_Type_SUNLINEARSOLVER_DIRECT
}

/// `getid` of the problem's linear solver.
pub(super) extern "C" fn linear_solver_id(
    _solver: sys::SUNLinearSolver,
) -> sys::SUNLinearSolver_ID {
    sys::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM
}

/// `setup` of the problem's linear solver: nothing to do, the problem has
/// already factored the matrix in [`linear_setup_jacobian`], which idaLsSetup
/// calls right before.
pub(super) extern "C" fn linear_setup(
    _solver: sys::SUNLinearSolver,
    _matrix: sys::SUNMatrix,
) -> c_int {
    sys::SUN_SUCCESS
}

/// `solve` of the problem's linear solver: `x = J⁻¹ b` with the problem's
/// current factorization (`DaeProblem::solve_linear`). Returns 0 on success,
/// `SUNLS_PACKAGE_FAIL_REC` for a recoverable error (IDA retries, with a
/// fresh matrix if the current one is old, otherwise with a smaller step)
/// and `SUN_ERR_EXT_FAIL` for a fatal error or panic (IDA then stops with
/// `IDA_LSOLVE_FAIL`).
///
/// IDA calls it once per Newton iteration as `solve(S, A, x, b, 0)` with
/// `b = -F(t, y, y')` at the current iterate and `x` zeroed; idaLsSolve then
/// copies `x` into `b`. Its solution scaling is switched off (see
/// `IdaMem::set_linear_solution_scaling`): the problem gets IDA's current
/// `c_j` and answers for the scaling itself.
///
/// # Safety
/// `solver` must be a live solver made by `LinearSolver::problem::<P>`, whose
/// content is NULL or a live `UserData<P>` to which no other reference exists
/// during the call (SUNDIALS calls the solver only inside `IdaMem::solve`,
/// which holds `&mut` to the user data); `x` and `b` distinct serial vectors
/// of the problem's length; the user data's `ida_mem` NULL or the live IDA
/// memory.
pub(super) unsafe extern "C" fn linear_solve<P: DaeProblem>(
    solver: sys::SUNLinearSolver,
    _matrix: sys::SUNMatrix,
    x: sys::N_Vector,
    b: sys::N_Vector,
    _tol: sys::sunrealtype,
) -> c_int {
    // SAFETY: `solver` is live (caller contract).
    let content = unsafe { (*solver).content };
    if content.is_null() {
        return LS_UNRECOVERABLE;
    }
    // SAFETY: a non-NULL content is the live, unaliased `UserData<P>`.
    let data = unsafe { &mut *content.cast::<UserData<P>>() };
    let n = data.len;
    // SAFETY: `x` and `b` are distinct live vectors of length n; `x` is
    // written only through `x_values` and `b` is only read.
    let (x_values, b_values) = unsafe { (slice_mut(x, n), slice(b, n)) };
    x_values.copy_from_slice(b_values);
    // SAFETY: `ida_mem` is NULL or the live IDA memory (caller contract).
    let Some((t, c_j, y, yp)) = (unsafe { current_iterate(data.ida_mem, n) }) else {
        // SAFETY: as above.
        let t = unsafe { current_time(data.ida_mem) };
        data.record(Failure::Fatal {
            origin: Origin::LinearSolve,
            t,
            message: "IDA's current iterate is not available to the linear solver".into(),
        });
        return LS_UNRECOVERABLE;
    };
    let at = super::NewtonIterate { t, c_j, y, yp };
    let problem = &mut data.problem;
    let outcome = catch_unwind(AssertUnwindSafe(|| problem.solve_linear(&at, x_values)));
    // SAFETY: `ida_mem` is the live IDA memory (checked by `current_iterate`).
    if data.newton.enabled
        && matches!(outcome, Ok(Ok(())))
        && unsafe { newton_should_restart(data, &at, x_values) }
    {
        // Recoverable with an old matrix: IDA's Newton solver sets up a new one and
        // restarts the step's iteration (sunnonlinsol_newton.c), without a smaller step.
        return LS_RECOVERABLE;
    }
    let failure = match outcome {
        Ok(Ok(())) => return sys::SUN_SUCCESS,
        Ok(Err(CallbackError::Recoverable)) => return LS_RECOVERABLE,
        Ok(Err(CallbackError::Fatal(message))) => Err(message),
        Err(payload) => Ok(panic_message(payload.as_ref())),
    };
    // SAFETY: `ida_mem` is NULL or the live IDA memory (caller contract).
    let t = unsafe { current_time(data.ida_mem) };
    data.record(match failure {
        Err(message) => Failure::Fatal {
            origin: Origin::LinearSolve,
            t,
            message,
        },
        Ok(message) => Failure::Panicked { t, message },
    });
    LS_UNRECOVERABLE
}

/// IDA's current time `tn` (during a step: the time it is attempting), NaN
/// if unavailable.
///
/// # Safety
/// `ida_mem` must be NULL or the live IDA memory.
unsafe fn current_time(ida_mem: *mut c_void) -> f64 {
    let mut t = f64::NAN;
    if !ida_mem.is_null() {
        // SAFETY: the IDA memory is live; the out pointer is valid.
        if unsafe { sys::IDAGetCurrentTime(ida_mem, &mut t) } != sys::IDA_SUCCESS {
            t = f64::NAN;
        }
    }
    t
}

/// The Newton watch after a successful solve (see [`NewtonWatch`]): whether the iteration
/// should stop here so that IDA's Newton solver forms a new matrix and restarts this step.
///
/// # Safety
/// `data.ida_mem` must be the live IDA memory, inside a Newton iteration, and
/// `data.newton.weights` a live serial vector of the problem's length.
unsafe fn newton_should_restart<P: DaeProblem>(
    data: &mut UserData<P>,
    at: &super::NewtonIterate<'_>,
    x: &[f64],
) -> bool {
    let n = data.len;
    let watch = &mut data.newton;
    if at.t != watch.attempt_t {
        watch.attempt_t = at.t;
        watch.iteration = 0;
        watch.fresh_matrix = watch.just_set_up;
        watch.just_set_up = false;
        // SAFETY: the IDA memory and the weight vector are live (caller contract); IDA's
        // weights stay fixed during a step.
        if unsafe { sys::IDAGetErrWeights(data.ida_mem, watch.weights) } != sys::IDA_SUCCESS {
            watch.enabled = false;
            return false;
        }
    }
    // SAFETY: the weight vector is a live serial vector of length n, written only by
    // IDAGetErrWeights above.
    let weights = unsafe { slice(watch.weights, n) };
    let norm = wrms(x, weights);
    // With a matrix IDA formed for this very attempt, a failure means a smaller step: that
    // is IDA's decision to make, after its own last iteration.
    let restart = !watch.fresh_matrix && watch.will_fail(norm);
    if watch.iteration == 0 {
        watch.first_norm = norm;
    }
    watch.iteration += 1;
    if restart {
        watch.restarts += 1;
    }
    restart
}

/// IDA's current Newton iterate during a step: the time it attempts, its
/// `c_j` (the coefficient of `y'` in the iteration matrix) and `(y, y')`,
/// the point of the last residual evaluation. `None` if unavailable.
///
/// # Safety
/// `ida_mem` must be NULL or the live IDA memory, inside a Newton iteration
/// of a problem of length `n`; the slices are valid until IDA next changes
/// its current vectors (after the linear solve returns).
unsafe fn current_iterate<'a>(
    ida_mem: *mut c_void,
    n: usize,
) -> Option<(f64, f64, &'a [f64], &'a [f64])> {
    if ida_mem.is_null() {
        return None;
    }
    let (mut c_j, mut y, mut yp) = (f64::NAN, std::ptr::null_mut(), std::ptr::null_mut());
    // SAFETY: the IDA memory is live; the out pointers are valid.
    let flags = unsafe {
        [
            sys::IDAGetCurrentCj(ida_mem, &mut c_j),
            sys::IDAGetCurrentY(ida_mem, &mut y),
            sys::IDAGetCurrentYp(ida_mem, &mut yp),
        ]
    };
    if flags.iter().any(|&f| f != sys::IDA_SUCCESS) || y.is_null() || yp.is_null() {
        return None;
    }
    // SAFETY: the IDA memory is live.
    let t = unsafe { current_time(ida_mem) };
    // SAFETY: IDA's current vectors are live serial vectors of length n,
    // which IDA does not write during the linear solve.
    Some((t, c_j, unsafe { slice(y, n) }, unsafe { slice(yp, n) }))
}

/// `free` of the problem's linear solver. The content is the user data,
/// owned by `Ida`, so it is detached first; SUNLinSolFreeEmpty then frees the
/// ops table and the solver, the two allocations of SUNLinSolNewEmpty.
///
/// # Safety
/// `solver` must be NULL or a live solver made by `LinearSolver::problem`
/// that nothing uses afterwards.
pub(super) unsafe extern "C" fn linear_free(solver: sys::SUNLinearSolver) -> sys::SUNErrCode {
    if !solver.is_null() {
        // SAFETY: the solver is live and ours (caller contract).
        unsafe {
            (*solver).content = std::ptr::null_mut();
            sys::SUNLinSolFreeEmpty(solver);
        }
    }
    sys::SUN_SUCCESS
}

/// `getid` of the shell matrix handed to IDA with the problem's own solver.
pub(super) extern "C" fn shell_matrix_id(_matrix: sys::SUNMatrix) -> sys::SUNMatrix_ID {
    sys::SUNMatrix_ID_SUNMATRIX_CUSTOM
}

/// `zero` of the shell matrix: it has no entries, so there is nothing to do
/// (idaLsSetup zeroes a direct solver's matrix before each Jacobian call).
pub(super) extern "C" fn shell_matrix_zero(_matrix: sys::SUNMatrix) -> sys::SUNErrCode {
    sys::SUN_SUCCESS
}

/// `destroy` of the shell matrix: its content is NULL (no storage), so
/// SUNMatFreeEmpty (ops table and matrix, the two allocations of
/// SUNMatNewEmpty) frees everything.
///
/// # Safety
/// `matrix` must be NULL or a live shell matrix made by `Matrix::shell` that
/// nothing uses afterwards.
pub(super) unsafe extern "C" fn shell_matrix_destroy(matrix: sys::SUNMatrix) {
    if !matrix.is_null() {
        // SAFETY: the matrix is live and ours (caller contract); its content
        // is NULL, so nothing else needs freeing.
        unsafe {
            (*matrix).content = std::ptr::null_mut();
            sys::SUNMatFreeEmpty(matrix);
        }
    }
}

/// SUNDIALS error handler: records `"func: msg"` in the [`ErrorLog`] that
/// `err_user_data` points to, instead of printing it.
///
/// # Safety
/// `err_user_data` must point to a live `ErrorLog`; `func` and `msg` must be
/// NULL or NUL-terminated strings.
pub(super) unsafe extern "C" fn record_error(
    _line: c_int,
    func: *const c_char,
    _file: *const c_char,
    msg: *const c_char,
    _err_code: sys::SUNErrCode,
    err_user_data: *mut c_void,
    _sunctx: sys::SUNContext,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: SUNDIALS passes NUL-terminated strings (caller contract).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let message = format!("{}: {}", text(func), text(msg));
    // SAFETY: the pointer is the `ErrorLog` owned by the `Context`, which
    // outlives the handler registration; it is only accessed via `&`.
    let log = unsafe { &*err_user_data.cast::<ErrorLog>() };
    // Nothing here can panic except allocation failure, which aborts anyway.
    log.set(message);
}
