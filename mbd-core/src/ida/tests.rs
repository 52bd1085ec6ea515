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
        r[0] = yp[0] - y[1];
        r[1] = yp[1] + y[0];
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

fn oscillator(problem: Oscillator) -> Ida<Oscillator> {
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
