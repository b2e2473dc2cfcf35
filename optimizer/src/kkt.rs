//! The KKT matrix of the QP subproblem, assembled into one fixed sparse pattern:
//!
//! ```text
//!   K = [ H + Σ + δ_w I     Aᵀ  ]
//!       [ A                −D   ]
//! ```
//!
//! H (Hessian of the Lagrangian, lower triangle) and A (constraint Jacobian) keep the caller's
//! sparsity; Σ (barrier terms of the bounds) and D > 0 (the eliminated slacks and elastic
//! variables of each row) are diagonal. K is quasi-definite once H + Σ + AᵀD⁻¹A ≻ 0, which is
//! exactly "inertia = (n, m, 0)": the inertia correction raises δ_w until it holds.

use crate::ldlt::{Inertia, Ldlt, SymmetricPattern};
use std::time::{Duration, Instant};

pub struct KktSystem {
    pub n: usize,
    pub m: usize,
    hess_entries: Vec<(usize, usize)>,
    jac_entries: Vec<(usize, usize)>,
    hess_slots: Vec<usize>,
    jac_slots: Vec<usize>,
    diag_slots: Vec<usize>,
    values: Vec<f64>,
    ldlt: Ldlt,
    /// Numeric factorisations performed (inertia-correction retries included).
    pub factorizations: usize,
    /// Time in assembly, factorisation and solves.
    pub time: Duration,
}

impl KktSystem {
    /// `hess_entries` lower triangle (row ≥ col) of H, `jac_entries` (row, col) of A.
    pub fn new(
        n: usize,
        m: usize,
        hess_entries: Vec<(usize, usize)>,
        jac_entries: Vec<(usize, usize)>,
    ) -> Self {
        let dim = n + m;
        let mut entries: Vec<(usize, usize)> = (0..dim).map(|k| (k, k)).collect();
        entries.extend(hess_entries.iter().copied());
        entries.extend(jac_entries.iter().map(|&(i, j)| (n + i, j)));
        let (pattern, slots) = SymmetricPattern::from_entries(dim, &entries);
        let diag_slots = slots[..dim].to_vec();
        let hess_slots = slots[dim..dim + hess_entries.len()].to_vec();
        let jac_slots = slots[dim + hess_entries.len()..].to_vec();
        let values = vec![0.0; pattern.nnz()];
        Self {
            n,
            m,
            hess_entries,
            jac_entries,
            hess_slots,
            jac_slots,
            diag_slots,
            values,
            ldlt: Ldlt::analyse(pattern),
            factorizations: 0,
            time: Duration::ZERO,
        }
    }

    /// Number of Hessian entries the pattern holds (the length of `hess` arguments).
    pub fn hessian_len(&self) -> usize {
        self.hess_entries.len()
    }

    pub fn dim(&self) -> usize {
        self.n + self.m
    }

    /// Writes K's values: H + diag(sigma) + δ_w I in the (1,1) block, A, and −d_rows.
    pub fn assemble(
        &mut self,
        hess: &[f64],
        jac: &[f64],
        sigma: &[f64],
        delta_w: f64,
        d_rows: &[f64],
    ) {
        let t = Instant::now();
        self.values.iter_mut().for_each(|v| *v = 0.0);
        for (k, &s) in self.hess_slots.iter().enumerate() {
            self.values[s] += hess[k];
        }
        for (k, &s) in self.jac_slots.iter().enumerate() {
            self.values[s] += jac[k];
        }
        for j in 0..self.n {
            self.values[self.diag_slots[j]] += sigma[j] + delta_w;
        }
        for i in 0..self.m {
            self.values[self.diag_slots[self.n + i]] -= d_rows[i];
        }
        self.time += t.elapsed();
    }

    /// Factorises the assembled K; returns whether the inertia is (n, m, 0).
    pub fn factorize(&mut self) -> Option<Inertia> {
        self.factorizations += 1;
        let t = Instant::now();
        let inertia = self.ldlt.factorize(&self.values);
        self.time += t.elapsed();
        inertia
    }

    pub fn has_correct_inertia(&self, inertia: Option<Inertia>) -> bool {
        matches!(inertia, Some(i) if i.positive == self.n && i.negative == self.m)
    }

    /// Assembles and factorises K with the smallest δ_w ≥ `delta_min` of the sequence
    /// δ_min, δ_first, 8 δ_first, 64 δ_first, … that gives inertia (n, m, 0) (IPOPT's inertia
    /// correction). `None` when no δ_w ≤ 1e40 works.
    pub fn factorize_convexified(
        &mut self,
        hess: &[f64],
        jac: &[f64],
        sigma: &[f64],
        d_rows: &[f64],
        delta_min: f64,
        delta_first: f64,
    ) -> Option<f64> {
        let mut delta = delta_min;
        loop {
            self.assemble(hess, jac, sigma, delta, d_rows);
            let inertia = self.factorize();
            if std::env::var("KKT_DEBUG").is_ok() {
                eprintln!("δ {delta:e} inertia {inertia:?} values {:?}", self.values);
            }
            if self.has_correct_inertia(inertia) {
                return Some(delta);
            }
            delta = if delta < delta_first {
                delta_first
            } else {
                delta * 8.0
            };
            if delta > 1e40 {
                return None;
            }
        }
    }

    pub fn is_factored(&self) -> bool {
        self.ldlt.is_factored()
    }

    /// Solves K x = b in place, with up to three steps of iterative refinement against the
    /// assembled K: the barrier terms make K badly conditioned near a QP's solution.
    /// `false` (and `rhs` untouched) when the last factorisation failed.
    #[must_use]
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> bool {
        let t = Instant::now();
        let solved = self.refined_solve(rhs);
        self.time += t.elapsed();
        solved
    }

    fn refined_solve(&mut self, rhs: &mut [f64]) -> bool {
        let b = rhs.to_vec();
        if !self.ldlt.solve_in_place(rhs) {
            return false;
        }
        let norm_b = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let mut kx = vec![0.0; b.len()];
        let mut last = f64::INFINITY;
        for _ in 0..3 {
            self.ldlt.pattern().mul_vec(&self.values, rhs, &mut kx);
            let mut r: Vec<f64> = b.iter().zip(&kx).map(|(b, k)| b - k).collect();
            let err = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if err <= 1e-11 * norm_b || err >= 0.5 * last {
                break;
            }
            last = err;
            if !self.ldlt.solve_in_place(&mut r) {
                break;
            }
            rhs.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
        }
        true
    }

    /// out = H x (H symmetric from its lower triangle).
    pub fn hess_mul(&self, hess: &[f64], x: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (k, &(i, j)) in self.hess_entries.iter().enumerate() {
            out[i] += hess[k] * x[j];
            if i != j {
                out[j] += hess[k] * x[i];
            }
        }
    }

    /// out = A x.
    pub fn jac_mul(&self, jac: &[f64], x: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (k, &(i, j)) in self.jac_entries.iter().enumerate() {
            out[i] += jac[k] * x[j];
        }
    }

    /// out = Aᵀ y.
    pub fn jac_t_mul(&self, jac: &[f64], y: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (k, &(i, j)) in self.jac_entries.iter().enumerate() {
            out[j] += jac[k] * y[i];
        }
    }
}
