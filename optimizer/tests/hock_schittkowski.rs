//! The Hock–Schittkowski collection: each problem solved from its published starting point and
//! compared with its published optimal objective (relative 1e-6, absolute 1e-8 when f* = 0).
mod common;

use optimizer::{solve, Algorithm, SolverOptions, Status};

/// Problems whose published starting point leads to another local minimum (a KKT point the
/// test still requires the solver to reach): hs016 starts at (−2, 1), outside x₁ ≥ −0.5; from
/// its projection (−0.5, 1) the vertex (−0.5, √½) with f = 23.1447 is a local minimum.
const OTHER_LOCAL_MINIMUM: &[&str] = &["hs016"];

/// The same for the interior-point method, whose central path from hs044's starting point
/// (0, 0, 0, 0) leads to the vertex (3, 0, 4, 0) with f = −13, a local minimum of this
/// nonconvex QP (f* = −15 is at the vertex (0, 3, 0, 4)).
const OTHER_LOCAL_MINIMUM_INTERIOR_POINT: &[&str] = &["hs016", "hs044"];

fn check(exact: bool, algorithm: Algorithm) {
    let problems = common::hs::all();
    assert!(problems.len() >= 40);
    let opts = SolverOptions {
        print_level: 0,
        exact_hessian: exact,
        algorithm,
        ..Default::default()
    };
    let mut failures = Vec::new();
    let mut total_iter = 0;
    let mut matched = 0;
    let only = std::env::var("HS_ONLY").ok();
    for p in &problems {
        if only.as_deref().is_some_and(|o| o != p.name) {
            continue;
        }
        let mut opts = opts.clone();
        if only.is_some() {
            opts.print_level = std::env::var("HS_PRINT").map_or(2, |v| v.parse().unwrap());
        }
        let r = solve(p, &opts);
        total_iter += r.iterations;
        let err = (r.objective - p.fstar).abs() / p.fstar.abs().max(1.0);
        let local = match algorithm {
            Algorithm::Sqp => OTHER_LOCAL_MINIMUM,
            Algorithm::InteriorPoint => OTHER_LOCAL_MINIMUM_INTERIOR_POINT,
        }
        .contains(&p.name);
        let ok = r.status.is_success() && (err <= 1e-6 || local);
        if ok && !local {
            matched += 1;
        }
        println!(
            "{:6} {:>3} it  f = {:+.10e}  f* = {:+.10e}  rel.err {:.1e}  {:?}",
            p.name, r.iterations, r.objective, p.fstar, err, r.status
        );
        if !ok {
            failures.push(format!(
                "{}: {:?} f = {} (f* = {}) — {}",
                p.name, r.status, r.objective, p.fstar, r.message
            ));
        }
        if r.status == Status::Solved {
            assert!(
                r.inf_pr <= 1e-8 && r.inf_du <= 1e-6,
                "{}: Solved with KKT errors {} {}",
                p.name,
                r.inf_pr,
                r.inf_du
            );
        }
    }
    println!(
        "{} problems, {matched} at the published optimum, {} iterations in total",
        problems.len(),
        total_iter
    );
    if only.is_none() {
        assert!(
            matched >= 40,
            "only {matched} problems reach their published optimum"
        );
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn hock_schittkowski_exact_hessian() {
    check(true, Algorithm::Sqp);
}

#[test]
fn hock_schittkowski_bfgs() {
    check(false, Algorithm::Sqp);
}

#[test]
fn hock_schittkowski_interior_point() {
    check(true, Algorithm::InteriorPoint);
}

#[test]
fn hock_schittkowski_interior_point_bfgs() {
    check(false, Algorithm::InteriorPoint);
}
