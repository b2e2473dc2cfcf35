//! End to end on the generated models: the default gait solve converges from the naive starts
//! with no user guess, its impact, periodicity and contact constraints hold on a fine grid, the
//! independent re-integration agrees and improves with the grid, the naive gait costs far
//! more, and a heavier torso in a copy of the YAML (compiled by build.rs) changes the gait.

use biped::robot_adapter::GeneratedBiped;
use biped_model::gait::{solve_gait, starts, GaitOptions, GaitSolution};
use biped_model::naive::naive_gait;
use biped_model::verification::{verify, Verification};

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

fn solve(name: &str, o: &GaitOptions) -> (GaitSolution, Verification) {
    let r = robot(name);
    let sol = solve_gait(&r, o).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert!(
        sol.result.status.is_success(),
        "{name}: {}",
        sol.result.message
    );
    let v = verify(&r, o, &sol, 2000).unwrap();
    (sol, v)
}

#[test]
fn the_default_gait_converges_and_verifies() {
    let o = quiet(20, 5);
    let (sol, v) = solve("five_link_biped", &o);
    // Every start was tried and reported; the winner is the cheapest converged one.
    assert_eq!(sol.stages.len(), starts().len() + 1);
    let winner = &sol.stages[sol.winner];
    for s in &sol.stages[..starts().len()] {
        if s.status.starts_with("Optimal") || s.status.starts_with("Solved") {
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
    assert!(v.impulse[1] >= -1e-7, "pulling impulse {:?}", v.impulse);
    assert!(v.impulse[0].abs() <= o.friction * v.impulse[1] + 1e-7);
    // Between the points the interpolant may dip by the scheme's error, no more.
    assert!(
        v.min_swing_height > -2e-3,
        "swing foot at {}",
        v.min_swing_height
    );
    assert!(v.mid_swing_height > 0.0);
    for f in v.min_normal_force {
        assert!(f > -1.0, "normal force {f}");
    }
    assert!(v.max_friction_ratio <= o.friction + 1e-2);
    assert!(
        v.front_foot_drift < 5e-3,
        "front foot drifts {}",
        v.front_foot_drift
    );
    // The independent integrator agrees with the collocated trajectory segment by segment.
    assert!(
        v.segment_error[0] < 1e-2 && v.segment_error[1] < 1e-2,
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
    let (_, coarse) = solve("five_link_biped", &quiet(10, 5));
    let (_, fine) = solve("five_link_biped", &quiet(20, 5));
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
    let o = quiet(10, 5);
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
    // full DAE; both discretise the same problem, so their optima agree to discretisation error.
    let mut full = quiet(10, 5);
    full.reduced_double_support = false;
    let reduced = quiet(10, 5);
    assert!(
        reduced.reduced_double_support,
        "the reduced form is the default"
    );
    let (a, va) = solve("five_link_biped", &full);
    let (b, vb) = solve("five_link_biped", &reduced);
    let rel = (a.cost - b.cost).abs() / a.cost;
    assert!(
        rel < 2e-3,
        "full {} vs reduced {} (relative {rel:.1e})",
        a.cost,
        b.cost
    );
    // The held foot: the DAE drifts between collocation points, the reduced form cannot.
    assert!(
        vb.front_foot_drift < 0.3 * va.front_foot_drift,
        "front-foot drift: reduced {} vs full {}",
        vb.front_foot_drift,
        va.front_foot_drift
    );
    println!(
        "full DAE: cost {:.4}, {} iterations, {:.2} s, drift {:.1e} m; reduced: cost {:.4}, {} iterations, {:.2} s, drift {:.1e} m",
        a.cost,
        a.result.iterations,
        a.result.timings.total.as_secs_f64(),
        va.front_foot_drift,
        b.cost,
        b.result.iterations,
        b.result.timings.total.as_secs_f64(),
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
fn sqp_and_interior_point_find_the_same_gait() {
    // Two independent outer algorithms on the same transcription: the interior-point method
    // (the default) and the SQP must reach the same optimum from the same starts.
    let ip = quiet(10, 5);
    assert_eq!(ip.sqp.algorithm, optimizer::Algorithm::InteriorPoint);
    let mut sqp = quiet(10, 5);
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
    let factorisations =
        |s: &GaitSolution| s.result.factorizations as f64 / s.result.iterations as f64;
    println!(
        "interior point: cost {:.6}, {} iterations, {:.1} factorisations each, {:.2} s; SQP: cost {:.6}, {} iterations, {:.1} factorisations each, {:.2} s",
        a.cost,
        a.result.iterations,
        factorisations(&a),
        a.result.timings.total.as_secs_f64(),
        b.cost,
        b.result.iterations,
        factorisations(&b),
        b.result.timings.total.as_secs_f64()
    );
}

#[test]
fn a_straggling_start_is_stopped_once_another_converged() {
    // With μ = 0.5 the legs-97 %, upright start crawls (300 iterations, 5 s, before the race);
    // the other three converge in 36–38 iterations.
    let mut o = quiet(10, 5);
    o.friction = 0.5;
    let (sol, _) = solve("five_link_biped", &o);
    let starts = &sol.stages[..starts().len()];
    let fewest = starts
        .iter()
        .filter(|s| s.status.starts_with("Optimal") || s.status.starts_with("Solved"))
        .map(|s| s.iterations)
        .min()
        .unwrap();
    let stopped: Vec<_> = starts
        .iter()
        .filter(|s| s.status.starts_with("stopped"))
        .collect();
    assert!(
        !stopped.is_empty(),
        "{:?}",
        starts.iter().map(|s| &s.status).collect::<Vec<_>>()
    );
    for s in stopped {
        assert!(
            s.iterations > 2 * fewest,
            "{} stopped at {}",
            s.name,
            s.iterations
        );
        assert!(
            s.iterations < biped_model::gait::START_ITERATIONS,
            "{}",
            s.iterations
        );
    }
}
