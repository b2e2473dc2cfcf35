//! Robots from URDF (issue 18): the Panda (7 dofs, fixed base), Solo-12 (18 dofs, floating
//! base, four feet) and the G1 humanoid (35 dofs, two feet), generated code against the runtime
//! recursive algorithms on the same model in the same run.
//! `cargo bench --features bench-models --bench urdf_robots`.

use biped::models::{g1_29dof_rev_1_0 as g1, panda, solo};
use criterion::{criterion_group, criterion_main, Criterion};
use dynamics_codegen::runtime as rt;
use dynamics_codegen::urdf::UrdfOptions;
use nalgebra::SVector;
use std::hint::black_box;

fn model(file: &str, o: &UrdfOptions) -> dynamics_codegen::Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models/urdf")
        .join(file);
    dynamics_codegen::Model::from_file_with(&path, o).unwrap()
}

fn bench(c: &mut Criterion) {
    let pm = model(
        "panda.urdf",
        &UrdfOptions {
            weld: vec!["panda_finger_joint1".into(), "panda_finger_joint2".into()],
            ..Default::default()
        },
    );
    let q = SVector::<f64, 7>::from_fn(|i, _| 0.3 * (i as f64 + 1.0).sin());
    let qd = SVector::<f64, 7>::from_fn(|i, _| 0.5 * (i as f64).cos());
    let tau = SVector::<f64, 7>::from_fn(|i, _| (0.7 * i as f64).sin());
    let mut g = c.benchmark_group("panda");
    g.bench_function("aba/generated", |b| {
        b.iter(|| panda::aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("aba/runtime", |b| {
        b.iter(|| rt::aba(&pm, black_box(q.as_slice()), qd.as_slice(), tau.as_slice()))
    });
    g.bench_function("mass_matrix/generated", |b| {
        b.iter(|| panda::mass_matrix(black_box(&q)))
    });
    g.bench_function("mass_matrix/runtime", |b| {
        b.iter(|| rt::mass_matrix(&pm, black_box(q.as_slice())))
    });
    g.bench_function("aba_derivatives/generated", |b| {
        b.iter(|| panda::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("aba_derivatives/runtime", |b| {
        b.iter(|| rt::aba_derivatives(&pm, black_box(q.as_slice()), qd.as_slice(), tau.as_slice()))
    });
    g.finish();

    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let sm = model(
        "solo12.urdf",
        &UrdfOptions {
            floating: true,
            contacts: feet
                .map(dynamics_codegen::urdf::UrdfContact::at_origin)
                .to_vec(),
            ..Default::default()
        },
    );
    let mut q = SVector::<f64, 18>::from_fn(|i, _| 0.1 * (i as f64 * 0.7).sin());
    q[2] = 0.25;
    let qd = SVector::<f64, 18>::from_fn(|i, _| 0.3 * (i as f64 * 1.3).cos());
    let tau = SVector::<f64, 18>::from_fn(|i, _| if i < 6 { 0.0 } else { (i as f64).cos() });
    let all = [true; 4];
    let mut g = c.benchmark_group("solo12");
    g.bench_function("aba/generated", |b| {
        b.iter(|| solo::aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("aba/runtime", |b| {
        b.iter(|| rt::aba(&sm, black_box(q.as_slice()), qd.as_slice(), tau.as_slice()))
    });
    g.bench_function("contact_dynamics_4_feet/generated", |b| {
        b.iter(|| solo::constrained_dynamics(black_box(&q), black_box(&qd), black_box(&tau), &all))
    });
    g.bench_function("contact_dynamics_4_feet/runtime", |b| {
        b.iter(|| {
            rt::constrained_dynamics(
                &sm,
                black_box(q.as_slice()),
                qd.as_slice(),
                tau.as_slice(),
                &all,
            )
        })
    });
    g.bench_function("impulse_4_feet/generated", |b| {
        b.iter(|| solo::impulse(black_box(&q), black_box(&qd), &all))
    });
    g.bench_function("impulse_4_feet/runtime", |b| {
        b.iter(|| rt::impulse(&sm, black_box(q.as_slice()), qd.as_slice(), &all))
    });
    g.bench_function("aba_derivatives/generated", |b| {
        b.iter(|| solo::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("contact_dynamics_4_feet_derivatives/generated", |b| {
        b.iter(|| {
            solo::constrained_dynamics_derivatives(
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
                &all,
            )
        })
    });
    g.bench_function("impulse_4_feet_derivatives/generated", |b| {
        b.iter(|| solo::impulse_derivatives(black_box(&q), black_box(&qd), &all))
    });
    g.finish();

    let overlay =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/urdf/g1_29dof.overlay.yaml");
    let gm = model(
        "g1_29dof.urdf",
        &UrdfOptions::from_overlay_file(overlay).unwrap(),
    );
    let mut q = SVector::<f64, 35>::from_fn(|i, _| 0.1 * (i as f64 * 0.7).sin());
    q[2] = 0.75;
    let qd = SVector::<f64, 35>::from_fn(|i, _| 0.3 * (i as f64 * 1.3).cos());
    let tau = SVector::<f64, 35>::from_fn(|i, _| if i < 6 { 0.0 } else { (i as f64).cos() });
    let both = [true; 2];
    let mut g = c.benchmark_group("g1");
    g.bench_function("aba/generated", |b| {
        b.iter(|| g1::aba(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("aba/runtime", |b| {
        b.iter(|| rt::aba(&gm, black_box(q.as_slice()), qd.as_slice(), tau.as_slice()))
    });
    g.bench_function("mass_matrix/generated", |b| {
        b.iter(|| g1::mass_matrix(black_box(&q)))
    });
    g.bench_function("mass_matrix/runtime", |b| {
        b.iter(|| rt::mass_matrix(&gm, black_box(q.as_slice())))
    });
    g.bench_function("contact_dynamics_2_feet/generated", |b| {
        b.iter(|| g1::constrained_dynamics(black_box(&q), black_box(&qd), black_box(&tau), &both))
    });
    g.bench_function("contact_dynamics_2_feet/runtime", |b| {
        b.iter(|| {
            rt::constrained_dynamics(
                &gm,
                black_box(q.as_slice()),
                qd.as_slice(),
                tau.as_slice(),
                &both,
            )
        })
    });
    g.bench_function("aba_derivatives/generated", |b| {
        b.iter(|| g1::aba_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("rnea_derivatives/generated", |b| {
        b.iter(|| g1::rnea_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.bench_function("mass_matrix_inverse/generated", |b| {
        b.iter(|| g1::mass_matrix_inverse(black_box(&q)))
    });
    let mi = g1::mass_matrix_inverse(&q);
    g.bench_function("minv_times_35x35", |b| {
        b.iter(|| black_box(&mi) * black_box(&mi))
    });
    g.bench_function("contact_dynamics_2_feet_derivatives/generated", |b| {
        b.iter(|| {
            g1::constrained_dynamics_derivatives(
                black_box(&q),
                black_box(&qd),
                black_box(&tau),
                &both,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
