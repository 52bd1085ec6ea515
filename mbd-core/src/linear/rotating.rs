//! Linearization about a relative equilibrium: a state that is steady in a frame turning at
//! a constant rate `Ω` about a fixed axis (a part spun at constant speed with everything on
//! it at rest relative to it).
//!
//! In the co-rotating frame (aligned with the global frame at the operating time `t0`) every
//! body has coordinates `q̃ = (r̃, ẽ)` with `r = c + R(t)(r̃ − c)` and `A = R(t) R_ref A(ẽ)`,
//! `R(t)` the frame's rotation about the axis through `c`. At `t0` the positions coincide
//! (`q = q̃`), and the inertial rates and accelerations follow from the co-rotating ones:
//!
//! ```text
//! v   = r̃' + Ω×(r̃ − c)                       ė = ẽ' + B⁻¹Aᵀ Ω
//! r'' = r̃'' + 2 Ω×r̃' + Ω×(Ω×(r̃ − c))         ë = B⁻¹(Aᵀ(Ω×ω̃ + A(B ẽ'' + Ḃ ẽ')) − Ḃ(e, ė) ė)
//! ```
//!
//! (`ω̃ = A B ẽ'` the angular velocity relative to the frame; `ω' = A(B ë + Ḃ ė)`). With this
//! map `(δq, δu, δa) = (δq̃, D₁ δq̃ + δq̃', E₀ δq̃ + E₁ δq̃' + δq̃'')` (its derivatives taken by
//! central differences per body), the variation `M δa + C δu + K δq + Φ_qᵀ δλ` of the
//! inertial equations ([`super::linearize`]) becomes the co-rotating
//!
//! ```text
//! M δq̃'' + (C + M E₁) δq̃' + (K + C D₁ + M E₀) δq̃ + Φ_qᵀ δλ = 0
//! ```
//!
//! whose coefficients are constant when the state is a relative equilibrium and the model is
//! symmetric about the axis (gravity along it, constraints turning with the frame): the
//! Coriolis (gyroscopic) terms sit in `M E₁`, the centrifugal ones in `M E₀`. It is reduced
//! with the same null space `N` of `Φ_q` and solved like any linearization. The state is
//! checked first: its velocities and accelerations must be those of the rigid rotation
//! (`q̃' = q̃'' = 0`).

use super::{LinearError, Linearization, OperatingPoint, freedoms, reduced, solved_state};
use crate::kinematics::BodyKin;
use crate::math::{Mat3, Vec3};
use crate::model::Model;
use nalgebra::DMatrix;

/// A steady rotation of the frame: rate `rate` (rad/s, right-handed) about the unit `axis`
/// through `point` (global, m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spin {
    /// Unit axis, global.
    pub axis: Vec3,
    /// A point on the axis, global, m.
    pub point: Vec3,
    /// Rate, rad/s.
    pub rate: f64,
}

/// Inertial `(u, a)` of one body from its co-rotating `(q̃, q̃', q̃'')` at the aligned time.
fn inertial(
    reference: &Mat3,
    spin: &Spin,
    q: &[f64; 6],
    qd: &[f64; 6],
    qdd: &[f64; 6],
) -> ([f64; 6], [f64; 6]) {
    let w = spin.axis * spin.rate;
    let r = Vec3::new(q[0], q[1], q[2]) - spin.point;
    let (vr, ar) = (
        Vec3::new(qd[0], qd[1], qd[2]),
        Vec3::new(qdd[0], qdd[1], qdd[2]),
    );
    let rel = BodyKin::new(reference, q, &qd[..3], &qd[3..]);
    let b_inv = rel.b.try_inverse().unwrap_or_else(Mat3::zeros);
    let e_dot = rel.e_dot + b_inv * rel.a.transpose() * w;
    let v = vr + w.cross(&r);
    let acc = ar + 2.0 * w.cross(&vr) + w.cross(&w.cross(&r));
    let e_ddot_rel = Vec3::new(qdd[3], qdd[4], qdd[5]);
    let omega_rel_dot = rel.a * (rel.b * e_ddot_rel + rel.b_dot_e_dot);
    let omega_dot = w.cross(&rel.omega()) + omega_rel_dot;
    let abs = BodyKin::new(reference, q, v.as_slice(), e_dot.as_slice());
    let e_ddot = b_inv * (rel.a.transpose() * omega_dot - abs.b_dot_e_dot);
    (
        [v.x, v.y, v.z, e_dot.x, e_dot.y, e_dot.z],
        [acc.x, acc.y, acc.z, e_ddot.x, e_ddot.y, e_ddot.z],
    )
}

/// Linearize `model` about `point` in the frame turning with `spin`: the modes of small
/// motions about a relative equilibrium (module docs). Refused with
/// [`LinearError::NotSteady`] if the bodies at `point` do not turn rigidly with `spin`.
pub fn linearize_rotating(
    model: &Model,
    point: &OperatingPoint,
    spin: &Spin,
) -> Result<Linearization, LinearError> {
    let (mut dae, y, yp) = solved_state(model, point)?;
    let l = dae.layout;
    let length = model.length_scale();
    // The state must be the rigid rotation: q̃' = q̃'' = 0.
    let zero = [0.0; 6];
    let mut worst: (f64, usize) = (0.0, 0);
    for b in 0..l.n_bodies {
        let q: [f64; 6] = std::array::from_fn(|k| y[l.q(b)][k]);
        let (u, a) = inertial(&point.reference[b], spin, &q, &zero, &zero);
        let scale = |k: usize| if k < 3 { 1.0 } else { length };
        for k in 0..6 {
            let du = (u[k] - y[l.u(b)][k]).abs() * scale(k);
            let da = (a[k] - yp[l.u(b)][k]).abs() * scale(k);
            let rel = du / (spin.rate.abs() * length).max(1e-300)
                + da / (spin.rate * spin.rate * length).max(1e-300);
            if rel > worst.0 {
                worst = (rel, b);
            }
        }
    }
    if worst.0 > 1e-6 {
        return Err(LinearError::NotSteady {
            body: model.bodies()[worst.1].name.clone(),
            mismatch: worst.0,
        });
    }
    let basis = freedoms(model, &mut dae)?;
    let full = dae.second_order(point.t, &y, &yp);
    // D₁ = ∂u/∂q̃, E₀ = ∂a/∂q̃, E₁ = ∂a/∂q̃' at q̃' = q̃'' = 0, per body (block diagonal).
    let n = 6 * l.n_bodies;
    let (mut d1, mut e0, mut e1) = (
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
    );
    for b in 0..l.n_bodies {
        let q: [f64; 6] = std::array::from_fn(|k| y[l.q(b)][k]);
        let reference = &point.reference[b];
        for c in 0..6 {
            // Steps: 1e-6 of a metre or radian (q), of the spin rate (q̃').
            let h = 1e-6;
            let (mut qp, mut qm) = (q, q);
            qp[c] += h;
            qm[c] -= h;
            let (up, ap) = inertial(reference, spin, &qp, &zero, &zero);
            let (um, am) = inertial(reference, spin, &qm, &zero, &zero);
            let hd = 1e-6 * spin.rate.abs().max(1.0);
            let (mut vp, mut vm) = (zero, zero);
            vp[c] += hd;
            vm[c] -= hd;
            let (_, bp) = inertial(reference, spin, &q, &vp, &zero);
            let (_, bm) = inertial(reference, spin, &q, &vm, &zero);
            for i in 0..6 {
                d1[(6 * b + i, 6 * b + c)] = (up[i] - um[i]) / (2.0 * h);
                e0[(6 * b + i, 6 * b + c)] = (ap[i] - am[i]) / (2.0 * h);
                e1[(6 * b + i, 6 * b + c)] = (bp[i] - bm[i]) / (2.0 * hd);
            }
        }
    }
    let stiffness = &full.stiffness + &full.damping * &d1 + &full.mass * &e0;
    let damping = &full.damping + &full.mass * &e1;
    Ok(reduced(&dae, basis, &full.mass, &damping, &stiffness))
}
