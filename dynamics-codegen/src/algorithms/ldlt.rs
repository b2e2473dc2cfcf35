//! A dense, square-root-free LDLᵀ of a symmetric positive-definite matrix, its solves and its
//! inverse, straight-line over [`Scalar`]: one reciprocal per pivot, every other operation a
//! multiply-add, so that generated code unrolls it (and folds the zeros of a tree's M) without
//! a branch or a square root.
//!
//! [`Ldlt::tree`] eliminates in reverse order, leaves first: Featherstone's LᵀDL of a mass
//! matrix (RBDA §6.5, Table 6.4). When every dof's parent has a smaller index, eliminating a
//! dof only updates entries between its ancestors, which are nonzero already, so L and L⁻¹
//! keep M's branch-induced sparsity and the generated code has no term for a pair of dofs on
//! different branches (a humanoid's legs and arms).

use crate::scalar::Scalar;

/// A = L D Lᵀ with L unit lower triangular (`l[i][j]`, i > j) and D = diag(`d`), for A = M or,
/// with [`Ldlt::tree`], A = P M P with P the order reversal.
pub struct Ldlt<S> {
    l: Vec<Vec<S>>,
    d: Vec<S>,
    d_inv: Vec<S>,
    reversed: bool,
}

impl<S: Scalar> Ldlt<S> {
    /// Factorises the rows `m` in their own order (only the lower triangle is read). A zero
    /// pivot gives ±∞: the caller's matrix is positive definite.
    pub fn new(m: &[Vec<S>]) -> Self {
        let n = m.len();
        let mut l = vec![vec![S::zero(); n]; n];
        // u[i][k] = L_ik D_k: the update's terms are then one multiply-add each, L_ik u_jk
        let mut u = vec![vec![S::zero(); n]; n];
        let mut d = vec![S::zero(); n];
        let mut d_inv = vec![S::zero(); n];
        for j in 0..n {
            let mut dj = m[j][j];
            for k in 0..j {
                dj = dj - l[j][k] * u[j][k];
            }
            d[j] = dj;
            d_inv[j] = S::one() / dj;
            for i in j + 1..n {
                let mut s = m[i][j];
                for k in 0..j {
                    s = s - l[i][k] * u[j][k];
                }
                u[i][j] = s;
                l[i][j] = s * d_inv[j];
            }
        }
        Self {
            l,
            d,
            d_inv,
            reversed: false,
        }
    }

    /// The LᵀDL of a mass matrix whose dofs are numbered parents first (RBDA Table 6.4):
    /// the LDLᵀ of the reversed matrix, so that a tree's zeros stay zero in the factors.
    pub fn tree(m: &[Vec<S>]) -> Self {
        let n = m.len();
        let reversed: Vec<Vec<S>> = (0..n)
            .map(|i| (0..n).map(|j| m[n - 1 - i][n - 1 - j]).collect())
            .collect();
        Self {
            reversed: true,
            ..Self::new(&reversed)
        }
    }

    /// The pivots D: those of a Cholesky factorisation before their square roots
    /// (A_jj − Σ_k L_jk² D_k), which say whether A is regular.
    pub fn pivots(&self) -> &[S] {
        &self.d
    }

    /// Index i of the caller's matrix in the factorised one.
    fn at(&self, i: usize) -> usize {
        if self.reversed {
            self.d.len() - 1 - i
        } else {
            i
        }
    }

    /// M⁻¹, rows: Xᵀ D⁻¹ X with X = L⁻¹ (unit lower triangular, L's pattern for a tree),
    /// each entry of the lower triangle one dot product, the upper triangle its mirror. The
    /// dot products are independent of each other, unlike the chains of n back substitutions.
    pub fn inverse(&self) -> Vec<Vec<S>> {
        let n = self.d.len();
        // X = L⁻¹ row by row: X_ij = −Σ_{j ≤ k < i} L_ik X_kj
        let mut x = vec![vec![S::zero(); n]; n];
        for i in 0..n {
            x[i][i] = S::one();
            for j in 0..i {
                let mut s = -self.l[i][j];
                for k in j + 1..i {
                    s = s - self.l[i][k] * x[k][j];
                }
                x[i][j] = s;
            }
        }
        // (D⁻¹X)_kj, shared by every entry of column j
        let dx: Vec<Vec<S>> = (0..n)
            .map(|k| (0..=k).map(|j| x[k][j] * self.d_inv[k]).collect())
            .collect();
        let mut inv = vec![vec![S::zero(); n]; n];
        for i in 0..n {
            for j in 0..=i {
                // (Xᵀ D⁻¹ X)_ij = Σ_{k ≥ i} X_ki (D⁻¹X)_kj
                let mut s = dx[i][j];
                for k in i + 1..n {
                    s = s + x[k][i] * dx[k][j];
                }
                let (a, b) = (self.at(i), self.at(j));
                inv[a][b] = s;
                inv[b][a] = s;
            }
        }
        inv
    }

    /// x = M⁻¹ b.
    pub fn solve(&self, b: &[S]) -> Vec<S> {
        let n = b.len();
        let mut y: Vec<S> = (0..n).map(|i| b[self.at(i)]).collect();
        for i in 0..n {
            for k in 0..i {
                y[i] = y[i] - self.l[i][k] * y[k];
            }
        }
        for i in 0..n {
            y[i] = y[i] * self.d_inv[i];
        }
        for i in (0..n).rev() {
            for k in i + 1..n {
                y[i] = y[i] - self.l[k][i] * y[k];
            }
        }
        (0..n).map(|i| y[self.at(i)]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{record, Expr};

    /// The mass-matrix pattern of a tree (i, j on one path to the root), filled positive
    /// definite: Σ over dofs k of w_k s_k s_kᵀ with s_k the indicator of k's root path.
    fn tree_matrix(parents: &[Option<usize>], seed: u64) -> Vec<Vec<f64>> {
        let n = parents.len();
        let mut r = seed;
        let mut next = || {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (r >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut m = vec![vec![0.0; n]; n];
        for k in 0..n {
            let path: Vec<usize> = std::iter::once(k)
                .chain(std::iter::successors(parents[k], |&j| parents[j]))
                .collect();
            let w = 0.5 + next();
            for &a in &path {
                for &b in &path {
                    m[a][b] += w * if a == b { 2.0 } else { 0.3 };
                }
            }
        }
        m
    }

    fn matmul(a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let n = a.len();
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).map(|k| a[i][k] * b[k][j]).sum())
                    .collect()
            })
            .collect()
    }

    // a floating base of three dofs, two legs of three and an arm of two
    const TREE: [Option<usize>; 11] = [
        None,
        Some(0),
        Some(1),
        Some(2),
        Some(3),
        Some(4),
        Some(2),
        Some(6),
        Some(7),
        Some(2),
        Some(9),
    ];

    #[test]
    fn inverse_and_solve_in_both_orders() {
        for seed in 0..10 {
            let m = tree_matrix(&TREE, seed);
            let b: Vec<f64> = (0..TREE.len()).map(|i| (i as f64).sin()).collect();
            for f in [Ldlt::new(&m), Ldlt::tree(&m)] {
                let inv = f.inverse();
                let id = matmul(&inv, &m);
                for (i, row) in id.iter().enumerate() {
                    for (j, v) in row.iter().enumerate() {
                        let want = if i == j { 1.0 } else { 0.0 };
                        assert!((v - want).abs() < 1e-12, "({i}, {j}): {v}");
                    }
                }
                let x = f.solve(&b);
                for i in 0..TREE.len() {
                    let mx: f64 = (0..TREE.len()).map(|k| m[i][k] * x[k]).sum();
                    assert!((mx - b[i]).abs() < 1e-12);
                }
            }
        }
    }

    #[test]
    fn the_tree_order_has_no_fill_in() {
        // Symbolic M with the tree's pattern: the factors' nonzeros, counted as expression
        // nodes, are those of M (L) in the leaves-first order; the root-first order fills in.
        let n = TREE.len();
        let ancestors =
            |i: usize| -> Vec<usize> { std::iter::successors(TREE[i], |&j| TREE[j]).collect() };
        let on_path =
            |i: usize, j: usize| i == j || ancestors(i).contains(&j) || ancestors(j).contains(&i);
        let ((tree_l, root_first_l), _) = record(|| {
            let m: Vec<Vec<Expr>> = (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| {
                            let (a, b) = (i.max(j), i.min(j));
                            if on_path(a, b) {
                                Expr::input(&format!("m[{a}][{b}]"), &format!("m_{a}_{b}"))
                            } else {
                                Expr::constant(0.0)
                            }
                        })
                        .collect()
                })
                .collect();
            let count = |f: &Ldlt<Expr>| f.l.iter().flatten().filter(|e| !e.is_zero()).count();
            (count(&Ldlt::tree(&m)), count(&Ldlt::new(&m)))
        });
        let pattern = (0..n).map(|i| ancestors(i).len()).sum::<usize>();
        assert_eq!(tree_l, pattern, "L has M's pattern");
        assert!(root_first_l > pattern, "the root-first order fills in");
    }
}
