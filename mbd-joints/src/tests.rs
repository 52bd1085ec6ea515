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
        BodyMotion {
            q: [0.1, -0.2, 0.3, 0.4, 1.2, -0.7],
            u: [0.5, -0.3, 0.2, 1.5, -2.0, 3.0],
            a: [1.0, 2.0, -3.0, 4.0, -5.0, 6.0],
        },
        BodyMotion {
            q: [-0.3, 0.1, 0.05, -1.0, 2.0, 0.3],
            u: [-0.2, 0.4, 0.1, -2.5, 1.0, 0.7],
            a: [-2.0, 1.0, 0.5, 3.0, 2.0, -1.0],
        },
    ]
}

#[test]
fn joint_jacobians_match_finite_differences() {
    use JointKind::*;
    for kind in [
        Spherical,
        Universal,
        Revolute,
        Cylindrical,
        Translational,
        Planar,
        Fixed,
    ] {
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
