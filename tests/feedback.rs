//! The closed-loop controller (issue 13, paper §4): the LQR's certificate against the open
//! loop's, simulated walking from perturbed starts, the off-orbit table's centre against the
//! orbit, sharded tables merged against the unsharded build, and the LQR on the seven-link
//! biped (the feedback layer names no joint).

use biped::robot_adapter::GeneratedBiped;
use biped_model::feedback::contact_projection::ContactProjection;
use biped_model::feedback::grid::{self, GridSpec};
use biped_model::feedback::grid_law::GridLaw;
use biped_model::feedback::lqr::{LqrWeights, TvLqr};
use biped_model::feedback::simulation::{
    largest_push, simulate, Push, PushSearch, SimOptions, SimResult,
};
use biped_model::feedback::{
    design_orbit, poincare, Clock, FeedbackLaw, OpenLoop, Sampled, REAR_IMPULSE_SPEED,
};
use biped_model::off_orbit::Orbit;
use biped_model::{GaitOptions, Robot};
use std::sync::OnceLock;

fn robot() -> GeneratedBiped {
    GeneratedBiped::new(biped::find_model("five_link_biped").unwrap()).unwrap()
}

struct Fixture {
    design: GaitOptions,
    plant: GaitOptions,
    orbit: Orbit,
    clock: Clock,
}

fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let plant = GaitOptions::default();
        let (design, orbit) = design_orbit(&robot(), &plant).unwrap();
        let clock = Clock::new(&orbit, 1000.0);
        Fixture {
            plant: GaitOptions {
                friction: plant.friction,
                ..design.clone()
            },
            design,
            orbit,
            clock,
        }
    })
}

fn lqr(f: &Fixture) -> TvLqr {
    TvLqr::new(
        &robot(),
        &f.design,
        &f.orbit,
        &f.clock,
        LqrWeights::default(),
    )
    .unwrap()
}

fn run(f: &Fixture, law: &dyn FeedbackLaw, start: Vec<f64>, steps: usize) -> SimResult {
    let sim = SimOptions {
        steps,
        start,
        push: None,
        tolerance: 1e-9,
        record: false,
    };
    simulate(&robot(), &f.plant, &f.orbit, &f.clock, law, &sim)
}

#[test]
fn the_lqr_certifies_the_orbit_and_the_open_loop_does_not() {
    let f = fixture();
    let k = lqr(f);
    let closed = k.multipliers(true)[0].norm();
    let open = k.multipliers(false)[0].norm();
    assert!(closed < 0.05, "closed-loop multiplier {closed}");
    assert!(open > 10.0, "open-loop multiplier {open}");
    // Independently: the simulated step map's Jacobian (nonlinear hybrid system, impacts and
    // touch-down timing included) has its eigenvalues inside the unit circle too.
    let fd = poincare::multipliers(&robot(), &f.plant, &f.orbit, &f.clock, &k).unwrap();
    assert!(fd[0].norm() < 0.05, "simulated step map: {:?}", fd[0]);
    // The open loop cannot even complete the steps of the difference quotient.
    let open_law = OpenLoop {
        nominal: Sampled::new(&f.orbit.trajectory.phases, &f.clock),
    };
    assert!(poincare::multipliers(&robot(), &f.plant, &f.orbit, &f.clock, &open_law).is_err());
}

#[test]
fn from_a_perturbed_start_the_open_loop_falls_and_the_lqr_walks_back_to_the_orbit() {
    let f = fixture();
    let mut start = f.orbit.section.clone();
    start[3] += 0.05; // a joint rate at lift-off [rad/s]
    let open_law = OpenLoop {
        nominal: Sampled::new(&f.orbit.trajectory.phases, &f.clock),
    };
    let open = run(f, &open_law, start.clone(), 10);
    assert!(open.fell() && open.steps.is_empty(), "{:?}", open.outcome);
    let k = lqr(f);
    let closed = run(f, &k, start.clone(), 10);
    assert!(!closed.fell(), "{:?}", closed.outcome);
    let devs: Vec<f64> = closed
        .steps
        .iter()
        .map(|s| f.orbit.deviation(&s.z_end))
        .collect();
    assert!(
        devs[9] < 0.2 * f.orbit.deviation(&start),
        "deviations {devs:?}"
    );
    for s in &closed.steps[1..] {
        assert!(
            (s.cost / f.orbit.cost - 1.0).abs() < 0.01,
            "step cost {}",
            s.cost
        );
    }
}

#[test]
fn at_zero_perturbation_each_law_reproduces_the_orbit_and_its_cost() {
    let f = fixture();
    let k = lqr(f);
    let robot = robot();
    let cones = ContactProjection::for_design(&k, &robot, &f.design, &f.orbit, &f.clock);
    for law in [&k as &dyn FeedbackLaw, &cones] {
        let r = run(f, law, f.orbit.section.clone(), 5);
        assert!(!r.fell(), "{}: {:?}", law.name(), r.outcome);
        for s in &r.steps {
            assert!(
                (s.cost / f.orbit.cost - 1.0).abs() < 2e-3,
                "{}: {} vs {}",
                law.name(),
                s.cost,
                f.orbit.cost
            );
            assert!(f.orbit.deviation(&s.z_end) < 1e-2);
            assert!((s.step_length - f.design.step_length).abs() < 1e-3);
            assert!((s.double_support - f.orbit.trajectory.phases[1].duration).abs() < 1e-9);
        }
    }
}

#[test]
fn sharded_tables_merge_to_the_unsharded_one_and_the_centre_relaxes_the_orbit() {
    let f = fixture();
    let r = robot();
    // One coordinate (a joint rate), two offsets a side. (Tables on some other subsets of
    // the coordinates make grid + LQR unstable — docs/feedback.md; its certificate says so.)
    let spec = GridSpec {
        dims: vec![3],
        points: 2,
        ..GridSpec::for_robot(&r)
    };
    let whole = grid::build(&r, &f.design, &f.orbit, &spec, None, &|_| {}).unwrap();
    assert_eq!(whole.points.len(), 5);
    let shards: Vec<_> = (0..2)
        .map(|i| {
            let t = grid::build(&r, &f.design, &f.orbit, &spec, Some([i, 2]), &|_| {}).unwrap();
            (format!("shard {i}"), t)
        })
        .collect();
    // A shard alone misses points; the same shard twice repeats them.
    // Both are the feedback layer's input errors, and say what is wrong.
    let alone = grid::merge(vec![shards[0].clone()]).unwrap_err();
    assert!(
        matches!(&alone, biped_model::Error::Feedback(m) if m.contains("miss")),
        "{alone:?}"
    );
    let twice = vec![shards[0].clone(), shards[0].clone(), shards[1].clone()];
    let twice = grid::merge(twice).unwrap_err();
    assert!(
        matches!(&twice, biped_model::Error::Feedback(m) if m.contains("in both")),
        "{twice:?}"
    );
    let merged = grid::merge(shards).unwrap();
    for (a, b) in whole.points.iter().zip(&merged.points) {
        assert_eq!(a.index, b.index);
        assert_eq!(a.step.status, b.step.status);
        assert_eq!(a.step.cost, b.step.cost);
        assert_eq!(a.step.trajectory, b.step.trajectory);
    }
    // The step from the orbit's own start with the torques free at lift-off is a relaxation of
    // the periodic problem (whose optimum is feasible for it): it costs no more.
    let centre = whole.point(0).unwrap();
    assert!(centre.step.verified, "{}", centre.step.status);
    assert!(centre.step.cost.unwrap() <= f.orbit.cost * (1.0 + 1e-6));
    // At δz = 0 the grid law tracked by the LQR is the orbit again, and the loop's own small
    // offset from it (2e-3) does not grow: the interpolation is smooth at the centre.
    let k = lqr(f);
    let law = GridLaw::new(&whole, &f.clock, Some(&k)).unwrap();
    let walk = run(f, &law, f.orbit.section.clone(), 8);
    assert!(!walk.fell(), "{:?}", walk.outcome);
    for s in &walk.steps {
        assert!((s.cost / f.orbit.cost - 1.0).abs() < 2e-3, "{}", s.cost);
        assert!(f.orbit.deviation(&s.z_end) < 1e-2);
    }
    // The table survives its file format.
    let text = serde_json::to_string(&merged).unwrap();
    let back = grid::FeedbackTable::from_json(&text, "table").unwrap();
    assert_eq!(back.points.len(), 5);
}

#[test]
fn bad_feedback_arguments_are_located_errors() {
    let bin = env!("CARGO_BIN_EXE_biped");
    for (args, expect) in [
        (&["feedback", "build", "--shard", "3/2"][..], "shard index"),
        (
            &["feedback", "build", "--radius", "1,2"][..],
            "radius for each",
        ),
        (
            &["feedback", "simulate", "--perturb", "9"][..],
            "INDEX=VALUE",
        ),
        (
            &["feedback", "merge", "/nonexistent.json"][..],
            "/nonexistent.json",
        ),
    ] {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
    }
}

/// Offsets of the 7 section coordinates for a star of perturbed starts (twice the sizes at
/// which the plain LQR first failed: 0.004 rad, 0.02 rad, …, 0.2 rad/s, 4 mm).
const STAR: [f64; 7] = [0.004, 0.02, 0.02, 0.2, 0.1, 0.1, 0.004];

fn star_starts(f: &Fixture) -> Vec<Vec<f64>> {
    (0..7)
        .flat_map(|k| [1.0, -1.0].map(|s| (k, s)))
        .map(|(k, s)| {
            let mut z = f.orbit.section.clone();
            z[k] += s * STAR[k];
            z
        })
        .collect()
}

/// Runs `law` from each start on two threads: the steps walked from each.
fn walked_from(f: &Fixture, law: &dyn FeedbackLaw, starts: &[Vec<f64>]) -> Vec<usize> {
    let half = starts.len().div_ceil(2);
    std::thread::scope(|s| {
        let jobs: Vec<_> = starts
            .chunks(half)
            .map(|chunk| {
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|z| run(f, law, z.clone(), 10).steps.len())
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    })
}

#[test]
fn the_cone_projection_recovers_from_starts_where_the_lqr_alone_falls() {
    let f = fixture();
    let r = robot();
    let k = lqr(f);
    let cones = ContactProjection::for_design(&k, &r, &f.design, &f.orbit, &f.clock);
    let starts = star_starts(f);
    let projected = walked_from(f, &cones, &starts);
    assert!(
        projected.iter().all(|&n| n == 10),
        "LQR + cones: {projected:?}"
    );
    let plain = walked_from(f, &k, &starts);
    let fell = plain.iter().filter(|&&n| n < 10).count();
    assert!(fell >= 5, "the plain LQR walks from too many: {plain:?}");
}

#[test]
fn a_push_that_fells_the_lqr_is_recovered_with_its_torques_in_the_cones() {
    let f = fixture();
    let r = robot();
    let k = lqr(f);
    let cones = ContactProjection::for_design(&k, &r, &f.design, &f.orbit, &f.clock);
    let sim = SimOptions {
        steps: 8,
        start: f.orbit.section.clone(),
        push: Some(Push {
            step: 1,
            phase: 0.3,
            impulse: 1.0,
        }),
        tolerance: 1e-9,
        record: false,
    };
    let plain = simulate(&r, &f.plant, &f.orbit, &f.clock, &k, &sim);
    assert!(plain.fell(), "{:?}", plain.outcome);
    let projected = simulate(&r, &f.plant, &f.orbit, &f.clock, &cones, &sim);
    assert!(!projected.fell(), "{:?}", projected.outcome);
    // It walks back: the last lift-off within 1e-2 of the orbit (the 1 kHz loop's own fixed
    // point is 2e-3 from it), the last step's cost within 1 % of the orbit's.
    let last = projected.steps.last().unwrap();
    assert!(f.orbit.deviation(&last.z_end) < 1e-2);
    assert!(
        (last.cost / f.orbit.cost - 1.0).abs() < 0.01,
        "{}",
        last.cost
    );
    // The search brackets the first push it cannot recover: recovered below, fallen above.
    let search = PushSearch {
        sign: 1.0,
        step: 1.0,
        max: 6.0,
        resolution: 0.25,
    };
    let (lo, hi) = largest_push(&r, &f.plant, &f.orbit, &f.clock, &cones, &sim, &search);
    assert!(
        lo >= 2.0 && hi.is_finite() && hi - lo <= 0.25,
        "({lo}, {hi})"
    );
    let at = |p: f64| {
        let sim = SimOptions {
            push: Some(Push {
                impulse: p,
                ..sim.push.unwrap()
            }),
            ..sim.clone()
        };
        simulate(&r, &f.plant, &f.orbit, &f.clock, &cones, &sim).fell()
    };
    assert!(!at(lo) && at(hi));
}

#[test]
fn a_law_built_on_the_heavier_torso_copy_recovers() {
    // The 30 kg torso's design gait comes by continuation from its plain optimum (its naive
    // starts do not converge with the margins).
    let heavy = GeneratedBiped::new(biped::find_model("five_link_heavy_torso").unwrap()).unwrap();
    let plant = GaitOptions::default();
    let (design, orbit) = design_orbit(&heavy, &plant).unwrap();
    let clock = Clock::new(&orbit, 1000.0);
    let k = TvLqr::new(&heavy, &design, &orbit, &clock, LqrWeights::default()).unwrap();
    assert!(k.multipliers(true)[0].norm() < 0.1);
    let cones = ContactProjection::for_design(&k, &heavy, &design, &orbit, &clock);
    let plant = GaitOptions {
        friction: plant.friction,
        ..design.clone()
    };
    let mut start = orbit.section.clone();
    start[3] += 0.2;
    let sim = SimOptions {
        steps: 10,
        start,
        push: None,
        tolerance: 1e-9,
        record: false,
    };
    let open = OpenLoop {
        nominal: Sampled::new(&orbit.trajectory.phases, &clock),
    };
    let fell = simulate(&heavy, &plant, &orbit, &clock, &open, &sim);
    assert!(fell.fell());
    let walked = simulate(&heavy, &plant, &orbit, &clock, &cones, &sim);
    assert!(!walked.fell(), "{:?}", walked.outcome);
    let devs: Vec<f64> = walked
        .steps
        .iter()
        .map(|s| orbit.deviation(&s.z_end))
        .collect();
    assert!(devs[9] < 0.1 * 0.2, "deviations {devs:?}");
}

#[test]
fn the_design_margin_rejects_the_optimums_barely_loaded_rear_impulse() {
    // The defect: the minimum-energy gait lands with the rear foot's impulse on its cone at
    // Λ_y ≈ 0.5 N s, and a start 2 mm off the orbit asked the ground to pull. With the
    // margin the verification names the rear impulse; the design gait meets it.
    let r = robot();
    let mut o = GaitOptions::default();
    o.solver.print_level = 0;
    let plain = biped_model::solve::solve_gait(&r, &o).unwrap();
    assert!(plain.verified());
    let least = REAR_IMPULSE_SPEED * r.total_mass();
    assert!(plain.verification.rear_impulse[1] < least);
    let strict = GaitOptions {
        min_rear_impulse: least,
        ..o.clone()
    };
    let v = biped_model::verification::verify(
        &r,
        &strict,
        &plain.trajectory,
        &plain.actuated,
        biped_model::refinement::FINE_GRID,
    )
    .unwrap();
    assert!(!v.passed);
    assert!(
        v.failures.iter().any(|f| f.check == "rear impulse"),
        "{}",
        v.summary()
    );
    let f = fixture();
    let again = biped_model::verification::verify(
        &r,
        &f.design,
        &f.orbit.trajectory,
        &f.orbit.actuated,
        biped_model::refinement::FINE_GRID,
    )
    .unwrap();
    assert!(again.passed, "{}", again.summary());
    assert!(again.rear_impulse[1] >= least - 1e-6);
}

#[test]
fn simulate_exits_1_when_no_closed_loop_law_walks_and_writes_its_plots() {
    let bin = env!("CARGO_BIN_EXE_biped");
    let dir = std::env::temp_dir().join(format!("feedback-cli-{}", std::process::id()));
    // A 40 N s push (twice the body's forward momentum) fells every law.
    let out = std::process::Command::new(bin)
        .args([
            "feedback", "simulate", "--steps", "3", "--push", "40", "--plots",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{text}");
    assert!(text.contains("no closed-loop law walked 3 steps"), "{text}");
    // The deviation chart is written even so (no filmstrip: no law walked).
    assert!(dir.join("deviation.png").exists() && dir.join("deviation.svg").exists());
    assert!(!dir.join("filmstrip.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_lqr_walks_the_seven_link_biped_back_to_its_orbit() {
    // Nothing in the feedback layer names a joint: the section (11 coordinates: 5 angles, 5
    // rates, the feet's separation), the LQR and the simulation come from the model.
    let r = GeneratedBiped::new(biped::find_model("seven_link_biped").unwrap()).unwrap();
    let (design, orbit) = design_orbit(&r, &GaitOptions::default()).unwrap();
    assert_eq!(orbit.section.len(), 11);
    let clock = Clock::new(&orbit, 1000.0);
    let plant = GaitOptions {
        friction: GaitOptions::default().friction,
        ..design.clone()
    };
    let k = TvLqr::new(&r, &design, &orbit, &clock, LqrWeights::default()).unwrap();
    assert!(k.multipliers(true)[0].norm() < 0.05);
    let mut start = orbit.section.clone();
    start[3] += 0.02; // the front hip's angle at lift-off [rad]
    let sim = |law: &dyn FeedbackLaw| {
        let o = SimOptions {
            steps: 5,
            start: start.clone(),
            push: None,
            tolerance: 1e-9,
            record: false,
        };
        simulate(&r, &plant, &orbit, &clock, law, &o)
    };
    let open = sim(&OpenLoop {
        nominal: Sampled::new(&orbit.trajectory.phases, &clock),
    });
    assert!(open.fell(), "{:?}", open.outcome);
    let closed = sim(&k);
    assert!(!closed.fell(), "{:?}", closed.outcome);
    let last = closed.steps.last().unwrap();
    assert!(
        orbit.deviation(&last.z_end) < 0.5 * orbit.deviation(&start),
        "{} vs {}",
        orbit.deviation(&last.z_end),
        orbit.deviation(&start)
    );
}
