//! The force-element contributions to the iteration matrix: `−∂(F, Q_e)/∂(q, u)` of every
//! element: analytic where the element provides `∂(F_b, n_b)/∂(q_c, u_c)`
//! ([`crate::force::ForceElement::jacobian`]), by forward differences local to the element
//! otherwise.
//!
//! From the element's blocks, with `Q_r = F` and `Q_e = Bᵀ Aᵀ n` per body `b`:
//!
//! ```text
//! ∂Q_e/∂(q_c, u_c) = BᵀAᵀ ∂n/∂(q_c, u_c)
//!                  + [c = b, angle column k]  (∂B/∂e_k)ᵀ n' − Bᵀ (B_k × n'),   n' = Aᵀ n
//! ```
//!
//! (`∂A/∂e_k = A [B_k]ₓ`, `B_k` the k-th column of `B`, `∂B/∂ψ = 0`), which needs the torque
//! `n` itself: one evaluation of the element's load. Both paths visit the same entries in the
//! same order (every row of every body of the element against every column of every body).

use super::Sink;
use crate::dae::Dae;
use crate::force::{BLOCK, ForceJacobian, ForceSink};
use crate::kinematics::{BodyKin, Kinematics};
use crate::math::{Mat3, Vec3};

impl Dae<'_> {
    pub(super) fn assemble_forces<S: Sink>(&mut self, t: f64, sink: &mut S) {
        let l = self.layout;
        let model = self.model;
        let mut s = self.jac_scratch.take().unwrap_or_else(|| self.scratch());
        for (fi, element) in model.forces().iter().enumerate() {
            let unique = &s.force_bodies[fi];
            if unique.is_empty() {
                continue;
            }
            let kin = Kinematics::new(t, model, &self.ws.bodies, &self.ws.ground);
            let provided = element.jacobian(&kin, &mut ForceJacobian::new(unique, &mut s.fjac));
            if provided {
                // The torques n_b at the state itself, for the derivative of BᵀAᵀ.
                for &b in unique {
                    s.force[b] = Vec3::zeros();
                    s.torque[b] = Vec3::zeros();
                }
                element.load(&kin, &mut ForceSink::new(&mut s.force, &mut s.torque));
                // Torque rows to Q_e rows, in place: BᵀAᵀ ∂n, plus the derivative of BᵀAᵀ.
                let n = unique.len();
                for (co, &b_out) in unique.iter().enumerate() {
                    let out_kin = &self.ws.bodies[b_out];
                    let bt_at = out_kin.b.transpose() * out_kin.a.transpose();
                    let d_bt_at_n = [0, 1, 2].map(|a| map_derivative(out_kin, a, &s.torque[b_out]));
                    for (ci, &b_in) in unique.iter().enumerate() {
                        let block = &mut s.fjac[(co * n + ci) * BLOCK..][..BLOCK];
                        for col in 0..12 {
                            let d_n = Vec3::new(block[36 + col], block[48 + col], block[60 + col]);
                            let mut dqe = bt_at * d_n;
                            if b_in == b_out && (3..6).contains(&col) {
                                dqe += d_bt_at_n[col - 3];
                            }
                            for i in 0..3 {
                                block[36 + 12 * i + col] = dqe[i];
                            }
                        }
                    }
                }
                for (ci, &b_in) in unique.iter().enumerate() {
                    for col in 0..12 {
                        let ycol = if col < 6 {
                            l.q(b_in).start + col
                        } else {
                            l.u(b_in).start + col - 6
                        };
                        for (co, &b_out) in unique.iter().enumerate() {
                            let block = &s.fjac[(co * n + ci) * BLOCK..][..BLOCK];
                            let (u, g) = (l.u(b_out).start, l.gamma(b_out).start);
                            for i in 0..3 {
                                sink.add(u + i, ycol, -block[12 * i + col]);
                                sink.add(g + i, ycol, -block[36 + 12 * i + col]);
                            }
                        }
                    }
                }
                continue;
            }
            // Forward differences from the element's load at the state itself.
            generalized_load(
                element.as_ref(),
                &kin,
                unique,
                None,
                &self.ws.bodies,
                &mut s.force,
                &mut s.torque,
                &mut s.base,
            );
            for &b_in in unique {
                let k0 = self.ws.bodies[b_in];
                let (q0, u0) = (k0.coordinates(), k0.velocities());
                for col in 0..12 {
                    let x = if col < 6 { q0[col] } else { u0[col - 6] };
                    let h = 3e-8 * (1.0 + BodyKin::step_magnitude(col, x));
                    let kp = k0.perturbed(col, h);
                    let kin = Kinematics::new(t, model, &self.ws.bodies, &self.ws.ground)
                        .replacing(b_in, &kp);
                    generalized_load(
                        element.as_ref(),
                        &kin,
                        unique,
                        Some((b_in, &kp)),
                        &self.ws.bodies,
                        &mut s.force,
                        &mut s.torque,
                        &mut s.dq,
                    );
                    let ycol = if col < 6 {
                        l.q(b_in).start + col
                    } else {
                        l.u(b_in).start + col - 6
                    };
                    for (slot, &b_out) in unique.iter().enumerate() {
                        let df = (s.dq[2 * slot] - s.base[2 * slot]) / h;
                        let dqe = (s.dq[2 * slot + 1] - s.base[2 * slot + 1]) / h;
                        for i in 0..3 {
                            sink.add(l.u(b_out).start + i, ycol, -df[i]);
                            sink.add(l.gamma(b_out).start + i, ycol, -dqe[i]);
                        }
                    }
                }
            }
        }
        self.jac_scratch = Some(s);
    }
}

/// The load of one force element as generalized forces `(F, Q_e)` per distinct body, into
/// `out[2 slot]` and `out[2 slot + 1]`; `replaced` is the body whose kinematics in `kin`
/// differ from `bodies`.
#[allow(clippy::too_many_arguments)]
fn generalized_load(
    element: &dyn crate::force::ForceElement,
    kin: &Kinematics,
    unique: &[usize],
    replaced: Option<(usize, &BodyKin)>,
    bodies: &[BodyKin],
    force: &mut [Vec3],
    torque: &mut [Vec3],
    out: &mut [Vec3],
) {
    for &b in unique {
        force[b] = Vec3::zeros();
        torque[b] = Vec3::zeros();
    }
    element.load(kin, &mut ForceSink::new(force, torque));
    for (slot, &b) in unique.iter().enumerate() {
        let kb = match replaced {
            Some((r, k)) if r == b => k,
            _ => &bodies[b],
        };
        out[2 * slot] = force[b];
        out[2 * slot + 1] = kb.b.transpose() * (kb.a.transpose() * torque[b]);
    }
}

/// `(∂(BᵀAᵀ)/∂e_k) n = (∂B/∂e_k)ᵀ n' − Bᵀ (B_k × n')` with `n' = Aᵀ n` (module docs).
fn map_derivative(k: &BodyKin, angle: usize, n: &Vec3) -> Vec3 {
    let n_body = k.a.transpose() * n;
    let d_b = match angle {
        0 => Mat3::zeros(),
        1 => k.b_theta,
        _ => k.b_phi,
    };
    d_b.transpose() * n_body - k.b.transpose() * k.b.column(angle).cross(&n_body)
}

#[cfg(test)]
mod tests {
    use crate::body::{Body, BodyRef, MarkerId, cuboid_inertia};
    use crate::dae::Dae;
    use crate::force::{
        ForceElement, ForceJacobian, ForceSink, axis_twist, point_twist, point_velocity_twist,
    };
    use crate::kinematics::Kinematics;
    use crate::math::{Frame, Rot3, Vec3, skew};
    use crate::model::ModelBuilder;

    /// A damped spring from a body point to a fixed point plus a torsional spring turning a
    /// body axis towards a fixed direction: `f = −k (p − p0) − c ṗ` at `p`, `n = k_t a0 × a`.
    /// With `analytic == false` the core differences its load.
    struct Tether {
        m: [MarkerId; 1],
        analytic: bool,
    }

    const P0: Vec3 = Vec3::new(0.0, 0.02, -0.01);
    const A0: Vec3 = Vec3::new(0.0, 0.0, 1.0);
    const K: f64 = 5e4;
    const C: f64 = 30.0;
    const KT: f64 = 800.0;

    impl ForceElement for Tether {
        fn name(&self) -> &str {
            "tether"
        }
        fn markers(&self) -> &[MarkerId] {
            &self.m
        }
        fn load(&self, kin: &Kinematics, sink: &mut ForceSink) {
            let m = kin.marker(self.m[0]);
            sink.add_force_at_marker(&m, &(-K * (m.origin() - P0) - C * m.velocity()));
            sink.add_torque(m.body_ref, &(KT * A0.cross(&m.axis(0))));
        }
        fn jacobian(&self, kin: &Kinematics, jac: &mut ForceJacobian) -> bool {
            if !self.analytic {
                return false;
            }
            let m = kin.marker(self.m[0]);
            let rho = m.body.a * m.s_body;
            let f = -K * (m.origin() - P0) - C * m.velocity();
            let d_f = point_twist(&rho) * -K - point_velocity_twist(&m.body.omega(), &rho) * C;
            let b = m.body_ref;
            jac.add_force_at(b, b, m.body, &rho, &f, &d_f, &crate::force::arm_twist(&rho));
            jac.add_torque(b, b, m.body, &(skew(&A0) * axis_twist(&m.axis(0)) * KT));
            true
        }
    }

    /// The iteration matrix of the tethered body, and the row of each of its entries.
    fn matrix(analytic: bool) -> std::collections::BTreeMap<(usize, usize), f64> {
        let mut mb = ModelBuilder::new();
        let body = mb.add_body(
            Body::new("b", 2.0, cuboid_inertia(2.0, 0.1, 0.2, 0.3))
                .at(Vec3::new(0.05, -0.02, 0.01))
                .oriented(Rot3::from_scaled_axis(Vec3::new(0.4, -0.9, 0.3)))
                .with_velocity(Vec3::new(0.3, -0.1, 0.2))
                .with_angular_velocity(Vec3::new(5.0, -20.0, 60.0)),
        );
        let mut frame = Frame::at(Vec3::new(0.1, 0.03, -0.02));
        frame.rotation = Rot3::from_scaled_axis(Vec3::new(0.2, 0.1, -0.3));
        let m = mb.add_marker("b.m", BodyRef::Body(body), frame);
        mb.add_force(Tether { m: [m], analytic });
        let model = mb.build().unwrap();
        let mut dae = Dae::new(&model, 0.5);
        let y = dae.initial_guess();
        let nnz = dae.jacobian_pattern().nnz();
        let mut vals = vec![0.0; nnz];
        assert_eq!(dae.jacobian_values(0.0, &y, 1e4, &mut vals), 0);
        let p = dae.jacobian_pattern();
        let mut entries = std::collections::BTreeMap::new();
        for c in 0..p.n() {
            let span = p.col_ptr()[c]..p.col_ptr()[c + 1];
            for (&r, &v) in p.row_idx()[span.clone()].iter().zip(&vals[span]) {
                entries.insert((r, c), v);
            }
        }
        entries
    }

    /// The analytic path (element blocks mapped to `Q_e`, with the derivative of `BᵀAᵀ`)
    /// against the difference path on a turned, spinning body: the entries of both patterns
    /// (each keeps what is nonzero at its samples, and the differences' round-off can differ
    /// from the closed forms' exact zeros; an entry absent from one is 0 there) within the
    /// forward differences' truncation relative to the largest entry of their row
    /// (or 1, each row having its own unit). The truncation is `h f''/2` with
    /// `h = 3e-8 (1 + |x|)`: the load is linear in `r` and `v` and varies on the scale of
    /// 1 rad in the angles (`f'' ~ f'`), so at most ~3e-8 of the row (measured: 1.4e-9);
    /// bound 1e-6. Without the `BᵀAᵀ` derivative the angle columns of the
    /// `Γ` rows would be off by `|n| ~ 1e2` N m against row scales ~1e3 N m/rad, i.e. 1e-1.
    #[test]
    fn analytic_path_matches_the_difference_path() {
        let (an, fd) = (matrix(true), matrix(false));
        let n = an
            .keys()
            .chain(fd.keys())
            .map(|e| e.0 + 1)
            .max()
            .unwrap_or(0);
        let (mut scale, mut diff) = (vec![1.0f64; n], vec![0.0f64; n]);
        for &(r, c) in an.keys().chain(fd.keys()) {
            let (a, f) = (an.get(&(r, c)).copied(), fd.get(&(r, c)).copied());
            let (a, f) = (a.unwrap_or(0.0), f.unwrap_or(0.0));
            scale[r] = scale[r].max(f.abs());
            diff[r] = diff[r].max((a - f).abs());
        }
        let worst = diff
            .iter()
            .zip(&scale)
            .map(|(d, s)| d / s)
            .fold(0.0, f64::max);
        println!("analytic vs difference path: {worst:.1e} of the row");
        assert!(worst < 1e-6, "{worst:e} of the row");
    }
}
