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
//!
//! The iteration matrix also needs the curvature terms `∂(Φ_qᵀλ)/∂q` and
//! `∂(Φ_q u + Φ_t)/∂q`. A constraint may give them through [`Constraint::hessian`] (second
//! derivatives of `Φ` and the gradient of `Φ_t`, per pair of markers in [`HessianBlocks`]);
//! otherwise the core differences [`Constraint::jacobian`] (with a step chosen by
//! [`Constraint::analytic_jacobian`]: a constraint that overrides `jacobian` with an analytic
//! one should return `true` there, see below).
//!
//! **Block buffers, side by side.** The two block types index differently, because a
//! Jacobian row lives in one slot and a second derivative couples two:
//!
//! | call | arguments | adds |
//! |---|---|---|
//! | [`JacobianBlocks::add`]`(k, row, g)` | slot first, then row | `∂Φ_row/∂q_k = g` (6 values) |
//! | [`JacobianBlocks::add_scaled`]`(k, row, g, s)` | same, then a factor | `s · g` |
//! | [`HessianBlocks::add`]`(row, k, l, b)` | row first, then the slot pair | `∂²Φ_row/∂q_k∂q_l = b` (6×6) |
//! | [`HessianBlocks::add_scaled`]`(row, k, l, b, s)` | same, then a factor | `s · b` |
//! | [`HessianBlocks::add_phi_t_gradient`]`(row, l, g)` | row first, then the slot | `∂Φ_t,row/∂q_l = g` |
//!
//! (Slots are indices into [`Constraint::markers`]; coordinates are `(x, y, z, ψ, θ, φ)` of
//! the slot's body, m and rad.)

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
/// are given too, for speed, and so is the Hessian for the iteration matrix: with
/// `p = r + A s'` linear in `r`, `∂²Φ/∂q∂q` is zero but for its angle block
/// `e_z · ∂²(A s')/∂e_k∂e_l` (zero only if the marker sits at the centre of mass), and
/// `Φ_t = 0` has a zero gradient. Because `jacobian` is analytic, `analytic_jacobian`
/// returns `true` (it only matters without `hessian`, but say it whenever `jacobian` is
/// yours). `docs/extending.md` walks through a complete user primitive.
///
/// ```
/// use mbd_core::constraint::{Constraint, HessianBlocks, JacobianBlocks};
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
///         // Slot 0, row 0.
///         jac.add(0, 0, &kin.marker(self.marker[0]).origin_gradient(&Vec3::z()));
///     }
///     fn analytic_jacobian(&self) -> bool { true }
///     fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
///         gamma[0] = -kin.marker(self.marker[0]).origin_bias().z;
///     }
///     fn hessian(&self, kin: &Kinematics, h: &mut HessianBlocks) -> bool {
///         // Row 0, slots (0, 0); ∂Φ_t/∂q stays zero.
///         h.add(0, 0, 0, &kin.marker(self.marker[0]).origin_hessian(&Vec3::z()));
///         true
///     }
/// }
/// ```
///
/// For a constraint between two markers, slots 0 and 1, a product `Φ = a_0 · b_1` of a
/// vector of each has the blocks `H_00 = b·∂²a`, `H_11 = a·∂²b`, `H_01 = (∂a)ᵀ∂b` and
/// `H_10 = H_01ᵀ`: every block is given, the mixed ones both ways round.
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
    ///
    /// **If you override this with an analytic Jacobian, also override
    /// [`Constraint::analytic_jacobian`] to return `true`.** The core cannot tell an
    /// overridden method from the default; without the flag, and without
    /// [`Constraint::hessian`], the iteration matrix's curvature terms difference your exact
    /// `Φ_q` with the coarse step (1e-4) meant for the numeric default: still correct (the
    /// matrix only steers Newton), but with a truncation error near 1e-8 of the curvature
    /// instead of round-off.
    fn jacobian(&self, kin: &Kinematics, jac: &mut JacobianBlocks) {
        numeric::jacobian(self, kin, jac);
    }
    /// `∂Φ/∂t`. Default: a central difference in time ([`numeric::phi_t`]); a constraint
    /// that does not depend on time should say so with `phi_t.fill(0.0)`.
    fn phi_t(&self, kin: &Kinematics, phi_t: &mut [f64]) {
        numeric::phi_t(self, kin, phi_t);
    }
    /// Whether [`Constraint::jacobian`] is analytic: return `true` whenever you override
    /// `jacobian` with exact derivatives (the built-in joints all do); leave the default
    /// `false` when `jacobian` is the numeric default. For a constraint without
    /// [`Constraint::hessian`], the sparse iteration matrix differentiates `Φ_q` once more
    /// for its curvature terms: forward, with a step near the square root of round-off (3e-8)
    /// for an analytic `Φ_q`; centrally, with a larger step (1e-4), for the finite-difference
    /// default, whose own round-off (about 1e-10) would otherwise swamp them. With a
    /// [`Constraint::hessian`] the flag is not read.
    fn analytic_jacobian(&self) -> bool {
        false
    }
    /// `γ = Φ_q q'' − Φ''`: minus the part of the second time derivative of `Φ` that does not
    /// multiply the accelerations `q''`. Default: extrapolated second differences along the
    /// current velocities ([`numeric::acceleration_rhs`]).
    fn acceleration_rhs(&self, kin: &Kinematics, gamma: &mut [f64]) {
        numeric::acceleration_rhs(self, kin, gamma);
    }
    /// Second derivatives of Φ for the curvature terms of the iteration matrix: for every
    /// row `r` and marker slots `k, l`, the 6×6 block `∂²Φ_r/∂q_k∂q_l` (rows: the 6
    /// coordinates `(x, y, z, ψ, θ, φ)` of slot `k`'s body, columns: slot `l`'s), and
    /// `∂Φ_t,r/∂q_l`, added into `h` (zeroed before the call). Each slot is treated as if its
    /// body were independent of the others; the core sums the slots on one body and drops
    /// those on ground, as for [`JacobianBlocks`]. Give every block `(k, l)` including both
    /// mixed ones (`H_lk = H_klᵀ`).
    ///
    /// Return false (the default) when not provided: the core then differences
    /// [`Constraint::jacobian`] instead. Both paths write the same matrix entries, so the answer
    /// may even change with the state.
    fn hessian(&self, _kin: &Kinematics, _h: &mut HessianBlocks) -> bool {
        false
    }
    /// Names of the constraint's own read-out channels, `"{constraint}.{quantity}"` (a
    /// revolute joint's angle and its rate), written after every constraint's reaction
    /// channels, in the order of [`Constraint::channel_values`]. None by default.
    fn channel_names(&self) -> Vec<String> {
        Vec::new()
    }
    /// The read-out channel values at `kin`, appended to `row` (called once per output row,
    /// in time order).
    fn channel_values(&self, _kin: &Kinematics, _row: &mut Vec<f64>) {}
}

/// Second-derivative blocks of one constraint (see [`Constraint::hessian`]): per row `r` and
/// marker slots `k, l`, a 6×6 block `∂²Φ_r/∂q_k∂q_l`, and per row and slot the 6-gradient
/// `∂Φ_t,r/∂q_l`. Units: those of `Φ` per unit of the two coordinates (m or rad).
pub struct HessianBlocks<'a> {
    n_equations: usize,
    n_slots: usize,
    data: &'a mut [f64],
}

impl<'a> HessianBlocks<'a> {
    /// The buffer length [`HessianBlocks::new`] needs: `n_equations · n_slots² · 36` block
    /// entries and `n_equations · n_slots · 6` gradient entries.
    pub fn buffer_len(n_equations: usize, n_slots: usize) -> usize {
        n_equations * n_slots * (36 * n_slots + 6)
    }

    /// Blocks over `data` (length [`HessianBlocks::buffer_len`]), for `n_slots` markers.
    pub fn new(n_equations: usize, n_slots: usize, data: &'a mut [f64]) -> Self {
        assert_eq!(data.len(), Self::buffer_len(n_equations, n_slots));
        HessianBlocks {
            n_equations,
            n_slots,
            data,
        }
    }

    fn block_start(&self, row: usize, k: usize, l: usize) -> usize {
        assert!(
            row < self.n_equations && k < self.n_slots && l < self.n_slots,
            "HessianBlocks: row {row}, slots ({k}, {l}) outside {} rows and {} slots",
            self.n_equations,
            self.n_slots
        );
        ((row * self.n_slots + k) * self.n_slots + l) * 36
    }

    fn gradient_start(&self, row: usize, l: usize) -> usize {
        assert!(
            row < self.n_equations && l < self.n_slots,
            "HessianBlocks: row {row}, slot {l} outside {} rows and {} slots",
            self.n_equations,
            self.n_slots
        );
        self.n_equations * self.n_slots * self.n_slots * 36 + (row * self.n_slots + l) * 6
    }

    /// Add `block[i][c] = ∂²Φ_row/∂q_k,i ∂q_l,c` to the block of row `row`, slots `(k, l)`.
    /// Note the order: row first, then the slots (the reverse of
    /// [`JacobianBlocks::add`]`(k, row, …)`; see the table in the [module docs](self)).
    pub fn add(&mut self, row: usize, k: usize, l: usize, block: &[[f64; 6]; 6]) {
        self.add_scaled(row, k, l, block, 1.0);
    }

    /// [`HessianBlocks::add`] of `scale · block`.
    pub fn add_scaled(
        &mut self,
        row: usize,
        k: usize,
        l: usize,
        block: &[[f64; 6]; 6],
        scale: f64,
    ) {
        let start = self.block_start(row, k, l);
        for (d, v) in self.data[start..start + 36]
            .iter_mut()
            .zip(block.iter().flatten())
        {
            *d += scale * v;
        }
    }

    /// Add `gradient[c] = ∂Φ_t,row/∂q_l,c` for slot `l`.
    pub fn add_phi_t_gradient(&mut self, row: usize, l: usize, gradient: &[f64; 6]) {
        let start = self.gradient_start(row, l);
        for (d, v) in self.data[start..start + 6].iter_mut().zip(gradient) {
            *d += v;
        }
    }

    /// Number of equations.
    pub fn n_equations(&self) -> usize {
        self.n_equations
    }

    /// Number of marker slots.
    pub fn n_slots(&self) -> usize {
        self.n_slots
    }

    /// `∂²Φ_row/∂q_k,i ∂q_l,c`.
    pub fn get(&self, row: usize, k: usize, l: usize, i: usize, c: usize) -> f64 {
        self.data[self.block_start(row, k, l) + 6 * i + c]
    }

    /// The block of row `row`, slots `(k, l)`: entry `(i, c)` at `6 i + c`.
    pub fn block(&self, row: usize, k: usize, l: usize) -> &[f64; 36] {
        let start = self.block_start(row, k, l);
        self.data[start..start + 36].try_into().expect("36 entries")
    }

    /// `∂Φ_t,row/∂q_l,c`.
    pub fn phi_t_gradient(&self, row: usize, l: usize, c: usize) -> f64 {
        self.data[self.gradient_start(row, l) + c]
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

    /// Add a 6-column gradient to row `row` of the block of marker slot `k`. Note the order:
    /// slot first, then row (the reverse of [`HessianBlocks::add`]`(row, k, l, …)`; see the
    /// table in the [module docs](self)).
    pub fn add(&mut self, k: usize, row: usize, gradient: &[f64; 6]) {
        self.add_scaled(k, row, gradient, 1.0);
    }

    /// Add `scale · gradient` to row `row` of the block of marker slot `k` (a term `r s(q)`
    /// of a sum, `r` the factor; arguments as in [`JacobianBlocks::add`]).
    pub fn add_scaled(&mut self, k: usize, row: usize, gradient: &[f64; 6], scale: f64) {
        let start = self.start(k, row);
        for (d, g) in self.data[start..start + 6].iter_mut().zip(gradient) {
            *d += scale * g;
        }
    }

    /// Subtract a 6-column gradient from row `row` of the block of marker slot `k`.
    pub fn sub(&mut self, k: usize, row: usize, gradient: &[f64; 6]) {
        self.add_scaled(k, row, gradient, -1.0);
    }

    fn start(&self, k: usize, row: usize) -> usize {
        assert!(
            row < self.n_equations && (k * self.n_equations + row + 1) * 6 <= self.data.len(),
            "JacobianBlocks: slot {k}, row {row} outside {} rows and {} slots",
            self.n_equations,
            self.data.len() / (6 * self.n_equations.max(1))
        );
        (k * self.n_equations + row) * 6
    }

    /// Number of equations (rows of each block).
    pub fn n_equations(&self) -> usize {
        self.n_equations
    }

    /// The value at block `k`, row `row`, column `col`.
    pub fn get(&self, k: usize, row: usize, col: usize) -> f64 {
        self.data[self.start(k, row) + col]
    }
}

#[cfg(test)]
mod tests {
    use super::JacobianBlocks;

    /// `add_scaled(k, row, g, s)` adds `s·g` to exactly slot `k`, row `row`; `add` and `sub`
    /// are its factors 1 and −1.
    #[test]
    fn jacobian_blocks_add_scaled_targets_one_row_of_one_slot() {
        let g = [1.0, -2.0, 3.0, -4.0, 5.0, -6.0];
        let mut data = vec![0.0; 2 * 3 * 6];
        let mut jac = JacobianBlocks::new(3, &mut data);
        jac.add_scaled(1, 2, &g, 0.5);
        jac.add(1, 2, &g);
        jac.sub(0, 1, &g);
        for k in 0..2 {
            for row in 0..3 {
                for (col, gc) in g.iter().enumerate() {
                    let expected = match (k, row) {
                        (1, 2) => 1.5 * gc,
                        (0, 1) => -gc,
                        _ => 0.0,
                    };
                    assert_eq!(
                        jac.get(k, row, col),
                        expected,
                        "slot {k} row {row} col {col}"
                    );
                }
            }
        }
    }

    /// A row past the constraint's equations is refused, not written into the next slot.
    #[test]
    #[should_panic(expected = "JacobianBlocks: slot 0, row 3 outside 3 rows and 2 slots")]
    fn jacobian_blocks_refuse_a_row_past_the_equations() {
        let mut data = vec![0.0; 2 * 3 * 6];
        JacobianBlocks::new(3, &mut data).add(0, 3, &[1.0; 6]);
    }
}
