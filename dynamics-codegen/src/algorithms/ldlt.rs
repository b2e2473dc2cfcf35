//! A dense, square-root-free LDLᵀ of a symmetric positive-definite matrix and its solves,
//! straight-line over [`Scalar`]: one reciprocal per pivot, every other operation a multiply or
//! an add, so that generated code unrolls it (and folds the zeros of a tree's M) without a
//! branch or a square root.

use crate::scalar::Scalar;

/// M = L D Lᵀ with L unit lower triangular (`l[i][j]`, i > j) and D = diag(`d`).
pub struct Ldlt<S> {
    l: Vec<Vec<S>>,
    d: Vec<S>,
    d_inv: Vec<S>,
}

impl<S: Scalar> Ldlt<S> {
    /// Factorises the rows `m` (only the lower triangle is read). A zero pivot gives ±∞:
    /// the caller's M is positive definite.
    pub fn new(m: &[Vec<S>]) -> Self {
        let n = m.len();
        let mut l = vec![vec![S::zero(); n]; n];
        let mut d = vec![S::zero(); n];
        let mut d_inv = vec![S::zero(); n];
        for j in 0..n {
            let mut dj = m[j][j];
            for k in 0..j {
                dj = dj - l[j][k] * l[j][k] * d[k];
            }
            d[j] = dj;
            d_inv[j] = S::one() / dj;
            for i in j + 1..n {
                let mut s = m[i][j];
                for k in 0..j {
                    s = s - l[i][k] * l[j][k] * d[k];
                }
                l[i][j] = s * d_inv[j];
            }
        }
        Self { l, d, d_inv }
    }

    /// The pivots D: those of a Cholesky factorisation before their square roots
    /// (M_jj − Σ_k L_jk²), which say whether M is regular.
    pub fn pivots(&self) -> &[S] {
        &self.d
    }

    /// M⁻¹, rows. Column j of the lower triangle needs only rows ≥ j of the back substitution
    /// (row i reads rows below it), and the upper triangle is its mirror: about half the work
    /// of n solves.
    pub fn inverse(&self) -> Vec<Vec<S>> {
        let n = self.d_inv.len();
        let mut inv = vec![vec![S::zero(); n]; n];
        for j in 0..n {
            let mut y = vec![S::zero(); n];
            y[j] = S::one();
            for i in j + 1..n {
                for k in j..i {
                    y[i] = y[i] - self.l[i][k] * y[k];
                }
            }
            for i in j..n {
                y[i] = y[i] * self.d_inv[i];
            }
            for i in (j..n).rev() {
                for k in i + 1..n {
                    y[i] = y[i] - self.l[k][i] * y[k];
                }
                inv[i][j] = y[i];
                inv[j][i] = y[i];
            }
        }
        inv
    }

    /// x = M⁻¹ b.
    pub fn solve(&self, b: &[S]) -> Vec<S> {
        let n = b.len();
        let mut y = b.to_vec();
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
        y
    }
}
