//! Motions: a joint coordinate prescribed as a function of time.

use crate::curvature::{self, MarkerVector};
use mbd_core::MarkerId;
use mbd_core::constraint::{Constraint, HessianBlocks, JacobianBlocks};
use mbd_core::kinematics::{Kinematics, MarkerKin};
use std::sync::Arc;

/// A prescribed coordinate `f(t)` with its first two derivatives: `(f, f', f'')`.
pub type Profile = Arc<dyn Fn(f64) -> [f64; 3] + Send + Sync>;

/// The rotation of marker J about the z axis of marker I, prescribed: `θ(t) = f(t)`, with
/// `θ` the angle from `x_i` to `x_j` about `z_i` (use it on the markers of a revolute joint).
///
/// One equation, `Φ = s cos f − c sin f = sin(θ − f)` with `c = x_i·x_j`, `s = y_i·x_j`;
/// `Φ_t = −(s sin f + c cos f) f'`, and
///
/// ```text
/// Φ'' = cos f s'' − sin f c'' − 2 f' (sin f s' + cos f c') − f'' (s sin f + c cos f) − f'² Φ
/// ```
///
/// Second derivatives `∇²Φ = cos f ∇²s − sin f ∇²c`, `∇Φ_t = −(sin f ∇s + cos f ∇c) f'`.
pub struct AngleMotion {
    name: String,
    markers: [MarkerId; 2],
    profile: Profile,
}

impl AngleMotion {
    /// Prescribe the angle of J about `z_i` as `profile(t) = [f, f', f'']` (rad, rad/s, rad/s²).
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        profile: impl Fn(f64) -> [f64; 3] + Send + Sync + 'static,
    ) -> Self {
        AngleMotion {
            name: name.into(),
            markers: [i, j],
            profile: Arc::new(profile),
        }
    }

    /// Constant speed `omega` (rad/s) from angle `start` (rad) at t = 0.
    pub fn constant_speed(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        start: f64,
        omega: f64,
    ) -> Self {
        Self::new(name, i, j, move |t| [start + omega * t, omega, 0.0])
    }

    fn parts<'k>(&self, kin: &Kinematics<'k>) -> (MarkerKin<'k>, MarkerKin<'k>, [f64; 3]) {
        (
            kin.marker(self.markers[0]),
            kin.marker(self.markers[1]),
            (self.profile)(kin.t),
        )
    }
}

impl Constraint for AngleMotion {
    fn name(&self) -> &str {
        &self.name
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn analytic_jacobian(&self) -> bool {
        true
    }

    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        let (i, j, [f, ..]) = self.parts(kin);
        let (c, s) = (i.axis(0).dot(&j.axis(0)), i.axis(1).dot(&j.axis(0)));
        phi[0] = s * f.cos() - c * f.sin();
    }

    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        let (i, j, [f, ..]) = self.parts(kin);
        let (sf, cf) = f.sin_cos();
        let (xi, yi, xj) = (i.axis(0), i.axis(1), j.axis(0));
        // ∇(y_i·x_j) cos f − ∇(x_i·x_j) sin f, split over the two bodies.
        let gi_s = i.axis_gradient(1, &xj);
        let gi_c = i.axis_gradient(0, &xj);
        let gj = j.axis_gradient(0, &(yi * cf - xi * sf));
        let gi: [f64; 6] = std::array::from_fn(|k| gi_s[k] * cf - gi_c[k] * sf);
        jac.add(0, 0, &gi);
        jac.add(1, 0, &gj);
    }

    fn phi_t(&self, kin: &Kinematics, phi_t: &mut [f64]) {
        let (i, j, [f, fd, _]) = self.parts(kin);
        let (c, s) = (i.axis(0).dot(&j.axis(0)), i.axis(1).dot(&j.axis(0)));
        phi_t[0] = -(s * f.sin() + c * f.cos()) * fd;
    }

    fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
        let (i, j, [f, fd, fdd]) = self.parts(kin);
        let (sf, cf) = f.sin_cos();
        let (xi, yi, xj) = (i.axis(0), i.axis(1), j.axis(0));
        let (xi_d, yi_d, xj_d) = (i.axis_rate(0), i.axis_rate(1), j.axis_rate(0));
        let c = xi.dot(&xj);
        let s = yi.dot(&xj);
        let c_d = xi_d.dot(&xj) + xi.dot(&xj_d);
        let s_d = yi_d.dot(&xj) + yi.dot(&xj_d);
        let c_bias = i.axis_bias(0).dot(&xj) + 2.0 * xi_d.dot(&xj_d) + xi.dot(&j.axis_bias(0));
        let s_bias = i.axis_bias(1).dot(&xj) + 2.0 * yi_d.dot(&xj_d) + yi.dot(&j.axis_bias(0));
        let phi = s * cf - c * sf;
        gamma[0] = -(cf * s_bias
            - sf * c_bias
            - 2.0 * fd * (sf * s_d + cf * c_d)
            - fdd * (s * sf + c * cf)
            - fd * fd * phi);
    }

    fn hessian(&self, kin: &Kinematics, h: &mut HessianBlocks) -> bool {
        let (i, j, [f, fd, _]) = self.parts(kin);
        let (sf, cf) = f.sin_cos();
        let (xi, yi, xj) = (
            MarkerVector::axis(&i, 0),
            MarkerVector::axis(&i, 1),
            MarkerVector::axis(&j, 0),
        );
        let mut pair = curvature::ZERO;
        curvature::add_dot(&mut pair, (0, &yi), (1, &xj), cf);
        curvature::add_dot(&mut pair, (0, &xi), (1, &xj), -sf);
        curvature::add_pair(h, 0, [0, 1], &pair, 1.0);
        let (gi_s, gi_c) = (i.axis_gradient(1, &xj.value), i.axis_gradient(0, &xj.value));
        let gj = j.axis_gradient(0, &(yi.value * sf + xi.value * cf));
        h.add_phi_t_gradient(
            0,
            0,
            &std::array::from_fn(|k| -fd * (sf * gi_s[k] + cf * gi_c[k])),
        );
        h.add_phi_t_gradient(0, 1, &gj.map(|v| -fd * v));
        true
    }
}

/// The displacement of marker J's origin along the z axis of marker I, prescribed:
/// `s(t) = f(t)` (use it on the markers of a translational joint).
///
/// One equation `Φ = z_i·d − f`, `d = p_j − p_i`; `Φ_t = −f'`;
/// `γ = −(z_i''·d + 2 z_i'·d' + z_i·d''|bias) + f''`.
pub struct DisplacementMotion {
    name: String,
    markers: [MarkerId; 2],
    profile: Profile,
}

impl DisplacementMotion {
    /// Prescribe the displacement as `profile(t) = [f, f', f'']` (m, m/s, m/s²).
    pub fn new(
        name: impl Into<String>,
        i: MarkerId,
        j: MarkerId,
        profile: impl Fn(f64) -> [f64; 3] + Send + Sync + 'static,
    ) -> Self {
        DisplacementMotion {
            name: name.into(),
            markers: [i, j],
            profile: Arc::new(profile),
        }
    }
}

impl Constraint for DisplacementMotion {
    fn name(&self) -> &str {
        &self.name
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn markers(&self) -> &[MarkerId] {
        &self.markers
    }
    fn analytic_jacobian(&self) -> bool {
        true
    }
    fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        phi[0] = i.axis(2).dot(&(j.origin() - i.origin())) - (self.profile)(kin.t)[0];
    }
    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let z = i.axis(2);
        let d = j.origin() - i.origin();
        let (gz, go) = (i.axis_gradient(2, &d), i.origin_gradient(&z));
        jac.add(0, 0, &std::array::from_fn(|k| gz[k] - go[k]));
        jac.add(1, 0, &j.origin_gradient(&z));
    }
    fn phi_t(&self, kin: &Kinematics, phi_t: &mut [f64]) {
        phi_t[0] = -(self.profile)(kin.t)[1];
    }
    fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
        let (i, j) = (kin.marker(self.markers[0]), kin.marker(self.markers[1]));
        let d = j.origin() - i.origin();
        let d_dot = j.velocity() - i.velocity();
        let bias = i.axis_bias(2).dot(&d)
            + 2.0 * i.axis_rate(2).dot(&d_dot)
            + i.axis(2).dot(&(j.origin_bias() - i.origin_bias()));
        gamma[0] = -bias + (self.profile)(kin.t)[2];
    }
    /// Those of the in-plane separation `z_i·d`; `Φ_t = −f'(t)` does not depend on `q`.
    fn hessian(&self, kin: &Kinematics, h: &mut HessianBlocks) -> bool {
        let i = curvature::MarkerVectors::new(&kin.marker(self.markers[0]));
        let j = curvature::MarkerVectors::new(&kin.marker(self.markers[1]));
        let pair = crate::Primitive::InPlane.hessian(&i, &j, 0);
        curvature::add_pair(h, 0, [0, 1], &pair, 1.0);
        true
    }
}
