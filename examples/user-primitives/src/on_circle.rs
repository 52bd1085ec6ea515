//! A point on a circle: the origin of marker J held on the circle of radius `R` about the
//! origin of marker I, in I's xy plane (a bead on a wire ring). Two equations, metres:
//!
//! ```text
//! Φ0 = z_i · d                 J in the plane of the circle (the built-in InPlane primitive)
//! Φ1 = (d · d − R²) / (2R)     J at distance R from the centre,      d = p_j − p_i
//! ```

use mbd_core::MarkerId;
use mbd_core::constraint::{Constraint, HessianBlocks, JacobianBlocks};
use mbd_core::kinematics::Kinematics;
use mbd_core::math::Vec3;
use mbd_joints::Primitive;
use mbd_joints::curvature::{self, MarkerVectors};
use mbd_model::UserConstraintArgs;

/// Marker J's origin on the circle of radius `radius` (m) about marker I's origin in I's xy
/// plane.
pub struct OnCircle {
    name: String,
    markers: [MarkerId; 2],
    radius: f64,
}

impl OnCircle {
    /// The circle about `centre` (its z axis the circle's normal) through `point`'s origin.
    pub fn new(name: &str, centre: MarkerId, point: MarkerId, radius: f64) -> Result<Self, String> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(format!("radius must be positive and finite, got {radius}"));
        }
        Ok(OnCircle {
            name: name.to_string(),
            markers: [centre, point],
            radius,
        })
    }

    /// From RON: `User(type: "on_circle", name: …, i: centre, j: point,
    /// params: {"radius": R})`; without `radius`, the distance of J from I's z axis at the
    /// stated initial positions.
    pub fn from_args(args: &UserConstraintArgs) -> Result<Box<dyn Constraint>, String> {
        args.only_params(&["radius"])?;
        let (centre, point) = (args.i()?, args.j()?);
        let (c, p) = (args.frame(centre).initial, args.frame(point).initial);
        let normal = c.rotation * Vec3::z();
        let d = p.origin - c.origin;
        let stated = (d - normal * normal.dot(&d)).norm();
        let radius = args.positive_param("radius", Some(stated))?;
        Ok(Box::new(OnCircle::new(args.name, centre, point, radius)?))
    }
}

impl Constraint for OnCircle {
    fn name(&self) -> &str {
        &self.name
    }
    fn n_equations(&self) -> usize {
        2
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        Primitive::InPlane.position(&i, &j, &mut phi[..1]);
        let d = j.origin() - i.origin();
        phi[1] = (d.dot(&d) - self.radius * self.radius) / (2.0 * self.radius);
    }
    // ∇Φ1 = (d/R)·(∇p_j − ∇p_i); `origin_gradient(c)` is the gradient of c·p.
    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let (gi, gj) = Primitive::InPlane.gradient(&i, &j, 0);
        jac.add(0, 0, &gi); // slot 0 (marker I), row 0
        jac.add(1, 0, &gj); // slot 1 (marker J), row 0
        let d = j.origin() - i.origin();
        jac.add_scaled(0, 1, &i.origin_gradient(&d), -1.0 / self.radius);
        jac.add_scaled(1, 1, &j.origin_gradient(&d), 1.0 / self.radius);
    }
    fn analytic_jacobian(&self) -> bool {
        true
    }
    fn phi_t(&self, _kin: &Kinematics, phi_t: &mut [f64]) {
        phi_t.fill(0.0);
    }
    // Φ1'' = (d·d'' + d'·d')/R, and the q''-free part of d'' is bias_j − bias_i.
    fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        Primitive::InPlane.acceleration_rhs(&i, &j, &mut gamma[..1]);
        let d = j.origin() - i.origin();
        let d_dot = j.velocity() - i.velocity();
        let bias = j.origin_bias() - i.origin_bias();
        gamma[1] = -(d.dot(&bias) + d_dot.dot(&d_dot)) / self.radius;
    }
    // Φ1 = (p_j·p_j − 2 p_i·p_j + p_i·p_i)/(2R): three products of marker origins.
    fn hessian(&self, kin: &Kinematics, h: &mut HessianBlocks) -> bool {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let (vi, vj) = (MarkerVectors::new(&i), MarkerVectors::new(&j));
        let plane = Primitive::InPlane.hessian(&vi, &vj, 0);
        curvature::add_pair(h, 0, [0, 1], &plane, 1.0);
        let s = 1.0 / (2.0 * self.radius);
        let mut pair = curvature::ZERO;
        curvature::add_dot(&mut pair, (1, &vj.origin), (1, &vj.origin), s);
        curvature::add_dot(&mut pair, (0, &vi.origin), (1, &vj.origin), -2.0 * s);
        curvature::add_dot(&mut pair, (0, &vi.origin), (0, &vi.origin), s);
        curvature::add_pair(h, 1, [0, 1], &pair, 1.0);
        true
    }
    // The bead's angle on the circle, from I's x axis about its z axis (rad).
    fn channel_names(&self) -> Vec<String> {
        vec![format!("{}.angle", self.name)]
    }
    fn channel_values(&self, kin: &Kinematics, row: &mut Vec<f64>) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let d = j.origin() - i.origin();
        row.push(i.axis(1).dot(&d).atan2(i.axis(0).dot(&d)));
    }
}
