//! Finite-difference checks of a constraint's derivatives: the analytic Jacobian `Φ_q`,
//! `Φ_t` and the acceleration term `γ` against central differences of `Φ` itself, and the
//! second derivatives of [`Constraint::hessian`] against central differences of the
//! analytic `Φ_q` and `Φ_t`.
//!
//! Use them in the tests of a user's own constraint exactly as the built-ins do: one
//! [`BodyMotion`] per body of the model (in the model's body order), a constraint index into
//! [`Model::constraints`] and a time:
//!
//! ```ignore
//! let states = [BodyMotion::new(q, u, a)];            // one per body
//! let report = check::finite_differences(&model, 0, &states, 0.3);
//! assert!(report.max_error() < 1e-8, "{report:?}");   // absolute errors
//! let second = check::hessian_differences(&model, 0, &states, 0.3).expect("provided");
//! assert!(second.max_error() < 1e-8, "{second:?}");
//! ```
//!
//! **What the errors are.** Every figure in [`FdReport`] and [`HessianReport`] is an
//! *absolute* difference, in the units of `Φ` per unit of the coordinates (m, rad, s): scale
//! a tolerance by your residual's size. The reference values are themselves differences:
//! `Φ_q` and `Φ_t` central with a step 1e-6 (error near 1e-10 for a residual of order one),
//! `γ` from second differences at 0.5, 1 and 2 ms, Richardson-extrapolated twice (error
//! `O(h⁶)`, a few 1e-9: measured at most 2.6e-9 against the analytic `γ` of the built-in
//! joints and of [`crate::RotationAngle::bias`], at rates of 3 rad/s and accelerations up to
//! 6 rad/s²). So an analytic `γ` passes `max_error() < 1e-8`, but **the numeric default
//! [`mbd_core::constraint::numeric::acceleration_rhs`] is itself a second difference, and
//! the two estimates differ by 1e-9 to 1e-6** (measured 0.9e-9 to 5e-9 for the built-in
//! joints' residuals in those states, 2.0e-7 for a rotation angle whose pointer `x_j` lies
//! 18° from the axis `z_i`): test a constraint that leaves `γ` numeric with
//! `report.jacobian < 1e-8` and `report.gamma < 1e-6`, not with `max_error() < 1e-8`.
//!
//! **Where to check.** Euler angles with `θ` away from 0 and π (the 3-1-3 singularity,
//! where the angle rates are undefined; the built-ins use `θ ∈ [0.3, π − 0.3]`), rates of a
//! few rad/s, all coordinates nonzero and distinct so no term is hidden. To check at the
//! states a run visits (where the core has re-based the angles onto a reference rotation),
//! take them from the run with [`BodyMotion::from_operating_point`].

use mbd_core::constraint::{Constraint, HessianBlocks, JacobianBlocks};
use mbd_core::kinematics::{BodyKin, Kinematics};
use mbd_core::layout::Layout;
use mbd_core::linear::OperatingPoint;
use mbd_core::math::Mat3;
use mbd_core::model::Model;

/// The state of one body for the checks (one per model body, in the model's order): its
/// coordinates `q = (x, y, z, ψ, θ, φ)` (centre of mass, global, m; 3-1-3 Euler angles, rad),
/// their rates `u = (v, e')` (m/s, rad/s), their second derivatives `a = q''` (m/s², rad/s²)
/// along which `γ` is checked, and the reference rotation `R_ref` the angles are measured
/// from: the body's orientation is `A = R_ref · A(ψ, θ, φ)`. [`BodyMotion::new`] takes
/// `R_ref = I`; keep `θ` away from 0 and π there (see the [module docs](self)).
#[derive(Debug, Clone, Copy)]
pub struct BodyMotion {
    /// Coordinates, m and rad.
    pub q: [f64; 6],
    /// Their rates, m/s and rad/s.
    pub u: [f64; 6],
    /// Their second derivatives, m/s² and rad/s².
    pub a: [f64; 6],
    /// Reference rotation `R_ref` (body frame at zero angles → global).
    pub reference: Mat3,
}

impl BodyMotion {
    /// A body at `q`, moving at `u` and accelerating at `a`, with the identity reference
    /// rotation.
    pub fn new(q: [f64; 6], u: [f64; 6], a: [f64; 6]) -> Self {
        BodyMotion {
            q,
            u,
            a,
            reference: Mat3::identity(),
        }
    }

    /// The same motion with the angles measured from `reference` instead.
    pub fn with_reference(self, reference: Mat3) -> Self {
        BodyMotion { reference, ..self }
    }

    /// The bodies of `model` at an operating point taken from a run
    /// (`Simulation::operating_point`): its coordinates, rates and reference rotations, with
    /// zero accelerations `a` (any `a` checks `γ`; set them if you want another).
    pub fn from_operating_point(model: &Model, point: &OperatingPoint) -> Vec<BodyMotion> {
        let layout = Layout {
            n_bodies: model.bodies().len(),
            n_rows: model.n_constraint_rows(),
        };
        (0..layout.n_bodies)
            .map(|b| {
                let (q, u) = (&point.y[layout.q(b)], &point.y[layout.u(b)]);
                BodyMotion {
                    q: std::array::from_fn(|k| q[k]),
                    u: std::array::from_fn(|k| u[k]),
                    a: [0.0; 6],
                    reference: point.reference[b],
                }
            })
            .collect()
    }

    fn kin(&self, q: &[f64; 6], u: &[f64; 6]) -> BodyKin {
        BodyKin::new(&self.reference, q, &u[..3], &u[3..])
    }

    fn kin_now(&self) -> BodyKin {
        self.kin(&self.q, &self.u)
    }
}

/// Largest *absolute* differences between a constraint's `Φ_q`, `Φ_t`, `γ` and
/// finite differences of its `Φ`, in the units of `Φ` per unit of the coordinates (not
/// relative: scale a tolerance by the residual's size). The reference for `γ` has an error
/// of a few 1e-9, the numeric default `γ` up to about 1e-7 (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdReport {
    /// `Φ_q`, over all entries (units of `Φ` per m or rad).
    pub jacobian: f64,
    /// `Φ_t` (units of `Φ` per s).
    pub phi_t: f64,
    /// `γ` (units of `Φ` per s²).
    pub gamma: f64,
}

impl FdReport {
    /// The largest of the three (absolute). Below 1e-8 for analytic derivatives of a residual
    /// of order one; a numeric-default `γ` may reach 1e-7, so test it on [`FdReport::gamma`]
    /// separately (to 1e-6).
    pub fn max_error(&self) -> f64 {
        self.jacobian.max(self.phi_t).max(self.gamma)
    }
}

fn eval_phi(
    model: &Model,
    c: &dyn Constraint,
    t: f64,
    bodies: &[BodyMotion],
    tau: f64,
) -> Vec<f64> {
    let kin: Vec<BodyKin> = bodies
        .iter()
        .map(|b| {
            let q: [f64; 6] =
                std::array::from_fn(|k| b.q[k] + b.u[k] * tau + 0.5 * b.a[k] * tau * tau);
            let u: [f64; 6] = std::array::from_fn(|k| b.u[k] + b.a[k] * tau);
            b.kin(&q, &u)
        })
        .collect();
    let ground = BodyKin::ground();
    let k = Kinematics::new(t + tau, model, &kin, &ground);
    let mut phi = vec![0.0; c.n_equations()];
    c.position(&k, &mut phi);
    phi
}

/// Check constraint `index` of `model` at time `t` with the bodies in `bodies` (one per
/// model body).
pub fn finite_differences(model: &Model, index: usize, bodies: &[BodyMotion], t: f64) -> FdReport {
    let c = model.constraints()[index].as_ref();
    let n = c.n_equations();
    let kin: Vec<BodyKin> = bodies.iter().map(BodyMotion::kin_now).collect();
    let ground = BodyKin::ground();
    let k = Kinematics::new(t, model, &kin, &ground);
    let markers = c.markers();
    let mut blocks = vec![0.0; markers.len() * n * 6];
    c.jacobian(&k, &mut JacobianBlocks::new(n, &mut blocks));
    // Per body: the sum of the blocks of its markers.
    let mut jac = vec![vec![[0.0; 6]; n]; bodies.len()];
    for (m, id) in markers.iter().enumerate() {
        if let Some(b) = model.markers()[id.0].body.id() {
            for (r, row) in jac[b.0].iter_mut().enumerate() {
                for (col, v) in row.iter_mut().enumerate() {
                    *v += blocks[(m * n + r) * 6 + col];
                }
            }
        }
    }
    let h = 1e-6;
    let mut jac_err: f64 = 0.0;
    for (b, jac_b) in jac.iter().enumerate() {
        // `col` indexes both the perturbed coordinate and the Jacobian column.
        #[allow(clippy::needless_range_loop)]
        for col in 0..6 {
            let mut plus = bodies.to_vec();
            let mut minus = bodies.to_vec();
            plus[b].q[col] += h;
            minus[b].q[col] -= h;
            let (fp, fm) = (
                eval_phi(model, c, t, &plus, 0.0),
                eval_phi(model, c, t, &minus, 0.0),
            );
            for r in 0..n {
                jac_err = jac_err.max(((fp[r] - fm[r]) / (2.0 * h) - jac_b[r][col]).abs());
            }
        }
    }
    // Φ_t: central difference in time at frozen coordinates.
    let frozen: Vec<BodyMotion> = bodies
        .iter()
        .map(|b| BodyMotion {
            u: [0.0; 6],
            a: [0.0; 6],
            ..*b
        })
        .collect();
    let (fp, fm) = (
        eval_phi(model, c, t, &frozen, h),
        eval_phi(model, c, t, &frozen, -h),
    );
    let mut phi_t = vec![0.0; n];
    c.phi_t(&k, &mut phi_t);
    let phi_t_err = (0..n)
        .map(|r| ((fp[r] - fm[r]) / (2.0 * h) - phi_t[r]).abs())
        .fold(0.0, f64::max);
    // γ = Φ_q a − Φ'' along q(τ) = q + u τ + a τ²/2; Φ'' by second differences at three
    // steps, Richardson-extrapolated twice (error O(h⁶)): one extrapolation (O(h⁴)) at
    // 1e-3 s left 1.9e-5 on a strongly curved rotation angle (Φ'' = 60 rad/s²).
    let second = |h: f64| -> Vec<f64> {
        let (p, z, m) = (
            eval_phi(model, c, t, bodies, h),
            eval_phi(model, c, t, bodies, 0.0),
            eval_phi(model, c, t, bodies, -h),
        );
        (0..n)
            .map(|r| (p[r] - 2.0 * z[r] + m[r]) / (h * h))
            .collect()
    };
    let (d4, d2, d1) = (second(2e-3), second(1e-3), second(5e-4));
    let mut gamma = vec![0.0; n];
    c.acceleration_rhs(&k, &mut gamma);
    let mut gamma_err: f64 = 0.0;
    for r in 0..n {
        let (fine, coarse) = ((4.0 * d1[r] - d2[r]) / 3.0, (4.0 * d2[r] - d4[r]) / 3.0);
        let phi_dd = (16.0 * fine - coarse) / 15.0;
        let phi_q_a: f64 = (0..bodies.len())
            .map(|b| {
                (0..6)
                    .map(|col| jac[b][r][col] * bodies[b].a[col])
                    .sum::<f64>()
            })
            .sum();
        gamma_err = gamma_err.max((phi_q_a - phi_dd - gamma[r]).abs());
    }
    FdReport {
        jacobian: jac_err,
        phi_t: phi_t_err,
        gamma: gamma_err,
    }
}

/// Largest absolute differences between a constraint's analytic second derivatives and
/// central differences of its analytic `Φ_q` and `Φ_t`, per body (slots on one body summed,
/// ground dropped, as the core assembles them), with the largest entry for scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HessianReport {
    /// `∂²Φ/∂q∂q`, over all rows and body pairs.
    pub hessian: f64,
    /// `∂Φ_t/∂q`.
    pub phi_t_gradient: f64,
    /// The largest `|∂²Φ/∂q∂q|` entry.
    pub hessian_scale: f64,
}

impl HessianReport {
    /// The larger of the two errors.
    pub fn max_error(&self) -> f64 {
        self.hessian.max(self.phi_t_gradient)
    }
}

/// Per body of `model`: `Φ_q` summed over the constraint's markers on it, `[body][row][col]`.
fn body_jacobian(model: &Model, c: &dyn Constraint, kin: &Kinematics) -> Vec<Vec<[f64; 6]>> {
    let n = c.n_equations();
    let markers = c.markers();
    let mut blocks = vec![0.0; markers.len() * n * 6];
    c.jacobian(kin, &mut JacobianBlocks::new(n, &mut blocks));
    let mut jac = vec![vec![[0.0; 6]; n]; model.bodies().len()];
    for (m, id) in markers.iter().enumerate() {
        if let Some(b) = model.markers()[id.0].body.id() {
            for (r, row) in jac[b.0].iter_mut().enumerate() {
                for (col, v) in row.iter_mut().enumerate() {
                    *v += blocks[(m * n + r) * 6 + col];
                }
            }
        }
    }
    jac
}

/// Check [`Constraint::hessian`] of constraint `index` of `model` at time `t` with the
/// bodies in `bodies` (one per model body): each column `(b, c)` of the second derivatives
/// against `(Φ_q(q + h e) − Φ_q(q − h e)) / 2h` with `h = 1e-5`, whose truncation
/// (`h² |∂⁴Φ|/6`) and round-off (`ε |Φ_q| / h`) errors are both near 1e-11 for entries of
/// order one. `None` if the constraint gives no Hessian.
pub fn hessian_differences(
    model: &Model,
    index: usize,
    bodies: &[BodyMotion],
    t: f64,
) -> Option<HessianReport> {
    let c = model.constraints()[index].as_ref();
    let n = c.n_equations();
    let markers = c.markers();
    let nm = markers.len();
    let kin_at = |bodies: &[BodyMotion]| -> Vec<BodyKin> {
        bodies.iter().map(BodyMotion::kin_now).collect()
    };
    let ground = BodyKin::ground();
    let base = kin_at(bodies);
    let k = Kinematics::new(t, model, &base, &ground);
    let mut data = vec![0.0; HessianBlocks::buffer_len(n, nm)];
    let mut h = HessianBlocks::new(n, nm, &mut data);
    if !c.hessian(&k, &mut h) {
        return None;
    }
    let body_of = |m: usize| model.markers()[markers[m].0].body.id().map(|b| b.0);
    let nb = bodies.len();
    // Per body pair: hs[r][bk][bl][i][col]. The loops' indices name the blocks' entries.
    let mut hs = vec![vec![vec![[[0.0; 6]; 6]; nb]; nb]; n];
    let mut gs = vec![vec![[0.0; 6]; nb]; n];
    #[allow(clippy::needless_range_loop)]
    for mk in 0..nm {
        let Some(bk) = body_of(mk) else { continue };
        for r in 0..n {
            for col in 0..6 {
                gs[r][bk][col] += h.phi_t_gradient(r, mk, col);
            }
            for ml in 0..nm {
                let Some(bl) = body_of(ml) else { continue };
                for i in 0..6 {
                    for col in 0..6 {
                        hs[r][bk][bl][i][col] += h.get(r, mk, ml, i, col);
                    }
                }
            }
        }
    }
    let step = 1e-5;
    let mut report = HessianReport {
        hessian: 0.0,
        phi_t_gradient: 0.0,
        hessian_scale: 0.0,
    };
    for bl in 0..nb {
        for col in 0..6 {
            let (mut plus, mut minus) = (bodies.to_vec(), bodies.to_vec());
            plus[bl].q[col] += step;
            minus[bl].q[col] -= step;
            let (kp, km) = (kin_at(&plus), kin_at(&minus));
            let (kin_p, kin_m) = (
                Kinematics::new(t, model, &kp, &ground),
                Kinematics::new(t, model, &km, &ground),
            );
            let (jp, jm) = (
                body_jacobian(model, c, &kin_p),
                body_jacobian(model, c, &kin_m),
            );
            let (mut tp, mut tm) = (vec![0.0; n], vec![0.0; n]);
            c.phi_t(&kin_p, &mut tp);
            c.phi_t(&kin_m, &mut tm);
            for r in 0..n {
                let fd_t = (tp[r] - tm[r]) / (2.0 * step);
                report.phi_t_gradient = report.phi_t_gradient.max((fd_t - gs[r][bl][col]).abs());
                for bk in 0..nb {
                    for i in 0..6 {
                        let fd = (jp[bk][r][i] - jm[bk][r][i]) / (2.0 * step);
                        let an = hs[r][bk][bl][i][col];
                        report.hessian = report.hessian.max((fd - an).abs());
                        report.hessian_scale = report.hessian_scale.max(an.abs());
                    }
                }
            }
        }
    }
    Some(report)
}
