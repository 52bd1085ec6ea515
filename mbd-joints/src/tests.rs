//! Every built-in primitive, joint and motion against finite differences (DESIGN.md §4).

use crate::check::{BodyMotion, finite_differences};
use crate::{AngleMotion, Joint, JointKind};
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Euler313, Frame, Vec3};
use mbd_core::model::{Model, ModelBuilder};

/// Two bodies in general position, markers with offsets and tilted axes, on both bodies and
/// on ground; `constraint(builder, i, j)` adds the constraint under test between them.
fn fixture(
    ground_i: bool,
    add: impl Fn(&mut ModelBuilder, mbd_core::MarkerId, mbd_core::MarkerId),
) -> Model {
    let mut mb = ModelBuilder::new();
    let a = mb.add_body(Body::new("a", 1.0, cuboid_inertia(1.0, 0.1, 0.2, 0.3)));
    let b = mb.add_body(Body::new("b", 2.0, cuboid_inertia(2.0, 0.3, 0.2, 0.1)));
    let tilt = |psi, theta, phi, o: Vec3| Frame {
        origin: o,
        rotation: Euler313::new(psi, theta, phi).rotation(),
    };
    let body_i = if ground_i {
        BodyRef::Ground
    } else {
        BodyRef::Body(a)
    };
    let i = mb.add_marker(
        "i",
        body_i,
        tilt(0.3, 0.4, -0.2, Vec3::new(0.05, -0.02, 0.11)),
    );
    let j = mb.add_marker(
        "j",
        BodyRef::Body(b),
        tilt(-0.5, 1.1, 0.7, Vec3::new(-0.03, 0.08, 0.02)),
    );
    add(&mut mb, i, j);
    mb.build().unwrap()
}

fn motions() -> Vec<BodyMotion> {
    vec![
        BodyMotion::new(
            [0.1, -0.2, 0.3, 0.4, 1.2, -0.7],
            [0.5, -0.3, 0.2, 1.5, -2.0, 3.0],
            [1.0, 2.0, -3.0, 4.0, -5.0, 6.0],
        ),
        BodyMotion::new(
            [-0.3, 0.1, 0.05, -1.0, 2.0, 0.3],
            [-0.2, 0.4, 0.1, -2.5, 1.0, 0.7],
            [-2.0, 1.0, 0.5, 3.0, 2.0, -1.0],
        ),
    ]
}

#[test]
fn joint_jacobians_match_finite_differences() {
    for kind in JointKind::ALL {
        for ground_i in [false, true] {
            let model = fixture(ground_i, |mb, i, j| {
                mb.add_constraint(Joint::new("joint", kind, i, j));
            });
            let report = finite_differences(&model, 0, &motions(), 0.0);
            assert!(
                report.jacobian < 1e-8,
                "{kind:?} (I on ground: {ground_i}): {report:?}"
            );
            assert!(
                report.gamma < 1e-6,
                "{kind:?} (I on ground: {ground_i}): {report:?}"
            );
            assert_eq!(report.phi_t, 0.0, "{kind:?}");
        }
    }
}

#[test]
fn angle_motion_derivatives_match_finite_differences() {
    for ground_i in [false, true] {
        let model = fixture(ground_i, |mb, i, j| {
            mb.add_constraint(AngleMotion::new("drive", i, j, |t| {
                [0.3 + 2.0 * t + 0.5 * t * t, 2.0 + t, 1.0]
            }));
        });
        let report = finite_differences(&model, 0, &motions(), 0.7);
        assert!(report.jacobian < 1e-8, "{report:?}");
        assert!(report.phi_t < 1e-8, "{report:?}");
        assert!(report.gamma < 1e-6, "{report:?}");
    }
}

#[test]
fn equation_counts_are_those_of_the_joint_table() {
    use JointKind::*;
    let expected = [
        (Spherical, 3),
        (Universal, 4),
        (Revolute, 5),
        (Cylindrical, 4),
        (Translational, 5),
        (Planar, 3),
        (Fixed, 6),
        (Orientation, 3),
        (ParallelAxes, 2),
    ];
    for (kind, n) in expected {
        let model = fixture(false, |mb, i, j| {
            mb.add_constraint(Joint::new("joint", kind, i, j));
        });
        assert_eq!(model.n_constraint_rows(), n, "{kind:?}");
    }
}

/// The finite-difference check is itself able to fail: a wrong gamma is caught.
#[test]
fn check_catches_a_wrong_derivative() {
    use mbd_core::constraint::{Constraint, JacobianBlocks};
    use mbd_core::kinematics::Kinematics;
    struct Wrong([mbd_core::MarkerId; 2]);
    impl Constraint for Wrong {
        fn name(&self) -> &str {
            "wrong"
        }
        fn n_equations(&self) -> usize {
            1
        }
        fn markers(&self) -> &[mbd_core::MarkerId] {
            &self.0
        }
        fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
            phi[0] = (kin.marker(self.0[1]).origin() - kin.marker(self.0[0]).origin()).x;
        }
        fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
            // Forgets the rotation part of the gradient.
            jac.add(1, 0, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
            let _ = kin;
            jac.add(0, 0, &[-1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        }
        fn acceleration_rhs(&self, _kin: &Kinematics, gamma: &mut [f64]) {
            gamma[0] = 0.0;
        }
    }
    let model = fixture(false, |mb, i, j| {
        mb.add_constraint(Wrong([i, j]));
    });
    let report = finite_differences(&model, 0, &motions(), 0.0);
    assert!(report.jacobian > 1e-3 && report.gamma > 1e-3, "{report:?}");
}

#[test]
fn displacement_motion_derivatives_match_finite_differences() {
    for ground_i in [false, true] {
        let model = fixture(ground_i, |mb, i, j| {
            mb.add_constraint(crate::DisplacementMotion::new("slide", i, j, |t| {
                [
                    0.01 * (3.0 * t).sin(),
                    0.03 * (3.0 * t).cos(),
                    -0.09 * (3.0 * t).sin(),
                ]
            }));
        });
        let report = finite_differences(&model, 0, &motions(), 0.4);
        assert!(
            report.jacobian < 1e-8 && report.phi_t < 1e-8 && report.gamma < 1e-6,
            "{report:?}"
        );
    }
}

/// Both coordinate kinds in one coupler (rotation and translation of the same marker pair),
/// checked against finite differences; γ is the core's numeric default, checked too.
#[test]
fn coupler_derivatives_match_finite_differences() {
    use crate::{Coupler, CouplerTerm, JointCoordinate};
    for ground_i in [false, true] {
        let model = fixture(ground_i, |mb, i, j| {
            let terms = vec![
                CouplerTerm::new(i, j, JointCoordinate::Rotation, 0.5),
                CouplerTerm::new(i, j, JointCoordinate::Translation, -2.0),
            ];
            mb.add_constraint(Coupler::new("gear", terms, 0.1).unwrap());
        });
        let report = finite_differences(&model, 0, &motions(), 0.0);
        assert!(
            report.jacobian < 1e-8 && report.phi_t == 0.0 && report.gamma < 1e-5,
            "{report:?}"
        );
    }
}

#[test]
fn coupler_needs_two_or_three_terms() {
    use crate::{Coupler, CouplerTerm, JointCoordinate};
    let t = || {
        CouplerTerm::new(
            mbd_core::MarkerId(0),
            mbd_core::MarkerId(1),
            JointCoordinate::Rotation,
            1.0,
        )
    };
    assert!(
        Coupler::new("c", vec![t()], 0.0)
            .unwrap_err()
            .contains("needs 2 or 3")
    );
    assert!(Coupler::new("c", vec![t(), t(), t(), t()], 0.0).is_err());
    assert!(Coupler::new("c", vec![t(), t()], f64::NAN).is_err());
}

/// Body states in general position for the second-derivative checks: a fixed linear
/// congruential sequence, positions within ±0.5 m, `ψ, φ` anywhere in (−π, π), `θ` within
/// [0.3, π − 0.3] (away from the 3-1-3 singularity, where `B` loses rank), rates of a few
/// rad/s. The first state is `motions()`.
fn random_states(count: usize) -> Vec<Vec<BodyMotion>> {
    use std::f64::consts::PI;
    let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = move |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut states = vec![motions()];
    for _ in 1..count {
        states.push(
            (0..2)
                .map(|_| {
                    let q = [
                        next(-0.5, 0.5),
                        next(-0.5, 0.5),
                        next(-0.5, 0.5),
                        next(-PI, PI),
                        next(0.3, PI - 0.3),
                        next(-PI, PI),
                    ];
                    BodyMotion::new(q, std::array::from_fn(|_| next(-3.0, 3.0)), [0.0; 6])
                })
                .collect(),
        );
    }
    states
}

/// The worst Hessian report of constraint 0 of `model` over `random_states(6)` at time `t`,
/// relative to the largest entry (at least 1).
fn worst_hessian_error(model: &Model, t: f64) -> (f64, f64) {
    let mut worst: (f64, f64) = (0.0, 0.0);
    for state in random_states(6) {
        let r = crate::check::hessian_differences(model, 0, &state, t).expect("analytic");
        worst.0 = worst.0.max(r.hessian / r.hessian_scale.max(1.0));
        worst.1 = worst.1.max(r.phi_t_gradient);
    }
    worst
}

/// Bound on the second-derivative errors, relative to the largest entry (at least 1):
/// central differences of the analytic `Φ_q` with step 1e-5 carry truncation and round-off
/// near 1e-11 (see `check::hessian_differences`); measured worst 2.5e-11 for the primitives,
/// joints and motions, 1e-9 for the coupler, whose angle `atan2(s, c)` has derivatives
/// growing like powers of `1/(c² + s²)` (down to ~0.2 at these states, whose z axes are not
/// aligned). A wrong or missing term is of the size of the entries (0.05 to 6 here), so 1e-8
/// still separates the two by six orders.
const HESSIAN_BOUND: f64 = 1e-8;

#[test]
fn primitive_and_joint_hessians_match_differences_of_the_jacobian() {
    use crate::{Axis, Primitive};
    use JointKind::*;
    let axes = [Axis::X, Axis::Y, Axis::Z];
    let mut primitives = vec![
        vec![Primitive::AtPoint],
        vec![Primitive::InLine],
        vec![Primitive::InPlane],
    ];
    for a in axes {
        for b in axes {
            primitives.push(vec![Primitive::Perpendicular(a, b)]);
        }
    }
    let joints = JointKind::ALL.map(|k| k.primitives());
    let mut overall: f64 = 0.0;
    for list in primitives.iter().chain(&joints) {
        for ground_i in [false, true] {
            let model = fixture(ground_i, |mb, i, j| {
                mb.add_constraint(Joint::from_primitives("joint", Fixed, i, j, list.clone()));
            });
            let (hessian, phi_t) = worst_hessian_error(&model, 0.0);
            assert!(
                hessian < HESSIAN_BOUND,
                "{list:?} (I on ground: {ground_i}): {hessian:e}"
            );
            assert_eq!(phi_t, 0.0, "{list:?}");
            overall = overall.max(hessian);
        }
    }
    println!("primitives and joints: worst relative Hessian difference {overall:.2e}");
}

#[test]
fn motion_and_coupler_hessians_match_differences_of_the_jacobian() {
    use crate::{Coupler, CouplerTerm, DisplacementMotion, JointCoordinate};
    for ground_i in [false, true] {
        let angle = fixture(ground_i, |mb, i, j| {
            mb.add_constraint(AngleMotion::new("drive", i, j, |t| {
                [0.3 + 2.0 * t + 0.5 * t * t, 2.0 + t, 1.0]
            }));
        });
        let slide = fixture(ground_i, |mb, i, j| {
            mb.add_constraint(DisplacementMotion::new("slide", i, j, |t| {
                [0.01 * (3.0 * t).sin(), 0.03 * (3.0 * t).cos(), 0.0]
            }));
        });
        let coupler = fixture(ground_i, |mb, i, j| {
            let terms = vec![
                CouplerTerm::new(i, j, JointCoordinate::Rotation, 0.5),
                CouplerTerm::new(i, j, JointCoordinate::Translation, -2.0),
                CouplerTerm::new(j, i, JointCoordinate::Rotation, 1.5),
            ];
            mb.add_constraint(Coupler::new("gear", terms, 0.1).unwrap());
        });
        for (what, model) in [("angle", &angle), ("slide", &slide), ("coupler", &coupler)] {
            let (hessian, phi_t) = worst_hessian_error(model, 0.7);
            println!("{what} (I on ground: {ground_i}): {hessian:.2e}, ∂Φ_t/∂q {phi_t:.2e}");
            assert!(hessian < HESSIAN_BOUND, "{what}: {hessian:e}");
            // ∂Φ_t/∂q: entries of order f' = 2.7 rad/s, same differences.
            assert!(phi_t < 1e-8, "{what}: {phi_t:e}");
        }
    }
}

/// The second-derivative check is itself able to fail: a Hessian that forgets the rotation
/// curvature of the marker offset, or a wrong `∂Φ_t/∂q`, is caught; a constraint without a
/// Hessian is reported as such.
#[test]
fn hessian_check_catches_a_wrong_hessian() {
    use mbd_core::constraint::{Constraint, HessianBlocks, JacobianBlocks};
    use mbd_core::kinematics::Kinematics;
    /// `Φ = (p_j − p_i)·e_x + κ t (x_j − x_i)` with a correct Jacobian and a Hessian that
    /// is zero (wrong for `κ = 0`: the offsets' angle blocks are missing) or, for `κ ≠ 0`, has
    /// the right blocks but no `∂Φ_t/∂q = κ (e_x, −e_x)`.
    struct WrongHessian([mbd_core::MarkerId; 2], f64);
    impl Constraint for WrongHessian {
        fn name(&self) -> &str {
            "wrong"
        }
        fn n_equations(&self) -> usize {
            1
        }
        fn markers(&self) -> &[mbd_core::MarkerId] {
            &self.0
        }
        fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
            let (i, j) = (kin.marker(self.0[0]), kin.marker(self.0[1]));
            phi[0] = (j.origin() - i.origin()).x + self.1 * kin.t * (j.body.r - i.body.r).x;
        }
        fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
            let (i, j) = (kin.marker(self.0[0]), kin.marker(self.0[1]));
            let ex = mbd_core::math::Vec3::x();
            jac.add(1, 0, &j.origin_gradient(&ex));
            jac.sub(0, 0, &i.origin_gradient(&ex));
            let kt = self.1 * kin.t;
            jac.add(1, 0, &[kt, 0.0, 0.0, 0.0, 0.0, 0.0]);
            jac.add(0, 0, &[-kt, 0.0, 0.0, 0.0, 0.0, 0.0]);
        }
        fn phi_t(&self, kin: &Kinematics, phi_t: &mut [f64]) {
            let (i, j) = (kin.marker(self.0[0]), kin.marker(self.0[1]));
            phi_t[0] = self.1 * (j.body.r - i.body.r).x;
        }
        fn hessian(&self, kin: &Kinematics, h: &mut HessianBlocks) -> bool {
            if self.1 != 0.0 {
                let (i, j) = (kin.marker(self.0[0]), kin.marker(self.0[1]));
                let ex = mbd_core::math::Vec3::x();
                h.add(0, 1, 1, &j.origin_hessian(&ex));
                h.add(0, 0, 0, &i.origin_hessian(&-ex));
            }
            true
        }
    }
    for (kappa, wrong_hessian) in [(0.0, true), (3.0, false)] {
        let model = fixture(false, |mb, i, j| {
            mb.add_constraint(WrongHessian([i, j], kappa));
        });
        let r = crate::check::hessian_differences(&model, 0, &motions(), 0.7).unwrap();
        if wrong_hessian {
            assert!(r.hessian > 1e-3, "{r:?}");
        } else {
            assert!(r.hessian < HESSIAN_BOUND && r.phi_t_gradient > 1.0, "{r:?}");
        }
    }
    // No Hessian given: reported as such (the core then differences Φ_q).
    struct ResidualOnly([mbd_core::MarkerId; 2]);
    impl Constraint for ResidualOnly {
        fn name(&self) -> &str {
            "residual only"
        }
        fn n_equations(&self) -> usize {
            1
        }
        fn markers(&self) -> &[mbd_core::MarkerId] {
            &self.0
        }
        fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
            phi[0] = (kin.marker(self.0[1]).origin() - kin.marker(self.0[0]).origin()).x;
        }
    }
    let model = fixture(false, |mb, i, j| {
        mb.add_constraint(ResidualOnly([i, j]));
    });
    assert!(crate::check::hessian_differences(&model, 0, &motions(), 0.0).is_none());
}

/// The distance constraint: `Φ_q` and `γ` against differences of `Φ` (same bounds as the
/// joints), its Hessian against differences of `Φ_q` (relative bound [`HESSIAN_BOUND`]), with
/// I on a body and on ground; `Φ` is `|d| − L` to first order near the manifold.
#[test]
fn distance_derivatives_match_finite_differences() {
    for ground_i in [false, true] {
        let model = fixture(ground_i, |mb, i, j| {
            mb.add_constraint(crate::Distance::new("link", i, j, 0.35).unwrap());
        });
        let report = finite_differences(&model, 0, &motions(), 0.0);
        assert!(report.jacobian < 1e-8, "I on ground {ground_i}: {report:?}");
        assert!(report.gamma < 1e-6, "I on ground {ground_i}: {report:?}");
        assert_eq!(report.phi_t, 0.0);
        let (hessian, phi_t) = worst_hessian_error(&model, 0.0);
        println!("distance (I on ground: {ground_i}): Hessian {hessian:.2e}");
        assert!(hessian < HESSIAN_BOUND, "{hessian:e}");
        assert_eq!(phi_t, 0.0);
    }
    let bad = [0.0, -1.0, f64::NAN, f64::INFINITY];
    for l in bad {
        let e = crate::Distance::new("link", mbd_core::MarkerId(0), mbd_core::MarkerId(1), l);
        assert!(e.is_err(), "{l}");
    }
}

/// Read-outs of the revolute, translational and cylindrical joints at a hand-made state:
/// J's body turned 0.4 rad about I's z (here global z, I on ground) and moved 0.25 m along
/// it, turning at 1.5 rad/s and sliding at −0.3 m/s: the angle, its rate, the slide and its
/// rate are those numbers (to round-off, 1e-12).
#[test]
fn joint_read_outs_are_the_joint_coordinates() {
    use mbd_core::kinematics::{BodyKin, Kinematics};
    use mbd_core::math::Mat3;
    let mut mb = ModelBuilder::new();
    let b = mb.add_body(Body::new("b", 1.0, cuboid_inertia(1.0, 0.1, 0.2, 0.3)));
    let i = mb.add_marker("i", BodyRef::Ground, Frame::identity());
    let j = mb.add_marker("j", BodyRef::Body(b), Frame::at(Vec3::new(0.0, 0.0, -0.1)));
    for kind in [
        JointKind::Revolute,
        JointKind::Translational,
        JointKind::Cylindrical,
    ] {
        mb.add_constraint(Joint::new(format!("{kind:?}"), kind, i, j));
    }
    mb.add_constraint(Joint::new("s", JointKind::Spherical, i, j));
    let model = mb.build().unwrap();
    // ψ = 0.4 about global z; the body's origin at z = 0.35 so that J is at 0.25.
    let q = [0.0, 0.0, 0.35, 0.4, 0.0, 0.0];
    let body = BodyKin::new(&Mat3::identity(), &q, &[0.0, 0.0, -0.3], &[1.5, 0.0, 0.0]);
    let ground = BodyKin::ground();
    let bodies = [body];
    let kin = Kinematics::new(0.0, &model, &bodies, &ground);
    let expected: [(&str, Vec<f64>); 4] = [
        ("Revolute", vec![0.4, 1.5]),
        ("Translational", vec![0.25, -0.3]),
        ("Cylindrical", vec![0.4, 1.5, 0.25, -0.3]),
        ("s", vec![]),
    ];
    for (c, (name, values)) in model.constraints().iter().zip(expected) {
        let mut row = Vec::new();
        c.channel_values(&kin, &mut row);
        assert_eq!(c.channel_names().len(), row.len(), "{name}");
        assert_eq!(row.len(), values.len(), "{name}");
        for (got, want) in row.iter().zip(&values) {
            assert!((got - want).abs() < 1e-12, "{name}: {row:?} vs {values:?}");
        }
    }
    assert_eq!(
        model.constraints()[2].channel_names(),
        [
            "Cylindrical.angle",
            "Cylindrical.angle_rate",
            "Cylindrical.displacement",
            "Cylindrical.displacement_rate"
        ]
    );
}

/// A built-in joint with only its residual: every derivative is the core's numeric default.
struct ResidualOnly(Joint);

impl mbd_core::constraint::Constraint for ResidualOnly {
    fn name(&self) -> &str {
        "residual_only"
    }
    fn n_equations(&self) -> usize {
        self.0.n_equations()
    }
    fn markers(&self) -> &[mbd_core::MarkerId] {
        self.0.markers()
    }
    fn position(&self, kin: &mbd_core::kinematics::Kinematics, phi: &mut [f64]) {
        self.0.position(kin, phi);
    }
}

/// The checker honours `BodyMotion::reference`: with a reference rotation far from the
/// identity the residual changes (the bodies are turned), and every built-in joint still
/// passes with its analytic derivatives. Bound 1e-8 absolute: the reference differences
/// carry about 1e-10 (`Φ_q`, measured at most 8.3e-11) and a few 1e-9 (`γ`, measured at
/// most 2.3e-9, at these rates of 3 rad/s and accelerations up to 6 rad/s²).
#[test]
fn joints_pass_at_a_reference_rotation() {
    use mbd_core::kinematics::{BodyKin, Kinematics};
    let r = Euler313::new(0.7, 2.9, -1.3).matrix();
    // Only body a is turned (the same reference on both would leave relative angles alone).
    let mut turned = motions();
    turned[0] = turned[0].with_reference(r);
    for kind in JointKind::ALL {
        let model = fixture(false, |mb, i, j| {
            mb.add_constraint(Joint::new("joint", kind, i, j));
        });
        let report = finite_differences(&model, 0, &turned, 0.0);
        println!("turned {kind:?}: {report:?}");
        assert!(report.max_error() < 1e-8, "{kind:?}: {report:?}");
        // The reference is used: Φ differs from that at the identity reference.
        let c = &model.constraints()[0];
        let phi_at = |states: &[BodyMotion]| {
            let kin: Vec<BodyKin> = states
                .iter()
                .map(|b| BodyKin::new(&b.reference, &b.q, &b.u[..3], &b.u[3..]))
                .collect();
            let ground = BodyKin::ground();
            let mut phi = vec![0.0; c.n_equations()];
            c.position(&Kinematics::new(0.0, &model, &kin, &ground), &mut phi);
            phi
        };
        let (a, b) = (phi_at(&motions()), phi_at(&turned));
        let change = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(
            change > 1e-2,
            "{kind:?}: reference rotation ignored ({change:e})"
        );
    }
}

/// A constraint that gives only its residual passes the checker with the documented
/// tolerances: `Φ_q` to 1e-8 (numeric default: measured 1.3e-10) and `γ` to 1e-6 (numeric
/// default, two second-difference estimates against each other: measured 0.9e-9 to 5.1e-9
/// for the built-in joints' residuals here, 2.0e-7 for a rotation angle in
/// `public_measures_give_analytic_derivatives`, so 1e-8 is not a safe bound for it).
#[test]
fn numeric_default_derivatives_pass_the_documented_bounds() {
    for kind in JointKind::ALL {
        let model = fixture(false, |mb, i, j| {
            mb.add_constraint(ResidualOnly(Joint::new("joint", kind, i, j)));
        });
        let report = finite_differences(&model, 0, &motions(), 0.0);
        println!("numeric {kind:?}: {report:?}");
        assert!(report.jacobian < 1e-8, "{kind:?}: {report:?}");
        assert!(report.gamma < 1e-6, "{kind:?}: {report:?}");
        // The numeric Φ_t of a time-independent residual is exactly zero.
        assert_eq!(report.phi_t, 0.0, "{kind:?}: {report:?}");
    }
}

/// `Φ = s(q) − 0.1` for a public joint-coordinate measure, written only with its public
/// value, gradient, bias and Hessian, as a user's constraint would be.
struct OnMeasure {
    markers: [mbd_core::MarkerId; 2],
    rotation: Option<crate::RotationAngle>,
    /// For a rotation: `γ` from `RotationAngle::bias` instead of the numeric default.
    analytic_angle_gamma: bool,
}

impl OnMeasure {
    fn translation(&self) -> crate::Translation {
        crate::Translation::new(self.markers[0], self.markers[1])
    }
}

impl mbd_core::constraint::Constraint for OnMeasure {
    fn name(&self) -> &str {
        "on_measure"
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn markers(&self) -> &[mbd_core::MarkerId] {
        &self.markers
    }
    fn position(&self, kin: &mbd_core::kinematics::Kinematics, phi: &mut [f64]) {
        phi[0] = match &self.rotation {
            Some(a) => a.value(kin),
            None => self.translation().value(kin),
        } - 0.1;
    }
    fn jacobian(
        &self,
        kin: &mbd_core::kinematics::Kinematics,
        jac: &mut mbd_core::constraint::JacobianBlocks,
    ) {
        let (gi, gj) = match &self.rotation {
            Some(a) => a.gradient(kin),
            None => self.translation().gradient(kin),
        };
        jac.add(0, 0, &gi);
        jac.add(1, 0, &gj);
    }
    fn analytic_jacobian(&self) -> bool {
        true
    }
    fn phi_t(&self, _kin: &mbd_core::kinematics::Kinematics, phi_t: &mut [f64]) {
        phi_t[0] = 0.0;
    }
    fn acceleration_rhs(&self, kin: &mbd_core::kinematics::Kinematics, gamma: &mut [f64]) {
        match &self.rotation {
            Some(a) if self.analytic_angle_gamma => gamma[0] = -a.bias(kin),
            Some(_) => mbd_core::constraint::numeric::acceleration_rhs(self, kin, gamma),
            None => gamma[0] = -self.translation().bias(kin),
        }
    }
    fn hessian(
        &self,
        kin: &mbd_core::kinematics::Kinematics,
        h: &mut mbd_core::constraint::HessianBlocks,
    ) -> bool {
        let pair = match &self.rotation {
            Some(a) => a.hessian(kin),
            None => self.translation().hessian(kin),
        };
        crate::curvature::add_pair(h, 0, [0, 1], &pair, 1.0);
        true
    }
}

/// The public measures give a constraint on joint coordinates its analytic derivatives:
/// `Φ_q` to 1e-8 (measured 7.9e-11 translation, 3.7e-10 angle), `γ` to 1e-8 from
/// `Translation::bias` and `RotationAngle::bias` (measured 1.3e-9, 2.6e-9) and to 1e-6 for
/// the angle with the numeric default (see `check`), the second derivatives to the bound of
/// the built-ins, and the translation's `rate` equal to `Φ_q u` to round-off (1e-12).
#[test]
fn public_measures_give_analytic_derivatives() {
    let on = |rotation: bool, analytic_angle_gamma: bool| {
        fixture(false, |mb, i, j| {
            mb.add_constraint(OnMeasure {
                markers: [i, j],
                rotation: rotation.then(|| crate::RotationAngle::new(i, j)),
                analytic_angle_gamma,
            });
        })
    };
    for rotation in [false, true] {
        let model = on(rotation, false);
        let report = finite_differences(&model, 0, &motions(), 0.0);
        assert!(report.jacobian < 1e-8, "rotation {rotation}: {report:?}");
        let gamma_bound = if rotation { 1e-6 } else { 1e-8 };
        assert!(
            report.gamma < gamma_bound,
            "rotation {rotation}: {report:?}"
        );
        // The analytic angle bias: γ to 1e-8 as well.
        let exact = finite_differences(&on(rotation, true), 0, &motions(), 0.0);
        assert!(exact.max_error() < 1e-8, "rotation {rotation}: {exact:?}");
        let (h, g) = worst_hessian_error(&model, 0.0);
        assert!(
            h < HESSIAN_BOUND && g == 0.0,
            "rotation {rotation}: {h:e} {g:e}"
        );
        // The translation's rate against Φ_q u (the angle's `rate` is θ' only for z_j ∥ z_i).
        if !rotation {
            let states = motions();
            let kin: Vec<mbd_core::kinematics::BodyKin> = states
                .iter()
                .map(|b| {
                    mbd_core::kinematics::BodyKin::new(&b.reference, &b.q, &b.u[..3], &b.u[3..])
                })
                .collect();
            let ground = mbd_core::kinematics::BodyKin::ground();
            let k = mbd_core::kinematics::Kinematics::new(0.0, &model, &kin, &ground);
            let mut blocks = vec![0.0; 12];
            let c = &model.constraints()[0];
            c.jacobian(
                &k,
                &mut mbd_core::constraint::JacobianBlocks::new(1, &mut blocks),
            );
            let phi_q_u: f64 = (0..6)
                .map(|col| blocks[col] * states[0].u[col] + blocks[6 + col] * states[1].u[col])
                .sum();
            let rate = crate::Translation::new(c.markers()[0], c.markers()[1]).rate(&k);
            assert!((rate - phi_q_u).abs() < 1e-12, "{rate} vs {phi_q_u}");
        }
        println!("rotation {rotation}: {report:?}, analytic {exact:?}, hessian {h:e}");
    }
}
