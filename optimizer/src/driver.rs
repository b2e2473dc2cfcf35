//! The entry points: [`solve`] and [`solve_with_observer`] remove fixed variables (IPOPT's
//! `make_parameter`, `fixed_variables.rs`) and run the chosen algorithm on the rest.

use crate::fixed_variables::WithoutFixed;
use crate::nlp::Nlp;
use crate::solver::{Algorithm, IterationInfo, SolveResult, SolverOptions, Status, Timings};
use std::time::Instant;

/// The solve of `nlp` with its fixed variables removed, mapped back: x in full, and the bound
/// multiplier of each fixed variable from the dual residual, z = ∇f + Jᵀy.
fn solve_without_fixed<P: Nlp + ?Sized>(
    nlp: &P,
    reduced: &WithoutFixed<'_, P>,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&IterationInfo) -> bool,
) -> SolveResult {
    let start = Instant::now();
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let mut r = if reduced.free().is_empty() {
        // nothing to optimise: the point is the fixed values; feasible or not
        let x = reduced.expand(&[]);
        let mut c = vec![0.0; m];
        let (mut cl, mut cu) = (vec![0.0; m], vec![0.0; m]);
        nlp.constraint_bounds(&mut cl, &mut cu);
        let evaluated = nlp
            .objective(&x)
            .and_then(|f| nlp.constraints(&x, &mut c).map(|_| f));
        let violation = crate::qp_interior_point::violation(&c, &cl, &cu).1;
        let (status, message) = match &evaluated {
            Err(e) => (Status::EvaluationError, e.to_string()),
            Ok(_) if violation <= opts.tol_primal => (Status::Solved, String::new()),
            Ok(_) => (
                Status::Infeasible,
                format!("every variable is fixed and the rows are violated by {violation:e}"),
            ),
        };
        SolveResult {
            status,
            x: vec![],
            y: vec![0.0; m],
            z: vec![],
            objective: evaluated.unwrap_or(f64::NAN),
            constraint_violation: violation,
            inf_pr: violation,
            inf_du: 0.0,
            complementarity: 0.0,
            iterations: 0,
            qp_iterations: 0,
            factorizations: 0,
            timings: Timings::default(),
            message,
        }
    } else {
        solve_free(reduced, opts, observer)
    };
    let x = reduced.expand(&r.x);
    let mut z = vec![0.0; n];
    for (k, &j) in reduced.free().iter().enumerate() {
        z[j] = r.z[k];
    }
    let mut g = vec![0.0; n];
    let structure = nlp.jacobian_structure();
    let mut jac = vec![0.0; structure.len()];
    if nlp.gradient(&x, &mut g).is_ok() && nlp.jacobian_values(&x, &mut jac).is_ok() {
        let mut fixed_z = g;
        for (k, &(i, j)) in structure.iter().enumerate() {
            fixed_z[j] += jac[k] * r.y[i];
        }
        for j in (0..n).filter(|&j| reduced.is_fixed(j)) {
            z[j] = fixed_z[j];
        }
    }
    r.x = x;
    r.z = z;
    r.timings.total = start.elapsed();
    r
}

/// Solves the NLP. The iteration log goes to stdout at `print_level ≥ 2`.
pub fn solve<P: Nlp + ?Sized>(nlp: &P, options: &SolverOptions) -> SolveResult {
    solve_with_observer(nlp, options, &mut |_| true)
}

/// [`solve`], calling `observer` at every iteration (progress bars, custom logs); when it
/// returns false the solve stops there with [`Status::UserRequestedStop`].
pub fn solve_with_observer<P: Nlp + ?Sized>(
    nlp: &P,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&IterationInfo) -> bool,
) -> SolveResult {
    match WithoutFixed::of(nlp) {
        Some(reduced) => solve_without_fixed(nlp, &reduced, opts, observer),
        None => solve_free(nlp, opts, observer),
    }
}

/// The chosen algorithm on an NLP without fixed variables.
fn solve_free<P: Nlp + ?Sized>(
    nlp: &P,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&IterationInfo) -> bool,
) -> SolveResult {
    match opts.algorithm {
        Algorithm::Sqp => crate::sqp::solve_with_observer(nlp, opts, observer),
        Algorithm::InteriorPoint => crate::interior_point::solve_with_observer(nlp, opts, observer),
    }
}
