//! The kinematics of a running simulation (or of hand-made body states) as an owned value,
//! so element reports (`ForceElement::channel_values`, `load_on_i`, `contact_force`, ...) can be evaluated
//! at any output time.
//!
//! A body state (position, orientation, velocity, angular velocity) is turned into the
//! core's [`BodyKin`] with the reference rotation chosen so that the Euler angles are
//! `(0, π/2, 0)`, far from the 3-1-3 singularity: `R_ref = A · Rx(π/2)ᵀ`. The orientation is
//! reproduced to rounding and the Euler rates are `B⁻¹ ω'`.

use mbd_core::kinematics::{BodyKin, Kinematics};
use mbd_core::math::{Euler313, Mat3, Vec3};
use mbd_core::{BodyId, Model, Simulation};
use std::f64::consts::FRAC_PI_2;

/// Owned per-body kinematics at one instant; borrow it as [`Kinematics`] with
/// [`Snapshot::kinematics`].
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// Time, s.
    pub t: f64,
    /// Per-body kinematics, indexed by `BodyId`.
    pub bodies: Vec<BodyKin>,
    ground: BodyKin,
}

impl Snapshot {
    /// Per-body kinematics at time `t` (s).
    pub fn new(t: f64, bodies: Vec<BodyKin>) -> Self {
        Snapshot {
            t,
            bodies,
            ground: BodyKin::ground(),
        }
    }

    /// The current state of a simulation.
    pub fn of(sim: &Simulation) -> Self {
        let n = sim.model().bodies().len();
        let bodies = (0..n)
            .map(|b| {
                let s = sim.body(BodyId(b));
                body_kin(
                    &s.position,
                    s.orientation.matrix(),
                    &s.velocity,
                    &s.angular_velocity,
                )
            })
            .collect();
        Snapshot::new(sim.t(), bodies)
    }

    /// The kinematics of `model` at this instant (the model the bodies belong to).
    pub fn kinematics<'a>(&'a self, model: &'a Model) -> Kinematics<'a> {
        Kinematics::new(self.t, model, &self.bodies, &self.ground)
    }
}

/// Kinematics of a body with its centre of mass at `position` (m) moving at `velocity`
/// (m/s), orientation `orientation` (body to global, a proper rotation) and angular velocity
/// `omega` (global, rad/s).
pub fn body_kin(position: &Vec3, orientation: &Mat3, velocity: &Vec3, omega: &Vec3) -> BodyKin {
    let e = Euler313::new(0.0, FRAC_PI_2, 0.0);
    let r_ref = orientation * e.matrix().transpose();
    let omega_body = orientation.transpose() * omega;
    // sin(π/2) = 1: the rates are always defined.
    let e_dot = e
        .rates_from_body_omega(&omega_body)
        .unwrap_or_else(Vec3::zeros);
    BodyKin::new(
        &r_ref,
        &[position.x, position.y, position.z, e.psi, e.theta, e.phi],
        velocity.as_slice(),
        e_dot.as_slice(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use mbd_core::math::Rot3;

    /// Orientation and velocities are reproduced to rounding (a few ulps: 1e-14).
    #[test]
    fn body_kin_reproduces_the_state() {
        let a = *Rot3::from_scaled_axis(Vec3::new(0.3, -2.0, 1.1)).matrix();
        let w = Vec3::new(-1.0, 4.0, 0.5);
        let v = Vec3::new(0.1, 0.2, 0.3);
        let k = body_kin(&Vec3::new(1.0, 2.0, 3.0), &a, &v, &w);
        assert!((k.a - a).norm() < 1e-14);
        assert!((k.omega() - w).norm() < 1e-14);
        assert_eq!(k.v, v);
        assert_eq!(k.r, Vec3::new(1.0, 2.0, 3.0));
    }
}
