//! Variables with x_L = x_U are parameters, not unknowns (IPOPT's `fixed_variable_treatment =
//! make_parameter`): the solvers see the NLP without them. A fixed variable left in would have
//! an empty interior for the barrier and a zero-width box in every QP, which froze the SQP
//! ("‖Δx‖ = 0") and made restoration report infeasibility at iteration 0.

use crate::nlp::{EvalError, EvalResult, Nlp};

/// The NLP over its free variables, the fixed ones held at their value.
pub(crate) struct WithoutFixed<'a, P: ?Sized> {
    nlp: &'a P,
    /// Full-length point with the fixed values in place.
    template: Vec<f64>,
    /// Full index of each free variable.
    free: Vec<usize>,
    /// Reduced index of each full variable (`None` when fixed).
    reduced: Vec<Option<usize>>,
    /// Kept entries of the full Jacobian pattern, and their (row, reduced column).
    jac_keep: Vec<usize>,
    jac_structure: Vec<(usize, usize)>,
    jac_len: usize,
    hess_keep: Vec<usize>,
    hess_structure: Option<Vec<(usize, usize)>>,
    hess_len: usize,
}

impl<'a, P: Nlp + ?Sized> WithoutFixed<'a, P> {
    /// `None` when no variable is fixed (solve the NLP as it is).
    pub(crate) fn of(nlp: &'a P) -> Option<WithoutFixed<'a, P>> {
        let n = nlp.num_variables();
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        nlp.variable_bounds(&mut xl, &mut xu);
        if !(0..n).any(|j| xl[j] == xu[j]) {
            return None;
        }
        // an index outside the problem is reported by the solver's own check, unreduced
        let m = nlp.num_constraints();
        let full_jac = nlp.jacobian_structure();
        let full_hess = nlp.hessian_structure();
        let outside = full_jac.iter().any(|&(i, j)| i >= m || j >= n)
            || full_hess
                .as_ref()
                .is_some_and(|h| h.iter().any(|&(i, j)| i >= n || j >= n))
            || nlp
                .hessian_blocks()
                .is_some_and(|b| b.iter().flatten().any(|&j| j >= n));
        if outside {
            return None;
        }
        let mut template = vec![0.0; n];
        nlp.initial_point(&mut template);
        let mut reduced = vec![None; n];
        let mut free = Vec::new();
        for j in 0..n {
            if xl[j] == xu[j] {
                template[j] = xl[j];
            } else {
                reduced[j] = Some(free.len());
                free.push(j);
            }
        }
        let (jac_keep, jac_structure): (Vec<usize>, Vec<(usize, usize)>) = full_jac
            .iter()
            .enumerate()
            .filter_map(|(k, &(i, j))| reduced[j].map(|r| (k, (i, r))))
            .unzip();
        let hess_len = full_hess.as_ref().map_or(0, Vec::len);
        let (hess_keep, hess_structure) = match full_hess {
            None => (Vec::new(), None),
            Some(h) => {
                let (keep, s): (Vec<usize>, Vec<(usize, usize)>) = h
                    .iter()
                    .enumerate()
                    .filter_map(|(k, &(i, j))| match (reduced[i], reduced[j]) {
                        (Some(a), Some(b)) => Some((k, (a, b))),
                        _ => None,
                    })
                    .unzip();
                (keep, Some(s))
            }
        };
        Some(WithoutFixed {
            nlp,
            template,
            free,
            reduced,
            jac_keep,
            jac_structure,
            jac_len: full_jac.len(),
            hess_keep,
            hess_structure,
            hess_len,
        })
    }

    pub(crate) fn free(&self) -> &[usize] {
        &self.free
    }

    /// Whether full variable `j` is held fixed.
    pub(crate) fn is_fixed(&self, j: usize) -> bool {
        self.reduced[j].is_none()
    }

    /// The full point of a reduced one.
    pub(crate) fn expand(&self, x: &[f64]) -> Vec<f64> {
        let mut full = self.template.clone();
        for (r, &j) in self.free.iter().enumerate() {
            full[j] = x[r];
        }
        full
    }
}

impl<P: Nlp + ?Sized> Nlp for WithoutFixed<'_, P> {
    fn num_variables(&self) -> usize {
        self.free.len()
    }
    fn num_constraints(&self) -> usize {
        self.nlp.num_constraints()
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let n = self.template.len();
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        self.nlp.variable_bounds(&mut xl, &mut xu);
        for (r, &j) in self.free.iter().enumerate() {
            lower[r] = xl[j];
            upper[r] = xu[j];
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.nlp.constraint_bounds(lower, upper)
    }
    fn initial_point(&self, x: &mut [f64]) {
        for (r, &j) in self.free.iter().enumerate() {
            x[r] = self.template[j];
        }
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        self.nlp.objective(&self.expand(x))
    }
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> EvalResult {
        let mut g = vec![0.0; self.template.len()];
        self.nlp.gradient(&self.expand(x), &mut g)?;
        for (r, &j) in self.free.iter().enumerate() {
            grad[r] = g[j];
        }
        Ok(())
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> EvalResult {
        self.nlp.constraints(&self.expand(x), c)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jac_structure.clone()
    }
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) -> EvalResult {
        let mut full = vec![0.0; self.jac_len];
        self.nlp.jacobian_values(&self.expand(x), &mut full)?;
        for (v, &k) in values.iter_mut().zip(&self.jac_keep) {
            *v = full[k];
        }
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.hess_structure.clone()
    }
    fn hessian_values(
        &self,
        x: &[f64],
        obj_factor: f64,
        y: &[f64],
        values: &mut [f64],
    ) -> EvalResult {
        let mut full = vec![0.0; self.hess_len];
        self.nlp
            .hessian_values(&self.expand(x), obj_factor, y, &mut full)?;
        for (v, &k) in values.iter_mut().zip(&self.hess_keep) {
            *v = full[k];
        }
        Ok(())
    }
    fn hessian_blocks(&self) -> Option<Vec<Vec<usize>>> {
        self.nlp.hessian_blocks().map(|blocks| {
            blocks
                .into_iter()
                .map(|b| {
                    b.into_iter()
                        .filter_map(|j| self.reduced[j])
                        .collect::<Vec<_>>()
                })
                .filter(|b| !b.is_empty())
                .collect()
        })
    }
    fn variable_name(&self, j: usize) -> String {
        self.nlp.variable_name(self.free[j])
    }
    fn constraint_name(&self, i: usize) -> String {
        self.nlp.constraint_name(i)
    }
}
