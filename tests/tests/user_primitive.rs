//! The extension path: a primitive with only its residual (`examples::fixed_distance`), with
//! derivatives from the core's finite-difference defaults.

use examples::fixed_distance::FixedDistance;
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::constraint::{Constraint, JacobianBlocks};
use mbd_core::kinematics::{BodyKin, Kinematics};
use mbd_core::math::{Euler313, Frame, Mat3, Vec3};
use mbd_core::{MarkerId, ModelBuilder, Simulation, SimulationOptions};
use mbd_joints::Joint;
use tests::{mean_period, pendulum_period, zero_crossings};

/// The at-point primitive written as a user would: residual only.
struct ResidualOnlyAtPoint([MarkerId; 2]);

impl Constraint for ResidualOnlyAtPoint {
    fn name(&self) -> &str {
        "residual_only"
    }
    fn n_equations(&self) -> usize {
        3
    }
    fn markers(&self) -> &[MarkerId] {
        &self.0
    }
    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        let d = kin.marker(self.0[1]).origin() - kin.marker(self.0[0]).origin();
        phi.copy_from_slice(d.as_slice());
    }
}

/// The default (finite-difference) `Φ_q`, `Φ_t` and `γ` agree with the analytic ones of the
/// built-in spherical joint, on two moving, tilted bodies.
#[test]
fn default_derivatives_match_the_analytic_spherical_joint() {
    let mut mb = ModelBuilder::new();
    let a = mb.add_body(Body::new("a", 1.0, cuboid_inertia(1.0, 0.1, 0.2, 0.3)));
    let b = mb.add_body(Body::new("b", 1.0, cuboid_inertia(1.0, 0.3, 0.2, 0.1)));
    let tilt = |psi, theta, phi, o| Frame {
        origin: o,
        rotation: Euler313::new(psi, theta, phi).rotation(),
    };
    let i = mb.add_marker(
        "i",
        BodyRef::Body(a),
        tilt(0.3, 0.4, -0.2, Vec3::new(0.05, -0.02, 0.11)),
    );
    let j = mb.add_marker(
        "j",
        BodyRef::Body(b),
        tilt(-0.5, 1.1, 0.7, Vec3::new(-0.03, 0.08, 0.02)),
    );
    mb.add_constraint(Joint::spherical("analytic", i, j));
    mb.add_constraint(ResidualOnlyAtPoint([i, j]));
    let model = mb.build().unwrap();
    let r_ref = Euler313::new(0.2, 0.3, 0.4).matrix();
    let bodies = [
        BodyKin::new(
            &r_ref,
            &[0.1, -0.2, 0.3, 0.4, 1.2, -0.7],
            &[0.5, -0.3, 0.2],
            &[1.5, -2.0, 3.0],
        ),
        BodyKin::new(
            &Mat3::identity(),
            &[-0.3, 0.1, 0.05, -1.0, 2.0, 0.3],
            &[-0.2, 0.4, 0.1],
            &[-2.5, 1.0, 0.7],
        ),
    ];
    let ground = BodyKin::ground();
    let kin = Kinematics::new(0.4, &model, &bodies, &ground);
    let (mut ja, mut jn) = (vec![0.0; 36], vec![0.0; 36]);
    model.constraints()[0].jacobian(&kin, &mut JacobianBlocks::new(3, &mut ja));
    model.constraints()[1].jacobian(&kin, &mut JacobianBlocks::new(3, &mut jn));
    let jac_err = ja
        .iter()
        .zip(&jn)
        .fold(0.0f64, |m, (a, n)| m.max((a - n).abs()));
    let (mut ga, mut gn) = ([0.0; 3], [0.0; 3]);
    model.constraints()[0].acceleration_rhs(&kin, &mut ga);
    model.constraints()[1].acceleration_rhs(&kin, &mut gn);
    let gamma_err = ga
        .iter()
        .zip(&gn)
        .fold(0.0f64, |m, (a, n)| m.max((a - n).abs()));
    let mut pt = [1.0; 3];
    model.constraints()[1].phi_t(&kin, &mut pt);
    println!(
        "default vs analytic: Φ_q {jac_err:.2e}, γ {gamma_err:.2e} (γ scale {:.2e}), Φ_t {pt:?}",
        ga.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    );
    assert!(jac_err < 1e-8, "Φ_q differs by {jac_err}");
    assert!(gamma_err < 1e-6, "γ differs by {gamma_err}");
    assert!(pt.iter().all(|v| v.abs() < 1e-12));
}

/// A ball on a massless rod of length L (the user's fixed-distance primitive from the ball's
/// centre of mass to a ground pivot) released at 60°: its period is the point-mass
/// pendulum's `4 K(sin 30°) sqrt(L/g)` within 1e-6, the ball does not spin, and the distance
/// holds to 1e-8 m.
#[test]
fn user_fixed_distance_pendulum_has_the_point_mass_period() {
    let (l, g) = (0.8, 9.81);
    let theta0: f64 = 60f64.to_radians();
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, -g, 0.0));
    let ball = mb.add_body(
        Body::new("ball", 0.5, Mat3::identity() * 2e-4).at(Vec3::new(
            l * theta0.sin(),
            -l * theta0.cos(),
            0.0,
        )),
    );
    let pivot = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    let centre = mb.add_marker("ball.centre", BodyRef::Body(ball), Frame::identity());
    mb.add_constraint(FixedDistance::new("rod", pivot, centre, l).unwrap());
    let model = mb.build().unwrap();
    let mut sim = Simulation::new(
        &model,
        &SimulationOptions {
            rtol: 1e-10,
            ..Default::default()
        },
    )
    .unwrap();
    let (mut times, mut angle) = (vec![], vec![]);
    let mut length_err: f64 = 0.0;
    for k in 1..=5000 {
        sim.advance_to(k as f64 * 1e-3).unwrap();
        let p = sim.body(ball).position;
        times.push(sim.t());
        angle.push(p.x.atan2(-p.y));
        length_err = length_err.max((p.norm() - l).abs());
    }
    let period = mean_period(&zero_crossings(&times, &angle, -1.0)).unwrap();
    let exact = pendulum_period((g / l).sqrt(), theta0);
    let err = (period / exact - 1.0).abs();
    let spin = sim.body(ball).angular_velocity.norm();
    println!(
        "fixed-distance pendulum: period {period:.9} s, exact {exact:.9} s, rel. error {err:.2e}; |ω_ball| {spin:.1e}; length error {length_err:.1e} m; {:?}",
        sim.statistics()
    );
    assert!(err < 1e-6, "period {period} vs {exact}");
    assert!(spin < 1e-9, "the ball spins at {spin} rad/s");
    assert!(length_err < 1e-8, "length error {length_err}");
}

#[test]
fn fixed_distance_refuses_a_non_positive_length() {
    let e = FixedDistance::new("rod", MarkerId(0), MarkerId(1), 0.0)
        .err()
        .unwrap();
    assert!(e.contains("must be positive"), "{e}");
}
