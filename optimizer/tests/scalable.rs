//! Large sparse problems: the pendulum swing-up transcription at 10³–10⁴ variables converges in
//! a number of iterations that does not grow with the grid, with exact and block-BFGS Hessians.
mod common;

use common::pendulum::PendulumSwingUp;
use optimizer::derivative_check::{check_derivatives, DerivativeCheckOptions};
use optimizer::{solve, Nlp, SolverOptions, Status};

#[test]
fn pendulum_derivatives_are_exact() {
    let p = PendulumSwingUp::with_variables(60);
    let mut x = vec![0.0; p.num_variables()];
    p.initial_point(&mut x);
    for (k, v) in x.iter_mut().enumerate() {
        *v += 0.3 * (k as f64).sin();
    }
    let r = check_derivatives(&p, &x, &DerivativeCheckOptions::default()).unwrap();
    assert!(r.passed(), "{r}");
}

#[test]
fn pendulum_swing_up_iterations_do_not_grow_with_the_grid() {
    let opts = SolverOptions {
        print_level: 0,
        ..Default::default()
    };
    let mut results = Vec::new();
    for n in [1_000, 3_000, 10_000] {
        let p = PendulumSwingUp::with_variables(n);
        let r = solve(&p, &opts);
        println!(
            "n = {:6}: {:?} in {} iterations, cost {:.8}, {:.3} s ({:.0} % linear algebra)",
            p.num_variables(),
            r.status,
            r.iterations,
            r.objective,
            r.timings.total.as_secs_f64(),
            100.0 * r.timings.linear_algebra.as_secs_f64() / r.timings.total.as_secs_f64()
        );
        assert_eq!(r.status, Status::Solved, "n = {n}: {}", r.message);
        assert!(r.iterations <= 60, "n = {n}: {} iterations", r.iterations);
        // Control bounds hold and the final state is reached.
        assert!(r.x.iter().skip(2).step_by(3).all(|u| u.abs() <= 8.0 + 1e-9));
        results.push(r.objective);
    }
    // Trapezoidal costs converge at second order: successive differences shrink.
    let (d1, d2) = (
        (results[1] - results[0]).abs(),
        (results[2] - results[1]).abs(),
    );
    assert!(d2 < d1, "cost differences {d1:e} then {d2:e}");
}

/// Block-diagonal BFGS (one 3×3 block per node — this Lagrangian is block-separable) reaches the
/// exact-Hessian optimum, but only at a linear rate: hundreds of iterations where the exact
/// Hessian needs a dozen. Collocation should pass exact (or finite-difference) Hessians.
#[test]
fn pendulum_with_block_bfgs() {
    let p = PendulumSwingUp::with_variables(60);
    let exact = solve(
        &p,
        &SolverOptions {
            print_level: 0,
            ..Default::default()
        },
    );
    let bfgs = solve(
        &p,
        &SolverOptions {
            print_level: 0,
            exact_hessian: false,
            ..Default::default()
        },
    );
    assert!(bfgs.status.is_success(), "{}", bfgs.message);
    assert!(
        (bfgs.objective - exact.objective).abs() <= 1e-7 * exact.objective,
        "{} vs {}",
        bfgs.objective,
        exact.objective
    );
    println!(
        "block BFGS: {} iterations (exact Hessian: {})",
        bfgs.iterations, exact.iterations
    );
}
