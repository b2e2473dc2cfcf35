//! Sparse symmetric-indefinite LDLᵀ with inertia, on faer's low-level Cholesky.
//!
//! The pattern (lower triangle, compressed columns) is analysed once — AMD ordering and symbolic
//! factorisation — and every numeric refactorisation reuses it. faer's LDLᵀ pivots on the
//! diagonal without dynamic regularisation here, so the signs of D are the inertia of the matrix
//! (Sylvester's law): that is what the SQP's inertia correction reads.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LdltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// A symmetric matrix stored as its lower triangle in compressed sparse columns, with a map from
/// the caller's coordinate entries to value slots (duplicates share a slot and are summed).
#[derive(Debug, Clone)]
pub struct SymmetricPattern {
    pub dim: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl SymmetricPattern {
    /// Builds the pattern from coordinate entries (either triangle; they are mirrored into the
    /// lower one). Returns the pattern and, per entry, its slot in the value array.
    pub fn from_entries(dim: usize, entries: &[(usize, usize)]) -> (Self, Vec<usize>) {
        let lower: Vec<(usize, usize)> = entries
            .iter()
            .map(|&(r, c)| if r >= c { (r, c) } else { (c, r) })
            .collect();
        let mut order: Vec<usize> = (0..lower.len()).collect();
        order.sort_unstable_by_key(|&k| (lower[k].1, lower[k].0));
        let mut col_ptr = vec![0usize; dim + 1];
        let mut row_idx = Vec::with_capacity(lower.len());
        let mut slots = vec![0usize; lower.len()];
        let mut last: Option<(usize, usize)> = None;
        for &k in &order {
            let (r, c) = lower[k];
            assert!(
                r < dim && c < dim,
                "entry ({r}, {c}) outside a {dim}×{dim} matrix"
            );
            if last != Some((r, c)) {
                row_idx.push(r);
                col_ptr[c + 1] += 1;
                last = Some((r, c));
            }
            slots[k] = row_idx.len() - 1;
        }
        for j in 0..dim {
            col_ptr[j + 1] += col_ptr[j];
        }
        (
            Self {
                dim,
                col_ptr,
                row_idx,
            },
            slots,
        )
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.dim, self.dim, &self.col_ptr, None, &self.row_idx)
    }

    /// y = A x for the full symmetric matrix whose lower triangle holds `values`.
    pub fn mul_vec(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.dim {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                y[i] += values[p] * x[j];
                if i != j {
                    y[j] += values[p] * x[i];
                }
            }
        }
    }
}

/// Inertia of a factorised symmetric matrix: counts of positive, negative and zero pivots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Inertia {
    pub positive: usize,
    pub negative: usize,
    pub zero: usize,
}

/// A reusable LDLᵀ factorisation for one [`SymmetricPattern`].
pub struct Ldlt {
    pattern: SymmetricPattern,
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    buffer: MemBuffer,
    factored: bool,
}

impl Ldlt {
    /// Symbolic analysis (AMD ordering, elimination tree, supernodes) — once per pattern.
    pub fn analyse(pattern: SymmetricPattern) -> Self {
        Self::analyse_with(pattern, SupernodalThreshold::AUTO)
    }

    /// As [`Ldlt::analyse`], choosing between simplicial and supernodal factors explicitly.
    pub fn analyse_with(pattern: SymmetricPattern, supernodal: SupernodalThreshold) -> Self {
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: supernodal,
            ..Default::default()
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            params,
        )
        .expect("symbolic Cholesky analysis of a valid pattern");
        let req = symbolic
            .factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        Self {
            l_values: vec![0.0; symbolic.len_val()],
            buffer: MemBuffer::new(req),
            symbolic,
            pattern,
            factored: false,
        }
    }

    pub fn is_factored(&self) -> bool {
        self.factored
    }

    pub fn pattern(&self) -> &SymmetricPattern {
        &self.pattern
    }

    /// Numeric LDLᵀ of the matrix with these lower-triangle values. `None` on a zero pivot
    /// (structurally or numerically singular): the caller regularises and retries.
    pub fn factorize(&mut self, values: &[f64]) -> Option<Inertia> {
        assert_eq!(values.len(), self.pattern.nnz());
        let a = SparseColMatRef::new(self.pattern.symbolic(), values);
        self.factored = self
            .symbolic
            .factorize_numeric_ldlt(
                &mut self.l_values,
                a,
                Side::Lower,
                LdltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.buffer),
                Default::default(),
            )
            .is_ok();
        if !self.factored {
            return None;
        }
        let mut inertia = Inertia {
            positive: 0,
            negative: 0,
            zero: 0,
        };
        let mut count = |d: f64| {
            if d > 0.0 {
                inertia.positive += 1
            } else if d < 0.0 {
                inertia.negative += 1
            } else {
                inertia.zero += 1
            }
        };
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                // The diagonal entry leads each column of L (rows sorted), and holds D.
                let col_ptr = s.col_ptr();
                for j in 0..s.nrows() {
                    count(self.l_values[col_ptr[j]]);
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let begin = s.supernode_begin();
                let end = s.supernode_end();
                let val_ptr = s.col_ptr_for_val();
                for k in 0..s.n_supernodes() {
                    let ncols = end[k] - begin[k];
                    let nrows = (val_ptr[k + 1] - val_ptr[k]) / ncols;
                    for j in 0..ncols {
                        count(self.l_values[val_ptr[k] + j * nrows + j]);
                    }
                }
            }
        }
        if inertia.zero > 0 || !self.l_values.iter().all(|v| v.is_finite()) {
            self.factored = false;
            return None;
        }
        Some(inertia)
    }

    /// Solves A x = b in place with the last successful factorisation; `false` (and `rhs`
    /// untouched) when the last factorisation failed.
    #[must_use]
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> bool {
        if !self.factored {
            return false;
        }
        let n = self.pattern.dim;
        let ldlt = LdltRef::new(&self.symbolic, &self.l_values);
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            Par::Seq,
            MemStack::new(&mut self.buffer),
        );
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2×2-block saddle-point matrix [H Aᵀ; A −δ] with known inertia, solved and checked.
    #[test]
    fn inertia_and_solve_of_a_saddle_point_matrix() {
        // H = diag(2, −1, 3), A = [1 1 0], δ = 0: inertia (2 pos from H's reduced, …) — count
        // by eigenvalues computed independently below.
        let entries = [(0, 0), (1, 1), (2, 2), (3, 0), (3, 1), (3, 3), (2, 1)];
        let values = [2.0, -1.0, 3.0, 1.0, 1.0, -1e-3, 0.5];
        let (pattern, slots) = SymmetricPattern::from_entries(4, &entries);
        let mut lower = vec![0.0; pattern.nnz()];
        for (k, &s) in slots.iter().enumerate() {
            lower[s] += values[k];
        }
        let mut dense = [[0.0f64; 4]; 4];
        for (k, &(r, c)) in entries.iter().enumerate() {
            dense[r][c] += values[k];
            if r != c {
                dense[c][r] += values[k];
            }
        }
        let mut ldlt = Ldlt::analyse(pattern.clone());
        let inertia = ldlt.factorize(&lower).unwrap();
        // Sylvester: count signs of the pivots of an unpivoted dense LDLᵀ of the same matrix.
        let mut a = dense;
        let (mut pos, mut neg) = (0, 0);
        for k in 0..4 {
            let d = a[k][k];
            if d > 0.0 {
                pos += 1
            } else {
                neg += 1
            }
            for i in k + 1..4 {
                let l = a[i][k] / d;
                for j in k + 1..4 {
                    a[i][j] -= l * a[k][j];
                }
            }
        }
        assert_eq!((inertia.positive, inertia.negative), (pos, neg));
        assert!(matches!(
            ldlt.symbolic.raw(),
            SymbolicCholeskyRaw::Simplicial(_)
        ));
        let b = [1.0, 2.0, -1.0, 0.5];
        let mut x = b;
        assert!(ldlt.solve_in_place(&mut x));
        let mut ax = [0.0; 4];
        pattern.mul_vec(&lower, &x, &mut ax);
        for i in 0..4 {
            assert!((ax[i] - b[i]).abs() < 1e-12, "{ax:?} vs {b:?}");
        }
    }

    /// A dense random symmetric matrix takes the supernodal path; its inertia must match the
    /// pivot signs of an independent dense elimination, and solves must be accurate.
    #[test]
    fn supernodal_inertia_matches_dense_elimination() {
        let n = 90;
        let mut seed = 12345u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let mut dense = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in 0..=i {
                let v = rand() + if i == j { 3.0 * rand() } else { 0.0 };
                dense[i][j] = v;
                dense[j][i] = v;
            }
        }
        let entries: Vec<(usize, usize)> =
            (0..n).flat_map(|j| (j..n).map(move |i| (i, j))).collect();
        let (pattern, slots) = SymmetricPattern::from_entries(n, &entries);
        let mut lower = vec![0.0; pattern.nnz()];
        for (k, &(i, j)) in entries.iter().enumerate() {
            lower[slots[k]] = dense[i][j];
        }
        let mut ldlt = Ldlt::analyse_with(pattern.clone(), SupernodalThreshold::FORCE_SUPERNODAL);
        assert!(matches!(
            ldlt.symbolic.raw(),
            SymbolicCholeskyRaw::Supernodal(_)
        ));
        let inertia = ldlt.factorize(&lower).unwrap();
        // Dense elimination in faer's pivot order would differ; the inertia does not.
        let mut a = dense.clone();
        let (mut pos, mut neg) = (0, 0);
        for k in 0..n {
            let d = a[k][k];
            if d > 0.0 {
                pos += 1
            } else {
                neg += 1
            }
            for i in k + 1..n {
                let l = a[i][k] / d;
                for j in k + 1..n {
                    a[i][j] -= l * a[k][j];
                }
            }
        }
        assert_eq!((inertia.positive, inertia.negative), (pos, neg));
        assert!(pos > 0 && neg > 0, "the test matrix should be indefinite");
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = b.clone();
        assert!(ldlt.solve_in_place(&mut x));
        let mut ax = vec![0.0; n];
        pattern.mul_vec(&lower, &x, &mut ax);
        let err = ax
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(err < 1e-9, "residual {err}");
    }
}
