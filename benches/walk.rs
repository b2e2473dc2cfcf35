//! The main job's solve: `biped walk` with the default options (four naive starts in parallel on
//! the coarse grid, then the refinement), timed by criterion with the interior-point method (the
//! default) and, as the baseline in the same run, the SQP; printed before it, the time per
//! iteration of each against the grid size (from each solve's own timings, same run).
//! `cargo bench --bench walk`; figures in docs/benchmarks.md.

use biped::robot_adapter::GeneratedBiped;
use biped_model::solve::solve_gait;
use biped_model::GaitOptions;
use criterion::{criterion_group, criterion_main, Criterion};
use optimizer::{Algorithm, SolverOptions};
use std::time::Duration;

fn options(ss: usize, ds: usize, algorithm: Algorithm) -> GaitOptions {
    let mut o = GaitOptions {
        single_support_segments: ss,
        double_support_segments: ds,
        ..Default::default()
    };
    if algorithm == Algorithm::Sqp {
        o.solver = SolverOptions::default();
    }
    o.solver.print_level = 0;
    o
}

fn bench(c: &mut Criterion) {
    let robot = GeneratedBiped::new(biped::find_model("five_link_biped").unwrap()).unwrap();
    println!("time per iteration against the grid (last solve of each walk):");
    println!("  algorithm  segments  variables  iterations  factorisations  solve [s]  per iteration [ms]");
    for algorithm in [Algorithm::InteriorPoint, Algorithm::Sqp] {
        for (ss, ds) in [(10, 5), (20, 5), (20, 10), (40, 10)] {
            let sol = solve_gait(&robot, &options(ss, ds, algorithm)).expect("walk");
            let r = &sol.result;
            let secs = r.timings.total.as_secs_f64();
            println!(
                "  {:<9}  {ss:>3} + {ds:<3} {:>9}  {:>10}  {:>14}  {secs:>9.3}  {:>18.2}   {}",
                format!("{algorithm:?}"),
                r.x.len(),
                r.iterations,
                r.factorizations,
                1e3 * secs / r.iterations.max(1) as f64,
                r.status
            );
        }
    }
    let mut g = c.benchmark_group("walk");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("default_solve", |b| {
        b.iter(|| solve_gait(&robot, &options(20, 5, Algorithm::InteriorPoint)).expect("walk"))
    });
    g.bench_function("default_solve_sqp", |b| {
        b.iter(|| solve_gait(&robot, &options(20, 5, Algorithm::Sqp)).expect("walk"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
