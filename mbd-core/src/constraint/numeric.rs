//! Finite-difference derivatives of a constraint's residual: the defaults behind
//! [`Constraint::jacobian`], [`Constraint::phi_t`] and [`Constraint::acceleration_rhs`].
//!
//! - `Φ_q`: central differences in each coordinate of each body, step `1e-6 (1 + |q|)`;
//!   truncation and round-off both near 1e-10 of the residual's scale.
//! - `Φ_t`: a central difference in time, step 1e-6 s.
//! - `γ`: along the motion `q(τ) = q + u τ` (no acceleration) `Φ''(0) = −γ`, taken from second
//!   differences at steps `h` and `2h`, Richardson-extrapolated (error `O(h⁴)`, `h` = 1e-3 s
//!   scaled by the fastest coordinate rate).
//!
//! These allocate small buffers per call: fine for a user's primitive, which can add its
//! analytic derivatives later for speed.

use super::{Constraint, JacobianBlocks};
use crate::body::BodyRef;
use crate::kinematics::{BodyKin, Kinematics};

fn eval<C: Constraint + ?Sized>(c: &C, kin: &Kinematics, out: &mut [f64]) {
    c.position(kin, out);
}

/// `Φ_q` by central differences, added into `jac`. Markers on the same body share one
/// derivative, written into the first of their blocks. Each body is perturbed through
/// [`Kinematics::replacing`], which holds one body: `kin` itself should have none replaced
/// but the body being differenced (the core passes a full copy when it perturbs another).
pub fn jacobian<C: Constraint + ?Sized>(c: &C, kin: &Kinematics, jac: &mut JacobianBlocks) {
    let n = c.n_equations();
    let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
    let markers = c.markers();
    for (k, id) in markers.iter().enumerate() {
        let BodyRef::Body(b) = kin.marker(*id).body_ref else {
            continue;
        };
        let first = markers
            .iter()
            .position(|m| kin.marker(*m).body_ref == BodyRef::Body(b));
        if first != Some(k) {
            continue;
        }
        let body = kin.body(BodyRef::Body(b));
        let q = body.coordinates();
        for col in 0..6 {
            let h = 1e-6 * (1.0 + q[col].abs());
            let mut qp = q;
            qp[col] += h;
            let mut qm = q;
            qm[col] -= h;
            let (bp, bm) = (body.with_coordinates(&qp), body.with_coordinates(&qm));
            eval(c, &kin.replacing(b.0, &bp), &mut plus);
            eval(c, &kin.replacing(b.0, &bm), &mut minus);
            for row in 0..n {
                let mut g = [0.0; 6];
                g[col] = (plus[row] - minus[row]) / (2.0 * h);
                jac.add(k, row, &g);
            }
        }
    }
}

/// `Φ_t` by a central difference in time.
pub fn phi_t<C: Constraint + ?Sized>(c: &C, kin: &Kinematics, out: &mut [f64]) {
    let n = c.n_equations();
    let h = 1e-6;
    let mut minus = vec![0.0; n];
    eval(c, &kin.at_time(kin.t + h), out);
    eval(c, &kin.at_time(kin.t - h), &mut minus);
    for (o, m) in out.iter_mut().zip(&minus) {
        *o = (*o - m) / (2.0 * h);
    }
}

/// `γ` from Richardson-extrapolated second differences of `Φ` along `q + u τ`, `t + τ`.
pub fn acceleration_rhs<C: Constraint + ?Sized>(c: &C, kin: &Kinematics, gamma: &mut [f64]) {
    let n = c.n_equations();
    // Step: 1e-3 of the time the fastest coordinate needs to move one unit (m or rad).
    let rate = kin
        .bodies()
        .iter()
        .flat_map(|b| b.velocities())
        .fold(1.0f64, |a, v| a.max(v.abs()));
    let h = 1e-3 / rate;
    let moved = |tau: f64| -> Vec<BodyKin> {
        kin.bodies()
            .iter()
            .map(|b| {
                let (q, u) = (b.coordinates(), b.velocities());
                b.with_coordinates(&std::array::from_fn(|i| q[i] + u[i] * tau))
            })
            .collect()
    };
    let ground = BodyKin::ground();
    let second = |h: f64, out: &mut [f64]| {
        let (bp, bm) = (moved(h), moved(-h));
        let (mut p, mut m, mut z) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        eval(
            c,
            &Kinematics::new(kin.t + h, kin.model, &bp, &ground),
            &mut p,
        );
        eval(
            c,
            &Kinematics::new(kin.t - h, kin.model, &bm, &ground),
            &mut m,
        );
        eval(c, kin, &mut z);
        for r in 0..n {
            out[r] = (p[r] - 2.0 * z[r] + m[r]) / (h * h);
        }
    };
    let mut coarse = vec![0.0; n];
    second(2.0 * h, &mut coarse);
    second(h, gamma);
    for (g, c2) in gamma.iter_mut().zip(&coarse) {
        *g = -(4.0 * *g - c2) / 3.0;
    }
}
