//! Sparse LU of the iteration matrix with faer: the symbolic analysis (column ordering,
//! elimination structure) once per pattern, a numeric refactorization at every Jacobian
//! update (STYLE.md rule 4). Scratch space for the factorization and the solve is allocated
//! once, here; the numeric factors only grow on the first factorization.

use crate::jacobian::JacobianPattern;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::lu::{
    LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu,
};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par};

/// A factorizable matrix of fixed pattern.
pub struct SystemLu {
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    matrix: SparseColMat<usize, f64>,
    factor_scratch: MemBuffer,
    solve_scratch: MemBuffer,
    factored: bool,
}

impl std::fmt::Debug for SystemLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SystemLu")
            .field("n", &self.matrix.nrows())
            .finish()
    }
}

impl SystemLu {
    /// Symbolic analysis of `pattern` (COLAMD ordering; simplicial or supernodal by faer's
    /// flop-ratio heuristic).
    pub fn new(pattern: &JacobianPattern) -> Result<Self, String> {
        let n = pattern.n();
        let symbolic = SymbolicSparseColMat::new_checked(
            n,
            n,
            pattern.col_ptr().to_vec(),
            None,
            pattern.row_idx().to_vec(),
        );
        let params = LuSymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::AUTO,
            ..Default::default()
        };
        let lu = factorize_symbolic_lu(symbolic.as_ref(), params)
            .map_err(|e| format!("symbolic LU: {e:?}"))?;
        let factor_scratch = MemBuffer::try_new(
            lu.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default()),
        )
        .map_err(|e| format!("LU scratch: {e:?}"))?;
        let solve_scratch = MemBuffer::try_new(lu.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|e| format!("LU scratch: {e:?}"))?;
        let matrix = SparseColMat::new(symbolic, vec![0.0; pattern.nnz()]);
        Ok(SystemLu {
            symbolic: lu,
            numeric: NumericLu::new(),
            matrix,
            factor_scratch,
            solve_scratch,
            factored: false,
        })
    }

    /// Numeric factorization of the matrix with values `vals` (in pattern order).
    pub fn refactor(&mut self, vals: &[f64]) -> Result<(), String> {
        self.matrix.val_mut().copy_from_slice(vals);
        self.factored = false;
        self.symbolic
            .factorize_numeric_lu::<f64>(
                &mut self.numeric,
                self.matrix.as_ref(),
                Par::Seq,
                MemStack::new(&mut self.factor_scratch),
                Default::default(),
            )
            .map_err(|e| format!("numeric LU: {e:?}"))?;
        self.factored = true;
        Ok(())
    }

    /// Solve `J x = b` in place with the last factorization.
    pub fn solve_in_place(&mut self, b: &mut [f64]) -> Result<(), String> {
        if !self.factored {
            return Err("solve before a successful factorization".into());
        }
        let n = b.len();
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        // `new_unchecked` needs `numeric` to come from `factorize_numeric_lu` on `symbolic`:
        // it does (`factored` is set only after a successful factorization).
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        lu.solve_in_place_with_conj(
            Conj::No,
            rhs,
            Par::Seq,
            MemStack::new(&mut self.solve_scratch),
        );
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 3x3 system with a zero diagonal (it needs pivoting), through the pattern type.
    #[test]
    fn solves_a_small_system_needing_pivoting() {
        // [[0, 2, 0], [1, 0, 3], [0, 4, 5]] x = b, x = (1, 2, 3).
        let mut entries = std::collections::BTreeSet::new();
        for (r, c) in [(1, 0), (0, 1), (2, 1), (1, 2), (2, 2)] {
            entries.insert((c, r));
        }
        let pattern = JacobianPattern::from_entries(3, &entries);
        let mut lu = SystemLu::new(&pattern).unwrap();
        let mut vals = vec![0.0; pattern.nnz()];
        for (r, c, v) in [
            (1, 0, 1.0),
            (0, 1, 2.0),
            (2, 1, 4.0),
            (1, 2, 3.0),
            (2, 2, 5.0),
        ] {
            vals[pattern.index(r, c).unwrap()] = v;
        }
        let mut b = vec![4.0, 10.0, 23.0];
        assert!(lu.solve_in_place(&mut b).is_err(), "no factorization yet");
        lu.refactor(&vals).unwrap();
        lu.solve_in_place(&mut b).unwrap();
        for (x, e) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - e).abs() < 1e-14, "{b:?}");
        }
    }
}
