//! The SQP's subproblem: an elastic (ℓ1-penalised) convex QP solved by Mehrotra's
//! predictor–corrector interior-point method on the sparse KKT system.
//!
//! ```text
//!   minimise    ½ dᵀH d + gᵀd + ν Σᵢ (pᵢ + qᵢ)
//!   subject to  A d − w + p − q = −c,   d_L ≤ d ≤ d_U,   c_L ≤ w ≤ c_U,   p, q ≥ 0
//! ```
//!
//! (w = c_L for equality rows.) The elastic variables p, q make every subproblem feasible, so an
//! inconsistent linearisation never stalls the SQP (Fletcher's Sℓ1QP); their size tells the SQP
//! to raise ν or that the point is locally infeasible. w, p and q enter one row each, so they
//! are eliminated exactly: each row leaves a diagonal −Dᵢ in the KKT matrix (see `kkt.rs`) and
//! the factorised system stays n + m in size. Multipliers follow L = f + yᵀc.

use crate::kkt::KktSystem;

/// One QP instance on the pattern of a [`KktSystem`].
pub struct Qp<'a> {
    pub hess: &'a [f64],
    pub jac: &'a [f64],
    pub g: &'a [f64],
    pub c: &'a [f64],
    pub d_lower: &'a [f64],
    pub d_upper: &'a [f64],
    pub c_lower: &'a [f64],
    pub c_upper: &'a [f64],
    /// ℓ1 penalty on the elastic variables.
    pub nu: f64,
    /// Hessian shift to start from (the SQP's convexification of H).
    pub delta_w_min: f64,
}

#[derive(Debug, Clone)]
pub struct QpSolution {
    pub d: Vec<f64>,
    /// Row multipliers (|yᵢ| ≤ ν).
    pub y: Vec<f64>,
    /// Bound multipliers z_L − z_U of d.
    pub z: Vec<f64>,
    /// Σ dist(c + A d, [c_L, c_U]) — the linearised ℓ1 violation left at the solution.
    pub linear_violation: f64,
    pub iterations: usize,
    /// Hessian regularisation δ_w used in the last factorisation.
    pub delta_w: f64,
    pub converged: bool,
}

#[derive(Debug, Clone, Copy)]
pub struct QpOptions {
    pub tol: f64,
    pub max_iter: usize,
    /// First δ_w tried when the inertia is wrong, and the last value that worked.
    pub delta_w_init: f64,
}

impl Default for QpOptions {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 200,
            delta_w_init: 1e-4,
        }
    }
}

/// A bounded primal variable with its bound multipliers (z = 0 on an infinite side).
#[derive(Clone, Copy, Default)]
struct Boxed {
    v: f64,
    lo: f64,
    hi: f64,
    zl: f64,
    zu: f64,
}

impl Boxed {
    fn has_lo(&self) -> bool {
        self.lo > f64::NEG_INFINITY
    }
    fn has_hi(&self) -> bool {
        self.hi < f64::INFINITY
    }
    fn sigma(&self) -> f64 {
        let mut s = 0.0;
        if self.has_lo() {
            s += self.zl / (self.v - self.lo)
        }
        if self.has_hi() {
            s += self.zu / (self.hi - self.v)
        }
        s
    }
    fn complementarity(&self) -> (f64, usize) {
        let mut sum = 0.0;
        let mut count = 0;
        if self.has_lo() {
            sum += (self.v - self.lo) * self.zl;
            count += 1;
        }
        if self.has_hi() {
            sum += (self.hi - self.v) * self.zu;
            count += 1;
        }
        (sum, count)
    }
    /// Right-hand sides of the linearised complementarity (target σμ, Mehrotra's second-order
    /// term from the affine step `aff`).
    fn comp_rhs(&self, target: f64, aff: &Step) -> (f64, f64) {
        let rl = if self.has_lo() {
            target - (self.v - self.lo) * self.zl - aff.dv * aff.dzl
        } else {
            0.0
        };
        let ru = if self.has_hi() {
            target - (self.hi - self.v) * self.zu + aff.dv * aff.dzu
        } else {
            0.0
        };
        (rl, ru)
    }
    /// Stationarity residual adjusted by the complementarity rows: r̂ = r − rl/sl + ru/su.
    fn reduced_residual(&self, r: f64, rl: f64, ru: f64) -> f64 {
        let mut out = r;
        if self.has_lo() {
            out -= rl / (self.v - self.lo)
        }
        if self.has_hi() {
            out += ru / (self.hi - self.v)
        }
        out
    }
    fn dual_step(&self, dv: f64, rl: f64, ru: f64) -> Step {
        Step {
            dv,
            dzl: if self.has_lo() {
                (rl - self.zl * dv) / (self.v - self.lo)
            } else {
                0.0
            },
            dzu: if self.has_hi() {
                (ru + self.zu * dv) / (self.hi - self.v)
            } else {
                0.0
            },
        }
    }
    /// Largest primal and dual step in (0, 1] keeping a fraction τ of the distance to the bounds.
    fn max_steps(&self, s: &Step, tau: f64, ap: &mut f64, ad: &mut f64) {
        if self.has_lo() {
            if s.dv < 0.0 {
                *ap = ap.min(-tau * (self.v - self.lo) / s.dv)
            }
            if s.dzl < 0.0 {
                *ad = ad.min(-tau * self.zl / s.dzl)
            }
        }
        if self.has_hi() {
            if s.dv > 0.0 {
                *ap = ap.min(tau * (self.hi - self.v) / s.dv)
            }
            if s.dzu < 0.0 {
                *ad = ad.min(-tau * self.zu / s.dzu)
            }
        }
    }
    fn apply(&mut self, s: &Step, ap: f64, ad: f64) {
        self.v += ap * s.dv;
        if self.has_lo() {
            self.zl = (self.zl + ad * s.dzl).max(1e-300);
            self.v = self.v.max(self.lo + 1e-300_f64.max(1e-16 * self.lo.abs()));
        }
        if self.has_hi() {
            self.zu = (self.zu + ad * s.dzu).max(1e-300);
            self.v = self.v.min(self.hi - 1e-300_f64.max(1e-16 * self.hi.abs()));
        }
    }
}

#[derive(Clone, Copy, Default)]
struct Step {
    dv: f64,
    dzl: f64,
    dzu: f64,
}

/// Primal variables and multipliers of the elastic QP.
struct State {
    d: Vec<Boxed>,
    w: Vec<Boxed>,
    p: Vec<Boxed>,
    q: Vec<Boxed>,
    y: Vec<f64>,
}

/// What each row is: an equality (w fixed), a free row (ignored), or a ranged/one-sided row.
#[derive(Clone, Copy, PartialEq)]
enum RowKind {
    Equality,
    Inequality,
    Free,
}

pub fn solve(kkt: &mut KktSystem, qp: &Qp, opts: &QpOptions) -> QpSolution {
    let (n, m) = (kkt.n, kkt.m);
    let kinds: Vec<RowKind> = (0..m)
        .map(|i| {
            if qp.c_lower[i] == qp.c_upper[i] {
                RowKind::Equality
            } else if qp.c_lower[i].is_infinite() && qp.c_upper[i].is_infinite() {
                RowKind::Free
            } else {
                RowKind::Inequality
            }
        })
        .collect();
    let scale = 1.0 + inf_norm(qp.g);
    let debug = std::env::var_os("QP_DEBUG").is_some();
    let mut st = initial_point(kkt, qp, &kinds);

    let mut delta_w = qp.delta_w_min;
    let mut hd = vec![0.0; n];
    let mut ad = vec![0.0; m];
    let mut aty = vec![0.0; n];
    let mut rhs = vec![0.0; n + m];
    let mut sigma = vec![0.0; n];
    let mut drow = vec![0.0; m];
    let mut converged = false;
    let mut iterations = 0;
    let (mut best_err, mut stall) = (f64::INFINITY, 0);
    // Residuals: rd (n), rw/rp/rq (m), rc (m).
    let mut rd = vec![0.0; n];
    let mut rw = vec![0.0; m];
    let mut rp = vec![0.0; m];
    let mut rq = vec![0.0; m];
    let mut rc = vec![0.0; m];
    let mut aff_d = vec![Step::default(); n];
    let mut aff_w = vec![Step::default(); m];
    let mut aff_p = vec![Step::default(); m];
    let mut aff_q = vec![Step::default(); m];

    for iter in 0..opts.max_iter {
        iterations = iter;
        let dvec: Vec<f64> = st.d.iter().map(|b| b.v).collect();
        kkt.hess_mul(qp.hess, &dvec, &mut hd);
        kkt.jac_mul(qp.jac, &dvec, &mut ad);
        kkt.jac_t_mul(qp.jac, &st.y, &mut aty);
        for j in 0..n {
            // The convexification δ_w is part of the QP's Hessian, not just of the Newton matrix.
            rd[j] = hd[j] + delta_w * st.d[j].v + qp.g[j] + aty[j] - st.d[j].zl + st.d[j].zu;
        }
        for i in 0..m {
            let w = match kinds[i] {
                RowKind::Equality => qp.c_lower[i],
                _ => st.w[i].v,
            };
            rw[i] = if kinds[i] == RowKind::Inequality {
                -st.y[i] - st.w[i].zl + st.w[i].zu
            } else {
                0.0
            };
            if kinds[i] != RowKind::Free {
                rp[i] = qp.nu + st.y[i] - st.p[i].zl;
                rq[i] = qp.nu - st.y[i] - st.q[i].zl;
            }
            rc[i] = if kinds[i] == RowKind::Free {
                0.0
            } else {
                ad[i] - w + st.p[i].v - st.q[i].v + qp.c[i]
            };
        }
        let (mut csum, mut ccount) = (0.0, 0usize);
        for b in
            st.d.iter()
                .chain(active(&st.w, &kinds))
                .chain(&st.p)
                .chain(&st.q)
        {
            let (s, c) = b.complementarity();
            csum += s;
            ccount += c;
        }
        let mu = if ccount > 0 {
            csum / ccount as f64
        } else {
            0.0
        };
        // The elastic rows' stationarity ν ± y − z is only as exact as ν's magnitude allows.
        let dual_err = inf_norm(&rd).max(inf_norm(&rw));
        let elastic_err = inf_norm(&rp).max(inf_norm(&rq));
        let primal_err = inf_norm(&rc);
        if debug {
            eprintln!("  qp {iter:3}: μ {mu:.2e} dual {dual_err:.2e} elastic {elastic_err:.2e} primal {primal_err:.2e} δ {delta_w:.1e}");
        }
        let primal_ok = primal_err <= opts.tol * (1.0 + inf_norm(qp.c));
        // Dual residuals are judged relative to the terms they sum (round-off floor of H d).
        let scale_d = scale + inf_norm(&hd) + inf_norm(&aty);
        if dual_err <= opts.tol * scale_d
            && elastic_err <= opts.tol * (scale + qp.nu)
            && primal_ok
            && mu <= opts.tol * scale
        {
            converged = true;
            break;
        }
        // Round-off floor: complementarity is done and the residuals stopped improving.
        let err = (dual_err * scale / scale_d).max(elastic_err / (1.0 + qp.nu / scale));
        if mu <= opts.tol * scale && primal_ok {
            if err < 0.5 * best_err {
                best_err = err;
                stall = 0;
            } else {
                stall += 1;
            }
            if stall >= 3 && err <= 1e3 * opts.tol * scale {
                converged = true;
                break;
            }
        }

        // Diagonals of the reduced KKT system.
        for j in 0..n {
            sigma[j] = st.d[j].sigma();
        }
        for i in 0..m {
            drow[i] = match kinds[i] {
                RowKind::Free => 1.0,
                kind => {
                    let mut d = 1.0 / st.p[i].sigma() + 1.0 / st.q[i].sigma();
                    if kind == RowKind::Inequality {
                        d += 1.0 / st.w[i].sigma().max(1e-300);
                    }
                    d.clamp(1e-14, 1e30)
                }
            };
        }
        // Inertia correction as IPOPT's: try the floor first, then a third of the last shift,
        // raising it until K has inertia (n, m).
        let first = if delta_w > qp.delta_w_min {
            (delta_w / 3.0).max(qp.delta_w_min)
        } else {
            opts.delta_w_init
        };
        // The floor with the QP's own rows first; where that fails with rows that have
        // converged (D → 0), their inertia is tested again at D_MIN (see there) before δ rises.
        kkt.assemble(qp.hess, qp.jac, &sigma, qp.delta_w_min, &drow);
        let inertia = kkt.factorize();
        let shift = if kkt.has_correct_inertia(inertia) {
            Some(qp.delta_w_min)
        } else if drow.iter().any(|&d| d < D_MIN) {
            let tested: Vec<f64> = drow.iter().map(|&d| d.max(D_MIN)).collect();
            let shift =
                kkt.factorize_convexified(qp.hess, qp.jac, &sigma, &tested, qp.delta_w_min, first);
            // The step itself is Newton's on the QP's own rows; where their tiny pivots break
            // the factorisation, on the tested ones (D' − D ≤ D_MIN perturbs each row's
            // equation by at most D_MIN Δy).
            shift.filter(|&d| {
                kkt.assemble(qp.hess, qp.jac, &sigma, d, &drow);
                kkt.factorize().is_some() || {
                    kkt.assemble(qp.hess, qp.jac, &sigma, d, &tested);
                    kkt.factorize().is_some()
                }
            })
        } else {
            // The sequence factorize_convexified would have gone on with after the floor.
            let next = if qp.delta_w_min < first {
                first
            } else {
                8.0 * qp.delta_w_min
            };
            kkt.factorize_convexified(qp.hess, qp.jac, &sigma, &drow, next, next)
        };
        match shift {
            Some(d) => {
                for j in 0..n {
                    rd[j] += (d - delta_w) * st.d[j].v;
                }
                delta_w = d;
            }
            None => return finish(st, qp, kkt, &kinds, iter, delta_w, false),
        }

        // Predictor (σ = 0) then corrector with Mehrotra's σ = (μ_aff/μ)³.
        let zero = Step::default();
        for pass in 0..2 {
            let target = if pass == 0 {
                0.0
            } else {
                let (ap, adu) = step_lengths(&st, &kinds, &aff_d, &aff_w, &aff_p, &aff_q, 1.0);
                let mut s2 = 0.0;
                for (b, a) in st.d.iter().zip(&aff_d) {
                    s2 += trial_comp(b, a, ap, adu);
                }
                for i in 0..m {
                    if kinds[i] == RowKind::Inequality {
                        s2 += trial_comp(&st.w[i], &aff_w[i], ap, adu);
                    }
                    if kinds[i] != RowKind::Free {
                        s2 += trial_comp(&st.p[i], &aff_p[i], ap, adu);
                        s2 += trial_comp(&st.q[i], &aff_q[i], ap, adu);
                    }
                }
                let mu_aff = s2 / ccount.max(1) as f64;
                let sig = (mu_aff / mu.max(1e-300)).powi(3).min(1.0);
                sig * mu
            };
            let pick = |aff: &[Step], k: usize| if pass == 0 { zero } else { aff[k] };
            // Right-hand side.
            let mut comp_d = vec![(0.0, 0.0); n];
            for j in 0..n {
                let (rl, ru) = st.d[j].comp_rhs(target, &pick(&aff_d, j));
                comp_d[j] = (rl, ru);
                rhs[j] = -st.d[j].reduced_residual(rd[j], rl, ru);
            }
            let mut comp_w = vec![(0.0, 0.0); m];
            let mut comp_p = vec![(0.0, 0.0); m];
            let mut comp_q = vec![(0.0, 0.0); m];
            let mut hat = vec![(0.0, 0.0, 0.0); m];
            for i in 0..m {
                if kinds[i] == RowKind::Free {
                    rhs[n + i] = 0.0;
                    continue;
                }
                comp_p[i] = st.p[i].comp_rhs(target, &pick(&aff_p, i));
                comp_q[i] = st.q[i].comp_rhs(target, &pick(&aff_q, i));
                let rp_hat = st.p[i].reduced_residual(rp[i], comp_p[i].0, comp_p[i].1);
                let rq_hat = st.q[i].reduced_residual(rq[i], comp_q[i].0, comp_q[i].1);
                let mut r = -rc[i] + rp_hat / st.p[i].sigma() - rq_hat / st.q[i].sigma();
                let mut rw_hat = 0.0;
                if kinds[i] == RowKind::Inequality {
                    comp_w[i] = st.w[i].comp_rhs(target, &pick(&aff_w, i));
                    rw_hat = st.w[i].reduced_residual(rw[i], comp_w[i].0, comp_w[i].1);
                    r -= rw_hat / st.w[i].sigma().max(1e-300);
                }
                hat[i] = (rw_hat, rp_hat, rq_hat);
                rhs[n + i] = r;
            }
            if !kkt.solve_in_place(&mut rhs) {
                // factorize_convexified succeeded above, so this cannot happen; stop unconverged
                return finish(st, qp, kkt, &kinds, iter, delta_w, false);
            }
            // The corrector's steps overwrite the affine ones once these have been used.
            let (sd, sw, sp, sq) = (&mut aff_d, &mut aff_w, &mut aff_p, &mut aff_q);
            for j in 0..n {
                sd[j] = st.d[j].dual_step(rhs[j], comp_d[j].0, comp_d[j].1);
            }
            for i in 0..m {
                if kinds[i] == RowKind::Free {
                    continue;
                }
                let dy = rhs[n + i];
                let (rw_hat, rp_hat, rq_hat) = hat[i];
                if kinds[i] == RowKind::Inequality {
                    let dw = (dy - rw_hat) / st.w[i].sigma().max(1e-300);
                    sw[i] = st.w[i].dual_step(dw, comp_w[i].0, comp_w[i].1);
                }
                let dp = (-rp_hat - dy) / st.p[i].sigma();
                let dq = (dy - rq_hat) / st.q[i].sigma();
                sp[i] = st.p[i].dual_step(dp, comp_p[i].0, comp_p[i].1);
                sq[i] = st.q[i].dual_step(dq, comp_q[i].0, comp_q[i].1);
            }
            if pass == 1 {
                let tau = (1.0 - mu).clamp(0.99, 0.9999);
                let (ap, adu) = step_lengths(&st, &kinds, &aff_d, &aff_w, &aff_p, &aff_q, tau);
                for j in 0..n {
                    st.d[j].apply(&aff_d[j], ap, adu);
                }
                for i in 0..m {
                    if kinds[i] == RowKind::Free {
                        continue;
                    }
                    if kinds[i] == RowKind::Inequality {
                        st.w[i].apply(&aff_w[i], ap, adu);
                    }
                    st.p[i].apply(&aff_p[i], ap, adu);
                    st.q[i].apply(&aff_q[i], ap, adu);
                    st.y[i] += adu * rhs[n + i];
                }
            }
        }
    }
    finish(st, qp, kkt, &kinds, iterations, delta_w, converged)
}

/// Smallest row D at which the inertia is tested. A converged row's D → 0 (clamped at 1e-14)
/// puts pivots of ‖a‖²/D into the static-pivoting LDLᵀ, where H's own curvature (particle
/// steering: 3e-3) drowns in their round-off and the inertia comes out wrong at random: the QP
/// then raised δ to 1e-2 > ‖H‖ at its solution and cycled for 199 iterations. The inertia at
/// D' ≥ D being right implies it is right at D (H + Σ + AᵀD⁻¹A ⪰ H + Σ + AᵀD'⁻¹A).
const D_MIN: f64 = 1e-9;

fn active<'a>(w: &'a [Boxed], kinds: &'a [RowKind]) -> impl Iterator<Item = &'a Boxed> {
    w.iter()
        .zip(kinds)
        .filter(|(_, k)| **k == RowKind::Inequality)
        .map(|(b, _)| b)
}

fn trial_comp(b: &Boxed, s: &Step, ap: f64, ad: f64) -> f64 {
    let mut out = 0.0;
    if b.has_lo() {
        out += (b.v + ap * s.dv - b.lo) * (b.zl + ad * s.dzl)
    }
    if b.has_hi() {
        out += (b.hi - b.v - ap * s.dv) * (b.zu + ad * s.dzu)
    }
    out
}

fn step_lengths(
    st: &State,
    kinds: &[RowKind],
    sd: &[Step],
    sw: &[Step],
    sp: &[Step],
    sq: &[Step],
    tau: f64,
) -> (f64, f64) {
    let (mut ap, mut ad) = (1.0f64, 1.0f64);
    for (b, s) in st.d.iter().zip(sd) {
        b.max_steps(s, tau, &mut ap, &mut ad);
    }
    for i in 0..kinds.len() {
        if kinds[i] == RowKind::Inequality {
            st.w[i].max_steps(&sw[i], tau, &mut ap, &mut ad);
        }
        if kinds[i] != RowKind::Free {
            st.p[i].max_steps(&sp[i], tau, &mut ap, &mut ad);
            st.q[i].max_steps(&sq[i], tau, &mut ap, &mut ad);
        }
    }
    (ap, ad)
}

/// A strictly interior start: d pushed off its bounds, w inside its range, p − q absorbing the
/// rest of each row, multipliers consistent with stationarity in w, p, q.
fn initial_point(kkt: &KktSystem, qp: &Qp, kinds: &[RowKind]) -> State {
    let (n, m) = (kkt.n, kkt.m);
    let push = |lo: f64, hi: f64, v: f64| -> f64 {
        let width = hi - lo;
        let margin = if width.is_finite() {
            (1e-2 * (1.0 + v.abs())).min(0.25 * width)
        } else {
            1e-2 * (1.0 + v.abs())
        };
        let mut x = v;
        if lo.is_finite() {
            x = x.max(lo + margin)
        }
        if hi.is_finite() {
            x = x.min(hi - margin)
        }
        x
    };
    let zinit = 1.0;
    let d: Vec<Boxed> = (0..n)
        .map(|j| {
            let (lo, hi) = (qp.d_lower[j], qp.d_upper[j]);
            Boxed {
                v: push(lo, hi, 0.0),
                lo,
                hi,
                zl: if lo.is_finite() { zinit } else { 0.0 },
                zu: if hi.is_finite() { zinit } else { 0.0 },
            }
        })
        .collect();
    let dv: Vec<f64> = d.iter().map(|b| b.v).collect();
    let mut ad = vec![0.0; m];
    kkt.jac_mul(qp.jac, &dv, &mut ad);
    let free = Boxed {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
        ..Boxed::default()
    };
    let mut w = vec![free; m];
    let mut p = vec![free; m];
    let mut q = vec![free; m];
    let small = 1e-2;
    for i in 0..m {
        let lin = qp.c[i] + ad[i];
        let target = match kinds[i] {
            RowKind::Equality => qp.c_lower[i],
            RowKind::Free => lin,
            RowKind::Inequality => {
                let (lo, hi) = (qp.c_lower[i], qp.c_upper[i]);
                let v = push(lo, hi, lin.clamp(lo, hi));
                w[i] = Boxed {
                    v,
                    lo,
                    hi,
                    zl: if lo.is_finite() { zinit } else { 0.0 },
                    zu: if hi.is_finite() { zinit } else { 0.0 },
                };
                v
            }
        };
        if kinds[i] == RowKind::Free {
            continue; // p, q stay unbounded placeholders: no complementarity, no residual
        }
        // p − q = w − (c + A d); z_p = z_q = ν satisfy stationarity at y = 0, and the offset
        // μ₀/ν balances their complementarity with the other variables'.
        let e = target - lin;
        let small = small / qp.nu.max(1.0);
        p[i] = Boxed {
            v: e.max(0.0) + small,
            lo: 0.0,
            hi: f64::INFINITY,
            zl: qp.nu,
            zu: 0.0,
        };
        q[i] = Boxed {
            v: (-e).max(0.0) + small,
            lo: 0.0,
            hi: f64::INFINITY,
            zl: qp.nu,
            zu: 0.0,
        };
    }
    State {
        d,
        w,
        p,
        q,
        y: vec![0.0; m],
    }
}

fn finish(
    st: State,
    qp: &Qp,
    kkt: &KktSystem,
    kinds: &[RowKind],
    iterations: usize,
    delta_w: f64,
    converged: bool,
) -> QpSolution {
    let d: Vec<f64> = st.d.iter().map(|b| b.v).collect();
    let mut ad = vec![0.0; kkt.m];
    kkt.jac_mul(qp.jac, &d, &mut ad);
    let linear_violation = (0..kkt.m)
        .filter(|&i| kinds[i] != RowKind::Free)
        .map(|i| distance(qp.c[i] + ad[i], qp.c_lower[i], qp.c_upper[i]))
        .sum();
    QpSolution {
        z: st.d.iter().map(|b| b.zl - b.zu).collect(),
        d,
        y: st.y,
        linear_violation,
        iterations,
        delta_w,
        converged,
    }
}

/// Distance of v to the interval [lo, hi].
/// ℓ1 sum and largest entry of dist(cᵢ, [c_Lᵢ, c_Uᵢ]).
pub fn violation(c: &[f64], lo: &[f64], hi: &[f64]) -> (f64, f64) {
    (0..c.len()).fold((0.0, 0.0f64), |(sum, max), i| {
        let v = distance(c[i], lo[i], hi[i]);
        (sum + v, max.max(v))
    })
}

pub fn distance(v: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo - v
    } else if v > hi {
        v - hi
    } else {
        0.0
    }
}

pub fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, &b| a.max(b.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny_qp(delta: f64, nu: f64) -> QpSolution {
        let mut kkt = KktSystem::new(2, 1, vec![(0, 0), (1, 0), (1, 1)], vec![(0, 0), (0, 1)]);
        let hess = [-0.24, 0.0, 0.0];
        let jac = [40.0, 4.0];
        let inf = f64::INFINITY;
        let qp = Qp {
            hess: &hess,
            jac: &jac,
            g: &[0.8, -1.0],
            c: &[25.0],
            d_lower: &[-inf, -inf],
            d_upper: &[inf, inf],
            c_lower: &[0.0],
            c_upper: &[0.0],
            nu,
            delta_w_min: delta,
        };
        solve(&mut kkt, &qp, &QpOptions::default())
    }

    #[test]
    fn equality_constrained_convexified_qp() {
        // H + δI = diag(0.17, 0.41): the KKT conditions give y = −0.016243…, d = (−0.8806…, 2.597…).
        let s = tiny_qp(0.41, 200.0);
        assert!(s.converged, "{s:?}");
        let (d1, d2, y) = (s.d[0], s.d[1], s.y[0]);
        assert!((40.0 * d1 + 4.0 * d2 + 25.0).abs() < 1e-9, "{s:?}");
        assert!((0.17 * d1 + 0.8 + 40.0 * y).abs() < 1e-8, "{s:?}");
        assert!((0.41 * d2 - 1.0 + 4.0 * y).abs() < 1e-8, "{s:?}");
    }
}
