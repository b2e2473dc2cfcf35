//! Primal–dual interior-point method with a filter line search: the algorithm of IPOPT
//! (Wächter & Biegler, Math. Program. 106, 2006; equation numbers below are that paper's).
//!
//! Each inequality row gets a slack, cᵢ(x) − sᵢ = 0 with c_L ≤ s ≤ c_U, and every finite bound
//! of x and s a logarithmic barrier. One Newton step on the barrier problem's primal–dual
//! equations is one factorisation of the same KKT matrix the SQP's subproblem uses
//! (`kkt.rs`), with the bound multipliers and slacks eliminated exactly:
//!
//! ```text
//!   [ W + Σₓ + δ_w I    Jᵀ ] [dx]     [ ∇φ_μ(x) + Jᵀy              ]
//!   [ J                −D  ] [dy] = − [ c − s + (∇φ_μ(s) − y) / Σₛ  ]     D = Σₛ⁻¹ (+ δ_c)
//! ```
//!
//! so an iteration costs one factorisation (plus inertia corrections), where the SQP's
//! interior-point QP needs ten to twenty. The barrier parameter μ falls monotonically
//! (Fiacco–McCormick, eq. 7); steps keep a fraction τ of the distance to the bounds (eq. 15);
//! the filter (`filter.rs`) judges (θ, φ_μ) with second-order corrections (§2.4); a line
//! search that fails hands over to the SQP's feasibility restoration (`restoration.rs`).

use crate::bfgs::BlockBfgs;
use crate::filter::{Acceptance, Filter};
use crate::kkt::KktSystem;
use crate::nlp::EvalError;
use crate::nlp::Nlp;
use crate::qp_interior_point::inf_norm;
use crate::restoration::{self, Target};
use crate::scaling::Scaled;
use crate::solver::{
    bfgs_update, eval_point, initial_multipliers, kkt_errors, set_up, termination, IterationInfo,
    KktErrors, Run, Setup, SolveResult, SolverOptions, Status,
};
use std::time::Instant;

/// IPOPT's defaults: bound_push, bound_frac, κ_Σ (eq. 16), κ_ε, κ_μ, θ_μ (eq. 7), τ_min.
const BOUND_PUSH: f64 = 1e-2;
const BOUND_FRAC: f64 = 1e-2;
const KAPPA_SIGMA: f64 = 1e10;
const KAPPA_EPS: f64 = 10.0;
const KAPPA_MU: f64 = 0.2;
const THETA_MU: f64 = 1.5;
const TAU_MIN: f64 = 0.99;
const MAX_SOC: usize = 4;
/// Largest relative widening of the bounds (IPOPT's bound_relax_factor).
const BOUND_RELAX: f64 = 1e-8;

/// What a constraint row is to the barrier problem.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Row {
    /// c_L = c_U: no slack.
    Equality,
    /// A slack s ∈ [c_L, c_U] with at least one finite side.
    Slack,
    /// No finite bound: the row plays no part (y = 0).
    Free,
}

/// The barrier's primal variables p = (x, s) with their bounds and multipliers z_L, z_U ≥ 0
/// (zero on an infinite side). Entries of rows without a slack carry infinite bounds.
struct Bounded {
    lo: Vec<f64>,
    hi: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
}

impl Bounded {
    fn has_lo(&self, k: usize) -> bool {
        self.lo[k] > f64::NEG_INFINITY
    }
    fn has_hi(&self, k: usize) -> bool {
        self.hi[k] < f64::INFINITY
    }
    /// Σₖ = z_L/(p − p_L) + z_U/(p_U − p).
    fn sigma(&self, p: &[f64], k: usize) -> f64 {
        let mut s = 0.0;
        if self.has_lo(k) {
            s += self.zl[k] / (p[k] - self.lo[k]);
        }
        if self.has_hi(k) {
            s += self.zu[k] / (self.hi[k] - p[k]);
        }
        s
    }
    /// ∂/∂pₖ of −μ Σ ln(distance to the bounds).
    fn barrier_gradient(&self, p: &[f64], k: usize, mu: f64) -> f64 {
        let mut g = 0.0;
        if self.has_lo(k) {
            g -= mu / (p[k] - self.lo[k]);
        }
        if self.has_hi(k) {
            g += mu / (self.hi[k] - p[k]);
        }
        g
    }
    fn barrier(&self, p: &[f64], mu: f64) -> f64 {
        let mut b = 0.0;
        for k in 0..p.len() {
            if self.has_lo(k) {
                b -= mu * (p[k] - self.lo[k]).ln();
            }
            if self.has_hi(k) {
                b -= mu * (self.hi[k] - p[k]).ln();
            }
        }
        b
    }
    /// max |(p − p_L) z_L − μ|, |(p_U − p) z_U − μ| (the complementarity error of eq. 5).
    fn complementarity(&self, p: &[f64], mu: f64) -> f64 {
        let mut e = 0.0f64;
        for k in 0..p.len() {
            if self.has_lo(k) {
                e = e.max(((p[k] - self.lo[k]) * self.zl[k] - mu).abs());
            }
            if self.has_hi(k) {
                e = e.max(((self.hi[k] - p[k]) * self.zu[k] - mu).abs());
            }
        }
        e
    }
    /// Largest α ≤ 1 with p + α dp keeping the fraction τ of its distance to each bound (eq. 15).
    fn max_step(&self, p: &[f64], dp: &[f64], tau: f64) -> f64 {
        let mut a = 1.0f64;
        for k in 0..p.len() {
            if dp[k] < 0.0 && self.has_lo(k) {
                a = a.min(-tau * (p[k] - self.lo[k]) / dp[k]);
            }
            if dp[k] > 0.0 && self.has_hi(k) {
                a = a.min(tau * (self.hi[k] - p[k]) / dp[k]);
            }
        }
        a
    }
    /// The bound multipliers' Newton steps for the primal step dp (eq. 11).
    fn z_steps(&self, p: &[f64], dp: &[f64], mu: f64) -> (Vec<f64>, Vec<f64>) {
        let n = p.len();
        let (mut dzl, mut dzu) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            if self.has_lo(k) {
                let d = p[k] - self.lo[k];
                dzl[k] = mu / d - self.zl[k] - self.zl[k] / d * dp[k];
            }
            if self.has_hi(k) {
                let d = self.hi[k] - p[k];
                dzu[k] = mu / d - self.zu[k] + self.zu[k] / d * dp[k];
            }
        }
        (dzl, dzu)
    }
    /// Keeps each z within a factor κ_Σ of μ / distance (eq. 16): Σ stays a good model of the
    /// barrier's Hessian however far the multipliers strayed.
    fn safeguard(&mut self, p: &[f64], mu: f64) {
        for k in 0..p.len() {
            if self.has_lo(k) {
                let b = mu / (p[k] - self.lo[k]);
                self.zl[k] = self.zl[k].clamp(b / KAPPA_SIGMA, b * KAPPA_SIGMA);
            }
            if self.has_hi(k) {
                let b = mu / (self.hi[k] - p[k]);
                self.zu[k] = self.zu[k].clamp(b / KAPPA_SIGMA, b * KAPPA_SIGMA);
            }
        }
    }
    /// Moves p strictly inside its bounds (IPOPT's bound_push and bound_frac).
    fn push_inside(&self, p: &mut [f64]) {
        for k in 0..p.len() {
            let (lo, hi) = (self.lo[k], self.hi[k]);
            let width = hi - lo;
            if self.has_lo(k) {
                let push = (BOUND_PUSH * lo.abs().max(1.0)).min(BOUND_FRAC * width);
                p[k] = p[k].max(lo + push);
            }
            if self.has_hi(k) {
                let push = (BOUND_PUSH * hi.abs().max(1.0)).min(BOUND_FRAC * width);
                p[k] = p[k].min(hi - push);
            }
            if self.has_lo(k) && self.has_hi(k) && !(p[k] > lo && p[k] < hi) {
                p[k] = 0.5 * (lo + hi);
            }
        }
    }
    /// Resets the multipliers to μ / distance (the central path) where they exceed `cap`.
    fn reset_multipliers(&mut self, p: &[f64], mu: f64, cap: f64) {
        for k in 0..p.len() {
            if self.has_lo(k) {
                self.zl[k] = (mu / (p[k] - self.lo[k])).min(cap);
            }
            if self.has_hi(k) {
                self.zu[k] = (mu / (self.hi[k] - p[k])).min(cap);
            }
        }
    }
}

/// The primal–dual iterate: p = (x, s), row multipliers y, bound multipliers in `b`.
struct Iterate {
    p: Vec<f64>,
    y: Vec<f64>,
    b: Bounded,
}

/// Solves the NLP by the interior-point method (selected by [`crate::Algorithm`]); the same
/// options, result and log conventions as the SQP. Each iteration is IPOPT's: optimality
/// test, barrier update, search direction, filter line search, then the step or the
/// feasibility restoration.
pub fn solve_with_observer<P: Nlp + ?Sized>(
    nlp: &P,
    opts: &SolverOptions,
    observer: &mut dyn FnMut(&IterationInfo) -> bool,
) -> SolveResult {
    let mut ip = match InteriorPoint::new(nlp, opts) {
        Ok(ip) => ip,
        Err(failure) => return *failure,
    };
    loop {
        let (err, z) = ip.optimality_errors();
        let go_on = ip.log(&err, observer);
        if let Err((status, msg)) = ip.iteration(&err, go_on, observer) {
            return ip.result(status, msg, &z, &err);
        }
    }
}

/// Why the iterations end: the status and its detail.
type Stop = (Status, String);

/// The interior point's state between iterations.
struct InteriorPoint<'a, 'o, P: Nlp + ?Sized> {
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
    rows: Vec<Row>,
    it: Iterate,
    kkt: KktSystem,
    bfgs: Option<BlockBfgs>,
    hess: Vec<f64>,
    /// f, ∇f, c and J at the iterate (scaled).
    f: f64,
    g: Vec<f64>,
    c: Vec<f64>,
    jac: Vec<f64>,
    mu: f64,
    mu_min: f64,
    /// θ at the start: a new barrier problem's filter starts from it.
    theta0: f64,
    filter: Filter,
    regularisation: Regularisation,
    acceptable_count: usize,
    tiny_steps: usize,
    iter: usize,
    last: LogLine,
}

/// The Newton direction of one iteration and what its line search needs.
struct Direction {
    dp: Vec<f64>,
    dy: Vec<f64>,
    /// ∇φ_μ of (x, s), the rows' residuals, Σₛ.
    bgrad: Vec<f64>,
    residual_rows: Vec<f64>,
    sigma_s: Vec<f64>,
    delta_w: f64,
    /// Fraction to the boundary (eq. 15).
    tau: f64,
}

/// What a line search found: the accepted trial (none: the filter took no step), how the
/// filter accepted it, the backtracks, the log's flag, θ and φ_μ where it started, and the
/// rows at the last trial evaluated.
struct Search {
    accepted: Option<Accepted>,
    acceptance: Option<Acceptance>,
    ls: usize,
    flag: char,
    theta_cur: f64,
    phi_cur: f64,
    c_trial: Vec<f64>,
    /// ‖dx‖∞ of the direction.
    dnorm: f64,
}

impl<'a, 'o, P: Nlp + ?Sized> InteriorPoint<'a, 'o, P> {
    /// Set-up, slacks and bounds (relaxed), multipliers, the first evaluation.
    fn new(nlp: &'a P, opts: &'o SolverOptions) -> Result<Self, Box<SolveResult>> {
        let start = Instant::now();
        let header = (
            "Interior point (filter line search, faer LDLᵀ)",
            "iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du alpha_pr  ls",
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
        let rows: Vec<Row> = (0..m)
            .map(|i| {
                if cl[i] == cu[i] {
                    Row::Equality
                } else if cl[i].is_infinite() && cu[i].is_infinite() {
                    Row::Free
                } else {
                    Row::Slack
                }
            })
            .collect();
        let mut it = Iterate {
            p: x.iter()
                .copied()
                .chain(std::iter::repeat_n(0.0, m))
                .collect(),
            y: vec![0.0; m],
            b: Bounded {
                lo: (xl.iter().copied())
                    .chain((0..m).map(|i| slack(&rows, i, cl[i], f64::NEG_INFINITY)))
                    .collect(),
                hi: (xu.iter().copied())
                    .chain((0..m).map(|i| slack(&rows, i, cu[i], f64::INFINITY)))
                    .collect(),
                zl: vec![0.0; n + m],
                zu: vec![0.0; n + m],
            },
        };
        // IPOPT's bound_relax_factor: bounds widened (relatively) so that an optimum on a
        // bound stays a positive distance away from it in floating point; for the rows, by
        // less than the primal tolerance, which measures the violation of the original bounds.
        let relax = BOUND_RELAX.min(0.1 * opts.tol_primal);
        for k in 0..n + m {
            it.b.lo[k] -= relax * it.b.lo[k].abs().max(1.0);
            it.b.hi[k] += relax * it.b.hi[k].abs().max(1.0);
        }
        it.b.push_inside(&mut it.p);

        let mut kkt = KktSystem::new(n, m, hess_structure.clone(), jac_structure);
        let nj = sp.jac_rows.len();
        let (mut g, mut c, mut jac) = (vec![0.0; n], vec![0.0; m], vec![0.0; nj]);
        let f = match eval_point(&mut sp, &it.p[..n], &mut g, &mut c, &mut jac) {
            Ok(f) => f,
            Err(e) => {
                let x = it.p[..n].to_vec();
                return Err(Box::new(run.failure(&sp, x, Status::EvaluationError, e)));
            }
        };
        // Slacks start at the rows' values, pushed inside their bounds.
        for i in 0..m {
            it.p[n + i] = slack(&rows, i, c[i], 0.0);
        }
        it.b.push_inside(&mut it.p);
        for k in 0..n + m {
            if it.b.has_lo(k) {
                it.b.zl[k] = 1.0;
            }
            if it.b.has_hi(k) {
                it.b.zu[k] = 1.0;
            }
        }
        it.y = initial_multipliers(&mut kkt, &g, &c, &cl, &cu, &jac, opts);
        // Complementarity is measured against tol_dual; primal feasibility needs no smaller μ.
        let mu_min = 0.1 * opts.tol_dual.min(opts.tol_complementarity).min(1e-8);
        let mut ip = Self {
            nlp,
            opts,
            run,
            sp,
            n,
            m,
            xl,
            xu,
            cl,
            cu,
            rows,
            it,
            kkt,
            bfgs,
            hess: vec![0.0; hess_structure.len()],
            f,
            g,
            c,
            jac,
            mu: opts.mu_init,
            mu_min,
            theta0: 0.0,
            filter: Filter::new(0.0),
            regularisation: Regularisation::default(),
            acceptable_count: 0,
            tiny_steps: 0,
            iter: 0,
            last: LogLine::default(),
        };
        ip.theta0 = ip.theta(&ip.c, &ip.it.p);
        ip.filter = Filter::new(ip.theta0);
        Ok(ip)
    }

    /// The rows' violation θ at (c, p): equalities against their value, slack rows against s.
    fn theta(&self, c: &[f64], p: &[f64]) -> f64 {
        (0..self.m)
            .map(|i| match self.rows[i] {
                Row::Equality => (c[i] - self.cl[i]).abs(),
                Row::Slack => (c[i] - p[self.n + i]).abs(),
                Row::Free => 0.0,
            })
            .sum()
    }

    /// The NLP's optimality errors at the iterate, and z = z_L − z_U of the variables.
    fn optimality_errors(&self) -> (KktErrors, Vec<f64>) {
        let (n, it) = (self.n, &self.it);
        let x = &it.p[..n];
        let z: Vec<f64> = (0..n).map(|j| it.b.zl[j] - it.b.zu[j]).collect();
        let mut err = kkt_errors(
            x, &self.xl, &self.xu, &self.g, &self.c, &self.cl, &self.cu, &it.y, &z, &self.jac,
            &self.kkt, &self.sp,
        );
        // Each side of a doubly bounded variable has its own multiplier: z = z_L − z_U alone
        // hides z_L = z_U = 1 (the start), whose complementarity is then 0. hs025 ended
        // "Solved" at iteration 0 so, where IPOPT iterates (its eq. 5 has both products).
        err.compl = err.compl.max(two_sided_complementarity(&it.b, x, n));
        (err, z)
    }

    /// The iteration's log line, then the observer (false: stop).
    fn log(&self, err: &KktErrors, observer: &mut dyn FnMut(&IterationInfo) -> bool) -> bool {
        let f = self.f / self.sp.obj_scale;
        if self.opts.print_level >= 2 {
            print_iteration(
                self.iter,
                f,
                err.unscaled_violation,
                err.inf_du,
                self.mu,
                self.last,
            );
        }
        let go_on = observer(&IterationInfo {
            iter: self.iter,
            objective: f,
            inf_pr: err.inf_pr,
            inf_du: err.inf_du,
            step_norm: self.last.step,
            alpha: self.last.alpha_pr,
            delta_w: self.last.delta_w,
        });
        if self.opts.print_level >= 5 {
            for (name, v) in crate::solver::worst_violations(self.nlp, &self.it.p[..self.n], 4) {
                println!("        violated: {name} by {v:.3e}");
            }
        }
        go_on
    }

    /// The result at the iterate (x clamped into its original bounds).
    fn result(&self, status: Status, msg: String, z: &[f64], err: &KktErrors) -> SolveResult {
        let x = (0..self.n)
            .map(|j| self.it.p[j].clamp(self.xl[j], self.xu[j]))
            .collect();
        let (sp, kkt, it) = (&self.sp, &self.kkt, &self.it);
        self.run
            .result(sp, kkt, status, msg, x, self.f, &it.y, z, err, self.iter)
    }

    /// One iteration; `Err` ends the solve with that status.
    fn iteration(
        &mut self,
        err: &KktErrors,
        go_on: bool,
        observer: &mut dyn FnMut(&IterationInfo) -> bool,
    ) -> Result<(), Stop> {
        self.termination_test(err, go_on)?;
        self.barrier_update();
        let d = self.search_direction()?;
        let search = self.line_search(&d, err)?;
        match search.accepted {
            Some(_) => self.take_step(search, &d),
            None => self.restoration(err, &search, observer),
        }
    }

    fn termination_test(&mut self, err: &KktErrors, go_on: bool) -> Result<(), Stop> {
        let f = self.f / self.sp.obj_scale;
        let x = &self.it.p[..self.n];
        match termination(
            err,
            self.opts,
            &mut self.acceptable_count,
            f,
            x,
            self.iter,
            self.run.start,
            go_on,
        ) {
            Some(stop) => Err(stop),
            None => Ok(()),
        }
    }

    /// The barrier problem's optimality error E_μ (eq. 5), scaled like IPOPT's.
    fn barrier_error(&self, mu: f64) -> f64 {
        barrier_error(
            &self.it, &self.rows, &self.g, &self.c, &self.cl, &self.jac, &self.kkt, mu, self.n,
        )
    }

    /// Fiacco–McCormick: a new barrier problem once this one is solved to κ_ε μ (eq. 7).
    fn barrier_update(&mut self) {
        let mut e_mu = self.barrier_error(self.mu);
        let mut mu_changed = false;
        // A step below round-off cannot solve this barrier problem any better: next one
        // (IPOPT does the same).
        let mut force = self.tiny_steps > 0;
        while (e_mu <= KAPPA_EPS * self.mu || force) && self.mu > self.mu_min {
            force = false;
            self.mu = self
                .mu_min
                .max((KAPPA_MU * self.mu).min(self.mu.powf(THETA_MU)));
            e_mu = self.barrier_error(self.mu);
            mu_changed = true;
        }
        if mu_changed {
            self.filter = Filter::new(self.theta0);
        }
    }

    /// The Hessian (or its quasi-Newton approximation), K factorised with the right inertia,
    /// and the Newton step on the barrier problem.
    fn search_direction(&mut self) -> Result<Direction, Stop> {
        let (n, m, mu) = (self.n, self.m, self.mu);
        match &self.bfgs {
            Some(b) => b.values(&mut self.hess),
            None => {
                let x = &self.it.p[..n];
                if let Err(e) = self.sp.hessian(x, &self.it.y, &mut self.hess) {
                    return Err((Status::EvaluationError, e.to_string()));
                }
            }
        }
        let it = &self.it;
        let sigma: Vec<f64> = (0..n).map(|j| it.b.sigma(&it.p, j)).collect();
        let sigma_s: Vec<f64> = (0..m).map(|i| it.b.sigma(&it.p, n + i)).collect();
        let Some(delta_w) = factorize_with_inertia_correction(
            &mut self.kkt,
            &self.hess,
            &self.jac,
            &sigma,
            &sigma_s,
            &self.rows,
            mu,
            &mut self.regularisation,
        ) else {
            return Err((
                Status::EvaluationError,
                "the KKT matrix cannot be given the right inertia (Hessian not finite?)".into(),
            ));
        };
        // ∇φ_μ of (x, s).
        let bgrad: Vec<f64> = (0..n + m)
            .map(|k| it.b.barrier_gradient(&it.p, k, mu) + if k < n { self.g[k] } else { 0.0 })
            .collect();
        let residual_rows: Vec<f64> = (0..m)
            .map(|i| match self.rows[i] {
                Row::Equality => self.c[i] - self.cl[i],
                Row::Slack => self.c[i] - it.p[n + i],
                Row::Free => 0.0,
            })
            .collect();
        let (dp, dy) = newton_step(
            &mut self.kkt,
            &self.jac,
            it,
            &self.rows,
            &bgrad,
            &residual_rows,
            &sigma_s,
            n,
        );
        Ok(Direction {
            dp,
            dy,
            bgrad,
            residual_rows,
            sigma_s,
            delta_w,
            tau: TAU_MIN.max(1.0 - mu),
        })
    }

    /// f and c at a trial point p = (x, s).
    fn trial(&mut self, p: &[f64], c: &mut [f64]) -> Result<f64, EvalError> {
        let x = &p[..self.n];
        self.sp
            .objective(x)
            .and_then(|ft| self.sp.constraints(x, c).map(|_| ft))
    }

    /// Backtracking on the barrier function with the filter (§2.3), second-order corrections
    /// at the first trial (§2.4). `Err`: steps below round-off at the smallest μ.
    fn line_search(&mut self, d: &Direction, err: &KktErrors) -> Result<Search, Stop> {
        let (n, m, mu) = (self.n, self.m, self.mu);
        let theta_cur = self.theta(&self.c, &self.it.p);
        let phi_cur = self.f + self.it.b.barrier(&self.it.p, mu);
        let grad_d: f64 = (0..n + m).map(|k| d.bgrad[k] * d.dp[k]).sum();
        let alpha_max = self.it.b.max_step(&self.it.p, &d.dp, d.tau);
        let alpha_min = self.filter.alpha_min(theta_cur, grad_d);
        let dnorm = inf_norm(&d.dp[..n]);
        let tiny = (0..n).all(|j| d.dp[j].abs() <= 1e-14 * (1.0 + self.it.p[j].abs()));
        // Steps below round-off at the smallest μ: no progress is possible (IPOPT's "search
        // direction becomes too small").
        self.tiny_steps = if tiny { self.tiny_steps + 1 } else { 0 };
        if self.tiny_steps >= 3 && mu <= self.mu_min {
            let o = self.opts;
            let acceptable = err.inf_pr <= o.acceptable_primal
                && err.inf_du <= o.acceptable_dual
                && err.compl <= o.acceptable_dual;
            let status = if acceptable {
                Status::Acceptable
            } else {
                Status::LineSearchFailed
            };
            return Err((
                status,
                format!("steps below round-off (‖dx‖∞ = {dnorm:.1e})"),
            ));
        }
        let mut s = Search {
            accepted: None,
            acceptance: None,
            ls: 0,
            flag: ' ',
            theta_cur,
            phi_cur,
            c_trial: vec![0.0; m],
            dnorm,
        };
        let mut alpha = alpha_max;
        loop {
            let pt: Vec<f64> = (0..n + m).map(|k| self.it.p[k] + alpha * d.dp[k]).collect();
            let trial = self.trial(&pt, &mut s.c_trial);
            match trial {
                Ok(ft) => {
                    let (theta_t, phi_t) =
                        (self.theta(&s.c_trial, &pt), ft + self.it.b.barrier(&pt, mu));
                    s.acceptance =
                        self.filter
                            .judge((theta_cur, phi_cur), grad_d, alpha, (theta_t, phi_t));
                    if tiny || s.acceptance.is_some() {
                        s.accepted = Some(Accepted {
                            p: pt,
                            dp: d.dp.clone(),
                            dy: d.dy.iter().map(|v| alpha * v).collect(),
                            f: ft,
                            alpha,
                        });
                        return Ok(s);
                    }
                    if s.ls == 0 && theta_t >= theta_cur {
                        self.second_order_correction(d, &mut s, grad_d, alpha, theta_t, pt);
                        if s.accepted.is_some() {
                            return Ok(s);
                        }
                    }
                }
                Err(_) => s.flag = 'e',
            }
            s.ls += 1;
            alpha *= 0.5;
            if alpha < alpha_min {
                return Ok(s);
            }
        }
    }

    /// Second-order corrections (§2.4): the rows' residual at the trial point enters the
    /// right-hand side, c_soc ← α c_soc + c(x + d_soc); `s.accepted` if the filter takes one.
    fn second_order_correction(
        &mut self,
        d: &Direction,
        s: &mut Search,
        grad_d: f64,
        alpha: f64,
        theta_t: f64,
        pt: Vec<f64>,
    ) {
        let (n, m, mu) = (self.n, self.m, self.mu);
        let (theta_cur, phi_cur) = (s.theta_cur, s.phi_cur);
        let mut c_soc: Vec<f64> = d.residual_rows.iter().map(|r| alpha * r).collect();
        let mut theta_soc_old = theta_cur;
        let mut theta_soc = theta_t;
        let mut pt_soc = pt;
        for _ in 0..MAX_SOC {
            for i in 0..m {
                c_soc[i] += match self.rows[i] {
                    Row::Equality => s.c_trial[i] - self.cl[i],
                    Row::Slack => s.c_trial[i] - pt_soc[n + i],
                    Row::Free => 0.0,
                };
            }
            let (dps, dys) = newton_step(
                &mut self.kkt,
                &self.jac,
                &self.it,
                &self.rows,
                &d.bgrad,
                &c_soc,
                &d.sigma_s,
                n,
            );
            let a_soc = self.it.b.max_step(&self.it.p, &dps, d.tau);
            pt_soc = (0..n + m).map(|k| self.it.p[k] + a_soc * dps[k]).collect();
            let trial = self.trial(&pt_soc, &mut s.c_trial);
            let Ok(fs) = trial else {
                break;
            };
            theta_soc_old = theta_soc_old.min(theta_soc);
            theta_soc = self.theta(&s.c_trial, &pt_soc);
            let phi_soc = fs + self.it.b.barrier(&pt_soc, mu);
            s.acceptance =
                self.filter
                    .judge((theta_cur, phi_cur), grad_d, alpha, (theta_soc, phi_soc));
            if s.acceptance.is_some() {
                s.flag = 's';
                s.accepted = Some(Accepted {
                    p: pt_soc,
                    dp: dps,
                    dy: dys.iter().map(|v| a_soc * v).collect(),
                    f: fs,
                    alpha: a_soc,
                });
                return;
            }
            if theta_soc > 0.99 * theta_soc_old {
                break;
            }
            c_soc.iter_mut().for_each(|v| *v *= a_soc);
        }
    }

    /// The accepted step: multipliers (z with its own fraction to the boundary), the new
    /// derivatives, the quasi-Newton update.
    fn take_step(&mut self, s: Search, d: &Direction) -> Result<(), Stop> {
        let (n, m, mu) = (self.n, self.m, self.mu);
        let Accepted {
            p: p_new,
            dp: dp_dir,
            dy: dy_taken,
            f: f_new,
            alpha: alpha_pr,
        } = s.accepted.expect("take_step follows an accepted trial");
        if s.acceptance == Some(Acceptance::Violation) {
            self.filter.add(s.theta_cur, s.phi_cur);
        }
        // dz from the computed direction, not from p_new − p: near a bound Σ dx matters even
        // where dx is below the round-off of x.
        let (dzl, dzu) = self.it.b.z_steps(&self.it.p, &dp_dir, mu);
        let alpha_du = max_multiplier_step(&self.it.b, &dzl, &dzu, d.tau);
        for k in 0..n + m {
            self.it.b.zl[k] += alpha_du * dzl[k];
            self.it.b.zu[k] += alpha_du * dzu[k];
        }
        let (mut g_new, mut jac_new) = (vec![0.0; n], vec![0.0; self.jac.len()]);
        if let Err(e) = self
            .sp
            .gradient(&p_new[..n], &mut g_new)
            .and_then(|_| self.sp.jacobian(&p_new[..n], &mut jac_new))
        {
            return Err((Status::EvaluationError, e.to_string()));
        }
        let y_new: Vec<f64> = (0..m).map(|i| self.it.y[i] + dy_taken[i]).collect();
        if let Some(b) = self.bfgs.as_mut() {
            let (x_old, x_new) = (&self.it.p[..n], &p_new[..n]);
            let (g, jac) = (&self.g, &self.jac);
            bfgs_update(b, &self.kkt, x_old, x_new, g, &g_new, jac, &jac_new, &y_new);
        }
        let step = (0..n).fold(0.0f64, |a, j| a.max((p_new[j] - self.it.p[j]).abs()));
        self.it.p = p_new;
        self.it.y = y_new;
        self.it.b.safeguard(&self.it.p, mu);
        self.last = LogLine {
            step,
            alpha_pr,
            alpha_du,
            delta_w: d.delta_w,
            ls: s.ls,
            flag: s.flag,
            restoration: false,
        };
        self.f = f_new;
        self.g = g_new;
        self.jac = jac_new;
        // The last trial evaluated is the accepted point.
        self.c.copy_from_slice(&s.c_trial);
        self.iter += 1;
        Ok(())
    }

    /// No step: at a feasible point the solve ends; otherwise the feasibility restoration
    /// reduces θ alone, and the barrier problem is re-entered from its point.
    fn restoration(
        &mut self,
        err: &KktErrors,
        s: &Search,
        observer: &mut dyn FnMut(&IterationInfo) -> bool,
    ) -> Result<(), Stop> {
        let (n, m, o) = (self.n, self.m, self.opts);
        if err.inf_pr <= o.tol_primal {
            let status = if err.inf_du <= o.acceptable_dual && err.compl <= o.acceptable_dual {
                Status::Acceptable
            } else {
                Status::LineSearchFailed
            };
            return Err((
                status,
                format!(
                    "no acceptable step along ‖d‖∞ = {:.2e} at a feasible point",
                    s.dnorm
                ),
            ));
        }
        self.filter.add(s.theta_cur, s.phi_cur);
        let target = Target {
            factor: 0.1,
            max_iter: o.max_iter.saturating_sub(self.iter),
            first_iter: self.iter,
            observer,
        };
        let mut xr = self.it.p[..n].to_vec();
        let bounds = (&self.xl[..], &self.xu[..], &self.cl[..], &self.cu[..]);
        let r = restoration::restore(
            &mut self.sp,
            &mut self.kkt,
            &mut xr,
            &mut self.c,
            &mut self.jac,
            bounds,
            o,
            target,
        );
        self.run.add_restoration(r.qp_iterations, r.qp_time);
        self.iter += r.iterations;
        match r.outcome {
            restoration::Outcome::Restored => {}
            restoration::Outcome::Infeasible(msg) => {
                self.it.p[..n].copy_from_slice(&xr);
                return Err((Status::Infeasible, msg));
            }
            restoration::Outcome::IterationLimit => {
                return Err((Status::MaxIterations, "in the restoration phase".into()));
            }
            restoration::Outcome::Stopped => {
                self.it.p[..n].copy_from_slice(&xr);
                return Err((Status::UserRequestedStop, "in the restoration phase".into()));
            }
            restoration::Outcome::Failed(e) => {
                return Err((Status::EvaluationError, e.to_string()))
            }
        }
        // Back inside the bounds, slacks at the rows' values, multipliers afresh.
        let it = &mut self.it;
        it.p[..n].copy_from_slice(&xr);
        it.b.push_inside(&mut it.p);
        self.f = eval_point(
            &mut self.sp,
            &it.p[..n],
            &mut self.g,
            &mut self.c,
            &mut self.jac,
        )
        .map_err(|e| (Status::EvaluationError, e.to_string()))?;
        for i in 0..m {
            it.p[n + i] = slack(&self.rows, i, self.c[i], 0.0);
        }
        it.b.push_inside(&mut it.p);
        it.b.reset_multipliers(&it.p, self.mu, 1e3);
        it.y = initial_multipliers(
            &mut self.kkt,
            &self.g,
            &self.c,
            &self.cl,
            &self.cu,
            &self.jac,
            o,
        );
        self.last = LogLine {
            restoration: true,
            ..LogLine::default()
        };
        self.iter += 1;
        Ok(())
    }
}

/// A slack row's bound; `none` for the other rows (their s is not used).
fn slack(rows: &[Row], i: usize, bound: f64, none: f64) -> f64 {
    if rows[i] == Row::Slack {
        bound
    } else {
        none
    }
}

/// The trial point a line search accepted: p, the direction it lies along, the multiplier
/// step taken (α dy), f there and α.
struct Accepted {
    p: Vec<f64>,
    dp: Vec<f64>,
    dy: Vec<f64>,
    f: f64,
    alpha: f64,
}

/// What the inertia correction remembers between iterations.
#[derive(Clone, Copy, Default)]
struct Regularisation {
    /// The last δ_w > 0 that gave the right inertia.
    delta_w_last: f64,
    /// A zero pivot was met: the equality rows keep δ_c from then on. faer's LDLᵀ pivots
    /// statically (AMD order), so with δ_c = 0 an equality row eliminated before its
    /// variables is an exact zero pivot — every iteration would pay a failed factorisation.
    delta_c_on: bool,
}

/// Assembles and factorises K with IPOPT's inertia correction (returns the δ_w used): δ_w = 0 first, then from a third
/// of the last δ_w that worked (1e-4 the first time) by factors of 8 (100 the first time);
/// δ_c = 10⁻⁸ μ^¼ on the equality rows once a zero pivot shows a rank-deficient Jacobian
/// (or a static pivot order that needs it).
#[allow(clippy::too_many_arguments)]
fn factorize_with_inertia_correction(
    kkt: &mut KktSystem,
    hess: &[f64],
    jac: &[f64],
    sigma: &[f64],
    sigma_s: &[f64],
    rows: &[Row],
    mu: f64,
    reg: &mut Regularisation,
) -> Option<f64> {
    let mut delta_w = 0.0;
    let delta_c_value = 1e-8 * mu.powf(0.25);
    let mut delta_c = if reg.delta_c_on { delta_c_value } else { 0.0 };
    loop {
        let d_rows: Vec<f64> = rows
            .iter()
            .zip(sigma_s)
            .map(|(r, &s)| match r {
                Row::Equality => delta_c,
                Row::Slack => 1.0 / s + delta_c,
                Row::Free => 1e20,
            })
            .collect();
        kkt.assemble(hess, jac, sigma, delta_w, &d_rows);
        let inertia = kkt.factorize();
        if kkt.has_correct_inertia(inertia) {
            if delta_w > 0.0 {
                reg.delta_w_last = delta_w;
            }
            return Some(delta_w);
        }
        if inertia.is_none() && delta_c == 0.0 {
            delta_c = delta_c_value;
            reg.delta_c_on = true;
            continue;
        }
        let last = reg.delta_w_last;
        delta_w = if delta_w == 0.0 {
            if last == 0.0 {
                1e-4
            } else {
                (last / 3.0).max(1e-20)
            }
        } else if last == 0.0 {
            100.0 * delta_w
        } else {
            8.0 * delta_w
        };
        if delta_w > 1e40 {
            return None;
        }
    }
}

/// Solves K [dx; dy] = −[∇φ_μ(x) + Jᵀy; r + (∇φ_μ(s) − y)/Σₛ] with the factorised K and
/// recovers ds = (dy + y − ∇φ_μ(s)) / Σₛ. `r` is the rows' residual (c − s, c − c_L, or a
/// second-order correction of it). Returns (dp, dy) with dp = (dx, ds).
#[allow(clippy::too_many_arguments)]
fn newton_step(
    kkt: &mut KktSystem,
    jac: &[f64],
    it: &Iterate,
    rows: &[Row],
    bgrad: &[f64],
    r: &[f64],
    sigma_s: &[f64],
    n: usize,
) -> (Vec<f64>, Vec<f64>) {
    let m = rows.len();
    let mut jty = vec![0.0; n];
    kkt.jac_t_mul(jac, &it.y, &mut jty);
    let mut rhs = vec![0.0; n + m];
    for j in 0..n {
        rhs[j] = -(bgrad[j] + jty[j]);
    }
    for i in 0..m {
        rhs[n + i] = match rows[i] {
            Row::Equality => -r[i],
            Row::Slack => -r[i] - (bgrad[n + i] - it.y[i]) / sigma_s[i],
            Row::Free => 0.0,
        };
    }
    // K was factorised with the right inertia just before; should it not be, a zero step ends
    // the solve as "no progress" instead of a panic
    if !kkt.solve_in_place(&mut rhs) {
        rhs.iter_mut().for_each(|v| *v = 0.0);
    }
    let dy = rhs.split_off(n);
    let mut dp = rhs;
    dp.extend((0..m).map(|i| match rows[i] {
        Row::Slack => (dy[i] + it.y[i] - bgrad[n + i]) / sigma_s[i],
        _ => 0.0,
    }));
    (dp, dy)
}

/// max over the variables' bounds of z_L (x − x_L) and z_U (x_U − x), scaled by IPOPT's s_c
/// (the mean bound multiplier over s_max = 100, at least 1).
fn two_sided_complementarity(b: &Bounded, x: &[f64], n: usize) -> f64 {
    let mut worst = 0.0f64;
    let mut sum = 0.0;
    for j in 0..n {
        if b.has_lo(j) {
            worst = worst.max(b.zl[j] * (x[j] - b.lo[j]).max(0.0));
        }
        if b.has_hi(j) {
            worst = worst.max(b.zu[j] * (b.hi[j] - x[j]).max(0.0));
        }
        sum += b.zl[j].abs() + b.zu[j].abs();
    }
    let s_c = (sum / (2 * n).max(1) as f64).max(100.0) / 100.0;
    worst / s_c
}

/// Largest α ≤ 1 keeping the fraction τ of each bound multiplier (eq. 15b).
fn max_multiplier_step(b: &Bounded, dzl: &[f64], dzu: &[f64], tau: f64) -> f64 {
    let mut a = 1.0f64;
    for k in 0..dzl.len() {
        if b.has_lo(k) && dzl[k] < 0.0 {
            a = a.min(-tau * b.zl[k] / dzl[k]);
        }
        if b.has_hi(k) && dzu[k] < 0.0 {
            a = a.min(-tau * b.zu[k] / dzu[k]);
        }
    }
    a
}

/// E_μ (eq. 5): dual infeasibility of x and s, the rows' residual and the μ-complementarity,
/// with IPOPT's scaling s_d, s_c of the multiplier-dependent parts.
#[allow(clippy::too_many_arguments)]
fn barrier_error(
    it: &Iterate,
    rows: &[Row],
    g: &[f64],
    c: &[f64],
    cl: &[f64],
    jac: &[f64],
    kkt: &KktSystem,
    mu: f64,
    n: usize,
) -> f64 {
    let m = rows.len();
    let mut jty = vec![0.0; n];
    kkt.jac_t_mul(jac, &it.y, &mut jty);
    let mut dual = 0.0f64;
    for j in 0..n {
        dual = dual.max((g[j] + jty[j] - it.b.zl[j] + it.b.zu[j]).abs());
    }
    let mut primal = 0.0f64;
    for i in 0..m {
        match rows[i] {
            Row::Equality => primal = primal.max((c[i] - cl[i]).abs()),
            Row::Slack => {
                primal = primal.max((c[i] - it.p[n + i]).abs());
                let k = n + i;
                dual = dual.max((-it.y[i] - it.b.zl[k] + it.b.zu[k]).abs());
            }
            Row::Free => {}
        }
    }
    let s_max = 100.0;
    let zsum: f64 = it.b.zl.iter().chain(&it.b.zu).map(|v| v.abs()).sum();
    let nz = (0..n + m)
        .map(|k| it.b.has_lo(k) as usize + it.b.has_hi(k) as usize)
        .sum::<usize>();
    let ysum: f64 = it.y.iter().map(|v| v.abs()).sum();
    let s_d = ((ysum + zsum) / (m + nz).max(1) as f64).max(s_max) / s_max;
    let s_c = (zsum / nz.max(1) as f64).max(s_max) / s_max;
    (dual / s_d)
        .max(primal)
        .max(it.b.complementarity(&it.p, mu) / s_c)
}

/// What the log line of the next iteration shows about the step that led to it.
#[derive(Clone, Copy, Default)]
struct LogLine {
    step: f64,
    alpha_pr: f64,
    alpha_du: f64,
    delta_w: f64,
    ls: usize,
    flag: char,
    restoration: bool,
}

fn print_iteration(iter: usize, f: f64, inf_pr: f64, inf_du: f64, mu: f64, l: LogLine) {
    let rg = if l.delta_w > 0.0 {
        format!("{:6.1}", l.delta_w.log10())
    } else {
        "     -".to_string()
    };
    let mark = if l.restoration { 'r' } else { ' ' };
    let flag = if l.flag == '\0' { ' ' } else { l.flag };
    println!(
        "{iter:4}{mark} {f:14.7e} {inf_pr:8.2e} {inf_du:8.2e} {:5.1} {:8.2e} {rg} {:8.2e} {:8.2e}{flag} {:2}",
        mu.log10(),
        l.step,
        l.alpha_du,
        l.alpha_pr,
        l.ls
    );
}
