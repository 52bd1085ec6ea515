//! The derivatives of both primitives against the public checker of `mbd_joints::check`.

use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Euler313, Frame, Vec3};
use mbd_core::{Model, ModelBuilder};
use mbd_joints::check::{BodyMotion, finite_differences, hessian_differences};
use user_primitives::{OnCircle, Rack};

/// A marker frame with an offset origin and tilted axes.
fn tilted(psi: f64, theta: f64, phi: f64, origin: Vec3) -> Frame {
    Frame {
        origin,
        rotation: Euler313::new(psi, theta, phi).rotation(),
    }
}

/// Three bodies in general position: a housing, a pinion, a rack.
fn three_bodies(mb: &mut ModelBuilder) -> [BodyRef; 3] {
    let a = mb.add_body(Body::new("a", 1.0, cuboid_inertia(1.0, 0.1, 0.2, 0.3)));
    let b = mb.add_body(Body::new("b", 2.0, cuboid_inertia(2.0, 0.3, 0.2, 0.1)));
    let c = mb.add_body(Body::new("c", 1.5, cuboid_inertia(1.5, 0.2, 0.1, 0.3)));
    [BodyRef::Body(a), BodyRef::Body(b), BodyRef::Body(c)]
}

/// States in general position and motion (θ well away from 0 and π, rates of a few rad/s),
/// the second with a reference rotation on two bodies, as a run's re-based state has.
fn states() -> [Vec<BodyMotion>; 2] {
    let first = vec![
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
        BodyMotion::new(
            [0.2, 0.3, -0.1, 2.2, 0.9, 1.1],
            [0.3, 0.1, -0.4, 0.8, -1.5, -2.0],
            [0.5, -1.0, 2.0, -2.0, 1.0, 3.0],
        ),
    ];
    let mut turned = first.clone();
    turned[0] = turned[0].with_reference(Euler313::new(0.7, 2.9, -1.3).matrix());
    turned[2] = turned[2].with_reference(Euler313::new(-0.4, 0.6, 2.0).matrix());
    [first, turned]
}

/// The worst Hessian error relative to the largest entry (at least 1) over `states()`.
fn hessian_error(model: &Model) -> f64 {
    states()
        .iter()
        .map(|s| {
            let r = hessian_differences(model, 0, s, 0.3).expect("the primitive gives one");
            assert_eq!(r.phi_t_gradient, 0.0);
            r.hessian / r.hessian_scale.max(1.0)
        })
        .fold(0.0, f64::max)
}

/// The point on a circle with all derivatives analytic: `Φ_q` and `γ` to 1e-8 absolute
/// (the checker's own differences carry about 1e-10 and a few 1e-9), the second
/// derivatives to 1e-8 of their largest entry (central differences of `Φ_q` with step 1e-5:
/// about 1e-11).
#[test]
fn on_circle_derivatives_are_analytic() {
    let mut mb = ModelBuilder::new();
    let [a, b, _] = three_bodies(&mut mb);
    let centre = mb.add_marker(
        "a.ring",
        a,
        tilted(0.3, 0.4, -0.2, Vec3::new(0.05, -0.02, 0.11)),
    );
    let point = mb.add_marker(
        "b.bead",
        b,
        tilted(-0.5, 1.1, 0.7, Vec3::new(-0.03, 0.08, 0.02)),
    );
    mb.add_constraint(OnCircle::new("wire", centre, point, 0.4).unwrap());
    let model = mb.build().unwrap();
    for s in states() {
        let report = finite_differences(&model, 0, &s, 0.3);
        println!("on_circle: {report:?}");
        assert!(report.max_error() < 1e-8, "{report:?}");
    }
    let h = hessian_error(&model);
    println!("on_circle: Hessian {h:.1e}");
    assert!(h < 1e-8, "{h:e}");
}

/// The rack on joint coordinates: `Φ_q` analytic to 1e-8; `γ`, left to the numeric default,
/// to 1e-6 (two second differences against each other: see `mbd_joints::check`); the second
/// derivatives to 1e-8 of their largest entry.
#[test]
fn rack_derivatives_with_numeric_acceleration_term() {
    let mut mb = ModelBuilder::new();
    let [a, b, c] = three_bodies(&mut mb);
    let axle = mb.add_marker(
        "a.axle",
        a,
        tilted(0.3, 0.4, -0.2, Vec3::new(0.05, -0.02, 0.11)),
    );
    let hub = mb.add_marker(
        "b.hub",
        b,
        tilted(0.2, 0.5, 0.1, Vec3::new(-0.03, 0.08, 0.02)),
    );
    let rail = mb.add_marker(
        "a.rail",
        a,
        tilted(-0.5, 1.1, 0.7, Vec3::new(0.02, 0.04, -0.06)),
    );
    let shoe = mb.add_marker(
        "c.shoe",
        c,
        tilted(1.0, 0.7, -0.4, Vec3::new(0.01, -0.05, 0.03)),
    );
    mb.add_constraint(Rack::new("mesh", (axle, hub), (rail, shoe), 0.04, 0.3, 0.1).unwrap());
    let model = mb.build().unwrap();
    for s in states() {
        let report = finite_differences(&model, 0, &s, 0.3);
        println!("rack: {report:?}");
        assert!(report.jacobian < 1e-8 && report.phi_t == 0.0, "{report:?}");
        assert!(report.gamma < 1e-6, "{report:?}");
    }
    let h = hessian_error(&model);
    println!("rack: Hessian {h:.1e}");
    assert!(h < 1e-8, "{h:e}");
}
