//! The sparse, element-by-element iteration matrix against finite differences of the whole
//! residual, on models with every kind of contribution (joints, in-line primitives, motions,
//! couplers, gas forces, state-dependent torques, free bodies).

use engine_models::crank_train::CrankTrain;
use engine_models::gas::GaussianPressure;
use examples::slider_crank::{Drive, SliderCrank};
use mbd_core::dae::Dae;
use mbd_core::ida::DaeProblem;
use mbd_core::{Model, ModelBuilder, Simulation, SimulationOptions};
use std::sync::Arc;

/// Largest difference between the assembled matrix and central differences of the residual,
/// at the state the model reaches after `t` seconds, relative to the largest entry of its
/// row, or to 1 if that is smaller (each residual row has its own unit). The curvature and
/// force-element blocks are forward differences with steps `h = 3e-8 (1 + |x|)`, whose
/// truncation error `h f''/2` is up to 4e-6 of the row's scale (measured: 3.7e-6 on the
/// spinning beam, whose axial stiffness is 1.3e9 N/m; 3.5e-6 of the GGL rows of the driven
/// slider-crank; 2e-7 on the crank train), so the bound is 1e-5: an entry missing, or wrong
/// by a unit term, in a row of scale 1e5 still fails it.
fn compare(model: &Model, t: f64, c_j: f64) -> (f64, usize, usize) {
    let mut sim = Simulation::new(
        model,
        &SimulationOptions {
            rtol: 1e-8,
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
    let nnz = dae.jacobian_pattern().nnz();
    let pattern = dae.jacobian_pattern().clone();
    let mut vals = vec![0.0; nnz];
    let missing = dae.jacobian_values(op.t, &y, c_j, &mut vals);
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

#[test]
fn sparse_jacobian_matches_finite_differences_on_the_slider_crank() {
    let (model, _) = SliderCrank::default().build(Drive::Free).unwrap();
    let (worst, missing, nnz) = compare(&model, 0.013, 2.0e4);
    println!("slider-crank: {nnz} nonzeros, worst relative difference {worst:.2e}");
    assert_eq!(missing, 0);
    assert!(worst < 1e-5, "{worst}");
    let (model, _) = SliderCrank::default().build(Drive::ConstantSpeed).unwrap();
    let (worst, _, _) = compare(&model, 0.013, 2.0e4);
    assert!(worst < 1e-5, "driven: {worst}");
}

#[test]
fn sparse_jacobian_matches_finite_differences_on_the_crank_train() {
    let mut mb = ModelBuilder::new();
    CrankTrain::benchmark_four_cylinder()
        .add_rigid(&mut mb, Arc::new(GaussianPressure::benchmark()))
        .unwrap();
    let model = mb.build().unwrap();
    // 2 ms after firing TDC: cylinder 1's gas force is near its peak.
    let (worst, missing, nnz) = compare(&model, 0.002, 5.0e4);
    let n = model.bodies().len() * 15 + 2 * model.n_constraint_rows();
    println!(
        "crank train: {n} unknowns, {nnz} nonzeros ({:.1} %), worst relative difference {worst:.2e}",
        100.0 * nnz as f64 / (n * n) as f64
    );
    assert_eq!(missing, 0);
    assert!(worst < 1e-5, "{worst}");
}

/// A stiff steel beam between two spinning, vibrating bodies (the elastic crankpin's
/// element): the force-element block of the matrix.
#[test]
fn sparse_jacobian_matches_finite_differences_on_a_spinning_beam() {
    use mbd_beams::{Beam, BeamSection};
    use mbd_core::body::{Body, BodyRef, cuboid_inertia};
    use mbd_core::math::{Frame, Rot3, Vec3};
    let s = BeamSection::circular(2.1e11, 8.1e10, 0.02).with_c_ratio(1e-5);
    let mut mb = ModelBuilder::new();
    let spin = Vec3::new(0.0, 0.0, 40.0);
    let (r0, r1) = (Vec3::new(-0.15, 0.0, 0.0), Vec3::new(0.15, 1e-4, 0.0));
    let inertia = cuboid_inertia(1.0, 0.05, 0.05, 0.05);
    let root = mb.add_body(
        Body::new("root", 1.5, inertia * 1.5)
            .at(r0)
            .with_velocity(spin.cross(&r0))
            .with_angular_velocity(spin),
    );
    let tip = mb.add_body(
        Body::new("tip", 1.0, inertia)
            .at(r1)
            .oriented(Rot3::from_axis_angle(&Vec3::z_axis(), 3e-4))
            .with_velocity(spin.cross(&r1) + Vec3::new(0.01, 0.08, 0.0))
            .with_angular_velocity(spin + Vec3::new(0.0, 0.0, 0.5)),
    );
    let j = mb.add_marker(
        "root.j",
        BodyRef::Body(root),
        Frame::at(Vec3::new(0.05, 0.0, 0.0)),
    );
    let i = mb.add_marker(
        "tip.i",
        BodyRef::Body(tip),
        Frame::at(Vec3::new(-0.05, 0.0, 0.0)),
    );
    mb.add_force(Beam::new("beam", i, j, 0.2, s).unwrap());
    let model = mb.build().unwrap();
    let (worst, missing, nnz) = compare(&model, 0.003, 1.0e5);
    println!("spinning beam: {nnz} nonzeros, worst relative difference {worst:.2e}");
    assert_eq!(missing, 0);
    assert!(worst < 1e-5, "{worst}");
}
