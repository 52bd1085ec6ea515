//! The pendulum chain of `shared/BENCHMARKS.md` (scaling case): `n` identical links, each a
//! uniform cuboid 0.1 x 0.01 x 0.01 m of 0.1 kg, link k spanning x = 0.1 k to 0.1 (k + 1),
//! joined by revolute joints about global z (or spherical joints) at their common ends, the
//! first to ground at the origin; straight and horizontal at rest; gravity 9.81 m/s² along −y.

use mbd_core::body::{Body, BodyRef, cuboid_inertia};
use mbd_core::math::{Frame, Vec3};
use mbd_core::{Model, ModelBuilder, ModelError};
use mbd_joints::Joint;

/// Which joints join the links.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChainJoint {
    /// Revolute about global z (a planar chain).
    Revolute,
    /// Spherical (a 3-D chain).
    Spherical,
}

/// Build the chain of `n` links.
pub fn pendulum_chain(n: usize, joint: ChainJoint) -> Result<Model, ModelError> {
    let (len, mass) = (0.1, 0.1);
    let mut mb = ModelBuilder::new();
    mb.gravity(Vec3::new(0.0, -9.81, 0.0));
    let mut previous = mb.add_marker("ground.pivot", BodyRef::Ground, Frame::identity());
    for k in 0..n {
        let link = mb.add_body(
            Body::new(
                format!("link{k}"),
                mass,
                cuboid_inertia(mass, len, 0.01, 0.01),
            )
            .at(Vec3::new(len * (k as f64 + 0.5), 0.0, 0.0)),
        );
        let start = mb.add_marker(
            format!("link{k}.start"),
            BodyRef::Body(link),
            Frame::at(Vec3::new(-0.5 * len, 0.0, 0.0)),
        );
        let name = format!("joint{k}");
        mb.add_constraint(match joint {
            ChainJoint::Revolute => Joint::revolute(name, previous, start),
            ChainJoint::Spherical => Joint::spherical(name, previous, start),
        });
        previous = mb.add_marker(
            format!("link{k}.end"),
            BodyRef::Body(link),
            Frame::at(Vec3::new(0.5 * len, 0.0, 0.0)),
        );
    }
    mb.build()
}
