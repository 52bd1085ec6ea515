//! `extern "C"` trampolines through which SUNDIALS calls back into Rust.
//!
//! No panic may unwind into C: every trampoline runs the Rust code inside
//! `catch_unwind`, records the failure in [`UserData`] and returns a flag.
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
    /// State of the problem's own linear solver (unused by the dense path).
    pub(super) linear: LinearState,
}

/// Bookkeeping of the matrix-embedded linear solver (see [`linear_solve`]).
#[derive(Debug)]
pub(super) struct LinearState {
    /// The IDA memory the solver is attached to (set by `IdaMem::init`),
    /// queried for the current `t`, `c_j`, `y`, `y'` and residual.
    pub(super) ida_mem: *mut c_void,
    /// `c_j` of the problem's current factorization; `None` if there is none
    /// usable (never made, failed, or invalidated).
    pub(super) factored_cj: Option<f64>,
    /// IDA's count of nonlinear-solver convergence failures when the current
    /// factorization was made.
    pub(super) fails_at_setup: c_long,
    /// Calls of `setup_linear` (including failed ones).
    pub(super) setups: u64,
    /// Calls of `solve_linear` (including failed ones).
    pub(super) solves: u64,
}

impl LinearState {
    pub(super) fn new() -> Self {
        Self {
            ida_mem: std::ptr::null_mut(),
            factored_cj: None,
            fails_at_setup: 0,
            setups: 0,
            solves: 0,
        }
    }

    /// Forgets the factorization, so that the next solve refactors first.
    pub(super) fn invalidate(&mut self) {
        self.factored_cj = None;
    }
}

impl<P> UserData<P> {
    fn record(&mut self, failure: Failure) {
        self.failure.get_or_insert(failure);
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
    match catch_unwind(AssertUnwindSafe(|| problem.residual(t, y, yp, r))) {
        Ok(Ok(())) => 0,
        Ok(Err(CallbackError::Recoverable)) => 1,
        Ok(Err(CallbackError::Fatal(message))) => {
            data.record(Failure::Fatal {
                origin: Origin::Residual,
                t,
                message,
            });
            -1
        }
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            data.record(Failure::Panicked { t, message });
            -1
        }
    }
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
    match catch_unwind(AssertUnwindSafe(|| problem.roots(t, y, yp, g))) {
        Ok(Ok(())) => 0,
        Ok(Err(CallbackError::Recoverable)) => -1,
        Ok(Err(CallbackError::Fatal(message))) => {
            data.record(Failure::Fatal {
                origin: Origin::Roots,
                t,
                message,
            });
            -1
        }
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            data.record(Failure::Panicked { t, message });
            -1
        }
    }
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
    match outcome {
        Ok(Ok(())) => 0,
        Ok(Err(CallbackError::Recoverable)) => 1,
        Ok(Err(CallbackError::Fatal(message))) => {
            data.record(Failure::Fatal {
                origin: Origin::Jacobian,
                t,
                message,
            });
            -1
        }
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            data.record(Failure::Panicked { t, message });
            -1
        }
    }
}

/// Lowest and highest `c_j / c_j,factored` at which [`linear_solve`] reuses
/// the problem's factorization: IDA's own rule for its matrix-based solvers
/// (`(1 - dcj) / (1 + dcj)` and its inverse, with IDA's default `dcj = 0.25`).
const CJ_RATIO_MIN: f64 = 0.6;
const CJ_RATIO_MAX: f64 = 1.0 / CJ_RATIO_MIN;

/// Return code of the linear solve for a recoverable failure. idaLsSolve
/// (ida_ls.c) maps only a few positive codes to "recoverable" and treats any
/// other positive value as success, so the value matters.
const LS_RECOVERABLE: c_int = sys::SUNLS_PACKAGE_FAIL_REC as c_int;

/// Return code for an unrecoverable failure: one of the negative codes
/// idaLsSolve maps to failure (an unlisted negative code counts as success).
const LS_UNRECOVERABLE: c_int = sys::SUN_ERR_EXT_FAIL;

/// `gettype` of the problem's linear solver: matrix-embedded (no SUNMatrix).
pub(super) extern "C" fn linear_solver_type(
    _solver: sys::SUNLinearSolver,
) -> sys::SUNLinearSolver_Type {
    sys::SUNLinearSolver_Type_SUNLINEARSOLVER_MATRIX_EMBEDDED
}

/// `getid` of the problem's linear solver.
pub(super) extern "C" fn linear_solver_id(
    _solver: sys::SUNLinearSolver,
) -> sys::SUNLinearSolver_ID {
    sys::SUNLinearSolver_ID_SUNLINEARSOLVER_CUSTOM
}

/// The user data behind a matrix-embedded solver, if attached.
///
/// # Safety
/// `solver` must be a live solver made by `LinearSolver::embedded::<P>`: its
/// content is NULL or a live `UserData<P>` to which no other reference exists
/// during the call (SUNDIALS calls the solver only inside `IdaMem::solve`,
/// which holds `&mut` to the user data).
unsafe fn embedded_data<'a, P>(solver: sys::SUNLinearSolver) -> Option<&'a mut UserData<P>> {
    // SAFETY: `solver` is live (caller contract).
    let content = unsafe { (*solver).content };
    // SAFETY: a non-NULL content is the live, unaliased `UserData<P>`.
    (!content.is_null()).then(|| unsafe { &mut *content.cast::<UserData<P>>() })
}

/// `initialize` of the problem's linear solver (IDA calls it on the first
/// `IDASolve` after IDAInit/IDAReInit): forgets the factorization.
///
/// # Safety
/// As for [`embedded_data`].
pub(super) unsafe extern "C" fn linear_initialize<P>(
    solver: sys::SUNLinearSolver,
) -> sys::SUNErrCode {
    // SAFETY: guaranteed by the caller.
    if let Some(data) = unsafe { embedded_data::<P>(solver) } {
        data.linear.invalidate();
    }
    sys::SUN_SUCCESS
}

/// `setup` of the problem's linear solver: only forgets the factorization,
/// so that the next [`linear_solve`] refactors at the point it is called.
///
/// IDA 7.1 never calls it for a matrix-embedded solver: idaLsInitialize sets
/// IDA's `lsetup` to NULL and idaLsSetup returns at once for this type, so
/// [`linear_solve`] itself decides when to call `DaeProblem::setup_linear`.
///
/// # Safety
/// As for [`embedded_data`].
pub(super) unsafe extern "C" fn linear_setup<P>(
    solver: sys::SUNLinearSolver,
    _matrix: sys::SUNMatrix,
) -> c_int {
    // SAFETY: guaranteed by the caller.
    if let Some(data) = unsafe { embedded_data::<P>(solver) } {
        data.linear.invalidate();
    }
    0
}

/// `free` of the problem's linear solver. The content is the user data,
/// owned by `Ida`, so it is detached first; SUNLinSolFreeEmpty then frees the
/// ops table and the solver, the two allocations of SUNLinSolNewEmpty.
///
/// # Safety
/// `solver` must be NULL or a live solver made by `LinearSolver::embedded`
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

/// Where IDA's Newton iteration currently is, read from the IDA memory.
struct NewtonPoint {
    t: f64,
    c_j: f64,
    y: sys::N_Vector,
    yp: sys::N_Vector,
    residual: sys::N_Vector,
    /// IDA's nonlinear-solver convergence failures so far.
    conv_fails: c_long,
}

/// The current Newton iterate: IDAGetNonlinearSystemData gives IDA's `tn`,
/// `cj`, `yy`, `yp` and `savres` (the residual at `yy`, `yp`, saved by every
/// nonlinear-system evaluation), i.e. what idaLsSetup would hand a
/// matrix-based solver's Jacobian. `None` if IDA cannot tell.
///
/// # Safety
/// `ida_mem` must be NULL or the live IDA memory.
unsafe fn newton_point(ida_mem: *mut c_void) -> Option<NewtonPoint> {
    if ida_mem.is_null() {
        return None;
    }
    let null = std::ptr::null_mut;
    let (mut t, mut c_j, mut conv_fails) = (0.0, 0.0, 0);
    let (mut y_pred, mut yp_pred, mut y, mut yp, mut residual) =
        (null(), null(), null(), null(), null());
    let mut user: *mut c_void = std::ptr::null_mut();
    // SAFETY: the IDA memory is live; all out pointers are valid. IDA hands
    // out its own vectors (no copies), which stay live during the callback.
    let flags = unsafe {
        [
            sys::IDAGetNonlinearSystemData(
                ida_mem,
                &mut t,
                &mut y_pred,
                &mut yp_pred,
                &mut y,
                &mut yp,
                &mut residual,
                &mut c_j,
                &mut user,
            ),
            sys::IDAGetNumNonlinSolvConvFails(ida_mem, &mut conv_fails),
        ]
    };
    let vectors_ok = !y.is_null() && !yp.is_null() && !residual.is_null();
    (flags == [sys::IDA_SUCCESS; 2] && vectors_ok).then_some(NewtonPoint {
        t,
        c_j,
        y,
        yp,
        residual,
        conv_fails,
    })
}

/// `solve` of the problem's linear solver: `x = J⁻¹ b` with the problem's
/// factorization of `J = ∂F/∂y + c_j ∂F/∂y'`. Returns 0 on success,
/// `SUNLS_PACKAGE_FAIL_REC` for a recoverable error (IDA retries with a
/// smaller step) and `SUN_ERR_EXT_FAIL` for a fatal error or panic (IDA then
/// stops with `IDA_LSOLVE_FAIL`).
///
/// IDA calls it once per Newton iteration as `solve(S, NULL, x, b, tol)`
/// with `b = -F(t, y, y')` at the current iterate, `x` zeroed and `tol`
/// meaningless for a direct solve; idaLsSolve copies `x` into its correction.
/// It never calls `setup` for a matrix-embedded solver, so this function
/// first (re)factors, by calling `DaeProblem::setup_linear` at IDA's current
/// `t`, `c_j`, `y`, `y'` and residual (IDAGetNonlinearSystemData: `tn`,
/// `cj`, `yy`, `yp`, `savres`, exactly what idaLsSetup would pass), when
/// IDA's rule for its matrix-based solvers would: there is no usable
/// factorization (first step, after IDAReInit, after a failure), `c_j`
/// moved outside `[0.6, 1/0.6]` times the factored `c_j`, or a Newton
/// convergence failure happened since the factorization.
///
/// IDA does not rescale the solution of a matrix-embedded solver
/// (`scalesol` is false for it), so this function applies IDA's matrix-based
/// correction itself: with a factorization made at `c_j,old`, the solution
/// is multiplied by `2 / (1 + c_j / c_j,old)`, which compensates for the
/// stale `c_j ∂F/∂y'` term (exact when that term dominates; no-op after a
/// refactorization).
///
/// # Safety
/// As for [`embedded_data`]; `x` and `b` are distinct serial vectors of the
/// problem's length, and the user data's `ida_mem` is the live IDA memory.
pub(super) unsafe extern "C" fn linear_solve<P: DaeProblem>(
    solver: sys::SUNLinearSolver,
    _matrix: sys::SUNMatrix,
    x: sys::N_Vector,
    b: sys::N_Vector,
    _tol: sys::sunrealtype,
) -> c_int {
    // SAFETY: guaranteed by the caller.
    let Some(data) = (unsafe { embedded_data::<P>(solver) }) else {
        return LS_UNRECOVERABLE;
    };
    let n = data.len;
    // SAFETY: `ida_mem` is the live IDA memory (set by `IdaMem::init`).
    let Some(point) = (unsafe { newton_point(data.linear.ida_mem) }) else {
        data.record(Failure::Fatal {
            origin: Origin::LinearSolve,
            t: f64::NAN,
            message: "internal error: IDA's current iterate is unavailable".into(),
        });
        return LS_UNRECOVERABLE;
    };
    let NewtonPoint { t, c_j, .. } = point;
    let UserData {
        problem,
        linear,
        failure,
        ..
    } = data;
    fn fail(slot: &mut Option<Failure>, failure: Failure) -> c_int {
        slot.get_or_insert(failure);
        LS_UNRECOVERABLE
    }

    let reusable = linear.factored_cj.filter(|&cj_old| {
        (CJ_RATIO_MIN..=CJ_RATIO_MAX).contains(&(c_j / cj_old))
            && linear.fails_at_setup == point.conv_fails
    });
    let cj_old = match reusable {
        Some(cj_old) => cj_old,
        None => {
            linear.factored_cj = None;
            linear.setups += 1;
            // SAFETY: IDA's current y, y' and residual (length n) are
            // distinct from `x` and `b` and not modified during the call.
            let (y, yp, r) = unsafe {
                (
                    slice(point.y, n),
                    slice(point.yp, n),
                    slice(point.residual, n),
                )
            };
            match catch_unwind(AssertUnwindSafe(|| problem.setup_linear(t, c_j, y, yp, r))) {
                Ok(Ok(())) => {
                    linear.factored_cj = Some(c_j);
                    linear.fails_at_setup = point.conv_fails;
                    c_j
                }
                Ok(Err(CallbackError::Recoverable)) => return LS_RECOVERABLE,
                Ok(Err(CallbackError::Fatal(message))) => {
                    let origin = Origin::LinearSetup;
                    return fail(failure, Failure::Fatal { origin, t, message });
                }
                Err(payload) => {
                    let message = panic_message(payload.as_ref());
                    return fail(failure, Failure::Panicked { t, message });
                }
            }
        }
    };

    // SAFETY: `x` and `b` are distinct live vectors of length n; `x` is
    // written only through `x_values` and `b` is only read.
    let (x_values, b_values) = unsafe { (slice_mut(x, n), slice(b, n)) };
    x_values.copy_from_slice(b_values);
    linear.solves += 1;
    match catch_unwind(AssertUnwindSafe(|| problem.solve_linear(x_values))) {
        Ok(Ok(())) => {
            if c_j != cj_old {
                let scale = 2.0 / (1.0 + c_j / cj_old);
                x_values.iter_mut().for_each(|v| *v *= scale);
            }
            0
        }
        Ok(Err(CallbackError::Recoverable)) => {
            // The factorization may be the culprit: make a new one on retry.
            linear.invalidate();
            LS_RECOVERABLE
        }
        Ok(Err(CallbackError::Fatal(message))) => {
            let origin = Origin::LinearSolve;
            fail(failure, Failure::Fatal { origin, t, message })
        }
        Err(payload) => {
            let message = panic_message(payload.as_ref());
            fail(failure, Failure::Panicked { t, message })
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
