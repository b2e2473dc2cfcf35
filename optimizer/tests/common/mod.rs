//! Test problems written once on hyper-dual numbers; gradients, Jacobians and Hessians are exact.
#![allow(dead_code)]
pub mod hs;
pub mod hs_extended;
pub mod hyperdual;
pub mod pendulum;
pub mod swing_up;

use hyperdual::{seed, Hd};
use optimizer::{EvalError, EvalResult, Nlp};

/// The declaration methods of an `Nlp` wrapper (sizes, bounds, start), forwarded to
/// `self.inner`: the wrappers of the tests differ only in their evaluations.
#[macro_export]
macro_rules! forward_declaration {
    () => {
        fn num_variables(&self) -> usize {
            self.inner.num_variables()
        }
        fn num_constraints(&self) -> usize {
            self.inner.num_constraints()
        }
        fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            self.inner.variable_bounds(l, u)
        }
        fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
            self.inner.constraint_bounds(l, u)
        }
        fn initial_point(&self, x: &mut [f64]) {
            self.inner.initial_point(x)
        }
    };
}

pub type Func = fn(&[Hd]) -> Hd;
pub type Cons = fn(&[Hd]) -> Vec<Hd>;

/// A small dense NLP: the first `eq` constraints are c(x) = 0, the others c(x) ≥ 0.
#[derive(Clone)]
pub struct Dense {
    pub name: &'static str,
    pub x0: Vec<f64>,
    pub xl: Vec<f64>,
    pub xu: Vec<f64>,
    pub f: Func,
    pub c: Cons,
    pub eq: usize,
    pub m: usize,
    /// Published optimal objective (Hock & Schittkowski 1981).
    pub fstar: f64,
    /// Relative tolerance on f − f* (1e-6 unless the optimum is degenerate).
    pub ftol: f64,
}

const INF: f64 = f64::INFINITY;

pub fn problem(name: &'static str, x0: &[f64], fstar: f64, f: Func) -> Dense {
    Dense {
        name,
        x0: x0.to_vec(),
        xl: vec![-INF; x0.len()],
        xu: vec![INF; x0.len()],
        f,
        c: |_| vec![],
        eq: 0,
        m: 0,
        fstar,
        ftol: 1e-6,
    }
}

impl Dense {
    pub fn cons(mut self, eq: usize, c: Cons) -> Self {
        self.m = c(&seed(&self.x0, None, None)).len();
        self.eq = eq;
        self.c = c;
        self
    }
    pub fn lower(mut self, lo: &[f64]) -> Self {
        self.xl = lo.to_vec();
        self
    }
    pub fn upper(mut self, hi: &[f64]) -> Self {
        self.xu = hi.to_vec();
        self
    }
    pub fn ftol(mut self, tol: f64) -> Self {
        self.ftol = tol;
        self
    }
    pub fn bounds(self, lo: &[f64], hi: &[f64]) -> Self {
        self.lower(lo).upper(hi)
    }
    fn n(&self) -> usize {
        self.x0.len()
    }
}

impl Nlp for Dense {
    fn num_variables(&self) -> usize {
        self.n()
    }
    fn num_constraints(&self) -> usize {
        self.m
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.xl);
        upper.copy_from_slice(&self.xu);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for i in 0..self.m {
            lower[i] = 0.0;
            upper[i] = if i < self.eq { 0.0 } else { INF };
        }
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        Ok((self.f)(&seed(x, None, None)).v)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> EvalResult {
        for (j, gj) in g.iter_mut().enumerate() {
            *gj = (self.f)(&seed(x, Some(j), None)).a;
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> EvalResult {
        for (ci, v) in c.iter_mut().zip((self.c)(&seed(x, None, None))) {
            *ci = v.v;
        }
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        (0..self.m)
            .flat_map(|i| (0..self.n()).map(move |j| (i, j)))
            .collect()
    }
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) -> EvalResult {
        let n = self.n();
        for j in 0..n {
            for (i, v) in (self.c)(&seed(x, Some(j), None)).iter().enumerate() {
                values[i * n + j] = v.a;
            }
        }
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        Some(
            (0..self.n())
                .flat_map(|j| (0..=j).map(move |k| (j, k)))
                .collect(),
        )
    }
    fn hessian_values(&self, x: &[f64], sigma: f64, y: &[f64], values: &mut [f64]) -> EvalResult {
        let mut k = 0;
        for j in 0..self.n() {
            for l in 0..=j {
                let s = seed(x, Some(j), Some(l));
                let mut h = sigma * (self.f)(&s).ab;
                for (yi, ci) in y.iter().zip((self.c)(&s)) {
                    h += yi * ci.ab;
                }
                values[k] = h;
                k += 1;
            }
        }
        Ok(())
    }
}
