//! The dense products of the large models' derivatives (−M⁻¹ ∂RNEA, O(N³)), by matrixmultiply:
//! packed, cache-blocked kernels chosen at run time for the CPU (SSE2, AVX, FMA, AVX-512), so
//! that a build for the generic x86-64 target still uses the machine's vector units.

use nalgebra::SMatrix;

/// Below this many multiply-adds, nalgebra's inlined product beats the packing and the buffer
/// matrixmultiply allocates (chains of 10 links: 2.0 against 2.6 µs for `aba_derivatives`).
const PACKED_FROM: usize = 16 * 16 * 16;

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
}
