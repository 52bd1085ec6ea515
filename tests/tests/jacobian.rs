//! The sparse, element-by-element iteration matrix against finite differences of the whole
//! residual, on models with every kind of contribution (joints, in-line primitives, motions,
//! couplers, gas forces, state-dependent torques, free bodies).

use engine_models::crank_train::CrankTrain;
use examples::slider_crank::{Drive, SliderCrank};
use mbd_core::{Model, ModelBuilder};

#[path = "support/matrix_check.rs"]
mod matrix_check;
use matrix_check::compare;

/// Bound on the matrix error (see [`compare`]) where every block is analytic: the residual
/// differences' own error on these models is 2.3e-10 (slider-crank), 2.8e-9 (crank train)
/// and 2.5e-10 (spinning beam), so a wrong or missing term of 1e-7 of its row still fails.
const ANALYTIC_BOUND: f64 = 1e-7;

/// Bound for the fallback, forward differences with steps `3e-8 (1 + |x|)`: their truncation
/// `h f''/2` reaches 4e-6 of the row's scale (measured on the spinning beam while its blocks
/// were differenced: 3.7e-6; its axial stiffness is 1.3e9 N/m).
const FORWARD_BOUND: f64 = 1e-5;

#[test]
fn sparse_jacobian_matches_finite_differences_on_the_slider_crank() {
    let (model, _) = SliderCrank::default().build(Drive::Free).unwrap();
    let (worst, missing, nnz) = compare(&model, 0.013, 2.0e4, None);
    println!("slider-crank: {nnz} nonzeros, worst relative difference {worst:.2e}");
    assert_eq!(missing, 0);
    assert!(worst < ANALYTIC_BOUND, "{worst}");
    let (model, _) = SliderCrank::default().build(Drive::ConstantSpeed).unwrap();
    let (worst, missing, nnz) = compare(&model, 0.013, 2.0e4, None);
    println!("driven slider-crank: {nnz} nonzeros, worst relative difference {worst:.2e}");
    assert_eq!(missing, 0);
    assert!(worst < ANALYTIC_BOUND, "driven: {worst}");
}

#[test]
fn sparse_jacobian_matches_finite_differences_on_the_crank_train() {
    let mut mb = ModelBuilder::new();
    CrankTrain::add_benchmark_rigid(&mut mb).unwrap();
    let model = mb.build().unwrap();
    // 2 ms after firing TDC: cylinder 1's gas force is near its peak.
    let (worst, missing, nnz) = compare(&model, 0.002, 5.0e4, None);
    let n = model.bodies().len() * 15 + 2 * model.n_constraint_rows();
    println!(
        "crank train: {n} unknowns, {nnz} nonzeros ({:.1} %), worst relative difference {worst:.2e}",
        100.0 * nnz as f64 / (n * n) as f64
    );
    assert_eq!(missing, 0);
    assert!(worst < ANALYTIC_BOUND, "{worst}");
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
    let (worst, missing, nnz) = compare(&model, 0.003, 1.0e5, None);
    println!("spinning beam: {nnz} nonzeros, worst relative difference {worst:.2e}");
    assert_eq!(missing, 0);
    assert!(worst < ANALYTIC_BOUND, "{worst}");
}

/// A joint without `Constraint::hessian`: the constraint's analytic `Φ_q`, nothing else.
struct NoHessian(mbd_joints::Joint);

impl mbd_core::constraint::Constraint for NoHessian {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn n_equations(&self) -> usize {
        self.0.n_equations()
    }
    fn markers(&self) -> &[mbd_core::MarkerId] {
        self.0.markers()
    }
    fn position(&self, kin: &mbd_core::kinematics::Kinematics, phi: &mut [f64]) {
        self.0.position(kin, phi)
    }
    fn jacobian(
        &self,
        kin: &mbd_core::kinematics::Kinematics,
        jac: &mut mbd_core::constraint::JacobianBlocks,
    ) {
        self.0.jacobian(kin, jac)
    }
    fn phi_t(&self, kin: &mbd_core::kinematics::Kinematics, phi_t: &mut [f64]) {
        self.0.phi_t(kin, phi_t)
    }
    fn analytic_jacobian(&self) -> bool {
        true
    }
    fn acceleration_rhs(&self, kin: &mbd_core::kinematics::Kinematics, gamma: &mut [f64]) {
        self.0.acceleration_rhs(kin, gamma)
    }
}

/// A double pendulum whose links hang from offset markers on constraints without second
/// derivatives: residual-only fixed distances (`numeric`: numeric `Φ_q`, the curvature
/// differenced centrally) or revolute joints that give their `Φ_q` only (forward
/// differences). The second link's constraint acts between two bodies, so a curvature
/// column (one body perturbed) meets the numeric `Φ_q` perturbing the other.
fn fallback_pendulum(numeric: bool) -> Model {
    use examples::fixed_distance::FixedDistance;
    use mbd_core::body::{Body, BodyRef, cuboid_inertia};
    use mbd_core::math::{Frame, Vec3};
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, -9.81, 0.0));
    let inertia = cuboid_inertia(1.0, 0.3, 0.05, 0.05);
    let upper = mb.add_body(
        Body::new("upper", 1.0, inertia)
            .at(Vec3::new(0.25, -0.1, 0.0))
            .with_angular_velocity(Vec3::new(0.0, 0.0, 1.5)),
    );
    let lower = mb.add_body(Body::new("lower", 0.7, inertia * 0.7).at(Vec3::new(0.6, -0.1, 0.0)));
    // The fixed distances' links, 0.1 m (top) and 0.05 m (elbow), hang along −y; the
    // revolute joints' points coincide.
    let link = if numeric { [0.1, 0.05] } else { [0.0, 0.0] };
    let mut marker = |name: &str, body, x: f64, y: f64| {
        mb.add_marker(name, body, Frame::at(Vec3::new(x, y, 0.0)))
    };
    let pivot = marker("ground.pivot", BodyRef::Ground, 0.1, -0.1 + link[0]);
    let top = marker("upper.top", BodyRef::Body(upper), -0.15, 0.0);
    let elbow_u = marker("upper.elbow", BodyRef::Body(upper), 0.15, 0.0);
    let elbow_l = marker("lower.elbow", BodyRef::Body(lower), -0.2, -link[1]);
    if numeric {
        mb.add_constraint(FixedDistance::new("top", pivot, top, link[0]).unwrap());
        mb.add_constraint(FixedDistance::new("elbow", elbow_u, elbow_l, link[1]).unwrap());
    } else {
        let revolute = mbd_joints::Joint::revolute;
        mb.add_constraint(NoHessian(revolute("top", pivot, top)));
        mb.add_constraint(NoHessian(revolute("elbow", elbow_u, elbow_l)));
    }
    mb.build().unwrap()
}

/// The fallback curvature paths. Forward differences of an analytic `Φ_q`: the same bound
/// as for the analytic paths. Central differences (step 1e-4) of a numeric `Φ_q` (itself
/// central differences of `Φ`, step 1e-6): the inner differences' round-off, `ε |Φ| / 1e-6`,
/// divided by the outer step, and the outer truncation `h² |∂⁴Φ| / 6` leave errors near 1e-5
/// of the row scale on these 5 to 10 cm links (whose `∂⁴Φ ~ 1/L³`), and the reference (the
/// residual differenced with step 1e-7) carries the inner round-off too: measured 3.4e-5
/// (forward: 4e-9). The bound is 3e-4, which a missing curvature term (relative size 1, as
/// when the numeric `Φ_q` could not see the perturbed body) fails by far.
#[test]
fn sparse_jacobian_matches_finite_differences_without_second_derivatives() {
    let (worst, missing, nnz) = compare(&fallback_pendulum(false), 0.05, 2.0e4, None);
    println!(
        "fallback (forward) double pendulum: {nnz} nonzeros, worst relative difference {worst:.2e}"
    );
    assert_eq!(missing, 0);
    assert!(worst < FORWARD_BOUND, "{worst}");
    let (worst, missing, nnz) = compare(&fallback_pendulum(true), 0.05, 2.0e4, None);
    println!(
        "fallback (numeric) double pendulum: {nnz} nonzeros, worst relative difference {worst:.2e}"
    );
    assert_eq!(missing, 0);
    assert!(worst < 3e-4, "{worst}");
}

/// A ball 5 cm above a one-sided contact (ADAMS IMPACT, 1e8 N/m^1.5, 20 N s/m). At the
/// initial guess and the generic states near it the contact is open, so its entries are left
/// out of the pattern; 0.5 ms after landing (0.101 s) they are missing, the pattern grows by
/// them as in the sparse solver, and the matrix then matches differences of the residual to
/// the analytic bound. A pattern that could not grow would miss the contact stiffness, of
/// the size of its row.
#[test]
fn pattern_grows_when_a_contact_closes() {
    use mbd_beams::{Impact, ImpactProperties};
    use mbd_core::body::{Body, BodyRef};
    use mbd_core::math::{Frame, Mat3, Vec3};
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, 0.0, -9.81));
    let ball = mb
        .add_body(Body::new("ball", 0.2, Mat3::identity() * 3.2e-5).at(Vec3::new(0.0, 0.0, 0.05)));
    let plane = mb.add_marker("ground.plane", BodyRef::Ground, Frame::identity());
    let centre = mb.add_marker("ball.centre", BodyRef::Body(ball), Frame::identity());
    let properties = ImpactProperties {
        stiffness: 1e8,
        exponent: 1.5,
        damping: 20.0,
        penetration: 1e-4,
        trigger: 0.0,
    };
    mb.add_force(Impact::new("floor", centre, plane, properties).unwrap());
    let model = mb.build().unwrap();
    let (worst, missing, nnz) = compare(&model, 0.1015, 1.0e4, None);
    println!("ball in contact: {missing} entries missing, {nnz} after growth, worst {worst:.2e}");
    assert!(
        missing > 0,
        "the contact's entries were in the pattern already"
    );
    assert!(worst < ANALYTIC_BOUND, "{worst}");
}
