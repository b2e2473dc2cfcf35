//! Finite-difference test of user derivatives, as IPOPT's `derivative_test = second-order`.
//!
//! Central differences of f and c column by column check the gradient and the Jacobian
//! (including entries missing from the declared structure); central differences of
//! ∇L = ∇f + Jᵀy for fixed pseudo-random y check the Hessian of the Lagrangian — built from
//! the user's own first derivatives, so fix those first when both kinds are reported.

use crate::nlp::{check_finite, EvalError, Nlp};
use std::fmt;

#[derive(Debug, Clone, Copy)]
pub struct DerivativeCheckOptions {
    /// Relative perturbation: hⱼ = perturbation · max(1, |xⱼ|).
    pub perturbation: f64,
    /// An entry is wrong when |user − fd| / max(1, |fd|) exceeds this.
    pub tolerance: f64,
    /// Also check the Hessian of the Lagrangian (when the problem offers one).
    pub second_order: bool,
}

impl Default for DerivativeCheckOptions {
    fn default() -> Self {
        Self {
            perturbation: 1e-6,
            tolerance: 1e-4,
            second_order: true,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Gradient,
    Jacobian,
    Hessian,
}

#[derive(Debug, Clone)]
pub struct WrongEntry {
    pub quantity: Quantity,
    pub row: usize,
    pub col: usize,
    /// e.g. `∂c[3]/∂x[2]` with the problem's variable and constraint names.
    pub name: String,
    pub user: f64,
    pub finite_difference: f64,
    pub error: f64,
    /// false: the entry is non-zero but absent from the declared sparsity structure.
    pub in_structure: bool,
}

#[derive(Debug, Clone, Default)]
pub struct DerivativeReport {
    pub entries_checked: usize,
    pub max_error: f64,
    pub wrong: Vec<WrongEntry>,
}

impl DerivativeReport {
    pub fn passed(&self) -> bool {
        self.wrong.is_empty()
    }
}

impl fmt::Display for DerivativeReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for w in &self.wrong {
            writeln!(
                f,
                "* {:<32} user {:+.8e}  ~ finite difference {:+.8e}  [{:.2e}]{}",
                w.name,
                w.user,
                w.finite_difference,
                w.error,
                if w.in_structure {
                    ""
                } else {
                    "  (not in the declared structure)"
                }
            )?;
        }
        write!(
            f,
            "Derivative checker: {} entries checked, {} wrong, largest error {:.2e}",
            self.entries_checked,
            self.wrong.len(),
            self.max_error
        )
    }
}

/// Checks gradient, Jacobian and (optionally) Hessian of `nlp` at `x`.
pub fn check_derivatives<P: Nlp + ?Sized>(
    nlp: &P,
    x: &[f64],
    opts: &DerivativeCheckOptions,
) -> Result<DerivativeReport, EvalError> {
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let jac_structure = nlp.jacobian_structure();
    let mut report = DerivativeReport::default();

    let mut grad = vec![0.0; n];
    nlp.gradient(x, &mut grad)?;
    check_finite("gradient", &grad)?;
    let mut jac_vals = vec![0.0; jac_structure.len()];
    nlp.jacobian_values(x, &mut jac_vals)?;
    check_finite("jacobian", &jac_vals)?;
    // Dense columns of the user's Jacobian, and which entries the structure declares.
    let mut jac_cols = vec![vec![0.0; m]; n];
    let mut declared = vec![vec![false; m]; n];
    for (k, &(i, j)) in jac_structure.iter().enumerate() {
        jac_cols[j][i] += jac_vals[k];
        declared[j][i] = true;
    }

    let y: Vec<f64> = (0..m)
        .map(|i| ((i as f64 + 1.0) * 0.7548776662).fract() * 2.0 - 1.0)
        .collect();
    let hessian = if opts.second_order {
        nlp.hessian_structure()
    } else {
        None
    };
    let mut hess_dense = vec![vec![0.0; n]; n];
    let mut hess_declared = vec![vec![false; n]; n];
    if let Some(structure) = &hessian {
        let mut vals = vec![0.0; structure.len()];
        nlp.hessian_values(x, 1.0, &y, &mut vals)?;
        check_finite("hessian", &vals)?;
        for (k, &(i, j)) in structure.iter().enumerate() {
            hess_dense[i][j] += vals[k];
            if i != j {
                hess_dense[j][i] += vals[k];
            }
            hess_declared[i][j] = true;
            hess_declared[j][i] = true;
        }
    }

    let mut xp = x.to_vec();
    let (mut cp, mut cm) = (vec![0.0; m], vec![0.0; m]);
    let (mut gp, mut gm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = opts.perturbation * x[j].abs().max(1.0);
        xp[j] = x[j] + h;
        let fp = nlp.objective(&xp)?;
        nlp.constraints(&xp, &mut cp)?;
        if hessian.is_some() {
            lagrangian_gradient(nlp, &xp, &y, &mut gp)?;
        }
        xp[j] = x[j] - h;
        let fm = nlp.objective(&xp)?;
        nlp.constraints(&xp, &mut cm)?;
        if hessian.is_some() {
            lagrangian_gradient(nlp, &xp, &y, &mut gm)?;
        }
        xp[j] = x[j];

        let fd = (fp - fm) / (2.0 * h);
        let var = nlp.variable_name(j);
        report.compare(
            Quantity::Gradient,
            0,
            j,
            format!("∂f/∂{var}"),
            grad[j],
            fd,
            true,
            opts.tolerance,
        );
        for i in 0..m {
            let fd = (cp[i] - cm[i]) / (2.0 * h);
            if !declared[j][i] && fd == 0.0 {
                continue;
            }
            let name = format!("∂{}/∂{var}", nlp.constraint_name(i));
            report.compare(
                Quantity::Jacobian,
                i,
                j,
                name,
                jac_cols[j][i],
                fd,
                declared[j][i],
                opts.tolerance,
            );
        }
        if hessian.is_some() {
            for i in 0..n {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                if !hess_declared[i][j] && fd.abs() < opts.tolerance {
                    continue;
                }
                let name = format!("∂²L/∂{}∂{var}", nlp.variable_name(i));
                report.compare(
                    Quantity::Hessian,
                    i,
                    j,
                    name,
                    hess_dense[i][j],
                    fd,
                    hess_declared[i][j],
                    opts.tolerance,
                );
            }
        }
    }
    Ok(report)
}

/// ∇f + Jᵀy at x.
fn lagrangian_gradient<P: Nlp + ?Sized>(
    nlp: &P,
    x: &[f64],
    y: &[f64],
    out: &mut [f64],
) -> Result<(), EvalError> {
    nlp.gradient(x, out)?;
    let structure = nlp.jacobian_structure();
    let mut vals = vec![0.0; structure.len()];
    nlp.jacobian_values(x, &mut vals)?;
    for (k, &(i, j)) in structure.iter().enumerate() {
        out[j] += vals[k] * y[i];
    }
    Ok(())
}

impl DerivativeReport {
    #[allow(clippy::too_many_arguments)]
    fn compare(
        &mut self,
        quantity: Quantity,
        row: usize,
        col: usize,
        name: String,
        user: f64,
        fd: f64,
        in_structure: bool,
        tol: f64,
    ) {
        self.entries_checked += 1;
        let error = (user - fd).abs() / fd.abs().max(1.0);
        self.max_error = self.max_error.max(error);
        if error > tol || (!in_structure && fd.abs() > tol) {
            self.wrong.push(WrongEntry {
                quantity,
                row,
                col,
                name,
                user,
                finite_difference: fd,
                error,
                in_structure,
            });
        }
    }
}
