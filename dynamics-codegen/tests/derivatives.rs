//! The runtime's dual-number derivatives against central finite differences (step chosen per
//! entry), on random tree models and the five-link biped. The generated derivatives are checked
//! against these to 1e-10 in the root crate's tests/generated_vs_runtime.rs.

use dynamics_codegen::runtime as rt;
use dynamics_codegen::testing::{random_model_yaml, Rng};
use dynamics_codegen::Model;
use nalgebra::{DMatrix, DVector};

fn models() -> Vec<Model> {
    let mut out = vec![Model::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/five_link_biped.yaml"
    )))
    .unwrap()];
    let mut seed = 500;
    while out.len() < 16 {
        if let Ok(m) = Model::from_yaml(
            &random_model_yaml(seed, 2 + seed as usize % 6, seed % 2 == 0),
            "r.yaml",
        ) {
            out.push(m);
        }
        seed += 1;
    }
    out
}

/// Central differences of `f` along each entry of `x` (step ∛ε · max(1, |x_k|)).
fn fd(x: &[f64], f: &dyn Fn(&[f64]) -> DVector<f64>) -> DMatrix<f64> {
    let cols: Vec<DVector<f64>> = (0..x.len())
        .map(|k| {
            let h = 6e-6 * x[k].abs().max(1.0);
            let (mut p, mut m) = (x.to_vec(), x.to_vec());
            p[k] += h;
            m[k] -= h;
            (f(&p) - f(&m)) / (2.0 * h)
        })
        .collect();
    DMatrix::from_fn(cols[0].len(), x.len(), |r, c| cols[c][r])
}

/// [a; b]: the Jacobians of (q̈ or q̇⁺) above those of the forces or impulses.
fn stacked(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows() + b.nrows(), a.ncols(), |r, c| {
        if r < a.nrows() {
            a[(r, c)]
        } else {
            b[(r - a.nrows(), c)]
        }
    })
}

fn close(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>) {
    let scale = want.amax().max(1.0);
    let err = (got - want).amax() / scale;
    assert!(
        err <= 1e-6,
        "{what}: relative error {err:e}\n got {got}\n fd {want}"
    );
}

#[test]
fn aba_derivatives_match_finite_differences() {
    let mut r = Rng::new(21);
    for m in models() {
        for _ in 0..5 {
            let (q, qd, tau) = (
                r.vec(m.nq, -1.5, 1.5),
                r.vec(m.nq, -1.5, 1.5),
                r.vec(m.nq, -5.0, 5.0),
            );
            let (qdd, d) = rt::aba_derivatives(&m, &q, &qd, &tau);
            assert!((qdd - rt::aba(&m, &q, &qd, &tau)).amax() == 0.0);
            close(
                &format!("{} ∂q̈/∂q", m.name),
                &d[0],
                &fd(&q, &|x| rt::aba(&m, x, &qd, &tau)),
            );
            close(
                &format!("{} ∂q̈/∂q̇", m.name),
                &d[1],
                &fd(&qd, &|x| rt::aba(&m, &q, x, &tau)),
            );
            close(
                &format!("{} ∂q̈/∂τ", m.name),
                &d[2],
                &fd(&tau, &|x| rt::aba(&m, &q, &qd, x)),
            );
            let minv = rt::mass_matrix(&m, &q).try_inverse().unwrap();
            assert!((&d[2] - &minv).amax() <= 1e-9 * minv.amax(), "∂q̈/∂τ ≠ M⁻¹");
        }
    }
}

#[test]
fn contact_and_impulse_derivatives_match_finite_differences() {
    let mut r = Rng::new(22);
    let mut checked = 0;
    for m in models().into_iter().filter(|m| !m.contacts.is_empty()) {
        for _ in 0..5 {
            let (q, qd, tau) = (
                r.vec(m.nq, -1.2, 1.2),
                r.vec(m.nq, -1.5, 1.5),
                r.vec(m.nq, -5.0, 5.0),
            );
            let mut active: Vec<bool> = (0..m.contacts.len()).map(|_| r.unit() < 0.5).collect();
            if m.name == "five_link_biped" {
                active = vec![false, true];
            }
            let stack = |x: Option<rt::ContactDerivatives>| {
                x.map(|(a, f, _, _)| {
                    DVector::from_iterator(a.len() + f.len(), a.iter().chain(f.iter()).copied())
                })
            };
            let Some((_, _, dx, df)) =
                rt::constrained_dynamics_derivatives(&m, &q, &qd, &tau, &active)
            else {
                continue;
            };
            // skip ill-conditioned active sets, where finite differences lose their digits
            let cond = |q: &[f64]| -> f64 {
                let omega = {
                    let j: Vec<DMatrix<f64>> = (0..m.contacts.len())
                        .filter(|c| active[*c])
                        .map(|c| rt::contact_jacobian(&m, q, c))
                        .collect();
                    if j.is_empty() {
                        return 1.0;
                    }
                    let d = m.contact_dim();
                    let jj = DMatrix::from_fn(j.len() * d, m.nq, |r, c| j[r / d][(r % d, c)]);
                    &jj * rt::mass_matrix(&m, q).try_inverse().unwrap() * jj.transpose()
                };
                let s = omega.singular_values();
                s.max() / s.min()
            };
            if cond(&q) > 1e4 {
                continue;
            }
            for (k, (name, x)) in [("q", &q), ("qd", &qd), ("tau", &tau)]
                .into_iter()
                .enumerate()
            {
                let f = |y: &[f64]| -> DVector<f64> {
                    let mut a = [q.clone(), qd.clone(), tau.clone()];
                    a[k] = y.to_vec();
                    stack(rt::constrained_dynamics_derivatives(
                        &m, &a[0], &a[1], &a[2], &active,
                    ))
                    .unwrap()
                };
                let want = fd(x, &f);
                let got = stacked(&dx[k], &df[k]);
                close(&format!("{} constrained ∂/∂{name}", m.name), &got, &want);
            }
            let (_, _, dx, df) = rt::impulse_derivatives(&m, &q, &qd, &active).unwrap();
            for (k, (name, x)) in [("q", &q), ("qd", &qd)].into_iter().enumerate() {
                let f = |y: &[f64]| -> DVector<f64> {
                    let mut a = [q.clone(), qd.clone()];
                    a[k] = y.to_vec();
                    stack(rt::impulse_derivatives(&m, &a[0], &a[1], &active)).unwrap()
                };
                let want = fd(x, &f);
                let got = stacked(&dx[k], &df[k]);
                close(&format!("{} impulse ∂/∂{name}", m.name), &got, &want);
            }
            checked += 1;
        }
    }
    assert!(
        checked >= 10,
        "only {checked} well-conditioned contact cases"
    );
}

#[test]
fn drift_derivatives_match_finite_differences() {
    let mut r = Rng::new(23);
    for m in models().into_iter().filter(|m| !m.contacts.is_empty()) {
        let (q, qd) = (r.vec(m.nq, -1.5, 1.5), r.vec(m.nq, -1.5, 1.5));
        let drift = |q: &[f64], qd: &[f64]| -> DVector<f64> {
            let parts: Vec<f64> = (0..m.contacts.len())
                .flat_map(|c| rt::contact_drift(&m, q, qd, c).as_slice().to_vec())
                .collect();
            DVector::from_vec(parts)
        };
        let d = rt::contact_drift_derivatives(&m, &q, &qd);
        close(
            &format!("{} ∂(J̇q̇)/∂q", m.name),
            &d[0],
            &fd(&q, &|x| drift(x, &qd)),
        );
        close(
            &format!("{} ∂(J̇q̇)/∂q̇", m.name),
            &d[1],
            &fd(&qd, &|x| drift(&q, x)),
        );
    }
}

/// `got` (rows) against the dual numbers' `want`, relative to max(1, its largest entry).
fn rows_match(what: &str, got: &[Vec<f64>], want: &DMatrix<f64>, tol: f64) {
    let scale = want.amax().max(1.0);
    for (i, row) in got.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            assert!(
                (v - want[(i, j)]).abs() < tol * scale,
                "{what} [{i}][{j}]: {v} vs dual {}",
                want[(i, j)]
            );
        }
    }
}

/// The world-frame analytical ∂RNEA (algorithms/rnea_derivatives.rs) against the runtime's dual
/// numbers, on the biped and the random trees (planar and spatial, prismatic and fixed joints).
#[test]
fn analytical_rnea_derivatives_match_dual_numbers() {
    use dynamics_codegen::algorithms::{kinematics, rnea_derivatives::rnea_derivatives};
    let mut r = Rng::new(77);
    for m in models() {
        for _ in 0..10 {
            let (q, qd, qdd) = (
                r.vec(m.nq, -2.0, 2.0),
                r.vec(m.nq, -2.0, 2.0),
                r.vec(m.nq, -5.0, 5.0),
            );
            let (dq, dqd) = rnea_derivatives(&m, &kinematics::frames(&m, &q), &qd, &qdd, true);
            let want = rt::rnea_derivatives(&m, &q, &qd, &qdd);
            for (name, got, want) in [("q", &dq, &want[0]), ("qd", &dqd, &want[1])] {
                rows_match(&format!("{}: dτ/d{name}", m.name), got, want, 1e-10);
            }
        }
    }
}

/// The one-pass −M⁻¹ ∂RNEA (algorithms/aba_derivatives.rs, what `DerivativeAlgorithm::Unrolled`
/// generates) run over f64 against the runtime's dual numbers of ABA, on the biped and the
/// random trees: the identity holds at every state, not only where the two algorithms agree
/// by construction, and its LDLᵀ of a branched tree's M (with fill) is exact too.
#[test]
fn one_pass_minv_rnea_derivatives_match_dual_numbers() {
    use dynamics_codegen::algorithms::{aba_derivatives::aba_derivatives, kinematics};
    let mut r = Rng::new(78);
    for m in models() {
        for _ in 0..10 {
            let (q, qd, tau) = (
                r.vec(m.nq, -2.0, 2.0),
                r.vec(m.nq, -2.0, 2.0),
                r.vec(m.nq, -5.0, 5.0),
            );
            let d = aba_derivatives(&m, &kinematics::frames(&m, &q), &qd, &tau);
            let (qdd, want) = rt::aba_derivatives(&m, &q, &qd, &tau);
            for i in 0..m.nq {
                assert!(
                    (d.qdd[i] - qdd[i]).abs() < 1e-10 * qdd.amax().max(1.0),
                    "{}: q̈",
                    m.name
                );
            }
            for (name, got, want) in [
                ("q", &d.dq, &want[0]),
                ("qd", &d.dqd, &want[1]),
                ("tau", &d.dtau, &want[2]),
            ] {
                rows_match(&format!("{}: dq̈/d{name}", m.name), got, want, 1e-9);
            }
        }
    }
}
