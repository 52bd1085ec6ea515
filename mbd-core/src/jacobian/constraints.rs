//! The constraint contributions to the iteration matrix: `Φ_q` into the `λ` and `μ` rows,
//! `Φ_qᵀ` into the body rows, and the curvature terms `∂(Φ_qᵀλ)/∂q` and
//! `∂(Φ_q u + Φ_t)/∂q`.

use super::{Sink, body_row, fd_magnitude};
use crate::constraint::JacobianBlocks;
use crate::dae::Dae;
use crate::kinematics::Kinematics;

impl Dae<'_> {
    pub(super) fn assemble_constraints(&mut self, t: f64, y: &[f64], sink: &mut dyn Sink) {
        let l = self.layout;
        let model = self.model;
        let lambda = &y[l.lambda()];
        let mut s = self.jac_scratch.take().unwrap_or_else(|| self.scratch());
        for (ci, c) in model.constraints().iter().enumerate() {
            let rows = model.constraint_rows(ci);
            let n = rows.len();
            let (bodies, unique) = &s.constraint_bodies[ci];
            let start = self.ws.block_start[ci];
            // First derivatives: Φ_q into the λ and μ rows, Φ_qᵀ into the body rows.
            for (k, b) in bodies.iter().enumerate() {
                let Some(b) = *b else { continue };
                for r in 0..n {
                    for col in 0..6 {
                        let v = self.ws.blocks[start + (k * n + r) * 6 + col];
                        let (qc, uc) = (l.q(b).start + col, l.u(b).start + col);
                        let (lc, mc) = (
                            l.lambda().start + rows.start + r,
                            l.mu().start + rows.start + r,
                        );
                        sink.add(lc, qc, v);
                        sink.add(mc, uc, v);
                        sink.add(body_row(&l, b, col), lc, v);
                        sink.add(qc, mc, v);
                    }
                }
            }
            // Curvature: ∂(Φ_qᵀλ)/∂q into the body rows, ∂(Φ_q u + Φ_t)/∂q into the μ rows.
            // An analytic Φ_q is differenced forward from the blocks already evaluated at the
            // state; a numeric one (itself a difference of Φ) centrally, with a larger step.
            let nblk = bodies.len() * n * 6;
            let nplus = 6 * unique.len() + n;
            let central = !c.analytic_jacobian();
            let outer = if central { 1e-4 } else { 3e-8 };
            if !central {
                s.plus_base[..nplus].fill(0.0);
                accumulate_curvature(
                    &self.ws.blocks[start..start + nblk],
                    &self.ws.phi_t[rows.clone()],
                    1.0,
                    bodies,
                    unique,
                    lambda,
                    y,
                    &l,
                    rows.start,
                    &mut s.plus_base[..nplus],
                );
            }
            for &b_in in unique {
                let k0 = self.ws.bodies[b_in];
                let q0 = k0.coordinates();
                for (col, &x) in q0.iter().enumerate() {
                    let h = outer * (1.0 + fd_magnitude(col, x));
                    s.plus[..nplus].fill(0.0);
                    let steps: &[(f64, f64)] = if central {
                        &[(1.0, 1.0), (-1.0, -1.0)]
                    } else {
                        &[(1.0, 1.0)]
                    };
                    for &(sign, dir) in steps {
                        let kp = k0.perturbed(col, dir * h);
                        let kin = Kinematics::new(t, model, &self.ws.bodies, &self.ws.ground)
                            .replacing(b_in, &kp);
                        s.blocks[..nblk].fill(0.0);
                        c.jacobian(&kin, &mut JacobianBlocks::new(n, &mut s.blocks[..nblk]));
                        c.phi_t(&kin, &mut s.phi_t[..n]);
                        accumulate_curvature(
                            &s.blocks[..nblk],
                            &s.phi_t[..n],
                            sign,
                            bodies,
                            unique,
                            lambda,
                            y,
                            &l,
                            rows.start,
                            &mut s.plus[..nplus],
                        );
                    }
                    let width = if central { 2.0 * h } else { h };
                    if !central {
                        for (p, b) in s.plus[..nplus].iter_mut().zip(&s.plus_base[..nplus]) {
                            *p -= b;
                        }
                    }
                    let qcol = l.q(b_in).start + col;
                    for (slot, &b_out) in unique.iter().enumerate() {
                        for cc in 0..6 {
                            sink.add(body_row(&l, b_out, cc), qcol, s.plus[6 * slot + cc] / width);
                        }
                    }
                    for r in 0..n {
                        sink.add(
                            l.mu().start + rows.start + r,
                            qcol,
                            s.plus[6 * unique.len() + r] / width,
                        );
                    }
                }
            }
        }
        self.jac_scratch = Some(s);
    }
}

/// Adds `sign` times the curvature sums of one constraint evaluation to `out`: per distinct
/// body (slot), `Σ blockᵀλ` (6 entries); then per row, `block·u + Φ_t`.
#[allow(clippy::too_many_arguments)]
fn accumulate_curvature(
    blocks: &[f64],
    phi_t: &[f64],
    sign: f64,
    bodies: &[Option<usize>],
    unique: &[usize],
    lambda: &[f64],
    y: &[f64],
    l: &crate::layout::Layout,
    row0: usize,
    out: &mut [f64],
) {
    let n = phi_t.len();
    for (k, b) in bodies.iter().enumerate() {
        let Some(b) = *b else { continue };
        let slot = unique.iter().position(|x| *x == b).expect("listed");
        let u = &y[l.u(b)];
        for r in 0..n {
            for cc in 0..6 {
                let v = blocks[(k * n + r) * 6 + cc];
                out[6 * slot + cc] += sign * v * lambda[row0 + r];
                out[6 * unique.len() + r] += sign * v * u[cc];
            }
        }
    }
    for r in 0..n {
        out[6 * unique.len() + r] += sign * phi_t[r];
    }
}
