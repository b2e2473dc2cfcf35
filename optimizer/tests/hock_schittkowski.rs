//! The Hock–Schittkowski collection: each problem solved from its published starting point and
//! compared with its published optimal objective (relative 1e-6, absolute 1e-8 when f* = 0).
mod common;

use optimizer::{solve, Algorithm, SolverOptions, Status};

/// Problems whose published starting point leads to another local minimum (a KKT point the
/// test still requires the solver to reach), by algorithm.
/// - hs016 starts at (−2, 1), outside x₁ ≥ −0.5; from its projection (−0.5, 1) the vertex
///   (−0.5, √½) with f = 23.1447 is a local minimum.
/// - hs055: IPOPT too ends at f = 6.6667 (scripts/ipopt_reference.py), a vertex of the
///   feasible segment other than the book's (f* = 19/3).
/// - hs097, hs098: f = 4.07124, a local minimum (IPOPT reaches it on hs098, whose feasible
///   set contains hs097's, so f* = 3.13581 for both).
/// - hs002: the interior point (and the SQP with BFGS) finds the global minimum 0.0504 at
///   (1.224, 1.5); the book's f* = 4.9412 is the local one near x₁ = −1.2.
/// - hs044, a nonconvex QP: the interior point's central path from (0, 0, 0, 0) leads to the
///   vertex (3, 0, 4, 0) with f = −13 (f* = −15 is at the vertex (0, 3, 0, 4)); so does the
///   exact-Hessian SQP, whose QP is nonconvex there.
/// - hs097 (SQP, exact Hessian): the vertex (0.26856, 0, 0, 0, 0.028, 0.0134), f = 3.1358091,
///   the book's point, a strict local minimum 3.3e-6 above IPOPT's f* (1.05e-6 relative).
/// - hs059: both algorithms end at the local minimum f = −6.7495 (f* = −7.8028; IPOPT
///   reaches f*).
fn other_local_minimum(algorithm: Algorithm, exact: bool) -> &'static [&'static str] {
    match (algorithm, exact) {
        (Algorithm::Sqp, true) => &["hs016", "hs044", "hs055", "hs059", "hs097", "hs098"],
        (Algorithm::Sqp, false) => &["hs002", "hs016", "hs055", "hs059", "hs097", "hs098"],
        (Algorithm::InteriorPoint, _) => &[
            "hs002", "hs016", "hs044", "hs055", "hs059", "hs097", "hs098",
        ],
    }
}

/// Runs that fail, each with its reason (docs/optimizer.md, the suite's table). A listed
/// failure that starts passing fails the test too, so that the table stays true.
fn known_failures(algorithm: Algorithm, exact: bool) -> &'static [(&'static str, &'static str)] {
    match (algorithm, exact) {
        (Algorithm::Sqp, true) => &KNOWN_SQP_EXACT,
        (Algorithm::Sqp, false) => &KNOWN_SQP_BFGS,
        (Algorithm::InteriorPoint, true) => &KNOWN_IP_EXACT,
        (Algorithm::InteriorPoint, false) => &KNOWN_IP_BFGS,
    }
}

const FLAT_START: (&str, &str) = (
    "hs025",
    "every residual's exponential is below 1e-10 at x₀, which is a KKT point to that \
     accuracy: the SQP stops there, and a BFGS model built from 1e-10 gradients too; the \
     interior point with the exact Hessian leaves it through its barrier (35 iterations, \
     IPOPT 36)",
);
const BADLY_SCALED: &str = "variables from 1e-3 to 1e8 with no variable scaling: \
     gradients in x₃ and x₆ of 1e-8 meet the dual tolerance far from the optimum \
     (IPOPT, exact Hessian, 15 iterations)";
const KNOWN_SQP_EXACT: [(&str, &str); 1] = [FLAT_START];
const KNOWN_SQP_BFGS: [(&str, &str); 2] = [FLAT_START, ("hs054", BADLY_SCALED)];
const KNOWN_IP_EXACT: [(&str, &str); 1] = [(
    "hs057",
    "the line search fails along a step of 1e10 (x₂ unbounded above, the residuals flat in it)",
)];
const KNOWN_IP_BFGS: [(&str, &str); 2] = [FLAT_START, ("hs054", BADLY_SCALED)];

fn check(exact: bool, algorithm: Algorithm) {
    let mut problems = common::hs::all();
    problems.extend(common::hs_extended::all());
    problems.extend(common::hs_extended::cutest());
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
        let local = other_local_minimum(algorithm, exact).contains(&p.name);
        let ok = r.status.is_success() && (err <= p.ftol || local);
        if ok && !local {
            matched += 1;
        }
        println!(
            "{:6} {:>3} it  f = {:+.10e}  f* = {:+.10e}  rel.err {:.1e}  {:?}",
            p.name, r.iterations, r.objective, p.fstar, err, r.status
        );
        if !ok {
            failures.push((
                p.name,
                format!(
                    "{}: {:?} f = {} (f* = {}) in {} it — {}",
                    p.name, r.status, r.objective, p.fstar, r.iterations, r.message
                ),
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
    if only.is_some() {
        return;
    }
    let known = known_failures(algorithm, exact);
    let unexpected: Vec<&str> = failures
        .iter()
        .filter(|(name, _)| !known.iter().any(|(k, _)| k == name))
        .map(|(_, why)| why.as_str())
        .collect();
    let fixed: Vec<&str> = known
        .iter()
        .filter(|(k, _)| !failures.iter().any(|(name, _)| name == k))
        .map(|(k, _)| *k)
        .collect();
    let solved = problems.len() - failures.len();
    let rate = solved as f64 / problems.len() as f64;
    println!(
        "{algorithm:?} exact {exact}: {solved} of {} ({:.1} %)",
        problems.len(),
        100.0 * rate
    );
    assert!(
        unexpected.is_empty(),
        "{} failures not in the table:\n{}",
        unexpected.len(),
        unexpected.join("\n")
    );
    assert!(
        fixed.is_empty(),
        "listed as failing but solved now (update the table): {fixed:?}"
    );
    // Issue 17's bar: the interior point ≥ 98 %, the SQP ≥ 95 %.
    let bar = match algorithm {
        Algorithm::InteriorPoint => 0.98,
        Algorithm::Sqp => 0.95,
    };
    assert!(
        rate >= bar,
        "{:.1} % solved, below {:.0} %",
        100.0 * rate,
        100.0 * bar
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
