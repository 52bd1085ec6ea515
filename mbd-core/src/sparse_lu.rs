//! Sparse LU of the iteration matrix: faer's left-looking (Gilbert–Peierls) factorization
//! with partial pivoting fixes the pivot sequence and the patterns of the factors, and every
//! later factorization of a matrix of the same pattern reuses them (a *refactorization*, as
//! KLU's `klu_refactor` does in circuit simulators).
//!
//! Why: IDA factors the iteration matrix `∂F/∂y + c_j ∂F/∂y'` hundreds or thousands of times
//! per run with one fixed pattern. Faer's numeric factorization searches the reach of every
//! column (a depth-first search) and a pivot row each time; measured on the rigid
//! four-cylinder crank train (241 unknowns, 4431 entries, fill 2.2), that costs about 155 µs
//! per factorization, most of it bookkeeping. With the patterns known, a refactorization is a
//! plain sparse elimination over stored index lists.
//!
//! Stability: the pivots chosen for one matrix are kept while each stays at least
//! [`PIVOT_TOLERANCE`] times the largest entry below it in its column (the threshold partial
//! pivoting of KLU and SuperLU, whose default is the same 1e-3). When a pivot falls below
//! that, the matrix is factored afresh with partial pivoting, and the new pivot sequence and
//! patterns are kept from then on.
//!
//! Fill: partial pivoting by magnitude on a matrix whose rows differ in scale by orders of
//! magnitude (a heavy block's dynamics beside its constraint rows) can pick pivots that fill
//! the factors far beyond what the column ordering promised. When the factors of a pivoting
//! factorization hold more than [`HEAVY_FILL`] times the matrix's entries, the matrix is
//! factored once more with its rows equilibrated (each divided by its largest entry, KLU's
//! default `scale = 2`), and the equilibrated factorization is kept if it is sparser
//! ([`SystemLu::row_scale`]; the scaling is kept until the next re-pivoting). Measured on
//! the seed-000 six-cylinder engine on its mounts (364 unknowns, 4044 entries): 25 902
//! factor entries unscaled, 16 170 equilibrated.
//!
//! Scratch space and the factors are allocated with the first factorization; a
//! refactorization and a solve allocate nothing (STYLE.md rule 4).

use crate::jacobian::JacobianPattern;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::colamd;
use faer::sparse::linalg::lu::simplicial::{
    SimplicialLu, factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

/// A kept pivot must be at least this fraction of the largest entry below it in its column.
pub const PIVOT_TOLERANCE: f64 = 1e-3;

/// Factors holding more than this multiple of the matrix's entries are refactored with the
/// rows equilibrated, and the sparser of the two kept (module docs).
pub const HEAVY_FILL: f64 = 3.0;

/// Counters of a [`SystemLu`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LuCounters {
    /// Factorizations with partial pivoting (the first, and every re-pivoting).
    pub pivoting: u64,
    /// Of those, the ones that kept the equilibrated rows (module docs).
    pub equilibrated: u64,
    /// Refactorizations with the kept pivot sequence.
    pub refactorizations: u64,
}

/// A factorizable matrix of fixed pattern `P A Q = L U`, `L` unit lower triangular.
pub struct SystemLu {
    n: usize,
    a_col_ptr: Vec<usize>,
    a_row_idx: Vec<usize>,
    /// Column ordering (COLAMD): column `j` of `A Q` is column `col_perm[j]` of `A`.
    col_perm: Vec<usize>,
    col_perm_inv: Vec<usize>,
    /// Row `r` of `A` is row `row_pinv[r]` of `P A` (its pivot index).
    row_pinv: Vec<usize>,
    /// Row scaling `D` of the factored matrix `D A` (all ones unless equilibrated).
    row_scale: Vec<f64>,
    /// Scratch for the equilibrated values.
    scaled: Vec<f64>,
    /// Strictly lower part of `L` by columns, rows as pivot indices (32-bit: the solves
    /// stream the factors from memory on large models, and the indices are a third of it).
    l_ptr: Vec<usize>,
    l_idx: Vec<u32>,
    l_val: Vec<f64>,
    /// Strictly upper part of `U` by columns, rows ascending, and its diagonal.
    u_ptr: Vec<usize>,
    u_idx: Vec<u32>,
    u_val: Vec<f64>,
    u_diag: Vec<f64>,
    /// Dense work vector in pivot space, all zeros between uses.
    work: Vec<f64>,
    /// Faer's factorization and its scratch, for the pivoting factorizations.
    faer_lu: SimplicialLu<usize, f64>,
    faer_row_perm: Vec<usize>,
    faer_row_perm_inv: Vec<usize>,
    faer_scratch: MemBuffer,
    factored: bool,
    counters: LuCounters,
}

impl std::fmt::Debug for SystemLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SystemLu")
            .field("n", &self.n)
            .field(
                "factor_nnz",
                &(self.l_idx.len() + self.u_idx.len() + self.n),
            )
            .field("counters", &self.counters)
            .finish()
    }
}

impl SystemLu {
    /// The column ordering (COLAMD) of `pattern`; no factorization yet.
    pub fn new(pattern: &JacobianPattern) -> Result<Self, String> {
        let n = pattern.n();
        if u32::try_from(n).is_err() {
            return Err(format!(
                "{n} unknowns: more than the sparse LU's 32-bit indices"
            ));
        }
        let symbolic =
            SymbolicSparseColMatRef::new_checked(n, n, pattern.col_ptr(), None, pattern.row_idx());
        let mut col_perm = vec![0; n];
        let mut col_perm_inv = vec![0; n];
        let mut mem = MemBuffer::try_new(colamd::order_scratch::<usize>(n, n, pattern.nnz()))
            .map_err(|e| format!("COLAMD scratch: {e:?}"))?;
        colamd::order(
            &mut col_perm,
            &mut col_perm_inv,
            symbolic,
            Default::default(),
            MemStack::new(&mut mem),
        )
        .map_err(|e| format!("COLAMD ordering: {e:?}"))?;
        let faer_scratch =
            MemBuffer::try_new(factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n))
                .map_err(|e| format!("LU scratch: {e:?}"))?;
        Ok(SystemLu {
            n,
            a_col_ptr: pattern.col_ptr().to_vec(),
            a_row_idx: pattern.row_idx().to_vec(),
            col_perm,
            col_perm_inv,
            row_pinv: vec![0; n],
            row_scale: vec![1.0; n],
            scaled: vec![0.0; pattern.nnz()],
            l_ptr: vec![0; n + 1],
            l_idx: Vec::new(),
            l_val: Vec::new(),
            u_ptr: vec![0; n + 1],
            u_idx: Vec::new(),
            u_val: Vec::new(),
            u_diag: vec![0.0; n],
            work: vec![0.0; n],
            faer_lu: SimplicialLu::new(),
            faer_row_perm: vec![0; n],
            faer_row_perm_inv: vec![0; n],
            faer_scratch,
            factored: false,
            counters: LuCounters::default(),
        })
    }

    /// Factor the matrix with values `vals` (in pattern order): a refactorization with the
    /// kept pivots when there are any and they stay acceptable, otherwise with partial
    /// pivoting. An error means the matrix is singular (to working precision).
    pub fn refactor(&mut self, vals: &[f64]) -> Result<(), String> {
        if self.factored && self.refactor_kept_pivots(vals) {
            self.counters.refactorizations += 1;
            return Ok(());
        }
        self.factored = false;
        self.row_scale.fill(1.0);
        self.factor_pivoting(vals)?;
        self.counters.pivoting += 1;
        let plain = self.factor_nnz();
        if plain as f64 > HEAVY_FILL * vals.len() as f64 && self.try_equilibrated(vals, plain)? {
            self.counters.equilibrated += 1;
        }
        self.factored = true;
        Ok(())
    }

    /// The row scaling `D` of the factored matrix `D A`: ones, or the reciprocals of the
    /// rows' largest entries when the equilibrated factors were kept (module docs).
    pub fn row_scale(&self) -> &[f64] {
        &self.row_scale
    }

    /// Factor `D A` with the rows equilibrated; keep it if its factors have fewer than
    /// `plain` entries (true), else restore the plain factorization (false; an error if
    /// that fails, the factors then unusable).
    fn try_equilibrated(&mut self, vals: &[f64], plain: usize) -> Result<bool, String> {
        let mut largest = vec![0.0f64; self.n];
        for (&r, v) in self.a_row_idx.iter().zip(vals) {
            largest[r] = largest[r].max(v.abs());
        }
        for (d, l) in self.row_scale.iter_mut().zip(&largest) {
            *d = if *l > 0.0 && l.is_finite() {
                1.0 / l
            } else {
                1.0
            };
        }
        let mut scaled = std::mem::take(&mut self.scaled);
        for ((s, &r), v) in scaled.iter_mut().zip(&self.a_row_idx).zip(vals) {
            *s = v * self.row_scale[r];
        }
        let kept = self.factor_pivoting(&scaled).is_ok() && self.factor_nnz() < plain;
        self.scaled = scaled;
        if !kept {
            self.row_scale.fill(1.0);
            // The plain factorization succeeded a moment ago (it is deterministic).
            self.factor_pivoting(vals)?;
        }
        Ok(kept)
    }

    /// Counters of pivoting factorizations and refactorizations so far.
    pub fn counters(&self) -> LuCounters {
        self.counters
    }

    /// Entries of `L` and `U` together (the unit diagonal of `L` not counted).
    pub fn factor_nnz(&self) -> usize {
        self.l_idx.len() + self.u_idx.len() + self.n
    }

    /// Faer's factorization with partial pivoting; keeps its pivot sequence and patterns.
    fn factor_pivoting(&mut self, vals: &[f64]) -> Result<(), String> {
        let n = self.n;
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &self.a_col_ptr, None, &self.a_row_idx),
            vals,
        );
        let perm = PermRef::new_checked(&self.col_perm, &self.col_perm_inv, n);
        factorize_simplicial_numeric_lu(
            &mut self.faer_row_perm,
            &mut self.faer_row_perm_inv,
            &mut self.faer_lu,
            a,
            perm,
            MemStack::new(&mut self.faer_scratch),
        )
        .map_err(|e| format!("numeric LU: {e:?}"))?;
        // faer: row i of P A is row row_perm[i] of A, and row_perm_inv the inverse.
        self.row_pinv.copy_from_slice(&self.faer_row_perm_inv);
        let l = self.faer_lu.l_factor_unsorted();
        let u = self.faer_lu.u_factor_unsorted();
        self.l_idx.clear();
        self.l_val.clear();
        self.u_idx.clear();
        self.u_val.clear();
        let mut column: Vec<(usize, f64)> = Vec::new();
        for j in 0..n {
            for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
                if i != j {
                    self.l_idx.push(i as u32);
                    self.l_val.push(v);
                }
            }
            self.l_ptr[j + 1] = self.l_idx.len();
            column.clear();
            let mut diag = None;
            for (&i, &v) in u.row_idx_of_col_raw(j).iter().zip(u.val_of_col(j)) {
                if i == j {
                    diag = Some(v);
                } else {
                    column.push((i, v));
                }
            }
            column.sort_unstable_by_key(|e| e.0);
            for &(i, v) in &column {
                self.u_idx.push(i as u32);
                self.u_val.push(v);
            }
            self.u_ptr[j + 1] = self.u_idx.len();
            self.u_diag[j] = diag.ok_or_else(|| format!("numeric LU: no pivot in column {j}"))?;
        }
        if self
            .u_diag
            .iter()
            .any(|d| !(d.abs() > 0.0 && d.is_finite()))
        {
            return Err("numeric LU: zero pivot".into());
        }
        Ok(())
    }

    /// Left-looking elimination of `P D A Q` with the kept pivots and patterns. False (and the
    /// factors unusable) when a pivot falls below [`PIVOT_TOLERANCE`] of its column.
    fn refactor_kept_pivots(&mut self, vals: &[f64]) -> bool {
        let x = &mut self.work;
        for j in 0..self.n {
            let c = self.col_perm[j];
            let span = self.a_col_ptr[c]..self.a_col_ptr[c + 1];
            for (&r, &v) in self.a_row_idx[span.clone()].iter().zip(&vals[span]) {
                x[self.row_pinv[r]] = v * self.row_scale[r];
            }
            for p in self.u_ptr[j]..self.u_ptr[j + 1] {
                let k = self.u_idx[p] as usize;
                let xk = x[k];
                x[k] = 0.0;
                self.u_val[p] = xk;
                if xk != 0.0 {
                    let span = self.l_ptr[k]..self.l_ptr[k + 1];
                    for (&i, &v) in self.l_idx[span.clone()].iter().zip(&self.l_val[span]) {
                        x[i as usize] -= v * xk;
                    }
                }
            }
            let pivot = x[j];
            x[j] = 0.0;
            self.u_diag[j] = pivot;
            // One pass: scale the column and find its largest entry below the diagonal.
            let inverse = 1.0 / pivot;
            let mut largest = 0.0f64;
            let span = self.l_ptr[j]..self.l_ptr[j + 1];
            for (&i, l) in self.l_idx[span.clone()].iter().zip(&mut self.l_val[span]) {
                let xi = x[i as usize];
                largest = largest.max(xi.abs());
                *l = xi * inverse;
                x[i as usize] = 0.0;
            }
            let acceptable =
                pivot.is_finite() && pivot != 0.0 && pivot.abs() >= PIVOT_TOLERANCE * largest;
            if !acceptable {
                // The factors are unusable. The work vector is clear by construction (every
                // entry of this column was zeroed above); cleared once more on this rare path
                // so that a re-pivoting's solves can rely on it whatever the patterns hold.
                x.fill(0.0);
                return false;
            }
        }
        true
    }

    /// Solve `A x = b` in place with the last factorization (of `D A`: `b` is scaled by
    /// `D` first).
    pub fn solve_in_place(&mut self, b: &mut [f64]) -> Result<(), String> {
        if !self.factored {
            return Err("solve before a successful factorization".into());
        }
        if b.len() != self.n {
            return Err(format!(
                "right-hand side of {} for {} unknowns",
                b.len(),
                self.n
            ));
        }
        let w = &mut self.work;
        for (r, &v) in b.iter().enumerate() {
            w[self.row_pinv[r]] = v * self.row_scale[r];
        }
        for j in 0..self.n {
            let wj = w[j];
            if wj != 0.0 {
                let span = self.l_ptr[j]..self.l_ptr[j + 1];
                for (&i, &v) in self.l_idx[span.clone()].iter().zip(&self.l_val[span]) {
                    w[i as usize] -= v * wj;
                }
            }
        }
        for j in (0..self.n).rev() {
            let wj = w[j] / self.u_diag[j];
            w[j] = 0.0;
            b[self.col_perm[j]] = wj;
            if wj != 0.0 {
                let span = self.u_ptr[j]..self.u_ptr[j + 1];
                for (&i, &v) in self.u_idx[span.clone()].iter().zip(&self.u_val[span]) {
                    w[i as usize] -= v * wj;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;

    /// The pattern and values of a matrix given by `(row, col, value)` entries.
    fn matrix(n: usize, entries: &[(usize, usize, f64)]) -> (JacobianPattern, Vec<f64>) {
        let set: BTreeSet<(usize, usize)> = entries.iter().map(|&(r, c, _)| (c, r)).collect();
        let pattern = JacobianPattern::from_entries(n, &set);
        let mut vals = vec![0.0; pattern.nnz()];
        for &(r, c, v) in entries {
            vals[pattern.index(r, c).unwrap()] = v;
        }
        (pattern, vals)
    }

    fn residual(pattern: &JacobianPattern, vals: &[f64], x: &[f64], b: &[f64]) -> f64 {
        let mut r = b.to_vec();
        for (c, xc) in x.iter().enumerate() {
            for k in pattern.col_ptr()[c]..pattern.col_ptr()[c + 1] {
                r[pattern.row_idx()[k]] -= vals[k] * xc;
            }
        }
        r.iter().fold(0.0, |m, v| m.max(v.abs()))
    }

    /// A 3x3 system with a zero diagonal (it needs pivoting), through the pattern type.
    #[test]
    fn solves_a_small_system_needing_pivoting() {
        // [[0, 2, 0], [1, 0, 3], [0, 4, 5]] x = b, x = (1, 2, 3).
        let (pattern, vals) = matrix(
            3,
            &[
                (1, 0, 1.0),
                (0, 1, 2.0),
                (2, 1, 4.0),
                (1, 2, 3.0),
                (2, 2, 5.0),
            ],
        );
        let mut lu = SystemLu::new(&pattern).unwrap();
        let mut b = vec![4.0, 10.0, 23.0];
        assert!(lu.solve_in_place(&mut b).is_err(), "no factorization yet");
        lu.refactor(&vals).unwrap();
        lu.solve_in_place(&mut b).unwrap();
        for (x, e) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - e).abs() < 1e-14, "{b:?}");
        }
    }

    /// A random sparse matrix of `n` unknowns: a strong diagonal half the time (so some
    /// columns pivot off the diagonal) and about `per_col` off-diagonal entries per column.
    fn random_matrix(n: usize, per_col: usize, seed: u64) -> Vec<(usize, usize, f64)> {
        let mut state = seed;
        let mut next = move || {
            // xorshift64*: reproducible, no dependency.
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut entries = BTreeSet::new();
        let mut out = Vec::new();
        for c in 0..n {
            let d = if next() < 0.5 { 10.0 } else { 1e-2 };
            entries.insert((c, c));
            out.push((c, c, d * (1.0 + next())));
            for _ in 0..per_col {
                let r = (next() * n as f64) as usize % n;
                if entries.insert((r, c)) {
                    out.push((r, c, next() * 2.0 - 1.0));
                }
            }
        }
        out
    }

    /// Refactorizations of matrices of one pattern with changed values solve as accurately
    /// as a fresh factorization (residual below 1e-12 of the right-hand side for matrices
    /// of condition about 1e3-1e4), and keep the pivots while they stay acceptable.
    #[test]
    fn refactorization_solves_matrices_of_the_same_pattern() {
        let n = 60;
        let base = random_matrix(n, 4, 7);
        let (pattern, _) = matrix(n, &base);
        let mut lu = SystemLu::new(&pattern).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        for step in 0..20 {
            // Values drift by up to 10 % per step, as the iteration matrix does along a run.
            let scaled: Vec<_> = base
                .iter()
                .enumerate()
                .map(|(k, &(r, c, v))| (r, c, v * (1.0 + 0.1 * ((k + step) as f64).sin())))
                .collect();
            let (_, vals) = matrix(n, &scaled);
            lu.refactor(&vals).unwrap();
            let mut x = b.clone();
            lu.solve_in_place(&mut x).unwrap();
            let r = residual(&pattern, &vals, &x, &b);
            assert!(r < 1e-12, "step {step}: residual {r:e}");
        }
        let c = lu.counters();
        assert_eq!(c.pivoting + c.refactorizations, 20);
        assert!(c.refactorizations >= 15, "{c:?}");
    }

    /// A kept pivot that becomes zero makes the next factorization pivot afresh: the
    /// solution stays right.
    #[test]
    fn a_vanishing_pivot_is_repivoted() {
        // [[a, 1], [1, 1]]: with a = 2 the pivot of column 0 is a (row 0). With a = 0 that
        // pivot is zero and row 1 must take over.
        let (pattern, first) = matrix(2, &[(0, 0, 2.0), (1, 0, 1.0), (0, 1, 1.0), (1, 1, 1.0)]);
        let mut lu = SystemLu::new(&pattern).unwrap();
        lu.refactor(&first).unwrap();
        let (_, second) = matrix(2, &[(0, 0, 0.0), (1, 0, 1.0), (0, 1, 1.0), (1, 1, 1.0)]);
        lu.refactor(&second).unwrap();
        assert_eq!(
            lu.counters(),
            LuCounters {
                pivoting: 2,
                equilibrated: 0,
                refactorizations: 0
            }
        );
        // [[0, 1], [1, 1]] x = (1, 3): x = (2, 1).
        let mut x = vec![1.0, 3.0];
        lu.solve_in_place(&mut x).unwrap();
        assert!(
            (x[0] - 2.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15,
            "{x:?}"
        );
    }

    /// An arrow matrix with a band below the diagonal, its dense last row scaled by 1e6:
    /// partial pivoting by magnitude
    /// pivots on that row and fills the factors; with the rows equilibrated the diagonal is
    /// chosen and nothing fills. The equilibrated factorization is kept, and it solves.
    #[test]
    fn a_badly_scaled_dense_row_is_equilibrated() {
        let n = 40;
        let mut entries = Vec::new();
        for i in 0..n - 1 {
            entries.push((i, i, 2.0 + i as f64 * 0.01));
            entries.push((i, n - 1, 1.0));
            entries.push((n - 1, i, 1e6 * (1.0 + 0.001 * i as f64)));
            // Every column's second entry: a band below the diagonal, so the dense row's
            // pattern spreads down when it is a pivot.
            if i + 1 < n - 1 {
                entries.push((i + 1, i, 0.5));
            }
        }
        entries.push((n - 1, n - 1, 3e6));
        let (pattern, vals) = matrix(n, &entries);
        let mut lu = SystemLu::new(&pattern).unwrap();
        lu.refactor(&vals).unwrap();
        assert_eq!(
            lu.counters().equilibrated,
            1,
            "{:?} {} {}",
            lu.counters(),
            lu.factor_nnz(),
            pattern.nnz()
        );
        assert!(
            lu.factor_nnz() <= pattern.nnz(),
            "factors {} for {} entries",
            lu.factor_nnz(),
            pattern.nnz()
        );
        let x: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64).sin()).collect();
        let mut b = vec![0.0; n];
        for (c, xc) in x.iter().enumerate() {
            for k in pattern.col_ptr()[c]..pattern.col_ptr()[c + 1] {
                b[pattern.row_idx()[k]] += vals[k] * xc;
            }
        }
        for pass in 0..2 {
            let mut sol = b.clone();
            lu.solve_in_place(&mut sol).unwrap();
            let err = sol
                .iter()
                .zip(&x)
                .fold(0.0f64, |a, (s, x)| a.max((s - x).abs()));
            assert!(err < 1e-12, "pass {pass}: error {err:e}");
            // A refactorization of the same values keeps the scaling.
            lu.refactor(&vals).unwrap();
        }
        assert_eq!(lu.counters().refactorizations, 2);
    }

    /// A structurally or numerically singular matrix is an error, not a panic or garbage.
    #[test]
    fn a_singular_matrix_is_an_error() {
        let (pattern, vals) = matrix(2, &[(0, 0, 1.0), (1, 0, 2.0), (0, 1, 2.0), (1, 1, 4.0)]);
        let mut lu = SystemLu::new(&pattern).unwrap();
        assert!(lu.refactor(&vals).is_err());
        let mut b = vec![1.0, 1.0];
        assert!(lu.solve_in_place(&mut b).is_err());
    }
}
