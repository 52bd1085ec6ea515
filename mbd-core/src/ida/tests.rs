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
