//! Every way a solve can end is reported as such: local infeasibility, unboundedness, failing
//! callbacks (cut back, or reported at the start), iteration and time limits.
mod common;

use common::hyperdual::Hd;
use common::{problem, Dense};
use optimizer::{
    solve, solve_with_observer, Algorithm, EvalError, EvalResult, Nlp, SolveResult, SolverOptions,
    Status,
};
use std::time::Duration;

fn quiet() -> SolverOptions {
    SolverOptions {
        print_level: 0,
        ..Default::default()
    }
}

/// The solve by each algorithm (SQP, interior point) with these options: every status must be
/// reported by both.
fn solve_all<P: Nlp>(p: &P, opts: &SolverOptions) -> Vec<(Algorithm, SolveResult)> {
    [Algorithm::Sqp, Algorithm::InteriorPoint]
        .into_iter()
        .map(|algorithm| {
            let o = SolverOptions {
                algorithm,
                ..opts.clone()
            };
            (algorithm, solve(p, &o))
        })
        .collect()
}

#[test]
fn convex_infeasible_problem_is_reported_infeasible() {
    // Unit disc and the half-plane x + y ≥ 3 do not meet.
    let p = problem("disc", &[0.0, 0.0], f64::NAN, |x| x[0] + x[1])
        .cons(0, |x| vec![1.0 - x[0].sq() - x[1].sq(), x[0] + x[1] - 3.0]);
    for (a, r) in solve_all(&p, &quiet()) {
        assert_eq!(r.status, Status::Infeasible, "{a:?}: {}", r.message);
        assert!(
            r.constraint_violation > 0.5,
            "{a:?}: {}",
            r.constraint_violation
        );
        assert!(r.message.contains("infeasib"), "{a:?}: {}", r.message);
    }
}

#[test]
fn equality_without_real_solution_is_reported_infeasible() {
    // x² + 1 = 0: the violation is stationary at x = 0.
    let p = problem("x2p1", &[1.5], f64::NAN, |x| x[0]).cons(1, |x| vec![x[0].sq() + 1.0]);
    for (a, r) in solve_all(&p, &quiet()) {
        assert_eq!(r.status, Status::Infeasible, "{a:?}: {}", r.message);
        assert!(r.x[0].abs() < 1e-3, "{a:?}: {:?}", r.x);
    }
}

#[test]
fn unbounded_problems_are_reported_unbounded() {
    let linear =
        problem("ray", &[0.0, 0.0], f64::NAN, |x| -x[0] - x[1]).cons(1, |x| vec![x[0] - x[1]]);
    let concave = problem("concave", &[1.0, 0.5], f64::NAN, |x| {
        -(x[0].sq()) - x[1].sq()
    })
    .cons(0, |x| vec![x[0] + x[1] - 1.0]);
    for p in [linear, concave] {
        for (a, r) in solve_all(&p, &quiet()) {
            assert_eq!(
                r.status,
                Status::Unbounded,
                "{a:?} {}: {}",
                p.name,
                r.message
            );
        }
    }
}

/// f = x⁴/4 − x (minimum at x = 1) whose callbacks fail (NaN or an error) for x > 1.5: the first
/// Newton steps from 0.1 overshoot into that region and must be cut back.
struct PartialDomain {
    nan: bool,
    x0: f64,
}

impl Nlp for PartialDomain {
    fn num_variables(&self) -> usize {
        1
    }
    fn num_constraints(&self) -> usize {
        0
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l[0] = f64::NEG_INFINITY;
        u[0] = f64::INFINITY;
    }
    fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = self.x0;
    }
    fn objective(&self, x: &[f64]) -> Result<f64, EvalError> {
        if x[0] > 1.5 {
            return if self.nan {
                Ok(f64::NAN)
            } else {
                Err(EvalError(format!("x = {} outside the model", x[0])))
            };
        }
        Ok(x[0].powi(4) / 4.0 - x[0])
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = if x[0] > 1.5 {
            f64::NAN
        } else {
            x[0].powi(3) - 1.0
        };
        Ok(())
    }
    fn constraints(&self, _: &[f64], _: &mut [f64]) -> EvalResult {
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn jacobian_values(&self, _: &[f64], _: &mut [f64]) -> EvalResult {
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        Some(vec![(0, 0)])
    }
    fn hessian_values(&self, x: &[f64], s: f64, _: &[f64], v: &mut [f64]) -> EvalResult {
        v[0] = s * 3.0 * x[0] * x[0];
        Ok(())
    }
}

#[test]
fn failing_callbacks_cut_the_step_back() {
    for nan in [true, false] {
        for (a, r) in solve_all(&PartialDomain { nan, x0: 0.1 }, &quiet()) {
            assert_eq!(r.status, Status::Solved, "{a:?}: {}", r.message);
            assert!(
                (r.x[0] - 1.0).abs() < 1e-6 && (r.objective + 0.75).abs() < 1e-12,
                "{a:?}: {:?}",
                r.x
            );
        }
    }
}

#[test]
fn failing_callback_at_the_start_is_an_evaluation_error() {
    for (a, r) in solve_all(&PartialDomain { nan: true, x0: 2.0 }, &quiet()) {
        assert_eq!(r.status, Status::EvaluationError, "{a:?}");
        assert!(
            r.message.contains("starting point") && r.message.contains("NaN"),
            "{a:?}: {}",
            r.message
        );
    }
}

fn hs071() -> Dense {
    common::hs::all()
        .into_iter()
        .find(|p| p.name == "hs071")
        .unwrap()
}

#[test]
fn iteration_and_time_limits() {
    let limited = SolverOptions {
        max_iter: 2,
        ..quiet()
    };
    for (a, r) in solve_all(&hs071(), &limited) {
        assert_eq!(r.status, Status::MaxIterations, "{a:?}");
        assert_eq!(r.iterations, 2, "{a:?}");
    }
    let timed = SolverOptions {
        max_time: Duration::ZERO,
        ..quiet()
    };
    for (a, r) in solve_all(&hs071(), &timed) {
        assert_eq!(r.status, Status::Timeout, "{a:?}");
    }
}

#[test]
fn hs071_multipliers_and_kkt() {
    // IPOPT's documented hs071 solution: x* = (1, 4.74299963, 3.82114998, 1.37940829),
    // constraint multipliers of magnitude 0.55229366 (product row) and 0.16146856 (sphere
    // row), bound multiplier z_L(x₁) = 1.08787122.
    for (a, r) in solve_all(&hs071(), &quiet()) {
        assert_eq!(r.status, Status::Solved, "{a:?}");
        let xs = [1.0, 4.74299963, 3.82114998, 1.37940829];
        for (x, x_star) in r.x.iter().zip(xs) {
            assert!((x - x_star).abs() < 1e-6, "{a:?}: {:?}", r.x);
        }
        // Our rows are [Σx² − 40 = 0, x₁x₂x₃x₄ − 25 ≥ 0]; an active lower side has y ≤ 0.
        assert!((r.y[0] - 0.16146856).abs() < 1e-6, "{a:?}: {:?}", r.y);
        assert!((r.y[1] + 0.55229366).abs() < 1e-6, "{a:?}: {:?}", r.y);
        assert!((r.z[0] - 1.08787122).abs() < 1e-6, "{a:?}: {:?}", r.z);
        assert!(r.timings.total >= r.timings.evaluation + r.timings.linear_algebra);
    }
}

#[test]
fn degenerate_start_outside_bounds_is_projected() {
    let p = problem("proj", &[5.0], 0.0, |x: &[Hd]| (x[0] - 0.5).sq()).bounds(&[0.0], &[1.0]);
    for (a, r) in solve_all(&p, &quiet()) {
        assert_eq!(r.status, Status::Solved, "{a:?}");
        assert!((r.x[0] - 0.5).abs() < 1e-8, "{a:?}");
    }
}

#[test]
fn an_observer_can_stop_the_solve() {
    for algorithm in [Algorithm::Sqp, Algorithm::InteriorPoint] {
        let opts = SolverOptions {
            algorithm,
            ..quiet()
        };
        let mut seen = Vec::new();
        let r = solve_with_observer(&hs071(), &opts, &mut |info| {
            seen.push(info.iter);
            info.iter < 3
        });
        assert_eq!(r.status, Status::UserRequestedStop, "{algorithm:?}");
        assert_eq!(r.iterations, 3, "{algorithm:?}");
        assert_eq!(seen, vec![0, 1, 2, 3], "{algorithm:?}");
        assert!(r.objective.is_finite());
    }
}
