//! What both NLP algorithms share: the options ([`SolverOptions`]), statuses and results, the
//! set-up (bounds, derivative test, scaling, the log's header), the KKT errors and the
//! termination test, least-squares multipliers, the BFGS update, the iteration log.
//! `sqp.rs` and `interior_point.rs` are peers on top of it; `driver.rs` chooses between them.

use crate::bfgs::BlockBfgs;
use crate::derivative_check::{check_derivatives, DerivativeCheckOptions};
use crate::kkt::KktSystem;
use crate::nlp::{EvalError, Nlp};
use crate::qp_interior_point::{distance, inf_norm, QpOptions};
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
    /// Scaled complementarity tolerance, IPOPT's `tol` (1e-8). The SQP's interior-point QP
    /// can leave multipliers whose complementarity stalls near 1e-7 on collocation problems
    /// (the swing-up warm start in tests/collocation.rs): pass 1e-6 there.
    pub tol_complementarity: f64,
    /// "Acceptable" tolerances, reached for `acceptable_iter` consecutive iterations.
    pub acceptable_primal: f64,
    pub acceptable_dual: f64,
    pub acceptable_iter: usize,
    pub max_iter: usize,
    /// Wall-clock limit (default 10 minutes: the gait solves in seconds, the whole HS suite in
    /// under one; an hour, the earlier default, let a stalled solve hold a user's program).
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
            tol_complementarity: 1e-8,
            acceptable_primal: 1e-6,
            acceptable_dual: 1e-4,
            acceptable_iter: 15,
            max_iter: 1000,
            max_time: Duration::from_secs(600),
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

pub(crate) struct Run<'o> {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) opts: &'o SolverOptions,
    pub(crate) start: Instant,
    pub(crate) qp_time: Duration,
    pub(crate) qp_iterations: usize,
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
    /// Counts a restoration phase's QP work (its iterations and time).
    pub(crate) fn add_restoration(&mut self, qp_iterations: usize, qp_time: Duration) {
        self.qp_iterations += qp_iterations;
        self.qp_time += qp_time;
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
    let x_user = x.clone();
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
    sp.exact_hessian = exact;
    let run = Run::new(n, m, opts, start);
    // IPOPT's gradient-based scaling reads the derivatives at the user's x₀, before it is
    // moved into the bounds: hs109 starts at 0, and at its projection (x₅…x₇ = 196) the rows'
    // gradients are 10⁵ and scaled them by 10⁻³ (the SQP then ran to max_iter). Where the
    // user's point cannot be evaluated (outside a log's domain), the projected one is used.
    if x_user == x || sp.choose_scales(&x_user, opts.scaling).is_err() {
        if let Err(e) = sp.choose_scales(&x, opts.scaling) {
            return Err(Box::new(run.failure(&sp, x, Status::EvaluationError, e)));
        }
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
pub(crate) fn least_squares_multipliers(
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
pub(crate) fn side_complementarity(mult: f64, slack_lo: f64, slack_hi: f64) -> f64 {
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

/// Whether a row value lies at (within a relative `tol`) or beyond its lower and its upper bound.
pub(crate) fn on_bounds(c: f64, lo: f64, hi: f64, tol: f64) -> (bool, bool) {
    (
        c <= lo + tol * (1.0 + lo.abs()),
        c >= hi - tol * (1.0 + hi.abs()),
    )
}

/// Whether v lies within a relative `tol` of a finite bound.
pub(crate) fn near(v: f64, bound: f64, tol: f64) -> bool {
    bound.is_finite() && (v - bound).abs() <= tol * (1.0 + bound.abs())
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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

pub(crate) fn print_iteration(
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

pub(crate) fn print_summary(r: &SolveResult, evaluations: usize) {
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
pub(crate) fn largest(
    values: impl Iterator<Item = f64>,
    floor: f64,
    k: usize,
) -> Vec<(usize, f64)> {
    let mut v: Vec<(usize, f64)> = values.enumerate().filter(|e| e.1 > floor).collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    v.truncate(k);
    v
}
