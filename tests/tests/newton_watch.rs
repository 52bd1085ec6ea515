//! The Newton watch of the sparse path (`IdaOptions::watch_newton`): in a crank train the
//! iteration matrix goes stale within a few steps as the shaft turns, and IDA's modified
//! Newton iteration fails with it; IDA then forms a new matrix and restarts the step's
//! iteration from the predictor. The watch stops such an iteration as soon as it is on
//! course to fail, so the restart comes earlier and nothing else changes.

use engine_models::crank_train::CrankTrain;
use mbd_core::{ModelBuilder, Simulation, SimulationOptions};

/// Crank speeds (rad/s) every 1 ms over 40 ms of the rigid benchmark crank train, fired, at
/// relative tolerance `rtol`, and the run's statistics.
fn run(watch_newton: bool, rtol: f64) -> (Vec<f64>, mbd_core::ida::Statistics) {
    let mut mb = ModelBuilder::new();
    let parts = CrankTrain::add_benchmark_rigid(&mut mb).unwrap();
    let model = mb.build().unwrap();
    let options = SimulationOptions {
        rtol,
        watch_newton,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).unwrap();
    let mut speeds = Vec::new();
    for k in 1..=40 {
        sim.advance_to(1e-3 * k as f64).unwrap();
        speeds.push(sim.body(parts.shaft[0]).angular_velocity.x);
    }
    (speeds, sim.statistics())
}

#[test]
fn the_newton_watch_saves_iterations_and_changes_nothing_else() {
    let (reference, _) = run(true, 1e-10);
    let (plain, s0) = run(false, 1e-6);
    let (watched, s1) = run(true, 1e-6);
    let error = |speeds: &[f64]| {
        speeds
            .iter()
            .zip(&reference)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max)
    };
    println!(
        "without the watch: {} steps, {} iterations, {} failures, error {:e}; with: {} steps, {} iterations, {} failures ({} early restarts), error {:e}",
        s0.steps,
        s0.newton_iterations,
        s0.newton_failures,
        error(&plain),
        s1.steps,
        s1.newton_iterations,
        s1.newton_failures,
        s1.newton_early_restarts,
        error(&watched)
    );
    assert_eq!(s0.newton_early_restarts, 0);
    assert!(s1.newton_early_restarts > 0, "{s1:?}");
    // A restart begins again from the step's predictor with a new matrix, whenever it
    // comes: the same steps and the same solution (to round-off).
    assert_eq!(
        (s1.steps, s1.newton_failures),
        (s0.steps, s0.newton_failures)
    );
    let differ = plain
        .iter()
        .zip(&watched)
        .map(|(a, b)| ((a - b) / a).abs())
        .fold(0.0, f64::max);
    assert!(differ < 1e-12, "speeds differ by {differ:e} (relative)");
    // Measured: 485 iterations without the watch, 450 with it (28 restarts in 167 steps).
    // (With IDA's own convergence test, which accepted many unconverged first corrections
    // and so needed more steps: 531 and 423, 57 restarts in 221 steps.)
    assert!(
        s1.newton_iterations * 20 <= s0.newton_iterations * 19,
        "{} iterations with the watch, {} without",
        s1.newton_iterations,
        s0.newton_iterations
    );
    // And the run meets the benchmark's crank-speed accuracy target (measured 6.0e-5 against
    // rtol 1e-10).
    assert!(error(&watched) < 1e-3);
}
