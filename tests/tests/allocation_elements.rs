//! No allocation in the iteration-matrix assembly with analytic force-element Jacobians
//! (`ForceElement::jacobian`: the bushings and gas forces of the elastic crank train, a beam), counted
//! with a counting global allocator after a warm-up call (a binary of its own: the counter
//! is global, and tests in one binary run in parallel).

use engine_models::crank_train::CrankTrain;
use mbd_core::ModelBuilder;
use mbd_core::dae::Dae;
use mbd_core::ida::DaeProblem;

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::count;

/// The elastic four-cylinder crank train (bushings between nine segments, gas forces) with a
/// beam added between two segments: after one warm-up call, 10 matrix setups allocate
/// nothing.
#[test]
fn analytic_force_jacobians_allocate_nothing() {
    let mut mb = ModelBuilder::new();
    let parts = CrankTrain::add_benchmark_elastic(&mut mb).unwrap();
    let (a, b) = parts.elastic[0];
    let i = mb.add_marker(
        "beam.i",
        mbd_core::BodyRef::Body(b),
        mbd_core::math::Frame::identity(),
    );
    let j = mb.add_marker(
        "beam.j",
        mbd_core::BodyRef::Body(a),
        mbd_core::math::Frame::identity(),
    );
    let section = mbd_beams::BeamSection::circular(2.1e11, 8.1e10, 0.002);
    mb.add_force(mbd_beams::Beam::new("beam", i, j, 0.05, section).unwrap());
    let model = mb.build().unwrap();
    let mut dae = Dae::new(&model, 0.5);
    let (y, yp) = dae.consistent_initial_state(0.0).unwrap();
    dae.use_sparse_solver().unwrap();
    let mut r = vec![0.0; y.len()];
    dae.residual(0.0, &y, &yp, &mut r).unwrap();
    dae.setup_linear(0.0, 1e4, &y, &yp, &r).unwrap();
    let setups = count(|| {
        for k in 0..10 {
            dae.setup_linear(1e-5 * k as f64, 1e4 * (1.0 + 0.1 * k as f64), &y, &yp, &r)
                .unwrap();
        }
    });
    println!("allocations: setup {setups}");
    assert_eq!(setups, 0, "matrix assembly or refactorization allocates");
}
