//! Hermite–Simpson collocation of the pendulum swing-up (|u| ≤ 1, 5 s) from a naive guess:
//! solve time and iterations for 20 → 320 segments, and the split between transcription
//! (callbacks: dynamics, Jacobians, finite-difference Hessian blocks) and linear algebra.
//! `cargo bench -p optimizer --bench collocation`.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use optimizer::collocation::{Guess, Transcription};
use optimizer::{solve, SolverOptions};
use std::time::Duration;

#[path = "../tests/common/swing_up.rs"]
mod swing_up;
use swing_up::swing_up;

fn naive() -> Guess {
    Guess::Linear {
        x0: vec![0.0; 2],
        xf: vec![std::f64::consts::PI, 0.0],
        u: vec![0.0],
    }
}

fn bench(c: &mut Criterion) {
    let opts = SolverOptions {
        print_level: 0,
        ..Default::default()
    };
    let mut group = c.benchmark_group("collocation_swing_up");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    println!(
        "{:>8} {:>6} {:>5} {:>10} {:>12} {:>10} {:>8} {:>8}",
        "segments", "n", "iter", "total ms", "per iter ms", "callbacks", "LA", "other"
    );
    for segments in [20, 40, 80, 160, 320] {
        let ocp = swing_up(segments, naive());
        let tr = Transcription::new(&ocp).unwrap();
        let r = solve(&tr, &opts);
        let t = &r.timings;
        let pct = |d: Duration| format!("{:.0} %", 100.0 * d.as_secs_f64() / t.total.as_secs_f64());
        println!(
            "{segments:>8} {:>6} {:>5} {:>10.2} {:>12.3} {:>10} {:>8} {:>8}   {:?} cost {:.6}",
            tr.num_variables(),
            r.iterations,
            1e3 * t.total.as_secs_f64(),
            1e3 * t.total.as_secs_f64() / r.iterations.max(1) as f64,
            pct(t.evaluation),
            pct(t.linear_algebra),
            pct(t.other()),
            r.status,
            r.objective
        );
        group.bench_with_input(BenchmarkId::from_parameter(segments), &segments, |b, &s| {
            b.iter(|| {
                let ocp = swing_up(s, naive());
                let tr = Transcription::new(&ocp).unwrap();
                solve(&tr, &opts)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
