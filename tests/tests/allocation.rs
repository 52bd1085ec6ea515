//! No allocation in the hot path: residual, iteration-matrix assembly, sparse refactorization
//! and solve, counted with a counting global allocator after a warm-up call of each.

use engine_models::crank_train::CrankTrain;
use mbd_core::ModelBuilder;
use mbd_core::dae::Dae;
use mbd_core::ida::{DaeProblem, NewtonIterate};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::count;

/// The rigid four-cylinder crank train (joints, in-line primitives, gas forces, a torque): after
/// one warm-up call, 10 residuals, 10 matrix setups and 10 solves allocate nothing.
#[test]
fn residual_jacobian_and_solve_allocate_nothing() {
    let mut mb = ModelBuilder::new();
    CrankTrain::add_benchmark_rigid(&mut mb).unwrap();
    let model = mb.build().unwrap();
    let mut dae = Dae::new(&model, 0.5);
    let (y, yp) = dae.consistent_initial_state(0.0).unwrap();
    dae.use_sparse_solver().unwrap();
    let n = y.len();
    let mut r = vec![0.0; n];
    let mut b = vec![1.0; n];
    // Warm-up: first uses size the buffers and the LU factors.
    dae.residual(0.0, &y, &yp, &mut r).unwrap();
    assert_eq!(dae.factor_nnz(), None, "no factors before the first setup");
    dae.setup_linear(0.0, 1e4, &y, &yp, &r).unwrap();
    // Every entry of the (permuted) matrix is an entry of L or U.
    let nnz = dae.jacobian_pattern().nnz();
    assert!(
        dae.factor_nnz().is_some_and(|f| f >= nnz),
        "{:?} < {nnz}",
        dae.factor_nnz()
    );
    let at = NewtonIterate {
        t: 0.0,
        c_j: 1.2e4,
        y: &y,
        yp: &yp,
    };
    dae.solve_linear(&at, &mut b).unwrap();
    let residuals = count(|| {
        for k in 0..10 {
            dae.residual(1e-5 * k as f64, &y, &yp, &mut r).unwrap();
        }
    });
    let setups = count(|| {
        for k in 0..10 {
            dae.setup_linear(1e-5 * k as f64, 1e4 * (1.0 + 0.1 * k as f64), &y, &yp, &r)
                .unwrap();
        }
    });
    let solves = count(|| {
        for _ in 0..10 {
            b.fill(1.0);
            dae.solve_linear(&at, &mut b).unwrap();
        }
    });
    println!("allocations: residual {residuals}, setup {setups}, solve {solves}");
    assert_eq!(residuals, 0, "residual evaluation allocates");
    assert_eq!(setups, 0, "matrix assembly or refactorization allocates");
    assert_eq!(solves, 0, "the sparse solve allocates");
}
