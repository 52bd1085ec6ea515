//! Derivatives of the relative motion ([`RelativeMotion`]) and of the equal-and-opposite
//! application of a two-marker load ([`apply_pair`](crate::relative::apply_pair)), for the
//! elements' analytic Jacobians ([`ForceElement::jacobian`](mbd_core::force::ForceElement::jacobian)).
//!
//! Each body is varied rigidly, `(δr, δπ, δv, δω)` (global; `δA = [δπ]ₓ A`, see
//! [`ForceJacobian`]). With `A = A_J` the axes of marker J, `ρ_I = p_I − r_I`,
//! `Δ = p_I − p_J`, `w = ω_I − ω_J`, `g = v_I − v_J − ω_J × Δ` (marker velocities) and
//! `p_I − r_J` the arm of `p_I` about J's centre of mass:
//!
//! ```text
//!         body of I                                   body of J
//! d   r:  Aᵀ           π: −Aᵀ[ρ_I]ₓ           r: −Aᵀ          π: Aᵀ[p_I − r_J]ₓ
//! θ       π:  J⁻¹ Aᵀ                                          π: −J⁻¹ Aᵀ
//! d'  r: −Aᵀ[ω_J]ₓ     π: −Aᵀ[w]ₓ[ρ_I]ₓ       r:  Aᵀ[ω_J]ₓ    π: Aᵀ[g]ₓ
//!     v:  Aᵀ           ω: −Aᵀ[ρ_I]ₓ           v: −Aᵀ          ω: Aᵀ[p_I − r_J]ₓ
//! ω   ω:  Aᵀ                                  ω: −Aᵀ          π: Aᵀ[w]ₓ
//! ```
//!
//! The rotation vector `θ = log(R)`, `R = AᵀA_I`, moves with the left perturbation
//! `δR = [Aᵀ(δπ_I − δπ_J)]ₓ R`, so `δθ = J⁻¹(θ) Aᵀ(δπ_I − δπ_J)` with the inverse left
//! Jacobian of SO(3)
//!
//! ```text
//! J⁻¹(θ) = I − ½[θ]ₓ + c(|θ|) [θ]ₓ²,    c(x) = 1/x² − cos(x/2) / (2x sin(x/2))
//!        → c = 1/12 + x²/720 + x⁴/30240 + …  (used below x = 0.01; c(π) = 1/π²)
//! ```
//!
//! (the half-angle form of `(1 + cos x)/(2x sin x)` stays finite up to `x = π`).

use crate::relative::{LocalWrench, RelativeMotion, marker_axes};
use mbd_core::force::{
    ForceJacobian, TwistJacobian, arm_twist, axis_twist, centre_twist, point_twist, twist_from,
};
use mbd_core::kinematics::MarkerKin;
use mbd_core::math::{Mat3, Vec3, skew};

/// The twist derivatives of the four relative quantities with respect to the bodies of I
/// (index 0) and J (index 1), J's frame (module docs).
#[derive(Debug, Clone, Copy)]
pub struct RelativeJacobian {
    /// `∂d`, d the origin of I in J's frame.
    pub position: [TwistJacobian; 2],
    /// `∂θ`, θ the rotation vector.
    pub angles: [TwistJacobian; 2],
    /// `∂d'`.
    pub velocity: [TwistJacobian; 2],
    /// `∂ω`, ω the relative angular velocity.
    pub angular_velocity: [TwistJacobian; 2],
}

/// The inverse left Jacobian `J⁻¹(θ)` of SO(3) (module docs).
pub fn inverse_left_jacobian(theta: &Vec3) -> Mat3 {
    let x = theta.norm();
    let c = if x < 1e-2 {
        let x2 = x * x;
        1.0 / 12.0 + x2 / 720.0 + x2 * x2 / 30240.0
    } else {
        let (s, co) = (0.5 * x).sin_cos();
        1.0 / (x * x) - co / (2.0 * x * s)
    };
    let t = skew(theta);
    Mat3::identity() - 0.5 * t + c * t * t
}

impl RelativeJacobian {
    /// The derivatives of `rel = RelativeMotion::of(i, j)`.
    pub fn of(i: &MarkerKin, j: &MarkerKin, rel: &RelativeMotion) -> Self {
        let at = marker_axes(j).transpose();
        let z = Mat3::zeros();
        let rho_i = i.body.a * i.s_body;
        let p_i = i.origin();
        let arm_j = p_i - j.body.r;
        let delta = p_i - j.origin();
        let (omega_i, omega_j) = (i.body.omega(), j.body.omega());
        let w = omega_i - omega_j;
        let g = i.velocity() - j.velocity() - omega_j.cross(&delta);
        let (s_rho, s_wj) = (skew(&rho_i), skew(&omega_j));
        let jinv_at = inverse_left_jacobian(&rel.angles) * at;
        RelativeJacobian {
            position: [
                twist_from(&at, &(-at * s_rho), &z, &z),
                twist_from(&-at, &(at * skew(&arm_j)), &z, &z),
            ],
            angles: [
                twist_from(&z, &jinv_at, &z, &z),
                twist_from(&z, &-jinv_at, &z, &z),
            ],
            velocity: [
                twist_from(
                    &(-at * s_wj),
                    &(-at * skew(&w) * s_rho),
                    &at,
                    &(-at * s_rho),
                ),
                twist_from(&(at * s_wj), &(at * skew(&g)), &-at, &(at * skew(&arm_j))),
            ],
            angular_velocity: [
                twist_from(&z, &z, &z, &at),
                twist_from(&z, &(at * skew(&w)), &z, &-at),
            ],
        }
    }
}

/// The derivatives of [`apply_pair`](crate::relative::apply_pair) with the force and torque
/// on I given in J's frame, `f = A_J w_f`, `t = A_J w_t`, from the twist derivatives
/// `d_local` of `(w_f, w_t)` with respect to the bodies of I (index 0) and J (index 1):
///
/// ```text
/// ∂f = A_J ∂w_f  (− [f]ₓ on δπ_J)         ∂t likewise
/// on I:  F =  f,  n =  ρ_I × f + t          ∂n = [ρ_I]ₓ ∂f − [f]ₓ ∂ρ_I + ∂t
/// on J:  F = −f,  n = −(p_I − r_J) × f − t   ∂n = −[p_I − r_J]ₓ ∂f + [f]ₓ ∂(p_I − r_J) − ∂t
/// ```
pub fn apply_pair_jacobian(
    jac: &mut ForceJacobian,
    i: &MarkerKin,
    j: &MarkerKin,
    local: &LocalWrench,
    d_local: &[(TwistJacobian, TwistJacobian); 2],
) {
    let a_j = marker_axes(j);
    let (f, t) = (a_j * local.force, a_j * local.torque);
    let rho_i = i.body.a * i.s_body;
    let p_i = i.origin();
    let arm_j = p_i - j.body.r;
    let (s_f, s_rho, s_arm) = (skew(&f), skew(&rho_i), skew(&arm_j));
    let sides = [(i.body_ref, i.body), (j.body_ref, j.body)];
    for (s, (body, kin)) in sides.iter().enumerate() {
        let mut d_f = a_j * d_local[s].0;
        let mut d_t = a_j * d_local[s].1;
        let (d_rho_i, d_arm_j) = if s == 0 {
            (arm_twist(&rho_i), point_twist(&rho_i))
        } else {
            // A_J turns with J: −[f]ₓ and −[t]ₓ on δπ_J.
            d_f += axis_twist(&f);
            d_t += axis_twist(&t);
            (TwistJacobian::zeros(), -centre_twist())
        };
        let n_i = s_rho * d_f - s_f * d_rho_i + d_t;
        let n_j = -s_arm * d_f + s_f * d_arm_j - d_t;
        jac.add_twist(i.body_ref, *body, kin, &d_f, &n_i);
        jac.add_twist(j.body_ref, *body, kin, &-d_f, &n_j);
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use mbd_core::body::{Body, BodyRef, cuboid_inertia};
    use mbd_core::force::coordinate_jacobian;
    use mbd_core::kinematics::{BodyKin, Kinematics};
    use mbd_core::math::{Euler313, Frame, Rot3};
    use mbd_core::{MarkerId, Model, ModelBuilder};

    /// Two bodies, marker I on body 0 and J on body 1, both with turned axes.
    pub(crate) fn two_bodies() -> (Model, MarkerId, MarkerId) {
        let mut mb = ModelBuilder::new();
        let inertia = cuboid_inertia(1.0, 0.05, 0.05, 0.05);
        let a = mb.add_body(Body::new("a", 1.0, inertia));
        let b = mb.add_body(Body::new("b", 1.0, inertia));
        let mut fi = Frame::at(Vec3::new(-0.05, 0.01, 0.02));
        fi.rotation = Rot3::from_scaled_axis(Vec3::new(0.1, -0.3, 0.2));
        let mut fj = Frame::at(Vec3::new(0.04, -0.02, 0.01));
        fj.rotation = Rot3::from_scaled_axis(Vec3::new(-0.2, 0.1, 0.4));
        let i = mb.add_marker("a.i", BodyRef::Body(a), fi);
        let j = mb.add_marker("b.j", BodyRef::Body(b), fj);
        (mb.build().unwrap(), i, j)
    }

    /// A state of the two bodies of [`two_bodies`] with I at `d` (m) from J and turned by the
    /// rotation vector `theta` (rad), both in J's frame, body J spinning at `spin` (rad/s)
    /// about a skew axis and moving, I moving relative to J at `(d', ω)` = `rates` (J's frame).
    pub(crate) fn pair_state(
        model: &Model,
        (mi, mj): (MarkerId, MarkerId),
        d: Vec3,
        theta: Vec3,
        spin: f64,
        rates: (Vec3, Vec3),
    ) -> Vec<BodyKin> {
        let frame = |m: MarkerId| {
            let f = &model.markers()[m.0].frame;
            (f.origin, *f.rotation.matrix())
        };
        let (s_i, r_i) = frame(mi);
        let (s_j, r_j) = frame(mj);
        let a_b = *Rot3::from_scaled_axis(Vec3::new(0.7, -0.4, 1.9)).matrix();
        let omega_b = Vec3::new(0.2, -0.5, 1.0).normalize() * spin + Vec3::new(3.0, -2.0, 1.0);
        let r_b = Vec3::new(0.01, -0.02, 0.03);
        let v_b = Vec3::new(0.5, -0.3, 0.2);
        let a_jm = a_b * r_j;
        let p_j = r_b + a_b * s_j;
        let a_a = a_jm * Rot3::from_scaled_axis(theta).matrix() * r_i.transpose();
        let p_i = p_j + a_jm * d;
        let r_a = p_i - a_a * s_i;
        let omega_a = omega_b + a_jm * rates.1;
        // I's origin moves with J's rigid field plus the relative rate.
        let v_pi = v_b + omega_b.cross(&(p_i - r_b)) + a_jm * rates.0;
        let v_a = v_pi - omega_a.cross(&(a_a * s_i));
        vec![
            crate::snapshot::body_kin(&r_a, &a_a, &v_a, &omega_a),
            crate::snapshot::body_kin(&r_b, &a_b, &v_b, &omega_b),
        ]
    }

    /// `pair_state` reproduces the relative motion it was asked for (to rounding: 1e-12).
    #[test]
    fn pair_state_has_the_requested_relative_motion() {
        let (model, mi, mj) = two_bodies();
        let (d, th) = (Vec3::new(0.2, 1e-3, -2e-3), Vec3::new(1e-3, -2e-3, 5e-4));
        let rates = (Vec3::new(0.1, -0.2, 0.3), Vec3::new(-1.0, 2.0, 0.5));
        let bodies = pair_state(&model, (mi, mj), d, th, 300.0, rates);
        let ground = BodyKin::ground();
        let kin = Kinematics::new(0.0, &model, &bodies, &ground);
        let rel = RelativeMotion::of(&kin.marker(mi), &kin.marker(mj));
        assert!((rel.position - d).norm() < 1e-12);
        assert!((rel.angles - th).norm() < 1e-12);
        assert!(
            (rel.velocity - rates.0).norm() < 1e-12,
            "{:?}",
            rel.velocity
        );
        assert!((rel.angular_velocity - rates.1).norm() < 1e-12);
    }

    /// Each relative quantity's derivative against central differences through the body
    /// coordinates, at relative rotations from 1e-4 rad (series branch of `c`) to 2.5 rad
    /// (step 1e-6: truncation ~1e-12; round-off `ε |f| / h` ~ 2e-9 for the 8 m/s of `d'`;
    /// bound 1e-8 of `1 + |column|`).
    #[test]
    fn relative_motion_derivatives_match_differences() {
        let (model, mi, mj) = two_bodies();
        let ground = BodyKin::ground();
        let mut worst = 0.0f64;
        for turn in [1e-4, 0.05, 0.8, 2.5] {
            let r_ref = Euler313::new(0.3, 1.1, -0.4).matrix();
            let a = BodyKin::new(
                &r_ref,
                &[0.2, 0.01, -0.02, 0.4, 1.0, turn],
                &[0.3, -0.2, 0.1],
                &[2.0, -3.0, 40.0],
            );
            // Body b oriented so that I's axes are J's turned by `turn` about a skew axis.
            let s_i = *model.markers()[mi.0].frame.rotation.matrix();
            let s_j = *model.markers()[mj.0].frame.rotation.matrix();
            let exp =
                *Rot3::from_scaled_axis(Vec3::new(0.3, -0.5, 0.8).normalize() * turn).matrix();
            let a_b = a.a * s_i * exp.transpose() * s_j.transpose();
            let b = crate::snapshot::body_kin(
                &Vec3::new(0.0, 0.001, -0.002),
                &a_b,
                &Vec3::new(-0.1, 0.2, 0.0),
                &(a.omega() + Vec3::new(0.5, -1.0, 2.0)),
            );
            let bodies = [a, b];
            let kin = Kinematics::new(0.0, &model, &bodies, &ground);
            let rel = RelativeMotion::of(&kin.marker(mi), &kin.marker(mj));
            assert!((rel.angles.norm() - turn).abs() < 1e-12 * (1.0 + turn));
            let jac = RelativeJacobian::of(&kin.marker(mi), &kin.marker(mj), &rel);
            type Quantity = fn(&RelativeMotion) -> Vec3;
            let quantities: [(&[TwistJacobian; 2], Quantity); 4] = [
                (&jac.position, |r| r.position),
                (&jac.angles, |r| r.angles),
                (&jac.velocity, |r| r.velocity),
                (&jac.angular_velocity, |r| r.angular_velocity),
            ];
            for (qi, (d, f)) in quantities.iter().enumerate() {
                for (s, body) in bodies.iter().enumerate() {
                    let an = coordinate_jacobian(body, &d[s]);
                    for c in 0..12 {
                        let h = 1e-6;
                        let (kp, km) = (body.perturbed(c, h), body.perturbed(c, -h));
                        let (kp, km) = (kin.replacing(s, &kp), kin.replacing(s, &km));
                        let fp = f(&RelativeMotion::of(&kp.marker(mi), &kp.marker(mj)));
                        let fm = f(&RelativeMotion::of(&km.marker(mi), &km.marker(mj)));
                        let fd = (fp - fm) / (2.0 * h);
                        let err = (fd - an.0.column(c)).norm();
                        worst = worst.max(err / (1.0 + fd.norm()));
                        assert!(
                            err < 1e-8 * (1.0 + fd.norm()),
                            "turn {turn}, quantity {qi}, body {s}, column {c}: {err:e} (fd {fd:?})"
                        );
                    }
                }
            }
        }
        println!("relative motion: worst difference {worst:.1e}");
    }

    /// The series and closed forms of `c` agree where they meet (x = 0.01: the series'
    /// truncation x⁶/1209600 ~ 1e-18, the closed form's cancellation ε/x² ~ 2e-12).
    #[test]
    fn inverse_jacobian_branches_agree() {
        let t = Vec3::new(0.006, -0.008, 0.0);
        let below = inverse_left_jacobian(&(t * (1.0 - 1e-9)));
        let above = inverse_left_jacobian(&(t * (1.0 + 1e-9)));
        assert!(
            (below - above).norm() < 1e-10,
            "{:e}",
            (below - above).norm()
        );
    }
}
