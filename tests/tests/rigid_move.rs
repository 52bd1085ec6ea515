//! `Simulation::move_rigidly`: a set of bodies moved at once as one rigid whole.
//!
//! In free space (no gravity, no force on the bodies) the equations of motion are invariant
//! under a rotation, a translation and a Galilean boost, so a mechanism moved by them at
//! `t₀` must go on exactly as the unmoved one, moved: `r(t) = c + δ + R (r_ref(t) − c) +
//! Δv (t − t₀)`, `A(t) = R A_ref(t)`.

use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Frame, Mat3, Rot3, Vec3};
use mbd_core::{
    BodyId, Model, ModelBuilder, RigidMove, Simulation, SimulationError, SimulationOptions,
};
use mbd_joints::Joint;

const T0: f64 = 0.3; // s, the move
const T1: f64 = 1.3; // s, the comparison

/// Two 0.4 m rods joined end to end by a revolute joint about their common z, tumbling in
/// free space (no gravity): rod a spinning about all three axes, rod b folding about the
/// joint.
fn tumbling_pair() -> Model {
    let mut mb = ModelBuilder::new();
    let inertia = cuboid_inertia(0.8, 0.4, 0.03, 0.02);
    let a = mb.add_body(
        Body::new("a", 0.8, inertia)
            .at(Vec3::new(0.2, 0.0, 0.0))
            .with_velocity(Vec3::new(0.1, 0.05, 0.0))
            .with_angular_velocity(Vec3::new(0.3, 1.0, 2.0)),
    );
    let b = mb.add_body(
        Body::new("b", 0.8, inertia)
            .at(Vec3::new(0.6, 0.0, 0.0))
            .with_velocity(Vec3::new(0.1, 0.25, -0.4))
            .with_angular_velocity(Vec3::new(0.3, 1.0, -1.0)),
    );
    let ja = mb.add_marker(
        "a.tip",
        BodyRef::Body(a),
        Frame::at(Vec3::new(0.2, 0.0, 0.0)),
    );
    let jb = mb.add_marker(
        "b.root",
        BodyRef::Body(b),
        Frame::at(Vec3::new(-0.2, 0.0, 0.0)),
    );
    mb.add_constraint(Joint::revolute("hinge", ja, jb));
    mb.build().unwrap()
}

fn options() -> SimulationOptions {
    SimulationOptions {
        rtol: 1e-10,
        ..Default::default()
    }
}

fn the_move() -> RigidMove {
    RigidMove {
        about: Vec3::new(0.2, 0.1, 0.0),
        rotation: Rot3::from_axis_angle(
            &nalgebra::Unit::new_normalize(Vec3::new(1.0, 1.0, 0.5)),
            0.4,
        ),
        translation: Vec3::new(0.5, -0.2, 0.1),
        velocity: Vec3::new(0.05, 0.02, -0.01),
        angular_velocity: Vec3::zeros(),
    }
}

/// Position (m) and orientation of both bodies.
fn poses(sim: &Simulation) -> Vec<(Vec3, Mat3)> {
    (0..2)
        .map(|b| {
            let s = sim.body(BodyId(b));
            (s.position, *s.orientation.matrix())
        })
        .collect()
}

/// Moved at t₀, the pair is where the formula puts it at once (to round-off) and 1 s later
/// (to the integration error: both runs at rtol 1e-10, 1e-8 m and 1e-8 allowed), with its
/// hinge closed.
#[test]
fn a_moved_free_mechanism_goes_on_as_the_unmoved_one_moved() {
    let model = tumbling_pair();
    let m = the_move();
    let rot = *m.rotation.matrix();
    let moved = |r: Vec3| m.about + m.translation + rot * (r - m.about);

    let mut reference = Simulation::new(&model, &options()).unwrap();
    reference.advance_to(T0).unwrap();
    let before = poses(&reference);
    let velocities: Vec<Vec3> = (0..2).map(|b| reference.body(BodyId(b)).velocity).collect();
    reference.advance_to(T1).unwrap();
    let expected = poses(&reference);

    let mut sim = Simulation::new(&model, &options()).unwrap();
    sim.advance_to(T0).unwrap();
    sim.move_rigidly(&[BodyId(0), BodyId(1)], &m).unwrap();
    for (b, (r, a)) in before.iter().enumerate() {
        let s = sim.body(BodyId(b));
        assert!(
            (s.position - moved(*r)).norm() < 1e-12,
            "body {b} at {}",
            s.position
        );
        assert!(
            (s.orientation.matrix() - rot * a).norm() < 1e-12,
            "body {b}"
        );
        let v = rot * velocities[b] + m.velocity;
        assert!(
            (s.velocity - v).norm() < 1e-10,
            "body {b}: v = {}",
            s.velocity
        );
    }
    assert!(sim.constraint_violation() < 1e-12);
    sim.advance_to(T1).unwrap();
    for (b, (r, a)) in expected.iter().enumerate() {
        let s = sim.body(BodyId(b));
        let want = moved(*r) + m.velocity * (T1 - T0);
        let (dr, da) = (
            (s.position - want).norm(),
            (s.orientation.matrix() - rot * a).norm(),
        );
        assert!(
            dr < 1e-8 && da < 1e-8,
            "body {b}: {dr:.1e} m, {da:.1e} off at t1"
        );
    }
}

/// A 0.5 m rod on a revolute joint about global z at the origin, turning at `omega` rad/s.
fn rod_on_pivot(omega: f64) -> Model {
    let mut mb = ModelBuilder::new();
    let rod = mb.add_body(
        Body::new("rod", 1.0, cuboid_inertia(1.0, 0.5, 0.03, 0.03))
            .at(Vec3::new(0.25, 0.0, 0.0))
            .with_angular_velocity(Vec3::new(0.0, 0.0, omega)),
    );
    let g = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    let r = mb.add_marker(
        "rod.pivot",
        BodyRef::Body(rod),
        Frame::at(Vec3::new(-0.25, 0.0, 0.0)),
    );
    mb.add_constraint(Joint::revolute("pivot", g, r));
    mb.build().unwrap()
}

/// A rod on a revolute joint to ground cannot be moved alone: the error names the joint,
/// and the run goes on from the state before the call.
#[test]
fn a_move_that_breaks_a_joint_is_refused_and_changes_nothing() {
    let model = rod_on_pivot(2.0);
    let mut sim = Simulation::new(&model, &options()).unwrap();
    sim.advance_to(0.5).unwrap();
    let before = sim.body(BodyId(0));
    let shift = RigidMove {
        translation: Vec3::new(0.0, 0.0, 1e-3),
        ..the_move()
    };
    match sim.move_rigidly(&[BodyId(0)], &shift) {
        Err(SimulationError::BrokenConstraint {
            constraint,
            residual,
            ..
        }) => {
            assert_eq!(constraint, "pivot");
            assert!(residual > 1e-4, "residual {residual:e}");
        }
        other => panic!("expected BrokenConstraint, got {other:?}"),
    }
    let after = sim.body(BodyId(0));
    assert_eq!(before.position, after.position);
    assert_eq!(before.orientation, after.orientation);
    // Spinning at 2 rad/s about the pivot: at t = 1.5 s the rod points at 3 rad.
    sim.advance_to(1.5).unwrap();
    let p = sim.body(BodyId(0)).position;
    let angle = p.y.atan2(p.x);
    assert!((angle - 3.0).abs() < 1e-6, "angle {angle}");
}

/// A move that keeps every joint closed in position but not in velocity (a spin about an
/// axis the ground revolute does not allow) is refused too.
#[test]
fn a_move_that_breaks_a_joint_in_velocity_is_refused() {
    let model = rod_on_pivot(0.0);
    let mut sim = Simulation::new(&model, &options()).unwrap();
    sim.advance_to(0.1).unwrap();
    let spin = |w: Vec3| RigidMove {
        about: Vec3::zeros(),
        rotation: Rot3::from_axis_angle(&Vec3::z_axis(), 0.3),
        translation: Vec3::zeros(),
        velocity: Vec3::zeros(),
        angular_velocity: w,
    };
    let err = sim.move_rigidly(&[BodyId(0)], &spin(Vec3::new(0.5, 0.0, 0.0)));
    assert!(
        matches!(&err, Err(SimulationError::BrokenConstraint { constraint, .. }) if constraint == "pivot"),
        "{err:?}"
    );
    // About the joint's own axis, at its own point: allowed.
    sim.move_rigidly(&[BodyId(0)], &spin(Vec3::new(0.0, 0.0, 0.5)))
        .unwrap();
    sim.advance_to(1.1).unwrap();
    let p = sim.body(BodyId(0)).position;
    let angle = p.y.atan2(p.x);
    assert!((angle - 0.8).abs() < 1e-6, "angle {angle}");
}

/// With an added spin every body gets the rigid velocity field of the move at once:
/// `ω' = R ω + Δω`, `v' = R v + Δv + Δω × (r' − c − δ)` (to round-off), the hinge still
/// closed in velocity; a body listed twice or one the model does not have is refused.
#[test]
fn a_move_with_spin_gives_every_body_the_rigid_velocity_field() {
    let model = tumbling_pair();
    let mut sim = Simulation::new(&model, &options()).unwrap();
    sim.advance_to(T0).unwrap();
    let m = RigidMove {
        angular_velocity: Vec3::new(0.2, -0.1, 0.3),
        ..the_move()
    };
    let rot = *m.rotation.matrix();
    let before: Vec<_> = (0..2).map(|b| sim.body(BodyId(b))).collect();
    for bad in [&[BodyId(0), BodyId(0)][..], &[BodyId(2)][..]] {
        let err = sim.move_rigidly(bad, &m);
        assert!(
            matches!(err, Err(SimulationError::IllegalMove { .. })),
            "{err:?}"
        );
    }
    sim.move_rigidly(&[BodyId(0), BodyId(1)], &m).unwrap();
    let centre = m.about + m.translation;
    for (b, s0) in before.iter().enumerate() {
        let s = sim.body(BodyId(b));
        let omega = rot * s0.angular_velocity + m.angular_velocity;
        let v = rot * s0.velocity + m.velocity + m.angular_velocity.cross(&(s.position - centre));
        assert!(
            (s.angular_velocity - omega).norm() < 1e-10,
            "body {b}: ω = {}",
            s.angular_velocity
        );
        assert!(
            (s.velocity - v).norm() < 1e-10,
            "body {b}: v = {}",
            s.velocity
        );
    }
    sim.advance_to(T1).unwrap();
    assert!(sim.constraint_violation() < 1e-8);
}
