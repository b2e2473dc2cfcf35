//! The NLP as the solver sees it: gradient-based scaling (IPOPT's `nlp_scaling_method =
//! gradient-based`) and timed, finiteness-checked evaluations.
//!
//! At the starting point the objective is scaled so that ‖s_f ∇f‖∞ ≤ 100 and each constraint
//! row so that ‖sᵢ ∇cᵢ‖∞ ≤ 100 (scales never exceed 1, so well-scaled problems are untouched).

use crate::nlp::{check_finite, EvalError, EvalResult, Nlp};
use std::time::{Duration, Instant};

const GRADIENT_TARGET: f64 = 100.0;
const MIN_SCALE: f64 = 1e-8;

pub struct Scaled<'a, P: Nlp + ?Sized> {
    pub nlp: &'a P,
    pub n: usize,
    pub m: usize,
    pub obj_scale: f64,
    pub row_scale: Vec<f64>,
    pub jac_rows: Vec<usize>,
    /// Time spent inside user callbacks.
    pub eval_time: Duration,
    pub evaluations: usize,
    /// The KKT systems hold the problem's own Hessian pattern (not the BFGS blocks').
    pub exact_hessian: bool,
}

impl<'a, P: Nlp + ?Sized> Scaled<'a, P> {
    pub fn new(nlp: &'a P, jac_rows: Vec<usize>) -> Self {
        let (n, m) = (nlp.num_variables(), nlp.num_constraints());
        Self {
            nlp,
            n,
            m,
            obj_scale: 1.0,
            row_scale: vec![1.0; m],
            jac_rows,
            eval_time: Duration::ZERO,
            evaluations: 0,
            exact_hessian: false,
        }
    }

    /// Chooses the scales from the derivatives at x (unscaled evaluation).
    pub fn choose_scales(&mut self, x: &[f64], enabled: bool) -> EvalResult {
        if !enabled {
            return Ok(());
        }
        let mut g = vec![0.0; self.n];
        let mut jac = vec![0.0; self.jac_rows.len()];
        self.timed(|p| p.gradient(x, &mut g))?;
        check_finite("gradient", &g)?;
        self.timed(|p| p.jacobian_values(x, &mut jac))?;
        check_finite("jacobian", &jac)?;
        let gmax = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        self.obj_scale = (GRADIENT_TARGET / gmax.max(1e-300)).clamp(MIN_SCALE, 1.0);
        let mut rmax = vec![0.0f64; self.m];
        for (k, &i) in self.jac_rows.iter().enumerate() {
            rmax[i] = rmax[i].max(jac[k].abs());
        }
        for i in 0..self.m {
            self.row_scale[i] = (GRADIENT_TARGET / rmax[i].max(1e-300)).clamp(MIN_SCALE, 1.0);
        }
        Ok(())
    }

    fn timed<T>(&mut self, f: impl FnOnce(&P) -> Result<T, EvalError>) -> Result<T, EvalError> {
        let t = Instant::now();
        let r = f(self.nlp);
        self.eval_time += t.elapsed();
        self.evaluations += 1;
        r
    }

    pub fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        let f = self.timed(|p| p.objective(x))?;
        if !f.is_finite() {
            return Err(EvalError(format!("objective = {f}")));
        }
        Ok(self.obj_scale * f)
    }

    pub fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult {
        self.timed(|p| p.gradient(x, g))?;
        check_finite("gradient", g)?;
        g.iter_mut().for_each(|v| *v *= self.obj_scale);
        Ok(())
    }

    pub fn constraints(&mut self, x: &[f64], c: &mut [f64]) -> EvalResult {
        self.timed(|p| p.constraints(x, c))?;
        check_finite("constraints", c)?;
        c.iter_mut().zip(&self.row_scale).for_each(|(v, s)| *v *= s);
        Ok(())
    }

    pub fn jacobian(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult {
        self.timed(|p| p.jacobian_values(x, values))?;
        check_finite("jacobian", values)?;
        for (v, &i) in values.iter_mut().zip(&self.jac_rows) {
            *v *= self.row_scale[i];
        }
        Ok(())
    }

    /// Hessian of the scaled Lagrangian s_f f + Σ yᵢ sᵢ cᵢ for scaled multipliers y.
    pub fn hessian(&mut self, x: &[f64], y_scaled: &[f64], values: &mut [f64]) -> EvalResult {
        self.hessian_with(x, 1.0, y_scaled, values)
    }

    /// As [`Scaled::hessian`] with the objective weighted by `obj_factor` (0: constraints only).
    pub fn hessian_with(
        &mut self,
        x: &[f64],
        obj_factor: f64,
        y_scaled: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        let y: Vec<f64> = y_scaled
            .iter()
            .zip(&self.row_scale)
            .map(|(y, s)| y * s)
            .collect();
        let sf = obj_factor * self.obj_scale;
        self.timed(|p| p.hessian_values(x, sf, &y, values))?;
        check_finite("hessian", values)
    }

    /// Scaled bounds of the constraint rows.
    pub fn scaled_row_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        for i in 0..self.m {
            lo[i] *= self.row_scale[i];
            hi[i] *= self.row_scale[i];
        }
    }
}
