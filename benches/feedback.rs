//! The closed-loop controller (issue 13): the cost of one control tick of each law (the open
//! loop's table lookup is the baseline in the same run), simulated steps per second under the
//! LQR and the projected LQR, and the off-orbit grid's build time against its size and the
//! number of threads. `cargo bench --bench feedback`; figures in docs/benchmarks.md.

use biped::robot_adapter::GeneratedBiped;
use biped_model::feedback::contact_projection::ContactProjection;
use biped_model::feedback::grid::{self, GridSpec};
use biped_model::feedback::grid_law::GridLaw;
use biped_model::feedback::lqr::{LqrWeights, TvLqr};
use biped_model::feedback::simulation::{simulate, SimOptions};
use biped_model::feedback::{design_orbit, Clock, FeedbackLaw, LawContext, OpenLoop, Sampled};
use biped_model::GaitOptions;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let robot = GeneratedBiped::new(biped::find_model("five_link_biped").unwrap()).unwrap();
    let plant_options = GaitOptions::default();
    let (design, orbit) = design_orbit(&robot, &plant_options).expect("design orbit");
    let plant = GaitOptions {
        friction: plant_options.friction,
        ..design.clone()
    };
    let clock = Clock::new(&orbit, 1000.0);
    let lqr = TvLqr::new(&robot, &design, &orbit, &clock, LqrWeights::default()).unwrap();
    let cones = ContactProjection::for_design(&lqr, &robot, &design, &orbit, &clock);
    let open = OpenLoop {
        nominal: Sampled::new(&orbit.trajectory.phases, &clock),
    };
    let small = GridSpec {
        dims: vec![3],
        points: 1,
        ..GridSpec::for_robot(&robot)
    };
    let table = grid::build(&robot, &design, &orbit, &small, None, &|_| {}).unwrap();
    let grid_law = GridLaw::new(&table, &clock, None).unwrap();
    let grid_lqr = GridLaw::new(&table, &clock, Some(&lqr)).unwrap();

    // One tick's control at states off the orbit (so that the feedback terms are not zero),
    // ticks spread over single and double support.
    let mut z = orbit.section.clone();
    z[3] += 0.05;
    let cases: Vec<(usize, usize, Vec<f64>)> = (0..2)
        .flat_map(|phase| {
            (0..4).map(move |k| {
                let tick = k * clock.ticks[phase] / 4;
                (phase, tick)
            })
        })
        .map(|(phase, tick)| {
            let mut x = lqr.nominal.state(phase, tick).to_vec();
            x[5] += 0.02;
            x[2] -= 0.002;
            (phase, tick, x)
        })
        .collect();
    let mut g = c.benchmark_group("law_per_tick");
    g.warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    let laws: [(&str, &dyn FeedbackLaw); 5] = [
        ("open_loop", &open),
        ("lqr", &lqr),
        ("lqr_cones", &cones),
        ("grid", &grid_law),
        ("grid_lqr", &grid_lqr),
    ];
    for (name, law) in laws {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for (phase, tick, x) in &cases {
                    let ctx = LawContext {
                        phase: *phase,
                        tick: *tick,
                        z_step: &z,
                    };
                    acc += law.control(&ctx, black_box(x))[0];
                }
                acc
            })
        });
    }
    g.finish();

    // Steps per second: one step (lift-off to lift-off, 1000 ticks) from the orbit's start.
    let mut g = c.benchmark_group("simulated_step");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    for (name, law) in [("lqr", &lqr as &dyn FeedbackLaw), ("lqr_cones", &cones)] {
        let sim = SimOptions {
            steps: 1,
            start: orbit.section.clone(),
            push: None,
            tolerance: 1e-9,
            record: false,
        };
        g.bench_function(name, |b| {
            b.iter(|| simulate(&robot, &plant, &orbit, &clock, law, &sim))
        });
    }
    g.finish();

    // The grid: 3 and 5 points (one and two coordinates, one offset a side) on 1 and 2 threads.
    let mut g = c.benchmark_group("grid_build");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));
    for dims in [vec![3], vec![3, 6]] {
        let spec = GridSpec {
            dims,
            points: 1,
            ..GridSpec::for_robot(&robot)
        };
        let points = spec.offsets().len();
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            g.bench_with_input(
                BenchmarkId::new(format!("{points}_points"), format!("{threads}_threads")),
                &spec,
                |b, spec| {
                    b.iter(|| {
                        pool.install(|| {
                            grid::build(&robot, &design, &orbit, spec, None, &|_| {}).unwrap()
                        })
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
