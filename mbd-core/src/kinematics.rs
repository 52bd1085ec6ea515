//! Position and velocity of every body and marker at one instant, derived from the state.
//!
//! Body `b` has coordinates `q = (r, e)`: the global position `r` of its centre of mass (m) and
//! 3-1-3 angles `e = (psi, theta, phi)` (rad) relative to a constant reference rotation
//! `R_ref`, so that its orientation is `A = R_ref * A313(e)`. Its body angular velocity is
//! `omega' = B(theta, phi) e'`; the constant `R_ref` does not enter `omega'`.
//!
//! Derivatives used by every constraint and force (with `s'` a body-frame vector):
//!
//! ```text
//! p = r + A s'                  ∂p/∂r = I,   ∂p/∂e = −A [s']ₓ B
//! a = A a'                      ∂a/∂e = −A [a']ₓ B
//! p'' = r'' − A [s']ₓ B e'' + A (Ḃe' × s' + ω' × (ω' × s'))     (the last term is the bias)
//! ```

use crate::body::{BodyRef, MarkerId};
use crate::math::{Euler313, Mat3, Vec3, skew};
use crate::model::Model;

/// Kinematics of one rigid body (or ground) at one instant.
#[derive(Debug, Clone, Copy)]
pub struct BodyKin {
    /// Centre of mass, global, m.
    pub r: Vec3,
    /// Velocity of the centre of mass, global, m/s.
    pub v: Vec3,
    /// Orientation `A = R_ref A313(e)`: body to global.
    pub a: Mat3,
    /// The body's constant reference rotation `R_ref`.
    pub r_ref: Mat3,
    /// Euler angles relative to `R_ref`, rad.
    pub e: Euler313,
    /// Euler rates `e'`, rad/s.
    pub e_dot: Vec3,
    /// `B(theta, phi)` (zero for ground).
    pub b: Mat3,
    /// `dB/dtheta`.
    pub b_theta: Mat3,
    /// `dB/dphi`.
    pub b_phi: Mat3,
    /// Body-frame angular velocity `omega' = B e'`, rad/s.
    pub omega_body: Vec3,
    /// `Ḃ e'`, the part of the body angular acceleration not proportional to `e''`, rad/s².
    pub b_dot_e_dot: Vec3,
    /// Sines and cosines of the three angles (see [`Euler313::sin_cos`]).
    pub sin_cos: [(f64, f64); 3],
}

impl BodyKin {
    /// The fixed global frame: at rest, identity orientation, no angular coordinates.
    pub fn ground() -> Self {
        BodyKin {
            r: Vec3::zeros(),
            v: Vec3::zeros(),
            a: Mat3::identity(),
            r_ref: Mat3::identity(),
            e: Euler313::default(),
            e_dot: Vec3::zeros(),
            b: Mat3::zeros(),
            b_theta: Mat3::zeros(),
            b_phi: Mat3::zeros(),
            omega_body: Vec3::zeros(),
            b_dot_e_dot: Vec3::zeros(),
            sin_cos: [(0.0, 1.0); 3],
        }
    }

    /// Kinematics of a body with reference rotation `r_ref`, coordinates `q = (r, e)` and
    /// velocities `(v, e')`.
    pub fn new(r_ref: &Mat3, q: &[f64], v: &[f64], e_dot: &[f64]) -> Self {
        let e = Euler313::new(q[3], q[4], q[5]);
        let e_dot = Vec3::new(e_dot[0], e_dot[1], e_dot[2]);
        let mut kin = BodyKin {
            r: Vec3::new(q[0], q[1], q[2]),
            v: Vec3::new(v[0], v[1], v[2]),
            a: Mat3::identity(),
            r_ref: *r_ref,
            e,
            e_dot,
            b: Mat3::zeros(),
            b_theta: Mat3::zeros(),
            b_phi: Mat3::zeros(),
            omega_body: Vec3::zeros(),
            b_dot_e_dot: Vec3::zeros(),
            sin_cos: e.sin_cos(),
        };
        kin.update_rotation();
        kin
    }

    /// Recompute `A`, `B`, its derivatives and the rates from `sin_cos`, `r_ref` and `e_dot`.
    fn update_rotation(&mut self) {
        let (a313, b, b_theta, b_phi) = Euler313::maps_from(self.sin_cos);
        self.a = self.r_ref * a313;
        self.b = b;
        self.b_theta = b_theta;
        self.b_phi = b_phi;
        self.update_rates();
    }

    /// Recompute `omega'` and `Ḃ e'` from `B`, its derivatives and `e_dot`.
    fn update_rates(&mut self) {
        let e_dot = self.e_dot;
        let b_dot = self.b_theta * e_dot.y + self.b_phi * e_dot.z;
        self.omega_body = self.b * e_dot;
        self.b_dot_e_dot = b_dot * e_dot;
    }

    /// The same body with state component `k` changed by `h`: the coordinates
    /// `q = (r, e)` for `k < 6`, the velocities `u = (v, e')` for `6 <= k < 12`. The same as
    /// [`BodyKin::new`] at the changed state (to round-off), but only what `k` changes is
    /// recomputed (one sine and cosine for a changed angle, none otherwise): the cheap
    /// kinematics of the finite-difference columns of the iteration matrix.
    pub fn perturbed(&self, k: usize, h: f64) -> BodyKin {
        let mut kin = *self;
        match k {
            0..3 => kin.r[k] += h,
            3..6 => {
                let i = k - 3;
                let mut angles = kin.e.to_array();
                angles[i] += h;
                kin.e = Euler313::new(angles[0], angles[1], angles[2]);
                kin.sin_cos[i] = angles[i].sin_cos();
                kin.update_rotation();
            }
            6..9 => kin.v[k - 6] += h,
            9..12 => {
                kin.e_dot[k - 9] += h;
                kin.update_rates();
            }
            _ => panic!("BodyKin::perturbed: state component {k} out of 0..12"),
        }
        kin
    }

    /// Coordinates `q = (x, y, z, psi, theta, phi)`.
    pub fn coordinates(&self) -> [f64; 6] {
        [
            self.r.x,
            self.r.y,
            self.r.z,
            self.e.psi,
            self.e.theta,
            self.e.phi,
        ]
    }

    /// Velocities `u = (v, e')`.
    pub fn velocities(&self) -> [f64; 6] {
        [
            self.v.x,
            self.v.y,
            self.v.z,
            self.e_dot.x,
            self.e_dot.y,
            self.e_dot.z,
        ]
    }

    /// The same body (same `R_ref` and velocities) at coordinates `q`.
    pub fn with_coordinates(&self, q: &[f64; 6]) -> BodyKin {
        let u = self.velocities();
        BodyKin::new(&self.r_ref, q, &u[..3], &u[3..])
    }

    /// The magnitude a finite-difference step of state component `k` (0..12, as in
    /// [`BodyKin::perturbed`]) of value `x` is scaled with: `|x|`, but at most π for an angle,
    /// whose size beyond a turn says nothing about the scale of the functions of it.
    pub fn step_magnitude(k: usize, x: f64) -> f64 {
        if (3..6).contains(&k) {
            x.abs().min(std::f64::consts::PI)
        } else {
            x.abs()
        }
    }

    /// Global angular velocity `omega = A omega'`, rad/s.
    pub fn omega(&self) -> Vec3 {
        self.a * self.omega_body
    }

    /// `∂(A s')/∂e = −A [s']ₓ B` for a body-frame vector `s'`.
    pub fn d_rotated_d_angles(&self, s_body: &Vec3) -> Mat3 {
        -self.a * skew(s_body) * self.b
    }

    /// `(∂(A s')/∂e)ᵀ c = Bᵀ (s' × Aᵀc)`: the gradient of `c · A s'` with respect to the
    /// angles, without forming [`BodyKin::d_rotated_d_angles`] (24 products instead of 63).
    pub fn rotated_gradient(&self, s_body: &Vec3, c: &Vec3) -> Vec3 {
        self.b.tr_mul(&s_body.cross(&self.a.tr_mul(c)))
    }

    /// Second derivatives of a rotated body vector with respect to the angles, rad⁻²:
    /// `W[k][l] = ∂²(A s')/∂e_k∂e_l = A (B_l × (B_k × s') + (∂B_k/∂e_l) × s')`, from
    /// `∂(A s')/∂e_k = A (B_k × s')` and `∂A/∂e_l = A [B_l]ₓ`, with `B_k` column `k` of `B`
    /// and `∂B/∂ψ = 0`, `∂B/∂θ = b_theta`, `∂B/∂φ = b_phi`. Symmetric in `k, l` (tested);
    /// zero for ground.
    pub fn rotated_second_derivatives(&self, s_body: &Vec3) -> [[Vec3; 3]; 3] {
        let db = [Mat3::zeros(), self.b_theta, self.b_phi];
        std::array::from_fn(|k| {
            let bk_s = self.b.column(k).cross(s_body);
            std::array::from_fn(|l| {
                self.a * (self.b.column(l).cross(&bk_s) + db[l].column(k).cross(s_body))
            })
        })
    }

    /// Velocity of the rotated body vector: `d(A s')/dt = A (omega' × s')`.
    pub fn rotated_rate(&self, s_body: &Vec3) -> Vec3 {
        self.a * self.omega_body.cross(s_body)
    }

    /// Acceleration bias of a rotated body vector: `A (Ḃe' × s' + omega' × (omega' × s'))`.
    pub fn rotated_bias(&self, s_body: &Vec3) -> Vec3 {
        let w = &self.omega_body;
        self.a * (self.b_dot_e_dot.cross(s_body) + w.cross(&w.cross(s_body)))
    }
}

/// Kinematics of a marker: a point and three axes fixed to a body (or ground).
#[derive(Debug, Clone, Copy)]
pub struct MarkerKin<'k> {
    /// Kinematics of the body the marker is on.
    pub body: &'k BodyKin,
    /// The body the marker is on.
    pub body_ref: BodyRef,
    /// Marker origin relative to the centre of mass, body frame, m.
    pub s_body: Vec3,
    /// Marker axes (columns x, y, z) in the body frame.
    pub axes_body: Mat3,
}

impl MarkerKin<'_> {
    /// Global position of the marker origin, m.
    pub fn origin(&self) -> Vec3 {
        self.body.r + self.body.a * self.s_body
    }

    /// Global velocity of the marker origin, m/s.
    pub fn velocity(&self) -> Vec3 {
        self.body.v + self.body.rotated_rate(&self.s_body)
    }

    /// Marker axis `k` (0 = x, 1 = y, 2 = z), unit vector in the global frame.
    pub fn axis(&self, k: usize) -> Vec3 {
        self.body.a * self.axes_body.column(k)
    }

    /// Time derivative of marker axis `k`, global, 1/s.
    pub fn axis_rate(&self, k: usize) -> Vec3 {
        self.body
            .rotated_rate(&self.axes_body.column(k).into_owned())
    }

    /// Acceleration bias of the marker origin (see the module docs), m/s².
    pub fn origin_bias(&self) -> Vec3 {
        self.body.rotated_bias(&self.s_body)
    }

    /// Acceleration bias of axis `k`, 1/s².
    pub fn axis_bias(&self, k: usize) -> Vec3 {
        self.body
            .rotated_bias(&self.axes_body.column(k).into_owned())
    }

    /// Gradient of `c · origin` with respect to the body coordinates `(r, e)`, for a constant
    /// global vector `c`: `[c; (∂p/∂e)^T c]`.
    pub fn origin_gradient(&self, c: &Vec3) -> [f64; 6] {
        let g = self.body.rotated_gradient(&self.s_body, c);
        [c.x, c.y, c.z, g.x, g.y, g.z]
    }

    /// Partial derivatives of the origin with respect to the body coordinates
    /// `(x, y, z, psi, theta, phi)`, one column per coordinate: `∂p/∂r = I`,
    /// `∂p/∂e_k = A (B_k × s')`.
    pub fn origin_jacobian(&self) -> [Vec3; 6] {
        let d = self.body.d_rotated_d_angles(&self.s_body);
        std::array::from_fn(|c| {
            if c < 3 {
                Vec3::ith(c, 1.0)
            } else {
                d.column(c - 3).into_owned()
            }
        })
    }

    /// Partial derivatives of axis `k` with respect to the body coordinates, one column per
    /// coordinate (the first three zero), 1/rad.
    pub fn axis_jacobian(&self, k: usize) -> [Vec3; 6] {
        let d = self
            .body
            .d_rotated_d_angles(&self.axes_body.column(k).into_owned());
        std::array::from_fn(|c| {
            if c < 3 {
                Vec3::zeros()
            } else {
                d.column(c - 3).into_owned()
            }
        })
    }

    /// Hessian of `c · origin` with respect to the body coordinates `(r, e)`, for a constant
    /// global vector `c`: `p = r + A s'` is linear in `r`, so only the angle block
    /// `c · ∂²(A s')/∂e_k∂e_l` (see [`BodyKin::rotated_second_derivatives`]) is non-zero.
    pub fn origin_hessian(&self, c: &Vec3) -> [[f64; 6]; 6] {
        angle_block(&self.body.rotated_second_derivatives(&self.s_body), c)
    }

    /// Hessian of `c · axis(k)` with respect to the body coordinates `(r, e)`.
    pub fn axis_hessian(&self, k: usize, c: &Vec3) -> [[f64; 6]; 6] {
        let a = self.axes_body.column(k).into_owned();
        angle_block(&self.body.rotated_second_derivatives(&a), c)
    }

    /// Gradient of `c · axis(k)` with respect to the body coordinates `(r, e)`.
    pub fn axis_gradient(&self, k: usize, c: &Vec3) -> [f64; 6] {
        let a = self.axes_body.column(k).into_owned();
        let g = self.body.rotated_gradient(&a, c);
        [0.0, 0.0, 0.0, g.x, g.y, g.z]
    }
}

/// The 6×6 Hessian whose angle block is `c · w[k][l]` and whose other entries are zero.
fn angle_block(w: &[[Vec3; 3]; 3], c: &Vec3) -> [[f64; 6]; 6] {
    let mut h = [[0.0; 6]; 6];
    for (k, row) in w.iter().enumerate() {
        for (l, v) in row.iter().enumerate() {
            h[3 + k][3 + l] = c.dot(v);
        }
    }
    h
}

/// The kinematics of the whole model at time `t`: what constraints and forces read.
#[derive(Clone, Copy)]
pub struct Kinematics<'a> {
    /// Time, s.
    pub t: f64,
    /// The model (markers are looked up in it).
    pub model: &'a Model,
    bodies: &'a [BodyKin],
    ground: &'a BodyKin,
    /// One body replaced (finite differences perturb one body at a time).
    replaced: Option<(usize, &'a BodyKin)>,
}

impl<'a> Kinematics<'a> {
    /// Kinematics at time `t` (s) with per-body kinematics `bodies` (indexed by `BodyId`).
    pub fn new(t: f64, model: &'a Model, bodies: &'a [BodyKin], ground: &'a BodyKin) -> Self {
        Kinematics {
            t,
            model,
            bodies,
            ground,
            replaced: None,
        }
    }

    /// The same instant with body `b` replaced by `kin`.
    pub fn replacing(&self, b: usize, kin: &'a BodyKin) -> Self {
        Kinematics {
            replaced: Some((b, kin)),
            ..*self
        }
    }

    /// The same kinematics at another time.
    pub fn at_time(&self, t: f64) -> Self {
        Kinematics { t, ..*self }
    }

    /// Per-body kinematics, indexed by `BodyId` (without a replacement).
    pub fn bodies(&self) -> &'a [BodyKin] {
        self.bodies
    }

    fn body_index(&self, b: usize) -> &'a BodyKin {
        match self.replaced {
            Some((r, kin)) if r == b => kin,
            _ => &self.bodies[b],
        }
    }

    /// Kinematics of marker `id`.
    pub fn marker(&self, id: MarkerId) -> MarkerKin<'a> {
        let m = &self.model.markers()[id.0];
        let body = match m.body {
            BodyRef::Ground => self.ground,
            BodyRef::Body(b) => self.body_index(b.0),
        };
        MarkerKin {
            body,
            body_ref: m.body,
            s_body: m.frame.origin,
            axes_body: *m.frame.rotation.matrix(),
        }
    }

    /// Kinematics of body `b` (or ground).
    pub fn body(&self, b: BodyRef) -> &'a BodyKin {
        match b {
            BodyRef::Ground => self.ground,
            BodyRef::Body(id) => self.body_index(id.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `rotated_second_derivatives` against central differences of the analytic first
    /// derivative `∂(A s')/∂e = −A [s']ₓ B`, at a general orientation (θ away from 0 and π).
    /// Step 1e-5: truncation `h² |f‴|/6` and round-off `ε/h` both near 1e-11 for a unit
    /// vector, so 1e-9 is a bound a wrong term (of size ~1) cannot meet.
    #[test]
    #[allow(clippy::needless_range_loop)] // k, l index w and the difference columns alike
    fn rotated_second_derivatives_match_differences_of_the_first() {
        let r_ref = Euler313::new(0.3, 1.1, -0.4).matrix();
        let q = [0.1, -0.2, 0.3, 2.7, 1.2, -3.4];
        let base = BodyKin::new(&r_ref, &q, &[0.0; 3], &[0.0; 3]);
        let s = Vec3::new(0.3, -0.5, 0.8);
        let w = base.rotated_second_derivatives(&s);
        let h = 1e-5;
        let mut worst: f64 = 0.0;
        for l in 0..3 {
            let (p, m) = (base.perturbed(3 + l, h), base.perturbed(3 + l, -h));
            let fd = (p.d_rotated_d_angles(&s) - m.d_rotated_d_angles(&s)) / (2.0 * h);
            for k in 0..3 {
                worst = worst.max((fd.column(k) - w[k][l]).norm());
                worst = worst.max((w[k][l] - w[l][k]).norm());
            }
        }
        println!("rotated second derivatives: worst difference {worst:.2e}");
        assert!(worst < 1e-9, "{worst}");
        // Each term matters: the entries are of order one.
        assert!(w[1][1].norm() > 0.1 && w[2][1].norm() > 0.1);
    }

    /// `rotated_gradient` is `(∂(A s')/∂e)ᵀ c` (the transposed first derivative applied to
    /// `c`), to round-off, at a general orientation; a swapped factor fails by ~1.
    #[test]
    fn rotated_gradient_is_the_transposed_derivative() {
        let r_ref = Euler313::new(0.3, 1.1, -0.4).matrix();
        let q = [0.1, -0.2, 0.3, 2.7, 1.2, -3.4];
        let kin = BodyKin::new(&r_ref, &q, &[0.0; 3], &[0.0; 3]);
        let (s, c) = (Vec3::new(0.3, -0.5, 0.8), Vec3::new(-1.2, 0.4, 2.0));
        let expected = kin.d_rotated_d_angles(&s).transpose() * c;
        let error = (kin.rotated_gradient(&s, &c) - expected).norm();
        assert!(error < 1e-14 * expected.norm(), "{error:e}");
        assert!(expected.norm() > 0.5);
    }

    /// `perturbed` recomputes only what a component changes; every field must still equal
    /// a fresh evaluation at the changed state (to round-off).
    #[test]
    fn perturbed_equals_a_fresh_evaluation() {
        let r_ref = Euler313::new(0.3, 1.1, -0.4).matrix();
        let q = [0.1, -0.2, 0.3, 12.7, 1.2, -3.4];
        let u = [1.0, 2.0, -3.0, 40.0, -5.0, 7.0];
        let base = BodyKin::new(&r_ref, &q, &u[..3], &u[3..]);
        for k in 0..12 {
            let h = 1e-3 * (k as f64 + 1.0);
            let (mut q2, mut u2) = (q, u);
            if k < 6 {
                q2[k] += h
            } else {
                u2[k - 6] += h
            }
            let fresh = BodyKin::new(&r_ref, &q2, &u2[..3], &u2[3..]);
            let p = base.perturbed(k, h);
            let worst = [
                (p.r - fresh.r).norm(),
                (p.v - fresh.v).norm(),
                (p.a - fresh.a).norm(),
                (p.b - fresh.b).norm(),
                (p.b_theta - fresh.b_theta).norm(),
                (p.b_phi - fresh.b_phi).norm(),
                (p.omega_body - fresh.omega_body).norm(),
                (p.b_dot_e_dot - fresh.b_dot_e_dot).norm(),
                (p.e_dot - fresh.e_dot).norm(),
                (Vec3::from(p.e.to_array()) - Vec3::from(fresh.e.to_array())).norm(),
            ]
            .into_iter()
            .fold(0.0, f64::max);
            assert!(worst < 1e-12, "component {k}: {worst}");
        }
    }
}
