//! Rung 2: the elastic four-cylinder crank train of `shared/BENCHMARKS.md` (nine rigid shaft
//! segments joined by six-component linear elastic elements, every journal in its own main
//! bearing) against the peer code's eigenfrequencies at rest.

use engine_models::crank_train::{CrankTrain, ShaftElasticity};
use engine_models::gas::GaussianPressure;
use mbd_core::linear::modes;
use mbd_core::{ModelBuilder, Simulation, SimulationOptions};
use std::sync::Arc;

/// First torsional natural frequency at rest 233.8 Hz, then 630.4 and 689.6 Hz (peer, to the
/// 0.1 Hz it reports); with 1e6 N m/rad elements the first mode moves to 738 Hz.
#[test]
fn elastic_crank_train_frequencies_at_rest() {
    for (rotational, expected) in [(1e5, &[233.8, 630.4, 689.6][..]), (1e6, &[738.0][..])] {
        let mut ct = CrankTrain::benchmark_four_cylinder();
        ct.initial_speed = 0.0;
        let quiet = GaussianPressure {
            base: 0.0,
            peak: 0.0,
            peak_angle: 0.0,
            width: 1.0,
        };
        let mut mb = ModelBuilder::new();
        let journals: Vec<f64> = (0..5).map(|k| 0.09 * k as f64).collect();
        let elasticity = ShaftElasticity {
            rotational: mbd_core::math::Vec3::repeat(rotational),
            ..ShaftElasticity::benchmark()
        };
        ct.add_elastic(&mut mb, Arc::new(quiet), &journals, &elasticity)
            .unwrap();
        let model = mb.build().unwrap();
        let mut sim = Simulation::new(&model, &SimulationOptions::default()).unwrap();
        let result = modes(&model, &sim.operating_point()).unwrap();
        // Skip the rigid rotation (and its viscous-load companion, below 1 Hz).
        let elastic: Vec<f64> = result
            .modes
            .iter()
            .map(|m| m.frequency_hz)
            .filter(|f| *f > 1.0)
            .collect();
        println!(
            "k = {rotational:e} N m/rad: {} freedoms, first modes {:?} Hz",
            result.dof,
            &elastic[..4]
        );
        for (f, e) in elastic.iter().zip(expected) {
            // The peer's figures have four significant digits: 0.05 % (0.5 % for the 738).
            let tol = if *e == 738.0 { 5e-3 } else { 5e-4 };
            assert!((f / e - 1.0).abs() < tol, "{f} Hz vs {e} Hz");
        }
    }
}

/// 0.5 s of the elastic engine from firing TDC at 3600 rpm: the flywheel's order-2 speed
/// fluctuation is the peer's 76 rpm within 5 % (measured 73.8, converged in rtol and BDF
/// order); unlike the rigid shaft (half orders below 1 rpm) the elastic shaft carries strong
/// half orders (seed 002, eqs 3-5: torsion-deflection keeps the half orders), and the twist
/// between the front journal and the flywheel stays within the peer's ±0.065 rad (with 20 %
/// margin for the resonant response, which is sensitive to the mean speed).
#[test]
fn elastic_crank_train_speed_orders_and_twist() {
    use engine_models::orders::order_spectrum;
    use mbd_core::math::Vec3;
    use std::f64::consts::PI;
    let mut mb = ModelBuilder::new();
    let parts = CrankTrain::add_benchmark_elastic(&mut mb).unwrap();
    let model = mb.build().unwrap();
    // BDF order 2 (A-stable): the elastic elements put lightly damped modes far above the
    // orders of interest (DESIGN.md §6).
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-6,
            max_order: Some(2),
            ..Default::default()
        },
    )
    .unwrap();
    let (fly, front) = (*parts.shaft.last().unwrap(), parts.shaft[0]);
    let angle = |sim: &Simulation, b| {
        let x = sim.body(b).orientation * Vec3::x();
        (-x.y).atan2(x.z)
    };
    let (mut a_fly, mut speed, mut twist_max) = (vec![], vec![], 0.0f64);
    let (mut u_fly, mut u_front) = (
        engine_models::runs::unwrap::AngleUnwrap::default(),
        engine_models::runs::unwrap::AngleUnwrap::default(),
    );
    for k in 0..=5000 {
        sim.advance_to(k as f64 * 1e-4).unwrap();
        let af = u_fly.update(angle(&sim, fly));
        let a1 = u_front.update(angle(&sim, front));
        a_fly.push(af);
        speed.push(sim.body(fly).angular_velocity.x * 30.0 / PI);
        if k > 1000 {
            twist_max = twist_max.max((a1 - af).abs());
        }
    }
    let s = order_spectrum(&a_fly, &speed, 4.0 * PI, 10, 8.0).unwrap();
    let o = |x: f64| s.amplitude_at(x).unwrap();
    println!(
        "elastic: flywheel mean {:.1} rpm, orders 2 {:.1} (76), 3.5 {:.1} (55), 4 {:.1} (22); max twist {twist_max:.4} rad (0.065)",
        s.mean,
        o(2.0),
        o(3.5),
        o(4.0)
    );
    assert!((o(2.0) / 76.0 - 1.0).abs() < 0.05, "order 2: {}", o(2.0));
    assert!(
        o(3.5) > 10.0 && o(2.5) > 1.0,
        "half orders: 2.5 {} 3.5 {}",
        o(2.5),
        o(3.5)
    );
    assert!(twist_max < 1.2 * 0.065, "twist {twist_max}");
}
