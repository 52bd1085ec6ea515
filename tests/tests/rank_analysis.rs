//! The rank analysis of `mbd check` and of the start of every run (`mbd_core::assembly`):
//! one sparse elimination for every size, which names the redundant equations.

use examples::chain::{ChainJoint, pendulum_chain};
use mbd_core::assembly::check;
use mbd_core::body::BodyRef;
use mbd_core::math::{Frame, Vec3};
use mbd_joints::Joint;

/// The all-revolute four-bar (`examples/models/four_bar.ron` with its in-line pin made a
/// revolute): 20 joint equations and the crank drive, rank 18, and the last joint's three
/// equations named, as the dense Gram-Schmidt test named them (`mbd-cli/tests/cli.rs`
/// checks the message).
#[test]
fn the_redundant_four_bar_is_named() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/models/four_bar.ron");
    let text = std::fs::read_to_string(file).unwrap();
    let text = text.replace("InLine(name: \"c\"", "Revolute(name: \"c\"");
    let loaded =
        mbd_model::load_str(&text, "four_bar_revolutes.ron", &mbd_model::Registry::new()).unwrap();
    let r = check(&loaded.model, 0.0);
    assert_eq!((r.n_equations, r.rank, r.dof), (21, 18, 0));
    assert_eq!(
        r.redundant_equations,
        [
            "\"d\" (equation 3)",
            "\"d\" (equation 4)",
            "\"d\" (equation 5)"
        ]
    );
}

/// A chain of 2000 revolute links (10 000 equations on 12 000 coordinates): `check`
/// completes with rank 10 000 and 2000 freedoms, nothing redundant. The dense SVD it used
/// would have needed 10 000 × 12 000 × 8 bytes = 0.96 GB for the matrix alone.
#[test]
fn a_chain_of_2000_links_is_checked_sparsely() {
    let model = pendulum_chain(2000, ChainJoint::Revolute).unwrap();
    let r = check(&model, 0.0);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    assert_eq!((r.n_equations, r.rank, r.dof), (10_000, 10_000, 2000));
    assert!(r.redundant_equations.is_empty());
    assert!(r.position_residual < 1e-12, "{}", r.position_residual);
}

/// A spherical chain of 800 links (the size where the old start switched from dense
/// Gram-Schmidt to unnamed sparse normal equations): three freedoms per link.
#[test]
fn a_spherical_chain_has_three_freedoms_per_link() {
    let model = pendulum_chain(800, ChainJoint::Spherical).unwrap();
    let r = check(&model, 0.0);
    assert!(r.outcome.is_ok(), "{:?}", r.outcome);
    assert_eq!((r.n_equations, r.rank, r.dof), (2400, 2400, 2400));
}

/// A large model's redundant equations are named too (the old path above its size limit
/// said "some of the N equations"): a chain of 1000 revolute links whose link 500 is held by
/// a second, identical revolute joint; its five equations repeat the first one's.
#[test]
fn redundant_equations_of_a_large_model_are_named() {
    // The chain of `examples::chain` with one joint doubled.
    let (len, mass) = (0.1, 0.1);
    let mut mb = mbd_core::ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, -9.81, 0.0));
    let mut previous = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    for k in 0..1000 {
        let link = mb.add_body(
            mbd_core::Body::new(
                format!("link{k}"),
                mass,
                mbd_core::body::cuboid_inertia(mass, len, 0.01, 0.01),
            )
            .at(Vec3::new(len * (k as f64 + 0.5), 0.0, 0.0)),
        );
        let start = mb.add_marker(
            format!("link{k}.start"),
            BodyRef::Body(link),
            Frame::at(Vec3::new(-0.5 * len, 0.0, 0.0)),
        );
        mb.add_constraint(Joint::revolute(format!("joint{k}"), previous, start));
        if k == 500 {
            mb.add_constraint(Joint::revolute("double", previous, start));
        }
        previous = mb.add_marker(
            format!("link{k}.end"),
            BodyRef::Body(link),
            Frame::at(Vec3::new(0.5 * len, 0.0, 0.0)),
        );
    }
    let r = check(&mb.build().unwrap(), 0.0);
    assert_eq!((r.n_equations, r.rank, r.dof), (5005, 5000, 1000));
    let expected: Vec<String> = (1..=5)
        .map(|k| format!("\"double\" (equation {k})"))
        .collect();
    assert_eq!(r.redundant_equations, expected);
    assert!(r.outcome.is_err());
}
