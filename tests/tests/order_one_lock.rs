//! IDA's order-1 lock (`Simulation::order_one_restarts`): with IDA's own Newton convergence
//! test (`newton_rate_floor` 0) the seed engine run up from rest at rtol 3e-6 locks at
//! t ≈ 0.13 s, and the escape (a step cap, then a restart if the order stays at 1) lets it
//! run on at normal step sizes. With the default test (`NEWTON_RATE_FLOOR`), which does not
//! accept unconverged first corrections, the run does not lock at all.

use engine_models::bearing::SupportSpec;
use engine_models::engine::{Combustion, Crankshaft, GovernorSpec, LoadSpec};
use engine_models::runs::whirl::{build_engine, engine_spec};
use mbd_core::{Simulation, SimulationOptions};

/// Steps, escapes (step caps and restarts) and the crank speed (rad/s) of the run-up to
/// `t_end`, outputs every 50 µs as `flywheel-whirl` writes them.
fn run_up(escape: bool, floor: f64, rtol: f64, t_end: f64) -> (u64, (usize, usize), f64) {
    // The operating point these figures were measured at, before the seed's full-trace
    // operating point and hydrodynamic bearings became the default: a droop governor from 3500 rpm and an 8.5 N m
    // water-brake load at 3660 rpm. The lock is a property of that trajectory (with the
    // calibrated 32.6 N m load the run-up no longer locks at rtol 3e-6); the test is about
    // the escape, so it keeps the model that locks.
    let mut spec = engine_spec(None).unwrap();
    spec.governor = Some(GovernorSpec {
        full_fuel_rpm: 3500.0,
        no_fuel_rpm: 3800.0,
    });
    spec.load = LoadSpec {
        torque: 8.5,
        speed_rpm: 3660.0,
        exponent: 2.0,
    };
    // And the linear main-bearing supports of then: with the hydrodynamic films (the default
    // now) the run-up also locks with the default Newton test (measured at rtol 3e-6: 19 258
    // steps without the escape, 11 786 with it after 35 caps and 10 restarts).
    spec.bearings.support = SupportSpec::Linear {
        radial_stiffness: 5.0e8,
        radial_damping: 3.0e4,
    };
    // And the rigid webs of then (with the web beams of the default the trajectory differs
    // and the run at rtol 3e-6 no longer locks: 16 084 steps without the escape, 14 522 with
    // it).
    spec.shaft.web_width = None;
    let combustion = Combustion::seed(spec.n_cylinders()).unwrap();
    let (model, parts) =
        build_engine(&spec, Crankshaft::Elastic, &combustion, 0.0, |_, _| Ok(())).unwrap();
    let options = SimulationOptions {
        rtol,
        escape_order_one_lock: escape,
        newton_rate_floor: floor,
        ..Default::default()
    };
    let mut sim = Simulation::new(&model, &options).unwrap();
    let dt = 5e-5;
    for k in 1..=(t_end / dt).round() as usize {
        sim.advance_to(k as f64 * dt).unwrap();
    }
    let speed = sim.body(parts.journals[0]).angular_velocity.norm();
    let escapes = (sim.order_one_caps(), sim.order_one_restarts());
    (sim.statistics().steps, escapes, speed)
}

/// To 0.2 s at rtol 3e-6, with IDA's own Newton test. Measured: without the escape, 9 379
/// steps, locked at order 1 from 0.13 s; with it, 2 step caps, no restart and 2 758 steps
/// (the bounds: half the locked run's steps, and more caps than restarts). The crank speed
/// with the escape is 4.1e-4 off a run at rtol 1e-7 (bound 1e-3; the locked run is 2.4e-3
/// off). At rtol 1e-6 the run does not lock and is never capped.
/// If a change elsewhere moves the lock away from this tolerance, the first assertion says
/// so: pick the tolerance anew (`flywheel-whirl --rtol R` shows the restarts).
#[test]
fn the_engine_run_up_escapes_the_order_one_lock() {
    let (locked_steps, none, locked_speed) = run_up(false, 0.0, 3e-6, 0.2);
    let (steps, (caps, restarts), speed) = run_up(true, 0.0, 3e-6, 0.2);
    println!(
        "without the escape {locked_steps} steps ({locked_speed:.3} rad/s); with it {steps} steps, {caps} step caps and {restarts} restarts ({speed:.3} rad/s)"
    );
    assert_eq!(none, (0, 0));
    assert!(
        locked_steps > 2 * steps,
        "the run did not lock: {locked_steps} against {steps} steps"
    );
    assert!(caps >= 1, "the lock was not capped");
    // At least one cap escaped without the restart behind it.
    assert!(caps > restarts, "{caps} caps, {restarts} restarts");
    let (_, normal_restarts, _) = run_up(true, 0.0, 1e-6, 0.2);
    assert_eq!(normal_restarts, (0, 0), "a run that does not lock escaped");
    let (_, _, reference) = run_up(true, 0.0, 1e-7, 0.2);
    println!("reference (rtol 1e-7) {reference:.3} rad/s");
    assert!(
        (speed - reference).abs() < 1e-3 * reference,
        "{speed} against {reference} rad/s"
    );
}

/// The same run-up with the default Newton test. Measured at rtol 3e-6: 1 856 steps, never
/// capped (the locked run above: 9 379 steps). Its crank speed at 0.2 s is 1.2e-3 off a run
/// at rtol 1e-8 (which both tests agree on to 1e-7); over rtol 2e-6 to 4e-6 that error ranges
/// from 8e-5 to 3e-3, so accuracy is asserted at the default rtol 1e-6 instead: 5.3e-5 off
/// (bound 2e-4; IDA's own test is 2.8e-4 off there). The reference here is the run at 1e-7,
/// 2.2e-5 off the one at 1e-8. So it was IDA's test, accepting unconverged first
/// corrections, that led this run into the lock (the lock is still met elsewhere, more
/// rarely: see `Simulation::order_one_restarts`).
#[test]
fn the_default_newton_test_does_not_lock() {
    let floor = mbd_core::ida::NEWTON_RATE_FLOOR;
    let (plain_steps, none, _) = run_up(false, floor, 3e-6, 0.2);
    let (steps, escapes, _) = run_up(true, floor, 3e-6, 0.2);
    let (_, _, speed) = run_up(true, floor, 1e-6, 0.2);
    let (_, _, reference) = run_up(true, floor, 1e-7, 0.2);
    println!(
        "default test at rtol 3e-6: {plain_steps} steps without the escape, {steps} with it ({escapes:?} caps and restarts); at 1e-6 {speed:.4} against {reference:.4} rad/s"
    );
    assert_eq!(none, (0, 0));
    assert_eq!(escapes, (0, 0), "the default test locked");
    assert_eq!(steps, plain_steps);
    assert!(
        (speed - reference).abs() < 2e-4 * reference,
        "{speed} against {reference} rad/s"
    );
}
