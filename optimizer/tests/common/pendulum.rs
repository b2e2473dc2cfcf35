//! A scalable optimal-control NLP: minimum-effort swing-up of a damped pendulum,
//! θ̈ = u − a sin θ − b θ̇, from rest at θ = 0 to rest at θ = π in T seconds with |u| ≤ u_max,
//! transcribed by the trapezoidal rule on N intervals (n = 3(N + 1) variables, banded Jacobian
//! and Hessian). Hand-written exact sparse derivatives.
use optimizer::{EvalError, EvalResult, Nlp};

pub struct PendulumSwingUp {
    pub intervals: usize,
    pub horizon: f64,
    pub a: f64,
    pub b: f64,
    pub u_max: f64,
}

impl PendulumSwingUp {
    pub fn with_variables(n: usize) -> Self {
        Self {
            intervals: (n / 3).max(2) - 1,
            horizon: 3.0,
            a: 9.81,
            b: 0.1,
            u_max: 8.0,
        }
    }
    fn h(&self) -> f64 {
        self.horizon / self.intervals as f64
    }
    fn node(x: &[f64], k: usize) -> (f64, f64, f64) {
        (x[3 * k], x[3 * k + 1], x[3 * k + 2])
    }
    fn f(&self, th: f64, om: f64, u: f64) -> f64 {
        u - self.a * th.sin() - self.b * om
    }
    /// Trapezoid weight of node k in ∫u² dt.
    fn weight(&self, k: usize) -> f64 {
        if k == 0 || k == self.intervals {
            0.5 * self.h()
        } else {
            self.h()
        }
    }
}

impl Nlp for PendulumSwingUp {
    fn num_variables(&self) -> usize {
        3 * (self.intervals + 1)
    }
    fn num_constraints(&self) -> usize {
        2 * self.intervals + 4
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        for k in 0..=self.intervals {
            l[3 * k] = f64::NEG_INFINITY;
            u[3 * k] = f64::INFINITY;
            l[3 * k + 1] = f64::NEG_INFINITY;
            u[3 * k + 1] = f64::INFINITY;
            l[3 * k + 2] = -self.u_max;
            u[3 * k + 2] = self.u_max;
        }
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.iter_mut().for_each(|v| *v = 0.0);
        u.iter_mut().for_each(|v| *v = 0.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        let n = self.intervals;
        for k in 0..=n {
            let s = k as f64 / n as f64;
            x[3 * k] = std::f64::consts::PI * s;
            x[3 * k + 1] = std::f64::consts::PI / self.horizon;
            x[3 * k + 2] = 0.0;
        }
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok((0..=self.intervals)
            .map(|k| self.weight(k) * x[3 * k + 2].powi(2))
            .sum())
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..=self.intervals {
            g[3 * k + 2] = 2.0 * self.weight(k) * x[3 * k + 2];
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> EvalResult {
        let h = self.h();
        for k in 0..self.intervals {
            let (t0, w0, u0) = Self::node(x, k);
            let (t1, w1, u1) = Self::node(x, k + 1);
            c[2 * k] = t1 - t0 - 0.5 * h * (w0 + w1);
            c[2 * k + 1] = w1 - w0 - 0.5 * h * (self.f(t0, w0, u0) + self.f(t1, w1, u1));
        }
        let (t0, w0, _) = Self::node(x, 0);
        let (tn, wn, _) = Self::node(x, self.intervals);
        let r = 2 * self.intervals;
        c[r] = t0;
        c[r + 1] = w0;
        c[r + 2] = tn - std::f64::consts::PI;
        c[r + 3] = wn;
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::new();
        for k in 0..self.intervals {
            for j in 0..6 {
                s.push((2 * k, 3 * k + j));
                s.push((2 * k + 1, 3 * k + j));
            }
        }
        let r = 2 * self.intervals;
        let last = 3 * self.intervals;
        s.extend([(r, 0), (r + 1, 1), (r + 2, last), (r + 3, last + 1)]);
        s
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> EvalResult {
        let h = self.h();
        let mut p = 0;
        for k in 0..self.intervals {
            for (j, node) in [k, k, k, k + 1, k + 1, k + 1].into_iter().enumerate() {
                let (t, _, _) = Self::node(x, node);
                let sign = if node == k { -1.0 } else { 1.0 };
                let (dth, dom) = match j % 3 {
                    0 => (sign, -0.5 * h * (-self.a * t.cos())),
                    1 => (-0.5 * h, sign - 0.5 * h * (-self.b)),
                    _ => (0.0, -0.5 * h),
                };
                v[p] = dth;
                v[p + 1] = dom;
                p += 2;
            }
        }
        v[p..p + 4].copy_from_slice(&[1.0, 1.0, 1.0, 1.0]);
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        Some(
            (0..=self.intervals)
                .flat_map(|k| [(3 * k, 3 * k), (3 * k + 2, 3 * k + 2)])
                .collect(),
        )
    }
    fn hessian_values(&self, x: &[f64], s: f64, y: &[f64], v: &mut [f64]) -> EvalResult {
        let h = self.h();
        for k in 0..=self.intervals {
            // θ appears in the ω-defects of intervals k−1 and k through −½h·(−a sin θ).
            let mut yw = 0.0;
            if k > 0 {
                yw += y[2 * (k - 1) + 1];
            }
            if k < self.intervals {
                yw += y[2 * k + 1];
            }
            v[2 * k] = yw * (-0.5 * h) * (self.a * x[3 * k].sin());
            v[2 * k + 1] = s * 2.0 * self.weight(k);
        }
        Ok(())
    }
    fn hessian_blocks(&self) -> Option<Vec<Vec<usize>>> {
        Some(
            (0..=self.intervals)
                .map(|k| vec![3 * k, 3 * k + 1, 3 * k + 2])
                .collect(),
        )
    }
}
