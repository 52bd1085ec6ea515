//! Sparse LU of the iteration matrix with faer: the symbolic analysis (column ordering,
//! elimination structure) once per pattern, a numeric refactorization at every Jacobian
//! update (STYLE.md rule 4).

use crate::jacobian::JacobianPattern;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

/// A factorizable matrix of fixed pattern.
pub struct SystemLu {
    symbolic: SymbolicLu<usize>,
    matrix: SparseColMat<usize, f64>,
    lu: Option<Lu<usize, f64>>,
}

impl std::fmt::Debug for SystemLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SystemLu")
            .field("nnz", &self.matrix.compute_nnz())
            .finish()
    }
}

impl SystemLu {
    /// Symbolic analysis of `pattern`.
    pub fn new(pattern: &JacobianPattern) -> Result<Self, String> {
        let n = pattern.n();
        let symbolic = SymbolicSparseColMat::new_checked(
            n,
            n,
            pattern.col_ptr().to_vec(),
            None,
            pattern.row_idx().to_vec(),
        );
        let lu_symbolic =
            SymbolicLu::try_new(symbolic.as_ref()).map_err(|e| format!("symbolic LU: {e:?}"))?;
        let matrix = SparseColMat::new(symbolic, vec![0.0; pattern.nnz()]);
        Ok(SystemLu {
            symbolic: lu_symbolic,
            matrix,
            lu: None,
        })
    }

    /// Numeric factorization of the matrix with values `vals` (in pattern order).
    pub fn refactor(&mut self, vals: &[f64]) -> Result<(), String> {
        self.matrix.val_mut().copy_from_slice(vals);
        let lu = Lu::try_new_with_symbolic(self.symbolic.clone(), self.matrix.as_ref())
            .map_err(|e| format!("numeric LU: {e:?}"))?;
        self.lu = Some(lu);
        Ok(())
    }

    /// Solve `J x = b` in place with the last factorization.
    pub fn solve_in_place(&self, b: &mut [f64]) -> Result<(), String> {
        use faer::linalg::solvers::Solve;
        let lu = self.lu.as_ref().ok_or("solve before factorization")?;
        let n = b.len();
        let mut rhs = faer::MatMut::from_column_major_slice_mut(b, n, 1);
        lu.solve_in_place(rhs.as_mut());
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
        let pattern = JacobianPattern::from_entries_for_tests(3, &entries);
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
        lu.refactor(&vals).unwrap();
        let mut b = vec![4.0, 10.0, 23.0];
        lu.solve_in_place(&mut b).unwrap();
        for (x, e) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((x - e).abs() < 1e-14, "{b:?}");
        }
    }
}
