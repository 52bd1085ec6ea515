//! The stabilized index-2 (GGL) DAE of the constrained Lagrangian equations.
//!
//! Per body (seed 002, eqs 13-17, with the momenta `Γ = ∂T/∂e'` as unknowns, eq 16), and with
//! `T = m |v|²/2 + ω'ᵀ J ω'/2`, `ω' = B(θ, φ) e'`:
//!
//! ```text
//! q' − u + Φ_qᵀ μ = 0                      kinematics, 6 rows (GGL: μ keeps Φ_q u + Φ_t = 0)
//! m v' − F + Φ_rᵀ λ = 0                    translation, 3 rows
//! Γ − Bᵀ J B e' = 0                        momentum definition, 3 rows (algebraic)
//! Γ' − ∂T/∂e − Q_e + Φ_eᵀ λ = 0            rotation, 3 rows;  ∂T/∂θ = (Jω')·(B_θ e'), ∂T/∂φ = (Jω')·(B_φ e')
//! Φ(q, t) = 0                              one row per constraint equation (λ)
//! Φ_q u + Φ_t = 0                          one row per constraint equation (μ)
//! ```
//!
//! `F = m g + Σ F_i` and `Q_e = Bᵀ Aᵀ n` with `n` the resultant torque about the centre of mass
//! (see [`crate::force`]). `λ`, `μ` and `e'` are algebraic; `μ` is zero on the exact solution.
//!
//! **Singular positions.** Where `Φ_q` loses rank (a flat four-bar), the iteration matrix is
//! singular and, near it, the motions that the dependent rows no longer fix (a loop's
//! folding) are fixed by the constraints only through a gain that vanishes there. Their
//! Newton solution is then uncertain by the residual's round-off over that gain, which near
//! enough to the flat position exceeds any tight tolerance; the tolerances are floored at
//! that uncertainty ([`crate::round_off`]), and runs pass such positions at every tolerance
//! (measured on the 40-loop N-four-bar, `examples::parallelogram`, rtol 1e-6 to 1e-12 over
//! 20 s). Tried before, and measured without a pass at 1e-10: iterative refinement of the
//! solves, row and column equilibration, IDA's dense LU with full difference quotients, a
//! regularized matrix (`−δ` on the multiplier diagonals or on the (velocity row, `λ`) and
//! (`Φ` row, `μ`) pairs, δ from 1e-10 to 1 of their scale, or `δ/c_j` from 1e-13 to 1e-6),
//! zeroing the solution's components at pivots below 1e-4 to 1e-10 of their column,
//! looser tolerances on the Euler rates (10x to 1000x) and zeroing right-hand-side entries
//! within 10-1000 ε of their terms. A run that fails near a rank loss (a mechanism driven
//! through a dead centre) says so: [`crate::simulation::SimulationError::SingularPosition`]
//! names the dependent rows and the time.

use crate::constraint::JacobianBlocks;
use crate::force::ForceSink;
use crate::ida::{CallbackError, DaeProblem, NewtonIterate};
use crate::kinematics::{BodyKin, Kinematics};
use crate::layout::Layout;
use crate::math::{Euler313, Mat3, Vec3};
use crate::model::Model;

/// Scratch and derived quantities, reused by every evaluation (no allocation per call).
pub(crate) struct Workspace {
    pub bodies: Vec<BodyKin>,
    pub ground: BodyKin,
    /// Stacked `Φ`.
    pub phi: Vec<f64>,
    /// Stacked `Φ_t`.
    pub phi_t: Vec<f64>,
    /// Stacked `γ`.
    pub gamma: Vec<f64>,
    /// All constraints' Jacobian blocks; constraint `c` starts at `block_start[c]`.
    pub blocks: Vec<f64>,
    pub block_start: Vec<usize>,
    /// Body index (or `None` for ground) of every block, flat over constraints and markers.
    pub block_body: Vec<Option<usize>>,
    /// First entry of constraint `c` in `block_body`.
    pub block_body_start: Vec<usize>,
    /// Resultant applied force and torque per body (global; torque about the centre of mass).
    pub force: Vec<Vec3>,
    pub torque: Vec<Vec3>,
    /// Per body `Φ_qᵀ λ` and `Φ_qᵀ μ`.
    pub phi_q_t_lambda: Vec<[f64; 6]>,
    pub phi_q_t_mu: Vec<[f64; 6]>,
}

/// The DAE over a model: residual and roots for IDA, plus the evaluations the initial
/// conditions and the results need.
pub struct Dae<'m> {
    pub(crate) model: &'m Model,
    pub(crate) layout: Layout,
    /// Reference rotation `R_ref` of every body: `A = R_ref A313(e)`.
    pub(crate) reference: Vec<Mat3>,
    pub(crate) ws: Workspace,
    /// Bodies are re-based when `|sin θ|` falls below this.
    pub(crate) rebase_threshold: f64,
    /// Sparsity pattern of the iteration matrix, built on first use.
    pub(crate) pattern: Option<crate::jacobian::JacobianPattern>,
    /// The sparse linear solver, when IDA's linear systems are solved here.
    pub(crate) linear: Option<SparseSystem>,
    /// The index-1 acceleration system, built on first use.
    pub(crate) kkt: Option<crate::assembly::KktSystem>,
    /// Buffers of the sparse Jacobian assembly, built on first use.
    pub(crate) jac_scratch: Option<crate::jacobian::JacobianScratch>,
    /// Scatter plan of the Jacobian assembly: `(row, col, value index)` in visiting order.
    pub(crate) jac_plan: Vec<crate::jacobian::PlanEntry>,
    /// Entries outside the pattern with a nonzero value at the last assembly.
    pub(crate) jac_missed: Vec<(usize, usize, f64)>,
    /// Scratch: the largest entry of each row (for the missing entries' scale).
    pub(crate) jac_row_max: Vec<f64>,
    /// Times the sparse solver grew the pattern.
    pub(crate) pattern_growths: usize,
    /// A stop request (non-zero: stop), polled at every residual evaluation (see
    /// [`crate::Simulation::set_interrupt`]).
    pub(crate) interrupt: Option<std::sync::Arc<std::sync::atomic::AtomicUsize>>,
    /// The round-off floors of the tolerances ([`crate::round_off`]; empty: none yet).
    pub(crate) floor: Vec<f64>,
    pub(crate) floor_scratch: crate::round_off::FloorScratch,
}

/// The message of the residual's failure when a stop was requested.
pub(crate) const INTERRUPTED: &str = "stop requested";

/// The faer sparse LU of the iteration matrix and its value buffer.
pub(crate) struct SparseSystem {
    pub(crate) lu: crate::sparse_lu::SystemLu,
    pub(crate) vals: Vec<f64>,
    /// `c_j` of the current factorization.
    c_j: f64,
}

impl<'m> Dae<'m> {
    /// The DAE of `model`; bodies are re-based when `|sin θ|` falls below `rebase_threshold`.
    pub fn new(model: &'m Model, rebase_threshold: f64) -> Self {
        let reference = crate::assembly::initial_references(model);
        let nb = model.bodies().len();
        let layout = Layout {
            n_bodies: nb,
            n_rows: model.n_constraint_rows(),
        };
        let mut block_start = Vec::new();
        let mut block_body = Vec::new();
        let mut block_body_start = Vec::new();
        let mut n_blocks = 0;
        for c in model.constraints() {
            block_start.push(n_blocks);
            block_body_start.push(block_body.len());
            for m in c.markers() {
                block_body.push(model.markers()[m.0].body.id().map(|b| b.0));
            }
            n_blocks += c.markers().len() * c.n_equations() * 6;
        }
        let m = layout.n_rows;
        Dae {
            model,
            layout,
            reference,
            rebase_threshold,
            pattern: None,
            linear: None,
            kkt: None,
            jac_scratch: None,
            jac_plan: Vec::new(),
            jac_missed: Vec::new(),
            jac_row_max: Vec::new(),
            pattern_growths: 0,
            interrupt: None,
            floor: Vec::new(),
            floor_scratch: Default::default(),
            ws: Workspace {
                bodies: vec![BodyKin::ground(); nb],
                ground: BodyKin::ground(),
                phi: vec![0.0; m],
                phi_t: vec![0.0; m],
                gamma: vec![0.0; m],
                blocks: vec![0.0; n_blocks],
                block_start,
                block_body,
                block_body_start,
                force: vec![Vec3::zeros(); nb],
                torque: vec![Vec3::zeros(); nb],
                phi_q_t_lambda: vec![[0.0; 6]; nb],
                phi_q_t_mu: vec![[0.0; 6]; nb],
            },
        }
    }

    /// The model.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    /// The state layout.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Solve IDA's linear systems with the sparse iteration matrix of [`crate::jacobian`] and
    /// faer's sparse LU (symbolic analysis now, numeric refactorization at every setup).
    pub fn use_sparse_solver(&mut self) -> Result<(), String> {
        let pattern = self.jacobian_pattern().clone();
        let lu = crate::sparse_lu::SystemLu::new(&pattern)?;
        self.linear = Some(SparseSystem {
            lu,
            vals: vec![0.0; pattern.nnz()],
            c_j: f64::NAN,
        });
        Ok(())
    }

    /// Times the sparse solver grew the iteration matrix's pattern by entries found nonzero
    /// during the run (see [`crate::jacobian`]).
    pub fn pattern_growths(&self) -> usize {
        self.pattern_growths
    }

    /// Entries of the sparse solver's last LU factors (`L` and `U`), or `None` before its
    /// first factorization or without it.
    pub fn factor_nnz(&self) -> Option<usize> {
        self.linear
            .as_ref()
            .filter(|sys| sys.c_j.is_finite())
            .map(|sys| sys.lu.factor_nnz())
    }

    /// A new LU plan and value buffer for the current pattern.
    fn replan(&mut self, sys: &mut SparseSystem) -> Result<(), CallbackError> {
        let pattern = self.jacobian_pattern();
        sys.lu = crate::sparse_lu::SystemLu::new(pattern).map_err(CallbackError::Fatal)?;
        sys.vals = vec![0.0; pattern.nnz()];
        Ok(())
    }

    /// Form and factor the iteration matrix at `(t, y)` and `c_j` into `sys`.
    fn factor(
        &mut self,
        sys: &mut SparseSystem,
        t: f64,
        c_j: f64,
        y: &[f64],
    ) -> Result<(), CallbackError> {
        if sys.vals.len() != self.jacobian_pattern().nnz() {
            // The pattern grew outside this solver (`Dae::grow_jacobian_pattern` is public).
            self.replan(sys)?;
        }
        while self.jacobian_values(t, y, c_j, &mut sys.vals) > 0 {
            // A matrix that is not finite is refused as it is (IDA retries with a smaller
            // step), not grown into the pattern.
            if self
                .missing_jacobian_entries()
                .iter()
                .any(|e| !e.2.is_finite())
            {
                return Err(CallbackError::Recoverable);
            }
            // Entries outside the pattern (module docs of `jacobian`): grow it, plan the LU
            // afresh and assemble again.
            self.grow_jacobian_pattern();
            self.pattern_growths += 1;
            self.replan(sys)?;
        }
        sys.c_j = c_j;
        // A singular matrix at this step size: IDA retries with a smaller one.
        sys.lu
            .refactor(&sys.vals)
            .map_err(|_| CallbackError::Recoverable)
    }

    /// Replace the bodies' reference rotations (e.g. by those of an operating point).
    pub fn set_references(&mut self, reference: &[Mat3]) {
        self.reference.copy_from_slice(reference);
    }

    /// Reference rotation of body `b`.
    pub fn reference(&self, b: usize) -> &Mat3 {
        &self.reference[b]
    }

    /// Fill the body kinematics from the state `y`.
    pub(crate) fn update_kinematics(&mut self, y: &[f64]) {
        for b in 0..self.layout.n_bodies {
            self.update_body_kinematics(y, b);
        }
    }

    /// Fill body `b`'s kinematics from the state `y`.
    fn update_body_kinematics(&mut self, y: &[f64], b: usize) {
        let q = &y[self.layout.q(b)];
        let u = &y[self.layout.u(b)];
        self.ws.bodies[b] = BodyKin::new(&self.reference[b], q, &u[..3], &u[3..]);
    }

    /// Fill the kinematics of the bodies that carry `markers` from the state `y` (the other
    /// bodies' entries keep whatever they held).
    pub(crate) fn update_kinematics_of(&mut self, y: &[f64], markers: &[crate::body::MarkerId]) {
        for m in markers {
            if let crate::body::BodyRef::Body(id) = self.model.markers()[m.0].body {
                self.update_body_kinematics(y, id.0);
            }
        }
    }

    /// Evaluate `Φ`, `Φ_t` and the Jacobian blocks (and `γ` when `with_gamma`) of every
    /// constraint at the current kinematics.
    pub(crate) fn update_constraints(&mut self, t: f64, with_gamma: bool) {
        let ws = &mut self.ws;
        let kin = Kinematics::new(t, self.model, &ws.bodies, &ws.ground);
        ws.blocks.fill(0.0);
        for (ci, c) in self.model.constraints().iter().enumerate() {
            let rows = self.model.constraint_rows(ci);
            let n = rows.len();
            c.position(&kin, &mut ws.phi[rows.clone()]);
            c.phi_t(&kin, &mut ws.phi_t[rows.clone()]);
            if with_gamma {
                c.acceleration_rhs(&kin, &mut ws.gamma[rows.clone()]);
            }
            let start = ws.block_start[ci];
            let len = c.markers().len() * n * 6;
            let mut jac = JacobianBlocks::new(n, &mut ws.blocks[start..start + len]);
            c.jacobian(&kin, &mut jac);
        }
    }

    /// Visit every nonzero block entry: `(row, body, col, value)`.
    pub(crate) fn for_each_jacobian_entry(&self, mut f: impl FnMut(usize, usize, usize, f64)) {
        for ci in 0..self.model.constraints().len() {
            self.for_each_constraint_entry(ci, &mut f);
        }
    }

    /// Visit the nonzero block entries of constraint `ci` only: `(row, body, col, value)`.
    pub(crate) fn for_each_constraint_entry(
        &self,
        ci: usize,
        mut f: impl FnMut(usize, usize, usize, f64),
    ) {
        let ws = &self.ws;
        let rows = self.model.constraint_rows(ci);
        let n = rows.len();
        for k in 0..self.model.constraints()[ci].markers().len() {
            let Some(b) = ws.block_body[ws.block_body_start[ci] + k] else {
                continue;
            };
            let base = ws.block_start[ci] + k * n * 6;
            for i in 0..n {
                for j in 0..6 {
                    let v = ws.blocks[base + i * 6 + j];
                    if v != 0.0 {
                        f(rows.start + i, b, j, v);
                    }
                }
            }
        }
    }

    /// Resultant applied force and torque on every body (gravity included).
    pub(crate) fn update_forces(&mut self, t: f64) {
        let ws = &mut self.ws;
        let g = self.model.gravity();
        for (b, body) in self.model.bodies().iter().enumerate() {
            ws.force[b] = g * body.mass;
            ws.torque[b] = Vec3::zeros();
        }
        let kin = Kinematics::new(t, self.model, &ws.bodies, &ws.ground);
        let mut sink = ForceSink::new(&mut ws.force, &mut ws.torque);
        for f in self.model.forces() {
            f.load(&kin, &mut sink);
        }
    }

    /// Generalized applied force of body `b` on its Euler angles: `Q_e = Bᵀ Aᵀ n`.
    pub(crate) fn q_e(&self, b: usize) -> Vec3 {
        let k = &self.ws.bodies[b];
        k.b.transpose() * (k.a.transpose() * self.ws.torque[b])
    }

    /// `∂T/∂e` of body `b`: `(0, (Jω')·(B_θ e'), (Jω')·(B_φ e'))`.
    pub(crate) fn d_t_d_e(&self, b: usize) -> Vec3 {
        let k = &self.ws.bodies[b];
        let h = self.model.bodies()[b].inertia * k.omega_body;
        Vec3::new(
            0.0,
            h.dot(&(k.b_theta * k.e_dot)),
            h.dot(&(k.b_phi * k.e_dot)),
        )
    }

    /// Momenta `Γ = Bᵀ J ω'` of body `b` at the current kinematics.
    pub(crate) fn momenta(&self, b: usize) -> Vec3 {
        let k = &self.ws.bodies[b];
        k.b.transpose() * (self.model.bodies()[b].inertia * k.omega_body)
    }

    /// Re-base body `b` of state `y` in place: new `R_ref = A A313(0, π/2, 0)ᵀ`, angles
    /// `(0, π/2, 0)`, Euler rates from the unchanged `ω'`, momenta recomputed.
    pub(crate) fn rebase(&mut self, b: usize, y: &mut [f64]) {
        let l = self.layout;
        let k = BodyKin::new(
            &self.reference[b],
            &y[l.q(b)],
            &y[l.u(b)][..3],
            &y[l.u(b)][3..],
        );
        self.set_body_motion(b, y, k.r, k.a, k.v, k.omega_body);
    }

    /// Write body `b`'s motion into `y`: centre of mass `r` (m), orientation `a` (body to
    /// global), velocity `v` (m/s) and angular velocity `omega_body` (rad/s, body axes), its Euler
    /// angles re-based on `a` (at `θ = π/2`, as [`Dae::rebase`]) and its momenta `Γ` from the
    /// rates. The multipliers are left as they are.
    pub(crate) fn set_body_motion(
        &mut self,
        b: usize,
        y: &mut [f64],
        r: Vec3,
        a: Mat3,
        v: Vec3,
        omega_body: Vec3,
    ) {
        let l = self.layout;
        let home = Euler313::new(0.0, std::f64::consts::FRAC_PI_2, 0.0);
        self.reference[b] = a * home.matrix().transpose();
        let rates = home
            .rates_from_body_omega(&omega_body)
            .expect("sin(pi/2) = 1");
        let q = l.q(b);
        y[q.start..q.start + 3].copy_from_slice(r.as_slice());
        y[q.start + 3..q.end].copy_from_slice(&home.to_array());
        let u = l.u(b);
        y[u.start..u.start + 3].copy_from_slice(v.as_slice());
        y[u.start + 3..u.end].copy_from_slice(rates.as_slice());
        let b_mat = home.omega_map_body();
        let gamma = b_mat.transpose() * (self.model.bodies()[b].inertia * omega_body);
        y[l.gamma(b)].copy_from_slice(gamma.as_slice());
    }

    fn residual_impl(&mut self, t: f64, y: &[f64], yp: &[f64], r: &mut [f64]) {
        let l = self.layout;
        self.update_kinematics(y);
        self.update_constraints(t, false);
        self.update_forces(t);
        let lambda = &y[l.lambda()];
        let mu = &y[l.mu()];
        // Φ_qᵀ λ, Φ_qᵀ μ per body and Φ_q u per row.
        for b in 0..l.n_bodies {
            self.ws.phi_q_t_lambda[b] = [0.0; 6];
            self.ws.phi_q_t_mu[b] = [0.0; 6];
        }
        let (rl, rm) = r.split_at_mut(l.mu().start);
        let r_lambda = &mut rl[l.lambda()];
        let r_mu = rm;
        r_lambda.copy_from_slice(&self.ws.phi);
        r_mu.copy_from_slice(&self.ws.phi_t);
        let mut gl = std::mem::take(&mut self.ws.phi_q_t_lambda);
        let mut gm = std::mem::take(&mut self.ws.phi_q_t_mu);
        self.for_each_jacobian_entry(|row, b, j, v| {
            gl[b][j] += v * lambda[row];
            gm[b][j] += v * mu[row];
            r_mu[row] += v * y[l.u(b).start + j];
        });
        for b in 0..l.n_bodies {
            let body = &self.model.bodies()[b];
            let q = l.q(b);
            let u = l.u(b);
            for j in 0..6 {
                r[q.start + j] = yp[q.start + j] - y[u.start + j] + gm[b][j];
            }
            let f = self.ws.force[b];
            for j in 0..3 {
                r[u.start + j] = body.mass * yp[u.start + j] - f[j] + gl[b][j];
            }
            let gamma = l.gamma(b);
            let def = Vec3::from_column_slice(&y[gamma.clone()]) - self.momenta(b);
            r[u.start + 3..u.end].copy_from_slice(def.as_slice());
            let rot = Vec3::from_column_slice(&yp[gamma.clone()]) - self.d_t_d_e(b) - self.q_e(b);
            for j in 0..3 {
                r[gamma.start + j] = rot[j] + gl[b][3 + j];
            }
        }
        self.ws.phi_q_t_lambda = gl;
        self.ws.phi_q_t_mu = gm;
    }

    /// Root functions: `sin²θ_b − s²` per body (`s` the re-basing threshold).
    pub(crate) fn rebase_roots(&self, y: &[f64], g: &mut [f64]) {
        let s2 = self.rebase_threshold * self.rebase_threshold;
        for (b, gb) in g.iter_mut().enumerate().take(self.layout.n_bodies) {
            let theta = y[self.layout.q(b).start + 4];
            *gb = theta.sin().powi(2) - s2;
        }
    }
}

impl DaeProblem for Dae<'_> {
    fn len(&self) -> usize {
        self.layout.len()
    }

    fn residual(
        &mut self,
        t: f64,
        y: &[f64],
        yp: &[f64],
        r: &mut [f64],
    ) -> Result<(), CallbackError> {
        if self
            .interrupt
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed) != 0)
        {
            // IDA stops at once and keeps its last completed step.
            return Err(CallbackError::Fatal(INTERRUPTED.into()));
        }
        if !y.iter().chain(yp).all(|v| v.is_finite()) {
            return Err(CallbackError::Recoverable);
        }
        for b in 0..self.layout.n_bodies {
            if y[self.layout.q(b).start + 4].sin().abs() < 1e-3 {
                return Err(CallbackError::Recoverable);
            }
        }
        self.residual_impl(t, y, yp, r);
        if r.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(CallbackError::Recoverable)
        }
    }

    fn n_roots(&self) -> usize {
        self.layout.n_bodies
    }

    fn has_linear_solver(&self) -> bool {
        self.linear.is_some()
    }

    fn tolerance_floor(&self) -> Option<&[f64]> {
        (!self.floor.is_empty()).then_some(self.floor.as_slice())
    }

    fn has_tolerance_floor(&self) -> bool {
        self.linear.is_some()
    }

    fn note_tolerance_floor_ratio(&mut self, ratio: f64) {
        self.floor_scratch.ratio = ratio;
    }

    fn forget_tolerance_floor(&mut self) {
        self.floor.clear();
        self.floor_scratch.ratio = f64::INFINITY;
    }

    fn setup_linear(
        &mut self,
        t: f64,
        c_j: f64,
        y: &[f64],
        yp: &[f64],
        _r: &[f64],
    ) -> Result<(), CallbackError> {
        let mut sys = self
            .linear
            .take()
            .ok_or_else(|| CallbackError::Fatal("no sparse system".into()))?;
        let factored = self.factor(&mut sys, t, c_j, y);
        self.linear = Some(sys);
        if factored.is_ok() {
            self.update_tolerance_floor(y, yp);
        }
        factored
    }

    fn solve_linear(&mut self, at: &NewtonIterate<'_>, b: &mut [f64]) -> Result<(), CallbackError> {
        let mut sys = self
            .linear
            .take()
            .ok_or_else(|| CallbackError::Fatal("no sparse system".into()))?;
        // An unfactored matrix (a failed refactorization that IDA answered with a retry)
        // is recoverable: IDA sets up again.
        let outcome = sys
            .lu
            .solve_in_place(b)
            .map_err(|_| CallbackError::Recoverable);
        if outcome.is_ok() && at.c_j != sys.c_j {
            // An old factorization: scale for the changed c_j as IDA's own
            // direct solvers do (the correction of the velocity-like part).
            let scale = 2.0 / (1.0 + at.c_j / sys.c_j);
            b.iter_mut().for_each(|v| *v *= scale);
        }
        self.linear = Some(sys);
        outcome?;
        if b.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(CallbackError::Recoverable)
        }
    }

    fn roots(
        &mut self,
        _t: f64,
        y: &[f64],
        _yp: &[f64],
        g: &mut [f64],
    ) -> Result<(), CallbackError> {
        self.rebase_roots(y, g);
        Ok(())
    }

    fn root_directions(&self) -> Vec<i32> {
        vec![-1; self.layout.n_bodies]
    }
}
