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
use crate::filter::{Acceptance, Filter};
use crate::kkt::KktSystem;
use crate::nlp::{EvalError, Nlp};
use crate::qp_interior_point::{self, distance, inf_norm, violation, Qp, QpSolution};
use crate::restoration::{self, Target};
use crate::scaling::Scaled;
use crate::solver::*;
use std::time::Instant;

/// The SQP on an NLP without fixed variables (the driver removes them). Each iteration:
/// optimality test, the Lagrangian's Hessian convexified on the working set, the elastic QP
/// subproblem (raising ν while it buys feasibility), the merit penalty, the line search, then
/// the step or the feasibility restoration.
pub(crate) fn solve_with_observer<P: Nlp + ?Sized>(
    nlp: &P,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&IterationInfo) -> bool,
) -> SolveResult {
    let mut sqp = match Sqp::new(nlp, opts) {
        Ok(s) => s,
        Err(failure) => return *failure,
    };
    loop {
        let err = sqp.optimality_errors();
        let go_on = sqp.log(&err, observer);
        if let Err(stop) = sqp.iteration(&err, go_on, observer) {
            let err = stop.err.unwrap_or(err);
            return sqp.result(stop.status, stop.message, &err);
        }
    }
}

/// Why the iterations end: the status, its detail, and the errors to report when they are
/// not those of the iteration's start (after a restoration).
struct Stop {
    status: Status,
    message: String,
    err: Option<KktErrors>,
}

impl Stop {
    fn new(status: Status, message: String) -> Self {
        Self {
            status,
            message,
            err: None,
        }
    }
}

/// The SQP's state between iterations.
struct Sqp<'a, 'o, P: Nlp + ?Sized> {
    nlp: &'a P,
    opts: &'o SolverOptions,
    run: Run<'o>,
    sp: Scaled<'a, P>,
    n: usize,
    m: usize,
    xl: Vec<f64>,
    xu: Vec<f64>,
    cl: Vec<f64>,
    cu: Vec<f64>,
    kkt: KktSystem,
    bfgs: Option<BlockBfgs>,
    hess: Vec<f64>,
    /// The iterate and f, ∇f, c, J there (scaled); row and bound multipliers.
    x: Vec<f64>,
    f: f64,
    g: Vec<f64>,
    c: Vec<f64>,
    jac: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    /// Merit penalty π; the QP's elastic penalty ν, its start and its largest value.
    pi: f64,
    nu: f64,
    nu_init: f64,
    nu_max: f64,
    acceptable_count: usize,
    infeasible_count: usize,
    negligible_steps: usize,
    /// ‖d‖, α, δ_w, ls, QP iterations and flag of the last step, for the log.
    last: (f64, f64, f64, usize, usize, char),
    delta_w_last: f64,
    radius: f64,
    idle_restorations: usize,
    unconverged_retries: usize,
    filter: Filter,
    iter: usize,
}

/// The QP subproblem's outcome: its solution, the box it was solved in, and what the penalty
/// loop learnt.
struct Subproblem {
    sol: QpSolution,
    dl: Vec<f64>,
    du: Vec<f64>,
    /// ℓ1 violation at x.
    viol: f64,
    qp_iters: usize,
    nu_raised: bool,
    /// The linearisation stays inconsistent whatever ν.
    inconsistent: bool,
}

/// The merit function's penalty π, the predicted reduction and φ at x.
struct Merit {
    pred: f64,
    phi0: f64,
}

/// What the line search found: the accepted (x, f, c), how the filter took it, backtracks,
/// flag, failed evaluations, α.
struct Search {
    accepted: Option<(Vec<f64>, f64, Vec<f64>)>,
    acceptance: Option<Acceptance>,
    ls: usize,
    flag: char,
    eval_failures: usize,
    alpha: f64,
}

impl<'a, 'o, P: Nlp + ?Sized> Sqp<'a, 'o, P> {
    fn new(nlp: &'a P, opts: &'o SolverOptions) -> Result<Self, Box<SolveResult>> {
        let start = Instant::now();
        let header = (
            "SQP (elastic interior-point QP, faer LDLᵀ)",
            "iter    objective    inf_pr   inf_du   ||d||   lg(rg)  alpha    ls  qp",
        );
        let (setup, run) = set_up(nlp, opts, start, header)?;
        let Setup {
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
            mut sp,
        } = setup;
        let mut kkt = KktSystem::new(n, m, hess_structure.clone(), jac_structure);
        let nj = sp.jac_rows.len();
        let (mut g, mut c, mut jac) = (vec![0.0; n], vec![0.0; m], vec![0.0; nj]);
        let f = match eval_point(&mut sp, &x, &mut g, &mut c, &mut jac) {
            Ok(f) => f,
            Err(e) => return Err(Box::new(run.failure(&sp, x, Status::EvaluationError, e))),
        };
        let y = initial_multipliers(&mut kkt, &g, &c, &cl, &cu, &jac, opts);
        let nu = 1e2 * (1.0 + inf_norm(&g));
        let filter = Filter::new(violation(&c, &cl, &cu).0);
        Ok(Self {
            nlp,
            opts,
            run,
            n,
            m,
            kkt,
            bfgs,
            hess: vec![0.0; hess_structure.len()],
            f,
            y,
            z: vec![0.0; n],
            pi: 1.0,
            nu,
            nu_init: nu,
            nu_max: 1e10 * (1.0 + inf_norm(&g)),
            acceptable_count: 0,
            infeasible_count: 0,
            negligible_steps: 0,
            last: (0.0, 1.0, 0.0, 0, 0, ' '),
            delta_w_last: opts.qp.delta_w_init,
            radius: opts.trust_radius,
            idle_restorations: 0,
            unconverged_retries: 0,
            filter,
            iter: 0,
            sp,
            xl,
            xu,
            cl,
            cu,
            x,
            g,
            c,
            jac,
        })
    }

    fn optimality_errors(&self) -> KktErrors {
        kkt_errors(
            &self.x, &self.xl, &self.xu, &self.g, &self.c, &self.cl, &self.cu, &self.y, &self.z,
            &self.jac, &self.kkt, &self.sp,
        )
    }

    /// The iteration's log line, then the observer (false: stop).
    fn log(&self, err: &KktErrors, observer: &mut dyn FnMut(&IterationInfo) -> bool) -> bool {
        let f = self.f / self.sp.obj_scale;
        if self.opts.print_level >= 2 {
            print_iteration(self.iter, f, err.unscaled_violation, err.inf_du, self.last);
        }
        observer(&IterationInfo {
            iter: self.iter,
            objective: f,
            inf_pr: err.inf_pr,
            inf_du: err.inf_du,
            step_norm: self.last.0,
            alpha: self.last.1,
            delta_w: self.last.2,
        })
    }

    fn result(&self, status: Status, message: String, err: &KktErrors) -> SolveResult {
        let (sp, kkt) = (&self.sp, &self.kkt);
        let x = self.x.clone();
        self.run.result(
            sp, kkt, status, message, x, self.f, &self.y, &self.z, err, self.iter,
        )
    }

    /// One iteration; `Err` ends the solve.
    fn iteration(
        &mut self,
        err: &KktErrors,
        go_on: bool,
        observer: &mut dyn FnMut(&IterationInfo) -> bool,
    ) -> Result<(), Stop> {
        self.termination_test(err, go_on)?;
        self.lagrangian_hessian()?;
        let (fixed, delta_conv) = self.convexify()?;
        let sub = self.subproblem(&fixed, delta_conv);
        if sub.inconsistent {
            // Elastic mode cannot restore consistency.
            return self.restoration(sub.viol, observer);
        }
        let mut sub = sub;
        if sub.sol.delta_w > 0.0 {
            self.delta_w_last = (sub.sol.delta_w / 3.0).max(1e-20);
        }
        self.snap_to_bounds(&mut sub);
        let dnorm = inf_norm(&sub.sol.d);
        if self.retry_in_smaller_region(&sub, dnorm) {
            return Ok(());
        }
        self.local_infeasibility_test(err, &sub, dnorm)?;
        let merit = self.merit_penalty(&sub);
        let search = self.line_search(&sub, &merit, dnorm);
        let by_filter = self.opts.line_search == LineSearch::Filter;
        if search.accepted.is_none()
            && by_filter
            && err.inf_pr > self.opts.tol_primal
            && search.eval_failures < search.ls
        {
            // No step is acceptable to the filter: restore feasibility.
            return self.restoration(sub.viol, observer);
        }
        if by_filter && search.acceptance == Some(Acceptance::Violation) {
            self.filter.add(sub.viol, self.f);
        }
        self.take_step(err, search, &sub, dnorm)
    }

    fn termination_test(&mut self, err: &KktErrors, go_on: bool) -> Result<(), Stop> {
        let f = self.f / self.sp.obj_scale;
        match termination(
            err,
            self.opts,
            &mut self.acceptable_count,
            f,
            &self.x,
            self.iter,
            self.run.start,
            go_on,
        ) {
            Some((status, message)) => Err(Stop::new(status, message)),
            None => Ok(()),
        }
    }

    /// The Hessian of the Lagrangian at (x, y), or its quasi-Newton approximation.
    fn lagrangian_hessian(&mut self) -> Result<(), Stop> {
        match &self.bfgs {
            Some(b) => b.values(&mut self.hess),
            None => {
                if let Err(e) = self.sp.hessian(&self.x, &self.y, &mut self.hess) {
                    return Err(Stop::new(Status::EvaluationError, e.to_string()));
                }
            }
        }
        Ok(())
    }

    /// Convexifies H on the working set (equality rows, rows active or violated at x or with
    /// a multiplier, variables on a bound held fixed): H + δI must be positive definite on
    /// its null space, or the elastic QP may be unbounded along negative curvature. Returns
    /// the fixed variables' weights and δ.
    fn convexify(&mut self) -> Result<(Vec<f64>, f64), Stop> {
        let (n, m) = (self.n, self.m);
        let (x, c, y) = (&self.x, &self.c, &self.y);
        let (xl, xu, cl, cu) = (&self.xl, &self.xu, &self.cl, &self.cu);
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
        let conv = self.kkt.factorize_convexified(
            &self.hess,
            &self.jac,
            &fixed,
            &working,
            0.0,
            self.delta_w_last,
        );
        // δ_last/3 may be far above what this iterate needs (a shift needed once decays only
        // ×3 per iteration, and each step is limited to ‖g‖/δ): probe downwards.
        let conv = conv.map(|mut delta| {
            if delta > 0.0 && delta <= self.delta_w_last {
                for _ in 0..4 {
                    let lower = delta / 10.0;
                    self.kkt
                        .assemble(&self.hess, &self.jac, &fixed, lower, &working);
                    let inertia = self.kkt.factorize();
                    if !self.kkt.has_correct_inertia(inertia) {
                        break;
                    }
                    delta = lower;
                }
            }
            delta
        });
        match conv {
            Some(delta_conv) => Ok((fixed, delta_conv)),
            None => Err(Stop::new(
                Status::EvaluationError,
                "Hessian cannot be convexified (not finite?)".into(),
            )),
        }
    }

    /// The QP subproblem inside a safeguard box, raising ν while the linearisation stays
    /// elastic.
    fn subproblem(&mut self, fixed: &[f64], mut delta_conv: f64) -> Subproblem {
        let (n, m, opts) = (self.n, self.m, self.opts);
        let (dl, du, guard) = step_box(&self.x, &self.xl, &self.xu, self.radius);
        let viol = violation(&self.c, &self.cl, &self.cu).0;
        let mut qp_opts = opts.qp;
        qp_opts.delta_w_init = self.delta_w_last;
        let mut sol;
        let mut qp_iters = 0;
        let mut full_convexification = false;
        let mut previous_violation: Option<f64> = None;
        let mut nu_raised = false;
        let mut stalls = 0;
        let nu_first = self.nu;
        let inconsistent;
        loop {
            let qp = Qp {
                hess: &self.hess,
                jac: &self.jac,
                g: &self.g,
                c: &self.c,
                d_lower: &dl,
                d_upper: &du,
                c_lower: &self.cl,
                c_upper: &self.cu,
                nu: self.nu,
                delta_w_min: delta_conv,
            };
            let t = Instant::now();
            sol = qp_interior_point::solve(&mut self.kkt, &qp, &qp_opts);
            self.run.qp_time += t.elapsed();
            qp_iters += sol.iterations;
            let on_guard = (0..n).any(|j| sol.d[j].abs() >= 0.99 * guard[j]);
            if opts.print_level >= 4 {
                println!(
                    "      QP: ν {:.1e} δ_min {delta_conv:.1e} → δ {:.1e}, {} it, converged {}, ‖d‖∞ {:.3e}, v_lin {:.3e} (v {viol:.3e}), guard {on_guard}, ‖y‖∞ {:.2e}, ‖H‖∞ {:.2e}",
                    self.nu, sol.delta_w, sol.iterations, sol.converged, inf_norm(&sol.d), sol.linear_violation,
                    inf_norm(&self.y), inf_norm(&self.hess)
                );
            }
            if opts.print_level >= 5 {
                let mut ad = vec![0.0; m];
                self.kkt.jac_mul(&self.jac, &sol.d, &mut ad);
                let (c, cl, cu) = (&self.c, &self.cl, &self.cu);
                let left = (0..m).map(|i| distance(c[i] + ad[i], cl[i], cu[i]));
                for (i, v) in largest(left, 1e-9, 4) {
                    println!("        linearisation leaves {} violated by {v:.3e} (c {:.3e}, bounds [{:.3e}, {:.3e}])", self.nlp.constraint_name(i), c[i], cl[i], cu[i]);
                }
                for (i, v) in largest(sol.y.iter().map(|v| v.abs()), 0.0, 4) {
                    println!(
                        "        multiplier of {}: {v:.3e}",
                        self.nlp.constraint_name(i)
                    );
                }
            }
            // A step along which the QP's own ℓ1 penalty f + ν v rises to first order is no
            // descent direction for any merit function: the QP is nonconvex along it (a local
            // minimiser of a nonconvex QP need not descend), so the working-set
            // convexification was not enough.
            let ascent = dot(&self.g, &sol.d) - self.nu * (viol - sol.linear_violation) > 0.0;
            if (on_guard || ascent) && !full_convexification {
                // Negative curvature outside the working set: make H + δI ≻ 0 everywhere.
                full_convexification = true;
                let free = vec![1e20; m];
                if let Some(dc) = self.kkt.factorize_convexified(
                    &self.hess,
                    &self.jac,
                    fixed,
                    &free,
                    delta_conv,
                    self.delta_w_last,
                ) {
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
            let held = held_by_trust_region(&sol.d, &self.x, self.radius);
            if stalls >= 3 {
                if held {
                    // The region, not ν, limits the linearisation (hs013's degenerate optimum,
                    // whose multipliers are unbounded): the Sℓ1QP step with the first ν.
                    self.nu = nu_first;
                    inconsistent = false;
                    break;
                }
                // The linearisation is inconsistent whatever ν: keep the smaller penalty.
                self.nu /= 10.0;
                inconsistent = elastic;
                break;
            }
            // A step held by the trust region may leave the linearisation elastic: that is
            // the Sℓ1QP step; a larger ν would only inflate the multipliers (and the Hessian).
            // Not one that leaves it more violated than d = 0 does: that is ν below the
            // multipliers trading feasibility for f (the gait's refinement stalled at v 3e-8,
            // v_lin 5e-7, ν 330 against ‖y‖ 328, backtracking to round-off).
            let sl1qp_step = held && sol.linear_violation < viol;
            if !elastic || self.nu >= self.nu_max || sl1qp_step {
                inconsistent = elastic && !held;
                break;
            }
            previous_violation = Some(sol.linear_violation);
            self.nu = (self.nu * 10.0).min(self.nu_max);
            nu_raised = true;
        }
        self.run.qp_iterations += qp_iters;
        // A penalty left large by an elastic phase is brought back once the multipliers no
        // longer need it.
        if sol.linear_violation <= 0.1 * viol + 0.1 * opts.tol_primal
            && inf_norm(&sol.y) < 1e-2 * self.nu
        {
            self.nu = (self.nu / 10.0).max(self.nu_init);
        }
        Subproblem {
            sol,
            dl,
            du,
            viol,
            qp_iters,
            nu_raised,
            inconsistent,
        }
    }

    /// Puts d exactly on the bounds the QP holds active (the interior point leaves it ~μ away).
    fn snap_to_bounds(&self, sub: &mut Subproblem) {
        let (x, xl, xu) = (&self.x, &self.xl, &self.xu);
        let (sol, dl, du) = (&mut sub.sol, &sub.dl, &sub.du);
        for j in 0..self.n {
            let near = 1e-8 * (1.0 + x[j].abs());
            if sol.z[j] > 0.0 && sol.d[j] - dl[j] <= near && dl[j] == xl[j] - x[j] {
                sol.d[j] = dl[j];
            } else if sol.z[j] < 0.0 && du[j] - sol.d[j] <= near && du[j] == xu[j] - x[j] {
                sol.d[j] = du[j];
            }
        }
    }

    /// A QP stopped unconverged may return an ascent direction that gains no feasibility; no
    /// line search may take it (at θ = 0 a filter would, uphill). The QP is solved again in a
    /// trust region ten times smaller, up to five times, before the step is left to the line
    /// search (which rejects it). True: solve again.
    fn retry_in_smaller_region(&mut self, sub: &Subproblem, dnorm: f64) -> bool {
        let sol = &sub.sol;
        let useless = !sol.converged
            && dot(&self.g, &sol.d) >= 0.0
            && sub.viol - sol.linear_violation <= 1e-12 * (1.0 + sub.viol);
        if useless && self.unconverged_retries < 5 && dnorm > 0.0 {
            self.unconverged_retries += 1;
            let scale = 1.0 + inf_norm(&self.x);
            self.radius = (0.1 * dnorm / scale).min(self.radius);
            return true;
        }
        self.unconverged_retries = 0;
        false
    }

    /// Local infeasibility: the violation is stationary — a larger ν buys no first-order
    /// decrease and the steps have become negligible — for three iterations in a row.
    fn local_infeasibility_test(
        &mut self,
        err: &KktErrors,
        sub: &Subproblem,
        dnorm: f64,
    ) -> Result<(), Stop> {
        let (sol, viol) = (&sub.sol, sub.viol);
        let stationary_violation = err.inf_pr > self.opts.tol_primal
            && (sub.nu_raised || self.nu >= self.nu_max)
            && sol.converged
            && viol - sol.linear_violation <= 1e-6 * viol
            && dnorm <= 1e-6 * (1.0 + inf_norm(&self.x));
        self.infeasible_count = if stationary_violation {
            self.infeasible_count + 1
        } else {
            0
        };
        if self.infeasible_count >= 3 {
            return Err(Stop::new(
                Status::Infeasible,
                format!(
                    "constraint violation {:.3e} cannot be reduced to first order",
                    err.unscaled_violation
                ),
            ));
        }
        Ok(())
    }

    /// Merit penalty: π ≥ ‖y_QP‖∞ and a predicted reduction ≥ ρ π (v − v_lin).
    fn merit_penalty(&mut self, sub: &Subproblem) -> Merit {
        let (sol, viol) = (&sub.sol, sub.viol);
        let d = &sol.d;
        let mut hd = vec![0.0; self.n];
        self.kkt.hess_mul(&self.hess, d, &mut hd);
        let quad = dot(&self.g, d) + 0.5 * (dot(d, &hd) + sol.delta_w * dot(d, d));
        let dv = viol - sol.linear_violation;
        let mut pi_needed = 1.01 * inf_norm(&sol.y);
        if dv > 1e-14 * (1.0 + viol) {
            pi_needed = pi_needed.max(quad / (0.9 * dv) + 1e-8);
        }
        // Monotone, except that a penalty left far too large by an early elastic phase is
        // brought back: it would otherwise block every step along curved constraints.
        self.pi = if self.pi > 10.0 * pi_needed {
            2.0 * pi_needed
        } else {
            self.pi.max(pi_needed)
        };
        Merit {
            pred: -quad + self.pi * dv,
            phi0: self.f + self.pi * viol,
        }
    }

    /// Backtracking by the filter (or Armijo on the ℓ1 merit), with second-order corrections
    /// on the first trial.
    fn line_search(&mut self, sub: &Subproblem, merit: &Merit, dnorm: f64) -> Search {
        let (n, m, opts) = (self.n, self.m, self.opts);
        let (d, viol, f, pi) = (&sub.sol.d, sub.viol, self.f, self.pi);
        let phi0 = merit.phi0;
        let mut s = Search {
            accepted: None,
            acceptance: None,
            ls: 0,
            flag: ' ',
            eval_failures: 0,
            alpha: 1.0,
        };
        let mut c_trial = vec![0.0; m];
        // Round-off regime: a negligible step with no predicted decrease is taken as is. A
        // QP that failed to give a descent direction must still decrease φ (Armijo with 0).
        let tiny =
            merit.pred <= 1e-16 * (1.0 + phi0.abs()) && dnorm <= 1e-10 * (1.0 + inf_norm(&self.x));
        let pred = merit.pred.max(0.0);
        let grad_d = dot(&self.g, d);
        let by_filter = opts.line_search == LineSearch::Filter;
        // Below α_min no trial can be expected to pass (the filter's bound vanishes at θ = 0).
        let alpha_min = if by_filter {
            self.filter.alpha_min(viol, grad_d)
        } else {
            1e-12
        };
        // Whether the trial (f, φ, v) at step α is accepted.
        let filter = &self.filter;
        let judge = |acceptance: &mut Option<Acceptance>,
                     alpha: f64,
                     ft: f64,
                     phit: f64,
                     vt: f64|
         -> bool {
            if by_filter {
                *acceptance = filter.judge((viol, f), grad_d, alpha, (vt, ft));
                tiny || acceptance.is_some()
            } else {
                tiny || phit <= phi0 - 1e-4 * alpha * pred
            }
        };
        let (x, xl, xu) = (&self.x, &self.xl, &self.xu);
        let (cl, cu) = (&self.cl, &self.cu);
        loop {
            let alpha = s.alpha;
            let xt: Vec<f64> = (0..n)
                .map(|j| (x[j] + alpha * d[j]).clamp(xl[j], xu[j]))
                .collect();
            match trial_merit(&mut self.sp, &xt, &mut c_trial, cl, cu, pi) {
                Ok((ft, phit, vt)) => {
                    if opts.print_level >= 5 {
                        println!(
                            "        trial α {alpha:.2e}: Δf {:.3e}, Δv {:.3e}, Δφ {:.3e} (π {pi:.2e}, predicted {:.3e}, ∇f·d {:.3e})",
                            ft - f, vt - viol, phit - phi0, -alpha * pred, alpha * grad_d
                        );
                    }
                    if judge(&mut s.acceptance, alpha, ft, phit, vt) {
                        s.accepted = Some((xt, ft, c_trial.clone()));
                        return s;
                    }
                    if s.ls == 0 && vt > viol && self.kkt.is_factored() {
                        // Second-order corrections (up to 3): re-solve the final QP system for
                        // the constraints' curvature, K [d̂; ŷ] = [0; −(c(x+d+d̂…) − c − A d)].
                        let (kkt, jac, c) = (&mut self.kkt, &self.jac, &self.c);
                        let mut ad = vec![0.0; m];
                        kkt.jac_mul(jac, d, &mut ad);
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
                                jac,
                                &xs.iter().zip(x).map(|(a, b)| a - b).collect::<Vec<_>>(),
                                &mut ad,
                            );
                            let Ok((fs, phis, vs)) =
                                trial_merit(&mut self.sp, &xs, &mut c_soc, cl, cu, pi)
                            else {
                                break;
                            };
                            if judge(&mut s.acceptance, 1.0, fs, phis, vs) {
                                s.flag = 's';
                                s.accepted = Some((xs.clone(), fs, c_soc.clone()));
                                return s;
                            }
                            if vs > 0.99 * v_soc {
                                break;
                            }
                            v_soc = vs;
                        }
                    }
                }
                Err(_) => {
                    s.eval_failures += 1;
                    s.flag = 'e';
                }
            }
            s.ls += 1;
            s.alpha *= 0.5;
            if s.alpha < alpha_min {
                return s;
            }
        }
    }

    /// The accepted step (or the end, when there is none): derivatives at the new point, the
    /// QP's multipliers, the quasi-Newton update, the trust region.
    fn take_step(
        &mut self,
        err: &KktErrors,
        s: Search,
        sub: &Subproblem,
        dnorm: f64,
    ) -> Result<(), Stop> {
        let (n, opts) = (self.n, self.opts);
        let acceptable = err.inf_pr <= opts.acceptable_primal
            && err.inf_du <= opts.acceptable_dual
            && err.compl <= opts.acceptable_dual;
        let Some((x_new, f_new, c_new)) = s.accepted else {
            let (status, msg) = if s.eval_failures == s.ls {
                (
                    Status::EvaluationError,
                    "every trial point failed to evaluate".to_string(),
                )
            } else if acceptable {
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
            return Err(Stop::new(status, msg));
        };
        // A failure of the derivatives here ends the solve.
        let (mut g_new, mut jac_new) = (vec![0.0; n], vec![0.0; self.jac.len()]);
        if let Err(e) = self
            .sp
            .gradient(&x_new, &mut g_new)
            .and_then(|_| self.sp.jacobian(&x_new, &mut jac_new))
        {
            return Err(Stop::new(Status::EvaluationError, e.to_string()));
        }
        // The QP's multipliers are taken in full whatever α: with a damped update a short step
        // would keep a stale Lagrangian Hessian and the next QP would repeat the same step.
        let sol = &sub.sol;
        self.y.clone_from(&sol.y);
        let at_penalty = sol.y.iter().any(|v| v.abs() >= 0.99 * self.nu);
        if self.bfgs.is_none() && at_penalty && sol.linear_violation > 0.1 * opts.tol_primal {
            // An elastic step's multipliers are ±ν on the rows it leaves violated: not
            // estimates of the problem's. In the next exact Hessian they raise its shift with
            // ν, and ν with the shift (the hang glider ran ν and ‖y‖∞ up to 1e10 in 14
            // iterations). The least-squares multipliers at the new point instead, as after
            // restoration.
            let (cl, cu) = (&self.cl, &self.cu);
            self.y = initial_multipliers(&mut self.kkt, &g_new, &c_new, cl, cu, &jac_new, opts);
        }
        self.z.clone_from(&sol.z);
        if let Some(b) = self.bfgs.as_mut() {
            let (x, g, jac) = (&self.x, &self.g, &self.jac);
            bfgs_update(b, &self.kkt, x, &x_new, g, &g_new, jac, &jac_new, &self.y);
        }
        let step_norm = (0..n).fold(0.0f64, |a, j| a.max((x_new[j] - self.x[j]).abs()));
        // A step below round-off makes no progress: stop rather than loop.
        self.negligible_steps = if step_norm <= 1e-14 * (1.0 + inf_norm(&self.x)) {
            self.negligible_steps + 1
        } else {
            0
        };
        if self.negligible_steps >= 3 {
            let status = if acceptable {
                Status::Acceptable
            } else {
                Status::LineSearchFailed
            };
            return Err(Stop::new(
                status,
                format!("steps below round-off (‖Δx‖∞ = {step_norm:.1e})"),
            ));
        }
        if self.radius.is_finite() {
            self.radius = if s.ls > 0 {
                (0.5 * self.radius).max(1e-6)
            } else if held_by_trust_region(&sol.d, &self.x, self.radius) {
                (2.0 * self.radius).min(1e6)
            } else {
                self.radius
            };
        }
        self.last = (step_norm, s.alpha, sol.delta_w, s.ls, sub.qp_iters, s.flag);
        self.x = x_new;
        self.f = f_new;
        self.c = c_new;
        self.g = g_new;
        self.jac = jac_new;
        self.iter += 1;
        Ok(())
    }

    /// Feasibility restoration: reduce the violation alone, then resume from the restored
    /// point with fresh multipliers, penalties and a filter that keeps the point left
    /// (`viol`, the violation there).
    fn restoration(
        &mut self,
        viol: f64,
        observer: &mut dyn FnMut(&IterationInfo) -> bool,
    ) -> Result<(), Stop> {
        let opts = self.opts;
        let target = Target {
            factor: 0.1,
            max_iter: opts.max_iter.saturating_sub(self.iter),
            first_iter: self.iter,
            observer,
        };
        let bounds = (&self.xl[..], &self.xu[..], &self.cl[..], &self.cu[..]);
        let r = restoration::restore(
            &mut self.sp,
            &mut self.kkt,
            &mut self.x,
            &mut self.c,
            &mut self.jac,
            bounds,
            opts,
            target,
        );
        self.run.add_restoration(r.qp_iterations, r.qp_time);
        self.iter += r.iterations;
        self.y.iter_mut().for_each(|v| *v = 0.0);
        self.z.iter_mut().for_each(|v| *v = 0.0);
        let evaluated = eval_point(
            &mut self.sp,
            &self.x,
            &mut self.g,
            &mut self.c,
            &mut self.jac,
        );
        let err = self.optimality_errors();
        let (status, msg) = match (r.outcome, evaluated) {
            (_, Err(e)) | (restoration::Outcome::Failed(e), _) => {
                (Status::EvaluationError, e.to_string())
            }
            (outcome, Ok(fr)) => {
                self.f = fr;
                match outcome {
                    restoration::Outcome::Infeasible(msg) => (Status::Infeasible, msg),
                    restoration::Outcome::Stopped => (
                        Status::UserRequestedStop,
                        "in the restoration phase".to_string(),
                    ),
                    restoration::Outcome::IterationLimit => (
                        Status::MaxIterations,
                        "in the restoration phase".to_string(),
                    ),
                    _ => (Status::Solved, String::new()),
                }
            }
        };
        let stop = |status, message| Stop {
            status,
            message,
            err: Some(err),
        };
        if status != Status::Solved {
            return Err(stop(status, msg));
        }
        // A restoration that changed nothing (the point was feasible enough) would restart
        // the same iteration: the next QP gets the largest penalty instead, and a second such
        // restoration in a row ends the solve.
        if r.iterations == 0 {
            self.idle_restorations += 1;
            if self.idle_restorations >= 2 {
                return Err(stop(
                    Status::LineSearchFailed,
                    format!(
                        "no progress: the linearisation is inconsistent even with the largest penalty ν = {:.1e} at a point the restoration cannot improve",
                        self.nu_max
                    ),
                ));
            }
            self.nu = self.nu_max;
            return Ok(());
        }
        self.idle_restorations = 0;
        self.filter.add(viol, self.f);
        self.nu = self.nu_init;
        self.pi = 1.0;
        self.delta_w_last = opts.qp.delta_w_init;
        self.last = (0.0, 1.0, 0.0, 0, 0, 'r');
        Ok(())
    }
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

/// Whether a finite trust region holds the step d (some component on its boundary).
fn held_by_trust_region(d: &[f64], x: &[f64], radius: f64) -> bool {
    radius.is_finite()
        && d.iter()
            .zip(x)
            .any(|(dj, xj)| dj.abs() >= 0.99 * radius * (1.0 + xj.abs()))
}
