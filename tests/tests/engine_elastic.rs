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
        let sim = Simulation::new(&model, &SimulationOptions::default()).unwrap();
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
