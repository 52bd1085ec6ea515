//! Force elements and their generalized forces by virtual work (seed 002, eqs 9-10).
//!
//! A force `F` (global) applied at a body point `p = r + A s'` and a torque `n` (global) give
//!
//! ```text
//! δW = F·δp + n·δπ = F·δr + (s' × Aᵀ F + Aᵀ n)·B δe
//! Q_r = F,        Q_e = Bᵀ (s' × Aᵀ F + Aᵀ n)
//! ```
//!
//! Elements only report forces and torques per body (about the centre of mass, global); the
//! core maps them to `Q_e` once per body.
//!
//! **Derivatives.** The iteration matrix needs `∂(F, Q_e)/∂(q, u)` of every element. An
//! element may provide `∂(F_b, n_b)/∂(q_c, u_c)` analytically ([`ForceElement::jacobian`];
//! [`ForceJacobian`] documents the layout, the rigid-variation ("twist") derivatives elements
//! build it from, and a worked example); the core adds the derivative of the map to `Q_e`
//! (`crate::jacobian`). Otherwise the core differences `load`. [`check_jacobian`] compares an
//! element's Jacobian with central differences of its load, for its tests.

mod check;
mod jacobian;

pub use check::{JacobianCheck, MixedJacobian, check_jacobian, check_jacobian_at};
pub(crate) use jacobian::BLOCK;
pub use jacobian::{
    CoordinateJacobian, ForceJacobian, TwistGradient, TwistJacobian, angular_velocity_twist,
    arm_twist, axis_twist, centre_twist, coordinate_jacobian, point_twist, point_velocity_twist,
    twist_from,
};

use crate::body::{BodyRef, MarkerId};
use crate::kinematics::{Kinematics, MarkerKin};
use crate::math::Vec3;
use std::sync::Arc;

/// An element applying forces and torques to bodies.
pub trait ForceElement: Send + Sync {
    /// Name used in errors and result channels.
    fn name(&self) -> &str;
    /// The markers the element reads (validated when the model is built). Every body whose
    /// kinematics [`ForceElement::load`], [`ForceElement::jacobian`] or
    /// [`ForceElement::channel_values`] read must carry one of them: the Jacobian's pattern
    /// is built from them, and one element's channels are computed with only their bodies'
    /// kinematics brought up to date (`Simulation::force_element_channel_values`).
    fn markers(&self) -> &[MarkerId];
    /// Add the element's loads at the current kinematics.
    fn load(&self, kin: &Kinematics, sink: &mut ForceSink);
    /// `∂(F_b, n_b)/∂(q_c, u_c)`: the derivatives of the per-body resultant force `F_b` and
    /// torque `n_b` about the centre of mass (global, as the element adds them to a
    /// [`ForceSink`]) with respect to the coordinates `q = (x, y, z, ψ, θ, φ)` and velocities
    /// `u = (v, ė)` of each body `c` the element reads, added into `jac` (see
    /// [`ForceJacobian`] for the layout and the helpers). Return `false` (the default) when
    /// not provided: the core then differences [`ForceElement::load`] instead. An element
    /// returning `true` must add every nonzero derivative (blocks it leaves alone are zero).
    fn jacobian(&self, _kin: &Kinematics, _jac: &mut ForceJacobian) -> bool {
        false
    }
    /// Names of the element's result channels, `"{element}.{quantity}"` (a beam's forces and
    /// deformations, an impact's contact force), in the order of
    /// [`ForceElement::channel_values`]. None by default.
    fn channel_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// The channel values at `kin`, appended to `row`.
    fn channel_values(&self, _kin: &Kinematics, _row: &mut Vec<f64>) {}
}

/// Accumulates per-body resultant force and torque about the centre of mass (global frame).
pub struct ForceSink<'a> {
    force: &'a mut [Vec3],
    torque: &'a mut [Vec3],
}

impl<'a> ForceSink<'a> {
    /// A sink writing into per-body resultants (indexed by `BodyId`).
    pub fn new(force: &'a mut [Vec3], torque: &'a mut [Vec3]) -> Self {
        ForceSink { force, torque }
    }

    /// Apply force `f` (global, N) at the global point `point` (m) of body `body`.
    /// Loads on ground are dropped.
    pub fn add_force_at(&mut self, body: BodyRef, body_r: &Vec3, point: &Vec3, f: &Vec3) {
        if let BodyRef::Body(id) = body {
            self.force[id.0] += f;
            self.torque[id.0] += (point - body_r).cross(f);
        }
    }

    /// Apply force `f` (global, N) at the origin of a marker.
    pub fn add_force_at_marker(&mut self, m: &MarkerKin, f: &Vec3) {
        self.add_force_at(m.body_ref, &m.body.r, &m.origin(), f);
    }

    /// Apply a pure torque `n` (global, N m) to body `body`.
    pub fn add_torque(&mut self, body: BodyRef, n: &Vec3) {
        if let BodyRef::Body(id) = body {
            self.torque[id.0] += n;
        }
    }
}

/// The frame a force or torque vector is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Components in the global frame.
    Global,
    /// Components in the frame of the marker where the load acts (turns with the body).
    Marker,
}

/// A load value as a function of time (s) and the kinematics of the marker it acts on.
pub type LoadFn = Arc<dyn Fn(f64, &MarkerKin) -> Vec3 + Send + Sync>;

/// What an [`Applied`] element applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadKind {
    /// A force (N) at the marker origin.
    Force,
    /// A pure torque (N m) on the marker's body.
    Torque,
}

/// A force or torque at a marker, given as a function of time and state.
pub struct Applied {
    name: String,
    marker: [MarkerId; 1],
    kind: LoadKind,
    direction: Direction,
    value: LoadFn,
}

impl Applied {
    /// A force (N) at `marker`, components in `direction`'s frame.
    pub fn force(
        name: impl Into<String>,
        marker: MarkerId,
        direction: Direction,
        value: impl Fn(f64, &MarkerKin) -> Vec3 + Send + Sync + 'static,
    ) -> Self {
        Applied {
            name: name.into(),
            marker: [marker],
            kind: LoadKind::Force,
            direction,
            value: Arc::new(value),
        }
    }

    /// A torque (N m) on the body of `marker`, components in `direction`'s frame.
    pub fn torque(
        name: impl Into<String>,
        marker: MarkerId,
        direction: Direction,
        value: impl Fn(f64, &MarkerKin) -> Vec3 + Send + Sync + 'static,
    ) -> Self {
        Applied {
            name: name.into(),
            marker: [marker],
            kind: LoadKind::Torque,
            direction,
            value: Arc::new(value),
        }
    }
}

impl ForceElement for Applied {
    fn name(&self) -> &str {
        &self.name
    }

    fn markers(&self) -> &[MarkerId] {
        &self.marker
    }

    fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
        let m = kin.marker(self.marker[0]);
        let local = (self.value)(kin.t, &m);
        let global = match self.direction {
            Direction::Global => local,
            Direction::Marker => m.body.a * (m.axes_body * local),
        };
        match self.kind {
            LoadKind::Force => sink.add_force_at_marker(&m, &global),
            LoadKind::Torque => sink.add_torque(m.body_ref, &global),
        }
    }
}
