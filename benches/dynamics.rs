//! Generated code vs the runtime recursive implementation on the five-link biped, same run:
//! M (CRBA), h (RNEA), q̈ (ABA), the contact algorithm and the impulse map.
//! `cargo bench --bench dynamics`; figures in docs/benchmarks.md.

use biped::models::five_link_biped as gen;
use criterion::{criterion_group, criterion_main, Criterion};
use dynamics_codegen::runtime as rt;
use nalgebra::SVector;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/five_link_biped.yaml");
    let model = dynamics_codegen::Model::from_file(std::path::Path::new(path)).unwrap();
    let q = SVector::<f64, 5>::from([-0.2, 0.3, -0.1, 0.4, -0.6]);
    let qd = SVector::<f64, 5>::from([0.8, -0.5, 0.3, 1.2, -0.7]);
    let tau = SVector::<f64, 5>::from([0.0, 5.0, -3.0, 8.0, -2.0]);
    let (qs, qds, taus) = (q.as_slice(), qd.as_slice(), tau.as_slice());
    let active = [false, true];
    let mut g = c.benchmark_group("five_link_biped");
    g.bench_function("mass_matrix/generated", |b| {
        b.iter(|| gen::mass_matrix(black_box(&q)))
    });
    g.bench_function("mass_matrix/runtime", |b| {
        b.iter(|| rt::mass_matrix(&model, black_box(qs)))
    });
    g.bench_function("bias/generated", |b| {
        b.iter(|| gen::bias(black_box(&q), black_box(&qd)))
    });
    g.bench_function("bias/runtime", |b| {
        b.iter(|| rt::bias(&model, black_box(qs), black_box(qds)))
    });
    g.bench_function("aba/generated", |b| {
        b.iter(|| gen::aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("aba/runtime", |b| {
        b.iter(|| rt::aba(&model, black_box(qs), black_box(qds), black_box(taus)))
    });
    // the dense alternative: M⁻¹(τ − h) by Cholesky on the generated M and h
    g.bench_function("minv_tau_minus_h/generated", |b| {
        b.iter(|| {
            gen::mass_matrix(black_box(&q))
                .cholesky()
                .unwrap()
                .solve(&(tau - gen::bias(black_box(&q), black_box(&qd))))
        })
    });
    g.bench_function("constrained_dynamics/generated", |b| {
        b.iter(|| {
            gen::constrained_dynamics(black_box(&q), black_box(&qd), black_box(&tau), &active)
        })
    });
    // the run-time masked Cholesky the per-active-set solve replaces (same run: the ratio)
    g.bench_function("constrained_dynamics/generated_any_set", |b| {
        b.iter(|| {
            gen::constrained_dynamics_any(black_box(&q), black_box(&qd), black_box(&tau), &active)
        })
    });
    g.bench_function("constrained_dynamics/runtime", |b| {
        b.iter(|| {
            rt::constrained_dynamics(
                &model,
                black_box(qs),
                black_box(qds),
                black_box(taus),
                &active,
            )
        })
    });
    g.bench_function("impulse/generated", |b| {
        b.iter(|| gen::impulse(black_box(&q), black_box(&qd), &active))
    });
    g.bench_function("impulse/generated_any_set", |b| {
        b.iter(|| gen::impulse_any(black_box(&q), black_box(&qd), &active))
    });
    g.bench_function("impulse/runtime", |b| {
        b.iter(|| rt::impulse(&model, black_box(qs), black_box(qds), &active))
    });
    // derivatives: value + exact Jacobians vs the value alone vs central differences (2N+1 calls)
    g.bench_function("aba_derivatives/generated", |b| {
        b.iter(|| gen::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("aba_derivatives/finite_differences", |b| {
        b.iter(|| fd_aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("aba_derivatives/runtime_dual", |b| {
        b.iter(|| rt::aba_derivatives(&model, black_box(qs), black_box(qds), black_box(taus)))
    });
    g.bench_function("constrained_dynamics_derivatives/generated", |b| {
        b.iter(|| {
            gen::constrained_dynamics_derivatives(
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
                &active,
            )
        })
    });
    g.bench_function("impulse_derivatives/generated", |b| {
        b.iter(|| gen::impulse_derivatives(black_box(&q), black_box(&qd), &active))
    });
    g.finish();
}

/// ∂q̈/∂(q, q̇, τ) by central differences of the generated ABA: 2·3N + 1 calls.
fn fd_aba(
    q: &SVector<f64, 5>,
    qd: &SVector<f64, 5>,
    tau: &SVector<f64, 5>,
) -> [nalgebra::SMatrix<f64, 5, 5>; 3] {
    let f0 = gen::aba(q, qd, tau);
    let mut out = [nalgebra::SMatrix::<f64, 5, 5>::zeros(); 3];
    let h = 1e-6;
    for k in 0..5 {
        let e = SVector::<f64, 5>::from_fn(|i, _| if i == k { h } else { 0.0 });
        out[0].set_column(
            k,
            &((gen::aba(&(q + e), qd, tau) - gen::aba(&(q - e), qd, tau)) / (2.0 * h)),
        );
        out[1].set_column(
            k,
            &((gen::aba(q, &(qd + e), tau) - gen::aba(q, &(qd - e), tau)) / (2.0 * h)),
        );
        out[2].set_column(
            k,
            &((gen::aba(q, qd, &(tau + e)) - gen::aba(q, qd, &(tau - e))) / (2.0 * h)),
        );
    }
    black_box(f0);
    out
}

criterion_group!(benches, bench);
criterion_main!(benches);
