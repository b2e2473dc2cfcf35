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

use crate::filter::{Acceptance, Filter};
use crate::kkt::KktSystem;
use crate::nlp::{EvalError, Nlp};
use crate::qp_interior_point::{self, distance, inf_norm, violation, Qp};
use crate::restoration::{self, Target};
use crate::scaling::Scaled;
use crate::solver::*;
use std::time::Instant;

/// The SQP on an NLP without fixed variables (the driver removes them).
pub(crate) fn solve_with_observer<P: Nlp + ?Sized>(
    nlp: &P,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&IterationInfo) -> bool,
) -> SolveResult {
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
                run.add_restoration(r.qp_iterations, r.qp_time);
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
            filter.alpha_min(viol, grad_d)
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
