//! Tests of the IDA wrapper against problems with known solutions.

use std::f64::consts::PI;

use super::*;

/// Robertson chemical kinetics, written as an index-1 DAE.
struct Robertson;

impl DaeProblem for Robertson {
    fn len(&self) -> usize {
        3
    }

    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        r[0] = -0.04 * y[0] + 1e4 * y[1] * y[2] - yp[0];
        r[1] = 0.04 * y[0] - 1e4 * y[1] * y[2] - 3e7 * y[1] * y[1] - yp[1];
        r[2] = y[0] + y[1] + y[2] - 1.0;
        Ok(())
    }
}

#[test]
fn robertson_matches_the_sundials_reference() {
    let options = IdaOptions {
        rtol: 1e-6,
        atol: vec![1e-10, 1e-14, 1e-10],
        ..IdaOptions::default()
    };
    let mut ida = Ida::new(
        Robertson,
        0.0,
        &[1.0, 0.0, 0.0],
        &[-0.04, 0.04, 0.0],
        &[true, true, false],
        &options,
    )
    .unwrap();
    assert_eq!(ida.solve(40.0).unwrap(), StepOutcome::Reached { t: 40.0 });
    assert_eq!(ida.t(), 40.0);
    let reference = [0.7158270687, 9.185534764e-6, 0.2841637457];
    for (y, r) in ida.y().iter().zip(reference) {
        assert!(
            ((y - r) / r).abs() < 1e-4,
            "y = {:?}, reference {reference:?}",
            ida.y()
        );
    }
    let sum: f64 = ida.y().iter().sum();
    assert!(
        (sum - 1.0).abs() < 1e-10,
        "y1 + y2 + y3 - 1 = {:e}",
        sum - 1.0
    );
}

/// Unit mass on a unit spring in index-1 form: y = (x, v, a) with the
/// acceleration `a` algebraic: x' = v, v' = a, 0 = m a + k x.
struct SpringMass;

impl DaeProblem for SpringMass {
    fn len(&self) -> usize {
        3
    }

    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        let (m, k) = (1.0, 1.0);
        r[0] = yp[0] - y[1];
        r[1] = yp[1] - y[2];
        r[2] = m * y[2] + k * y[0];
        Ok(())
    }
}

#[test]
fn index1_oscillator_follows_cosine() {
    let options = IdaOptions {
        rtol: 1e-10,
        atol: vec![1e-12; 3],
        ..IdaOptions::default()
    };
    let mut ida = Ida::new(
        SpringMass,
        0.0,
        &[1.0, 0.0, -1.0],
        &[0.0, -1.0, 0.0],
        &[true, true, false],
        &options,
    )
    .unwrap();
    ida.solve(10.0).unwrap();
    let err = (ida.y()[0] - 10f64.cos()).abs();
    assert!(err < 1e-7, "x(10) error {err:e}");
    assert!(
        (ida.y()[2] + ida.y()[0]).abs() < 1e-12,
        "algebraic equation violated"
    );
}

/// x' = v, v' = -x with optional closures to misbehave, and root g = x.
struct Oscillator {
    directions: Vec<i32>,
    failure: fn(&mut Oscillator, f64) -> Result<(), CallbackError>,
    calls_failed: usize,
}

impl Oscillator {
    fn new() -> Self {
        Self {
            directions: vec![0],
            failure: |_, _| Ok(()),
            calls_failed: 0,
        }
    }
}

impl DaeProblem for Oscillator {
    fn len(&self) -> usize {
        2
    }

    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        (self.failure)(self, t)?;
        harmonic(y, yp, r);
        Ok(())
    }

    fn n_roots(&self) -> usize {
        self.directions.len()
    }

    fn roots(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), CallbackError> {
        g.fill(y[0]);
        Ok(())
    }

    fn root_directions(&self) -> Vec<i32> {
        self.directions.clone()
    }
}

/// The residual of `x'' + x = 0` as `(x, x')`.
fn harmonic(y: &[f64], yp: &[f64], r: &mut [f64]) {
    r[0] = yp[0] - y[1];
    r[1] = yp[1] + y[0];
}

fn oscillator(problem: Oscillator) -> Ida<Oscillator> {
    from_cosine(problem)
}

/// `problem`, a form of `x'' + x = 0`, started at `x = cos t` (rtol 1e-10, atol 1e-12).
fn from_cosine<P: DaeProblem>(problem: P) -> Ida<P> {
    let options = IdaOptions {
        rtol: 1e-10,
        atol: vec![1e-12; 2],
        ..IdaOptions::default()
    };
    Ida::new(
        problem,
        0.0,
        &[1.0, 0.0],
        &[0.0, -1.0],
        &[true, true],
        &options,
    )
    .unwrap()
}

fn root_time(outcome: StepOutcome) -> f64 {
    match outcome {
        StepOutcome::Root { t } => t,
        other => panic!("expected a root, got {other:?}"),
    }
}

#[test]
fn first_root_of_cosine_is_at_half_pi() {
    let mut ida = oscillator(Oscillator::new());
    let t = root_time(ida.solve(10.0).unwrap());
    assert!((t - PI / 2.0).abs() < 1e-8, "root at {t}");
    assert_eq!(ida.t(), t);
    assert_eq!(ida.root_info(), vec![-1]);
    // Continuing finds the next (increasing) crossing.
    let t = root_time(ida.solve(10.0).unwrap());
    assert!((t - 1.5 * PI).abs() < 1e-8, "second root at {t}");
    assert_eq!(ida.root_info(), vec![1]);
}

#[test]
fn root_direction_selects_the_crossing() {
    let mut rising = Oscillator::new();
    rising.directions = vec![1];
    let mut ida = oscillator(rising);
    let t = root_time(ida.solve(10.0).unwrap());
    assert!((t - 1.5 * PI).abs() < 1e-8, "increasing root at {t}");
    assert_eq!(ida.root_info(), vec![1]);

    let mut falling = Oscillator::new();
    falling.directions = vec![-1];
    let mut ida = oscillator(falling);
    let t = root_time(ida.solve(10.0).unwrap());
    assert!((t - PI / 2.0).abs() < 1e-8, "decreasing root at {t}");
    assert_eq!(ida.root_info(), vec![-1]);
    let t = root_time(ida.solve(10.0).unwrap());
    assert!((t - 2.5 * PI).abs() < 1e-8, "next decreasing root at {t}");
}

#[test]
fn panicking_residual_becomes_an_error() {
    let mut problem = Oscillator::new();
    problem.directions.clear();
    problem.failure = |_, t| {
        if t > 1.0 {
            panic!("residual exploded at t = {t}");
        }
        Ok(())
    };
    let mut ida = oscillator(problem);
    match ida.solve(2.0) {
        Err(IdaError::CallbackPanicked { t, message }) => {
            assert!(t > 1.0, "t = {t}");
            assert!(message.contains("residual exploded"), "message: {message}");
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
    drop(ida);
}

#[test]
fn fatal_residual_error_carries_its_message() {
    let mut problem = Oscillator::new();
    problem.directions.clear();
    problem.failure = |_, t| {
        if t > 1.0 {
            Err(CallbackError::Fatal("boom".into()))
        } else {
            Ok(())
        }
    };
    let mut ida = oscillator(problem);
    match ida.solve(2.0) {
        Err(IdaError::ResidualFailed { t, message }) => {
            assert!(t > 1.0);
            assert!(message.contains("boom"), "message: {message}");
        }
        other => panic!("expected ResidualFailed, got {other:?}"),
    }
}

#[test]
fn recoverable_residual_errors_are_retried() {
    let mut problem = Oscillator::new();
    problem.directions.clear();
    problem.failure = |p, t| {
        if t > 0.5 && p.calls_failed < 3 {
            p.calls_failed += 1;
            Err(CallbackError::Recoverable)
        } else {
            Ok(())
        }
    };
    let mut ida = oscillator(problem);
    assert_eq!(ida.solve(2.0).unwrap(), StepOutcome::Reached { t: 2.0 });
    assert_eq!(ida.problem().calls_failed, 3);
    assert!((ida.y()[0] - 2f64.cos()).abs() < 1e-7);
}

#[test]
fn statistics_and_reinit() {
    let mut problem = Oscillator::new();
    problem.directions.clear();
    let mut ida = oscillator(problem);
    assert_eq!(ida.statistics().steps, 0);
    ida.solve(1.0).unwrap();
    let s = ida.statistics();
    assert!(
        s.steps > 0 && s.residual_evals > 0 && s.newton_iterations > 0,
        "{s:?}"
    );
    assert!(s.jacobian_evals > 0 && s.linear_residual_evals > 0, "{s:?}");
    assert!(
        (1..=5).contains(&s.last_order) && s.last_step > 0.0,
        "{s:?}"
    );
    assert!(s.current_time >= 1.0, "{s:?}");

    // New state x = 2 cos(t - 1) from t = 1.
    ida.reinit(1.0, &[2.0, 0.0], &[0.0, -2.0]).unwrap();
    assert_eq!(ida.t(), 1.0);
    assert_eq!(ida.y(), &[2.0, 0.0]);
    assert_eq!(ida.statistics().steps, 0);
    ida.solve(1.0 + PI).unwrap();
    assert!((ida.y()[0] + 2.0).abs() < 1e-7, "x = {}", ida.y()[0]);
    assert!(ida.yp()[0].abs() < 1e-6, "x' = {}", ida.yp()[0]);
    assert!(ida.statistics().steps > 0);
}

#[test]
fn stop_time_is_honoured_once() {
    let mut problem = Oscillator::new();
    problem.directions.clear();
    let options = IdaOptions {
        stop_time: Some(1.0),
        ..IdaOptions::default()
    };
    let mut ida = Ida::new(
        problem,
        0.0,
        &[1.0, 0.0],
        &[0.0, -1.0],
        &[true, true],
        &options,
    )
    .unwrap();
    assert_eq!(ida.solve(2.0).unwrap(), StepOutcome::StopTime { t: 1.0 });
    assert_eq!(ida.solve(2.0).unwrap(), StepOutcome::Reached { t: 2.0 });
    ida.set_stop_time(3.0).unwrap();
    assert_eq!(ida.solve(4.0).unwrap(), StepOutcome::StopTime { t: 3.0 });
}

#[test]
fn solver_failures_map_to_engineering_errors() {
    let mut problem = Oscillator::new();
    problem.directions.clear();
    let options = IdaOptions {
        max_num_steps: Some(3),
        ..IdaOptions::default()
    };
    let mut ida = Ida::new(
        problem,
        0.0,
        &[1.0, 0.0],
        &[0.0, -1.0],
        &[true, true],
        &options,
    )
    .unwrap();
    match ida.solve(100.0) {
        Err(IdaError::TooMuchWork { t }) => assert!(t > 0.0 && t < 100.0 && ida.t() == t),
        other => panic!("expected TooMuchWork, got {other:?}"),
    }
    // IDA's own message is captured (not printed).
    let mut ida = oscillator(Oscillator::new());
    match ida.solve(0.0) {
        Err(IdaError::IllegalInput { message }) => assert!(message.contains("tout"), "{message}"),
        other => panic!("expected IllegalInput, got {other:?}"),
    }
    match ida.set_max_step(-1.0) {
        Err(IdaError::IllegalInput { message }) => {
            assert!(message.contains("IDASetMaxStep"), "{message}")
        }
        other => panic!("expected IllegalInput, got {other:?}"),
    }
}

#[test]
fn dimension_mismatches_are_errors() {
    let new = |y0: &[f64], differential: &[bool], atol: Vec<f64>| {
        let options = IdaOptions {
            atol,
            ..IdaOptions::default()
        };
        Ida::new(
            Oscillator::new(),
            0.0,
            y0,
            &[0.0, -1.0],
            differential,
            &options,
        )
        .err()
    };
    let mismatch = |expected, found| Some(IdaError::DimensionMismatch { expected, found });
    assert_eq!(new(&[1.0, 0.0, 0.0], &[true; 2], vec![]), mismatch(2, 3));
    assert_eq!(new(&[1.0, 0.0], &[true; 1], vec![]), mismatch(2, 1));
    assert_eq!(new(&[1.0, 0.0], &[true; 2], vec![1e-8; 4]), mismatch(2, 4));

    struct BadDirections;
    impl DaeProblem for BadDirections {
        fn len(&self) -> usize {
            1
        }
        fn residual(
            &mut self,
            _: f64,
            _: &[f64],
            _: &[f64],
            r: &mut [f64],
        ) -> Result<(), CallbackError> {
            r[0] = 0.0;
            Ok(())
        }
        fn n_roots(&self) -> usize {
            2
        }
        fn root_directions(&self) -> Vec<i32> {
            vec![1]
        }
    }
    let err = Ida::new(
        BadDirections,
        0.0,
        &[0.0],
        &[0.0],
        &[true],
        &IdaOptions::default(),
    )
    .err();
    assert_eq!(err, mismatch(2, 1));

    let mut ida = oscillator(Oscillator::new());
    assert_eq!(ida.reinit(0.0, &[1.0], &[0.0, 0.0]).err(), mismatch(2, 1));
    assert_eq!(
        ida.reinit(0.0, &[1.0, 0.0], &[0.0; 5]).err(),
        mismatch(2, 5)
    );
}

#[test]
fn invalid_options_are_rejected() {
    let options = IdaOptions {
        max_order: Some(7),
        ..IdaOptions::default()
    };
    let err = Ida::new(
        Oscillator::new(),
        0.0,
        &[1.0, 0.0],
        &[0.0, -1.0],
        &[true; 2],
        &options,
    )
    .err();
    assert!(
        matches!(err, Some(IdaError::IllegalInput { .. })),
        "{err:?}"
    );
    let options = IdaOptions {
        rtol: -1.0,
        ..IdaOptions::default()
    };
    let err = Ida::new(
        Oscillator::new(),
        0.0,
        &[1.0, 0.0],
        &[0.0, -1.0],
        &[true; 2],
        &options,
    )
    .err();
    assert!(
        matches!(err, Some(IdaError::IllegalInput { .. })),
        "{err:?}"
    );
}

/// How [`WithJacobian`] computes its Jacobian.
#[derive(Debug, Clone, Copy, PartialEq)]
enum JacobianMode {
    /// The analytic iteration matrix.
    Exact,
    /// The analytic matrix with every entry's sign flipped.
    SignFlipped,
    /// Panics at the given (1-based) evaluation.
    PanicAt(u64),
    /// Returns a fatal error at the given (1-based) evaluation.
    FatalAt(u64),
    /// Returns `Recoverable` for the first `n` calls with `t > 0.5`.
    RecoverableTimes(usize),
}

/// Problems of these tests with a hand-written Jacobian.
trait AnalyticJacobian: DaeProblem {
    /// `∂F/∂y + c_j ∂F/∂y'` into the zeroed `jac`.
    fn fill(&self, c_j: f64, y: &[f64], jac: &mut DenseJacobian<'_>);
}

impl AnalyticJacobian for Robertson {
    fn fill(&self, c_j: f64, y: &[f64], jac: &mut DenseJacobian<'_>) {
        jac.set(0, 0, -0.04);
        jac.set(0, 1, 1e4 * y[2]);
        jac.set(0, 2, 1e4 * y[1]);
        jac.set(1, 0, 0.04);
        jac.set(1, 1, -1e4 * y[2] - 6e7 * y[1]);
        jac.set(1, 2, -1e4 * y[1]);
        jac.column_mut(0)[2] = 1.0;
        jac.column_mut(1)[2] = 1.0;
        jac.column_mut(2)[2] = 1.0;
        // ∂F/∂y' = -I for the two differential rows.
        jac.add(0, 0, -c_j);
        jac.add(1, 1, -c_j);
    }
}

impl AnalyticJacobian for SpringMass {
    fn fill(&self, c_j: f64, _y: &[f64], jac: &mut DenseJacobian<'_>) {
        let (m, k) = (1.0, 1.0);
        jac.set(0, 0, c_j);
        jac.set(0, 1, -1.0);
        jac.set(1, 1, c_j);
        jac.set(1, 2, -1.0);
        jac.set(2, 0, k);
        jac.set(2, 2, m);
    }
}

impl AnalyticJacobian for Oscillator {
    fn fill(&self, c_j: f64, _y: &[f64], jac: &mut DenseJacobian<'_>) {
        // Column-major: [J00, J10, J01, J11].
        jac.as_mut_slice().copy_from_slice(&[c_j, 1.0, -1.0, c_j]);
    }
}

/// `P` with its analytic Jacobian switched on, counting evaluations.
struct WithJacobian<P> {
    inner: P,
    mode: JacobianMode,
    evals: u64,
    /// Calls where `jac` was not all zeros on entry.
    dirty_on_entry: u64,
    /// Calls where `r` differed from the residual at (t, y, y').
    stale_residual: u64,
    /// Time of the last evaluation, s.
    last_t: f64,
    /// `(t, c_j)` of every evaluation.
    points: Vec<(f64, f64)>,
}

impl<P> WithJacobian<P> {
    fn new(inner: P, mode: JacobianMode) -> Self {
        Self {
            inner,
            mode,
            evals: 0,
            dirty_on_entry: 0,
            stale_residual: 0,
            last_t: f64::NAN,
            points: Vec::new(),
        }
    }
}

impl<P: AnalyticJacobian> DaeProblem for WithJacobian<P> {
    fn len(&self) -> usize {
        self.inner.len()
    }

    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        self.inner.residual(t, y, yp, r)
    }

    fn n_roots(&self) -> usize {
        self.inner.n_roots()
    }

    fn roots(&mut self, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) -> Result<(), CallbackError> {
        self.inner.roots(t, y, yp, g)
    }

    fn root_directions(&self) -> Vec<i32> {
        self.inner.root_directions()
    }

    fn has_jacobian(&self) -> bool {
        true
    }

    fn jacobian(
        &mut self,
        t: f64,
        c_j: f64,
        y: &[f64],
        yp: &[f64],
        r: &[f64],
        jac: &mut DenseJacobian<'_>,
    ) -> Result<(), CallbackError> {
        self.evals += 1;
        self.last_t = t;
        self.points.push((t, c_j));
        assert_eq!(jac.n(), self.len());
        assert_eq!(jac.as_slice().len(), self.len() * self.len());
        if jac.as_slice().iter().any(|&v| v != 0.0) {
            self.dirty_on_entry += 1;
        }
        let mut expected = vec![0.0; self.len()];
        self.inner.residual(t, y, yp, &mut expected)?;
        if expected != r {
            self.stale_residual += 1;
        }
        match self.mode {
            JacobianMode::PanicAt(k) if self.evals == k => panic!("Jacobian exploded at t = {t}"),
            JacobianMode::FatalAt(k) if self.evals == k => {
                return Err(CallbackError::Fatal("stiffness matrix unavailable".into()));
            }
            JacobianMode::RecoverableTimes(n) if t > 0.5 && n > 0 => {
                self.mode = JacobianMode::RecoverableTimes(n - 1);
                return Err(CallbackError::Recoverable);
            }
            _ => {}
        }
        self.inner.fill(c_j, y, jac);
        if self.mode == JacobianMode::SignFlipped {
            jac.as_mut_slice().iter_mut().for_each(|v| *v = -*v);
        }
        Ok(())
    }
}

fn robertson<P: DaeProblem>(problem: P) -> Ida<P> {
    let options = IdaOptions {
        rtol: 1e-6,
        atol: vec![1e-10, 1e-14, 1e-10],
        ..IdaOptions::default()
    };
    Ida::new(
        problem,
        0.0,
        &[1.0, 0.0, 0.0],
        &[-0.04, 0.04, 0.0],
        &[true, true, false],
        &options,
    )
    .unwrap()
}

fn spring_mass<P: DaeProblem>(problem: P) -> Ida<P> {
    let options = IdaOptions {
        rtol: 1e-10,
        atol: vec![1e-12; 3],
        ..IdaOptions::default()
    };
    Ida::new(
        problem,
        0.0,
        &[1.0, 0.0, -1.0],
        &[0.0, -1.0, 0.0],
        &[true, true, false],
        &options,
    )
    .unwrap()
}

fn no_roots() -> Oscillator {
    let mut problem = Oscillator::new();
    problem.directions.clear();
    problem
}

#[test]
fn dense_jacobian_view_is_column_major() {
    let mut data = vec![0.0; 9];
    let mut jac = DenseJacobian::new(3, &mut data);
    assert_eq!(jac.n(), 3);
    jac.set(2, 0, 5.0);
    jac.add(2, 0, 1.5);
    jac.add(0, 1, -2.0);
    jac.column_mut(2).copy_from_slice(&[7.0, 8.0, 9.0]);
    assert_eq!(jac.get(2, 0), 6.5);
    assert_eq!(jac.get(0, 1), -2.0);
    assert_eq!(jac.get(1, 2), 8.0);
    assert_eq!(jac.get(1, 0), 0.0);
    assert_eq!(
        jac.as_mut_slice(),
        &[0.0, 0.0, 6.5, -2.0, 0.0, 0.0, 7.0, 8.0, 9.0]
    );
    // A row index past the end must not silently wrap into the next column.
    let wrapped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| jac.get(3, 0)));
    assert!(wrapped.is_err());
    let wrapped =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| jac.column_mut(3).len()));
    assert!(wrapped.is_err());
}

#[test]
fn analytic_jacobian_matches_difference_quotients() {
    // Robertson: stiff, nonlinear Jacobian.
    let mut dq = robertson(Robertson);
    let mut exact = robertson(WithJacobian::new(Robertson, JacobianMode::Exact));
    for tout in [0.4, 4.0, 40.0] {
        dq.solve(tout).unwrap();
        exact.solve(tout).unwrap();
        for (a, b) in exact.y().iter().zip(dq.y()) {
            assert!(
                ((a - b) / b).abs() < 1e-4,
                "t = {tout}: analytic {:?} vs difference quotients {:?}",
                exact.y(),
                dq.y()
            );
        }
    }
    let reference = [0.7158270687, 9.185534764e-6, 0.2841637457];
    for (y, r) in exact.y().iter().zip(reference) {
        assert!(((y - r) / r).abs() < 1e-4, "y = {:?}", exact.y());
    }
    let (s_dq, s) = (dq.statistics(), exact.statistics());
    assert!(
        s_dq.jacobian_evals > 0 && s_dq.linear_residual_evals > 0,
        "{s_dq:?}"
    );
    assert!(
        s.jacobian_evals > 0 && s.linear_residual_evals == 0,
        "{s:?}"
    );
    let p = exact.problem();
    assert_eq!(
        p.evals, s.jacobian_evals,
        "IDA counted calls we did not see"
    );
    assert_eq!(p.dirty_on_entry, 0, "matrix not zeroed before the call");
    assert_eq!(p.stale_residual, 0, "r is not the residual at (t, y, y')");

    // Index-1 spring-mass: linear, so the analytic Jacobian is exact.
    let mut dq = spring_mass(SpringMass);
    let mut exact = spring_mass(WithJacobian::new(SpringMass, JacobianMode::Exact));
    dq.solve(10.0).unwrap();
    exact.solve(10.0).unwrap();
    let err = (exact.y()[0] - 10f64.cos()).abs();
    assert!(err < 1e-7, "x(10) error {err:e}");
    for (a, b) in exact.y().iter().zip(dq.y()) {
        assert!((a - b).abs() < 1e-7, "{:?} vs {:?}", exact.y(), dq.y());
    }
    let (s_dq, s) = (dq.statistics(), exact.statistics());
    assert!(s_dq.linear_residual_evals > 0, "{s_dq:?}");
    assert!(
        s.jacobian_evals > 0 && s.linear_residual_evals == 0,
        "{s:?}"
    );
    assert_eq!(exact.problem().evals, s.jacobian_evals);
}

#[test]
fn analytic_jacobian_works_with_roots_and_reinit() {
    let mut ida = oscillator_with(WithJacobian::new(Oscillator::new(), JacobianMode::Exact));
    let t = root_time(ida.solve(10.0).unwrap());
    assert!((t - PI / 2.0).abs() < 1e-8, "root at {t}");
    ida.reinit(1.0, &[2.0, 0.0], &[0.0, -2.0]).unwrap();
    ida.problem_mut().inner.directions.clear();
    // The root x = 2 cos(t - 1) = 0 at 1 + π/2 (still registered), then the end.
    let t = root_time(ida.solve(1.0 + PI).unwrap());
    assert!((t - 1.0 - PI / 2.0).abs() < 1e-8, "root at {t}");
    assert_eq!(
        ida.solve(1.0 + PI).unwrap(),
        StepOutcome::Reached { t: 1.0 + PI }
    );
    assert!((ida.y()[0] + 2.0).abs() < 1e-7, "x = {}", ida.y()[0]);
    let s = ida.statistics();
    assert!(
        s.jacobian_evals > 0 && s.linear_residual_evals == 0,
        "{s:?}"
    );
}

fn oscillator_with<P: DaeProblem>(problem: P) -> Ida<P> {
    let options = IdaOptions {
        rtol: 1e-10,
        atol: vec![1e-12; 2],
        ..IdaOptions::default()
    };
    Ida::new(
        problem,
        0.0,
        &[1.0, 0.0],
        &[0.0, -1.0],
        &[true, true],
        &options,
    )
    .unwrap()
}

#[test]
fn wrong_jacobian_breaks_newton_convergence() {
    let mut right = robertson(WithJacobian::new(Robertson, JacobianMode::Exact));
    right.solve(40.0).unwrap();
    let right_failures = right.statistics().newton_failures;

    let mut wrong = robertson(WithJacobian::new(Robertson, JacobianMode::SignFlipped));
    let outcome = wrong.solve(40.0);
    let s = wrong.statistics();
    assert!(wrong.problem().evals > 0, "the wrong Jacobian was not used");
    assert!(
        s.newton_failures > right_failures,
        "Newton failures: wrong {} vs right {right_failures} ({outcome:?})",
        s.newton_failures
    );
    // With -J the Newton update points away from the root for every step
    // size, so IDA must give up rather than return a (wrong) solution.
    assert!(
        matches!(outcome, Err(IdaError::ConvergenceFailures { .. })),
        "{outcome:?}"
    );
}

#[test]
fn panicking_jacobian_becomes_an_error() {
    let mut ida = robertson(WithJacobian::new(Robertson, JacobianMode::PanicAt(3)));
    match ida.solve(40.0) {
        Err(IdaError::CallbackPanicked { t, message }) => {
            assert_eq!(ida.problem().evals, 3, "called again after the panic");
            assert_eq!(t, ida.problem().last_t);
            assert!(t > 0.0, "t = {t}");
            assert!(message.contains("Jacobian exploded"), "message: {message}");
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
    // The integrator is still usable afterwards (no abort, no poisoned state).
    ida.problem_mut().mode = JacobianMode::Exact;
    ida.reinit(0.0, &[1.0, 0.0, 0.0], &[-0.04, 0.04, 0.0])
        .unwrap();
    ida.solve(40.0).unwrap();
    assert!(
        (ida.y()[0] - 0.7158270687).abs() < 1e-4,
        "y = {:?}",
        ida.y()
    );
}

#[test]
fn fatal_jacobian_error_carries_its_message() {
    let mut ida = robertson(WithJacobian::new(Robertson, JacobianMode::FatalAt(3)));
    match ida.solve(40.0) {
        Err(IdaError::JacobianFailed { t, message }) => {
            assert_eq!(t, ida.problem().last_t);
            assert!(t > 0.0, "t = {t}");
            assert!(
                message.contains("stiffness matrix unavailable"),
                "message: {message}"
            );
        }
        other => panic!("expected JacobianFailed, got {other:?}"),
    }
}

#[test]
fn recoverable_jacobian_errors_are_retried() {
    let mut ida = oscillator_with(WithJacobian::new(
        no_roots(),
        JacobianMode::RecoverableTimes(3),
    ));
    assert_eq!(ida.solve(2.0).unwrap(), StepOutcome::Reached { t: 2.0 });
    assert_eq!(ida.problem().mode, JacobianMode::RecoverableTimes(0));
    assert!((ida.y()[0] - 2f64.cos()).abs() < 1e-7);
    assert!(ida.statistics().newton_failures >= 3);
}

/// How [`WithLinearSolver`] behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
enum LinearMode {
    /// Factors the exact iteration matrix.
    Exact,
    /// Factors `factor * J` instead of `J`.
    Scaled(f64),
    /// Panics in the given (1-based) call of `solve_linear`.
    PanicInSolveAt(u64),
    /// Returns a fatal error from the given (1-based) call of `setup_linear`.
    FatalInSetupAt(u64),
    /// Returns a fatal error from the given (1-based) call of `solve_linear`.
    FatalInSolveAt(u64),
    /// Returns `Recoverable` from the first `n` setups with `t > 0.5`.
    RecoverableSetupTimes(usize),
    /// Returns `Recoverable` from the first `n` solves with `t > 0.5`.
    RecoverableSolveTimes(usize),
    /// Returns `Recoverable` once, from the first solve after `t = 0.5`
    /// that reuses an older factorization (not the first solve after a
    /// setup).
    RecoverableStaleSolveOnce,
}

/// `P` solving its own linear systems: the analytic iteration matrix
/// factored by nalgebra's dense LU, with counters and consistency checks.
struct WithLinearSolver<P> {
    inner: P,
    mode: LinearMode,
    lu: Option<nalgebra::linalg::LU<f64, nalgebra::Dyn, nalgebra::Dyn>>,
    setups: u64,
    solves: u64,
    /// Setups where `r` differed from the residual at (t, y, y').
    stale_residual: u64,
    /// Solves without a successful setup before them.
    unprepared_solves: u64,
    /// `(t, c_j)` of every successful setup.
    setup_points: Vec<(f64, f64)>,
    /// Time of the last setup, s.
    last_t: f64,
    /// Time of the last residual evaluation, s (IDA evaluates the residual
    /// before each solve, at the time of the step it attempts).
    residual_t: f64,
    /// Solves since the last setup.
    solves_since_setup: u64,
    /// `(t, number of setups so far)` of a failure injected by
    /// [`LinearMode::RecoverableStaleSolveOnce`].
    stale_failure: Option<(f64, u64)>,
}

impl<P> WithLinearSolver<P> {
    fn new(inner: P, mode: LinearMode) -> Self {
        Self {
            inner,
            mode,
            lu: None,
            setups: 0,
            solves: 0,
            stale_residual: 0,
            unprepared_solves: 0,
            setup_points: Vec::new(),
            last_t: f64::NAN,
            residual_t: f64::NAN,
            solves_since_setup: 0,
            stale_failure: None,
        }
    }
}

impl<P: AnalyticJacobian> DaeProblem for WithLinearSolver<P> {
    fn len(&self) -> usize {
        self.inner.len()
    }

    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        self.residual_t = t;
        self.inner.residual(t, y, yp, r)
    }

    fn n_roots(&self) -> usize {
        self.inner.n_roots()
    }

    fn roots(&mut self, t: f64, y: &[f64], yp: &[f64], g: &mut [f64]) -> Result<(), CallbackError> {
        self.inner.roots(t, y, yp, g)
    }

    fn root_directions(&self) -> Vec<i32> {
        self.inner.root_directions()
    }

    // Claims a Jacobian too: the linear solver must take precedence.
    fn has_jacobian(&self) -> bool {
        true
    }

    fn jacobian(
        &mut self,
        _t: f64,
        _c_j: f64,
        _y: &[f64],
        _yp: &[f64],
        _r: &[f64],
        _jac: &mut DenseJacobian<'_>,
    ) -> Result<(), CallbackError> {
        panic!("the dense Jacobian must not be used with the problem's own linear solver")
    }

    fn has_linear_solver(&self) -> bool {
        true
    }

    fn setup_linear(
        &mut self,
        t: f64,
        c_j: f64,
        y: &[f64],
        yp: &[f64],
        r: &[f64],
    ) -> Result<(), CallbackError> {
        self.setups += 1;
        self.last_t = t;
        self.lu = None;
        self.solves_since_setup = 0;
        let n = self.len();
        assert_eq!((y.len(), yp.len(), r.len()), (n, n, n));
        let mut expected = vec![0.0; n];
        self.inner.residual(t, y, yp, &mut expected)?;
        if expected != r {
            self.stale_residual += 1;
        }
        match self.mode {
            LinearMode::FatalInSetupAt(k) if self.setups == k => {
                return Err(CallbackError::Fatal(
                    "sparse LU: structurally singular".into(),
                ));
            }
            LinearMode::RecoverableSetupTimes(k) if t > 0.5 && k > 0 => {
                self.mode = LinearMode::RecoverableSetupTimes(k - 1);
                return Err(CallbackError::Recoverable);
            }
            _ => {}
        }
        let mut data = vec![0.0; n * n];
        self.inner
            .fill(c_j, y, &mut DenseJacobian::new(n, &mut data));
        if let LinearMode::Scaled(factor) = self.mode {
            data.iter_mut().for_each(|v| *v *= factor);
        }
        let lu = nalgebra::DMatrix::from_column_slice(n, n, &data).lu();
        if !lu.is_invertible() {
            return Err(CallbackError::Recoverable);
        }
        self.lu = Some(lu);
        self.setup_points.push((t, c_j));
        Ok(())
    }

    fn solve_linear(&mut self, at: &NewtonIterate<'_>, b: &mut [f64]) -> Result<(), CallbackError> {
        let c_j = at.c_j;
        assert_eq!(at.t, self.residual_t, "the iterate is the last residual's");
        self.solves += 1;
        self.solves_since_setup += 1;
        match self.mode {
            LinearMode::RecoverableStaleSolveOnce
                if self.residual_t > 0.5 && self.solves_since_setup > 1 =>
            {
                self.mode = LinearMode::Exact;
                self.stale_failure = Some((self.residual_t, self.setups));
                return Err(CallbackError::Recoverable);
            }
            LinearMode::PanicInSolveAt(k) if self.solves == k => {
                panic!("triangular solve exploded at solve {k}")
            }
            LinearMode::FatalInSolveAt(k) if self.solves == k => {
                return Err(CallbackError::Fatal("factor lost".into()));
            }
            LinearMode::RecoverableSolveTimes(k) if self.last_t > 0.5 && k > 0 => {
                self.mode = LinearMode::RecoverableSolveTimes(k - 1);
                return Err(CallbackError::Recoverable);
            }
            _ => {}
        }
        let Some(lu) = &self.lu else {
            self.unprepared_solves += 1;
            return Err(CallbackError::Fatal("solve before setup".into()));
        };
        let n = b.len();
        let mut rhs = nalgebra::DVectorViewMut::from_slice(b, n);
        if lu.solve_mut(&mut rhs) {
            // The factorization's c_j: scale for the change as IDA's own
            // direct solvers do.
            let c_f = self.setup_points.last().map_or(c_j, |p| p.1);
            rhs.scale_mut(2.0 / (1.0 + c_j / c_f));
            Ok(())
        } else {
            Err(CallbackError::Recoverable)
        }
    }
}

/// The statistics of a run with the problem's own linear solver agree with
/// its counters, and no dense Jacobian machinery ran.
fn assert_own_solver_statistics<P: AnalyticJacobian>(ida: &Ida<WithLinearSolver<P>>) {
    let s = ida.statistics();
    let p = ida.problem();
    assert!(s.linear_setups > 0 && s.linear_solves > 0, "{s:?}");
    // IDA counts one Jacobian evaluation (= setup_linear call) per setup.
    assert_eq!((s.linear_setups, s.linear_solves), (p.setups, p.solves));
    assert_eq!(s.jacobian_evals, s.linear_setups, "{s:?}");
    assert_eq!(
        s.linear_residual_evals, 0,
        "difference quotients used: {s:?}"
    );
    // IDA solves once per Newton iteration, and reuses factorizations.
    assert_eq!(s.linear_solves, s.newton_iterations, "{s:?}");
    assert!(s.linear_setups < s.linear_solves, "{s:?}");
    assert_eq!(p.stale_residual, 0, "r is not the residual at (t, y, y')");
    assert_eq!(p.unprepared_solves, 0, "solve_linear before setup_linear");
}

/// Largest relative difference between two solutions.
fn max_relative_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(a, b)| ((a - b) / b).abs())
        .fold(0.0, f64::max)
}

#[test]
fn own_linear_solver_matches_the_dense_path() {
    // Robertson: stiff and nonlinear. IDA runs the same algorithm for the
    // problem's solver as for its dense one, so the solutions agree far
    // below the tolerance, with about the same effort, over the whole range.
    let mut dense = robertson(Robertson);
    let mut analytic = robertson(WithJacobian::new(Robertson, JacobianMode::Exact));
    let mut own = robertson(WithLinearSolver::new(Robertson, LinearMode::Exact));
    for tout in [0.4, 4.0, 40.0, 4e3, 4e5] {
        dense.solve(tout).unwrap();
        analytic.solve(tout).unwrap();
        own.solve(tout).unwrap();
        let (to_dense, to_analytic) = (
            max_relative_difference(own.y(), dense.y()),
            max_relative_difference(own.y(), analytic.y()),
        );
        // Same matrix as the dense path with the analytic Jacobian: only the
        // LU implementation differs (bit-identical results in practice).
        assert!(
            to_analytic < 1e-6,
            "t = {tout}: own solver {:?} vs dense {:?}: {to_analytic:e}",
            own.y(),
            analytic.y()
        );
        // Difference quotients change the Newton matrix slightly, and so the
        // step sequence: differences at the level of the tolerance (1.5e-6).
        assert!(
            to_dense < 1e-5,
            "t = {tout}: own solver {:?} vs dense (difference quotients) {:?}: {to_dense:e}",
            own.y(),
            dense.y()
        );
        if tout == 40.0 {
            let reference = [0.7158270687, 9.185534764e-6, 0.2841637457];
            for (y, r) in own.y().iter().zip(reference) {
                assert!(((y - r) / r).abs() < 1e-4, "y = {:?}", own.y());
            }
        }
    }
    let (s_dense, s_analytic, s) = (dense.statistics(), analytic.statistics(), own.statistics());
    assert_own_solver_statistics(&own);
    // Within 10 % of the dense path in steps and Newton iterations (equal
    // with the same Jacobian); the difference-quotient matrix happens to
    // need a few fewer refactorizations (55 vs 62).
    let within = |a: u64, b: u64, percent: u64| a.abs_diff(b) * 100 <= percent * b;
    for (name, other, setups_percent) in [
        ("analytic Jacobian", s_analytic, 10),
        ("difference quotients", s_dense, 25),
    ] {
        assert!(
            within(s.steps, other.steps, 10)
                && within(s.newton_iterations, other.newton_iterations, 10)
                && within(s.linear_setups, other.linear_setups, setups_percent),
            "own {s:?} vs dense ({name}) {other:?}"
        );
    }

    // Index-1 spring-mass: linear, algebraic component.
    let mut dense = spring_mass(SpringMass);
    let mut own = spring_mass(WithLinearSolver::new(SpringMass, LinearMode::Exact));
    dense.solve(10.0).unwrap();
    own.solve(10.0).unwrap();
    let err = (own.y()[0] - 10f64.cos()).abs();
    assert!(err < 1e-7, "x(10) error {err:e}");
    assert!(
        (own.y()[2] + own.y()[0]).abs() < 1e-12,
        "algebraic equation violated"
    );
    for (a, b) in own.y().iter().zip(dense.y()) {
        assert!((a - b).abs() < 1e-7, "{:?} vs {:?}", own.y(), dense.y());
    }
    assert_own_solver_statistics(&own);
}

#[test]
fn own_linear_solver_works_with_roots_and_reinit() {
    let mut ida = oscillator_with(WithLinearSolver::new(Oscillator::new(), LinearMode::Exact));
    let t = root_time(ida.solve(10.0).unwrap());
    assert!((t - PI / 2.0).abs() < 1e-8, "root at {t}");
    assert_own_solver_statistics(&ida);

    // New state x = 2 cos(t - 1): counters restart, and IDA sets up a new
    // matrix on the first step from the new initial point.
    ida.reinit(1.0, &[2.0, 0.0], &[0.0, -2.0]).unwrap();
    let s = ida.statistics();
    assert_eq!((s.linear_setups, s.linear_solves), (0, 0), "{s:?}");
    let setups_before = ida.problem().setup_points.len();
    // The root x = 2 cos(t - 1) = 0 at 1 + π/2, then the end.
    let t = root_time(ida.solve(1.0 + PI).unwrap());
    assert!((t - 1.0 - PI / 2.0).abs() < 1e-8, "root at {t}");
    assert_eq!(
        ida.solve(1.0 + PI).unwrap(),
        StepOutcome::Reached { t: 1.0 + PI }
    );
    assert!((ida.y()[0] + 2.0).abs() < 1e-7, "x = {}", ida.y()[0]);
    let (t_first, _) = ida.problem().setup_points[setups_before];
    assert!(
        t_first > 1.0 && t_first < 1.1,
        "first setup after reinit at {t_first}"
    );
    let s = ida.statistics();
    assert!(
        s.linear_setups > 0 && s.linear_solves == s.newton_iterations,
        "{s:?}"
    );
    assert_eq!(
        s.linear_setups as usize,
        ida.problem().setup_points.len() - setups_before
    );
}

#[test]
fn ida_decides_when_the_problem_factors() {
    // IDA asks the problem's solver for a new matrix exactly where it
    // evaluates the Jacobian of its dense solver: same points (t, c_j), at
    // least until round-off in the two LU factorizations makes the runs drift.
    let mut analytic = robertson(WithJacobian::new(Robertson, JacobianMode::Exact));
    let mut own = robertson(WithLinearSolver::new(Robertson, LinearMode::Exact));
    analytic.solve(40.0).unwrap();
    own.solve(40.0).unwrap();
    let (dense_points, own_points) = (&analytic.problem().points, &own.problem().setup_points);
    let same = dense_points
        .iter()
        .zip(own_points)
        .take_while(|((t1, c1), (t2, c2))| {
            ((t1 - t2) / t1).abs() < 1e-9 && ((c1 - c2) / c1).abs() < 1e-9
        })
        .count();
    assert!(
        same >= own_points.len().min(10),
        "only the first {same} setups coincide: own {own_points:?} vs dense {dense_points:?}"
    );
    assert!(
        own_points.len().abs_diff(dense_points.len()) * 10 <= dense_points.len(),
        "{} setups vs {} Jacobians",
        own_points.len(),
        dense_points.len()
    );
    // IDA reuses factorizations across steps (modified Newton); the solver
    // scales the corrections for the changed c_j.
    assert_own_solver_statistics(&own);
    let s = own.statistics();
    assert!(s.linear_setups * 4 < s.steps, "{s:?}");
}

#[test]
fn recoverable_solve_with_an_old_matrix_is_retried_with_a_fresh_one() {
    // A solve with a reused factorization fails: IDA's Newton solver sets up
    // a new matrix and retries the same step (same t), without a step failure.
    let mut ida = robertson(WithLinearSolver::new(
        Robertson,
        LinearMode::RecoverableStaleSolveOnce,
    ));
    ida.solve(40.0).unwrap();
    let p = ida.problem();
    let (t_failed, setups_before) = p.stale_failure.expect("no stale solve after t = 0.5");
    let (t_next, _) = p.setup_points[setups_before as usize];
    assert_eq!(
        t_next, t_failed,
        "the step was not retried with a fresh matrix"
    );
    assert!(ida.statistics().newton_failures >= 1);
    assert!(
        (ida.y()[0] - 0.7158270687).abs() < 1e-4,
        "y = {:?}",
        ida.y()
    );
    assert_own_solver_statistics(&ida);
}

#[test]
fn wrong_factorization_breaks_newton_convergence() {
    let mut right = robertson(WithLinearSolver::new(Robertson, LinearMode::Exact));
    right.solve(40.0).unwrap();
    let s_right = right.statistics();

    let mut wrong = robertson(WithLinearSolver::new(Robertson, LinearMode::Scaled(10.0)));
    let outcome = wrong.solve(40.0);
    let s = wrong.statistics();
    assert!(wrong.problem().setups > 0, "the wrong matrix was not used");
    // 10 J makes every Newton correction 10 times too small: the iteration
    // contracts by 0.9 at best, at IDA's rate limit, so it fails or crawls.
    let failed = matches!(outcome, Err(IdaError::ConvergenceFailures { .. }));
    assert!(
        failed || s.newton_failures > 10 * (s_right.newton_failures + 1),
        "wrong {s:?} vs right {s_right:?} ({outcome:?})"
    );
    assert!(
        s.newton_failures > s_right.newton_failures + 5,
        "Newton failures: wrong {} vs right {} ({outcome:?})",
        s.newton_failures,
        s_right.newton_failures
    );
}

#[test]
fn panicking_linear_solve_becomes_an_error() {
    let mut ida = robertson(WithLinearSolver::new(
        Robertson,
        LinearMode::PanicInSolveAt(20),
    ));
    match ida.solve(40.0) {
        Err(IdaError::CallbackPanicked { t, message }) => {
            assert_eq!(ida.problem().solves, 20, "called again after the panic");
            assert!(t > 0.0 && t >= ida.problem().last_t, "t = {t}");
            assert!(
                message.contains("triangular solve exploded at solve 20"),
                "message: {message}"
            );
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
    // Still usable afterwards.
    ida.problem_mut().mode = LinearMode::Exact;
    ida.reinit(0.0, &[1.0, 0.0, 0.0], &[-0.04, 0.04, 0.0])
        .unwrap();
    ida.solve(40.0).unwrap();
    assert!(
        (ida.y()[0] - 0.7158270687).abs() < 1e-4,
        "y = {:?}",
        ida.y()
    );
    drop(ida);
}

#[test]
fn fatal_linear_solver_errors_carry_their_message() {
    let mut ida = robertson(WithLinearSolver::new(
        Robertson,
        LinearMode::FatalInSetupAt(3),
    ));
    match ida.solve(40.0) {
        Err(IdaError::LinearSolverFailed {
            t,
            operation,
            message,
        }) => {
            assert_eq!(ida.problem().setups, 3);
            assert_eq!(t, ida.problem().last_t);
            assert!(t > 0.0, "t = {t}");
            assert_eq!(operation, "setup_linear");
            assert!(
                message.contains("structurally singular"),
                "message: {message}"
            );
        }
        other => panic!("expected LinearSolverFailed, got {other:?}"),
    }
    drop(ida);

    let mut ida = robertson(WithLinearSolver::new(
        Robertson,
        LinearMode::FatalInSolveAt(7),
    ));
    match ida.solve(40.0) {
        Err(err @ IdaError::LinearSolverFailed { .. }) => {
            let IdaError::LinearSolverFailed {
                operation,
                ref message,
                ..
            } = err
            else {
                unreachable!()
            };
            assert_eq!(ida.problem().solves, 7);
            assert_eq!(operation, "solve_linear");
            assert_eq!(message, "factor lost");
            let text = err.to_string();
            assert!(
                text.contains("solve_linear") && text.contains("factor lost"),
                "{text}"
            );
        }
        other => panic!("expected LinearSolverFailed, got {other:?}"),
    }
}

#[test]
fn recoverable_linear_solver_errors_are_retried() {
    // Robertson refactors often after t = 0.5 (the linear oscillator hardly
    // ever does, its c_j settles).
    for mode in [
        LinearMode::RecoverableSetupTimes(3),
        LinearMode::RecoverableSolveTimes(3),
    ] {
        let mut ida = robertson(WithLinearSolver::new(Robertson, mode));
        assert_eq!(
            ida.solve(40.0).unwrap(),
            StepOutcome::Reached { t: 40.0 },
            "{mode:?}"
        );
        let p = ida.problem();
        assert!(
            matches!(
                p.mode,
                LinearMode::RecoverableSetupTimes(0) | LinearMode::RecoverableSolveTimes(0)
            ),
            "{mode:?} -> {:?}",
            p.mode
        );
        assert!(
            (ida.y()[0] - 0.7158270687).abs() < 1e-4,
            "{mode:?}: y = {:?}",
            ida.y()
        );
        assert!(ida.statistics().newton_failures >= 3, "{mode:?}");
        assert_eq!(p.unprepared_solves, 0);
    }
}

/// A shaft angle `θ' = ω (1 + 0.5 sin 10t)`, `ω` = 100 rad/s: `θ` grows to about 100 rad in
/// 1 s, and its exact value is `ω (t + (1 − cos 10t)/20)`.
struct TurningShaft;

impl DaeProblem for TurningShaft {
    fn len(&self) -> usize {
        1
    }

    fn residual(
        &mut self,
        t: f64,
        _y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        r[0] = yp[0] - 100.0 * (1.0 + 0.5 * (10.0 * t).sin());
        Ok(())
    }
}

fn shaft_angle_error(cap: Vec<f64>) -> f64 {
    let options = IdaOptions {
        rtol: 1e-6,
        atol: vec![1e-6],
        magnitude_cap: cap,
        ..IdaOptions::default()
    };
    let mut ida = Ida::new(TurningShaft, 0.0, &[0.0], &[100.0], &[true], &options).unwrap();
    ida.solve(1.0).unwrap();
    let exact = 100.0 * (1.0 + (1.0 - 10f64.cos()) / 20.0);
    (ida.y()[0] - exact).abs()
}

#[test]
fn a_magnitude_cap_keeps_the_error_of_a_growing_angle_from_growing_with_it() {
    // Without a cap the angle's tolerance is 1e-6 (1 + |θ|): 100 times looser at the end
    // than at the start. With the cap at π it stays at 1e-6 (1 + π). Measured: 1.7e-4 rad
    // uncapped, 4.1e-5 rad capped.
    let plain = shaft_angle_error(Vec::new());
    let capped = shaft_angle_error(vec![PI]);
    println!("angle error at 1 s: {plain:e} rad uncapped, {capped:e} rad capped");
    assert!(
        capped * 3.0 < plain,
        "capped {capped:e}, uncapped {plain:e}"
    );
    // A cap that never binds leaves the run as it was.
    assert_eq!(shaft_angle_error(vec![f64::INFINITY]), plain);
}

#[test]
fn a_magnitude_cap_of_the_wrong_length_is_refused() {
    let options = IdaOptions {
        magnitude_cap: vec![PI, PI],
        ..IdaOptions::default()
    };
    assert!(matches!(
        Ida::new(TurningShaft, 0.0, &[0.0], &[100.0], &[true], &options),
        Err(IdaError::DimensionMismatch {
            expected: 1,
            found: 2
        })
    ));
}

/// The Newton convergence test's rule, on a scripted iteration: a setup, a step whose
/// iteration converges fast with the new matrix (rate 1e-3), then a step with that matrix,
/// now old, whose first correction is 10 tolerances. IDA's own test (floor 0) accepts it
/// on the rate carried from the fast step; the default floor does not, and asks for a
/// second correction. A new matrix resets the carried rate as IDA does (`s` = 20).
#[test]
fn an_old_matrix_does_not_inherit_a_fast_rate() {
    use super::callbacks::NewtonTest;
    const SUCCESS: i32 = sundials_sys::SUN_SUCCESS;
    const CONTINUE: i32 = sundials_sys::SUN_NLS_CONTINUE;
    const DIVERGED: i32 = sundials_sys::SUN_NLS_CONV_RECVR;
    let tol = 0.33;
    for (floor, old_first) in [(0.0, SUCCESS), (NEWTON_RATE_FLOOR, CONTINUE)] {
        let mut test = NewtonTest::new(floor);
        // Step 1, matrix formed for it (1 setup): 5, then 5e-3 (rate 1e-3): converged.
        assert_eq!(
            test.check(0, 5.0, 1e4, 1, tol),
            CONTINUE,
            "s = 20 after a setup"
        );
        assert_eq!(test.check(1, 5e-3, 1e4, 1, tol), SUCCESS);
        // Step 2, same c_j, same matrix: a first correction of 10.
        assert_eq!(test.check(0, 10.0, 1e4, 1, tol), old_first, "floor {floor}");
        // Step 3 after a new matrix: 20 again, whatever the floor.
        assert_eq!(test.check(0, 0.1, 1e4, 2, tol), CONTINUE);
        assert_eq!(test.check(0, 0.01, 1e4, 3, tol), SUCCESS, "0.2 ≤ 0.33");
        // A changed c_j without a setup: IDA's 100.
        assert_eq!(test.check(0, 0.01, 2e4, 3, tol), CONTINUE, "1.0 > 0.33");
        // Divergence: rate above 0.9.
        assert_eq!(test.check(1, 0.0095, 2e4, 3, tol), DIVERGED);
    }
}

#[test]
fn a_negative_newton_rate_floor_is_refused() {
    let options = IdaOptions {
        newton_rate_floor: Some(-0.1),
        ..IdaOptions::default()
    };
    assert!(matches!(
        Ida::new(TurningShaft, 0.0, &[0.0], &[100.0], &[true], &options),
        Err(IdaError::IllegalInput { .. })
    ));
}

/// A pendulum whirling over the top, `θ'' = −k sin θ` (k = 1e4 s⁻², θ' = 300 rad/s at the
/// start, 224 rad/s at the top): the Newton matrix's `∂(k sin θ)/∂θ = k cos θ` turns with
/// the pendulum. (Against `c_j² ≈ 1e7` it is a small part of the matrix, so an old matrix
/// still converges fast and the rate IDA carries is small and true; the default floor
/// overrides it, which is what the comparison below needs.)
struct WhirlingPendulum;

impl DaeProblem for WhirlingPendulum {
    fn len(&self) -> usize {
        2
    }

    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        r[0] = yp[0] - y[1];
        r[1] = yp[1] + 1e4 * y[0].sin();
        Ok(())
    }
}

/// The whirling pendulum run for 2 s (about 83 turns) at rtol 1e-6 with IDA's own
/// convergence test in place, or ours at floor `floor`.
fn whirl_tested(floor: Option<f64>) -> Ida<WhirlingPendulum> {
    let options = IdaOptions {
        rtol: 1e-6,
        atol: vec![1e-6; 2],
        newton_rate_floor: floor,
        ..IdaOptions::default()
    };
    let mut ida = Ida::new(
        WhirlingPendulum,
        0.0,
        &[0.0, 300.0],
        &[300.0, 0.0],
        &[true, true],
        &options,
    )
    .unwrap();
    ida.solve(2.0).unwrap();
    ida
}

/// Our convergence test at floor 0 is IDA's own, to the digit: the same steps, iterations,
/// failures and solution (dense path). The whirling pendulum goes through IDA's
/// carried-rate acceptance: at the default floor its run differs (measured: IDA's test
/// 3 852 steps and 86 matrices, the default floor 3 843 and 74), so the comparison is not
/// idle. (Robertson's run does not differ.)
#[test]
fn a_zero_rate_floor_is_idas_own_test() {
    let (ida, ours, floored) = (
        whirl_tested(None),
        whirl_tested(Some(0.0)),
        whirl_tested(Some(NEWTON_RATE_FLOOR)),
    );
    println!(
        "IDA's test: {:?}\nthe default floor: {:?}",
        ida.statistics(),
        floored.statistics()
    );
    assert_eq!(
        format!("{:?}", ida.statistics()),
        format!("{:?}", ours.statistics())
    );
    assert_eq!(ida.y(), ours.y());
    assert_ne!(
        format!("{:?}", ida.statistics()),
        format!("{:?}", floored.statistics())
    );
}

/// The harmonic oscillator of [`Oscillator`] with a fixed tolerance floor on both
/// components (the problem's own estimate stands in for [`crate::round_off`]), which may
/// panic when read; [`DaeProblem::forget_tolerance_floor`] drops it.
struct FlooredOscillator {
    floor: Vec<f64>,
    panic_on_read: bool,
    panic_on_note: bool,
    forgotten: usize,
}

impl DaeProblem for FlooredOscillator {
    fn len(&self) -> usize {
        2
    }

    fn residual(
        &mut self,
        _t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        harmonic(y, yp, r);
        Ok(())
    }

    fn tolerance_floor(&self) -> Option<&[f64]> {
        if self.panic_on_read {
            panic!("floor estimate exploded");
        }
        (!self.floor.is_empty()).then_some(self.floor.as_slice())
    }

    fn has_tolerance_floor(&self) -> bool {
        true
    }

    fn forget_tolerance_floor(&mut self) {
        self.floor.clear();
        self.forgotten += 1;
    }

    fn note_tolerance_floor_ratio(&mut self, _ratio: f64) {
        if self.panic_on_note {
            panic!("floor ratio exploded");
        }
    }
}

fn floored_oscillator(floor: f64, panic_on_read: bool) -> Ida<FlooredOscillator> {
    from_cosine(FlooredOscillator {
        floor: vec![floor; 2],
        panic_on_read,
        panic_on_note: false,
        forgotten: 0,
    })
}

#[test]
fn a_panicking_tolerance_floor_becomes_an_error() {
    let mut noting = floored_oscillator(1e-12, false);
    noting.problem_mut().panic_on_note = true;
    match noting.solve(1.0) {
        Err(IdaError::CallbackPanicked { message, .. }) => {
            assert!(
                message.contains("floor ratio exploded"),
                "message: {message}"
            );
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
    let mut ida = floored_oscillator(1e-12, true);
    match ida.solve(1.0) {
        Err(IdaError::CallbackPanicked { message, .. }) => {
            assert!(
                message.contains("floor estimate exploded"),
                "message: {message}"
            );
        }
        other => panic!("expected CallbackPanicked, got {other:?}"),
    }
}

#[test]
fn reinit_forgets_the_tolerance_floor() {
    // A floor of 1e-3 on both components: IDA's error test then allows errors of that
    // size, far above the tolerances (1e-10 relative, 1e-12 absolute).
    let mut ida = floored_oscillator(1e-3, false);
    ida.solve(PI).unwrap();
    let floored = (ida.y()[0] + 1.0).abs();
    assert!(
        floored > 1e-7,
        "with the floor, x(π) off by only {floored:.1e}"
    );
    // From x = 2 cos(t − π) at t = π: without the floor, to the tolerances.
    ida.reinit(PI, &[2.0, 0.0], &[0.0, -2.0]).unwrap();
    assert_eq!(ida.problem().forgotten, 1);
    assert!(ida.problem().tolerance_floor().is_none());
    ida.solve(2.0 * PI).unwrap();
    let error = (ida.y()[0] + 2.0).abs();
    assert!(error < 1e-7, "after reinit, x(2π) off by {error:.1e}");
}
