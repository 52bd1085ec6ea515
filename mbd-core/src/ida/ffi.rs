//! Small owning wrappers around the raw SUNDIALS objects.
//!
//! Each type owns exactly one SUNDIALS object and frees it in `Drop`. Objects
//! created from a [`Context`] must be dropped before it, and the linear solver,
//! matrix and user data must outlive the [`IdaMem`] they are attached to, and
//! the problem's own linear solver (whose content is the user data) must be
//! dropped before the user data; the single owner (`Ida` in `mod.rs`)
//! guarantees this by its field order.
#![allow(unsafe_code)]

use std::ffi::{CStr, c_int, c_long, c_void};
use std::ptr::{self, NonNull};

use sundials_sys as sys;

use super::callbacks::{self, ErrorLog, UserData};
use super::{DaeProblem, IdaError};

/// A heap allocation with a stable address that SUNDIALS may alias.
///
/// Unlike `Box`, holding it asserts no uniqueness, so the raw pointer handed
/// to C stays valid while Rust code also reaches the value through `get`.
pub(super) struct OwnedBox<T>(NonNull<T>);

impl<T> OwnedBox<T> {
    pub(super) fn new(value: T) -> Self {
        Self(NonNull::from(Box::leak(Box::new(value))))
    }

    pub(super) fn as_ptr(&self) -> *mut T {
        self.0.as_ptr()
    }

    pub(super) fn get(&self) -> &T {
        // SAFETY: the pointer came from `Box::leak` and is freed only in Drop.
        // C code dereferences it only inside calls that take `&mut self` of
        // this box (see `IdaMem::solve`), so no mutable alias is live here.
        unsafe { self.0.as_ref() }
    }

    pub(super) fn get_mut(&mut self) -> &mut T {
        // SAFETY: as in `get`; `&mut self` excludes every other Rust access,
        // and C code is not running (callbacks run only inside `IdaMem::solve`).
        unsafe { self.0.as_mut() }
    }
}

impl<T> Drop for OwnedBox<T> {
    fn drop(&mut self) {
        // SAFETY: the pointer came from `Box::leak` and is reclaimed only here.
        drop(unsafe { Box::from_raw(self.0.as_ptr()) });
    }
}

/// Symbolic name of an IDA return flag, e.g. `"IDA_TOO_MUCH_WORK"`.
pub(super) fn flag_name(flag: c_int) -> String {
    // SAFETY: IDAGetReturnFlagName accepts any value and returns a malloc'ed,
    // NUL-terminated string (or NULL if malloc failed), which we free.
    unsafe {
        let name = sys::IDAGetReturnFlagName(c_long::from(flag));
        if name.is_null() {
            return format!("flag {flag}");
        }
        let owned = CStr::from_ptr(name).to_string_lossy().into_owned();
        sys::free(name.cast());
        owned
    }
}

fn setup_error(function: &'static str, code: c_int) -> IdaError {
    IdaError::Sundials {
        function,
        flag: code,
        name: format!("SUNErrCode {code}"),
        message: String::new(),
    }
}

/// A SUNDIALS context whose errors are recorded instead of printed.
pub(super) struct Context {
    raw: NonNull<sys::SUNContext_>,
    // Dropped after `raw` is freed (Drop::drop runs before the fields drop),
    // so the error handler never sees a dangling log.
    log: OwnedBox<ErrorLog>,
}

impl Context {
    /// Creates a context without MPI, replaces SUNDIALS' default handler
    /// (which prints to stderr) by one recording the last error message, and
    /// removes the logger (which prints warnings to stdout).
    pub(super) fn new() -> Result<Self, IdaError> {
        let mut raw: sys::SUNContext = ptr::null_mut();
        // SAFETY: `raw` is a valid out pointer; no MPI communicator is used.
        let code = unsafe { sys::SUNContext_Create(sys::SUN_COMM_NULL, &mut raw) };
        let raw = NonNull::new(raw)
            .filter(|_| code == 0)
            .ok_or_else(|| setup_error("SUNContext_Create", code))?;
        let ctx = Self {
            raw,
            log: OwnedBox::new(ErrorLog::default()),
        };
        // SAFETY: `ctx.raw` is a live context. The handler only reads its user
        // pointer as `&ErrorLog`, which lives until after SUNContext_Free.
        // A NULL logger is allowed: SUNDIALS then skips logging.
        unsafe {
            let code = sys::SUNContext_ClearErrHandlers(ctx.as_raw());
            if code != 0 {
                return Err(setup_error("SUNContext_ClearErrHandlers", code));
            }
            let code = sys::SUNContext_PushErrHandler(
                ctx.as_raw(),
                Some(callbacks::record_error),
                ctx.log.as_ptr().cast(),
            );
            if code != 0 {
                return Err(setup_error("SUNContext_PushErrHandler", code));
            }
            let code = sys::SUNContext_SetLogger(ctx.as_raw(), ptr::null_mut());
            if code != 0 {
                return Err(setup_error("SUNContext_SetLogger", code));
            }
        }
        Ok(ctx)
    }

    fn as_raw(&self) -> sys::SUNContext {
        self.raw.as_ptr()
    }

    /// Takes the last error message SUNDIALS reported, if any.
    pub(super) fn take_message(&self) -> Option<String> {
        self.log.get().take()
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        let mut raw = self.as_raw();
        // SAFETY: the context is live and every object created from it has
        // already been dropped (owner field order).
        unsafe { sys::SUNContext_Free(&mut raw) };
    }
}

/// An owned serial `N_Vector`.
pub(super) struct NVector {
    raw: NonNull<sys::_generic_N_Vector>,
    len: usize,
}

impl NVector {
    /// A new serial vector holding a copy of `values` (`values` non-empty).
    pub(super) fn from_slice(values: &[f64], ctx: &Context) -> Result<Self, IdaError> {
        let len = sys::sunindextype::try_from(values.len())
            .map_err(|_| setup_error("N_VNew_Serial", -1))?;
        // SAFETY: `ctx` is a live context; the length is representable.
        let raw = unsafe { sys::N_VNew_Serial(len, ctx.as_raw()) };
        let raw = NonNull::new(raw).ok_or_else(|| setup_error("N_VNew_Serial", -1))?;
        let mut v = Self {
            raw,
            len: values.len(),
        };
        v.as_mut_slice().copy_from_slice(values);
        Ok(v)
    }

    pub(super) fn as_raw(&self) -> sys::N_Vector {
        self.raw.as_ptr()
    }

    pub(super) fn as_slice(&self) -> &[f64] {
        // SAFETY: a serial vector owns `len` contiguous f64 values; the borrow
        // of `self` keeps it alive and IDA writes to it only in `IdaMem::solve`,
        // which takes it by `&mut`.
        unsafe { std::slice::from_raw_parts(sys::N_VGetArrayPointer(self.as_raw()), self.len) }
    }

    pub(super) fn as_mut_slice(&mut self) -> &mut [f64] {
        // SAFETY: as in `as_slice`, with exclusive access through `&mut self`.
        unsafe { std::slice::from_raw_parts_mut(sys::N_VGetArrayPointer(self.as_raw()), self.len) }
    }
}

impl Drop for NVector {
    fn drop(&mut self) {
        // SAFETY: the vector is live and owned by us.
        unsafe { sys::N_VDestroy(self.as_raw()) };
    }
}

/// An owned SUNMatrix: a dense `n x n` one (column-major storage) for the
/// dense path, or a shell without storage for the problem's own solver.
pub(super) struct Matrix(NonNull<sys::_generic_SUNMatrix>);

impl Matrix {
    /// A dense `n x n` matrix.
    pub(super) fn dense(n: usize, ctx: &Context) -> Result<Self, IdaError> {
        let n = sys::sunindextype::try_from(n).map_err(|_| setup_error("SUNDenseMatrix", -1))?;
        // SAFETY: `ctx` is a live context; `n` is positive (checked by Ida::new).
        let raw = unsafe { sys::SUNDenseMatrix(n, n, ctx.as_raw()) };
        NonNull::new(raw)
            .map(Self)
            .ok_or_else(|| setup_error("SUNDenseMatrix", -1))
    }

    /// A matrix without storage (NULL content), the "matrix" of the problem's
    /// own direct solver: IDA needs one to treat the solver as matrix-based,
    /// but only gets its ID and zeroes it (a no-op) before each Jacobian
    /// call; the problem keeps the real matrix itself. Its `destroy` op frees
    /// the two allocations of SUNMatNewEmpty (ops table, matrix).
    pub(super) fn shell(ctx: &Context) -> Result<Self, IdaError> {
        // SAFETY: `ctx` is a live context.
        let raw = unsafe { sys::SUNMatNewEmpty(ctx.as_raw()) };
        let raw = NonNull::new(raw).ok_or_else(|| setup_error("SUNMatNewEmpty", -1))?;
        // From here on Drop (SUNMatDestroy) frees it correctly: with a NULL
        // `destroy` op and content it frees the ops table and the matrix.
        let matrix = Self(raw);
        // SAFETY: SUNMatNewEmpty returned a matrix with an allocated,
        // all-NULL ops table and NULL content; we fill in three ops.
        unsafe {
            let ops = &mut *(*raw.as_ptr()).ops;
            ops.getid = Some(callbacks::shell_matrix_id);
            ops.zero = Some(callbacks::shell_matrix_zero);
            ops.destroy = Some(callbacks::shell_matrix_destroy);
        }
        Ok(matrix)
    }

    fn as_raw(&self) -> sys::SUNMatrix {
        self.0.as_ptr()
    }
}

impl Drop for Matrix {
    fn drop(&mut self) {
        // SAFETY: the matrix is live, owned by us, and no longer used by IDA.
        unsafe { sys::SUNMatDestroy(self.as_raw()) };
    }
}

/// An owned SUNDIALS linear solver.
pub(super) struct LinearSolver(NonNull<sys::_generic_SUNLinearSolver>);

impl LinearSolver {
    /// Dense direct (LU) solver for `matrix`, sized like `template`.
    pub(super) fn dense(
        template: &NVector,
        matrix: &Matrix,
        ctx: &Context,
    ) -> Result<Self, IdaError> {
        // SAFETY: all three objects are live; SUNLinSol_Dense checks the
        // matrix type and sizes and returns NULL on mismatch.
        let raw = unsafe { sys::SUNLinSol_Dense(template.as_raw(), matrix.as_raw(), ctx.as_raw()) };
        NonNull::new(raw)
            .map(Self)
            .ok_or_else(|| setup_error("SUNLinSol_Dense", -1))
    }

    /// The problem's own solver, a matrix-based direct one (to be attached
    /// with a `Matrix::shell`): its `solve` op calls the problem's
    /// `solve_linear` (see `callbacks::linear_solve`), its `setup` op does
    /// nothing (the problem factors in the Jacobian callback,
    /// `callbacks::linear_setup_jacobian`). Its content is `user`, which must
    /// outlive it (owner field order); its `free` op detaches the content
    /// before freeing the two allocations of SUNLinSolNewEmpty (ops table,
    /// solver), so SUNLinSolFree never frees the user data.
    pub(super) fn problem<P: DaeProblem>(
        user: &mut OwnedBox<UserData<P>>,
        ctx: &Context,
    ) -> Result<Self, IdaError> {
        // SAFETY: `ctx` is a live context.
        let raw = unsafe { sys::SUNLinSolNewEmpty(ctx.as_raw()) };
        let raw = NonNull::new(raw).ok_or_else(|| setup_error("SUNLinSolNewEmpty", -1))?;
        // From here on Drop (SUNLinSolFree) frees it correctly: with a NULL
        // `free` op and content it frees the ops table and the solver.
        let solver = Self(raw);
        // SAFETY: SUNLinSolNewEmpty returned a solver with an allocated,
        // all-NULL ops table and NULL content, which we now fill in (`free`
        // together with the content, so that SUNLinSolFree never frees it).
        // The solve callback for `P` matches the `UserData<P>` content.
        unsafe {
            let s = raw.as_ptr();
            let ops = &mut *(*s).ops;
            ops.gettype = Some(callbacks::linear_solver_type);
            ops.getid = Some(callbacks::linear_solver_id);
            ops.setup = Some(callbacks::linear_setup);
            ops.solve = Some(callbacks::linear_solve::<P>);
            ops.free = Some(callbacks::linear_free);
            (*s).content = user.as_ptr().cast();
        }
        Ok(solver)
    }
}

impl Drop for LinearSolver {
    fn drop(&mut self) {
        // SAFETY: the solver is live, owned by us, and no longer used by IDA.
        unsafe { sys::SUNLinSolFree(self.0.as_ptr()) };
    }
}

/// An owned SUNDIALS Newton solver for IDA, with our convergence test
/// (`callbacks::newton_convergence_test`).
pub(super) struct NewtonSolver(NonNull<sys::_generic_SUNNonlinearSolver>);

impl NewtonSolver {
    /// A Newton solver for vectors like `template`. Attach it with
    /// [`IdaMem::set_newton_solver`], then call [`NewtonSolver::use_own_test`].
    pub(super) fn new(template: &NVector, ctx: &Context) -> Result<Self, IdaError> {
        // SAFETY: `template` and `ctx` are live.
        let raw = unsafe { sys::SUNNonlinSol_Newton(template.as_raw(), ctx.as_raw()) };
        NonNull::new(raw)
            .map(Self)
            .ok_or_else(|| setup_error("SUNNonlinSol_Newton", -1))
    }

    /// Replaces the convergence test IDASetNonlinearSolver installed with
    /// ours on `user`'s `NewtonTest`; `user` must outlive the solver's use by IDA.
    pub(super) fn use_own_test<P: DaeProblem>(
        &mut self,
        user: &mut OwnedBox<UserData<P>>,
    ) -> c_int {
        // SAFETY: the solver is live; the test for `P` matches the user data.
        unsafe {
            sys::SUNNonlinSolSetConvTestFn(
                self.0.as_ptr(),
                Some(callbacks::newton_convergence_test::<P>),
                user.as_ptr().cast(),
            )
        }
    }
}

impl Drop for NewtonSolver {
    fn drop(&mut self) {
        // SAFETY: the solver is live, owned by us (IDA does not free a
        // solver it was given), and no longer used by IDA.
        unsafe { sys::SUNNonlinSolFree(self.0.as_ptr()) };
    }
}

/// Counters read from IDA, see `Statistics`.
#[derive(Debug, Default)]
pub(super) struct RawStats {
    pub(super) steps: c_long,
    pub(super) residual_evals: c_long,
    pub(super) jacobian_evals: c_long,
    pub(super) linear_residual_evals: c_long,
    pub(super) linear_setups: c_long,
    pub(super) newton_iterations: c_long,
    pub(super) newton_failures: c_long,
    pub(super) error_test_failures: c_long,
    pub(super) last_order: c_int,
    pub(super) last_step: f64,
    pub(super) current_time: f64,
}

/// An owned IDA solver memory block. Setters return IDA's flag unchanged.
pub(super) struct IdaMem(NonNull<c_void>);

impl IdaMem {
    pub(super) fn new(ctx: &Context) -> Result<Self, IdaError> {
        // SAFETY: `ctx` is a live context.
        let raw = unsafe { sys::IDACreate(ctx.as_raw()) };
        NonNull::new(raw)
            .map(Self)
            .ok_or_else(|| setup_error("IDACreate", sys::IDA_MEM_FAIL))
    }

    fn raw(&self) -> *mut c_void {
        self.0.as_ptr()
    }

    /// IDAInit with the residual trampoline for `P`, then IDASetUserData.
    /// `user` must outlive `self` (owner field order).
    pub(super) fn init<P: DaeProblem>(
        &mut self,
        user: &mut OwnedBox<UserData<P>>,
        t0: f64,
        y0: &NVector,
        yp0: &NVector,
    ) -> Result<(), (&'static str, c_int)> {
        // SAFETY: all pointers are live; IDA copies y0/yp0. The trampoline for
        // `P` matches the `UserData<P>` the user pointer designates.
        let flag = unsafe {
            sys::IDAInit(
                self.raw(),
                Some(callbacks::residual::<P>),
                t0,
                y0.as_raw(),
                yp0.as_raw(),
            )
        };
        if flag != sys::IDA_SUCCESS {
            return Err(("IDAInit", flag));
        }
        // SAFETY: the user data stays at this address until after IDAFree.
        let flag = unsafe { sys::IDASetUserData(self.raw(), user.as_ptr().cast()) };
        if flag != sys::IDA_SUCCESS {
            return Err(("IDASetUserData", flag));
        }
        // The problem's linear solver asks IDA for the time through this
        // pointer; it is only used inside `solve`, while `self` is live.
        user.get_mut().ida_mem = self.raw();
        Ok(())
    }

    /// IDARootInit with the root trampoline for `P` (the same `P` as `init`).
    pub(super) fn root_init<P: DaeProblem>(&mut self, n_roots: c_int) -> c_int {
        // SAFETY: the IDA memory is live; the trampoline matches the user data
        // installed by `init::<P>`.
        unsafe { sys::IDARootInit(self.raw(), n_roots, Some(callbacks::roots::<P>)) }
    }

    /// IDASetJacFn with the Jacobian trampoline for `P` (the same `P` as
    /// `init`). Must follow `init` (IDASetJacFn copies the user-data pointer
    /// as the Jacobian's) and `set_linear_solver` (which resets the Jacobian
    /// to the difference quotients and must attach a dense matrix).
    pub(super) fn set_jacobian<P: DaeProblem>(&mut self) -> c_int {
        // SAFETY: the IDA memory is live; the trampoline matches the user data
        // installed by `init::<P>`, and checks that the attached matrix is
        // the dense one it expects.
        unsafe { sys::IDASetJacFn(self.raw(), Some(callbacks::jacobian::<P>)) }
    }

    /// IDASetJacFn with the trampoline that has the problem `P` (the same `P`
    /// as `init`) form and factor its own matrix, for the problem's own
    /// solver. Same order constraints as [`set_jacobian`](Self::set_jacobian)
    /// (the attached matrix is a `Matrix::shell`, which it ignores).
    pub(super) fn set_linear_setup<P: DaeProblem>(&mut self) -> c_int {
        // SAFETY: the IDA memory is live; the trampoline matches the user data
        // installed by `init::<P>` and does not touch the matrix.
        unsafe { sys::IDASetJacFn(self.raw(), Some(callbacks::linear_setup_jacobian::<P>)) }
    }

    /// IDASetLinearSolutionScaling: whether idaLsSolve scales the linear
    /// solutions by `2 / (1 + c_j / c_j,old)` after a change of `c_j`.
    pub(super) fn set_linear_solution_scaling(&mut self, on: bool) -> c_int {
        let on = if on { sys::SUNTRUE } else { sys::SUNFALSE };
        // SAFETY: the IDA memory is live and has a linear solver attached.
        unsafe { sys::IDASetLinearSolutionScaling(self.raw(), on as _) }
    }

    pub(super) fn set_root_direction(&mut self, directions: &mut [c_int]) -> c_int {
        // SAFETY: IDA copies exactly `nrtfn` entries, and the caller passes
        // one entry per root function.
        unsafe { sys::IDASetRootDirection(self.raw(), directions.as_mut_ptr()) }
    }

    pub(super) fn root_info(&self, out: &mut [c_int]) -> c_int {
        // SAFETY: IDA writes `nrtfn` entries; `out` has one per root function.
        unsafe { sys::IDAGetRootInfo(self.raw(), out.as_mut_ptr()) }
    }

    pub(super) fn reinit(&mut self, t0: f64, y0: &NVector, yp0: &NVector) -> c_int {
        // SAFETY: all pointers are live; IDA copies y0/yp0.
        unsafe { sys::IDAReInit(self.raw(), t0, y0.as_raw(), yp0.as_raw()) }
    }

    pub(super) fn set_tolerances(&mut self, rtol: f64, atol: &NVector) -> c_int {
        // SAFETY: both live; IDA copies the absolute tolerances.
        unsafe { sys::IDASVtolerances(self.raw(), rtol, atol.as_raw()) }
    }

    /// IDAWFtolerances with the trampoline that computes the weights by the user data's
    /// `WeightRule` (the same `P` as `init`; the rule must be present).
    pub(super) fn set_weight_function<P: DaeProblem>(&mut self) -> c_int {
        // SAFETY: the IDA memory is live; the trampoline matches the user data installed
        // by `init::<P>`.
        unsafe { sys::IDAWFtolerances(self.raw(), Some(callbacks::error_weights::<P>)) }
    }

    pub(super) fn set_id(&mut self, id: &NVector) -> c_int {
        // SAFETY: both live; IDA copies the id vector.
        unsafe { sys::IDASetId(self.raw(), id.as_raw()) }
    }

    /// Attaches `solver` and `matrix`; both must outlive `self`.
    pub(super) fn set_linear_solver(&mut self, solver: &LinearSolver, matrix: &Matrix) -> c_int {
        // SAFETY: all live; IDA keeps both pointers, which the owner keeps
        // alive until after IDAFree.
        unsafe { sys::IDASetLinearSolver(self.raw(), solver.0.as_ptr(), matrix.as_raw()) }
    }

    /// Attaches `solver` as IDA's nonlinear solver; it must outlive `self`.
    pub(super) fn set_newton_solver(&mut self, solver: &NewtonSolver) -> c_int {
        // SAFETY: both live; IDA keeps the pointer, which the owner keeps
        // alive until after IDAFree.
        unsafe { sys::IDASetNonlinearSolver(self.raw(), solver.0.as_ptr()) }
    }

    pub(super) fn set_suppress_alg(&mut self, on: bool) -> c_int {
        // SAFETY: the IDA memory is live.
        unsafe { sys::IDASetSuppressAlg(self.raw(), c_int::from(on)) }
    }

    pub(super) fn set_max_step(&mut self, h: f64) -> c_int {
        // SAFETY: the IDA memory is live.
        unsafe { sys::IDASetMaxStep(self.raw(), h) }
    }

    pub(super) fn set_init_step(&mut self, h: f64) -> c_int {
        // SAFETY: the IDA memory is live.
        unsafe { sys::IDASetInitStep(self.raw(), h) }
    }

    pub(super) fn set_max_nonlinear_iterations(&mut self, iterations: c_int) -> c_int {
        // SAFETY: the IDA memory is live.
        unsafe { sys::IDASetMaxNonlinIters(self.raw(), iterations) }
    }

    pub(super) fn set_max_order(&mut self, order: c_int) -> c_int {
        // SAFETY: the IDA memory is live.
        unsafe { sys::IDASetMaxOrd(self.raw(), order) }
    }

    pub(super) fn set_max_num_steps(&mut self, steps: c_long) -> c_int {
        // SAFETY: the IDA memory is live.
        unsafe { sys::IDASetMaxNumSteps(self.raw(), steps) }
    }

    pub(super) fn set_stop_time(&mut self, t: f64) -> c_int {
        // SAFETY: the IDA memory is live.
        unsafe { sys::IDASetStopTime(self.raw(), t) }
    }

    /// IDASolve in `IDA_NORMAL` mode; returns the flag and the time reached.
    ///
    /// Taking the user data by `&mut` guarantees that no Rust reference into
    /// it is live while IDA calls the callbacks.
    pub(super) fn solve<P: DaeProblem>(
        &mut self,
        _user: &mut OwnedBox<UserData<P>>,
        tout: f64,
        t_start: f64,
        y: &mut NVector,
        yp: &mut NVector,
    ) -> (c_int, f64) {
        let mut tret = t_start;
        // SAFETY: all pointers are live and exclusively borrowed; `y`/`yp`
        // have the problem's length. Callbacks catch every panic.
        let flag = unsafe {
            sys::IDASolve(
                self.raw(),
                tout,
                &mut tret,
                y.as_raw(),
                yp.as_raw(),
                sys::IDA_NORMAL,
            )
        };
        (flag, tret)
    }

    pub(super) fn stats(&self) -> RawStats {
        let mut s = RawStats::default();
        let m = self.raw();
        // SAFETY: the IDA memory is live (with a linear solver attached, which
        // IDAGetNumJacEvals/IDAGetNumLinResEvals require); the out pointers
        // are valid. Failures leave the zero defaults.
        unsafe {
            sys::IDAGetNumSteps(m, &mut s.steps);
            sys::IDAGetNumResEvals(m, &mut s.residual_evals);
            sys::IDAGetNumJacEvals(m, &mut s.jacobian_evals);
            sys::IDAGetNumLinResEvals(m, &mut s.linear_residual_evals);
            sys::IDAGetNumLinSolvSetups(m, &mut s.linear_setups);
            sys::IDAGetNumNonlinSolvIters(m, &mut s.newton_iterations);
            sys::IDAGetNumNonlinSolvConvFails(m, &mut s.newton_failures);
            sys::IDAGetNumErrTestFails(m, &mut s.error_test_failures);
            sys::IDAGetLastOrder(m, &mut s.last_order);
            sys::IDAGetLastStep(m, &mut s.last_step);
            sys::IDAGetCurrentTime(m, &mut s.current_time);
        }
        s
    }
}

impl Drop for IdaMem {
    fn drop(&mut self) {
        let mut raw = self.raw();
        // SAFETY: the memory is live and owned by us; IDAFree does not call
        // user callbacks and does not free the attached solver or matrix.
        unsafe { sys::IDAFree(&mut raw) };
    }
}
