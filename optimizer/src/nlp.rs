//! The nonlinear program a user hands to the solver:
//!
//! ```text
//!   minimise f(x)   subject to   x_L ≤ x ≤ x_U,   c_L ≤ c(x) ≤ c_U
//! ```
//!
//! Rows with c_L = c_U are equalities; infinite bounds are written as ±∞. The constraint Jacobian
//! and the Hessian of the Lagrangian L = σ f + yᵀ c (IPOPT's convention) are sparse with a
//! pattern declared once; values come per evaluation in the same order.

/// A callback failed or could not be evaluated at this point (for instance outside the domain of
/// a logarithm). The solver cuts its step back; at the starting point it stops with
/// [`crate::Status::EvaluationError`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("evaluation failed: {0}")]
pub struct EvalError(pub String);

pub type EvalResult = Result<(), EvalError>;

pub trait Nlp {
    /// Number of variables n.
    fn num_variables(&self) -> usize;
    /// Number of constraint rows m.
    fn num_constraints(&self) -> usize;
    /// x_L, x_U (length n) — may be ±∞.
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// c_L, c_U (length m) — equal for equalities, ±∞ for one-sided rows.
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// The starting point (projected into the bounds by the solver if outside).
    fn initial_point(&self, x: &mut [f64]);

    fn objective(&self, x: &[f64]) -> Result<f64, EvalError>;
    fn gradient(&self, x: &[f64], grad: &mut [f64]) -> EvalResult;
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> EvalResult;

    /// The Jacobian's structural non-zeros as (row, column); duplicates are summed.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// Values in the order of [`Nlp::jacobian_structure`].
    fn jacobian_values(&self, x: &[f64], values: &mut [f64]) -> EvalResult;

    /// Structure of ∇²L (lower triangle, row ≥ column), or `None` to let the solver use a
    /// quasi-Newton approximation.
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        None
    }
    /// σ ∇²f + Σ yᵢ ∇²cᵢ in the order of [`Nlp::hessian_structure`].
    fn hessian_values(
        &self,
        _x: &[f64],
        _obj_factor: f64,
        _y: &[f64],
        _values: &mut [f64],
    ) -> EvalResult {
        Err(EvalError("no exact Hessian".into()))
    }

    /// Disjoint groups of variables for the structure-preserving (block-diagonal) quasi-Newton
    /// update, e.g. one block per collocation node. `None`: one dense block.
    fn hessian_blocks(&self) -> Option<Vec<Vec<usize>>> {
        None
    }

    /// Optional name of variable `j` for the derivative checker and error messages.
    fn variable_name(&self, j: usize) -> String {
        format!("x[{j}]")
    }
    /// Optional name of constraint row `i`.
    fn constraint_name(&self, i: usize) -> String {
        format!("c[{i}]")
    }
}

/// Fails unless every entry is finite; callbacks that return NaN or ∞ are treated like errors.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> EvalResult {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(EvalError(format!("{what}[{k}] = {}", values[k]))),
    }
}
