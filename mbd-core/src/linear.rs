//! Linear analysis: static equilibrium and the damped modes of the constrained equations
//! about an operating point (DESIGN.md §7).
//!
//! **Linearization.** The index-1 acceleration solve of [`crate::assembly`] is the ODE
//! `q'' = f(q, u)` on the constraint manifold. Let `N` span the null space of `Φ_q` at the
//! operating point `(q0, u0)`: independent coordinates `z` with `q = q0 + N z`,
//! `u = u0 + N z'`. The reduced first-order system is
//!
//! ```text
//! d/dt [z; z'] = [[0, I], [N⁺ ∂f/∂q N, N⁺ ∂f/∂u N]] [z; z']     N⁺ = (Nᵀ M N)⁻¹ Nᵀ M
//! ```
//!
//! with the derivatives by central differences along the columns of `N` (the second-order
//! departure from the manifold cancels in a central difference). Because `f` re-solves the
//! multipliers, geometric stiffness (a pendulum's `m g l`) is included. About a moving state
//! the result is the frozen-time linearization, gyroscopic terms included.
//!
//! Eigenvalues `s = −ζω ± iω sqrt(1 − ζ²)` give the natural frequency `ω/2π` (Hz) and the
//! damping ratio `ζ`; eigenvectors give mode shapes and their kinetic-energy distribution.
//! Dense linear algebra (faer): the models this serves have tens to hundreds of freedoms.

use crate::assembly::AssemblyError;
use crate::dae::Dae;
use crate::math::{Mat3, Vec3};
use crate::model::Model;
use faer::Mat;
use nalgebra::{DMatrix, DVector};

/// A state to linearize about: time, state vector (see [`crate::layout`]) and the bodies'
/// reference rotations that go with it.
#[derive(Debug, Clone)]
pub struct OperatingPoint {
    /// Time, s.
    pub t: f64,
    /// State vector.
    pub y: Vec<f64>,
    /// `R_ref` of every body.
    pub reference: Vec<Mat3>,
}

/// Why an equilibrium or a modal analysis could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinearError {
    /// The model could not be assembled.
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
    /// Newton on the equilibrium equations did not converge.
    #[error(
        "no static equilibrium found: after {iterations} Newton iterations the largest force \
         imbalance is {force_residual:.3e} (N or N m) and the largest constraint residual \
         {constraint_residual:.3e}; a body without stiffness against some load has none"
    )]
    NoEquilibrium {
        /// Iterations done.
        iterations: usize,
        /// Largest generalized force residual.
        force_residual: f64,
        /// Largest `|Φ|`.
        constraint_residual: f64,
    },
    /// The model has no degrees of freedom.
    #[error("the model has no degrees of freedom: nothing to analyse")]
    NoFreedom,
    /// The eigenvalue solver failed.
    #[error("the eigenvalue problem failed: {0}")]
    Eigen(String),
}

/// Mode shape of one body: small displacement of its centre of mass and small rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyShape {
    /// Translation of the centre of mass, global, m (per unit modal amplitude).
    pub translation: Vec3,
    /// Rotation vector, global, rad.
    pub rotation: Vec3,
}

/// Share of a mode's kinetic energy in one body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyEnergy {
    /// Fraction of the mode's kinetic energy in this body.
    pub fraction: f64,
    /// Fractions in translation along global x, y, z.
    pub translation: [f64; 3],
    /// Fractions in rotation about the body axes (`½ δπ'_k (J δπ')_k`; these sum to the
    /// rotational share, a component can be slightly negative with products of inertia).
    pub rotation: [f64; 3],
}

/// One eigenmode.
#[derive(Debug, Clone)]
pub struct Mode {
    /// Eigenvalue `s` (real, imaginary), 1/s.
    pub eigenvalue: (f64, f64),
    /// Undamped natural frequency `|s| / 2π`, Hz.
    pub frequency_hz: f64,
    /// Damped frequency `Im s / 2π`, Hz.
    pub damped_frequency_hz: f64,
    /// Damping ratio `−Re s / |s|` (1 or more for a non-oscillating mode).
    pub damping_ratio: f64,
    /// Mode shape per body (real part, normalized to a largest entry of 1 in metres or in
    /// radians times the model's length scale).
    pub shape: Vec<BodyShape>,
    /// Kinetic-energy distribution per body.
    pub energy: Vec<BodyEnergy>,
}

/// The result of a modal analysis.
#[derive(Debug, Clone)]
pub struct ModalAnalysis {
    /// Degrees of freedom (dimension of the null space of `Φ_q`).
    pub dof: usize,
    /// Oscillating modes (one per conjugate pair) and real modes, by natural frequency.
    pub modes: Vec<Mode>,
}

impl Dae<'_> {
    /// `[−Q + Φ_qᵀ λ ; Φ]` at coordinates `q` (6 per body), zero velocities, multipliers `λ`.
    fn static_residual(
        &mut self,
        t: f64,
        y: &mut [f64],
        q: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) {
        let l = self.layout;
        for b in 0..l.n_bodies {
            y[l.q(b)].copy_from_slice(&q[6 * b..6 * b + 6]);
            y[l.u(b)].fill(0.0);
        }
        self.update_kinematics(y);
        self.update_constraints(t, false);
        self.update_forces(t);
        let n = 6 * l.n_bodies;
        for b in 0..l.n_bodies {
            let f = self.ws.force[b];
            let qe = self.q_e(b);
            for i in 0..3 {
                out[6 * b + i] = -f[i];
                out[6 * b + 3 + i] = -qe[i];
            }
        }
        self.for_each_jacobian_entry(|row, b, col, v| out[6 * b + col] += v * lambda[row]);
        out[n..].copy_from_slice(&self.ws.phi);
    }

    /// The accelerations `q'' = f(q, u)` (6 per body) from the index-1 system.
    fn accelerations(
        &mut self,
        t: f64,
        y: &mut [f64],
        yp: &mut [f64],
        q: &[f64],
        u: &[f64],
        out: &mut [f64],
    ) -> Result<(), AssemblyError> {
        let l = self.layout;
        for b in 0..l.n_bodies {
            y[l.q(b)].copy_from_slice(&q[6 * b..6 * b + 6]);
            y[l.u(b)].copy_from_slice(&u[6 * b..6 * b + 6]);
        }
        self.solve_accelerations(t, y, yp)?;
        for b in 0..l.n_bodies {
            out[6 * b..6 * b + 6].copy_from_slice(&yp[l.u(b)]);
        }
        Ok(())
    }
}

fn coordinates(dae: &Dae, y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let l = dae.layout;
    let mut q = Vec::with_capacity(6 * l.n_bodies);
    let mut u = Vec::with_capacity(6 * l.n_bodies);
    for b in 0..l.n_bodies {
        q.extend_from_slice(&y[l.q(b)]);
        u.extend_from_slice(&y[l.u(b)]);
    }
    (q, u)
}

/// The static equilibrium of `model` at time `t`: Newton on `Q(q) = Φ_qᵀ λ`, `Φ(q) = 0` from
/// the assembled initial configuration, with velocities zero.
pub fn static_equilibrium(model: &Model, t: f64) -> Result<OperatingPoint, LinearError> {
    let mut dae = Dae::new(model, 0.5);
    let (mut y, mut yp) = dae.consistent_initial_state(t)?;
    let l = dae.layout;
    let n = 6 * l.n_bodies;
    let m = l.n_rows;
    let (mut q, _) = coordinates(&dae, &y);
    let mut lambda = y[l.lambda()].to_vec();
    let force_scale =
        model.bodies().iter().map(|b| b.mass).sum::<f64>() * model.gravity().norm().max(1.0);
    let mut r = vec![0.0; n + m];
    let (mut rp, mut rm) = (vec![0.0; n + m], vec![0.0; n + m]);
    let max_iter = 60;
    let norms = |r: &[f64]| {
        let f = r[..n].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let c = r[n..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        (f, c)
    };
    // Force imbalance accepted: 1e-10 of the weight, or the round-off floor of the stiffest
    // element, `K · ulp(x)` (an elastic force cannot be computed more precisely than that: a
    // stiff steel cantilever's is 1e-7 N), whichever is larger; updated from each Jacobian.
    let length = model.length_scale();
    let mut force_tol = 1e-10 * force_scale;
    for _ in 0..max_iter {
        dae.static_residual(t, &mut y, &q, &lambda, &mut r);
        let (fr, cr) = norms(&r);
        if fr < force_tol && cr < 1e-12 * length.max(1.0) {
            // Re-base so that every body sits at θ = π/2 for what follows.
            for b in 0..l.n_bodies {
                dae.rebase(b, &mut y);
            }
            dae.solve_accelerations(t, &mut y, &mut yp)?;
            return Ok(OperatingPoint {
                t,
                y,
                reference: dae.reference.clone(),
            });
        }
        let mut jac = DMatrix::zeros(n + m, n + m);
        for c in 0..n {
            let h = 1e-7 * (1.0 + q[c].abs());
            let mut qp = q.clone();
            qp[c] += h;
            dae.static_residual(t, &mut y, &qp, &lambda, &mut rp);
            qp[c] -= 2.0 * h;
            dae.static_residual(t, &mut y, &qp, &lambda, &mut rm);
            for i in 0..n + m {
                jac[(i, c)] = (rp[i] - rm[i]) / (2.0 * h);
            }
        }
        dae.static_residual(t, &mut y, &q, &lambda, &mut r);
        let phi_q = dae.dense_jacobian();
        for row in 0..m {
            for c in 0..n {
                jac[(c, n + row)] = phi_q[(row, c)];
            }
        }
        let stiffness = (0..n)
            .flat_map(|i| (0..n).map(move |c| (i, c)))
            .fold(0.0f64, |a, (i, c)| a.max(jac[(i, c)].abs()));
        force_tol = (1e-10 * force_scale).max(256.0 * f64::EPSILON * stiffness * length);
        let rhs = -DVector::from_column_slice(&r);
        let Ok(dx) = jac.svd(true, true).solve(&rhs, 1e-13) else {
            break;
        };
        // Halve the step until the residual decreases (or give up halving).
        let r0 = rhs.norm();
        let mut alpha = 1.0;
        for _ in 0..20 {
            let qt: Vec<f64> = (0..n).map(|i| q[i] + alpha * dx[i]).collect();
            let lt: Vec<f64> = (0..m).map(|i| lambda[i] + alpha * dx[n + i]).collect();
            dae.static_residual(t, &mut y, &qt, &lt, &mut rp);
            if DVector::from_column_slice(&rp).norm() < r0 || alpha < 1e-3 {
                q = qt;
                lambda = lt;
                break;
            }
            alpha *= 0.5;
        }
    }
    dae.static_residual(t, &mut y, &q, &lambda, &mut r);
    let (force_residual, constraint_residual) = norms(&r);
    Err(LinearError::NoEquilibrium {
        iterations: max_iter,
        force_residual,
        constraint_residual,
    })
}

/// Damped modes of `model` linearized about `point`.
pub fn modes(model: &Model, point: &OperatingPoint) -> Result<ModalAnalysis, LinearError> {
    let mut dae = Dae::new(model, 0.5);
    dae.reference = point.reference.clone();
    let l = dae.layout;
    let n = 6 * l.n_bodies;
    let t = point.t;
    let mut y = point.y.clone();
    let mut yp = vec![0.0; y.len()];
    let (q0, u0) = coordinates(&dae, &y);
    dae.update_kinematics(&y);
    dae.update_constraints(t, false);
    let length = model.length_scale();
    // Null space of Φ_q in coordinates scaled to metres (angles times L).
    let w: Vec<f64> = (0..n)
        .map(|i| if i % 6 < 3 { 1.0 } else { length })
        .collect();
    let phi_q = dae.dense_jacobian();
    let basis: Vec<Vec<f64>> = if l.n_rows == 0 {
        (0..n)
            .map(|k| (0..n).map(|i| if i == k { 1.0 } else { 0.0 }).collect())
            .collect()
    } else {
        let a = Mat::<f64>::from_fn(l.n_rows, n, |r, c| phi_q[(r, c)] / w[c]);
        let svd = a.svd().map_err(|e| LinearError::Eigen(format!("{e:?}")))?;
        let s = svd.S().column_vector();
        let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0f64, f64::max);
        let rank = (0..s.nrows()).filter(|&i| s[i] > 1e-9 * smax).count();
        let v = svd.V();
        (rank..n)
            .map(|k| (0..n).map(|i| v[(i, k)] / w[i]).collect())
            .collect()
    };
    let f = basis.len();
    if f == 0 {
        return Err(LinearError::NoFreedom);
    }
    // Mass matrix M = blockdiag(m I, Bᵀ J B) and the M-weighted projector N⁺.
    let mut mass = DMatrix::zeros(n, n);
    for b in 0..l.n_bodies {
        let k = dae.ws.bodies[b];
        let body = &model.bodies()[b];
        let mr = k.b.transpose() * body.inertia * k.b;
        for i in 0..3 {
            mass[(6 * b + i, 6 * b + i)] = body.mass;
            for j in 0..3 {
                mass[(6 * b + 3 + i, 6 * b + 3 + j)] = mr[(i, j)];
            }
        }
    }
    let nmat = DMatrix::from_fn(n, f, |i, k| basis[k][i]);
    let ntm = nmat.transpose() * &mass;
    let reduced_mass = &ntm * &nmat;
    let projector = reduced_mass
        .clone()
        .lu()
        .solve(&ntm)
        .ok_or(LinearError::Eigen("singular reduced mass matrix".into()))?;
    // Columns of ∂f/∂q N and ∂f/∂u N by central differences along each basis vector.
    let (mut ap, mut am) = (vec![0.0; n], vec![0.0; n]);
    let mut dfdq = DMatrix::zeros(n, f);
    let mut dfdu = DMatrix::zeros(n, f);
    let amplitude = |v: &[f64]| {
        v.iter()
            .zip(&w)
            .fold(0.0f64, |a, (x, wi)| a.max((x * wi).abs()))
    };
    for k in 0..f {
        let dir = &basis[k];
        let h = 1e-6 * length / amplitude(dir);
        let qp: Vec<f64> = (0..n).map(|i| q0[i] + h * dir[i]).collect();
        let qm: Vec<f64> = (0..n).map(|i| q0[i] - h * dir[i]).collect();
        dae.accelerations(t, &mut y, &mut yp, &qp, &u0, &mut ap)?;
        dae.accelerations(t, &mut y, &mut yp, &qm, &u0, &mut am)?;
        for i in 0..n {
            dfdq[(i, k)] = (ap[i] - am[i]) / (2.0 * h);
        }
        // Velocity steps: 1e-6 of the model's speed scale, at least 1e-6 m/s.
        let speed = u0
            .iter()
            .zip(&w)
            .fold(1.0f64, |a, (x, wi)| a.max((x * wi).abs()));
        let hu = 1e-6 * speed / amplitude(dir);
        let up: Vec<f64> = (0..n).map(|i| u0[i] + hu * dir[i]).collect();
        let um: Vec<f64> = (0..n).map(|i| u0[i] - hu * dir[i]).collect();
        dae.accelerations(t, &mut y, &mut yp, &q0, &up, &mut ap)?;
        dae.accelerations(t, &mut y, &mut yp, &q0, &um, &mut am)?;
        for i in 0..n {
            dfdu[(i, k)] = (ap[i] - am[i]) / (2.0 * hu);
        }
    }
    let kz = &projector * dfdq;
    let cz = &projector * dfdu;
    let a = Mat::<f64>::from_fn(2 * f, 2 * f, |i, j| match (i < f, j < f) {
        (true, true) => 0.0,
        (true, false) => f64::from(i == j - f),
        (false, true) => kz[(i - f, j)],
        (false, false) => cz[(i - f, j - f)],
    });
    let eig = a
        .eigen()
        .map_err(|e| LinearError::Eigen(format!("{e:?}")))?;
    let s = eig.S().column_vector();
    let u = eig.U();
    let mut modes = Vec::new();
    for k in 0..2 * f {
        let (re, im) = (s[k].re, s[k].im);
        // One of each conjugate pair.
        if im < 0.0 {
            continue;
        }
        let magnitude = re.hypot(im);
        // Mode shape: q = N z, z the first f components of the eigenvector; normalize by the
        // largest scaled entry (complex), keep the real part.
        let z: Vec<faer::c64> = (0..f).map(|i| u[(i, k)]).collect();
        let dq: Vec<faer::c64> = (0..n)
            .map(|i| (0..f).fold(faer::c64::new(0.0, 0.0), |acc, j| acc + z[j] * basis[j][i]))
            .collect();
        let big = (0..n)
            .max_by(|&a, &b| (dq[a].norm() * w[a]).total_cmp(&(dq[b].norm() * w[b])))
            .unwrap_or(0);
        let scale = dq[big] * w[big];
        let dq: Vec<f64> = dq.iter().map(|v| (v / scale).re).collect();
        let mut shape = Vec::with_capacity(l.n_bodies);
        let mut energy = Vec::with_capacity(l.n_bodies);
        let mut total = 0.0;
        for b in 0..l.n_bodies {
            let k = dae.ws.bodies[b];
            let body = &model.bodies()[b];
            let dr = Vec3::new(dq[6 * b], dq[6 * b + 1], dq[6 * b + 2]);
            let de = Vec3::new(dq[6 * b + 3], dq[6 * b + 4], dq[6 * b + 5]);
            let dpi_body = k.b * de;
            shape.push(BodyShape {
                translation: dr,
                rotation: k.a * dpi_body,
            });
            let jd = body.inertia * dpi_body;
            let tr = [0, 1, 2].map(|i| 0.5 * body.mass * dr[i] * dr[i]);
            let rot = [0, 1, 2].map(|i| 0.5 * dpi_body[i] * jd[i]);
            total += tr.iter().sum::<f64>() + rot.iter().sum::<f64>();
            energy.push(BodyEnergy {
                fraction: 0.0,
                translation: tr,
                rotation: rot,
            });
        }
        for e in &mut energy {
            let div = if total > 0.0 { total } else { 1.0 };
            e.translation = e.translation.map(|v| v / div);
            e.rotation = e.rotation.map(|v| v / div);
            e.fraction = e.translation.iter().sum::<f64>() + e.rotation.iter().sum::<f64>();
        }
        modes.push(Mode {
            eigenvalue: (re, im),
            frequency_hz: magnitude / (2.0 * std::f64::consts::PI),
            damped_frequency_hz: im / (2.0 * std::f64::consts::PI),
            damping_ratio: if magnitude > 0.0 {
                -re / magnitude
            } else {
                0.0
            },
            shape,
            energy,
        });
    }
    modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    Ok(ModalAnalysis { dof: f, modes })
}
