//! Relabelling when the legs exchange roles: q' = A q, q̇' = A q̇ and, so that the power τᵀq̇ is
//! unchanged, generalized forces τ' = A⁻ᵀ τ.

/// y = M x for a row-major square M.
pub fn apply(m: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| (0..n).map(|j| m[i * n + j] * x[j]).sum())
        .collect()
}

/// The state x = (q, q̇) relabelled: (A q, A q̇).
pub fn relabel_state(a: &[f64], x: &[f64]) -> Vec<f64> {
    let nq = x.len() / 2;
    let mut out = apply(a, &x[..nq]);
    out.extend(apply(a, &x[nq..]));
    out
}

/// A⁻ᵀ by Gauss–Jordan elimination with partial pivoting (A is a small signed permutation-like
/// matrix; any invertible A works).
pub fn inverse_transpose(a: &[f64], n: usize) -> Vec<f64> {
    let mut m = a.to_vec();
    let mut inv: Vec<f64> = (0..n * n)
        .map(|k| if k / n == k % n { 1.0 } else { 0.0 })
        .collect();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| m[i * n + c].abs().total_cmp(&m[j * n + c].abs()))
            .unwrap();
        for k in 0..n {
            m.swap(c * n + k, p * n + k);
            inv.swap(c * n + k, p * n + k);
        }
        let d = m[c * n + c];
        assert!(d.abs() > 1e-12, "leg-swap matrix is singular");
        for k in 0..n {
            m[c * n + k] /= d;
            inv[c * n + k] /= d;
        }
        for r in 0..n {
            if r != c {
                let f = m[r * n + c];
                for k in 0..n {
                    m[r * n + k] -= f * m[c * n + k];
                    inv[r * n + k] -= f * inv[c * n + k];
                }
            }
        }
    }
    (0..n * n).map(|k| inv[(k % n) * n + k / n]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn swapping_twice_is_the_identity_and_power_is_kept() {
        // DESIGN §2's A for the five-link biped.
        let a = [
            1.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0,
            -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0,
        ];
        let q = [0.1, 0.2, -0.3, 0.4, -0.5];
        let back = apply(&a, &apply(&a, &q));
        for i in 0..5 {
            assert!((back[i] - q[i]).abs() < 1e-15);
        }
        let b = inverse_transpose(&a, 5);
        let (tau, qd) = ([0.0, 2.0, -1.0, 3.0, 0.5], [0.3, -0.2, 0.1, 0.7, -0.4]);
        let p0: f64 = tau.iter().zip(&qd).map(|(a, b)| a * b).sum();
        let p1: f64 = apply(&b, &tau)
            .iter()
            .zip(apply(&a, &qd))
            .map(|(a, b)| a * b)
            .sum();
        assert!((p0 - p1).abs() < 1e-14);
    }
}
