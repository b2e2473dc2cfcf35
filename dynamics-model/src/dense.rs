//! The dense products of the large models' derivatives (−M⁻¹ ∂RNEA, O(N³)), by matrixmultiply:
//! packed, cache-blocked kernels chosen at run time for the CPU (SSE2, AVX, FMA, AVX-512), so
//! that a build for the generic x86-64 target still uses the machine's vector units.

use nalgebra::SMatrix;

/// Below this many multiply-adds, nalgebra's inlined product beats the packing and the buffer
/// matrixmultiply allocates (chains of 10 links: 2.0 against 2.6 µs for `aba_derivatives`).
const PACKED_FROM: usize = 16 * 16 * 16;

/// A B for a thin A (K ≪ R): each column of the product accumulates K scaled columns of A in
/// a local array (registers), vectorised over R. For the pair products of ∂RNEA (K = 3 to 12),
/// where a general kernel's packing or nalgebra's loop order costs more than the arithmetic.
pub fn thin_product<const R: usize, const K: usize, const C: usize>(
    a: &SMatrix<f64, R, K>,
    b: &SMatrix<f64, K, C>,
) -> SMatrix<f64, R, C> {
    // nalgebra's column-major storage, [[f64; R]; K]: loops with constant trip counts
    let (a, b) = (&a.data.0, &b.data.0);
    let mut out = SMatrix::<f64, R, C>::zeros();
    for (o, bj) in out.data.0.iter_mut().zip(b) {
        let mut col = [0.0f64; R];
        for (ak, s) in a.iter().zip(bj) {
            axpy::<R, false>(&mut col, *s, ak);
        }
        *o = col;
    }
    out
}

/// y += a x, four lanes at a time in isomorphic statements, which the compiler's SLP
/// vectoriser turns into vector operations (a plain loop of constant trip count is unrolled
/// into scalars first); fused multiply-adds with `FMA`, for code compiled with that target
/// feature (without it `mul_add` would be a libm call).
#[inline(always)]
pub(crate) fn axpy<const R: usize, const FMA: bool>(y: &mut [f64; R], a: f64, x: &[f64; R]) {
    let term = |y: f64, x: f64| if FMA { a.mul_add(x, y) } else { y + a * x };
    let mut yc = y.chunks_exact_mut(4);
    let mut xc = x.chunks_exact(4);
    for (y, x) in (&mut yc).zip(&mut xc) {
        y[0] = term(y[0], x[0]);
        y[1] = term(y[1], x[1]);
        y[2] = term(y[2], x[2]);
        y[3] = term(y[3], x[3]);
    }
    for (y, x) in yc.into_remainder().iter_mut().zip(xc.remainder()) {
        *y = term(*y, *x);
    }
}

/// (−M⁻¹ R₁, −M⁻¹ R₂) for R = [R₁ | R₂] (N × 2N), by one [`scaled_product`]: both blocks of
/// −M⁻¹ ∂RNEA/∂(q, q̇) in one call of the packed kernels.
pub fn minus_product_blocks<const N: usize, const N2: usize>(
    minv: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, N, N2>,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    assert_eq!(N2, 2 * N, "two N × N blocks");
    let d = scaled_product(-1.0, minv, r);
    // column-major: the two blocks are the halves of d's storage
    let (a, b) = d.as_slice().split_at(N * N);
    (SMatrix::from_column_slice(a), SMatrix::from_column_slice(b))
}

/// α A B.
pub fn scaled_product<const R: usize, const K: usize, const C: usize>(
    alpha: f64,
    a: &SMatrix<f64, R, K>,
    b: &SMatrix<f64, K, C>,
) -> SMatrix<f64, R, C> {
    let mut out = SMatrix::<f64, R, C>::zeros();
    if R * K * C < PACKED_FROM {
        out.gemm(alpha, a, b, 0.0);
        return out;
    }
    // nalgebra stores column-major: element (i, j) at i + j·rows.
    // SAFETY: the pointers cover R×K, K×C and R×C elements with exactly these strides, and
    // `out` is a distinct matrix, so C aliases neither input nor itself.
    unsafe {
        matrixmultiply::dgemm(
            R,
            K,
            C,
            alpha,
            a.as_ptr(),
            1,
            R as isize,
            b.as_ptr(),
            1,
            K as isize,
            0.0,
            out.as_mut_ptr(),
            1,
            R as isize,
        );
    }
    out
}

/// [∂RNEA/∂q | ∂RNEA/∂q̇] (N × 2N) of a tree whose dof i has the parent dof `parents[i]`,
/// from the pair products of the generated joint terms: `own[(i, c)]` holds the entry (i, c)
/// for dof c (or dof c − N in the second block) being i or an ancestor of i, `ancestor[(c, i)]`
/// the entry (c, i) for c a strict ancestor of i; pairs on different branches are zero.
pub fn tree_pairs<const N: usize, const N2: usize>(
    own: &SMatrix<f64, N, N2>,
    ancestor: &SMatrix<f64, N, N2>,
    parents: &[Option<usize>; N],
) -> SMatrix<f64, N, N2> {
    assert_eq!(N2, 2 * N, "two N × N blocks");
    let mut out = SMatrix::<f64, N, N2>::zeros();
    for i in 0..N {
        for block in [0, N] {
            out[(i, block + i)] = own[(i, block + i)];
        }
        let mut j = parents[i];
        while let Some(a) = j {
            for block in [0, N] {
                out[(i, block + a)] = own[(i, block + a)];
                out[(a, block + i)] = ancestor[(a, block + i)];
            }
            j = parents[a];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_nalgebra() {
        let a = SMatrix::<f64, 7, 5>::from_fn(|i, j| (i as f64 * 0.7 - j as f64).sin());
        let b = SMatrix::<f64, 5, 9>::from_fn(|i, j| (i as f64 + 0.3 * j as f64).cos());
        let d = scaled_product(-2.0, &a, &b) - (a * b) * -2.0;
        assert!(d.amax() < 1e-14, "{}", d.amax());
        // the packed kernels (above PACKED_FROM)
        let a = SMatrix::<f64, 20, 20>::from_fn(|i, j| (i as f64 * 0.7 - j as f64).sin());
        let b = SMatrix::<f64, 20, 40>::from_fn(|i, j| (i as f64 + 0.3 * j as f64).cos());
        let d = scaled_product(-1.0, &a, &b) + a * b;
        assert!(d.amax() < 1e-13, "{}", d.amax());
    }

    #[test]
    fn thin_product_agrees_with_nalgebra() {
        let a = SMatrix::<f64, 20, 3>::from_fn(|i, j| (i as f64 * 0.7 - j as f64).sin());
        let b = SMatrix::<f64, 3, 40>::from_fn(|i, j| (i as f64 + 0.3 * j as f64).cos());
        assert!((thin_product(&a, &b) - a * b).amax() < 1e-14);
    }

    #[test]
    fn tree_pairs_take_each_pair_from_its_side_and_zero_the_branches() {
        // 0 ← 1 ← 2 and 0 ← 3: dofs 2 and 3 are on different branches
        let parents = [None, Some(0), Some(1), Some(0)];
        let own = SMatrix::<f64, 4, 8>::from_fn(|i, c| 1.0 + (10 * i + c) as f64);
        let ancestor = -own;
        let r = tree_pairs(&own, &ancestor, &parents);
        for block in [0, 4] {
            for (i, c) in [(0, 0), (1, 0), (2, 0), (2, 1), (3, 0), (3, 3), (2, 2)] {
                assert_eq!(r[(i, block + c)], own[(i, block + c)]);
            }
            for (c, i) in [(0, 1), (0, 2), (1, 2), (0, 3)] {
                assert_eq!(r[(c, block + i)], ancestor[(c, block + i)]);
            }
            for (i, c) in [(2, 3), (3, 2), (1, 3), (3, 1)] {
                assert_eq!(r[(i, block + c)], 0.0);
            }
        }
    }
}
