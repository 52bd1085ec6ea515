//! The assembled iteration matrix against central differences of the whole residual, shared
//! by the matrix tests (`#[path = "support/matrix_check.rs"] mod matrix_check;`).

use mbd_core::dae::Dae;
use mbd_core::ida::DaeProblem;
use mbd_core::{Model, Simulation, SimulationOptions};

/// Largest difference between the assembled matrix and central differences of the residual
/// (step `1e-7 (1 + |y|)`), at the state the model reaches after `t` seconds (integrated at
/// rtol 1e-8 and BDF order at most `max_order`), relative to the largest entry of its row, or
/// to 1 if that is smaller (each residual row has its own unit). Returns that difference, the
/// number of contributions that fell outside the pattern (which then grows by them, as in the
/// sparse solver, before the comparison), and the pattern's entries. The callers state their
/// bounds.
pub fn compare(model: &Model, t: f64, c_j: f64, max_order: Option<usize>) -> (f64, usize, usize) {
    let mut sim = Simulation::new(
        model,
        &SimulationOptions {
            rtol: 1e-8,
            max_order,
            ..Default::default()
        },
    )
    .unwrap();
    sim.advance_to(t).unwrap();
    let op = sim.operating_point();
    let mut dae = Dae::new(model, 0.5);
    dae.set_references(&op.reference);
    let y = op.y.clone();
    let n = y.len();
    let mut vals = vec![0.0; dae.jacobian_pattern().nnz()];
    let missing = dae.jacobian_values(op.t, &y, c_j, &mut vals);
    if missing > 0 {
        // As the sparse solver does: grow the pattern by the missing entries, assemble again.
        dae.grow_jacobian_pattern();
        vals = vec![0.0; dae.jacobian_pattern().nnz()];
        assert_eq!(dae.jacobian_values(op.t, &y, c_j, &mut vals), 0);
    }
    let nnz = dae.jacobian_pattern().nnz();
    let pattern = dae.jacobian_pattern().clone();
    // yp consistent with y is irrelevant for J (F is affine in y'); use zeros.
    let yp = vec![0.0; n];
    let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
    let mut diff = vec![0.0f64; n];
    let mut scale = vec![0.0f64; n];
    for k in 0..n {
        let h = 1e-7 * (1.0 + y[k].abs());
        let (mut y2, mut yp2) = (y.clone(), yp.clone());
        y2[k] += h;
        yp2[k] += c_j * h;
        dae.residual(op.t, &y2, &yp2, &mut rp).unwrap();
        y2[k] -= 2.0 * h;
        yp2[k] -= 2.0 * c_j * h;
        dae.residual(op.t, &y2, &yp2, &mut rm).unwrap();
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let an = pattern.index(i, k).map_or(0.0, |p| vals[p]);
            diff[i] = diff[i].max((fd - an).abs());
            scale[i] = scale[i].max(fd.abs());
        }
    }
    let worst = diff
        .iter()
        .zip(&scale)
        .map(|(d, s)| d / s.max(1.0))
        .fold(0.0, f64::max);
    (worst, missing, nnz)
}
