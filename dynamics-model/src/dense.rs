//! The dense products of the large models' derivatives: −M⁻¹ ∂RNEA (O(N³)) by matrixmultiply,
//! packed, cache-blocked kernels chosen at run time for the CPU (SSE2, AVX, FMA, AVX-512), and
//! ∂RNEA's thin pair products on a tree ([`tree_pair_products`]) in explicit vector code with
//! an AVX2 + FMA copy, so that a build for the generic x86-64 target still uses the machine's
//! vector units.

#[cfg(target_arch = "x86_64")]
use crate::lanes::F4;
use crate::lanes::{Lanes, F2};
use nalgebra::SMatrix;

/// Below this many multiply-adds, nalgebra's inlined product beats the packing and the buffer
/// matrixmultiply allocates (chains of 10 links: 2.0 against 2.6 µs for `aba_derivatives`).
const PACKED_FROM: usize = 16 * 16 * 16;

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

/// Up to this many multiply-adds, [`minus_product_blocks`] streams M⁻¹'s columns through
/// vector registers, a block of output columns at a time (chain-20, 16 000: 1.65 µs in
/// matrixmultiply with its packing and buffer, 0.94 µs streamed, by a cpu-clock profile;
/// docs/benchmarks.md, 2026-12-22, night); beyond, the packed, cache-blocked kernels.
const STREAMED_UP_TO: usize = 32 * 32 * 64;

/// (−M⁻¹ R₁, −M⁻¹ R₂) for R = [R₁ | R₂] (N × 2N): both blocks of −M⁻¹ ∂RNEA/∂(q, q̇), column
/// by column in vector registers (AVX2 + FMA where the CPU has them) up to
/// [`STREAMED_UP_TO`], by one [`scaled_product`] beyond.
pub fn minus_product_blocks<const N: usize, const N2: usize>(
    minv: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, N, N2>,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    assert_eq!(N2, 2 * N, "two N × N blocks");
    if N * N * N2 <= STREAMED_UP_TO {
        let mut out = (SMatrix::zeros(), SMatrix::zeros());
        #[cfg(target_arch = "x86_64")]
        if crate::avx2_fma() {
            // SAFETY: the CPU has the features the copy is compiled for (checked above).
            unsafe { minus_product_blocks_avx2(minv, r, &mut out) };
            return out;
        }
        minus_product_blocks_with::<F2, N, N2>(minv, r, &mut out);
        return out;
    }
    let d = scaled_product(-1.0, minv, r);
    // column-major: the two blocks are the halves of d's storage
    let (a, b) = d.as_slice().split_at(N * N);
    (SMatrix::from_column_slice(a), SMatrix::from_column_slice(b))
}

/// Output columns per register block of [`minus_product_blocks_with`]: eight accumulators,
/// one load of M⁻¹'s rows and eight broadcasts per eight multiply-adds.
const BLOCK: usize = 8;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn minus_product_blocks_avx2<const N: usize, const N2: usize>(
    minv: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, N, N2>,
    out: &mut (SMatrix<f64, N, N>, SMatrix<f64, N, N>),
) {
    minus_product_blocks_with::<F4, N, N2>(minv, r, out)
}

/// [`minus_product_blocks`] on vectors `V`: each output column −Σ_k M⁻¹[:, k] R[k, c],
/// [`BLOCK`] columns at a time: as many accumulator registers share each load of M⁻¹'s rows,
/// enough independent multiply-adds to hide their latency (with four, chain-20's product was
/// latency-bound at one per cycle). The rows in vectors `V`; the rows beyond the last whole
/// vector and the columns beyond the last block one by one.
#[inline(always)]
fn minus_product_blocks_with<V: Lanes, const N: usize, const N2: usize>(
    minv: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, N, N2>,
    out: &mut (SMatrix<f64, N, N>, SMatrix<f64, N, N>),
) {
    let a = &minv.data.0;
    // column c of the output: of dq for c < N, of dqd beyond (column-major storage)
    let (dq, dqd) = (
        out.0.data.0.as_mut_ptr().cast::<f64>(),
        out.1.data.0.as_mut_ptr().cast::<f64>(),
    );
    // SAFETY: c < 2N: within dq's or dqd's N·N elements.
    let column = |c: usize| unsafe {
        if c < N {
            dq.add(c * N)
        } else {
            dqd.add((c - N) * N)
        }
    };
    let blocks = N2 / BLOCK * BLOCK;
    for c in (0..blocks).step_by(BLOCK) {
        let rc = std::array::from_fn(|j| &r.data.0[c + j]);
        let o = std::array::from_fn(|j| column(c + j));
        // SAFETY: each o[j] is an output column of N elements.
        unsafe { minus_combinations::<V, N, BLOCK>(a, rc, o) };
    }
    for c in blocks..N2 {
        // SAFETY: as above.
        unsafe { minus_combinations::<V, N, 1>(a, [&r.data.0[c]], [column(c)]) };
    }
}

/// Output columns o[j] = −Σ_k a_k s_j[k] for B columns at once: one accumulator per column
/// and row vector `V`, the rows beyond the last whole vector one by one.
///
/// # Safety
/// Each `o[j]` is valid for writing N f64.
#[inline(always)]
unsafe fn minus_combinations<V: Lanes, const N: usize, const B: usize>(
    a: &[[f64; N]; N],
    s: [&[f64; N]; B],
    o: [*mut f64; B],
) {
    let whole = N / V::LANES * V::LANES;
    for i in (0..whole).step_by(V::LANES) {
        let mut acc = [V::splat(0.0); B];
        for (k, ak) in a.iter().enumerate() {
            // SAFETY: i + LANES ≤ N: within the column.
            let x = unsafe { V::load(ak.as_ptr().add(i)) };
            for j in 0..B {
                acc[j] = x.mul_add(V::splat(s[j][k]), acc[j]);
            }
        }
        for j in 0..B {
            // SAFETY: i + LANES ≤ N, and the caller's guarantee.
            unsafe { (V::splat(0.0) - acc[j]).store(o[j].add(i)) };
        }
    }
    for i in whole..N {
        for j in 0..B {
            // SAFETY: i < N, and the caller's guarantee.
            unsafe { *o[j].add(i) = -combination_of_row(a, s[j], i) };
        }
    }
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

/// Which of [`tree_pair_products`]' two products each entry of [∂RNEA/∂q | ∂RNEA/∂q̇] comes
/// from, as masks of all ones or all zeros (for vector selects), for each dof d and row i:
/// `own` where d is i or an ancestor of i, `ancestor` where i is a strict ancestor of d, neither
/// across branches. A `const fn` of the tree, so that generated code evaluates it at compile
/// time (`const SIDES: PairSides<NQ> = PairSides::of(&DOF_PARENTS)`).
pub struct PairSides<const N: usize> {
    own: [[f64; N]; N],
    ancestor: [[f64; N]; N],
}

impl<const N: usize> PairSides<N> {
    /// The masks of the tree whose dof i has the parent dof `parents[i]` (at most 64 dofs).
    pub const fn of(parents: &[Option<usize>; N]) -> Self {
        assert!(N <= 64, "at most 64 dofs");
        // lineage[i]: bit j set where dof j is i or an ancestor of i
        let mut lineage = [0u64; N];
        let mut i = 0;
        while i < N {
            lineage[i] = 1 << i;
            let mut j = parents[i];
            while let Some(a) = j {
                lineage[i] |= 1 << a;
                j = parents[a];
            }
            i += 1;
        }
        let ones = f64::from_bits(u64::MAX);
        let (mut own, mut ancestor) = ([[0.0; N]; N], [[0.0; N]; N]);
        let mut d = 0;
        while d < N {
            let mut i = 0;
            while i < N {
                // (i = d is its own lineage: the own side)
                if lineage[i] >> d & 1 == 1 {
                    own[d][i] = ones;
                } else if lineage[d] >> i & 1 == 1 {
                    ancestor[d][i] = ones;
                }
                i += 1;
            }
            d += 1;
        }
        PairSides { own, ancestor }
    }
}

/// [∂RNEA/∂q | ∂RNEA/∂q̇] (N × 2N) of a tree from the generated joint terms' pair products:
/// with d = c mod N, entry (i, c) is (`own_rows` · `own_columns`)(i, c) on the own side of
/// [`PairSides`], (`ancestor_rows` · `ancestor_columns`)(i, c) on the ancestor side, zero
/// across branches.
///
/// Both products are thin (K ≪ N) and run column by column in vector registers, written with
/// explicit vector operations: the compiler's own vectoriser scalarises them once the
/// constant-length loops unroll (on a 20-link chain the two products and the selection took
/// 3.0 µs that way; docs/benchmarks.md, 2026-12-22). An AVX2 + FMA copy is chosen at run time.
pub fn tree_pair_products<const N: usize, const N2: usize, const KO: usize, const KA: usize>(
    own_rows: &SMatrix<f64, N, KO>,
    own_columns: &SMatrix<f64, KO, N2>,
    ancestor_rows: &SMatrix<f64, N, KA>,
    ancestor_columns: &SMatrix<f64, KA, N2>,
    sides: &PairSides<N>,
) -> SMatrix<f64, N, N2> {
    let factors = Factors {
        own: (own_rows, own_columns),
        ancestor: (ancestor_rows, ancestor_columns),
    };
    #[cfg(target_arch = "x86_64")]
    if crate::avx2_fma() {
        // SAFETY: the CPU has the features the copy is compiled for (checked above).
        return unsafe { tree_pair_products_avx2(&factors, sides) };
    }
    tree_pair_products_with::<F2, N, N2, KO, KA>(&factors, sides)
}

/// The two thin products' factors, (rows, columns) each.
struct Factors<'a, const N: usize, const N2: usize, const KO: usize, const KA: usize> {
    own: (&'a SMatrix<f64, N, KO>, &'a SMatrix<f64, KO, N2>),
    ancestor: (&'a SMatrix<f64, N, KA>, &'a SMatrix<f64, KA, N2>),
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tree_pair_products_avx2<
    const N: usize,
    const N2: usize,
    const KO: usize,
    const KA: usize,
>(
    factors: &Factors<N, N2, KO, KA>,
    sides: &PairSides<N>,
) -> SMatrix<f64, N, N2> {
    tree_pair_products_with::<F4, N, N2, KO, KA>(factors, sides)
}

/// [`tree_pair_products`] on vectors `V`; inlined into each target's copy.
#[inline(always)]
fn tree_pair_products_with<
    V: Lanes,
    const N: usize,
    const N2: usize,
    const KO: usize,
    const KA: usize,
>(
    factors: &Factors<N, N2, KO, KA>,
    sides: &PairSides<N>,
) -> SMatrix<f64, N, N2> {
    assert_eq!(N2, 2 * N, "two N × N blocks");
    let ((or, oc), (ar, ac)) = (factors.own, factors.ancestor);
    let mut out = SMatrix::<f64, N, N2>::zeros();
    for (c, column) in out.data.0.iter_mut().enumerate() {
        let d = c % N;
        *column = picked_combinations::<V, N, KO, KA>(
            (&or.data.0, &oc.data.0[c], &sides.own[d]),
            (&ar.data.0, &ac.data.0[c], &sides.ancestor[d]),
        );
    }
    out
}

/// Row by row, Σ_k s_k a_k (columns a_k of the N × K matrix a) from the first side where its
/// mask is set, else from the second, else zero: one accumulator register per `V` of rows for
/// each side, the K columns streamed through it; the rows beyond the last whole vector one by
/// one.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn picked_combinations<V: Lanes, const N: usize, const K1: usize, const K2: usize>(
    first: (&[[f64; N]; K1], &[f64; K1], &[f64; N]),
    second: (&[[f64; N]; K2], &[f64; K2], &[f64; N]),
) -> [f64; N] {
    let mut out = [0.0f64; N];
    let whole = N / V::LANES * V::LANES;
    for i in (0..whole).step_by(V::LANES) {
        // SAFETY: i + LANES ≤ N, within the columns, the masks and `out`.
        unsafe {
            let one = combination_at::<V, N>(first.0, first.1, i);
            let two = combination_at::<V, N>(second.0, second.1, i);
            let (m1, m2) = (
                V::load(first.2.as_ptr().add(i)),
                V::load(second.2.as_ptr().add(i)),
            );
            V::select(m1, one, V::select(m2, two, V::splat(0.0))).store(out.as_mut_ptr().add(i));
        }
    }
    for (i, o) in out.iter_mut().enumerate().skip(whole) {
        *o = if first.2[i].to_bits() != 0 {
            combination_of_row(first.0, first.1, i)
        } else if second.2[i].to_bits() != 0 {
            combination_of_row(second.0, second.1, i)
        } else {
            0.0
        };
    }
    out
}

/// Rows i … i + LANES of Σ_k s_k a_k (the columns a_k of a matrix with N rows): the columns
/// streamed through one accumulator register.
///
/// # Safety
/// i + LANES ≤ N.
#[inline(always)]
unsafe fn combination_at<V: Lanes, const N: usize>(a: &[[f64; N]], s: &[f64], i: usize) -> V {
    let mut acc = V::splat(0.0);
    for (ak, sk) in a.iter().zip(s) {
        // SAFETY: the caller's guarantee: within the column.
        acc = unsafe { V::load(ak.as_ptr().add(i)) }.mul_add(V::splat(*sk), acc);
    }
    acc
}

/// −A b for a column b, in k order: 0 − A[:, 0] b₀ − A[:, 1] b₁ − …, one multiply and one
/// subtraction per term (never fused), in vectors `V` down the rows, then pairs, then single
/// rows, so that every width gives the same values bit for bit. The small models' unrolled
/// derivatives call it through [`crate::trig::Width::minus_column`] for each column of
/// −M⁻¹ ∂RNEA/∂(q, q̇), on values the straight-line code holds in registers: as scalar
/// statements the two products were a third of the biped's `aba_derivatives`, and as a loop
/// over matrices in memory their vector loads waited on the scalar stores that had just
/// written them (docs/benchmarks.md, 2026-12-22, night).
#[inline(always)]
pub(crate) fn minus_column_with<V: Lanes, const R: usize, const K: usize>(
    a: &[[f64; R]; K],
    b: &[f64; K],
) -> [f64; R] {
    let mut out = [0.0; R];
    let mut i = minus_combination_rows::<V, R, K>(a, b, &mut out, 0);
    i = minus_combination_rows::<F2, R, K>(a, b, &mut out, i);
    for (row, o) in out.iter_mut().enumerate().skip(i) {
        *o = a
            .iter()
            .zip(b)
            .fold(0.0, |acc, (ak, bk)| acc - ak[row] * bk);
    }
    out
}

/// Rows from `start` on of −Σ_k s_k a_k into `out`, whole vectors `V` only; returns the first
/// row left.
#[inline(always)]
fn minus_combination_rows<V: Lanes, const R: usize, const K: usize>(
    a: &[[f64; R]; K],
    s: &[f64; K],
    out: &mut [f64; R],
    start: usize,
) -> usize {
    let mut i = start;
    while i + V::LANES <= R {
        let mut acc = V::splat(0.0);
        for (ak, sk) in a.iter().zip(s) {
            // SAFETY: i + LANES ≤ R: within the column and `out`.
            acc = acc - unsafe { V::load(ak.as_ptr().add(i)) } * V::splat(*sk);
        }
        // SAFETY: as above.
        unsafe { acc.store(out.as_mut_ptr().add(i)) };
        i += V::LANES;
    }
    i
}

/// Row i of Σ_k s_k a_k, one multiply-add at a time (the rows beyond the last whole vector).
#[inline(always)]
fn combination_of_row<const N: usize>(a: &[[f64; N]], s: &[f64], i: usize) -> f64 {
    a.iter().zip(s).fold(0.0, |acc, (ak, sk)| acc + sk * ak[i])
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

    /// Both blocks of −M⁻¹ R against nalgebra: the dispatched copy (AVX2 + FMA here) and the
    /// two-lane one, streamed (N = 5, 6, 7: rows beyond the last vector and 2, 4, 6 columns
    /// beyond the last block of eight; N = 20: neither) and packed (N = 33).
    #[test]
    fn minus_product_blocks_agree_with_nalgebra() {
        fn check<const N: usize, const N2: usize>() {
            let m = SMatrix::<f64, N, N>::from_fn(|i, j| {
                (0.3 * (i + j) as f64).cos() + (i == j) as u8 as f64
            });
            let r = SMatrix::<f64, N, N2>::from_fn(|i, j| (1.7 * i as f64 - 0.4 * j as f64).sin());
            let want = -(m * r);
            let mut two = (SMatrix::zeros(), SMatrix::zeros());
            if N * N * N2 <= STREAMED_UP_TO {
                minus_product_blocks_with::<F2, N, N2>(&m, &r, &mut two);
            } else {
                two = minus_product_blocks(&m, &r);
            }
            for (a, b) in [minus_product_blocks(&m, &r), two] {
                for c in 0..N2 {
                    for i in 0..N {
                        let got = if c < N { a[(i, c)] } else { b[(i, c - N)] };
                        assert!((got - want[(i, c)]).abs() < 1e-13, "N = {N}, ({i}, {c})");
                    }
                }
            }
        }
        check::<5, 10>();
        check::<6, 12>();
        check::<7, 14>();
        check::<20, 40>();
        check::<33, 66>();
    }

    /// −A b by both widths: bit for bit the scalar fold 0 − a₀b₀ − a₁b₁ − … (so the AVX2 copy
    /// of a generated function equals its generic copy), and −A b to rounding. R = 1, 2, 5, 7,
    /// 8 and 9 take every path: whole vectors, a pair, a single row, and combinations.
    #[test]
    fn minus_column_is_the_scalar_fold_in_every_width() {
        fn check<const R: usize, const K: usize>() {
            let a = SMatrix::<f64, R, K>::from_fn(|i, j| {
                (1.3 * i as f64 - 0.7 * j as f64).sin() * 10f64.powi(i as i32 % 3)
            });
            let b = SMatrix::<f64, K, 1>::from_fn(|k, _| (0.4 + k as f64).cos() / 3.0);
            let columns = a.data.0;
            let b = b.data.0[0];
            let fold: [f64; R] =
                std::array::from_fn(|i| (0..K).fold(0.0, |s, k| s - columns[k][i] * b[k]));
            let mut got = vec![minus_column_with::<F2, R, K>(&columns, &b)];
            #[cfg(target_arch = "x86_64")]
            if crate::avx2_fma() {
                #[target_feature(enable = "avx2,fma")]
                unsafe fn four<const R: usize, const K: usize>(
                    a: &[[f64; R]; K],
                    b: &[f64; K],
                ) -> [f64; R] {
                    minus_column_with::<F4, R, K>(a, b)
                }
                // SAFETY: the CPU has AVX2 and FMA (checked above).
                got.push(unsafe { four::<R, K>(&columns, &b) });
            }
            let want = -(a * SMatrix::<f64, K, 1>::from_column_slice(&b));
            for g in got {
                for i in 0..R {
                    assert_eq!(g[i].to_bits(), fold[i].to_bits(), "R = {R}, row {i}");
                    assert!(
                        (g[i] - want[i]).abs() <= 1e-14 * want.amax(),
                        "R = {R}, row {i}"
                    );
                }
            }
        }
        check::<1, 3>();
        check::<2, 2>();
        check::<5, 5>();
        check::<7, 7>();
        check::<8, 8>();
        check::<9, 4>();
    }

    /// Both copies (the dispatched one, AVX2 + FMA here, and the two-lane one) against
    /// nalgebra's products, entry by entry on a branching tree: own side, ancestor side, and
    /// zero across branches. Odd N = 7 and N = 6 exercise a partial last vector and none.
    #[test]
    fn tree_pair_products_pick_each_pair_from_its_side_and_zero_the_branches() {
        fn check<const N: usize, const N2: usize>(parents: [Option<usize>; N]) {
            let or = SMatrix::<f64, N, 4>::from_fn(|i, j| (i as f64 * 0.7 - j as f64).sin());
            let oc = SMatrix::<f64, 4, N2>::from_fn(|i, j| (i as f64 + 0.3 * j as f64).cos());
            let ar = SMatrix::<f64, N, 3>::from_fn(|i, j| (i as f64 * 0.2 + j as f64).cos());
            let ac = SMatrix::<f64, 3, N2>::from_fn(|i, j| (1.0 + i as f64 - 0.1 * j as f64).sin());
            let (own, anc) = (or * oc, ar * ac);
            let ancestor = |a: usize, mut i: usize| {
                while let Some(p) = parents[i] {
                    if p == a {
                        return true;
                    }
                    i = p;
                }
                false
            };
            let sides = PairSides::of(&parents);
            let factors = Factors {
                own: (&or, &oc),
                ancestor: (&ar, &ac),
            };
            let two_lanes = tree_pair_products_with::<F2, N, N2, 4, 3>(&factors, &sides);
            let dispatched = tree_pair_products(&or, &oc, &ar, &ac, &sides);
            for r in [two_lanes, dispatched] {
                for i in 0..N {
                    for c in 0..N2 {
                        let d = c % N;
                        let want = if d == i || ancestor(d, i) {
                            own[(i, c)]
                        } else if ancestor(i, d) {
                            anc[(i, c)]
                        } else {
                            0.0
                        };
                        assert!(
                            (r[(i, c)] - want).abs() < 1e-14,
                            "({i}, {c}): {} against {want}",
                            r[(i, c)]
                        );
                    }
                }
            }
        }
        // 0 ← 1 ← 2 ← 5, 0 ← 3 ← 4, 1 ← 6: dofs on different branches
        check::<7, 14>([None, Some(0), Some(1), Some(0), Some(3), Some(2), Some(1)]);
        check::<6, 12>([None, Some(0), Some(1), Some(2), Some(3), Some(4)]);
    }
}
