//! M⁻¹ by Featherstone's LᵀL factorisation (RBDA §6.5, Table 6.3), which keeps the
//! branch-induced sparsity of a tree's mass matrix: M_ij ≠ 0 only when dof i and dof j lie on one
//! path to the root, L has that pattern too, and so has L⁻¹. The outer loops visit only those
//! pairs (a humanoid's legs and arms do not couple); the inner ones run over contiguous row
//! prefixes, zeros included, so that they vectorise. The generated derivative code
//! (`aba_derivatives` = −M⁻¹ ∂RNEA for large models) calls it once per evaluation.

use nalgebra::SMatrix;

/// M⁻¹ for the mass matrix `m` of a tree whose dof i has the parent dof `parents[i]`
/// (`parents[i] < i`, `None` at a root); `None` if M is not positive definite or the parents
/// are not in that order.
pub fn tree_inverse<const N: usize>(
    m: &SMatrix<f64, N, N>,
    parents: &[Option<usize>; N],
) -> Option<SMatrix<f64, N, N>> {
    if (0..N).any(|i| parents[i].is_some_and(|p| p >= i)) {
        return None;
    }
    // Each dof's ancestors, nearest first (plain arrays: the loops below index without
    // iterator chains, and rows are contiguous).
    let mut anc = [[0usize; N]; N];
    let mut depth = [0usize; N];
    for i in 0..N {
        let mut j = parents[i];
        while let Some(p) = j {
            anc[i][depth[i]] = p;
            depth[i] += 1;
            j = parents[p];
        }
    }
    // H ← L in place (lower triangle, row-major), from the leaves up: M = LᵀL (RBDA Table 6.3)
    let mut h = [[0.0f64; N]; N];
    for (i, row) in h.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate().take(i + 1) {
            *v = m[(i, j)];
        }
    }
    // Every inner loop below runs over a contiguous row prefix: the entries off the tree's
    // pattern are zeros (L has M's pattern, X = L⁻¹ too) and stay zero, so the loops vectorise
    // and no sum is a serial chain.
    for k in (0..N).rev() {
        // (NaN fails this too)
        if h[k][k].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let d = h[k][k].sqrt();
        let r = 1.0 / d;
        for v in &mut h[k][..k] {
            *v *= r;
        }
        h[k][k] = d;
        let (upper, rest) = h.split_at_mut(k);
        let row_k = &rest[0];
        for &i in &anc[k][..depth[k]] {
            // row i's pattern is i and its ancestors, all ≤ i
            let hki = row_k[i];
            for (hij, hkj) in upper[i][..=i].iter_mut().zip(&row_k[..=i]) {
                *hij -= hki * hkj;
            }
        }
    }
    // X = L⁻¹, row by row from the root: L_ii X_i· = e_i − Σ_{k ancestor of i} L_ik X_k·
    // (row k of X has k's pattern, inside i's). Y = Xᵀ alongside, for the product.
    let mut x = [[0.0f64; N]; N];
    let mut y = [[0.0f64; N]; N];
    for i in 0..N {
        let (done, rest) = x.split_at_mut(i);
        let row = &mut rest[0];
        for &k in &anc[i][..depth[i]] {
            let lik = h[i][k];
            for (xij, xkj) in row[..=k].iter_mut().zip(&done[k][..=k]) {
                *xij -= lik * xkj;
            }
        }
        let inv = 1.0 / h[i][i];
        for v in &mut row[..i] {
            *v *= inv;
        }
        row[i] = inv;
        for (j, &v) in row[..=i].iter().enumerate() {
            y[j][i] = v;
        }
    }
    // M⁻¹ = X Xᵀ: row i = Σ_{k on i's root path} X_ik (column k of X) = Σ X_ik Y_k·, the
    // lower triangle only, then mirrored.
    let mut lower = [[0.0f64; N]; N];
    for i in 0..N {
        for k in std::iter::once(i).chain(anc[i][..depth[i]].iter().copied()) {
            let xik = x[i][k];
            for (o, yk) in lower[i][k..=i].iter_mut().zip(&y[k][k..=i]) {
                *o += xik * yk;
            }
        }
    }
    let mut out = SMatrix::<f64, N, N>::zeros();
    for i in 0..N {
        for j in 0..=i {
            out[(i, j)] = lower[i][j];
            out[(j, i)] = lower[i][j];
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree's mass-matrix pattern (i, j on one root path) filled SPD: Σ over links k of
    /// w_k s_k s_kᵀ with s_k the indicator of k's path to the root, plus a diagonal.
    fn tree_spd<const N: usize>(parents: &[Option<usize>; N], seed: u64) -> SMatrix<f64, N, N> {
        let mut r = seed;
        let mut next = || {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (r >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut m = SMatrix::<f64, N, N>::zeros();
        for k in 0..N {
            let path: Vec<usize> = std::iter::once(k)
                .chain(std::iter::successors(parents[k], |&j| parents[j]))
                .collect();
            let w = 0.5 + next();
            for &a in &path {
                for &b in &path {
                    m[(a, b)] += w * (0.5 + next()).min(1.0) * if a == b { 2.0 } else { 0.3 };
                }
            }
        }
        (m + m.transpose()) * 0.5 + SMatrix::identity() * 0.1
    }

    #[test]
    fn the_inverse_of_a_branching_tree_and_of_a_chain() {
        // a floating base of three dofs, two legs of three and an arm of two
        let tree = [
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
        let chain: [Option<usize>; 6] = std::array::from_fn(|i| i.checked_sub(1));
        for seed in 0..20 {
            let m = tree_spd(&tree, seed);
            let inv = tree_inverse(&m, &tree).unwrap();
            assert!((inv * m - SMatrix::<f64, 11, 11>::identity()).amax() < 1e-12);
            let m = tree_spd(&chain, seed);
            let inv = tree_inverse(&m, &chain).unwrap();
            assert!((inv * m - SMatrix::<f64, 6, 6>::identity()).amax() < 1e-12);
        }
        let mut m = tree_spd(&chain, 1);
        m[(3, 3)] = -1.0;
        assert!(tree_inverse(&m, &chain).is_none(), "not positive definite");
    }
}
