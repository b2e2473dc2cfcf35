//! Feasibility restoration: when the SQP's linearised constraints are inconsistent however large
//! the elastic penalty, the objective is set aside and the ℓ1 constraint violation
//! v(x) = Σ dist(cᵢ(x), [c_L, c_U]) is reduced alone by proximal-linear steps
//!
//!   min_d  Σ dist(c + A d, [c_L, c_U]) + ½ ρ ‖d‖²   s.t. bounds on x + d,
//!
//! (the elastic QP with g = 0, ν = 1, δ ≥ ρ), ρ acting as an adaptive trust region; from the
//! second iteration on, H = Σ yᵢ ∇²cᵢ with the previous restoration QP's multipliers (|yᵢ| ≤ 1,
//! the ℓ1 problem's own Lagrangian), made positive definite: a Newton-type step for a violation
//! that is curved — a first-order method crawls there.
//! The multipliers the elastic phase left (|y| ≈ ν, hence a Hessian and a regularisation
//! of the same size and vanishing steps) are discarded on return. This is the role of IPOPT's
//! restoration phase and of SNOPT's feasibility phase. A stationary point of v with v > 0 is
//! the local infeasibility the caller reports.

use crate::kkt::KktSystem;
use crate::nlp::{EvalError, Nlp};
use crate::qp_interior_point::{self, violation, Qp};
use crate::scaling::Scaled;
use crate::solver::{step_box, IterationInfo, SolverOptions};
use std::time::{Duration, Instant};

pub(crate) enum Outcome {
    /// The violation fell by the requested factor (or below the primal tolerance).
    Restored,
    /// No first-order decrease of v is left: a local minimiser of the infeasibility.
    Infeasible(String),
    IterationLimit,
    /// The observer asked to stop.
    Stopped,
    Failed(EvalError),
}

pub(crate) struct Restoration {
    pub outcome: Outcome,
    pub iterations: usize,
    pub qp_iterations: usize,
    pub qp_time: Duration,
}

/// Bounds of one restoration run.
pub(crate) struct Target<'a> {
    /// Stop once v ≤ factor · v(entry).
    pub factor: f64,
    pub max_iter: usize,
    /// Number shown in the log for the first restoration iteration.
    pub first_iter: usize,
    /// The solve's observer, called at every restoration iteration too (objective NaN); false
    /// stops the restoration.
    pub observer: &'a mut dyn FnMut(&IterationInfo) -> bool,
}

/// Runs restoration from `x`, updating `x`, `c` and `jac` (scaled) in place.
#[allow(clippy::too_many_arguments)]
pub(crate) fn restore<P: Nlp + ?Sized>(
    sp: &mut Scaled<P>,
    kkt: &mut KktSystem,
    x: &mut Vec<f64>,
    c: &mut Vec<f64>,
    jac: &mut Vec<f64>,
    bounds: (&[f64], &[f64], &[f64], &[f64]),
    opts: &SolverOptions,
    target: Target<'_>,
) -> Restoration {
    let (xl, xu, cl, cu) = bounds;
    let (n, m) = (x.len(), c.len());
    let mut hess = vec![0.0; kkt.hessian_len()];
    // The constraints' curvature only where the KKT system holds the problem's own Hessian
    // pattern: in quasi-Newton mode it is laid out for the BFGS blocks, and the exact values
    // would land on the wrong entries.
    let exact = sp.exact_hessian;
    let mut y_prev: Option<Vec<f64>> = None;
    let zero_g = vec![0.0; n];
    let (v_entry, _) = violation(c, cl, cu);
    let mut rho: f64 = 1.0;
    let mut stats = Restoration {
        outcome: Outcome::IterationLimit,
        iterations: 0,
        qp_iterations: 0,
        qp_time: Duration::ZERO,
    };
    let mut c_trial = vec![0.0; m];
    while stats.iterations < target.max_iter {
        let (v, v_max) = violation(c, cl, cu);
        let (dl, du, _) = step_box(x, xl, xu, f64::INFINITY);
        let mut delta_min = rho;
        if let Some(y) = y_prev.as_ref().filter(|_| exact) {
            // The constraints' curvature, convexified on the whole space (H + δI ≻ 0).
            if sp.hessian_with(x, 0.0, y, &mut hess).is_ok() {
                let sigma = vec![0.0; n];
                let free = vec![1e20; m];
                match kkt.factorize_convexified(&hess, jac, &sigma, &free, rho, rho.max(1e-4)) {
                    // Curvature that needs a shift far above the proximal term is mostly
                    // negative: H + δI is then a uniform regularisation of size δ, and the steps
                    // shrink to pred/δ (hs116: δ = 3.3 against ρ = 1e-8, steps of 3e-4 and a
                    // violation falling 1e-5 a step for 1000 iterations). The proximal-linear
                    // step, its region ρ adapted by the line search, goes on instead.
                    Some(d) if d > 1e2 * rho.max(1e-4) => hess.iter_mut().for_each(|v| *v = 0.0),
                    Some(d) => delta_min = d,
                    None => hess.iter_mut().for_each(|v| *v = 0.0),
                }
            } else {
                hess.iter_mut().for_each(|v| *v = 0.0);
            }
        }
        let qp = Qp {
            hess: &hess,
            jac,
            g: &zero_g,
            c,
            d_lower: &dl,
            d_upper: &du,
            c_lower: cl,
            c_upper: cu,
            nu: 1.0,
            delta_w_min: delta_min,
        };
        let t = Instant::now();
        let sol = qp_interior_point::solve(kkt, &qp, &opts.qp);
        stats.qp_time += t.elapsed();
        stats.qp_iterations += sol.iterations;
        let pred = v - sol.linear_violation;
        if v_max <= opts.tol_primal || (stats.iterations > 0 && v <= target.factor * v_entry) {
            stats.outcome = Outcome::Restored;
            return stats;
        }
        if pred <= 1e-9 * v {
            if rho > 1e-6 {
                // Perhaps only the proximal term hides the decrease: loosen it.
                rho *= 1e-2;
                continue;
            }
            stats.outcome = Outcome::Infeasible(format!(
                "the constraint violation (ℓ1 {v:.3e}, max {v_max:.3e}) is at a local minimum: \
                 no step reduces it to first order"
            ));
            return stats;
        }
        let mut alpha = 1.0;
        let mut ls = 0;
        let accepted = loop {
            let xt: Vec<f64> = (0..n)
                .map(|j| (x[j] + alpha * sol.d[j]).clamp(xl[j], xu[j]))
                .collect();
            if sp.constraints(&xt, &mut c_trial).is_ok() {
                let (vt, _) = violation(&c_trial, cl, cu);
                if vt <= v - 1e-4 * alpha * pred {
                    break Some(xt);
                }
            }
            ls += 1;
            alpha *= 0.5;
            if alpha < 1e-10 {
                break None;
            }
        };
        stats.iterations += 1;
        let Some(xt) = accepted else {
            rho *= 10.0;
            continue;
        };
        y_prev = Some(sol.y.clone());
        if let Err(e) = sp.jacobian(&xt, jac) {
            stats.outcome = Outcome::Failed(e);
            return stats;
        }
        // A full step says the model is good: widen the region; a cut one, narrow it.
        rho = if ls == 0 {
            (rho * 0.3).max(1e-8)
        } else {
            (rho * 3.0f64.powi(ls.min(6))).min(1e8)
        };
        let step = (0..n).fold(0.0f64, |a, j| a.max((xt[j] - x[j]).abs()));
        *x = xt;
        c.copy_from_slice(&c_trial);
        let (_, vt_max) = violation(c, cl, cu);
        let go_on = (target.observer)(&IterationInfo {
            iter: target.first_iter + stats.iterations,
            objective: f64::NAN,
            inf_pr: vt_max,
            inf_du: f64::NAN,
            step_norm: step,
            alpha,
            delta_w: rho,
        });
        if !go_on {
            stats.outcome = Outcome::Stopped;
            return stats;
        }
        if opts.print_level >= 2 {
            println!(
                "{:4}r {:>14} {vt_max:8.2e} {:>8} {step:8.2e} {:6.1} {alpha:8.2e}  {ls:3} {:3}",
                target.first_iter + stats.iterations,
                "-",
                "-",
                rho.log10(),
                sol.iterations
            );
        }
    }
    stats
}
