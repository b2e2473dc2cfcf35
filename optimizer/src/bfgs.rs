//! Damped BFGS (Powell 1978) approximation of the Hessian of the Lagrangian, dense per block.
//!
//! With one block it is the classical dense update. With several disjoint blocks (the
//! structure-preserving variant for block-separable problems, as in multiple-shooting SQP) each
//! block is updated from its own part of the secant pair, so the approximation keeps the
//! problem's sparsity and the KKT matrix stays sparse. Powell's damping keeps every block
//! positive definite even where the Lagrangian is not convex.

pub struct BlockBfgs {
    blocks: Vec<Vec<usize>>,
    /// Row-major dense matrix per block.
    mats: Vec<Vec<f64>>,
    /// Per block: has the first secant pair scaled it yet?
    initialised: Vec<bool>,
    pub skipped: usize,
}

impl BlockBfgs {
    pub fn new(n: usize, blocks: Option<Vec<Vec<usize>>>) -> Self {
        let mut blocks = blocks.unwrap_or_else(|| vec![(0..n).collect()]);
        // Variables in no block get their own 1×1 block.
        let mut seen = vec![false; n];
        for b in &blocks {
            for &j in b {
                assert!(!seen[j], "variable {j} appears in two Hessian blocks");
                seen[j] = true;
            }
        }
        blocks.extend((0..n).filter(|&j| !seen[j]).map(|j| vec![j]));
        let mats = blocks
            .iter()
            .map(|b| {
                let k = b.len();
                let mut a = vec![0.0; k * k];
                for i in 0..k {
                    a[i * k + i] = 1.0;
                }
                a
            })
            .collect();
        Self {
            initialised: vec![false; blocks.len()],
            blocks,
            mats,
            skipped: 0,
        }
    }

    /// Lower-triangle entries (row ≥ col) in the order of [`BlockBfgs::values`].
    pub fn structure(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for b in &self.blocks {
            for (r, &i) in b.iter().enumerate() {
                for &j in &b[..=r] {
                    out.push((i.max(j), i.min(j)));
                }
            }
        }
        out
    }

    pub fn values(&self, out: &mut [f64]) {
        let mut k = 0;
        for (b, a) in self.blocks.iter().zip(&self.mats) {
            let nb = b.len();
            for r in 0..nb {
                for c in 0..=r {
                    out[k] = a[r * nb + c];
                    k += 1;
                }
            }
        }
    }

    /// Update from the step s = x⁺ − x and the gradient change y = ∇L(x⁺) − ∇L(x).
    pub fn update(&mut self, s: &[f64], y: &[f64]) {
        for ((b, a), init) in self
            .blocks
            .iter()
            .zip(self.mats.iter_mut())
            .zip(self.initialised.iter_mut())
        {
            let nb = b.len();
            let sb: Vec<f64> = b.iter().map(|&j| s[j]).collect();
            let yb: Vec<f64> = b.iter().map(|&j| y[j]).collect();
            let ss = dot(&sb, &sb);
            if ss < 1e-300 {
                continue;
            }
            let sy = dot(&sb, &yb);
            if !*init && sy > 0.0 {
                *init = true;
                // Shanno–Phua scaling of the first matrix: B₀ = (yᵀy / sᵀy) I.
                let scale = (dot(&yb, &yb) / sy).clamp(1e-6, 1e6);
                for i in 0..nb {
                    for j in 0..nb {
                        a[i * nb + j] = if i == j { scale } else { 0.0 };
                    }
                }
            }
            let bs: Vec<f64> = (0..nb)
                .map(|i| (0..nb).map(|j| a[i * nb + j] * sb[j]).sum())
                .collect();
            let sbs = dot(&sb, &bs);
            if sbs <= 1e-300 {
                self.skipped += 1;
                continue;
            }
            // Powell's damping: r = θ y + (1 − θ) B s with sᵀr ≥ 0.2 sᵀBs.
            let theta = if sy >= 0.2 * sbs {
                1.0
            } else {
                0.8 * sbs / (sbs - sy)
            };
            let r: Vec<f64> = (0..nb)
                .map(|i| theta * yb[i] + (1.0 - theta) * bs[i])
                .collect();
            let sr = dot(&sb, &r);
            // Nearly orthogonal s and r would blow the block up: skip such pairs.
            if sr <= 1e-8 * ss.sqrt() * dot(&r, &r).sqrt() {
                self.skipped += 1;
                continue;
            }
            let old = a.clone();
            for i in 0..nb {
                for j in 0..nb {
                    a[i * nb + j] += r[i] * r[j] / sr - bs[i] * bs[j] / sbs;
                }
            }
            // Round-off can cost definiteness when sᵀBs is tiny: keep the previous block then.
            if !is_positive_definite(a, nb) {
                a.copy_from_slice(&old);
                self.skipped += 1;
            }
        }
    }
}

/// Unpivoted Cholesky with a relative pivot floor.
fn is_positive_definite(a: &[f64], n: usize) -> bool {
    let mut l = a.to_vec();
    let scale = (0..n).fold(0.0f64, |m, i| m.max(a[i * n + i].abs()));
    for k in 0..n {
        let d = l[k * n + k];
        if d.is_nan() || d <= 1e-14 * scale {
            return false;
        }
        for i in k + 1..n {
            let f = l[i * n + k] / d;
            for j in k + 1..=i {
                l[i * n + j] -= f * l[j * n + k];
            }
        }
    }
    true
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
