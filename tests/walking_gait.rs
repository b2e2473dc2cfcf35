//! End to end on the generated models: the default gait solve converges from the naive starts
//! with no user guess, its impact, periodicity and contact constraints hold on a fine grid, the
//! independent re-integration agrees and improves with the grid, the naive gait costs far
//! more, a heavier torso in a copy of the YAML (compiled by build.rs) changes the gait, and a
//! biped of another topology (seven links: arms) walks from its YAML with no code of its own.

use biped::robot_adapter::GeneratedBiped;
use biped_model::naive::naive_gait;
use biped_model::solve::{solve_gait, starts, GaitSolution, START_ITERATIONS};
use biped_model::verification::Verification;
use biped_model::{GaitOptions, Robot};

fn robot(name: &str) -> GeneratedBiped {
    GeneratedBiped::new(biped::find_model(name).unwrap()).unwrap()
}

fn quiet(ss: usize, ds: usize) -> GaitOptions {
    let mut o = GaitOptions {
        single_support_segments: ss,
        double_support_segments: ds,
        ..Default::default()
    };
    o.solver.print_level = 0;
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
fn a_seven_link_biped_with_arms_walks_from_its_yaml_alone() {
    // models/seven_link_biped.yaml: the five links plus two arms hanging from the shoulders,
    // paired in its `leg_swap`. Nothing in the walking layer names its joints.
    let o = quiet(20, 5);
    let (sol, v) = solve("seven_link_biped", &o);
    assert!(v.passed && v.failures.is_empty(), "{}", v.summary());
    let r = robot("seven_link_biped");
    assert_eq!(r.nq(), 7);
    // Reduced double support: every joint but the rear ankle and knee is integrated.
    assert_eq!(
        biped_model::reduced_dynamics::independent_joints(&r),
        [2, 3, 4, 5, 6]
    );
    // The arms are used (they swing through a tenth of a radian or more) and stay within the
    // shoulders' ±0.8 rad of the YAML.
    let ss = &sol.trajectory.phases[0];
    let shoulder: Vec<f64> = (0..=50)
        .map(|k| ss.state(ss.duration * k as f64 / 50.0)[5])
        .collect();
    let (lo, hi) = shoulder
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let slack = biped_model::Tolerances::default().limits;
    assert!(
        hi - lo > 0.1 && lo >= -0.8 - slack && hi <= 0.8 + slack,
        "shoulder {lo}..{hi}"
    );
    // Periodic through the leg swap, which exchanges the arms.
    assert!(v.periodicity_error < 1e-7, "{}", v.periodicity_error);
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
    assert_eq!(ip.solver.algorithm, optimizer::Algorithm::InteriorPoint);
    let mut sqp = fixed(10, 5);
    sqp.solver.algorithm = optimizer::Algorithm::Sqp;
    sqp.solver.tol_primal = optimizer::SolverOptions::default().tol_primal;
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

#[test]
fn every_contact_condition_has_exact_derivatives() {
    // The whole transcription — stance cone, both impulses, approach and touch-down speed,
    // lift-off acceleration, the free robot's impact of an instantaneous double support — at a
    // perturbed naive point, against central differences (IPOPT's derivative test).
    use biped_model::gait::{with_transcription, Stage};
    use biped_model::naive::naive_gait;
    use optimizer::collocation::ocp::uniform_mesh;
    use optimizer::derivative_check::{check_derivatives, DerivativeCheckOptions};
    use optimizer::Nlp;
    let r = robot("five_link_biped");
    for (ds, reduced) in [(0.15, true), (0.15, false), (0.0, false)] {
        let o = GaitOptions {
            double_support: ds,
            reduced_double_support: reduced,
            max_touchdown_speed: 2.0,
            ..quiet(6, 3)
        };
        let naive = naive_gait(&r, &o, 100).unwrap();
        let actuated = biped_model::options::actuated_joints(&r, &o);
        let guess = |p: std::sync::Arc<biped_model::naive::PhaseSamples>| {
            let act = actuated.clone();
            optimizer::collocation::Guess::Function(Box::new(move |s| {
                let (x, tau) = p.at(s);
                (x, act.iter().map(|&j| tau[j]).collect())
            }))
        };
        let stage = Stage {
            name: "derivative test".into(),
            meshes: vec![uniform_mesh(6), uniform_mesh(3)],
            guesses: vec![guess(naive.single_support), guess(naive.double_support)],
            trust_radius: 0.3,
        };
        let report = with_transcription(&r, &o, stage, |tr, _| {
            let mut x = vec![0.0; tr.num_variables()];
            tr.initial_point(&mut x);
            // Off the naive gait (where the landing foot is at rest): every row non-trivial.
            for (i, v) in x.iter_mut().enumerate() {
                *v += 0.02 * (((i * 7919) % 13) as f64 / 6.0 - 1.0);
            }
            let opts = DerivativeCheckOptions {
                second_order: false,
                ..Default::default()
            };
            check_derivatives(tr, &x, &opts).unwrap()
        })
        .unwrap();
        assert!(
            report.passed(),
            "double support {ds}, reduced {reduced}: {} wrong entries of {}, first {:?}",
            report.wrong.len(),
            report.entries_checked,
            report
                .wrong
                .first()
                .map(|w| (&w.name, w.user, w.finite_difference))
        );
    }
}

#[test]
fn a_vanishing_double_support_approaches_the_instantaneous_one() {
    // The two-phase problem as its double-support fraction shrinks, against the single-phase
    // problem with the free robot's impact: the costs must approach each other.
    let cost = |ds: f64| {
        let (sol, v) = solve(
            "five_link_biped",
            &GaitOptions {
                double_support: ds,
                ..quiet(20, 3)
            },
        );
        assert!(v.passed, "double support {ds}: {}", v.summary());
        sol.cost
    };
    let instant = cost(0.0);
    let (a, b) = (cost(0.08), cost(0.02));
    println!("double support 0.08: {a:.4}, 0.02: {b:.4}, instantaneous: {instant:.4}");
    assert!(
        (b - instant).abs() < (a - instant).abs() || (b - instant).abs() < 0.05 * instant,
        "0.08 → {a}, 0.02 → {b}, instantaneous {instant}"
    );
}

/// Random problems as a new user would pose them (stride 0.36–0.76 m, half step 0.65–1.40 s,
/// double support 0.08–0.39, μ 0.46–0.93, either ankle, either knee rule): every reported
/// success passes every check — re-verified here from the trajectory on a finer grid — and
/// every failure names the checks that failed.
fn sweep(problems: std::ops::Range<u64>) {
    use biped_model::options::KneeConstraint;
    use biped_model::verification::verify;
    let r = robot("five_link_biped");
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = |a: f64, b: f64| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        a + (b - a) * ((s >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut all = vec![];
    for _ in 0..problems.end {
        all.push(GaitOptions {
            step_length: uniform(0.36, 0.76),
            duration: uniform(0.65, 1.40),
            double_support: uniform(0.08, 0.39),
            friction: uniform(0.46, 0.93),
            ankle_actuated: uniform(0.0, 1.0) < 0.5,
            knees: if uniform(0.0, 1.0) < 0.5 {
                KneeConstraint::Human
            } else {
                KneeConstraint::Free
            },
            ..quiet(20, 5)
        });
    }
    for (k, o) in all.iter_mut().enumerate().skip(problems.start as usize) {
        // A refinement that crawls is a failure to report, not to wait for.
        o.solver.max_iter = 300;
        let o = &*o;
        let what = format!(
            "problem {k}: stride {:.3}, duration {:.3}, double support {:.3}, μ {:.3}",
            o.step_length, o.duration, o.double_support, o.friction
        );
        match solve_gait(&r, o) {
            Ok(sol) if sol.verified() => {
                let v = verify(&r, o, &sol.trajectory, &sol.actuated, 3000).unwrap();
                assert!(v.passed, "{what}: reported verified, but {}", v.summary());
                println!("{what}: verified, cost {:.4}", sol.cost);
            }
            Ok(sol) => {
                let status = sol.status();
                assert!(!sol.verification.failures.is_empty(), "{what}: {status}");
                for f in &sol.verification.failures {
                    assert!(
                        status.contains(&f.check),
                        "{what}: `{}` unnamed in {status}",
                        f.check
                    );
                }
                println!("{what}: {status}");
            }
            Err(e) => {
                // No start converged: a solve failure, which says so.
                assert!(
                    matches!(&e, biped_model::Error::Solve(m) if m.contains("converged")),
                    "{what}: {e:?}"
                );
                println!("{what}: {e}");
            }
        }
    }
}

#[test]
fn random_problems_report_success_only_when_verified() {
    sweep(0..3);
}

#[test]
#[ignore = "the full 20-problem sweep, about a minute: cargo test --release --test walking_gait -- --ignored"]
fn random_problems_report_success_only_when_verified_all_20() {
    sweep(0..20);
}
