//! The defects found by running the solvers on problems they were never tuned on (issue 17),
//! each as its minimal case; IPOPT's iteration counts in the comments.
mod common;

use common::problem;
use optimizer::{solve, Algorithm, SolverOptions, Status};
use std::time::{Duration, Instant};

fn opts(algorithm: Algorithm, exact: bool) -> SolverOptions {
    SolverOptions {
        print_level: std::env::var("PRINT").map_or(0, |v| v.parse().unwrap()),
        algorithm,
        exact_hessian: exact,
        max_time: Duration::from_secs(20),
        ..Default::default()
    }
}

const ALL: [(Algorithm, bool); 4] = [
    (Algorithm::Sqp, true),
    (Algorithm::Sqp, false),
    (Algorithm::InteriorPoint, true),
    (Algorithm::InteriorPoint, false),
];

#[test]
fn a_multiplier_beyond_the_qp_penalty_does_not_hang_the_sqp() {
    // min x₁ s.t. 1e-4 x₁ − 5e-3 ≥ 0, 0 ≤ x₁ ≤ 100: y* = 1e4, above the elastic QP's first
    // penalties (200, 2000); the SQP restarted the same iteration until max_time (IPOPT: 6).
    let p = problem("penalty", &[1.0], 50.0, |x| x[0])
        .cons(0, |x| vec![1e-4 * x[0] - 5e-3])
        .bounds(&[0.0], &[100.0]);
    for (a, exact) in ALL {
        let t = Instant::now();
        let r = solve(&p, &opts(a, exact));
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "{a:?} {exact}: {:?}",
            t.elapsed()
        );
        assert_eq!(r.status, Status::Solved, "{a:?} {exact}: {}", r.message);
        // the row's scale is 1e-4: a violation within tol_primal is 1e-4 in x
        assert!(
            r.constraint_violation <= 1e-8,
            "{a:?} {exact}: {}",
            r.constraint_violation
        );
        assert!(
            (r.objective - 50.0).abs() < 1e-4,
            "{a:?} {exact}: {} ({:?}, {} iterations, compl {:e}, inf_du {:e})",
            r.objective,
            r.status,
            r.iterations,
            r.complementarity,
            r.inf_du
        );
    }
}

#[test]
fn a_fixed_variable_is_a_parameter() {
    // x₂ ∈ [2, 2]: "‖Δx‖ = 0" line-search failure without rows, Infeasible with one (IPOPT: 1).
    let p = problem("fixed", &[0.0, 2.0], 1.0, |x| (x[0] - x[1]).sq() + 1.0)
        .bounds(&[-10.0, 2.0], &[10.0, 2.0]);
    let q = problem("fixed_row", &[0.0, 2.0], 1.0, |x| {
        (x[0] - 1.0).sq() + x[1].sq() - 3.0
    })
    .cons(1, |x| vec![x[0] + x[1] - 3.0])
    .bounds(&[-10.0, 2.0], &[10.0, 2.0]);
    for (a, exact) in ALL {
        for (p, xs) in [(&p, [2.0, 2.0]), (&q, [1.0, 2.0])] {
            let r = solve(p, &opts(a, exact));
            assert_eq!(
                r.status,
                Status::Solved,
                "{} {a:?} {exact}: {}",
                p.name,
                r.message
            );
            assert!(
                (r.x[0] - xs[0]).abs() < 1e-6 && r.x[1] == 2.0,
                "{} {a:?}: {:?}",
                p.name,
                r.x
            );
        }
    }
}

/// The rows of HS074/HS075: three equalities, then |x₃ − x₄| ≤ a as two inequalities.
fn hs074_075_rows(x: &[common::hyperdual::Hd], a: f64) -> Vec<common::hyperdual::Hd> {
    vec![
        1000.0 * (-x[2] - 0.25).sin() + 1000.0 * (-x[3] - 0.25).sin() + 894.8 - x[0],
        1000.0 * (x[2] - 0.25).sin() + 1000.0 * (x[2] - x[3] - 0.25).sin() + 894.8 - x[1],
        1000.0 * (x[3] - 0.25).sin() + 1000.0 * (x[3] - x[2] - 0.25).sin() + 1294.8,
        x[3] - x[2] + a,
        x[2] - x[3] + a,
    ]
}

/// HS074 (a = 0.55, f* = 5126.4981) and HS075 (a = 0.48, f* = 5174.4129).
fn hs074_075(a: f64) -> common::Dense {
    let (name, fstar) = if a == 0.55 {
        ("hs074", 5126.4981)
    } else {
        ("hs075", 5174.4129)
    };
    let p = problem(name, &[0.0; 4], fstar, |x| {
        3.0 * x[0] + 1e-6 * x[0].powi(3) + 2.0 * x[1] + 2e-6 / 3.0 * x[1].powi(3)
    });
    // the constraints take no state (`fn` pointers): one per value of a
    let p = if a == 0.55 {
        p.cons(3, |x| hs074_075_rows(x, 0.55))
    } else {
        p.cons(3, |x| hs074_075_rows(x, 0.48))
    };
    p.bounds(&[0.0, 0.0, -a, -a], &[1200.0, 1200.0, a, a])
}

#[test]
fn hs074_and_hs075_in_quasi_newton_mode() {
    // Reported to end at MaxIterations with exact_hessian = false (IPOPT: 16 and 17
    // iterations); here they solved before the restoration fix too, which
    // `quasi_newton_mode_never_asks_for_the_exact_hessian` reproduces instead.
    for a in [0.55, 0.48] {
        let p = hs074_075(a);
        for algorithm in [Algorithm::Sqp, Algorithm::InteriorPoint] {
            let r = solve(&p, &opts(algorithm, false));
            assert!(
                r.status.is_success(),
                "{} {algorithm:?}: {:?} {}",
                p.name,
                r.status,
                r.message
            );
            let err = (r.objective - p.fstar).abs() / p.fstar;
            assert!(err < 1e-6, "{} {algorithm:?}: f = {}", p.name, r.objective);
        }
    }
}

/// A problem that records every call of its exact Hessian.
struct Watched<P> {
    inner: P,
    hessian_calls: std::sync::atomic::AtomicUsize,
}

impl<P: optimizer::Nlp> optimizer::Nlp for Watched<P> {
    crate::forward_declaration!();
    fn objective(&self, x: &[f64]) -> Result<f64, optimizer::EvalError> {
        self.inner.objective(x)
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> optimizer::EvalResult {
        self.inner.gradient(x, g)
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> optimizer::EvalResult {
        self.inner.constraints(x, c)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn jacobian_values(&self, x: &[f64], v: &mut [f64]) -> optimizer::EvalResult {
        self.inner.jacobian_values(x, v)
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.inner.hessian_structure()
    }
    fn hessian_values(&self, x: &[f64], s: f64, y: &[f64], v: &mut [f64]) -> optimizer::EvalResult {
        self.hessian_calls
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // the collocation transcription asserts this (and panicked)
        let expected = self.inner.hessian_structure().map_or(0, |h| h.len());
        assert_eq!(
            v.len(),
            expected,
            "Hessian values into a buffer of another pattern"
        );
        self.inner.hessian_values(x, s, y, v)
    }
}

#[test]
fn quasi_newton_mode_never_asks_for_the_exact_hessian() {
    // Restoration asked the NLP for its exact Hessian even with exact_hessian = false, into a
    // buffer laid out for the BFGS pattern. Problems that enter restoration: an infeasible
    // start of hs074, a disc and a half-plane that do not meet, x² + 1 = 0.
    let problems = [
        hs074_075(0.55),
        problem("disc", &[0.0, 0.0], f64::NAN, |x| x[0] + x[1])
            .cons(0, |x| vec![1.0 - x[0].sq() - x[1].sq(), x[0] + x[1] - 3.0]),
        problem("x2p1", &[1.5], f64::NAN, |x| x[0]).cons(1, |x| vec![x[0].sq() + 1.0]),
    ];
    for p in problems {
        for algorithm in [Algorithm::Sqp, Algorithm::InteriorPoint] {
            let w = Watched {
                inner: p.clone(),
                hessian_calls: Default::default(),
            };
            let r = solve(&w, &opts(algorithm, false));
            let calls = w.hessian_calls.load(std::sync::atomic::Ordering::Relaxed);
            assert_eq!(
                calls, 0,
                "{} {algorithm:?}: {calls} exact Hessians ({:?})",
                p.name, r.status
            );
        }
    }
}

/// min (x₀ − 1)² + (x₁ − 2)² s.t. x₀ + x₁ ≥ 1, with one defect of declaration at a time.
#[derive(Clone, Default)]
struct Declared {
    defect: usize,
}

impl optimizer::Nlp for Declared {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.copy_from_slice(&[-5.0, -5.0]);
        u.copy_from_slice(&[5.0, 5.0]);
        match self.defect {
            1 => l[1] = f64::NAN,
            2 => (l[0], u[0]) = (3.0, 1.0),
            _ => {}
        }
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l[0] = 1.0;
        u[0] = if self.defect == 3 { 0.0 } else { f64::INFINITY };
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&[0.0, if self.defect == 4 { f64::NAN } else { 0.0 }]);
    }
    fn objective(&self, x: &[f64]) -> Result<f64, optimizer::EvalError> {
        Ok((x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2))
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> optimizer::EvalResult {
        g.copy_from_slice(&[2.0 * (x[0] - 1.0), 2.0 * (x[1] - 2.0)]);
        Ok(())
    }
    fn constraints(&self, x: &[f64], c: &mut [f64]) -> optimizer::EvalResult {
        c[0] = x[0] + x[1];
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        match self.defect {
            5 => vec![(0, 0), (0, 2)],
            6 => vec![(1, 0), (0, 1)],
            _ => vec![(0, 0), (0, 1)],
        }
    }
    fn jacobian_values(&self, _x: &[f64], v: &mut [f64]) -> optimizer::EvalResult {
        v.iter_mut().for_each(|x| *x = 1.0);
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        Some(match self.defect {
            7 => vec![(0, 0), (0, 1)],
            8 => vec![(0, 0), (3, 3)],
            _ => vec![(0, 0), (1, 1)],
        })
    }
    fn hessian_values(
        &self,
        _x: &[f64],
        s: f64,
        _y: &[f64],
        v: &mut [f64],
    ) -> optimizer::EvalResult {
        v.iter_mut().for_each(|x| *x = 2.0 * s);
        Ok(())
    }
}

#[test]
fn a_badly_declared_problem_is_a_status_not_a_panic() {
    let expect = [
        (1, "x[1] are NaN"),
        (2, "lower bound 3 above upper bound 1"),
        (3, "c[0]: lower bound 1 above upper bound 0"),
        (4, "starting point's x[1] is NaN"),
        (5, "(0, 2) is outside the 1 × 2 Jacobian"),
        (6, "(1, 0) is outside the 1 × 2 Jacobian"),
        (7, "above the diagonal"),
        (8, "(3, 3) is outside the 2 × 2 Hessian"),
    ];
    for (a, exact) in ALL {
        let ok = solve(&Declared::default(), &opts(a, exact));
        assert_eq!(ok.status, Status::Solved, "{a:?}: {}", ok.message);
        for (defect, needle) in expect {
            let r = std::panic::catch_unwind(|| solve(&Declared { defect }, &opts(a, exact)))
                .unwrap_or_else(|_| panic!("defect {defect} panicked ({a:?}, exact {exact})"));
            assert_eq!(
                r.status,
                Status::InvalidProblem,
                "defect {defect} {a:?}: {}",
                r.message
            );
            assert!(
                r.message.contains(needle),
                "defect {defect}: `{needle}` not in {}",
                r.message
            );
        }
    }
}

#[test]
fn hs013_degenerate_optimum() {
    // x* = (1, 0) violates the constraint qualification; SQP BFGS took an uphill step from an
    // unconverged QP at zero violation, f 1.0002 → 4, and that filter entry blocked every
    // later step (LineSearchFailed at f = 4). f* = 1.
    let p = problem("hs013", &[-2.0, -2.0], 1.0, |x| {
        (x[0] - 2.0).sq() + x[1].sq()
    })
    .cons(0, |x| vec![(1.0 - x[0]).powi(3) - x[1]])
    .lower(&[0.0, 0.0]);
    for (a, exact) in ALL {
        let r = solve(&p, &opts(a, exact));
        println!(
            "hs013 {a:?} exact {exact}: {:?} f = {} in {} iterations",
            r.status, r.objective, r.iterations
        );
        assert!(
            r.status.is_success(),
            "{a:?} {exact}: {:?} {}",
            r.status,
            r.message
        );
        // (1 − x₁)³ is flat at x*: a violation within tol_primal (1e-8) moves x₁ by 2e-3
        assert!(
            (r.objective - 1.0).abs() < 5e-3,
            "{a:?} {exact}: f = {}",
            r.objective
        );
        assert!(
            r.constraint_violation <= 1e-8,
            "{a:?} {exact}: {}",
            r.constraint_violation
        );
    }
}

#[test]
fn scaling_is_read_at_the_users_start() {
    // hs109 starts at x₀ = 0, outside 196 ≤ x₅…x₇ ≤ 252. Scales read at the projected start
    // (x₅…x₇ = 196, row gradients ~1e5) shrank the rows by 1e-3 and the SQP ran to max_iter
    // in both Hessian modes; IPOPT reads them at the user's x₀ and solves in 21.
    let p = extended("hs109");
    for (a, exact) in ALL {
        let r = solve(&p, &opts(a, exact));
        assert!(
            r.status.is_success(),
            "{a:?} exact {exact}: {:?} {}",
            r.status,
            r.message
        );
        assert!(
            (r.objective - p.fstar).abs() < 1e-6 * p.fstar,
            "{a:?} exact {exact}: f = {}",
            r.objective
        );
    }
}

#[test]
fn the_default_time_limit_is_minutes_not_an_hour() {
    assert!(SolverOptions::default().max_time <= std::time::Duration::from_secs(600));
}

#[test]
fn the_exact_hessian_sqp_does_not_creep_on_nonconvex_problems() {
    // Issue 17, defect 7. The QP's interior point kept the largest inertia-correction shift
    // any of its iterations had needed (early ones, before the barrier terms of its active
    // constraints had grown), so it solved min gᵀd + ½dᵀ(H + δI)d with δ ≈ ‖H‖: every SQP
    // step was a gradient step of length ‖g‖/δ. hs114 crept to max_iter (1000, within 4e-4
    // of f*), hs098 too, hs097 stalled 1.1e-6 above f* after 928. The shift is now chosen
    // per iteration, as IPOPT's: hs114 takes 18, hs098 5, hs097 3.
    for (name, fstar, max_iter) in [
        ("hs114", -1768.80696, 40),
        ("hs098", 4.0712463, 20), // its local minimum (hs_extended.rs)
        ("hs097", 3.1358091, 20),
    ] {
        let p = extended(name);
        let r = solve(&p, &opts(Algorithm::Sqp, true));
        println!(
            "{name}: {:?} f = {} in {}",
            r.status, r.objective, r.iterations
        );
        assert_eq!(r.status, Status::Solved, "{name}: {}", r.message);
        assert!(
            (r.objective - fstar).abs() <= 1e-6 * fstar.abs(),
            "{name}: f = {}",
            r.objective
        );
        assert!(
            r.iterations <= max_iter,
            "{name}: {} iterations",
            r.iterations
        );
    }
}

#[test]
fn a_nonconvex_qp_step_that_raises_the_penalty_is_not_taken() {
    // The QP is convexified only on the working set; with the per-iteration shift its
    // interior point may end at a local minimiser of a nonconvex QP, along which f + ν v
    // rises to first order. hs116 at iteration 22: ∇f·d = +0.69 with v − v_lin = 1.4e-12
    // (the old test, "f rises and v does not fall by 1e-12", let it through), a predicted
    // model decrease of −886 from negative curvature, and the line search backtracked to
    // LineSearchFailed. Such a step is now solved again with H + δI ≻ 0 on the whole space.
    let p = extended("hs116");
    let r = solve(&p, &opts(Algorithm::Sqp, true));
    println!(
        "hs116: {:?} f = {} in {}",
        r.status, r.objective, r.iterations
    );
    assert!(r.status.is_success(), "{:?} {}", r.status, r.message);
}

#[test]
fn both_sides_of_a_doubly_bounded_variable_count_in_the_complementarity() {
    // hs025 starts with every variable bounded on both sides; the interior point starts with
    // z_L = z_U = 1, and its complementarity was measured on z = z_L − z_U = 0: "Solved" at
    // iteration 0, at f = 32.835 (the start, where the gradient is 1e-10), f* = 0. IPOPT:
    // 36 iterations.
    let p = extended("hs025");
    let r = solve(&p, &opts(Algorithm::InteriorPoint, true));
    assert!(r.status.is_success(), "{:?} {}", r.status, r.message);
    assert!(r.iterations > 0);
    assert!(r.objective < 1e-8, "f = {}", r.objective);
}

/// A problem of `common::hs_extended` by name.
fn extended(name: &str) -> common::Dense {
    common::hs_extended::all()
        .into_iter()
        .find(|p| p.name == name)
        .unwrap()
}
