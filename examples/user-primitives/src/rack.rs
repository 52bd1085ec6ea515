//! A rack and pinion acting directly on two joints' coordinates: the pinion's angle `θ` on
//! its revolute joint (markers I, J of that joint: the angle from `x_i` to `x_j` about `z_i`)
//! and the rack's travel `s` on its translational joint (`z_i·(p_j − p_i)` of that joint's
//! markers), in mesh at pitch radius `r`. One equation, metres:
//!
//! ```text
//! Φ = (s − s0) − r (θ − θ0)
//! ```
//!
//! with `θ0`, `s0` the two coordinates at the stated initial positions (so the file's
//! positions are in mesh). Put the rack where the pinion's pitch point moves along `+z_i` of
//! the rail when the pinion turns positively about its axis (below the axle for a rail along
//! `+x` and an axle along `+z`). The acceleration term `γ` is left to the numeric default,
//! as the built-in couplers do.

use mbd_core::MarkerId;
use mbd_core::constraint::{Constraint, HessianBlocks, JacobianBlocks};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::Vec3;
use mbd_joints::curvature;
use mbd_joints::{RotationAngle, Translation};
use mbd_model::UserConstraintArgs;

/// `(s − s0) − r (θ − θ0) = 0` between a pinion's angle and a rack's travel.
pub struct Rack {
    name: String,
    /// Pinion joint I, J, then rack joint I, J.
    markers: [MarkerId; 4],
    angle: RotationAngle,
    travel: Translation,
    radius: f64,
    theta0: f64,
    s0: f64,
}

impl Rack {
    /// The mesh of the pinion joint `pinion` (I, J) and the rack joint `rack` (I, J) at pitch
    /// radius `radius` (m), in mesh at angle `theta0` (rad) and travel `s0` (m).
    pub fn new(
        name: &str,
        pinion: (MarkerId, MarkerId),
        rack: (MarkerId, MarkerId),
        radius: f64,
        theta0: f64,
        s0: f64,
    ) -> Result<Self, String> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(format!("radius must be positive and finite, got {radius}"));
        }
        Ok(Rack {
            name: name.to_string(),
            markers: [pinion.0, pinion.1, rack.0, rack.1],
            angle: RotationAngle::starting_near(pinion.0, pinion.1, theta0),
            travel: Translation::new(rack.0, rack.1),
            radius,
            theta0,
            s0,
        })
    }

    /// From RON: `User(type: "rack", name: …, joints: [pinion_joint, rack_joint],
    /// params: {"radius": r})`; `θ0` and `s0` from the stated initial marker frames.
    pub fn from_args(args: &UserConstraintArgs) -> Result<Box<dyn Constraint>, String> {
        args.only_params(&["radius"])?;
        let (pinion, rack) = (args.joint(0)?, args.joint(1)?);
        let radius = args.positive_param("radius", None)?;
        let (pi, pj) = (args.frame(pinion.i).initial, args.frame(pinion.j).initial);
        let xj = pj.rotation * Vec3::x();
        let theta0 = (pi.rotation * Vec3::y())
            .dot(&xj)
            .atan2((pi.rotation * Vec3::x()).dot(&xj));
        let (ri, rj) = (args.frame(rack.i).initial, args.frame(rack.j).initial);
        let s0 = (ri.rotation * Vec3::z()).dot(&(rj.origin - ri.origin));
        let c = Rack::new(
            args.name,
            (pinion.i, pinion.j),
            (rack.i, rack.j),
            radius,
            theta0,
            s0,
        )?;
        Ok(Box::new(c))
    }
}

impl Constraint for Rack {
    fn name(&self) -> &str {
        &self.name
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        let (s, theta) = (self.travel.value(kin), self.angle.value(kin));
        phi[0] = (s - self.s0) - self.radius * (theta - self.theta0);
    }
    // The measures' gradients are per pair (I, J): the angle's on slots 0, 1, the travel's
    // on slots 2, 3.
    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        let (ai, aj) = self.angle.gradient(kin);
        jac.add_scaled(0, 0, &ai, -self.radius);
        jac.add_scaled(1, 0, &aj, -self.radius);
        let (si, sj) = self.travel.gradient(kin);
        jac.add(2, 0, &si);
        jac.add(3, 0, &sj);
    }
    fn analytic_jacobian(&self) -> bool {
        true
    }
    fn phi_t(&self, _kin: &Kinematics, phi_t: &mut [f64]) {
        phi_t.fill(0.0);
    }
    fn hessian(&self, kin: &Kinematics, h: &mut HessianBlocks) -> bool {
        curvature::add_pair(h, 0, [0, 1], &self.angle.hessian(kin), -self.radius);
        curvature::add_pair(h, 0, [2, 3], &self.travel.hessian(kin), 1.0);
        true
    }
    // γ: not overridden, the numeric default.
    fn channel_names(&self) -> Vec<String> {
        vec![
            format!("{}.travel", self.name),
            format!("{}.pinion_angle", self.name),
        ]
    }
    // Travel (m) and pinion angle (rad) from the meshed start.
    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        row.push(self.travel.value(kin) - self.s0);
        row.push(self.angle.value(kin) - self.theta0);
    }
}
