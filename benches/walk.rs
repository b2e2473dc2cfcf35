//! The main job's solve: `biped walk` with the default options (four naive starts in parallel on
//! the coarse grid, then the refinement), timed by criterion; and, printed before it, the SQP's
//! time per iteration against the grid size (from each solve's own timings, same run).
//! `cargo bench --bench walk`; figures in docs/benchmarks.md.

use biped::robot_adapter::GeneratedBiped;
use biped_model::gait::{solve_gait, GaitOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::time::Duration;

fn options(ss: usize, ds: usize) -> GaitOptions {
    let mut o = GaitOptions {
        single_support_segments: ss,
        double_support_segments: ds,
        ..Default::default()
    };
    o.sqp.print_level = 0;
    o
}

fn bench(c: &mut Criterion) {
    let robot = GeneratedBiped::new(biped::find_model("five_link_biped").unwrap()).unwrap();
    println!("time per SQP iteration against the grid (last solve of each walk):");
    println!("  segments   variables-ish   iterations   solve [s]   per iteration [ms]");
    for (ss, ds) in [(10, 5), (20, 5), (20, 10)] {
        let sol = solve_gait(&robot, &options(ss, ds)).expect("walk");
        let r = &sol.result;
        let secs = r.timings.total.as_secs_f64();
        println!(
            "  {ss:>3} + {ds:<3}  {:>13}   {:>10}   {secs:>9.3}   {:>18.2}",
            r.x.len(),
            r.iterations,
            1e3 * secs / r.iterations.max(1) as f64
        );
    }
    let mut g = c.benchmark_group("walk");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(60))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("default_solve", |b| {
        b.iter(|| solve_gait(&robot, &options(20, 5)).expect("walk"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
