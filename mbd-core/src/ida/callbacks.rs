//! `extern "C"` trampolines through which SUNDIALS calls back into Rust.
//!
//! No panic may unwind into C: every trampoline runs the Rust code inside
//! `catch_unwind`, records the failure in [`UserData`] and returns a flag.
#![allow(unsafe_code)]

use std::any::Any;
use std::cell::RefCell;
use std::ffi::{CStr, c_char, c_int, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use sundials_sys as sys;

use super::{CallbackError, DaeProblem, DenseJacobian};

/// Which user callback failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Origin {
    Residual,
    Roots,
    Jacobian,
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

/// Mutable variant of [`slice`].
///
/// # Safety
/// As for [`slice`], and no other reference to the data may exist.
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
