//! The closed-loop controller (issue 13, paper §4): the LQR's certificate against the open
//! loop's, simulated walking from perturbed starts, the off-orbit table's centre against the
//! orbit, and sharded tables merged against the unsharded build.

use biped::robot_adapter::GeneratedBiped;
use biped_model::feedback::grid::{self, GridSpec};
use biped_model::feedback::lqr::{LqrWeights, TvLqr};
use biped_model::feedback::simulation::{simulate, SimOptions, SimResult};
use biped_model::feedback::{design_orbit, poincare, Clock, FeedbackLaw, OpenLoop, Sampled};
use biped_model::off_orbit::Orbit;
use biped_model::GaitOptions;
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
fn at_zero_perturbation_the_lqr_reproduces_the_orbit_and_its_cost() {
    let f = fixture();
    let k = lqr(f);
    let r = run(f, &k, f.orbit.section.clone(), 5);
    assert!(!r.fell(), "{:?}", r.outcome);
    for s in &r.steps {
        assert!(
            (s.cost / f.orbit.cost - 1.0).abs() < 2e-3,
            "{} vs {}",
            s.cost,
            f.orbit.cost
        );
        assert!(f.orbit.deviation(&s.z_end) < 1e-2);
        assert!((s.step_length - f.design.step_length).abs() < 1e-3);
    }
}

#[test]
fn sharded_tables_merge_to_the_unsharded_one_and_the_centre_relaxes_the_orbit() {
    let f = fixture();
    let r = robot();
    let spec = GridSpec {
        dims: vec![3, 6],
        points: 1,
        ..GridSpec::default()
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
    assert!(grid::merge(vec![shards[0].clone()])
        .unwrap_err()
        .contains("miss"));
    let twice = vec![shards[0].clone(), shards[0].clone(), shards[1].clone()];
    assert!(grid::merge(twice).unwrap_err().contains("in both"));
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
