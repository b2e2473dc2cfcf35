//! Sequential quadratic programming with a filter (default) or ℓ1 exact-penalty line search.
//!
//! Each iteration linearises the constraints, solves the elastic QP subproblem
//! (`qp_interior_point.rs`) on the sparse KKT system with inertia correction, and accepts a step
//! along the QP direction by backtracking, judged by the Wächter–Biegler filter (`filter.rs`)
//! or by Armijo on the merit function φ(x) = f(x) + π‖c(x)‖₁, trying second-order corrections
//! (extra back-solves with the QP's final factorisation) before backtracking a full step that
//! increased the violation (the Maratos effect). A filter line search that cannot find a step
//! hands over to the feasibility restoration (`restoration.rs`).
//! Hessians are exact when the problem supplies them, otherwise damped block BFGS.
//! Convergence is measured on the scaled KKT error as IPOPT does.

use crate::bfgs::BlockBfgs;
use crate::derivative_check::{check_derivatives, DerivativeCheckOptions};
use crate::filter::{Acceptance, Filter};
use crate::kkt::KktSystem;
use crate::nlp::{EvalError, Nlp};
use crate::qp_interior_point::{self, distance, inf_norm, violation, Qp, QpOptions};
use crate::restoration::{self, Target};
use crate::scaling::Scaled;
use std::fmt;
use std::time::{Duration, Instant};

/// Options of both NLP algorithms ([`Algorithm::Sqp`], [`Algorithm::InteriorPoint`]): tolerances,
/// limits, the log, the Hessian, scaling, and the SQP's QP and line search.
#[derive(Debug, Clone)]
pub struct SolverOptions {
    /// Scaled primal infeasibility tolerance (max constraint violation).
    pub tol_primal: f64,
    /// Scaled dual infeasibility tolerance.
    pub tol_dual: f64,
    /// Scaled complementarity tolerance. IPOPT's `tol` (1e-8) applies to it; the default here
    /// stays 1e-6 (as tol_dual) because at 1e-8 the SQP's QP multipliers stop a warm-started
    /// collocation solve at "acceptable" (optimizer/tests/collocation.rs, the swing-up).
    pub tol_complementarity: f64,
    /// "Acceptable" tolerances, reached for `acceptable_iter` consecutive iterations.
    pub acceptable_primal: f64,
    pub acceptable_dual: f64,
    pub acceptable_iter: usize,
    pub max_iter: usize,
    pub max_time: Duration,
    /// 0 silent, 1 summary only, 2 iteration log (default), 3 and above: more detail.
    pub print_level: u8,
    /// Use the problem's exact Hessian when it offers one.
    pub exact_hessian: bool,
    /// Gradient-based scaling of objective and constraints.
    pub scaling: bool,
    /// |f| beyond this at a feasible point means the problem is unbounded.
    pub unbounded_objective: f64,
    /// Check the user's derivatives by finite differences at the starting point and print the
    /// wrong entries (IPOPT's `derivative_test`); the solve goes on either way.
    pub derivative_test: bool,
    /// Initial trust region of the steps, |dⱼ| ≤ r (1 + |xⱼ|), adapted by the line search
    /// (doubled after full steps that reach it, halved after cut ones); ∞ = none. Problems
    /// whose Lagrangian has no curvature in many variables at the start (collocation from a
    /// guess, y = 0) otherwise take Newton steps far beyond the region the model is good in.
    pub trust_radius: f64,
    pub line_search: LineSearch,
    /// Start from least-squares multipliers, argmin ‖∇f + Aᵀy‖ (IPOPT's default), kept only
    /// when ‖y‖∞ stays below this (scaled); 0 starts from y = 0. With y = 0 the first Hessian
    /// has no constraint curvature, which a warm start from a converged coarser grid needs.
    /// IPOPT's bound is 1e3; the default here is 1e9 because the walking gait's multipliers
    /// legitimately reach 1e4 (from y = 0 two of the four naive starts failed or found a
    /// worse minimum; with these multipliers all four converge to the same one).
    pub multiplier_init_max: f64,
    pub qp: QpOptions,
    /// SQP (this module) or the primal–dual interior-point method (`interior_point.rs`).
    pub algorithm: Algorithm,
    /// The interior-point method's initial barrier parameter (IPOPT's `mu_init`); a warm
    /// start near the solution wants a small one.
    pub mu_init: f64,
}

/// The outer algorithm of [`solve`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// Sequential quadratic programming with an elastic interior-point QP per iteration.
    Sqp,
    /// Primal–dual barrier method, one KKT factorisation per iteration (IPOPT's algorithm).
    InteriorPoint,
}

/// How a step along the QP direction is accepted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineSearch {
    /// Wächter–Biegler filter on (violation, objective), as IPOPT.
    Filter,
    /// Armijo on the ℓ1 exact penalty function f + π‖c‖₁ (Han, Powell; SNOPT uses an
    /// augmented Lagrangian instead).
    L1Merit,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            tol_primal: 1e-8,
            tol_dual: 1e-6,
            tol_complementarity: 1e-6,
            acceptable_primal: 1e-6,
            acceptable_dual: 1e-4,
            acceptable_iter: 15,
            max_iter: 1000,
            max_time: Duration::from_secs(3600),
            print_level: 2,
            exact_hessian: true,
            scaling: true,
            unbounded_objective: 1e20,
            derivative_test: false,
            trust_radius: f64::INFINITY,
            line_search: LineSearch::Filter,
            multiplier_init_max: 1e9,
            qp: QpOptions::default(),
            algorithm: Algorithm::Sqp,
            mu_init: 0.1,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// KKT conditions met to the requested tolerances.
    Solved,
    /// Met to the acceptable tolerances for several iterations, not to the requested ones.
    Acceptable,
    /// Converged to a stationary point of the constraint violation that is not feasible.
    Infeasible,
    /// The objective decreases without bound on the feasible set.
    Unbounded,
    MaxIterations,
    Timeout,
    /// A callback failed (or returned NaN/∞) at the starting point or on every trial step.
    EvaluationError,
    /// The line search could not make progress from a point that is not optimal.
    LineSearchFailed,
    /// The observer asked to stop (IPOPT's intermediate callback returning false).
    UserRequestedStop,
    /// The problem's declaration is inconsistent (an index outside it, a NaN or crossed
    /// bound); the message says which.
    InvalidProblem,
}

impl Status {
    pub fn is_success(self) -> bool {
        matches!(self, Status::Solved | Status::Acceptable)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Status::Solved => "Optimal solution found",
            Status::Acceptable => "Solved to acceptable level",
            Status::Infeasible => "Converged to a point of local infeasibility",
            Status::Unbounded => "Problem appears unbounded (objective diverging)",
            Status::MaxIterations => "Maximum number of iterations exceeded",
            Status::Timeout => "Maximum wall time exceeded",
            Status::EvaluationError => "Error in a user callback (invalid number or failure)",
            Status::LineSearchFailed => "Line search failed: no acceptable step",
            Status::InvalidProblem => "Invalid problem definition",
            Status::UserRequestedStop => {
                "Stopping optimization at current point as requested by user"
            }
        };
        f.write_str(s)
    }
}

#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    pub total: Duration,
    /// Inside the user's callbacks.
    pub evaluation: Duration,
    /// KKT assembly, sparse LDLᵀ factorisations and solves.
    pub linear_algebra: Duration,
    /// All of the QP subproblems (their linear algebra included).
    pub qp: Duration,
}

impl Timings {
    /// Everything else: the QPs' vector work, line search, KKT tests, quasi-Newton updates.
    pub fn other(&self) -> Duration {
        self.total
            .saturating_sub(self.evaluation + self.linear_algebra)
    }
}

#[derive(Debug, Clone)]
pub struct SolveResult {
    pub status: Status,
    pub x: Vec<f64>,
    /// Constraint multipliers y (L = f + yᵀc), unscaled.
    pub y: Vec<f64>,
    /// Bound multipliers z = z_L − z_U (∇f + Jᵀy − z = 0), unscaled.
    pub z: Vec<f64>,
    pub objective: f64,
    /// Unscaled max constraint violation.
    pub constraint_violation: f64,
    /// Scaled KKT errors at the returned point.
    pub inf_pr: f64,
    pub inf_du: f64,
    pub complementarity: f64,
    pub iterations: usize,
    pub qp_iterations: usize,
    pub factorizations: usize,
    pub timings: Timings,
    /// The status with details (which callback failed, why the line search stopped, …).
    pub message: String,
}

/// Per-iteration information handed to an observer (progress bars, custom logs).
#[derive(Debug, Clone, Copy)]
pub struct IterationInfo {
    pub iter: usize,
    pub objective: f64,
    pub inf_pr: f64,
    pub inf_du: f64,
    pub step_norm: f64,
    pub alpha: f64,
    pub delta_w: f64,
}

/// The solve of `nlp` with its fixed variables removed, mapped back: x in full, and the bound
/// multiplier of each fixed variable from the dual residual, z = ∇f + Jᵀy.
fn solve_without_fixed<P: Nlp + ?Sized>(
    nlp: &P,
    reduced: &crate::fixed_variables::WithoutFixed<'_, P>,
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
        let violation = (0..m)
            .map(|i| (cl[i] - c[i]).max(c[i] - cu[i]).max(0.0))
            .fold(0.0, f64::max);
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
        for j in 0..n {
            if !reduced.free().contains(&j) {
                z[j] = fixed_z[j];
            }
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
    match crate::fixed_variables::WithoutFixed::of(nlp) {
        Some(reduced) => solve_without_fixed(nlp, &reduced, opts, observer),
        None => solve_free(nlp, opts, observer),
    }
}

/// [`solve_with_observer`] on an NLP without fixed variables.
fn solve_free<P: Nlp + ?Sized>(
    nlp: &P,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&IterationInfo) -> bool,
) -> SolveResult {
    if opts.algorithm == Algorithm::InteriorPoint {
        return crate::interior_point::solve_with_observer(nlp, opts, observer);
    }
    let start = Instant::now();
    let header = (
        "SQP (elastic interior-point QP, faer LDLᵀ)",
        "iter    objective    inf_pr   inf_du   ||d||   lg(rg)  alpha    ls  qp",
    );
    let (setup, mut run) = match set_up(nlp, opts, start, header) {
        Ok(s) => s,
        Err(failure) => return *failure,
    };
    let Setup {
        n,
        m,
        xl,
        xu,
        cl,
        cu,
        mut x,
        jac_structure,
        hess_structure,
        mut bfgs,
        mut sp,
    } = setup;

    let mut kkt = KktSystem::new(n, m, hess_structure.clone(), jac_structure);
    let nh = hess_structure.len();
    let nj = sp.jac_rows.len();
    let mut hess = vec![0.0; nh];
    let (mut g, mut c, mut jac) = (vec![0.0; n], vec![0.0; m], vec![0.0; nj]);
    let mut f = match eval_point(&mut sp, &x, &mut g, &mut c, &mut jac) {
        Ok(f) => f,
        Err(e) => return run.failure(&sp, x, Status::EvaluationError, e),
    };
    let mut y = initial_multipliers(&mut kkt, &g, &c, &cl, &cu, &jac, opts);
    let mut z = vec![0.0; n];
    let mut pi: f64 = 1.0; // merit penalty
    let mut nu = 1e2 * (1.0 + inf_norm(&g)); // elastic penalty of the QP
    let nu_max = 1e10 * (1.0 + inf_norm(&g));
    let mut acceptable_count = 0;
    let mut infeasible_count = 0;
    let mut negligible_steps = 0;
    let mut last = (0.0, 1.0, 0.0, 0usize, 0usize, ' '); // ‖d‖, α, δ_w, ls, qp iterations, flag
    let mut delta_w_last = opts.qp.delta_w_init;
    let mut radius = opts.trust_radius;

    let nu_init = nu;
    let mut idle_restorations = 0;
    let mut unconverged_retries = 0;
    let mut filter = Filter::new(violation(&c, &cl, &cu).0);
    let mut iter = 0usize;
    loop {
        let err = kkt_errors(&x, &xl, &xu, &g, &c, &cl, &cu, &y, &z, &jac, &kkt, &sp);
        if opts.print_level >= 2 {
            print_iteration(
                iter,
                f / sp.obj_scale,
                err.unscaled_violation,
                err.inf_du,
                last,
            );
        }
        let go_on = observer(&IterationInfo {
            iter,
            objective: f / sp.obj_scale,
            inf_pr: err.inf_pr,
            inf_du: err.inf_du,
            step_norm: last.0,
            alpha: last.1,
            delta_w: last.2,
        });
        macro_rules! done {
            ($status:expr, $msg:expr, $run:expr $(,)?) => {
                $run.result(&sp, &kkt, $status, $msg, x.clone(), f, &y, &z, &err, iter)
            };
        }
        if let Some((status, msg)) = termination(
            &err,
            opts,
            &mut acceptable_count,
            f / sp.obj_scale,
            &x,
            iter,
            start,
            go_on,
        ) {
            return done!(status, msg, &run);
        }

        // Hessian of the Lagrangian at (x, y).
        match &bfgs {
            Some(b) => b.values(&mut hess),
            None => {
                if let Err(e) = sp.hessian(&x, &y, &mut hess) {
                    return done!(Status::EvaluationError, e.to_string(), &run);
                }
            }
        }

        // Convexify H on the working set (equality rows, rows active or violated at x or with a
        // multiplier, variables on a bound held fixed): H + δI must be positive definite on its
        // null space, or the elastic QP may be unbounded along negative curvature.
        let tol_act = 1e-8;
        let fixed: Vec<f64> = (0..n)
            .map(|j| {
                let on_bound = near(x[j], xl[j], tol_act) || near(x[j], xu[j], tol_act);
                if on_bound {
                    1e8
                } else {
                    0.0
                }
            })
            .collect();
        let working: Vec<f64> = (0..m)
            .map(|i| {
                let (on_lower, on_upper) = on_bounds(c[i], cl[i], cu[i], tol_act);
                let active = cl[i] == cu[i] || on_lower || on_upper || y[i] != 0.0;
                let active = active && !(cl[i].is_infinite() && cu[i].is_infinite());
                if active {
                    1e-8
                } else {
                    1e20
                }
            })
            .collect();
        let conv = kkt.factorize_convexified(&hess, &jac, &fixed, &working, 0.0, delta_w_last);
        let Some(mut delta_conv) = conv else {
            return done!(
                Status::EvaluationError,
                "Hessian cannot be convexified (not finite?)".into(),
                &run
            );
        };

        // QP subproblem inside a safeguard box, raising ν while the linearisation stays elastic.
        let (dl, du, guard) = step_box(&x, &xl, &xu, radius);
        let viol = violation(&c, &cl, &cu).0;
        let mut qp_opts = opts.qp;
        qp_opts.delta_w_init = delta_w_last;
        let mut sol;
        let mut qp_iters = 0;
        let mut full_convexification = false;
        let mut previous_violation: Option<f64> = None;
        let mut nu_raised = false;
        let mut stalls = 0;
        let inconsistent;
        loop {
            let qp = Qp {
                hess: &hess,
                jac: &jac,
                g: &g,
                c: &c,
                d_lower: &dl,
                d_upper: &du,
                c_lower: &cl,
                c_upper: &cu,
                nu,
                delta_w_min: delta_conv,
            };
            let t = Instant::now();
            sol = qp_interior_point::solve(&mut kkt, &qp, &qp_opts);
            run.qp_time += t.elapsed();
            qp_iters += sol.iterations;
            let on_guard = (0..n).any(|j| sol.d[j].abs() >= 0.99 * guard[j]);
            if opts.print_level >= 4 {
                println!(
                    "      QP: ν {nu:.1e} δ_min {delta_conv:.1e} → δ {:.1e}, {} it, converged {}, ‖d‖∞ {:.3e}, v_lin {:.3e} (v {viol:.3e}), guard {on_guard}, ‖y‖∞ {:.2e}, ‖H‖∞ {:.2e}",
                    sol.delta_w, sol.iterations, sol.converged, inf_norm(&sol.d), sol.linear_violation,
                    inf_norm(&y), inf_norm(&hess)
                );
            }
            if opts.print_level >= 5 {
                let mut ad = vec![0.0; m];
                kkt.jac_mul(&jac, &sol.d, &mut ad);
                let left = (0..m).map(|i| distance(c[i] + ad[i], cl[i], cu[i]));
                for (i, v) in largest(left, 1e-9, 4) {
                    println!("        linearisation leaves {} violated by {v:.3e} (c {:.3e}, bounds [{:.3e}, {:.3e}])", nlp.constraint_name(i), c[i], cl[i], cu[i]);
                }
                for (i, v) in largest(sol.y.iter().map(|v| v.abs()), 0.0, 4) {
                    println!("        multiplier of {}: {v:.3e}", nlp.constraint_name(i));
                }
            }
            // A step that raises f without reducing the violation is no descent direction for
            // any merit function: the working-set convexification was not enough.
            let ascent =
                dot(&g, &sol.d) > 0.0 && viol - sol.linear_violation <= 1e-12 * (1.0 + viol);
            if (on_guard || ascent) && !full_convexification {
                // Negative curvature outside the working set: make H + δI ≻ 0 everywhere.
                full_convexification = true;
                let free = vec![1e20; m];
                if let Some(dc) =
                    kkt.factorize_convexified(&hess, &jac, &fixed, &free, delta_conv, delta_w_last)
                {
                    delta_conv = dc;
                }
                continue;
            }
            let elastic = sol.linear_violation > 0.1 * viol + 0.1 * opts.tol_primal;
            // Raise ν only while it buys feasibility of the linearisation. The elastic QP's
            // violation is piecewise constant in ν (it drops only once ν passes the true
            // multiplier), so one raise that buys nothing proves nothing: three in a row do.
            if previous_violation.is_some_and(|p| sol.linear_violation > 0.9 * p) {
                stalls += 1;
            } else {
                stalls = 0;
            }
            let stalled = stalls >= 3;
            if stalled {
                // The linearisation is inconsistent whatever ν: keep the smaller penalty.
                nu /= 10.0;
                inconsistent = elastic;
                break;
            }
            // A step held by the trust region may leave the linearisation elastic: that is
            // the Sℓ1QP step; a larger ν would only inflate the multipliers (and the Hessian).
            let held = held_by_trust_region(&sol.d, &x, radius);
            if !elastic || nu >= nu_max || held {
                inconsistent = elastic && !held;
                break;
            }
            previous_violation = Some(sol.linear_violation);
            nu = (nu * 10.0).min(nu_max);
            nu_raised = true;
        }
        run.qp_iterations += qp_iters;
        // A penalty left large by an elastic phase is brought back once the multipliers no
        // longer need it.
        if sol.linear_violation <= 0.1 * viol + 0.1 * opts.tol_primal
            && inf_norm(&sol.y) < 1e-2 * nu
        {
            nu = (nu / 10.0).max(nu_init);
        }
        // Feasibility restoration: reduce the violation alone, then resume from the restored
        // point with fresh multipliers, penalties and a filter that keeps the point left.
        macro_rules! restore {
            () => {{
                let target = Target {
                    factor: 0.1,
                    max_iter: opts.max_iter.saturating_sub(iter),
                    first_iter: iter,
                    observer: &mut *observer,
                };
                let bounds = (&xl[..], &xu[..], &cl[..], &cu[..]);
                let r = restoration::restore(
                    &mut sp, &mut kkt, &mut x, &mut c, &mut jac, bounds, opts, target,
                );
                run.add_restoration(&r);
                iter += r.iterations;
                y.iter_mut().for_each(|v| *v = 0.0);
                z.iter_mut().for_each(|v| *v = 0.0);
                let evaluated = eval_point(&mut sp, &x, &mut g, &mut c, &mut jac);
                let err = kkt_errors(&x, &xl, &xu, &g, &c, &cl, &cu, &y, &z, &jac, &kkt, &sp);
                let (status, msg) = match (r.outcome, evaluated) {
                    (_, Err(e)) | (restoration::Outcome::Failed(e), _) => {
                        (Status::EvaluationError, e.to_string())
                    }
                    (restoration::Outcome::Infeasible(msg), Ok(fr)) => {
                        f = fr;
                        (Status::Infeasible, msg)
                    }
                    (restoration::Outcome::Stopped, Ok(fr)) => {
                        f = fr;
                        (
                            Status::UserRequestedStop,
                            "in the restoration phase".to_string(),
                        )
                    }
                    (restoration::Outcome::IterationLimit, Ok(fr)) => {
                        f = fr;
                        (
                            Status::MaxIterations,
                            "in the restoration phase".to_string(),
                        )
                    }
                    (restoration::Outcome::Restored, Ok(fr)) => {
                        f = fr;
                        (Status::Solved, String::new())
                    }
                };
                if status != Status::Solved {
                    return run.result(&sp, &kkt, status, msg, x.clone(), f, &y, &z, &err, iter);
                }
                // A restoration that changed nothing (the point was feasible enough) would
                // restart the same iteration: the next QP gets the largest penalty instead,
                // and a second such restoration in a row ends the solve.
                if r.iterations == 0 {
                    idle_restorations += 1;
                    if idle_restorations >= 2 {
                        return run.result(
                            &sp, &kkt, Status::LineSearchFailed,
                            format!("no progress: the linearisation is inconsistent even with the largest penalty ν = {nu_max:.1e} at a point the restoration cannot improve"),
                            x.clone(), f, &y, &z, &err, iter,
                        );
                    }
                    nu = nu_max;
                    continue;
                }
                idle_restorations = 0;
                filter.add(viol, f);
                nu = nu_init;
                pi = 1.0;
                delta_w_last = opts.qp.delta_w_init;
                last = (0.0, 1.0, 0.0, 0, 0, 'r');
                continue;
            }};
        }
        if inconsistent {
            // Elastic mode cannot restore consistency.
            restore!();
        }
        if sol.delta_w > 0.0 {
            delta_w_last = (sol.delta_w / 3.0).max(1e-20);
        }
        // Put d exactly on the bounds the QP holds active (the interior point leaves it ~μ away).
        for j in 0..n {
            let near = 1e-8 * (1.0 + x[j].abs());
            if sol.z[j] > 0.0 && sol.d[j] - dl[j] <= near && dl[j] == xl[j] - x[j] {
                sol.d[j] = dl[j];
            } else if sol.z[j] < 0.0 && du[j] - sol.d[j] <= near && du[j] == xu[j] - x[j] {
                sol.d[j] = du[j];
            }
        }
        let d = &sol.d;
        let dnorm = inf_norm(d);
        // A QP stopped unconverged may return an ascent direction that gains no feasibility;
        // no line search may take it (at θ = 0 a filter would, uphill). The QP is solved again
        // in a trust region ten times smaller, up to five times, before the step is left to
        // the line search (which rejects it).
        let useless = !sol.converged
            && dot(&g, d) >= 0.0
            && viol - sol.linear_violation <= 1e-12 * (1.0 + viol);
        if useless && unconverged_retries < 5 && dnorm > 0.0 {
            unconverged_retries += 1;
            let scale = 1.0 + inf_norm(&x);
            radius = (0.1 * dnorm / scale).min(radius);
            continue;
        }
        unconverged_retries = 0;

        // Local infeasibility: the violation is stationary — a larger ν buys no first-order
        // decrease and the steps have become negligible — for three iterations in a row.
        let stationary_violation = err.inf_pr > opts.tol_primal
            && (nu_raised || nu >= nu_max)
            && sol.converged
            && viol - sol.linear_violation <= 1e-6 * viol
            && dnorm <= 1e-6 * (1.0 + inf_norm(&x));
        infeasible_count = if stationary_violation {
            infeasible_count + 1
        } else {
            0
        };
        if infeasible_count >= 3 {
            return done!(
                Status::Infeasible,
                format!(
                    "constraint violation {:.3e} cannot be reduced to first order",
                    err.unscaled_violation
                ),
                &run,
            );
        }

        // Merit penalty: π ≥ ‖y_QP‖∞ and a predicted reduction ≥ ρ π (v − v_lin).
        let mut hd = vec![0.0; n];
        kkt.hess_mul(&hess, d, &mut hd);
        let quad = dot(&g, d) + 0.5 * (dot(d, &hd) + sol.delta_w * dot(d, d));
        let dv = viol - sol.linear_violation;
        let mut pi_needed = 1.01 * inf_norm(&sol.y);
        if dv > 1e-14 * (1.0 + viol) {
            pi_needed = pi_needed.max(quad / (0.9 * dv) + 1e-8);
        }
        // Monotone, except that a penalty left far too large by an early elastic phase is
        // brought back: it would otherwise block every step along curved constraints.
        pi = if pi > 10.0 * pi_needed {
            2.0 * pi_needed
        } else {
            pi.max(pi_needed)
        };
        let pred = -quad + pi * dv;
        let phi0 = f + pi * viol;

        // Backtracking line search with a second-order correction on the first trial.
        let mut alpha = 1.0;
        let mut ls = 0;
        let mut flag = ' ';
        let mut eval_failures = 0;
        let mut accepted: Option<(Vec<f64>, f64, Vec<f64>)> = None;
        let mut c_trial = vec![0.0; m];
        // Round-off regime: a negligible step with no predicted decrease is taken as is. A
        // QP that failed to give a descent direction must still decrease φ (Armijo with 0).
        let tiny = pred <= 1e-16 * (1.0 + phi0.abs()) && dnorm <= 1e-10 * (1.0 + inf_norm(&x));
        let pred = pred.max(0.0);
        let grad_d = dot(&g, d);
        let by_filter = opts.line_search == LineSearch::Filter;
        // Below α_min no trial can be expected to pass (the filter's bound vanishes at θ = 0).
        let alpha_min = if by_filter {
            filter.alpha_min(viol, grad_d).max(1e-12)
        } else {
            1e-12
        };
        let mut acceptance = None;
        // Whether the trial (f, φ, v) at step α is accepted.
        let mut judge = |alpha: f64, ft: f64, phit: f64, vt: f64| -> bool {
            if by_filter {
                acceptance = filter.judge((viol, f), grad_d, alpha, (vt, ft));
                tiny || acceptance.is_some()
            } else {
                tiny || phit <= phi0 - 1e-4 * alpha * pred
            }
        };
        loop {
            let xt: Vec<f64> = (0..n)
                .map(|j| (x[j] + alpha * d[j]).clamp(xl[j], xu[j]))
                .collect();
            match trial_merit(&mut sp, &xt, &mut c_trial, &cl, &cu, pi) {
                Ok((ft, phit, vt)) => {
                    if opts.print_level >= 5 {
                        println!(
                            "        trial α {alpha:.2e}: Δf {:.3e}, Δv {:.3e}, Δφ {:.3e} (π {pi:.2e}, predicted {:.3e}, ∇f·d {:.3e})",
                            ft - f, vt - viol, phit - phi0, -alpha * pred, alpha * grad_d
                        );
                    }
                    if judge(alpha, ft, phit, vt) {
                        accepted = Some((xt, ft, c_trial.clone()));
                        break;
                    }
                    if ls == 0 && vt > viol && kkt.is_factored() {
                        // Second-order corrections (up to 3): re-solve the final QP system for
                        // the constraints' curvature, K [d̂; ŷ] = [0; −(c(x+d+d̂…) − c − A d)].
                        let mut ad = vec![0.0; m];
                        kkt.jac_mul(&jac, d, &mut ad);
                        let mut c_soc = c_trial.clone();
                        let mut xs = xt.clone();
                        let mut v_soc = vt;
                        for _ in 0..3 {
                            let mut rhs = vec![0.0; n + m];
                            for i in 0..m {
                                rhs[n + i] = -(c_soc[i] - c[i] - ad[i]);
                            }
                            if !kkt.solve_in_place(&mut rhs) {
                                break;
                            }
                            // The correction accumulates: A (d + Σd̂) = −c − (nonlinear part).
                            for j in 0..n {
                                xs[j] = (xs[j] + rhs[j]).clamp(xl[j], xu[j]);
                            }
                            kkt.jac_mul(
                                &jac,
                                &xs.iter().zip(&x).map(|(a, b)| a - b).collect::<Vec<_>>(),
                                &mut ad,
                            );
                            let Ok((fs, phis, vs)) =
                                trial_merit(&mut sp, &xs, &mut c_soc, &cl, &cu, pi)
                            else {
                                break;
                            };
                            if judge(1.0, fs, phis, vs) {
                                flag = 's';
                                accepted = Some((xs.clone(), fs, c_soc.clone()));
                                break;
                            }
                            if vs > 0.99 * v_soc {
                                break;
                            }
                            v_soc = vs;
                        }
                        if accepted.is_some() {
                            break;
                        }
                    }
                }
                Err(_) => {
                    eval_failures += 1;
                    flag = 'e';
                }
            }
            ls += 1;
            alpha *= 0.5;
            if alpha < alpha_min {
                break;
            }
        }
        if accepted.is_none() && by_filter && err.inf_pr > opts.tol_primal && eval_failures < ls {
            // No step is acceptable to the filter: restore feasibility.
            restore!();
        }
        if by_filter && acceptance == Some(Acceptance::Violation) {
            filter.add(viol, f);
        }
        let Some((x_new, f_new, c_new)) = accepted else {
            let (status, msg) = if eval_failures == ls {
                (
                    Status::EvaluationError,
                    "every trial point failed to evaluate".to_string(),
                )
            } else if err.inf_pr <= opts.acceptable_primal
                && err.inf_du <= opts.acceptable_dual
                && err.compl <= opts.acceptable_dual
            {
                (
                    Status::Acceptable,
                    "line search stalled at an acceptable point".to_string(),
                )
            } else {
                (
                    Status::LineSearchFailed,
                    format!("no decrease of the merit function along ‖d‖∞ = {dnorm:.2e}"),
                )
            };
            return done!(status, msg, &run);
        };

        // Accept; derivatives at the new point (a failure here cuts the step like a bad trial).
        let (mut g_new, mut jac_new) = (vec![0.0; n], vec![0.0; nj]);
        if let Err(e) = sp
            .gradient(&x_new, &mut g_new)
            .and_then(|_| sp.jacobian(&x_new, &mut jac_new))
        {
            return done!(Status::EvaluationError, e.to_string(), &run);
        }
        // The QP's multipliers are taken in full whatever α: with a damped update a short step
        // would keep a stale Lagrangian Hessian and the next QP would repeat the same step.
        y.clone_from(&sol.y);
        z.clone_from(&sol.z);
        if let Some(b) = bfgs.as_mut() {
            bfgs_update(b, &kkt, &x, &x_new, &g, &g_new, &jac, &jac_new, &y);
        }
        let step_norm = (0..n).fold(0.0f64, |a, j| a.max((x_new[j] - x[j]).abs()));
        // A step below round-off makes no progress: stop rather than loop.
        negligible_steps = if step_norm <= 1e-14 * (1.0 + inf_norm(&x)) {
            negligible_steps + 1
        } else {
            0
        };
        if negligible_steps >= 3 {
            let acceptable = err.inf_pr <= opts.acceptable_primal
                && err.inf_du <= opts.acceptable_dual
                && err.compl <= opts.acceptable_dual;
            let status = if acceptable {
                Status::Acceptable
            } else {
                Status::LineSearchFailed
            };
            return done!(
                status,
                format!("steps below round-off (‖Δx‖∞ = {step_norm:.1e})"),
                &run
            );
        }
        if radius.is_finite() {
            radius = if ls > 0 {
                (0.5 * radius).max(1e-6)
            } else if held_by_trust_region(d, &x, radius) {
                (2.0 * radius).min(1e6)
            } else {
                radius
            };
        }
        last = (step_norm, alpha, sol.delta_w, ls, qp_iters, flag);
        x = x_new;
        f = f_new;
        c = c_new;
        g = g_new;
        jac = jac_new;
        iter += 1;
    }
}

pub(crate) struct Run<'o> {
    n: usize,
    m: usize,
    opts: &'o SolverOptions,
    start: Instant,
    qp_time: Duration,
    qp_iterations: usize,
}

impl<'o> Run<'o> {
    pub(crate) fn new(n: usize, m: usize, opts: &'o SolverOptions, start: Instant) -> Self {
        Self {
            n,
            m,
            opts,
            start,
            qp_time: Duration::ZERO,
            qp_iterations: 0,
        }
    }

    /// Counts a restoration phase's QP work.
    pub(crate) fn add_restoration(&mut self, r: &restoration::Restoration) {
        self.qp_iterations += r.qp_iterations;
        self.qp_time += r.qp_time;
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn result<P: Nlp + ?Sized>(
        &self,
        sp: &Scaled<P>,
        kkt: &KktSystem,
        status: Status,
        detail: String,
        x: Vec<f64>,
        f_scaled: f64,
        y: &[f64],
        z: &[f64],
        err: &KktErrors,
        iterations: usize,
    ) -> SolveResult {
        let sf = sp.obj_scale;
        let message = if detail.is_empty() {
            status.to_string()
        } else {
            format!("{status}: {detail}")
        };
        let r = SolveResult {
            status,
            x,
            y: (0..self.m).map(|i| y[i] * sp.row_scale[i] / sf).collect(),
            z: z.iter().map(|v| v / sf).collect(),
            objective: f_scaled / sf,
            constraint_violation: err.unscaled_violation,
            inf_pr: err.inf_pr,
            inf_du: err.inf_du,
            complementarity: err.compl,
            iterations,
            qp_iterations: self.qp_iterations,
            factorizations: kkt.factorizations,
            timings: Timings {
                total: self.start.elapsed(),
                evaluation: sp.eval_time,
                linear_algebra: kkt.time,
                qp: self.qp_time,
            },
            message,
        };
        if self.opts.print_level >= 1 {
            print_summary(&r, sp.evaluations);
        }
        r
    }

    pub(crate) fn failure<P: Nlp + ?Sized>(
        &self,
        sp: &Scaled<P>,
        x: Vec<f64>,
        status: Status,
        e: EvalError,
    ) -> SolveResult {
        let r = SolveResult {
            status,
            x,
            y: vec![0.0; self.m],
            z: vec![0.0; self.n],
            objective: f64::NAN,
            constraint_violation: f64::NAN,
            inf_pr: f64::NAN,
            inf_du: f64::NAN,
            complementarity: f64::NAN,
            iterations: 0,
            qp_iterations: 0,
            factorizations: 0,
            timings: Timings {
                total: self.start.elapsed(),
                evaluation: sp.eval_time,
                linear_algebra: Duration::ZERO,
                qp: Duration::ZERO,
            },
            message: format!("{status} at the starting point: {e}"),
        };
        if self.opts.print_level >= 1 {
            println!("\nEXIT: {}", r.message);
        }
        r
    }
}

pub(crate) fn eval_point<P: Nlp + ?Sized>(
    sp: &mut Scaled<P>,
    x: &[f64],
    g: &mut [f64],
    c: &mut [f64],
    jac: &mut [f64],
) -> Result<f64, EvalError> {
    let f = sp.objective(x)?;
    sp.gradient(x, g)?;
    sp.constraints(x, c)?;
    sp.jacobian(x, jac)?;
    Ok(f)
}

/// What both algorithms start from: bounds (row bounds scaled), the starting point projected
/// into the bounds, the derivative structures, the quasi-Newton approximation when there is no
/// exact Hessian, and the scaled problem.
pub(crate) struct Setup<'a, P: Nlp + ?Sized> {
    pub n: usize,
    pub m: usize,
    pub xl: Vec<f64>,
    pub xu: Vec<f64>,
    pub cl: Vec<f64>,
    pub cu: Vec<f64>,
    pub x: Vec<f64>,
    pub jac_structure: Vec<(usize, usize)>,
    pub hess_structure: Vec<(usize, usize)>,
    pub bfgs: Option<BlockBfgs>,
    pub sp: Scaled<'a, P>,
}

/// Reads the problem, runs the derivative test if asked, chooses the scaling and prints the
/// log's header (algorithm name, column titles); a failing callback at the start is the
/// returned result.
pub(crate) fn set_up<'a, 'o, P: Nlp + ?Sized>(
    nlp: &'a P,
    opts: &'o SolverOptions,
    start: Instant,
    header: (&str, &str),
) -> Result<(Setup<'a, P>, Run<'o>), Box<SolveResult>> {
    let (n, m) = (nlp.num_variables(), nlp.num_constraints());
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    nlp.variable_bounds(&mut xl, &mut xu);
    let (mut cl, mut cu) = (vec![0.0; m], vec![0.0; m]);
    nlp.constraint_bounds(&mut cl, &mut cu);
    let mut x = vec![0.0; n];
    nlp.initial_point(&mut x);
    let jac_structure = nlp.jacobian_structure();
    if let Some(msg) =
        crate::problem_check::problem_error(nlp, (&xl, &xu, &cl, &cu), &x, &jac_structure)
    {
        let sp = Scaled::new(nlp, vec![]);
        let run = Run::new(n, m, opts, start);
        return Err(Box::new(run.failure(
            &sp,
            x,
            Status::InvalidProblem,
            EvalError(msg),
        )));
    }
    for j in 0..n {
        x[j] = x[j].clamp(xl[j], xu[j]);
    }
    if opts.derivative_test {
        let check = DerivativeCheckOptions {
            second_order: opts.exact_hessian,
            ..Default::default()
        };
        match check_derivatives(nlp, &x, &check) {
            Ok(report) => println!("{report}"),
            Err(e) => println!("Derivative checker: {e}"),
        }
    }
    let jac_rows: Vec<usize> = jac_structure.iter().map(|e| e.0).collect();
    let exact = opts.exact_hessian && nlp.hessian_structure().is_some();
    let bfgs = (!exact).then(|| BlockBfgs::new(n, nlp.hessian_blocks()));
    let hess_structure = match &bfgs {
        Some(b) => b.structure(),
        None => nlp.hessian_structure().unwrap(),
    };
    let mut sp = Scaled::new(nlp, jac_rows);
    let run = Run::new(n, m, opts, start);
    if let Err(e) = sp.choose_scales(&x, opts.scaling) {
        return Err(Box::new(run.failure(&sp, x, Status::EvaluationError, e)));
    }
    sp.scaled_row_bounds(&mut cl, &mut cu);
    if opts.print_level >= 2 {
        let (algorithm, columns) = header;
        print_header(
            algorithm,
            n,
            m,
            jac_structure.len(),
            hess_structure.len(),
            exact,
            &sp,
            columns,
        );
    }
    let setup = Setup {
        n,
        m,
        xl,
        xu,
        cl,
        cu,
        x,
        jac_structure,
        hess_structure,
        bfgs,
        sp,
    };
    Ok((setup, run))
}

/// The tests every iteration of either algorithm starts with: converged, acceptable for
/// `acceptable_iter` iterations running, unbounded, out of iterations or time, or stopped by
/// the observer (`go_on` false).
#[allow(clippy::too_many_arguments)]
pub(crate) fn termination(
    err: &KktErrors,
    opts: &SolverOptions,
    acceptable_count: &mut usize,
    f: f64,
    x: &[f64],
    iter: usize,
    start: Instant,
    go_on: bool,
) -> Option<(Status, String)> {
    if err.inf_pr <= opts.tol_primal
        && err.inf_du <= opts.tol_dual
        && err.compl <= opts.tol_complementarity
    {
        return Some((Status::Solved, String::new()));
    }
    if err.inf_pr <= opts.acceptable_primal
        && err.inf_du <= opts.acceptable_dual
        && err.compl <= opts.acceptable_dual
    {
        *acceptable_count += 1;
        if *acceptable_count >= opts.acceptable_iter {
            return Some((Status::Acceptable, String::new()));
        }
    } else {
        *acceptable_count = 0;
    }
    if err.inf_pr <= opts.acceptable_primal.max(opts.tol_primal) && f < -opts.unbounded_objective
        || inf_norm(x) > opts.unbounded_objective
    {
        let msg = format!(
            "objective {f:.3e} at a feasible point, ‖x‖∞ = {:.3e}",
            inf_norm(x)
        );
        return Some((Status::Unbounded, msg));
    }
    if iter >= opts.max_iter {
        return Some((Status::MaxIterations, String::new()));
    }
    if start.elapsed() > opts.max_time {
        return Some((Status::Timeout, String::new()));
    }
    if !go_on {
        return Some((Status::UserRequestedStop, String::new()));
    }
    None
}

/// Damped BFGS update with the step x_new − x and the change of ∇L = ∇f + Jᵀy at the new y.
#[allow(clippy::too_many_arguments)]
pub(crate) fn bfgs_update(
    b: &mut BlockBfgs,
    kkt: &KktSystem,
    x: &[f64],
    x_new: &[f64],
    g: &[f64],
    g_new: &[f64],
    jac: &[f64],
    jac_new: &[f64],
    y: &[f64],
) {
    let n = x.len();
    let s: Vec<f64> = (0..n).map(|j| x_new[j] - x[j]).collect();
    let (mut jty_new, mut jty_old) = (vec![0.0; n], vec![0.0; n]);
    kkt.jac_t_mul(jac_new, y, &mut jty_new);
    kkt.jac_t_mul(jac, y, &mut jty_old);
    let yl: Vec<f64> = (0..n)
        .map(|j| g_new[j] - g[j] + jty_new[j] - jty_old[j])
        .collect();
    b.update(&s, &yl);
}

/// The multipliers a solve starts (or, after restoration, resumes) from: least squares while
/// `multiplier_init_max` allows them and they stay below it, zero otherwise.
pub(crate) fn initial_multipliers(
    kkt: &mut KktSystem,
    g: &[f64],
    c: &[f64],
    cl: &[f64],
    cu: &[f64],
    jac: &[f64],
    opts: &SolverOptions,
) -> Vec<f64> {
    let m = c.len();
    if opts.multiplier_init_max > 0.0 && m > 0 {
        let y = least_squares_multipliers(kkt, g, c, cl, cu, jac);
        if inf_norm(&y) <= opts.multiplier_init_max {
            return y;
        }
    }
    vec![0.0; m]
}

/// y = argmin ‖g + Aᵀy‖ from [I Aᵀ; A −εI] [w; y] = [−g; 0], with the multipliers of inequality
/// rows that are not active on the side their sign belongs to set to zero.
fn least_squares_multipliers(
    kkt: &mut KktSystem,
    g: &[f64],
    c: &[f64],
    cl: &[f64],
    cu: &[f64],
    jac: &[f64],
) -> Vec<f64> {
    let (n, m) = (g.len(), c.len());
    let zero_h = vec![0.0; kkt.hessian_len()];
    kkt.assemble(&zero_h, jac, &vec![0.0; n], 1.0, &vec![1e-8; m]);
    let inertia = kkt.factorize();
    let mut rhs: Vec<f64> = g
        .iter()
        .map(|v| -v)
        .chain(std::iter::repeat_n(0.0, m))
        .collect();
    // IPOPT's fallback: no least-squares estimate from a singular system, y = 0
    if !kkt.has_correct_inertia(inertia) || !kkt.solve_in_place(&mut rhs) {
        return vec![0.0; m];
    }
    let mut y = rhs.split_off(n);
    for i in 0..m {
        if cl[i] != cu[i] {
            let (on_lower, on_upper) = on_bounds(c[i], cl[i], cu[i], 1e-8);
            if !((y[i] < 0.0 && on_lower) || (y[i] > 0.0 && on_upper)) {
                y[i] = 0.0;
            }
        }
    }
    if y.iter().any(|v| !v.is_finite()) {
        y.iter_mut().for_each(|v| *v = 0.0);
    }
    y
}

/// f, φ = f + π v and v = ‖viol(c)‖₁ at a trial point.
fn trial_merit<P: Nlp + ?Sized>(
    sp: &mut Scaled<P>,
    x: &[f64],
    c: &mut [f64],
    cl: &[f64],
    cu: &[f64],
    pi: f64,
) -> Result<(f64, f64, f64), EvalError> {
    let f = sp.objective(x)?;
    sp.constraints(x, c)?;
    let v = violation(c, cl, cu).0;
    Ok((f, f + pi * v, v))
}

pub(crate) struct KktErrors {
    pub inf_pr: f64,
    pub unscaled_violation: f64,
    pub inf_du: f64,
    pub compl: f64,
}

/// Scaled KKT errors (IPOPT's scaled dual infeasibility and complementarity). Bound
/// multipliers z = z_L − z_U come from the QPs; a multiplier pushing against a bound that does
/// not exist counts in full.
#[allow(clippy::too_many_arguments)]
pub(crate) fn kkt_errors<P: Nlp + ?Sized>(
    x: &[f64],
    xl: &[f64],
    xu: &[f64],
    g: &[f64],
    c: &[f64],
    cl: &[f64],
    cu: &[f64],
    y: &[f64],
    z: &[f64],
    jac: &[f64],
    kkt: &KktSystem,
    sp: &Scaled<P>,
) -> KktErrors {
    let (n, m) = (x.len(), c.len());
    let mut r = vec![0.0; n];
    kkt.jac_t_mul(jac, y, &mut r);
    let mut du = 0.0f64;
    let mut compl = 0.0f64;
    for j in 0..n {
        du = du.max((g[j] + r[j] - z[j]).abs());
        compl = compl.max(side_complementarity(z[j], x[j] - xl[j], xu[j] - x[j]));
    }
    let mut pr = 0.0f64;
    let mut unscaled = 0.0f64;
    for i in 0..m {
        let v = distance(c[i], cl[i], cu[i]);
        pr = pr.max(v);
        unscaled = unscaled.max(v / sp.row_scale[i]);
        if cl[i] != cu[i] {
            // y < 0 belongs to an active lower bound, y > 0 to an active upper bound.
            // A multiplier on a side without a bound is a sign error: it counts in full.
            let slack = if y[i] < 0.0 {
                c[i] - cl[i]
            } else {
                cu[i] - c[i]
            };
            let e = if slack.is_finite() {
                y[i].abs() * slack.max(0.0)
            } else {
                y[i].abs()
            };
            compl = compl.max(e);
        }
    }
    let s_max = 100.0;
    let ysum: f64 = y.iter().map(|v| v.abs()).sum::<f64>() + z.iter().map(|v| v.abs()).sum::<f64>();
    let s_d = (ysum / (n + m).max(1) as f64).max(s_max) / s_max;
    KktErrors {
        inf_pr: pr,
        unscaled_violation: unscaled,
        inf_du: du / s_d,
        compl: compl / s_d,
    }
}

/// |multiplier| × slack of the side it belongs to (positive: lower side); in full if that
/// side has no bound.
fn side_complementarity(mult: f64, slack_lo: f64, slack_hi: f64) -> f64 {
    let slack = if mult >= 0.0 { slack_lo } else { slack_hi };
    if slack.is_finite() {
        mult.abs() * slack.max(0.0)
    } else {
        mult.abs()
    }
}

/// Bounds of the step d: the variables' bounds, a safeguard box 10³(1 + |xⱼ|) (returned too:
/// a step on it signals negative curvature) and the trust region r(1 + |xⱼ|).
pub(crate) fn step_box(
    x: &[f64],
    xl: &[f64],
    xu: &[f64],
    radius: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let guard: Vec<f64> = x.iter().map(|v| 1e3 * (1.0 + v.abs())).collect();
    let (mut dl, mut du) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    for j in 0..x.len() {
        let box_j = guard[j].min(radius * (1.0 + x[j].abs()));
        dl[j] = (xl[j] - x[j]).max(-box_j);
        du[j] = (xu[j] - x[j]).min(box_j);
    }
    (dl, du, guard)
}

/// Whether a finite trust region holds the step d (some component on its boundary).
fn held_by_trust_region(d: &[f64], x: &[f64], radius: f64) -> bool {
    radius.is_finite()
        && d.iter()
            .zip(x)
            .any(|(dj, xj)| dj.abs() >= 0.99 * radius * (1.0 + xj.abs()))
}

/// Whether a row value lies at (within a relative `tol`) or beyond its lower and its upper bound.
fn on_bounds(c: f64, lo: f64, hi: f64, tol: f64) -> (bool, bool) {
    (
        c <= lo + tol * (1.0 + lo.abs()),
        c >= hi - tol * (1.0 + hi.abs()),
    )
}

/// Whether v lies within a relative `tol` of a finite bound.
fn near(v: f64, bound: f64, tol: f64) -> bool {
    bound.is_finite() && (v - bound).abs() <= tol * (1.0 + bound.abs())
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The first lines of either algorithm's log: the problem's size, the Hessian, the scaling and
/// the column titles.
#[allow(clippy::too_many_arguments)]
pub(crate) fn print_header<P: Nlp + ?Sized>(
    algorithm: &str,
    n: usize,
    m: usize,
    nnz_jac: usize,
    nnz_hess: usize,
    exact: bool,
    sp: &Scaled<P>,
    columns: &str,
) {
    println!(
        "{algorithm}: {n} variables, {m} constraints, \
         {nnz_jac} Jacobian and {nnz_hess} Hessian non-zeros, {} Hessian",
        if exact { "exact" } else { "damped-BFGS" }
    );
    let smin = sp.row_scale.iter().cloned().fold(1.0, f64::min);
    println!(
        "scaling: objective {:.2e}, smallest constraint row {smin:.2e}",
        sp.obj_scale
    );
    println!("{columns}");
}

fn print_iteration(
    iter: usize,
    f: f64,
    inf_pr: f64,
    inf_du: f64,
    last: (f64, f64, f64, usize, usize, char),
) {
    let (dn, alpha, rg, ls, qp, flag) = last;
    let rg = if rg > 0.0 {
        format!("{:6.1}", rg.log10())
    } else {
        "     -".to_string()
    };
    println!(
        "{iter:4}  {f:14.7e} {inf_pr:8.2e} {inf_du:8.2e} {dn:8.2e} {rg} {alpha:8.2e}{flag} {ls:3} {qp:3}"
    );
}

fn print_summary(r: &SolveResult, evaluations: usize) {
    println!();
    println!("Number of iterations....: {}", r.iterations);
    println!("Objective...............: {:.15e}", r.objective);
    println!(
        "Constraint violation....: {:.3e} (unscaled), {:.3e} (scaled)",
        r.constraint_violation, r.inf_pr
    );
    println!("Dual infeasibility......: {:.3e} (scaled)", r.inf_du);
    println!(
        "Complementarity.........: {:.3e} (scaled)",
        r.complementarity
    );
    if r.qp_iterations > 0 {
        println!(
            "QP iterations {}, factorisations {}, callback evaluations {}",
            r.qp_iterations, r.factorizations, evaluations
        );
    } else {
        println!(
            "factorisations {}, callback evaluations {}",
            r.factorizations, evaluations
        );
    }
    let t = &r.timings;
    let qps = if r.qp_iterations > 0 {
        format!(" (QPs {:.3} s)", t.qp.as_secs_f64())
    } else {
        String::new()
    };
    println!(
        "Time: total {:.3} s = callbacks {:.3} s + linear algebra {:.3} s + other {:.3} s{qps}",
        t.total.as_secs_f64(),
        t.evaluation.as_secs_f64(),
        t.linear_algebra.as_secs_f64(),
        t.other().as_secs_f64(),
    );
    println!("EXIT: {}", r.message);
}

/// The `k` constraint rows (by name) farthest outside their bounds at x, for error messages.
pub fn worst_violations<P: Nlp + ?Sized>(nlp: &P, x: &[f64], k: usize) -> Vec<(String, f64)> {
    let m = nlp.num_constraints();
    let (mut lo, mut hi, mut c) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    nlp.constraint_bounds(&mut lo, &mut hi);
    if nlp.constraints(x, &mut c).is_err() {
        return vec![];
    }
    let v = (0..m).map(|i| distance(c[i], lo[i], hi[i]));
    largest(v, 0.0, k)
        .into_iter()
        .map(|(i, v)| (nlp.constraint_name(i), v))
        .collect()
}

/// The `k` largest values above `floor`, with their indices, largest first.
fn largest(values: impl Iterator<Item = f64>, floor: f64, k: usize) -> Vec<(usize, f64)> {
    let mut v: Vec<(usize, f64)> = values.enumerate().filter(|e| e.1 > floor).collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    v.truncate(k);
    v
}
