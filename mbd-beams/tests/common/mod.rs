//! Shared helpers for the element tests: loads through the force sink, rigid motions.
#![allow(dead_code)]

use mbd_beams::Snapshot;
use mbd_beams::snapshot::body_kin;
use mbd_core::Model;
use mbd_core::force::{ForceElement, ForceSink};
use mbd_core::kinematics::BodyKin;
use mbd_core::math::{Mat3, Rot3, Vec3};

/// Per-body resultant force and torque about the centre of mass (global) of one element.
pub fn body_loads(
    model: &Model,
    element: &dyn ForceElement,
    snap: &Snapshot,
) -> (Vec<Vec3>, Vec<Vec3>) {
    let n = model.bodies().len();
    let (mut f, mut t) = (vec![Vec3::zeros(); n], vec![Vec3::zeros(); n]);
    let kin = snap.kinematics(model);
    let mut sink = ForceSink::new(&mut f, &mut t);
    element.load(&kin, &mut sink);
    (f, t)
}

/// `(Σ F, Σ (r − c) × F + T)`: the resultant and its moment about the point `c`.
pub fn resultant(snap: &Snapshot, f: &[Vec3], t: &[Vec3], c: &Vec3) -> (Vec3, Vec3) {
    let mut force = Vec3::zeros();
    let mut moment = Vec3::zeros();
    for (b, k) in snap.bodies.iter().enumerate() {
        force += f[b];
        moment += (k.r - c).cross(&f[b]) + t[b];
    }
    (force, moment)
}

/// A body state: centre of mass, orientation, velocity, angular velocity (global).
#[derive(Clone, Copy, Debug)]
pub struct State {
    pub r: Vec3,
    pub a: Mat3,
    pub v: Vec3,
    pub w: Vec3,
}

impl State {
    pub fn at_rest(r: Vec3, a: Mat3) -> Self {
        State {
            r,
            a,
            v: Vec3::zeros(),
            w: Vec3::zeros(),
        }
    }

    pub fn kin(&self) -> BodyKin {
        body_kin(&self.r, &self.a, &self.v, &self.w)
    }

    /// This state moved by the rigid motion `p ↦ q p + s` with the rigid velocity field
    /// `v(p) = v0 + ω × p` (in the moved configuration) added.
    pub fn moved(&self, q: &Rot3, s: &Vec3, v0: &Vec3, w: &Vec3) -> Self {
        let r = q * self.r + s;
        State {
            r,
            a: q.matrix() * self.a,
            v: q * self.v + v0 + w.cross(&r),
            w: q * self.w + w,
        }
    }
}

pub fn snapshot(states: &[State]) -> Snapshot {
    Snapshot::new(0.0, states.iter().map(State::kin).collect())
}

pub fn rot(v: Vec3) -> Mat3 {
    *Rot3::from_scaled_axis(v).matrix()
}

/// Two free bodies with markers off their centres and rotated in them, in a general state
/// (positions, orientations, velocities): for equilibrium checks of any two-marker element.
pub struct TwoBodies {
    pub model: Model,
    pub i: mbd_core::MarkerId,
    pub j: mbd_core::MarkerId,
    pub states: [State; 2],
}

pub fn two_bodies() -> TwoBodies {
    use mbd_core::body::{Body, BodyRef, cuboid_inertia};
    use mbd_core::math::Frame;
    let mut mb = mbd_core::ModelBuilder::new();
    let b0 = mb.add_body(Body::new("b0", 2.0, cuboid_inertia(2.0, 0.1, 0.2, 0.3)));
    let b1 = mb.add_body(Body::new("b1", 1.0, cuboid_inertia(1.0, 0.1, 0.1, 0.2)));
    let j = mb.add_marker(
        "b0.j",
        BodyRef::Body(b0),
        Frame {
            origin: Vec3::new(0.02, -0.03, 0.01),
            rotation: Rot3::from_scaled_axis(Vec3::new(0.3, 0.2, -0.6)),
        },
    );
    let i = mb.add_marker(
        "b1.i",
        BodyRef::Body(b1),
        Frame {
            origin: Vec3::new(-0.01, 0.04, 0.02),
            rotation: Rot3::from_scaled_axis(Vec3::new(-0.5, 0.9, 0.1)),
        },
    );
    let states = [
        State {
            r: Vec3::new(0.1, -0.2, 0.3),
            a: rot(Vec3::new(0.4, -0.3, 0.9)),
            v: Vec3::new(0.3, -0.2, 0.1),
            w: Vec3::new(2.0, 1.0, -3.0),
        },
        State {
            r: Vec3::new(0.35, 0.1, 0.2),
            a: rot(Vec3::new(-1.2, 0.5, 0.2)),
            v: Vec3::new(-0.1, 0.4, 0.2),
            w: Vec3::new(1.5, 0.5, -2.0),
        },
    ];
    TwoBodies {
        model: mb.build().unwrap(),
        i,
        j,
        states,
    }
}

/// Σ F = 0 and Σ M = 0 about two points, to 1e-12 of the element's force scale.
pub fn assert_equilibrium(tb: &TwoBodies, states: &[State; 2], element: &dyn ForceElement) {
    let snap = snapshot(states);
    let (f, t) = body_loads(&tb.model, element, &snap);
    let scale = f[0]
        .norm()
        .max(f[1].norm())
        .max(t[0].norm().max(t[1].norm()) / 0.1);
    assert!(scale > 1e-3, "{}: the state must be loaded", element.name());
    for c in [Vec3::zeros(), Vec3::new(5.0, -3.0, 2.0)] {
        let (force, moment) = resultant(&snap, &f, &t, &c);
        assert!(
            force.norm() < 1e-12 * scale,
            "{}: Σ F = {force:?}",
            element.name()
        );
        assert!(
            moment.norm() < 1e-12 * scale * (1.0 + c.norm()),
            "{}: Σ M = {moment:?} about {c:?}",
            element.name()
        );
    }
}
