//! The holonomic-constraint contract: what a joint primitive (or any constraint) supplies.
//!
//! A constraint acts between markers and contributes `n` scalar equations `Φ(q, t) = 0`. The
//! core assembles, for every constraint, the rows of
//!
//! ```text
//! Φ(q, t)                  position level (GGL row for λ)
//! Φ_q u + Φ_t              velocity level (GGL row for μ)
//! Φ_q q'' = γ              acceleration level (initial conditions only)
//! ```
//!
//! Jacobians are written per marker: one `n x 6` block with respect to the coordinates
//! `(x, y, z, psi, theta, phi)` of the marker's body. The core adds the blocks of markers on the
//! same body and drops those on ground, so a constraint never needs to know about either.
//!
//! Only [`Constraint::position`] is mandatory. `Φ_q`, `Φ_t` and `γ` default to the
//! finite differences of [`numeric`]; the built-in joints override all three analytically
//! (and are tested against those same differences).

pub mod numeric;

use crate::body::MarkerId;
use crate::kinematics::Kinematics;

/// A holonomic constraint between markers.
///
/// # Worked example
///
/// A point of one body held at a fixed height `h` above ground, one equation
/// `Φ = z_i − h`. The residual alone is enough (the derivatives then come from finite
/// differences); here the analytic gradient `[0 0 1 | (∂p/∂e)^T e_z]` and `γ = −e_z · bias`
/// are given too, for speed. `docs/extending.md` walks through a complete user primitive.
///
/// ```
/// use mbd_core::constraint::{Constraint, JacobianBlocks};
/// use mbd_core::kinematics::Kinematics;
/// use mbd_core::body::MarkerId;
/// use mbd_core::math::Vec3;
///
/// struct Height { name: String, marker: [MarkerId; 1], h: f64 }
///
/// impl Constraint for Height {
///     fn name(&self) -> &str { &self.name }
///     fn n_equations(&self) -> usize { 1 }
///     fn markers(&self) -> &[MarkerId] { &self.marker }
///     fn position(&self, kin: &Kinematics, phi: &mut [f64]) {
///         phi[0] = kin.marker(self.marker[0]).origin().z - self.h;
///     }
///     fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
///         jac.add(0, 0, &kin.marker(self.marker[0]).origin_gradient(&Vec3::z()));
///     }
///     fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
///         gamma[0] = -kin.marker(self.marker[0]).origin_bias().z;
///     }
/// }
/// ```
pub trait Constraint: Send + Sync {
    /// Name used in errors and result channels.
    fn name(&self) -> &str;
    /// Number of scalar equations.
    fn n_equations(&self) -> usize;
    /// The markers the constraint reads; block `k` of the Jacobian belongs to `markers()[k]`.
    fn markers(&self) -> &[MarkerId];
    /// `Φ(q, t)`, one value per equation.
    fn position(&self, kin: &Kinematics, phi: &mut [f64]);
    /// `Φ_q`, added into the per-marker blocks (the blocks are zeroed before the call).
    /// Default: central differences ([`numeric::jacobian`]).
    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        numeric::jacobian(self, kin, jac);
    }
    /// `∂Φ/∂t`. Default: a central difference in time ([`numeric::phi_t`]); a constraint
    /// that does not depend on time should say so with `phi_t.fill(0.0)`.
    fn phi_t(&self, kin: &Kinematics, phi_t: &mut [f64]) {
        numeric::phi_t(self, kin, phi_t);
    }
    /// Whether [`Constraint::jacobian`] is analytic (true for the built-in joints). The sparse
    /// iteration matrix differentiates `Φ_q` once more for its curvature terms, with a step
    /// near the square root of round-off for an analytic `Φ_q` and a larger one (1e-4) for
    /// the finite-difference default, whose own round-off would otherwise swamp them.
    fn analytic_jacobian(&self) -> bool {
        false
    }
    /// `γ = Φ_q q'' − Φ''`: minus the part of the second time derivative of `Φ` that does not
    /// multiply the accelerations `q''`. Default: extrapolated second differences along the
    /// current velocities ([`numeric::acceleration_rhs`]).
    fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
        numeric::acceleration_rhs(self, kin, gamma);
    }
}

/// Per-marker Jacobian blocks of one constraint: block `k`, row `i`, column `c` (0..6).
pub struct JacobianBlocks<'a> {
    n_equations: usize,
    data: &'a mut [f64],
}

impl<'a> JacobianBlocks<'a> {
    /// Blocks over `data`, which must hold `n_markers * n_equations * 6` values.
    pub fn new(n_equations: usize, data: &'a mut [f64]) -> Self {
        debug_assert_eq!(data.len() % (6 * n_equations.max(1)), 0);
        JacobianBlocks { n_equations, data }
    }

    /// Add a 6-column gradient to row `row` of the block of marker slot `k`.
    pub fn add(&mut self, k: usize, row: usize, gradient: &[f64; 6]) {
        let start = (k * self.n_equations + row) * 6;
        for (d, g) in self.data[start..start + 6].iter_mut().zip(gradient) {
            *d += g;
        }
    }

    /// Subtract a 6-column gradient from row `row` of the block of marker slot `k`.
    pub fn sub(&mut self, k: usize, row: usize, gradient: &[f64; 6]) {
        let start = (k * self.n_equations + row) * 6;
        for (d, g) in self.data[start..start + 6].iter_mut().zip(gradient) {
            *d -= g;
        }
    }

    /// Number of equations (rows of each block).
    pub fn n_equations(&self) -> usize {
        self.n_equations
    }

    /// The value at block `k`, row `row`, column `col`.
    pub fn get(&self, k: usize, row: usize, col: usize) -> f64 {
        self.data[(k * self.n_equations + row) * 6 + col]
    }
}
