//! Bad input is refused with a clear message in the model's own terms, never a panic; a
//! model that cannot be assembled names the constraints at fault.

use mbd_core::assembly::AssemblyError;
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::dae::Dae;
use mbd_core::ida::DaeProblem;
use mbd_core::math::{Frame, Mat3, Vec3};
use mbd_core::{ModelBuilder, ModelError, Simulation, SimulationError, SimulationOptions};
use mbd_joints::Joint;

fn message(e: &impl std::fmt::Display) -> String {
    e.to_string()
}

#[test]
fn negative_mass_is_refused_with_the_body_name() {
    let mut mb = ModelBuilder::new();
    mb.add_body(Body::new("piston", -0.65, Mat3::identity()));
    let err = mb.build().err().expect("refused");
    assert!(matches!(err, ModelError::InvalidBody { .. }));
    let m = message(&err);
    assert!(
        m.contains("\"piston\"") && m.contains("mass must be positive"),
        "{m}"
    );
}

#[test]
fn inertia_not_positive_definite_is_refused() {
    let mut mb = ModelBuilder::new();
    let mut j = Mat3::from_diagonal(&Vec3::new(1.0, 1.0, 1.0));
    j[(0, 2)] = 1.5;
    j[(2, 0)] = 1.5;
    mb.add_body(Body::new("web", 2.5, j));
    let m = message(&mb.build().err().expect("refused"));
    assert!(
        m.contains("\"web\"") && m.contains("not positive definite"),
        "{m}"
    );
}

#[test]
fn joint_on_a_missing_marker_names_it_and_suggests() {
    let mut mb = ModelBuilder::new();
    let crank = mb.add_body(Body::new("crank", 4.2, cuboid_inertia(4.2, 0.1, 0.1, 0.05)));
    mb.add_marker("crank.axis", BodyRef::Body(crank), Frame::identity());
    let err = mb
        .marker_id("joint \"main_bearing\"", "crank.axs")
        .unwrap_err();
    let m = message(&err);
    assert_eq!(
        m,
        "joint \"main_bearing\" refers to unknown marker \"crank.axs\" (did you mean \"crank.axis\"?)"
    );
    let far = mb
        .marker_id("joint \"main_bearing\"", "flywheel.face")
        .err()
        .unwrap();
    assert!(!message(&far).contains("did you mean"), "{}", message(&far));
}

#[test]
fn duplicate_and_self_referencing_elements_are_refused() {
    let mut mb = ModelBuilder::new();
    let a = mb.add_body(Body::new("a", 1.0, Mat3::identity()));
    mb.add_body(Body::new("a", 1.0, Mat3::identity()));
    let _ = a;
    assert!(message(&mb.build().err().unwrap()).contains("body name \"a\" is used twice"));

    let mut mb = ModelBuilder::new();
    let a = mb.add_body(Body::new("a", 1.0, Mat3::identity()));
    let m1 = mb.add_marker("a.1", BodyRef::Body(a), Frame::identity());
    let m2 = mb.add_marker("a.2", BodyRef::Body(a), Frame::at(Vec3::x()));
    mb.add_constraint(Joint::spherical("loop", m1, m2));
    let m = message(&mb.build().err().unwrap());
    assert!(m.contains("\"loop\" constrains nothing"), "{m}");
}

/// A door on two hinges about the same axis: the second hinge's equations repeat the first's.
#[test]
fn redundant_hinges_are_named() {
    let mut mb = ModelBuilder::new();
    let door = mb.add_body(
        Body::new("door", 20.0, cuboid_inertia(20.0, 0.8, 0.04, 2.0)).at(Vec3::new(0.4, 0.0, 0.0)),
    );
    for (k, z) in [(1, -0.8), (2, 0.8)] {
        let f = Frame::at(Vec3::new(0.0, 0.0, z));
        let g = mb.add_marker(format!("frame.hinge{k}"), BodyRef::Ground, f);
        let d = mb.add_marker_global(format!("door.hinge{k}"), BodyRef::Body(door), f);
        mb.add_constraint(Joint::revolute(format!("hinge{k}"), g, d));
    }
    let model = mb.build().unwrap();
    let err = Simulation::new(&model, &SimulationOptions::default())
        .err()
        .expect("refused");
    let SimulationError::Assembly {
        source: AssemblyError::Redundant { constraints, .. },
        ..
    } = &err
    else {
        panic!("expected redundancy, got {err}");
    };
    assert_eq!(constraints, &["hinge2".to_string()]);
    assert!(message(&err).contains("\"hinge2\" (equation 1)"), "{err}");
}

/// Two pins 1 m apart on ground, and a 0.5 m link between them: no configuration exists.
#[test]
fn impossible_assembly_names_the_failing_constraints() {
    let mut mb = ModelBuilder::new();
    let link = mb.add_body(
        Body::new("link", 1.0, cuboid_inertia(1.0, 0.5, 0.02, 0.02)).at(Vec3::new(0.25, 0.0, 0.0)),
    );
    let g1 = mb.add_marker("ground.a", BodyRef::Ground, Frame::identity());
    let g2 = mb.add_marker(
        "ground.b",
        BodyRef::Ground,
        Frame::at(Vec3::new(1.0, 0.0, 0.0)),
    );
    let l1 = mb.add_marker(
        "link.a",
        BodyRef::Body(link),
        Frame::at(Vec3::new(-0.25, 0.0, 0.0)),
    );
    let l2 = mb.add_marker(
        "link.b",
        BodyRef::Body(link),
        Frame::at(Vec3::new(0.25, 0.0, 0.0)),
    );
    mb.add_constraint(Joint::spherical("pin_a", g1, l1));
    mb.add_constraint(Joint::spherical("pin_b", g2, l2));
    let model = mb.build().unwrap();
    let err = Simulation::new(&model, &SimulationOptions::default())
        .err()
        .expect("refused");
    let m = message(&err);
    assert!(
        m.contains("cannot be assembled") && m.contains("pin_"),
        "{m}"
    );
}

/// A pendulum whose user states a velocity the joint forbids.
#[test]
fn inconsistent_stated_velocity_is_reported() {
    let mut mb = ModelBuilder::new();
    let bob = mb.add_body(
        Body::new("bob", 1.0, Mat3::identity() * 1e-3)
            .at(Vec3::new(0.0, -1.0, 0.0))
            .with_velocity(Vec3::new(0.0, 1.0, 0.0)),
    );
    let g = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    let b = mb.add_marker_global("bob.pivot", BodyRef::Body(bob), Frame::identity());
    mb.add_constraint(Joint::spherical("pivot", g, b));
    let model = mb.build().unwrap();
    let err = Simulation::new(&model, &SimulationOptions::default())
        .err()
        .expect("refused");
    let m = message(&err);
    assert!(
        m.contains("stated initial velocities violate") && m.contains("\"pivot\""),
        "{m}"
    );
}

/// The three-stage initial state satisfies every residual equation of the DAE.
#[test]
fn consistent_initial_state_zeroes_the_residual() {
    let p = examples::slider_crank::SliderCrank::default();
    for drive in [
        examples::slider_crank::Drive::Free,
        examples::slider_crank::Drive::ConstantSpeed,
    ] {
        let (model, _) = p.build(drive).unwrap();
        let mut dae = Dae::new(&model, 0.5);
        let (y, yp) = dae.consistent_initial_state(0.0).unwrap();
        let mut r = vec![0.0; y.len()];
        dae.residual(0.0, &y, &yp, &mut r).unwrap();
        let worst = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(worst < 1e-10, "{drive:?}: largest residual {worst:e}");
    }
}

/// A constraint on one marker of one body is a real constraint (a point held at a height);
/// one that reads no marker is refused by name.
#[test]
fn one_marker_constraints_are_accepted_and_markerless_ones_refused() {
    use mbd_core::MarkerId;
    use mbd_core::constraint::Constraint;
    use mbd_core::kinematics::Kinematics;
    struct Height(Vec<MarkerId>);
    impl Constraint for Height {
        fn name(&self) -> &str {
            "height"
        }
        fn n_equations(&self) -> usize {
            1
        }
        fn markers(&self) -> &[MarkerId] {
            &self.0
        }
        fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
            phi[0] = kin.marker(self.0[0]).origin().z - 0.5;
        }
    }
    let mut mb = ModelBuilder::new();
    let b = mb.add_body(Body::new("puck", 1.0, Mat3::identity()).at(Vec3::new(0.0, 0.0, 0.4)));
    let m = mb.add_marker("puck.centre", BodyRef::Body(b), Frame::identity());
    mb.add_constraint(Height(vec![m]));
    let model = mb.build().unwrap();
    let sim = Simulation::new(&model, &SimulationOptions::default()).unwrap();
    assert!(
        (sim.body(b).position.z - 0.5).abs() < 1e-12,
        "assembled onto the plane"
    );
    let mut mb = ModelBuilder::new();
    mb.add_body(Body::new("puck", 1.0, Mat3::identity()));
    mb.add_constraint(Height(vec![]));
    let m = message(&mb.build().err().unwrap());
    assert!(m.contains("\"height\" reads no marker"), "{m}");
}
