//! The dense path (SUNDIALS' dense LU with IDA's difference-quotient Jacobian) is the reference
//! for the sparse one (the analytic element-by-element matrix, the refactorizing LU and the
//! Newton watch): on every example model both must give the same trajectory within the
//! integration tolerance.
//!
//! Both runs use rtol 1e-10. They differ in the iteration matrix, and so in where each Newton
//! iteration stops and in their step sequences, and each carries its own global error: at
//! rtol 1e-8 that dominates their difference (on the elastic crank train, against rtol
//! 1e-11: 1.6e-4 m/s sparse, 4.3e-4 m/s dense, at 16 m/s), at 1e-10 it is 6e-6 m/s (dense),
//! 4e-7 of the speed. The bounds: every body's position and body axes (times L, the model's
//! length scale) within `1e-6 L`; its velocity and angular velocity (times L) within `3e-6`
//! of the largest of these speeds in the run (at least `sqrt(g L)`), twice that global error
//! with margin. Measured (printed): positions up to 7.3e-8, velocities up to 4.7e-7 (the
//! clutch-whoop model; the elastic models' stiff elements ring at kilohertz). A sparse path
//! that solved a different DAE, or scaled its corrections wrongly, would be off by far more.

use engine_models::crank_train::CrankTrain;
use engine_models::engine::{Combustion, Crankshaft, EngineSpec};
use engine_models::runs::whirl::build_engine;
use examples::chain::{ChainJoint, pendulum_chain};
use examples::slider_crank::{Drive, SliderCrank};
use mbd_core::math::Vec3;
use mbd_core::simulation::LinearSolver;
use mbd_core::{Model, ModelBuilder, Simulation, SimulationOptions};
use std::f64::consts::PI;

/// Every body's position, orientation, velocity and angular velocity at `samples` equally
/// spaced times up to `t_end`.
fn trajectory(
    model: &Model,
    linear_solver: LinearSolver,
    t_end: f64,
    samples: usize,
    angular: bool,
) -> Vec<f64> {
    let options = SimulationOptions {
        rtol: 1e-10,
        linear_solver,
        ..Default::default()
    };
    let mut sim = Simulation::new(model, &options).unwrap();
    let mut out = Vec::new();
    for k in 1..=samples {
        sim.advance_to(t_end * k as f64 / samples as f64).unwrap();
        for b in 0..model.bodies().len() {
            let s = sim.body(mbd_core::BodyId(b));
            // Position-like (m): the centre and two body axes scaled by L; velocity-like
            // (m/s): the centre's velocity and the angular velocity times L.
            let (a, l) = (s.orientation.matrix(), model.length_scale());
            out.extend(s.position.iter());
            out.extend((a.column(0) * l).iter());
            out.extend((a.column(1) * l).iter());
            out.extend(s.velocity.iter());
            let w = if angular {
                s.angular_velocity
            } else {
                Vec3::zeros()
            };
            out.extend((w * l).iter());
        }
    }
    out
}

/// Largest position and velocity differences between the dense and the sparse run, relative
/// to the model's length scale and to the run's largest speed (at least `sqrt(g L)`, the speed
/// gained falling `L`, for a model near rest).
fn compare(name: &str, model: &Model, t_end: f64) {
    compare_sampled(name, model, t_end, 5, true);
}

/// [`compare`] at `samples` equally spaced times; without the angular velocities unless
/// `angular`.
fn compare_sampled(name: &str, model: &Model, t_end: f64, samples: usize, angular: bool) {
    let dense = trajectory(model, LinearSolver::Dense, t_end, samples, angular);
    let sparse = trajectory(model, LinearSolver::Sparse, t_end, samples, angular);
    let length = model.length_scale();
    let speed = dense
        .chunks(3)
        .enumerate()
        .filter(|(k, _)| k % 5 >= 3)
        .map(|(_, v)| v)
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold((model.gravity().norm() * length).sqrt().max(1e-3), f64::max);
    let (mut dp, mut dv): (f64, f64) = (0.0, 0.0);
    for (k, (a, b)) in dense.chunks(3).zip(sparse.chunks(3)).enumerate() {
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        if k % 5 < 3 {
            dp = dp.max(d / length);
        } else {
            dv = dv.max(d / speed);
        }
    }
    println!(
        "{name}: positions {dp:.1e} of L = {length:.3} m, velocities {dv:.1e} of {speed:.2} m/s"
    );
    assert!(dp < 1e-6 && dv < 3e-6, "{name}: {dp:e} {dv:e}");
}

#[test]
fn slider_crank_dense_and_sparse_agree() {
    let (model, _) = SliderCrank::default().build(Drive::Free).unwrap();
    compare("slider-crank", &model, 0.05);
    let (model, _) = SliderCrank::default().build(Drive::ConstantSpeed).unwrap();
    compare("driven slider-crank", &model, 0.05);
}

#[test]
fn pendulum_chain_dense_and_sparse_agree() {
    compare(
        "revolute chain of 5",
        &pendulum_chain(5, ChainJoint::Revolute).unwrap(),
        0.2,
    );
    // Without the angular velocities: a spherically jointed link may spin about its own axis
    // (inertia 1.7e-6 kg m², no load about it), a rate that stays at round-off level (1e-5
    // rad/s on the first link) and differs between the paths by that much; with it the
    // velocities differ by 1.6e-6 of the speed scale, without it by 1.2e-8.
    compare_sampled(
        "spherical chain of 5",
        &pendulum_chain(5, ChainJoint::Spherical).unwrap(),
        0.1,
        5,
        false,
    );
}

#[test]
fn crank_trains_dense_and_sparse_agree() {
    let mut mb = ModelBuilder::new();
    CrankTrain::add_benchmark_rigid(&mut mb).unwrap();
    compare("rigid crank train", &mb.build().unwrap(), 0.01);
    let mut mb = ModelBuilder::new();
    CrankTrain::add_benchmark_elastic(&mut mb).unwrap();
    compare("elastic crank train", &mb.build().unwrap(), 0.005);
}

/// The seed engine (elastic crankpins on beams, elastic main bearings, cam gear, gas forces,
/// friction) fired from 3660 rpm.
#[test]
fn seed_engine_dense_and_sparse_agree() {
    let mut spec = EngineSpec::seed();
    spec.ignition_time = 0.0;
    spec.starter = None;
    let combustion = Combustion::seed(spec.n_cylinders()).unwrap();
    let (model, _) = build_engine(
        &spec,
        Crankshaft::Elastic,
        &combustion,
        3660.0 * PI / 30.0,
        |_, _| Ok(()),
    )
    .unwrap();
    compare("seed engine", &model, 0.003);
}

/// The seed engine with the clutch release system on its flywheel (the clutch-whoop model),
/// pedal at rest.
#[test]
fn clutch_whoop_model_dense_and_sparse_agree() {
    let case = engine_models::runs::whoop::WhoopCase {
        rpm: 3660.0,
        fix: false,
        cycles: 4,
    };
    let whoop = engine_models::runs::whoop::build_whoop(
        &EngineSpec::seed(),
        &engine_models::clutch::ClutchSpec::seed_default(),
        case,
    )
    .unwrap();
    compare("clutch-whoop model", &whoop.model, 0.002);
}

/// The example model files (`examples/models/*.ron`), each over its first 0.1 s, sampled every
/// 5 ms (the damped cantilever has settled to a hundredth of its first swing by 0.02 s).
#[test]
fn example_model_files_dense_and_sparse_agree() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "{files:?}");
    for file in files {
        let loaded = mbd_model::load_file(&file, &mbd_model::Registry::new()).unwrap();
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        compare_sampled(&name, &loaded.model, 0.1f64.min(loaded.end_time), 20, true);
    }
}
