//! End to end on the generated models: the default gait solve converges from the naive starts
//! with no user guess, its impact, periodicity and contact constraints hold on a fine grid, the
//! independent re-integration agrees and improves with the grid, the naive gait costs far
//! more, and a heavier torso in a copy of the YAML (compiled by build.rs) changes the gait.

use biped::robot_adapter::GeneratedBiped;
use biped_model::naive::naive_gait;
use biped_model::solve::{solve_gait, starts, GaitSolution, START_ITERATIONS};
use biped_model::verification::Verification;
use biped_model::GaitOptions;

fn robot(name: &str) -> GeneratedBiped {
    GeneratedBiped::new(biped::find_model(name).unwrap()).unwrap()
}

fn quiet(ss: usize, ds: usize) -> GaitOptions {
    let mut o = GaitOptions {
        single_support_segments: ss,
        double_support_segments: ds,
        ..Default::default()
    };
    o.sqp.print_level = 0;
    o
}

/// The same problem on a fixed grid: no refinement (the verdict may then be a failure).
fn fixed(ss: usize, ds: usize) -> GaitOptions {
    GaitOptions {
        refinements: 0,
        ..quiet(ss, ds)
    }
}

fn solve(name: &str, o: &GaitOptions) -> (GaitSolution, Verification) {
    let r = robot(name);
    let sol = solve_gait(&r, o).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(
        sol.result.status.is_success(),
        "{name}: {}",
        sol.result.message
    );
    let v = sol.verification.clone();
    if o.refinements > 0 {
        assert!(sol.verified(), "{name}: {}", sol.status());
    }
    (sol, v)
}

#[test]
fn the_default_gait_converges_and_verifies() {
    let o = quiet(20, 5);
    let (sol, v) = solve("five_link_biped", &o);
    assert!(v.passed && v.failures.is_empty(), "{}", v.summary());
    // Every start was tried and reported; the winner is the cheapest converged one.
    assert!(sol.stages.len() > starts().len());
    let winner = &sol.stages[sol.winner];
    for s in sol
        .stages
        .iter()
        .filter(|s| s.name.starts_with("naive gait"))
    {
        // (A relaxed stage solves another problem: its cost is no rival.)
        let full = !s.name.ends_with("relaxed contacts");
        if full && (s.status.starts_with("Optimal") || s.status.starts_with("Solved")) {
            assert!(winner.cost <= s.cost + 1e-9, "{} beat the winner", s.name);
        }
    }
    // Constraints on the collocated points, re-checked outside the optimizer.
    assert!(
        v.collision_error < 1e-7,
        "collision map: {}",
        v.collision_error
    );
    assert!(v.touchdown_position_error < 1e-7);
    assert!(
        v.periodicity_error < 1e-7,
        "periodicity: {}",
        v.periodicity_error
    );
    // Both impulses compressive and inside the cone — the rear one by momentum balance.
    let mu = o.friction;
    for (name, l) in [("front", v.impulse), ("rear", v.rear_impulse)] {
        assert!(l[1] >= -0.05, "{name} impulse pulls: {l:?}");
        assert!(
            l[0].abs() <= mu * l[1] * 1.01 + 0.05,
            "{name} impulse outside the cone: {l:?}"
        );
    }
    // The landing foot comes down, the released rear foot goes up.
    assert!(
        v.touchdown_velocity[1] <= 1e-6,
        "{:?}",
        v.touchdown_velocity
    );
    assert!(
        v.liftoff_acceleration >= -1e-4,
        "{}",
        v.liftoff_acceleration
    );
    // Between the points the interpolant may dip by the scheme's error, no more.
    assert!(
        v.min_swing_height > -1e-3,
        "swing foot at {}",
        v.min_swing_height
    );
    assert!(v.mid_swing_height > 0.0);
    assert!(v.min_stance_normal_force > 0.0);
    assert!(v.max_stance_friction_ratio <= mu * 1.01);
    for f in v.min_normal_force {
        assert!(f > -0.5, "normal force {f}");
    }
    assert!(v.max_friction_ratio <= mu * 1.01 + 1e-3);
    assert!(
        v.front_foot_drift < 1e-3,
        "front foot drifts {}",
        v.front_foot_drift
    );
    // The independent integrator agrees with the collocated trajectory segment by segment.
    assert!(
        v.segment_error.iter().all(|&e| e <= 1e-3),
        "{:?}",
        v.segment_error
    );
    // The paper's comparison: the naive gait (with the torque its passive ankle would need)
    // costs many times the optimum.
    let r = robot("five_link_biped");
    let naive = naive_gait(&r, &o, 400).unwrap();
    let all: Vec<usize> = (0..5).collect();
    let naive_cost = naive.single_support.cost(&all) + naive.double_support.cost(&all);
    assert!(
        naive_cost > 5.0 * sol.cost,
        "naive {naive_cost} vs optimal {}",
        sol.cost
    );
}

#[test]
fn one_segment_errors_shrink_with_the_grid() {
    // Hermite–Simpson is fourth order: halving the single-support segments must cut the
    // interior one-segment error by well over 2 (it measured 18× from 10 to 20 segments).
    let (_, coarse) = solve("five_link_biped", &fixed(10, 5));
    let (_, fine) = solve("five_link_biped", &fixed(20, 5));
    let ratio = coarse.interior_segment_error / fine.interior_segment_error;
    assert!(
        ratio > 4.0,
        "one-segment error {} → {} (ratio {ratio})",
        coarse.interior_segment_error,
        fine.interior_segment_error
    );
}

#[test]
fn a_heavier_torso_in_the_yaml_changes_the_gait() {
    let o = fixed(10, 5);
    let (base, _) = solve("five_link_biped", &o);
    let (heavy, v) = solve("five_link_heavy_torso", &o);
    assert!(v.periodicity_error < 1e-7 && v.collision_error < 1e-7);
    // 10 kg more on the hip must cost more torque, and move differently.
    assert!(
        heavy.cost > 1.05 * base.cost,
        "{} vs {}",
        heavy.cost,
        base.cost
    );
    let (a, b) = (&base.trajectory.phases[0], &heavy.trajectory.phases[0]);
    let t = 0.5 * a.duration;
    let diff = a
        .state(t)
        .iter()
        .zip(b.state(t))
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(diff > 1e-3, "mid-swing states differ by {diff}");
}

#[test]
fn reduced_and_full_double_support_give_the_same_gait() {
    // The paper's claim: the reduced form (3 coordinates integrated) integrates better than the
    // full DAE; both discretise the same problem, so from the same point on the same mesh their
    // optima agree to discretisation error. (From the naive starts they may find different
    // local minima: the problem has several.)
    use biped_model::gait::{solve_stage, warm_start, Stage};
    let reduced = fixed(10, 5);
    assert!(
        reduced.reduced_double_support,
        "the reduced form is the default"
    );
    let (b, vb) = solve("five_link_biped", &reduced);
    let mut full = fixed(10, 5);
    full.reduced_double_support = false;
    let r = robot("five_link_biped");
    let meshes = b
        .trajectory
        .phases
        .iter()
        .map(|p| p.mesh.iter().map(|t| t / p.duration).collect())
        .collect();
    let out = solve_stage(
        &r,
        &full,
        Stage {
            name: "full DAE from the reduced optimum".into(),
            meshes,
            guesses: warm_start(&b.trajectory),
            trust_radius: 0.01,
        },
        &|_| true,
    )
    .unwrap();
    assert!(out.result.status.is_success(), "{}", out.result.message);
    let va =
        biped_model::verification::verify(&r, &full, &out.trajectory, &b.actuated, 2000).unwrap();
    let rel = (out.result.objective - b.cost).abs() / b.cost;
    assert!(
        rel < 2e-3,
        "full {} vs reduced {} (relative {rel:.1e})",
        out.result.objective,
        b.cost
    );
    // The held foot: the DAE drifts between collocation points, the reduced form cannot
    // (measured on this gait: 8.8e-6 against 1.3e-5 m).
    assert!(
        vb.front_foot_drift < va.front_foot_drift,
        "front-foot drift: reduced {} vs full {}",
        vb.front_foot_drift,
        va.front_foot_drift
    );
    println!(
        "full DAE: cost {:.4}, {} iterations, drift {:.1e} m; reduced: cost {:.4}, drift {:.1e} m",
        out.result.objective,
        out.result.iterations,
        va.front_foot_drift,
        b.cost,
        vb.front_foot_drift
    );
}

#[test]
fn a_mid_swing_clearance_is_kept() {
    // The default optimum lifts the foot about 0.136 m at mid-swing; ask for more.
    let mut o = quiet(10, 5);
    o.clearance = 0.16;
    let (_, v) = solve("five_link_biped", &o);
    assert!(
        v.mid_swing_height >= 0.16 - 1e-6,
        "mid-swing height {}",
        v.mid_swing_height
    );
}

#[test]
#[ignore = "known defect: on the problem with every contact condition the SQP converges from no naive start (300 iterations, or local infeasibility); see the optimizer robustness issue"]
fn sqp_and_interior_point_agree_on_the_gait() {
    // Two independent outer algorithms on the same transcription must reach the same optimum
    // from the same starts.
    let ip = fixed(10, 5);
    assert_eq!(ip.sqp.algorithm, optimizer::Algorithm::InteriorPoint);
    let mut sqp = fixed(10, 5);
    sqp.sqp.algorithm = optimizer::Algorithm::Sqp;
    sqp.sqp.tol_primal = optimizer::SqpOptions::default().tol_primal;
    let (a, va) = solve("five_link_biped", &ip);
    let (b, vb) = solve("five_link_biped", &sqp);
    let rel = (a.cost - b.cost).abs() / b.cost;
    assert!(
        rel < 1e-7,
        "interior point {} vs SQP {} (relative {rel:.1e})",
        a.cost,
        b.cost
    );
    for v in [&va, &vb] {
        assert!(v.collision_error < 1e-7 && v.periodicity_error < 1e-7);
    }
}

#[test]
fn a_straggling_start_is_stopped_once_another_converged() {
    // The default continuation: three of the four relaxed starts land in the 518 basin, from
    // which the full problem is locally infeasible (measured: 300 iterations and 8 s, or
    // "local infeasibility" after 89, without the race); the fourth converges in 29.
    let (sol, _) = solve("five_link_biped", &fixed(10, 5));
    let full: Vec<_> = sol
        .stages
        .iter()
        .filter(|s| s.name.ends_with("via relaxed contacts"))
        .collect();
    assert_eq!(full.len(), starts().len());
    let converged = |s: &&&biped_model::gait::StageReport| {
        s.status.starts_with("Optimal") || s.status.starts_with("Solved")
    };
    let fewest = full
        .iter()
        .filter(converged)
        .map(|s| s.iterations)
        .min()
        .unwrap();
    let quickest = full
        .iter()
        .filter(converged)
        .map(|s| s.seconds)
        .fold(f64::INFINITY, f64::min);
    let stopped: Vec<_> = full
        .iter()
        .filter(|s| s.status.starts_with("stopped"))
        .collect();
    assert!(
        !stopped.is_empty(),
        "{:?}",
        full.iter().map(|s| &s.status).collect::<Vec<_>>()
    );
    for s in stopped {
        assert!(
            s.iterations > 2 * fewest + biped_model::solve::STRAGGLER_MARGIN
                || s.seconds > 1.9 * quickest,
            "{} stopped at {} iterations, {} s",
            s.name,
            s.iterations,
            s.seconds
        );
        assert!(s.iterations < START_ITERATIONS, "{}", s.iterations);
    }
}
