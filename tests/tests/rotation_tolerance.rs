//! Per-body rotation tolerances (`RotationTolerance::BodySize`): the factors follow the
//! bodies' sizes, and a chain of small links integrated with them stays on a tight
//! reference while its Newton iteration needs far fewer matrices.

use examples::chain::{ChainJoint, pendulum_chain};
use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::dae::Dae;
use mbd_core::math::{Frame, Vec3};
use mbd_core::simulation::body_sizes;
use mbd_core::{
    BodyId, MAX_ROTATION_FACTOR, ModelBuilder, RotationTolerance, Simulation, SimulationOptions,
    Tolerances,
};
use mbd_joints::Joint;

/// A 0.1 m link on a revolute joint to ground (markers at its ends), a markerless cuboid far
/// from it, and a bead far smaller than the model: the link's size is its half length, the
/// cuboid's its largest radius of gyration, the bead's factor stops at
/// `MAX_ROTATION_FACTOR`; only the bodies' angle and Euler-rate tolerances change, each by
/// its body's factor.
#[test]
fn body_size_factors_follow_the_bodies() {
    let mut mb = ModelBuilder::new();
    let link = mb.add_body(Body::new("link", 0.1, cuboid_inertia(0.1, 0.1, 0.01, 0.01)));
    let pivot = mb.add_marker(
        "ground.pivot",
        BodyRef::Ground,
        Frame::at(Vec3::new(-0.05, 0.0, 0.0)),
    );
    let a = mb.add_marker(
        "link.a",
        BodyRef::Body(link),
        Frame::at(Vec3::new(-0.05, 0.0, 0.0)),
    );
    mb.add_marker(
        "link.b",
        BodyRef::Body(link),
        Frame::at(Vec3::new(0.05, 0.0, 0.0)),
    );
    mb.add_constraint(Joint::revolute("pivot", pivot, a));
    let block = mb.add_body(
        Body::new("block", 2.0, cuboid_inertia(2.0, 0.3, 0.2, 0.1)).at(Vec3::new(2.0, 0.0, 0.0)),
    );
    let bead = mb.add_body(
        Body::new("bead", 1e-3, cuboid_inertia(1e-3, 3e-5, 3e-5, 3e-5))
            .at(Vec3::new(0.0, 1.0, 0.0)),
    );
    let model = mb.build().unwrap();
    let sizes = body_sizes(&model);
    // The link: its markers (0.05 m) beyond its radius of gyration (0.029 m).
    assert!((sizes[link.0] - 0.05).abs() < 1e-15, "{sizes:?}");
    // The block: sqrt(J_max / m) = sqrt((0.3² + 0.2²) / 12) m.
    let gyration = ((0.09f64 + 0.04) / 12.0).sqrt();
    assert!((sizes[block.0] - gyration).abs() < 1e-12, "{sizes:?}");

    let l = model.length_scale();
    let factors = RotationTolerance::BodySize.factors(&model);
    assert!(
        (factors[link.0] - l / 0.05).abs() < 1e-9 * l,
        "{factors:?}, L = {l}"
    );
    assert!(
        (factors[block.0] - l / gyration).abs() < 1e-9 * l,
        "{factors:?}"
    );
    assert!(l / sizes[bead.0] > MAX_ROTATION_FACTOR, "{sizes:?}");
    assert_eq!(factors[bead.0], MAX_ROTATION_FACTOR);
    assert_eq!(RotationTolerance::Model.factors(&model), vec![1.0; 3]);

    let mut dae = Dae::new(&model, 0.5);
    let (y, yp) = dae.consistent_initial_state(0.0).unwrap();
    let tol = Tolerances::for_state(&model, &y, &yp, 1e-6);
    let same = tol.vector(&dae, RotationTolerance::Model);
    let scaled = tol.vector(&dae, RotationTolerance::BodySize);
    let layout = dae.layout();
    assert!(!layout.lambda().is_empty() && !layout.mu().is_empty());
    let mut expected = same.clone();
    for (b, f) in factors.iter().enumerate() {
        let (q, u) = (layout.q(b), layout.u(b));
        for i in (q.start + 3..q.end).chain(u.start + 3..u.end) {
            expected[i] *= f;
        }
    }
    for (i, (s, e)) in scaled.iter().zip(&expected).enumerate() {
        assert!(
            (s - e).abs() <= 1e-15 * e,
            "unknown {i}: {s:e}, expected {e:e}"
        );
    }
}

/// Positions of every link of a 20-link chain after 0.5 s.
fn chain_positions(options: &SimulationOptions) -> (Vec<Vec3>, mbd_core::ida::Statistics) {
    let model = pendulum_chain(20, ChainJoint::Revolute).unwrap();
    let mut sim = Simulation::new(&model, options).unwrap();
    sim.advance_to(0.5).unwrap();
    let p = (0..20).map(|b| sim.body(BodyId(b)).position).collect();
    (p, sim.statistics())
}

/// A 20-link chain (2 m of 0.1 m links) falling for 0.5 s, at rtol 1e-6 (position tolerance
/// `rtol L` = 2e-6 m). Against a reference at rtol 1e-9, measured: every link within
/// 5.4e-5 m with the body-size tolerances, 9.5e-6 m with the model's. The bound, 1e-4 m
/// (5e-5 of the chain's length), holds both with a factor of two; a body-size rule that
/// loosened the positions too leaves it. And the point of the rule, which a rule scaled the
/// wrong way (tighter) fails: fewer iteration matrices (measured 41 against 62). (The steps
/// are now 249 against 191 and not asserted: with IDA's own Newton test, before
/// `NEWTON_RATE_FLOOR`, the model's tolerances took 354 steps, the body-size ones 250.)
#[test]
fn body_size_tolerances_keep_a_chain_on_its_reference() {
    let reference = chain_positions(&SimulationOptions {
        rtol: 1e-9,
        ..Default::default()
    })
    .0;
    let deviation = |p: &[Vec3]| {
        p.iter()
            .zip(&reference)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).norm()))
    };
    let (model_p, model_s) = chain_positions(&SimulationOptions::default());
    let (body_p, body_s) = chain_positions(&SimulationOptions {
        rotation_tolerance: RotationTolerance::BodySize,
        ..Default::default()
    });
    let (dm, db) = (deviation(&model_p), deviation(&body_p));
    println!(
        "deviation from rtol 1e-9: model {dm:.2e} m ({} steps, {} matrices), body size {db:.2e} m ({} steps, {} matrices)",
        model_s.steps, model_s.jacobian_evals, body_s.steps, body_s.jacobian_evals
    );
    assert!(db < 1e-4, "body-size tolerances {db:e} m off the reference");
    assert!(dm < 1e-4, "model tolerances {dm:e} m off the reference");
    assert!(body_s.jacobian_evals < model_s.jacobian_evals);
}
