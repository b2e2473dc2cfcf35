//! ABA on serial chains of n = 2, 5, 10, 20, 50 links, generated vs runtime (linear growth), and
//! the generator's own time. `cargo bench --features bench-models --bench chains`.

use biped::models::{
    chain_10, chain_10_forward_mode, chain_10_rnea_minv, chain_10_unrolled, chain_2, chain_20,
    chain_20_forward_mode, chain_20_rnea_minv, chain_5, chain_50, chain_5_forward_mode,
    chain_5_rnea_minv, chain_5_unrolled, five_link_biped, five_link_biped_libm_trig,
};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use dynamics_codegen::runtime as rt;
use dynamics_codegen::testing::chain_model_yaml;
use nalgebra::SVector;
use std::hint::black_box;

macro_rules! chain {
    ($g:expr, $m:ident, $n:expr) => {{
        let q = SVector::<f64, $n>::from_fn(|i, _| 0.1 * (i as f64 + 1.0).sin());
        let qd = SVector::<f64, $n>::from_fn(|i, _| 0.3 * (i as f64).cos());
        let tau = SVector::<f64, $n>::from_fn(|i, _| (0.5 * i as f64).sin());
        let model =
            dynamics_codegen::Model::from_yaml(&chain_model_yaml($n), "chain.yaml").unwrap();
        $g.bench_with_input(BenchmarkId::new("generated", $n), &$n, |b, _| {
            b.iter(|| $m::aba(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        $g.bench_with_input(BenchmarkId::new("runtime", $n), &$n, |b, _| {
            b.iter(|| {
                rt::aba(
                    &model,
                    black_box(q.as_slice()),
                    black_box(qd.as_slice()),
                    black_box(tau.as_slice()),
                )
            })
        });
    }};
}

fn aba_chains(c: &mut Criterion) {
    let mut g = c.benchmark_group("aba_chain");
    chain!(g, chain_2, 2);
    chain!(g, chain_5, 5);
    chain!(g, chain_10, 10);
    chain!(g, chain_20, 20);
    chain!(g, chain_50, 50);
    g.finish();
}

macro_rules! chain_derivatives {
    ($g:expr, $m:ident, $n:expr) => {{
        let q = SVector::<f64, $n>::from_fn(|i, _| 0.1 * (i as f64 + 1.0).sin());
        let qd = SVector::<f64, $n>::from_fn(|i, _| 0.3 * (i as f64).cos());
        let tau = SVector::<f64, $n>::from_fn(|i, _| (0.5 * i as f64).sin());
        $g.bench_with_input(BenchmarkId::new("aba", $n), &$n, |b, _| {
            b.iter(|| $m::aba(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        $g.bench_with_input(BenchmarkId::new("aba_derivatives", $n), &$n, |b, _| {
            b.iter(|| $m::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        // central differences: 2·3N + 1 evaluations of the generated ABA
        $g.bench_with_input(BenchmarkId::new("finite_differences", $n), &$n, |b, _| {
            b.iter(|| {
                let mut acc = $m::aba(&q, &qd, &tau);
                let h = 1e-6;
                for k in 0..$n {
                    let e = SVector::<f64, $n>::from_fn(|i, _| if i == k { h } else { 0.0 });
                    acc += $m::aba(&(q + e), &qd, &tau) - $m::aba(&(q - e), &qd, &tau);
                    acc += $m::aba(&q, &(qd + e), &tau) - $m::aba(&q, &(qd - e), &tau);
                    acc += $m::aba(&q, &qd, &(tau + e)) - $m::aba(&q, &qd, &(tau - e));
                }
                black_box(acc)
            })
        });
    }};
}

/// The two derivative algorithms on the same chain, measured in one run.
macro_rules! algorithms {
    ($g:expr, $forward:ident, $rnea_minv:ident, $n:expr) => {{
        let q = SVector::<f64, $n>::from_fn(|i, _| 0.1 * (i as f64 + 1.0).sin());
        let qd = SVector::<f64, $n>::from_fn(|i, _| 0.3 * (i as f64).cos());
        let tau = SVector::<f64, $n>::from_fn(|i, _| (0.5 * i as f64).sin());
        let active = [true];
        $g.bench_with_input(BenchmarkId::new("aba/forward_mode", $n), &$n, |b, _| {
            b.iter(|| $forward::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        $g.bench_with_input(BenchmarkId::new("aba/rnea_minv", $n), &$n, |b, _| {
            b.iter(|| $rnea_minv::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        $g.bench_with_input(BenchmarkId::new("contact/forward_mode", $n), &$n, |b, _| {
            b.iter(|| {
                $forward::constrained_dynamics_derivatives(
                    black_box(&q),
                    black_box(&qd),
                    black_box(&tau),
                    &active,
                )
            })
        });
        $g.bench_with_input(BenchmarkId::new("contact/rnea_minv", $n), &$n, |b, _| {
            b.iter(|| {
                $rnea_minv::constrained_dynamics_derivatives(
                    black_box(&q),
                    black_box(&qd),
                    black_box(&tau),
                    &active,
                )
            })
        });
        $g.bench_with_input(BenchmarkId::new("impulse/forward_mode", $n), &$n, |b, _| {
            b.iter(|| $forward::impulse_derivatives(black_box(&q), black_box(&qd), &active))
        });
        $g.bench_with_input(BenchmarkId::new("impulse/rnea_minv", $n), &$n, |b, _| {
            b.iter(|| $rnea_minv::impulse_derivatives(black_box(&q), black_box(&qd), &active))
        });
    }};
}

/// The unrolled −M⁻¹ ∂RNEA's `aba_derivatives` (n ≤ 10: its solves grow as n³).
macro_rules! unrolled {
    ($g:expr, $m:ident, $n:expr) => {{
        let q = SVector::<f64, $n>::from_fn(|i, _| 0.1 * (i as f64 + 1.0).sin());
        let qd = SVector::<f64, $n>::from_fn(|i, _| 0.3 * (i as f64).cos());
        let tau = SVector::<f64, $n>::from_fn(|i, _| (0.5 * i as f64).sin());
        $g.bench_with_input(BenchmarkId::new("aba/unrolled", $n), &$n, |b, _| {
            b.iter(|| $m::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
        });
    }};
}

/// Forward-mode tangents of ABA against −M⁻¹ ∂RNEA (`DerivativeAlgorithm`), n = 5, 10, 20.
fn derivative_algorithms(c: &mut Criterion) {
    let mut g = c.benchmark_group("derivative_algorithm");
    algorithms!(g, chain_5_forward_mode, chain_5_rnea_minv, 5);
    algorithms!(g, chain_10_forward_mode, chain_10_rnea_minv, 10);
    algorithms!(g, chain_20_forward_mode, chain_20_rnea_minv, 20);
    unrolled!(g, chain_5_unrolled, 5);
    unrolled!(g, chain_10_unrolled, 10);
    g.finish();
}

/// The biped's functions with the batched sin/cos (`Trigonometry::Batched`, the default)
/// and with one libm call per joint, in one run.
fn trigonometry(c: &mut Criterion) {
    let mut g = c.benchmark_group("trigonometry");
    let q = SVector::<f64, 5>::new(0.1, -0.4, 0.3, 0.6, -0.2);
    let qd = SVector::<f64, 5>::new(0.5, -1.0, 0.8, 1.2, -0.3);
    let tau = SVector::<f64, 5>::new(0.0, 2.0, -1.0, 1.5, 0.5);
    macro_rules! both {
        ($f:ident, $($arg:expr),*) => {
            g.bench_function(concat!(stringify!($f), "/batched"), |b| {
                b.iter(|| five_link_biped::$f($(black_box($arg)),*))
            });
            g.bench_function(concat!(stringify!($f), "/libm"), |b| {
                b.iter(|| five_link_biped_libm_trig::$f($(black_box($arg)),*))
            });
        };
    }
    both!(mass_matrix, &q);
    both!(aba, &q, &qd, &tau);
    both!(aba_derivatives, &q, &qd, &tau);
    both!(impulse, &q, &qd, &[false, true]);
    g.finish();
}

fn derivatives(c: &mut Criterion) {
    let mut g = c.benchmark_group("aba_derivatives_chain");
    chain_derivatives!(g, chain_5, 5);
    chain_derivatives!(g, chain_10, 10);
    chain_derivatives!(g, chain_20, 20);
    g.finish();
}

fn generation(c: &mut Criterion) {
    let mut g = c.benchmark_group("generate_module");
    g.sample_size(10);
    for n in [5usize, 20, 50] {
        let y = chain_model_yaml(n);
        let model = dynamics_codegen::Model::from_yaml(&y, "chain.yaml").unwrap();
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| dynamics_codegen::generate_module(&model, "chain", &y).unwrap())
        });
    }
    g.finish();
}

/// Where the 20-link chain's `aba_derivatives` spends its time: its pieces on their own (the
/// generated function shares the kinematics among them).
fn derivative_parts(c: &mut Criterion) {
    let mut g = c.benchmark_group("aba_derivatives_parts_20");
    let q = SVector::<f64, 20>::from_fn(|i, _| 0.1 * (i as f64 + 1.0).sin());
    let qd = SVector::<f64, 20>::from_fn(|i, _| 0.3 * (i as f64).cos());
    let tau = SVector::<f64, 20>::from_fn(|i, _| (0.5 * i as f64).sin());
    let qdd = chain_20::aba(&q, &qd, &tau);
    let m = chain_20::mass_matrix(&q);
    let minv = chain_20::mass_matrix_inverse(&q);
    let (dq, dqd) = chain_20::rnea_derivatives(&q, &qd, &qdd);
    let r = nalgebra::SMatrix::<f64, 20, 40>::from_fn(|i, j| {
        if j < 20 {
            dq[(i, j)]
        } else {
            dqd[(i, j - 20)]
        }
    });
    g.bench_function("aba", |b| {
        b.iter(|| chain_20::aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("mass_matrix", |b| {
        b.iter(|| chain_20::mass_matrix(black_box(&q)))
    });
    g.bench_function("spd_inverse", |b| {
        b.iter(|| dynamics_model::cholesky::spd_inverse(black_box(&m)))
    });
    g.bench_function("rnea_derivatives", |b| {
        b.iter(|| chain_20::rnea_derivatives(black_box(&q), black_box(&qd), black_box(&qdd)))
    });
    g.bench_function("minv_times_rnea_derivatives", |b| {
        b.iter(|| dynamics_model::dense::scaled_product(-1.0, black_box(&minv), black_box(&r)))
    });
    g.bench_function("aba_derivatives", |b| {
        b.iter(|| chain_20::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.finish();
}

criterion_group!(
    benches,
    aba_chains,
    derivatives,
    derivative_algorithms,
    derivative_parts,
    trigonometry,
    generation
);
criterion_main!(benches);
