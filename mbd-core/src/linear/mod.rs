//! Linear analysis: static equilibrium and the damped modes of the constrained equations
//! about an operating point (DESIGN.md §7).
//!
//! **Linearization, from analytic derivatives.** With the accelerations `a = q''` of the
//! index-1 solve, the equations of motion in the coordinates `q = (r, e)` (6 per body) are
//! `R(q, u, a, λ) = M(q) a + h(q, u) + Φ_qᵀ λ − Q(q, u) = 0`: `m a_r − F + Φ_rᵀλ` for the
//! translations, `d(M_r ė)/dt − ∂T/∂e − Q_e + Φ_eᵀλ` (`M_r = BᵀJB`) for the rotations, the
//! DAE's `Γ'` rows with `Γ = M_r ė` differentiated. About an operating point `(q0, u0, a0,
//! λ0)` (any state: a static equilibrium or a running state) the variation is
//!
//! ```text
//! M δq'' + C δq' + K δq + Φ_qᵀ δλ = 0,    Φ_q δq = 0,     C = ∂R/∂u,  K = ∂R/∂q
//! ```
//!
//! `K` and `C` are the `q` and `u` columns of the translation and rotation rows of the
//! iteration matrix `∂F/∂y` ([`crate::jacobian`]: mass, constraint curvature `∂(Φ_qᵀλ)/∂q`,
//! the force elements' analytic Jacobians, `∂(∂T/∂e)/∂(e, ė)`), plus the terms the momentum
//! form leaves to `Γ'`: `∂(M_r ë + Ṁ_r ė)/∂e` in `K`, `∂(Ṁ_r ė)/∂ė` in `C` (zero at rest).
//! `N` (an SVD null-space basis of `Φ_q`, with the angles scaled by the model's length) gives
//! the independent coordinates `δq = N z`, and `Nᵀ` removes `δλ`:
//!
//! ```text
//! M̃ z'' + C̃ z' + K̃ z = 0,     M̃ = NᵀMN,  C̃ = NᵀCN,  K̃ = NᵀKN
//! ```
//!
//! At a static equilibrium `K̃` is the Hessian of the potential on the constraint manifold
//! (geometric stiffness `λ·Φ_qq` included: a pendulum's `m g l`). About a moving state it is
//! the frozen-time linearization, gyroscopic terms included (the same as the index-1
//! accelerations `f(q, u)` differentiated along `N`): exact for a linear system, but not the
//! small oscillations about a steady rotation, whose coefficients in the inertial frame
//! turn with it. For those, [`linearize_rotating`] linearizes a relative equilibrium in the
//! frame of a [`Spin`] (a spun hoop, a sleeping top).
//!
//! **Eigenproblem.** With `M̃ = LLᵀ` and `x = Lᵀz`: `x'' + C_n x' + K_n x = 0`,
//! `K_n = L⁻¹K̃L⁻ᵀ`, `C_n = L⁻¹C̃L⁻ᵀ`. Undamped and symmetric (`C_n = 0`, `K_n` symmetric to
//! [`SYMMETRY_TOLERANCE`]; any conservative model at an equilibrium): the symmetric
//! eigenproblem of `K_n`, `s = i sqrt(λ)`, whose degenerate pairs stay equal to round-off.
//! Otherwise: the null space of `K_n` (rigid freedoms) is split into `Z0` (neither stiffness
//! nor damping) and `Z1` (damping only), the rest `Y`; `Z0` drops out, `Z1` enters by its
//! velocities only, and the first-order matrix of `(w, w', p1)` (`x = Y w + Z1 ∫p1`) goes to a
//! general eigensolver. Rigid freedoms (eigenvalues of `K_n` below [`RIGID_TOLERANCE`] of the
//! largest) are reported once each, as zero-frequency modes with the eigenvalue exactly 0:
//! a free body has 6 modes, not a double zero per freedom split by round-off into `±ε`.
//!
//! Eigenvalues `s = −ζω ± iω sqrt(1 − ζ²)` give the natural frequency `ω/2π` (Hz) and the
//! damping ratio `ζ`; eigenvectors give mode shapes (translation and rotation per body) and
//! their kinetic-energy distribution. Dense linear algebra (faer): the models this serves
//! have tens to hundreds of freedoms.

mod identify;
mod matrices;
mod rotating;
mod statics;

pub use identify::{
    FitError, FitParameter, FrequencyFit, PENALTY, equilibrium_frequencies, fit_frequencies,
    fit_modal_frequencies, lowest_frequencies, rms_fractional_error,
};
pub use rotating::{Spin, linearize_rotating};
pub use statics::{equilibrium_residual, static_equilibrium};

use crate::assembly::AssemblyError;
use crate::dae::Dae;
use crate::math::{Mat3, Vec3};
use crate::model::Model;
use faer::{Mat, c64};
use nalgebra::DMatrix;

/// Eigenvalues of the mass-normalized stiffness `K_n` below this fraction of its largest
/// are rigid-body freedoms (zero frequency). Round-off leaves an exact zero at about
/// `1e-16 ‖K_n‖` times the dimension; genuine modes below `sqrt(1e-11)` = 3e-6 of the highest
/// frequency could not be resolved in double precision anyway.
pub const RIGID_TOLERANCE: f64 = 1e-11;

/// `K_n` is taken as symmetric when `|K_n − K_nᵀ|` is below this fraction of its largest
/// entry (round-off of the analytic matrices is about 1e-15; a follower load or a moving
/// state gives asymmetries of order one).
pub const SYMMETRY_TOLERANCE: f64 = 1e-10;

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
    /// The equilibrium search did not converge, and no freedom lacks stiffness against its
    /// load.
    #[error(
        "no static equilibrium found: after {iterations} iterations the largest force \
         imbalance is {force_residual:.3e} (N or N m), on body \"{body}\", and the largest \
         constraint residual {constraint_residual:.3e}"
    )]
    NoEquilibrium {
        /// Iterations done.
        iterations: usize,
        /// Largest generalized force residual.
        force_residual: f64,
        /// Largest `|Φ|`.
        constraint_residual: f64,
        /// The body with the largest force residual.
        body: String,
    },
    /// A freedom that nothing holds carries a load: no equilibrium exists.
    #[error(
        "no static equilibrium found (none exists): {freedom} of body \"{body}\" has no stiffness (no \
         spring, joint or gravity moment resists it) and carries an unbalanced load of \
         {load:.3e} (N or N m) along it"
    )]
    FreeUnderLoad {
        /// The body with the largest share of the free motion.
        body: String,
        /// What the free motion is, e.g. "translation along global (0, -1, 0)".
        freedom: String,
        /// The load along the free motion.
        load: f64,
    },
    /// A force or a constraint gave a value that is not finite.
    #[error("no static equilibrium found: {0}")]
    NotFinite(String),
    /// The model has no degrees of freedom.
    #[error("the model has no degrees of freedom: nothing to analyse")]
    NoFreedom,
    /// The state is not steady in the frame of a [`Spin`]: a body does not turn rigidly
    /// with it (see [`linearize_rotating`]).
    #[error(
        "not a relative equilibrium: body \"{body}\" does not turn rigidly with the spin \
         (velocity and acceleration mismatch {mismatch:.3e} of the spin's own)"
    )]
    NotSteady {
        /// The body furthest from the rigid rotation.
        body: String,
        /// Its mismatch, relative to `|Ω| L` and `Ω² L`.
        mismatch: f64,
    },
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
    /// A rigid-body freedom (no stiffness): eigenvalue exactly 0, reported once per freedom.
    pub rigid_body: bool,
}

/// The result of a modal analysis.
#[derive(Debug, Clone)]
pub struct ModalAnalysis {
    /// Degrees of freedom (dimension of the null space of `Φ_q`).
    pub dof: usize,
    /// Rigid-body modes first (one per freedom without stiffness), then oscillating modes
    /// (one per conjugate pair) and real modes, by natural frequency.
    pub modes: Vec<Mode>,
}

/// The linearized equations `M̃ z'' + C̃ z' + K̃ z = 0` of a model about an operating point,
/// in independent coordinates `z` with `δq = N z` (module docs).
#[derive(Debug, Clone)]
pub struct Linearization {
    /// `N`: 6 rows per body (`δr` in m, `δe` in rad), one column per degree of freedom.
    pub basis: DMatrix<f64>,
    /// `M̃ = NᵀMN`.
    pub mass: DMatrix<f64>,
    /// `C̃ = NᵀCN`.
    pub damping: DMatrix<f64>,
    /// `K̃ = NᵀKN`.
    pub stiffness: DMatrix<f64>,
    /// Per body at the point: orientation `A` and the Euler-rate map `B` (`δπ' = B δe`, body
    /// axes), for the mode shapes.
    maps: Vec<(Mat3, Mat3)>,
}

/// The null space of `Φ_q` (6 columns per body) in coordinates scaled to metres (angles
/// times `length`), back in `q` units.
fn null_space(phi_q: &DMatrix<f64>, length: f64) -> Result<DMatrix<f64>, LinearError> {
    let n = phi_q.ncols();
    if phi_q.nrows() == 0 {
        return Ok(DMatrix::identity(n, n));
    }
    let w = |i: usize| if i % 6 < 3 { 1.0 } else { length };
    let a = Mat::<f64>::from_fn(phi_q.nrows(), n, |r, c| phi_q[(r, c)] / w(c));
    let svd = a.svd().map_err(|e| LinearError::Eigen(format!("{e:?}")))?;
    let s = svd.S().column_vector();
    let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0f64, f64::max);
    let rank = (0..s.nrows()).filter(|&i| s[i] > 1e-9 * smax).count();
    let v = svd.V();
    Ok(DMatrix::from_fn(n, n - rank, |i, k| {
        v[(i, rank + k)] / w(i)
    }))
}

/// Linearize `model` about `point` (module docs): a static equilibrium or any state of a run
/// ([`crate::Simulation::operating_point`]).
pub fn linearize(model: &Model, point: &OperatingPoint) -> Result<Linearization, LinearError> {
    let (mut dae, y, yp) = solved_state(model, point)?;
    let basis = freedoms(model, &mut dae)?;
    let full = dae.second_order(point.t, &y, &yp);
    Ok(reduced(
        &dae,
        basis,
        &full.mass,
        &full.damping,
        &full.stiffness,
    ))
}

/// The DAE of `model` at `point`, with the accelerations of its state solved: `(dae, y, y')`.
fn solved_state<'m>(
    model: &'m Model,
    point: &OperatingPoint,
) -> Result<(Dae<'m>, Vec<f64>, Vec<f64>), LinearError> {
    let mut dae = Dae::new(model, 0.5);
    dae.set_references(&point.reference);
    let mut y = point.y.clone();
    let mut yp = vec![0.0; y.len()];
    dae.solve_accelerations(point.t, &mut y, &mut yp)?;
    Ok((dae, y, yp))
}

/// `N`, the independent coordinates at the DAE's state; refused if there are none.
fn freedoms(model: &Model, dae: &mut Dae) -> Result<DMatrix<f64>, LinearError> {
    let basis = null_space(&dae.dense_jacobian(), model.length_scale())?;
    if basis.ncols() == 0 {
        return Err(LinearError::NoFreedom);
    }
    Ok(basis)
}

/// `M`, `C`, `K` projected on `basis`, with the bodies' maps at the DAE's state.
fn reduced(
    dae: &Dae,
    basis: DMatrix<f64>,
    mass: &DMatrix<f64>,
    damping: &DMatrix<f64>,
    stiffness: &DMatrix<f64>,
) -> Linearization {
    let project = |m: &DMatrix<f64>| basis.transpose() * m * &basis;
    let maps = (0..dae.layout.n_bodies)
        .map(|b| (dae.ws.bodies[b].a, dae.ws.bodies[b].b))
        .collect();
    Linearization {
        mass: project(mass),
        damping: project(damping),
        stiffness: project(stiffness),
        basis,
        maps,
    }
}

/// Damped modes of `model` linearized about `point`: [`linearize`], then
/// [`Linearization::modes`]. `point` may be any state (a static equilibrium from
/// [`static_equilibrium`], or [`crate::Simulation::operating_point`] of a running model).
pub fn modes(model: &Model, point: &OperatingPoint) -> Result<ModalAnalysis, LinearError> {
    linearize(model, point)?.modes(model)
}

/// One eigenpair in the independent coordinates: eigenvalue and `z`.
struct Eigenpair {
    s: c64,
    z: Vec<c64>,
    rigid: bool,
}

fn largest(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Orthonormal columns of `v` (faer SVD's right vectors) split at `rank`: (range, null).
fn split_columns(v: faer::MatRef<'_, f64>, rank: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = v.nrows();
    (
        DMatrix::from_fn(n, rank, |i, k| v[(i, k)]),
        DMatrix::from_fn(n, v.ncols() - rank, |i, k| v[(i, rank + k)]),
    )
}

/// Singular values and right vectors of `a`, and the count of singular values above `tol`.
fn svd_rank(a: &DMatrix<f64>, tol: impl Fn(f64) -> f64) -> Result<(Mat<f64>, usize), LinearError> {
    let svd = to_faer(a)
        .svd()
        .map_err(|e| LinearError::Eigen(format!("{e:?}")))?;
    let s = svd.S().column_vector();
    let smax = (0..s.nrows()).map(|i| s[i]).fold(0.0f64, f64::max);
    let rank = (0..s.nrows()).filter(|&i| s[i] > tol(smax)).count();
    Ok((svd.V().to_owned(), rank))
}

impl Linearization {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.basis.ncols()
    }

    /// Eigenpairs in the mass-normalized coordinates `x = Lᵀz` (module docs), `x` returned.
    fn eigenpairs(
        &self,
        kn: &DMatrix<f64>,
        cn: &DMatrix<f64>,
    ) -> Result<Vec<Eigenpair>, LinearError> {
        let f = kn.nrows();
        let real = |v: &DMatrix<f64>, k: usize| -> Vec<c64> {
            (0..v.nrows()).map(|i| c64::new(v[(i, k)], 0.0)).collect()
        };
        let kmax = largest(kn);
        // Symmetry is judged on K̃ itself: the normalization's two triangular solves leave
        // an asymmetry of ε times the condition of M̃ (1e-9 of K_n on a slender beam).
        let asymmetry = largest(&(&self.stiffness - self.stiffness.transpose()));
        let mut pairs = Vec::new();
        if largest(&self.damping) == 0.0
            && asymmetry <= SYMMETRY_TOLERANCE * largest(&self.stiffness)
        {
            let sym = (kn + kn.transpose()) * 0.5;
            // nalgebra's symmetric QR: on the 32-segment square cantilever (λ_max/λ_1 = 1e7)
            // it keeps the first eigenvalue to 1e-10, where faer 0.24's self-adjoint solver
            // split the degenerate pair by 3e-5 (measured).
            let eig = nalgebra::SymmetricEigen::new(sym);
            let lam = &eig.eigenvalues;
            let u = &eig.eigenvectors;
            let lmax = lam.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for k in 0..f {
                let x: Vec<c64> = (0..f).map(|i| c64::new(u[(i, k)], 0.0)).collect();
                let l = lam[k];
                if l.abs() <= RIGID_TOLERANCE * lmax || lmax == 0.0 {
                    pairs.push(Eigenpair {
                        s: c64::new(0.0, 0.0),
                        z: x,
                        rigid: true,
                    });
                } else if l > 0.0 {
                    pairs.push(Eigenpair {
                        s: c64::new(0.0, l.sqrt()),
                        z: x,
                        rigid: false,
                    });
                } else {
                    // Statically unstable: a growing and a decaying real mode.
                    for sign in [1.0, -1.0] {
                        pairs.push(Eigenpair {
                            s: c64::new(sign * (-l).sqrt(), 0.0),
                            z: x.clone(),
                            rigid: false,
                        });
                    }
                }
            }
            return Ok(pairs);
        }
        // Rigid freedoms: the null space of K_n, split by C_n into Z0 (undamped) and Z1.
        let (vk, rank_k) = svd_rank(kn, |smax| RIGID_TOLERANCE * smax)?;
        let (y_basis, z) = split_columns(vk.as_ref(), rank_k);
        let rate = kmax.sqrt().max(largest(cn));
        let (z0, z1) = if z.ncols() == 0 {
            (z.clone(), z)
        } else {
            let cz = cn * &z;
            let (vc, rank_c) = svd_rank(&cz, |_| 1e-11 * rate)?;
            let (damped, free) = split_columns(vc.as_ref(), rank_c);
            (&z * free, &z * damped)
        };
        for k in 0..z0.ncols() {
            pairs.push(Eigenpair {
                s: c64::new(0.0, 0.0),
                z: real(&z0, k),
                rigid: true,
            });
        }
        for k in 0..z1.ncols() {
            pairs.push(Eigenpair {
                s: c64::new(0.0, 0.0),
                z: real(&z1, k),
                rigid: true,
            });
        }
        // First-order system of (w, w'/ρ, p1/ρ), ρ = `rate`: scaled so that its entries are
        // of the size of its eigenvalues (unscaled, ‖K_n‖ = ω_max² would set the eigensolver's
        // absolute error, 1e-5 relative on a slender beam's first mode).
        let (ny, r1) = (y_basis.ncols(), z1.ncols());
        let dim = 2 * ny + r1;
        if dim == 0 {
            return Ok(pairs);
        }
        let yt = y_basis.transpose();
        let z1t = z1.transpose();
        let blocks = [
            (&yt * kn * &y_basis, &yt * cn * &y_basis, &yt * cn * &z1),
            (&z1t * kn * &y_basis, &z1t * cn * &y_basis, &z1t * cn * &z1),
        ];
        let rho = if rate > 0.0 { rate } else { 1.0 };
        let a = Mat::<f64>::from_fn(dim, dim, |i, j| {
            if i < ny {
                return if j == i + ny { rho } else { 0.0 };
            }
            let (r, ii) = if i < 2 * ny {
                (0, i - ny)
            } else {
                (1, i - 2 * ny)
            };
            let (bk, bc, bz) = &blocks[r];
            -if j < ny {
                bk[(ii, j)] / rho
            } else if j < 2 * ny {
                bc[(ii, j - ny)]
            } else {
                bz[(ii, j - 2 * ny)]
            }
        });
        let eig = a
            .eigen()
            .map_err(|e| LinearError::Eigen(format!("{e:?}")))?;
        let s = eig.S().column_vector();
        let u = eig.U();
        for k in 0..dim {
            let sk = s[k];
            if sk.im < 0.0 {
                continue;
            }
            // x = Y w + Z1 p1 / s (+ the Z0 part the others drive, below).
            let w: Vec<c64> = (0..ny).map(|i| u[(i, k)]).collect();
            let p1: Vec<c64> = (0..r1).map(|i| u[(2 * ny + i, k)] * rho).collect();
            let snap = sk.norm() <= 1e-8 * rate;
            let inv_s = if snap {
                c64::new(1.0, 0.0)
            } else {
                c64::new(1.0, 0.0) / sk
            };
            let mut x = vec![c64::new(0.0, 0.0); f];
            for i in 0..f {
                for (j, wj) in w.iter().enumerate() {
                    x[i] += *wj * y_basis[(i, j)];
                }
                for (j, pj) in p1.iter().enumerate() {
                    x[i] += *pj * inv_s * z1[(i, j)];
                }
            }
            if !snap && z0.ncols() > 0 {
                // Z0ᵀ (s² x + s C_n x + K_n x) = 0 fixes the Z0 components.
                let drive: Vec<c64> = (0..f)
                    .map(|i| {
                        (0..f).fold(c64::new(0.0, 0.0), |acc, j| {
                            acc + x[j] * (sk * cn[(i, j)] + kn[(i, j)])
                        })
                    })
                    .collect();
                for c in 0..z0.ncols() {
                    let proj =
                        (0..f).fold(c64::new(0.0, 0.0), |acc, i| acc + drive[i] * z0[(i, c)]);
                    let w0 = -proj * inv_s * inv_s;
                    for i in 0..f {
                        x[i] += w0 * z0[(i, c)];
                    }
                }
            }
            pairs.push(Eigenpair {
                s: if snap { c64::new(0.0, 0.0) } else { sk },
                z: x,
                rigid: snap,
            });
        }
        Ok(pairs)
    }

    /// The modes (module docs): rigid-body modes once each, then one mode per conjugate pair
    /// and each real mode, by natural frequency; shapes and kinetic-energy shares per body of
    /// `model` (the model linearized).
    pub fn modes(&self, model: &Model) -> Result<ModalAnalysis, LinearError> {
        let f = self.dof();
        let chol = self.mass.clone().cholesky().ok_or(LinearError::Eigen(
            "the reduced mass matrix is not positive definite".into(),
        ))?;
        let l = chol.l();
        let normalize = |m: &DMatrix<f64>| -> DMatrix<f64> {
            let x = l.solve_lower_triangular(m).expect("nonsingular factor");
            l.solve_lower_triangular(&x.transpose())
                .expect("nonsingular factor")
                .transpose()
        };
        let kn = normalize(&self.stiffness);
        let cn = normalize(&self.damping);
        let lt = l.transpose();
        let length = model.length_scale();
        let nb = self.maps.len();
        let n = 6 * nb;
        let w = |i: usize| if i % 6 < 3 { 1.0 } else { length };
        let mut modes = Vec::new();
        for pair in self.eigenpairs(&kn, &cn)? {
            // z = L⁻ᵀ x, δq = N z (real and imaginary parts apart).
            let part = |im: bool| {
                let x = nalgebra::DVector::from_iterator(
                    f,
                    pair.z.iter().map(|v| if im { v.im } else { v.re }),
                );
                let z = lt.solve_upper_triangular(&x).expect("nonsingular factor");
                &self.basis * z
            };
            let (re, im) = (part(false), part(true));
            let dq: Vec<c64> = (0..n).map(|i| c64::new(re[i], im[i])).collect();
            modes.push(self.mode(model, pair.s, pair.rigid, &dq, &w));
        }
        modes.sort_by(|a, b| {
            b.rigid_body
                .cmp(&a.rigid_body)
                .then(a.frequency_hz.total_cmp(&b.frequency_hz))
        });
        Ok(ModalAnalysis { dof: f, modes })
    }

    /// One mode from its eigenvalue and complex shape `δq`.
    fn mode(
        &self,
        model: &Model,
        s: c64,
        rigid: bool,
        dq: &[c64],
        w: &impl Fn(usize) -> f64,
    ) -> Mode {
        let n = dq.len();
        // Normalize by the largest scaled entry (complex), keep the real part.
        let big = (0..n)
            .max_by(|&a, &b| (dq[a].norm() * w(a)).total_cmp(&(dq[b].norm() * w(b))))
            .unwrap_or(0);
        let scale = dq[big] * w(big);
        let dq: Vec<f64> = dq
            .iter()
            .map(|v| {
                if scale.norm() > 0.0 {
                    (v / scale).re
                } else {
                    0.0
                }
            })
            .collect();
        let mut shape = Vec::with_capacity(self.maps.len());
        let mut energy = Vec::with_capacity(self.maps.len());
        let mut total = 0.0;
        for (b, (a, bmap)) in self.maps.iter().enumerate() {
            let body = &model.bodies()[b];
            let dr = Vec3::new(dq[6 * b], dq[6 * b + 1], dq[6 * b + 2]);
            let de = Vec3::new(dq[6 * b + 3], dq[6 * b + 4], dq[6 * b + 5]);
            let dpi_body = bmap * de;
            shape.push(BodyShape {
                translation: dr,
                rotation: a * dpi_body,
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
        let magnitude = s.norm();
        let two_pi = 2.0 * std::f64::consts::PI;
        Mode {
            eigenvalue: (s.re, s.im),
            frequency_hz: magnitude / two_pi,
            damped_frequency_hz: s.im / two_pi,
            damping_ratio: if magnitude > 0.0 {
                -s.re / magnitude
            } else {
                0.0
            },
            shape,
            energy,
            rigid_body: rigid,
        }
    }
}
