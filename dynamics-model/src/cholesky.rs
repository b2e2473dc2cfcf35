//! M⁻¹ of the large models (`mass_matrix_inverse`, and `aba_derivatives` beyond the one-pass
//! size) by a dense, square-root-free Cholesky factorisation, M = L D Lᵀ, then X = L⁻¹ and
//! M⁻¹ = Xᵀ D⁻¹ X. Every inner loop is an axpy over a whole column ([`crate::dense`]'s), so it
//! vectorises; on x86-64 a second copy compiled for AVX2 and FMA is chosen at run time (a build
//! for the generic target would otherwise use two-lane SSE2 and separate multiplies and adds).
//! Unlike straight-line code, its size does not grow with the model: on a 20-link chain it
//! takes 1.7 µs against 3.1 µs for the tree-sparse loops it replaced.

use crate::dense::axpy;
use nalgebra::SMatrix;

/// M⁻¹ of a symmetric positive-definite matrix (only the lower triangle is read); `None` if a
/// pivot is not positive (or NaN).
pub fn spd_inverse<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::avx2_fma() {
            // SAFETY: the CPU has the features the function is compiled for (checked above).
            return unsafe { spd_inverse_avx2(m) };
        }
    }
    spd_inverse_portable::<N, false>(m)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn spd_inverse_avx2<const N: usize>(m: &SMatrix<f64, N, N>) -> Option<SMatrix<f64, N, N>> {
    spd_inverse_portable::<N, true>(m)
}

/// The algorithm itself; inlined into each target's copy. Its loops run over whole columns
/// of N, not the triangles' varying lengths (whose short, remainder-handled segments cost more
/// than their arithmetic), and accumulate in local arrays: for N = 20, 1.9 → 1.7 µs.
#[inline(always)]
fn spd_inverse_portable<const N: usize, const FMA: bool>(
    m: &SMatrix<f64, N, N>,
) -> Option<SMatrix<f64, N, N>> {
    // column-major copy (nalgebra's storage): a[j] is column j
    let mut a = m.data.0;
    // right-looking LDLᵀ (L unit lower, in a's strict lower triangle): one reciprocal per
    // pivot on the serial path, no square root, no other division
    let mut d_inv = [0.0f64; N];
    for j in 0..N {
        let d = a[j][j];
        // (NaN fails this too)
        if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let r = 1.0 / d;
        d_inv[j] = r;
        // column j below the pivot before scaling: A_ik −= L_kj (D_j L_ij); its rows ≤ j are
        // zeroed so that the update leaves columns k's rows ≤ j alone, and what it writes
        // into rows j < i < k (above column k's diagonal, never read) stays a single product
        let mut below = a[j];
        below[..=j].fill(0.0);
        for (v, u) in a[j][j + 1..].iter_mut().zip(&below[j + 1..]) {
            *v = u * r;
        }
        let (done, rest) = a.split_at_mut(j + 1);
        let lj = &done[j];
        for (k, col) in (j + 1..N).zip(rest.iter_mut()) {
            axpy::<N, FMA>(col, -lj[k], &below);
        }
    }
    // X = L⁻¹ (unit lower) by rows: row i = e_i − Σ_{k < i} L_ik (row k); row k is zero
    // beyond k, so the whole-row updates are exact. Each sum accumulates in a local array,
    // which stays in registers (in the rows of x, every update would wait on the last store).
    let mut x = [[0.0f64; N]; N];
    for i in 0..N {
        let mut row = [0.0f64; N];
        row[i] = 1.0;
        for (k, xk) in x[..i].iter().enumerate() {
            axpy::<N, FMA>(&mut row, -a[k][i], xk);
        }
        x[i] = row;
    }
    // M⁻¹ = Xᵀ D⁻¹ X, column j = Σ_{k ≥ j} X_kj D⁻¹_k (row k of X)ᵀ, whole columns
    let mut out = SMatrix::<f64, N, N>::zeros();
    for j in 0..N {
        let mut col = [0.0f64; N];
        for (k, xk) in x.iter().enumerate().skip(j) {
            axpy::<N, FMA>(&mut col, xk[j] * d_inv[k], xk);
        }
        out.data.0[j] = col;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mass-matrix-like SPD matrix: Σ over k of w_k s_k s_kᵀ (s_k the indicator of k's root
    /// path in a tree), plus a diagonal.
    fn tree_spd<const N: usize>(parents: &[Option<usize>; N], seed: u64) -> SMatrix<f64, N, N> {
        let mut r = seed;
        let mut next = || {
            r = r
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (r >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut m = SMatrix::<f64, N, N>::identity() * 0.1;
        for k in 0..N {
            let path: Vec<usize> = std::iter::once(k)
                .chain(std::iter::successors(parents[k], |&j| parents[j]))
                .collect();
            let w = 0.5 + next();
            for &a in &path {
                for &b in &path {
                    m[(a, b)] += w * if a == b {
                        2.0
                    } else {
                        0.3 + 0.1 * next().min(0.5)
                    };
                }
            }
        }
        (m + m.transpose()) * 0.5
    }

    fn check<const N: usize>(m: &SMatrix<f64, N, N>) {
        let want = m.try_inverse().unwrap();
        for inv in [
            spd_inverse(m).unwrap(),
            spd_inverse_portable::<N, false>(m).unwrap(),
        ] {
            assert!((inv * m - SMatrix::<f64, N, N>::identity()).amax() < 1e-11);
            assert!((inv - want).amax() < 1e-11 * want.amax());
            assert!(
                (inv - inv.transpose()).amax() < 1e-14 * want.amax(),
                "symmetric"
            );
        }
    }

    #[test]
    fn inverts_a_branching_tree_and_chains_of_every_size() {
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
        for seed in 0..20 {
            check(&tree_spd(&tree, seed));
            check(&tree_spd::<1>(&[None], seed));
            check(&tree_spd::<6>(
                &std::array::from_fn(|i| i.checked_sub(1)),
                seed,
            ));
            check(&tree_spd::<23>(
                &std::array::from_fn(|i| i.checked_sub(1)),
                seed,
            ));
        }
    }

    #[test]
    fn refuses_what_is_not_positive_definite() {
        let mut m = tree_spd::<6>(&std::array::from_fn(|i| i.checked_sub(1)), 1);
        m[(3, 3)] = -1.0;
        assert!(spd_inverse(&m).is_none());
        m[(3, 3)] = f64::NAN;
        assert!(spd_inverse(&m).is_none());
    }
}
