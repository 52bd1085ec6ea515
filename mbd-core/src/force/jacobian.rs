//! Analytic derivatives of a force element's loads: [`ForceJacobian`] (the contract, the
//! rigid-variation derivatives and a worked example are in its docs).

use crate::body::BodyRef;
use crate::kinematics::BodyKin;
use crate::math::{Mat3, Vec3, skew};
use nalgebra::{RowVector3, SMatrix};
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// The derivative of a global 3-vector with respect to one body's rigid variation
/// `(δr, δπ, δv, δω)` (columns 0..3, 3..6, 6..9, 9..12; [`ForceJacobian`] docs). Units: `[v]/m`,
/// `[v]/rad`, `[v]/(m/s)`, `[v]/(rad/s)`. A distinct type from [`CoordinateJacobian`] (same
/// shape, other columns): convert with [`coordinate_jacobian`]; one is not taken for the
/// other:
///
/// ```compile_fail
/// use mbd_core::force::{CoordinateJacobian, TwistJacobian};
/// let wrong: CoordinateJacobian = TwistJacobian::zeros();
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwistJacobian(pub SMatrix<f64, 3, 12>);

/// The derivative of a scalar with respect to one body's rigid variation (a row of a
/// [`TwistJacobian`]): `vᵀ X` of a direction `v` and a twist derivative `X`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwistGradient(pub SMatrix<f64, 1, 12>);

/// The derivative of a global 3-vector with respect to one body's coordinates and
/// velocities `(q, u) = (x, y, z, ψ, θ, φ, vx, vy, vz, ψ', θ', φ')`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoordinateJacobian(pub SMatrix<f64, 3, 12>);

/// The linear-space operations of a derivative newtype (sum, difference, negation, scaling).
macro_rules! linear_ops {
    ($t:ident, $rows:literal) => {
        impl $t {
            /// All zero.
            pub fn zeros() -> Self {
                $t(SMatrix::zeros())
            }
            /// Entry `(r, c)` from `f(r, c)`.
            pub fn from_fn(f: impl FnMut(usize, usize) -> f64) -> Self {
                $t(SMatrix::<f64, $rows, 12>::from_fn(f))
            }
        }
        impl Add for $t {
            type Output = $t;
            fn add(self, o: $t) -> $t {
                $t(self.0 + o.0)
            }
        }
        impl Sub for $t {
            type Output = $t;
            fn sub(self, o: $t) -> $t {
                $t(self.0 - o.0)
            }
        }
        impl AddAssign for $t {
            fn add_assign(&mut self, o: $t) {
                self.0 += o.0;
            }
        }
        impl SubAssign for $t {
            fn sub_assign(&mut self, o: $t) {
                self.0 -= o.0;
            }
        }
        impl Neg for $t {
            type Output = $t;
            fn neg(self) -> $t {
                $t(-self.0)
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            fn mul(self, k: f64) -> $t {
                $t(self.0 * k)
            }
        }
        impl Div<f64> for $t {
            type Output = $t;
            fn div(self, k: f64) -> $t {
                $t(self.0 / k)
            }
        }
    };
}

linear_ops!(TwistJacobian, 3);
linear_ops!(TwistGradient, 1);
linear_ops!(CoordinateJacobian, 3);

/// `M X`: a linear map (a rotation, a projection) of the differentiated vector.
macro_rules! mapped_by_mat3 {
    ($t:ident) => {
        impl Mul<$t> for Mat3 {
            type Output = $t;
            fn mul(self, x: $t) -> $t {
                $t(self * x.0)
            }
        }
    };
}

mapped_by_mat3!(TwistJacobian);
mapped_by_mat3!(CoordinateJacobian);

/// `vᵀ X`: the derivative of `v·x` with `v` held.
impl Mul<TwistJacobian> for RowVector3<f64> {
    type Output = TwistGradient;
    fn mul(self, x: TwistJacobian) -> TwistGradient {
        TwistGradient(self * x.0)
    }
}

/// `v g`: the derivative of `v s` with the direction `v` held and the scalar's gradient `g`.
impl Mul<TwistGradient> for Vec3 {
    type Output = TwistJacobian;
    fn mul(self, g: TwistGradient) -> TwistJacobian {
        TwistJacobian(self * g.0)
    }
}

/// Entries of one (output body, input body) block: 6 rows (`F`, `n`) × 12 columns (`q`, `u`),
/// row-major.
pub(crate) const BLOCK: usize = 72;

/// Collects `∂(F_b, n_b)/∂(q_c, u_c)` of one force element, one 6×12 block per pair of
/// the element's bodies; blocks on ground are dropped.
///
/// **Only the element's bodies.** The blocks exist for the bodies of the element's
/// [`markers`](super::ForceElement::markers) only. A write naming another body is a bug in the
/// element: debug builds (the tests, and so [`check_jacobian`](super::check_jacobian)) panic
/// on it; release builds drop it, leaving the matrix without that derivative.
///
/// **The contract.** [`ForceElement::jacobian`](super::ForceElement::jacobian) adds, for every
/// pair `(b, c)` of bodies the element reads, the 6×12 block
///
/// ```text
///            q_c = (x, y, z, ψ, θ, φ)      u_c = (vx, vy, vz, ψ', θ', φ')
/// F_b  (N)   ∂F_b/∂q_c                      ∂F_b/∂u_c
/// n_b (N m)  ∂n_b/∂q_c                      ∂n_b/∂u_c
/// ```
///
/// of the resultant force `F_b` and torque `n_b` about the centre of mass (global), exactly as
/// the element adds them to a [`ForceSink`](super::ForceSink) in `load`. Blocks on ground
/// (as output or input) are dropped, like the sink drops loads on ground.
///
/// **Twist derivatives.** Elements rarely want Euler angles. A body's state is equally
/// `(r, A, v, ω)` (global), varied rigidly as `δr`, `δA = [δπ]ₓ A`, `δv`, `δω`; a
/// [`TwistJacobian`] is the derivative of a global 3-vector with respect to `(δr, δπ, δv,
/// δω)` (columns 0..3, 3..6, 6..9, 9..12). The map to the body coordinates is
///
/// ```text
/// δr = δx        δπ = G δe        δv = δv        δω = W δe + G δė
/// G = A B        W_k = G_k × ω + A (∂B/∂e_k) ė       (k-th columns; ∂B/∂ψ = 0)
/// ```
///
/// (`ω = A B ė` and `∂A/∂e_k = A [B_k]ₓ`), so `∂/∂q = [X_r, X_π G + X_ω W]` and
/// `∂/∂u = [X_v, X_ω G]` ([`coordinate_jacobian`]). The building blocks:
///
/// ```text
/// point  p = r + ρ          ∂p:  r → I,  π → −[ρ]ₓ                         (point_twist)
/// arm    ρ = p − r          ∂ρ:  π → −[ρ]ₓ                                 (arm_twist)
/// axis   a = A a'           ∂a:  π → −[a]ₓ                                 (axis_twist)
/// velocity ṗ = v + ω × ρ    ∂ṗ:  π → −[ω]ₓ[ρ]ₓ,  v → I,  ω → −[ρ]ₓ         (point_velocity_twist)
/// ```
///
/// **Worked example**: a linear spring of stiffness `k` from a body point `p = r + ρ` to a
/// fixed point `p0`, `f = −k (p − p0)` at `p`. `∂f = −k ∂p`, the arm is `ρ`, and
/// [`ForceJacobian::add_force_at`] forms `∂F = ∂f`, `∂n = [ρ]ₓ ∂f − [f]ₓ ∂ρ`:
///
/// ```
/// use mbd_core::body::{Body, BodyRef, cuboid_inertia};
/// use mbd_core::force::{ForceElement, ForceJacobian, ForceSink, arm_twist, point_twist, check_jacobian};
/// use mbd_core::kinematics::{BodyKin, Kinematics};
/// use mbd_core::math::{Frame, Mat3, Vec3};
/// use mbd_core::{MarkerId, ModelBuilder};
///
/// struct Anchor { m: [MarkerId; 1], k: f64, p0: Vec3 }
/// impl ForceElement for Anchor {
///     fn name(&self) -> &str { "anchor" }
///     fn markers(&self) -> &[MarkerId] { &self.m }
///     fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
///         let m = kin.marker(self.m[0]);
///         sink.add_force_at_marker(&m, &(-self.k * (m.origin() - self.p0)));
///     }
///     fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
///         let m = kin.marker(self.m[0]);
///         let rho = m.body.a * m.s_body;
///         let f = -self.k * (m.origin() - self.p0);
///         let d_f = point_twist(&rho) * -self.k;
///         jac.add_force_at(m.body_ref, m.body_ref, m.body, &rho, &f, &d_f, &arm_twist(&rho));
///         true
///     }
/// }
///
/// let mut mb = ModelBuilder::new();
/// let b = mb.add_body(Body::new("b", 1.0, cuboid_inertia(1.0, 0.1, 0.1, 0.1)));
/// let m = mb.add_marker("b.m", BodyRef::Body(b), Frame::at(Vec3::new(0.1, 0.02, -0.03)));
/// let model = mb.build().unwrap();
/// let anchor = Anchor { m: [m], k: 1e4, p0: Vec3::new(0.0, 0.01, 0.0) };
/// let body = BodyKin::new(&Mat3::identity(), &[0.01, 0.0, 0.0, 0.3, 1.1, -0.4],
///                         &[0.1, 0.2, 0.3], &[1.0, -2.0, 3.0]);
/// let check = check_jacobian(&anchor, &model, &[body]).expect("provided");
/// assert!(check.worst < 1e-7, "{check}");
/// ```
pub struct ForceJacobian<'a> {
    /// The element's distinct bodies (`BodyId` indices), the order of the blocks.
    bodies: &'a [usize],
    /// `bodies.len()²` blocks of [`BLOCK`] values, block `(out, in)` at `out · n + in`.
    blocks: &'a mut [f64],
}

impl<'a> ForceJacobian<'a> {
    /// A Jacobian over `bodies` (distinct `BodyId` indices) writing into `blocks` (at least
    /// `72 bodies.len()²` values, zeroed here).
    pub(crate) fn new(bodies: &'a [usize], blocks: &'a mut [f64]) -> Self {
        let n = bodies.len() * bodies.len() * BLOCK;
        blocks[..n].fill(0.0);
        ForceJacobian {
            bodies,
            blocks: &mut blocks[..n],
        }
    }

    /// The block index of body `b`: `None` for ground, and for a body the element did not
    /// list (a debug assertion; dropped in release builds: see the type's docs).
    fn slot(&self, b: BodyRef) -> Option<usize> {
        let id = b.id()?.0;
        let s = self.bodies.iter().position(|&x| x == id);
        debug_assert!(
            s.is_some(),
            "ForceJacobian: body {id} is not among the element's bodies {:?}",
            self.bodies
        );
        s
    }

    /// The block `(out, inp)` (row-major 6×12), if both are among the element's bodies.
    pub(crate) fn block(&self, out: usize, inp: usize) -> &[f64] {
        let n = self.bodies.len();
        let k = (out * n + inp) * BLOCK;
        &self.blocks[k..k + BLOCK]
    }

    /// Add `∂F_out/∂(q, u)_inp` and `∂n_out/∂(q, u)_inp` (the contract's own form).
    pub fn add_coordinates(
        &mut self,
        out: BodyRef,
        inp: BodyRef,
        d_force: &CoordinateJacobian,
        d_torque: &CoordinateJacobian,
    ) {
        let (Some(o), Some(i)) = (self.slot(out), self.slot(inp)) else {
            return;
        };
        let n = self.bodies.len();
        let block = &mut self.blocks[(o * n + i) * BLOCK..][..BLOCK];
        for r in 0..3 {
            for c in 0..12 {
                block[12 * r + c] += d_force.0[(r, c)];
                block[12 * (r + 3) + c] += d_torque.0[(r, c)];
            }
        }
    }

    /// Add the derivative `d_f` (with respect to the coordinates of `inp`) of the magnitude
    /// of a force `f` applied to body `on` at the arm `arm_on` (m) whose reaction `−f` acts at
    /// the same point on body `reaction` (arm `arm_reaction` about its centre of mass), the
    /// arms held: `∂F_on = d_f`, `∂n_on = [arm_on]ₓ d_f`, and the negatives with
    /// `arm_reaction` on `reaction` (a gas force on the piston and the head, say; the arms'
    /// own derivatives go through [`ForceJacobian::add_force_at`]).
    pub fn add_reacted_force_coordinates(
        &mut self,
        on: BodyRef,
        arm_on: &Vec3,
        reaction: BodyRef,
        arm_reaction: &Vec3,
        inp: BodyRef,
        d_f: &CoordinateJacobian,
    ) {
        self.add_coordinates(on, inp, d_f, &(skew(arm_on) * *d_f));
        self.add_coordinates(reaction, inp, &-*d_f, &(-skew(arm_reaction) * *d_f));
    }

    /// Add the derivatives of `F_out` and `n_out` with respect to the rigid variation of body
    /// `inp` (kinematics `inp_kin`), converted to its coordinates ([`coordinate_jacobian`]).
    pub fn add_twist(
        &mut self,
        out: BodyRef,
        inp: BodyRef,
        inp_kin: &BodyKin,
        d_force: &TwistJacobian,
        d_torque: &TwistJacobian,
    ) {
        if self.slot(out).is_none() || self.slot(inp).is_none() {
            return;
        }
        let map = CoordinateMap::of(inp_kin);
        self.add_coordinates(out, inp, &map.apply(d_force), &map.apply(d_torque));
    }

    /// Add the derivatives of a force `f` (global, N) applied at a point of body `out` with
    /// moment arm `arm = p − r_out` (m), with respect to body `inp`: `∂F = ∂f`,
    /// `∂n = [arm]ₓ ∂f − [f]ₓ ∂arm` (mirrors [`ForceSink::add_force_at`](super::ForceSink::add_force_at)).
    /// `d_f` and `d_arm` are twist derivatives with respect to `inp`; for a point fixed to
    /// `out` and `inp = out`, `d_arm` is [`arm_twist`].
    #[allow(clippy::too_many_arguments)]
    pub fn add_force_at(
        &mut self,
        out: BodyRef,
        inp: BodyRef,
        inp_kin: &BodyKin,
        arm: &Vec3,
        f: &Vec3,
        d_f: &TwistJacobian,
        d_arm: &TwistJacobian,
    ) {
        let d_n = skew(arm) * *d_f - skew(f) * *d_arm;
        self.add_twist(out, inp, inp_kin, d_f, &d_n);
    }

    /// Add the derivative `d_t` (twist, with respect to `inp`) of a pure torque on `out`.
    pub fn add_torque(
        &mut self,
        out: BodyRef,
        inp: BodyRef,
        inp_kin: &BodyKin,
        d_t: &TwistJacobian,
    ) {
        self.add_twist(out, inp, inp_kin, &TwistJacobian::zeros(), d_t);
    }
}

/// The map from twist to coordinate derivatives of one body ([`ForceJacobian`] docs): `G = A B` and
/// `W = ∂ω/∂e`.
struct CoordinateMap {
    g: Mat3,
    w: Mat3,
}

impl CoordinateMap {
    fn of(k: &BodyKin) -> Self {
        let g = k.a * k.b;
        let omega = k.omega();
        let d_b = [Mat3::zeros(), k.b_theta, k.b_phi];
        let mut w = Mat3::zeros();
        for (c, db) in d_b.iter().enumerate() {
            let col = g.column(c).into_owned().cross(&omega) + k.a * (db * k.e_dot);
            w.set_column(c, &col);
        }
        CoordinateMap { g, w }
    }

    fn apply(&self, x: &TwistJacobian) -> CoordinateJacobian {
        let x = &x.0;
        let xr = x.fixed_view::<3, 3>(0, 0);
        let xp = x.fixed_view::<3, 3>(0, 3);
        let xv = x.fixed_view::<3, 3>(0, 6);
        let xw = x.fixed_view::<3, 3>(0, 9);
        let mut out = SMatrix::<f64, 3, 12>::zeros();
        out.fixed_view_mut::<3, 3>(0, 0).copy_from(&xr);
        out.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(xp * self.g + xw * self.w));
        out.fixed_view_mut::<3, 3>(0, 6).copy_from(&xv);
        out.fixed_view_mut::<3, 3>(0, 9).copy_from(&(xw * self.g));
        CoordinateJacobian(out)
    }
}

/// The twist derivative `x` as a derivative with respect to the coordinates and velocities
/// of the body with kinematics `k`: `[X_r, X_π G + X_ω W, X_v, X_ω G]` ([`ForceJacobian`] docs).
pub fn coordinate_jacobian(k: &BodyKin, x: &TwistJacobian) -> CoordinateJacobian {
    CoordinateMap::of(k).apply(x)
}

/// A twist derivative from its four 3×3 parts `(∂/∂r, ∂/∂π, ∂/∂v, ∂/∂ω)`.
pub fn twist_from(d_r: &Mat3, d_pi: &Mat3, d_v: &Mat3, d_omega: &Mat3) -> TwistJacobian {
    let mut x = SMatrix::<f64, 3, 12>::zeros();
    x.fixed_view_mut::<3, 3>(0, 0).copy_from(d_r);
    x.fixed_view_mut::<3, 3>(0, 3).copy_from(d_pi);
    x.fixed_view_mut::<3, 3>(0, 6).copy_from(d_v);
    x.fixed_view_mut::<3, 3>(0, 9).copy_from(d_omega);
    TwistJacobian(x)
}

/// `∂p` of a point `p = r + ρ` fixed to the body (`ρ` global, m): `r → I`, `π → −[ρ]ₓ`.
pub fn point_twist(rho: &Vec3) -> TwistJacobian {
    let z = Mat3::zeros();
    twist_from(&Mat3::identity(), &-skew(rho), &z, &z)
}

/// `∂r` of the body's centre of mass: `r → I` (the point twist of a zero arm). Its negative
/// is the derivative of an arm `p − r` about this body's centre with respect to this body
/// when `p` is on another body.
pub fn centre_twist() -> TwistJacobian {
    point_twist(&Vec3::zeros())
}

/// `∂ρ` of the arm `ρ = p − r` of a point fixed to the body: `π → −[ρ]ₓ`.
pub fn arm_twist(rho: &Vec3) -> TwistJacobian {
    let z = Mat3::zeros();
    twist_from(&z, &-skew(rho), &z, &z)
}

/// `∂a` of a body-fixed direction `a = A a'` (global): `π → −[a]ₓ`.
pub fn axis_twist(a: &Vec3) -> TwistJacobian {
    arm_twist(a)
}

/// `∂ṗ` of the velocity `ṗ = v + ω × ρ` of a body point (`ω` global, rad/s; `ρ` global, m):
/// `π → −[ω]ₓ[ρ]ₓ`, `v → I`, `ω → −[ρ]ₓ`.
pub fn point_velocity_twist(omega: &Vec3, rho: &Vec3) -> TwistJacobian {
    let s = skew(rho);
    twist_from(&Mat3::zeros(), &(-skew(omega) * s), &Mat3::identity(), &-s)
}

/// `∂ω` of the body's angular velocity: `ω → I`.
pub fn angular_velocity_twist() -> TwistJacobian {
    let z = Mat3::zeros();
    twist_from(&z, &z, &z, &Mat3::identity())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The coordinate map against central differences of `p = r + A s'`, `ṗ = v + A(ω'×s')`
    /// and `ω = A B ė` through `BodyKin::perturbed` (step 1e-6: truncation ~1e-12 on these
    /// O(1)-curvature functions, round-off ~1e-10; bound 1e-8).
    #[test]
    fn coordinate_map_matches_differences_of_body_kinematics() {
        let r_ref = crate::math::Euler313::new(0.3, 1.1, -0.4).matrix();
        let k = BodyKin::new(
            &r_ref,
            &[0.1, -0.2, 0.3, 2.7, 1.2, -0.4],
            &[1.0, 2.0, -3.0],
            &[4.0, -5.0, 7.0],
        );
        let s = Vec3::new(0.2, -0.1, 0.05);
        let rho = k.a * s;
        let omega = k.omega();
        type Quantity = fn(&BodyKin, &Vec3) -> Vec3;
        let cases: [(TwistJacobian, Quantity); 3] = [
            (point_twist(&rho), |k, s| k.r + k.a * s),
            (point_velocity_twist(&omega, &rho), |k, s| {
                k.v + k.a * k.omega_body.cross(s)
            }),
            (angular_velocity_twist(), |k, _| k.omega()),
        ];
        for (n, (tw, f)) in cases.iter().enumerate() {
            let an = coordinate_jacobian(&k, tw);
            for c in 0..12 {
                let h = 1e-6;
                let fd = (f(&k.perturbed(c, h), &s) - f(&k.perturbed(c, -h), &s)) / (2.0 * h);
                let err = (fd - an.0.column(c)).norm();
                assert!(err < 1e-8, "case {n}, column {c}: {err:e}");
            }
        }
    }
}
