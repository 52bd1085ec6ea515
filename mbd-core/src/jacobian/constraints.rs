//! The constraint contributions to the iteration matrix: `Φ_q` into the `λ` and `μ` rows,
//! `Φ_qᵀ` into the body rows, and the curvature terms `∂(Φ_qᵀλ)/∂q` and
//! `∂(Φ_q u + Φ_t)/∂q`.
//!
//! The curvature terms come from the constraint's second derivatives when it gives them
//! ([`Constraint::hessian`](crate::constraint::Constraint::hessian)): with `H^r_kl` the block
//! of row `r` and marker slots `k, l` on bodies `b_k, b_l`,
//!
//! ```text
//! ∂(Φ_qᵀλ)_{b_k,i}/∂q_{b_l,c}  += λ_r H^r_kl[i][c]
//! ∂(Φ_q u + Φ_t)_r/∂q_{b_l,c}  += Σ_i H^r_kl[i][c] u_{b_k,i} + ∂Φ_t,r/∂q_{l,c}
//! ```
//!
//! summed over the slots on each body, ground slots dropped. Otherwise they are differences
//! of `Φ_q` (forward from the state for an analytic `Φ_q`, central for a numeric one). Both
//! paths visit the same entries in the same order.

use super::{Sink, body_row};
use crate::constraint::{HessianBlocks, JacobianBlocks};
use crate::dae::Dae;
use crate::kinematics::{BodyKin, Kinematics};
use crate::layout::Layout;

impl Dae<'_> {
    pub(super) fn assemble_constraints<S: Sink>(&mut self, t: f64, y: &[f64], sink: &mut S) {
        let l = self.layout;
        let model = self.model;
        let lambda = &y[l.lambda()];
        let mut s = self.jac_scratch.take().unwrap_or_else(|| self.scratch());
        let mut copied = false;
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
            // From the constraint's own second derivatives if it gives them.
            let target = CurvatureTarget {
                bodies,
                unique,
                lambda,
                y,
                l: &l,
                row0: rows.start,
            };
            let nplus = 6 * unique.len() + n;
            let nh = HessianBlocks::buffer_len(n, bodies.len());
            s.hessian[..nh].fill(0.0);
            let kin = Kinematics::new(t, model, &self.ws.bodies, &self.ws.ground);
            let mut hess = HessianBlocks::new(n, bodies.len(), &mut s.hessian[..nh]);
            if c.hessian(&kin, &mut hess) {
                for &b_in in unique.iter() {
                    let columns = &mut s.columns[..6 * nplus];
                    columns.fill(0.0);
                    target.analytic_columns(&hess, b_in, columns);
                    for (col, out) in columns.chunks_exact(nplus).enumerate() {
                        target.emit(b_in, col, out, 1.0, sink);
                    }
                }
                continue;
            }
            // Otherwise by differences. An analytic Φ_q is differenced forward from the
            // blocks already evaluated at the state; a numeric one (itself a difference of
            // Φ) centrally, with a larger step.
            let nblk = bodies.len() * n * 6;
            let central = !c.analytic_jacobian();
            let outer = if central { 1e-4 } else { 3e-8 };
            if !central {
                s.plus_base[..nplus].fill(0.0);
                target.accumulate(
                    &self.ws.blocks[start..start + nblk],
                    &self.ws.phi_t[rows.clone()],
                    1.0,
                    &mut s.plus_base[..nplus],
                );
            }
            // The perturbed body is changed in a copy of the kinematics, not through
            // `Kinematics::replacing`, which the constraint's own numeric Φ_q needs for the
            // body it perturbs in turn.
            if !copied {
                s.perturbed_bodies.copy_from_slice(&self.ws.bodies);
                copied = true;
            }
            for &b_in in unique {
                let k0 = self.ws.bodies[b_in];
                let q0 = k0.coordinates();
                for (col, &x) in q0.iter().enumerate() {
                    let h = outer * (1.0 + BodyKin::step_magnitude(col, x));
                    s.plus[..nplus].fill(0.0);
                    let steps: &[(f64, f64)] = if central {
                        &[(1.0, 1.0), (-1.0, -1.0)]
                    } else {
                        &[(1.0, 1.0)]
                    };
                    for &(sign, dir) in steps {
                        s.perturbed_bodies[b_in] = k0.perturbed(col, dir * h);
                        let kin = Kinematics::new(t, model, &s.perturbed_bodies, &self.ws.ground);
                        s.blocks[..nblk].fill(0.0);
                        c.jacobian(&kin, &mut JacobianBlocks::new(n, &mut s.blocks[..nblk]));
                        c.phi_t(&kin, &mut s.phi_t[..n]);
                        s.perturbed_bodies[b_in] = k0;
                        target.accumulate(
                            &s.blocks[..nblk],
                            &s.phi_t[..n],
                            sign,
                            &mut s.plus[..nplus],
                        );
                    }
                    let width = if central { 2.0 * h } else { h };
                    if !central {
                        for (p, b) in s.plus[..nplus].iter_mut().zip(&s.plus_base[..nplus]) {
                            *p -= b;
                        }
                    }
                    target.emit(b_in, col, &s.plus[..nplus], 1.0 / width, sink);
                }
            }
        }
        self.jac_scratch = Some(s);
    }
}

/// What the curvature terms of one constraint are written against: its marker bodies
/// (`None` for ground), the distinct bodies (slots of the curvature column), `λ`, the state
/// and the constraint's first row.
struct CurvatureTarget<'a> {
    bodies: &'a [Option<usize>],
    unique: &'a [usize],
    lambda: &'a [f64],
    y: &'a [f64],
    l: &'a Layout,
    row0: usize,
}

impl CurvatureTarget<'_> {
    /// Adds to `columns` the six columns of the coordinates of body `b_in` (`columns[c]`,
    /// each of length `6 U + n`) from the analytic blocks: per distinct body,
    /// `Σ_r λ_r Σ_{k,l} H^r_kl[·][c]` (6 entries), then per row
    /// `Σ_{k,l} Σ_i H^r_kl[i][c] u_{b_k,i} + Σ_l ∂Φ_t,r/∂q_{l,c}`, with `l` over the slots on
    /// `b_in` and `k` over all slots off ground.
    fn analytic_columns(&self, h: &HessianBlocks, b_in: usize, columns: &mut [f64]) {
        let nu = self.unique.len();
        let stride = columns.len() / 6;
        for (sl, bl) in self.bodies.iter().enumerate() {
            if *bl != Some(b_in) {
                continue;
            }
            for r in 0..h.n_equations() {
                let lam = self.lambda[self.row0 + r];
                let rate = 6 * nu + r;
                for c in 0..6 {
                    columns[c * stride + rate] += h.phi_t_gradient(r, sl, c);
                }
                for (sk, bk) in self.bodies.iter().enumerate() {
                    let Some(bk) = *bk else { continue };
                    let slot = self.slot(bk);
                    let u = &self.y[self.l.u(bk)];
                    let block = h.block(r, sk, sl);
                    for (i, ui) in u.iter().enumerate() {
                        for c in 0..6 {
                            let v = block[6 * i + c];
                            columns[c * stride + 6 * slot + i] += lam * v;
                            columns[c * stride + rate] += v * ui;
                        }
                    }
                }
            }
        }
    }

    /// Writes `scale · out` (one of `analytic_columns` or as filled by `accumulate`) as
    /// column `col` of body `b_in`: the body rows of every distinct body, then the `μ` rows.
    fn emit<S: Sink>(&self, b_in: usize, col: usize, out: &[f64], scale: f64, sink: &mut S) {
        let l = self.l;
        let qcol = l.q(b_in).start + col;
        for (slot, &b_out) in self.unique.iter().enumerate() {
            for cc in 0..6 {
                sink.add(body_row(l, b_out, cc), qcol, out[6 * slot + cc] * scale);
            }
        }
        let nu = self.unique.len();
        for r in 0..out.len() - 6 * nu {
            sink.add(l.mu().start + self.row0 + r, qcol, out[6 * nu + r] * scale);
        }
    }

    /// Adds `sign` times the curvature sums of one evaluation of `Φ_q` (`blocks`) and `Φ_t`
    /// to `out`: per distinct body (slot), `Σ blockᵀλ` (6 entries); then per row,
    /// `block·u + Φ_t` (the difference path).
    fn accumulate(&self, blocks: &[f64], phi_t: &[f64], sign: f64, out: &mut [f64]) {
        let n = phi_t.len();
        let nu = self.unique.len();
        for (k, b) in self.bodies.iter().enumerate() {
            let Some(b) = *b else { continue };
            let slot = self.slot(b);
            let u = &self.y[self.l.u(b)];
            for r in 0..n {
                for cc in 0..6 {
                    let v = blocks[(k * n + r) * 6 + cc];
                    out[6 * slot + cc] += sign * v * self.lambda[self.row0 + r];
                    out[6 * nu + r] += sign * v * u[cc];
                }
            }
        }
        for r in 0..n {
            out[6 * nu + r] += sign * phi_t[r];
        }
    }

    fn slot(&self, b: usize) -> usize {
        self.unique.iter().position(|x| *x == b).expect("listed")
    }
}
