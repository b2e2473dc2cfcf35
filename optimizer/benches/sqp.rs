//! SQP scaling on the banded pendulum swing-up transcription: time per solve at 10³, 10⁴ and
//! 10⁵ variables (criterion), with iterations, time per iteration and the linear-algebra share
//! printed from one solve of each size. `cargo bench -p optimizer --bench sqp`.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use optimizer::{solve, Nlp, SolverOptions};
use std::time::Duration;

#[path = "../tests/common/pendulum.rs"]
mod pendulum;
use pendulum::PendulumSwingUp;

fn bench(c: &mut Criterion) {
    let opts = SolverOptions {
        print_level: 0,
        ..Default::default()
    };
    let mut group = c.benchmark_group("sqp_pendulum");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    println!(
        "{:>8} {:>5} {:>10} {:>12} {:>8} {:>8} {:>6}",
        "n", "iter", "total s", "per iter ms", "LA %", "QP %", "eval %"
    );
    for n in [1_000, 10_000, 100_000] {
        let p = PendulumSwingUp::with_variables(n);
        let r = solve(&p, &opts);
        let t = &r.timings;
        let share = |d: Duration| 100.0 * d.as_secs_f64() / t.total.as_secs_f64();
        println!(
            "{:>8} {:>5} {:>10.3} {:>12.2} {:>8.1} {:>8.1} {:>6.1}   {:?}, cost {:.8}",
            p.num_variables(),
            r.iterations,
            t.total.as_secs_f64(),
            1e3 * t.total.as_secs_f64() / r.iterations.max(1) as f64,
            share(t.linear_algebra),
            share(t.qp),
            share(t.evaluation),
            r.status,
            r.objective
        );
        if n <= 10_000 {
            group.bench_with_input(
                BenchmarkId::from_parameter(p.num_variables()),
                &p,
                |b, p| b.iter(|| solve(p, &opts)),
            );
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
