//! Generated derivatives of the five-link biped: against central finite differences of the
//! generated values, and the impulse map's derivative at and near straight knees (the
//! configurations where the legs' Jacobians lose rank) stays finite and correct.

use biped::models::five_link_biped as g;
use nalgebra::{DMatrix, SVector};

type V = SVector<f64, 5>;

fn fd(x: &V, f: &dyn Fn(&V) -> Vec<f64>) -> DMatrix<f64> {
    let cols: Vec<Vec<f64>> = (0..5)
        .map(|k| {
            let h = 6e-6 * x[k].abs().max(1.0);
            let (mut p, mut m) = (*x, *x);
            p[k] += h;
            m[k] -= h;
            f(&p)
                .iter()
                .zip(f(&m))
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect()
        })
        .collect();
    DMatrix::from_fn(cols[0].len(), 5, |r, c| cols[c][r])
}

fn close(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64) {
    assert!(
        got.iter().all(|x| x.is_finite()),
        "{what}: non-finite entries {got}"
    );
    let err = (got - want).amax() / want.amax().max(1.0);
    assert!(
        err <= tol,
        "{what}: relative error {err:e}\n got {got}\n fd {want}"
    );
}

fn stack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows() + b.nrows(), a.ncols(), |r, c| {
        if r < a.nrows() {
            a[(r, c)]
        } else {
            b[(r - a.nrows(), c)]
        }
    })
}

fn impulse_values(q: &V, qd: &V) -> Vec<f64> {
    let d = g::impulse_derivatives(q, qd, &[false, true]).unwrap();
    d.qd_plus.iter().chain(d.impulses.iter()).copied().collect()
}

#[test]
fn aba_and_contact_derivatives_match_finite_differences() {
    let q = V::from([-0.25, 0.35, -0.1, 0.5, -0.7]);
    let qd = V::from([0.9, -0.4, 0.3, 1.1, -0.6]);
    let tau = V::from([0.0, 6.0, -4.0, 7.0, -2.0]);
    let d = g::aba_derivatives(&q, &qd, &tau);
    let dm = |m: &nalgebra::SMatrix<f64, 5, 5>| DMatrix::from_column_slice(5, 5, m.as_slice());
    close(
        "∂q̈/∂q",
        &dm(&d.dq),
        &fd(&q, &|x| g::aba(x, &qd, &tau).as_slice().to_vec()),
        1e-6,
    );
    close(
        "∂q̈/∂q̇",
        &dm(&d.dqd),
        &fd(&qd, &|x| g::aba(&q, x, &tau).as_slice().to_vec()),
        1e-6,
    );
    close(
        "∂q̈/∂τ",
        &dm(&d.dtau),
        &fd(&tau, &|x| g::aba(&q, &qd, x).as_slice().to_vec()),
        1e-6,
    );
    let c = g::constrained_dynamics_derivatives(&q, &qd, &tau, &[false, true]).unwrap();
    let vals = |q: &V, qd: &V, tau: &V| -> Vec<f64> {
        let (a, f) = g::constrained_dynamics(q, qd, tau, &[false, true]).unwrap();
        a.iter()
            .chain(f.iter().flat_map(|v| v.iter()))
            .copied()
            .collect()
    };
    let dmr = |m: &nalgebra::SMatrix<f64, 4, 5>| DMatrix::from_column_slice(4, 5, m.as_slice());
    close(
        "constrained ∂/∂q",
        &stack(&dm(&c.dqdd_dq), &dmr(&c.dforces_dq)),
        &fd(&q, &|x| vals(x, &qd, &tau)),
        1e-6,
    );
    close(
        "constrained ∂/∂q̇",
        &stack(&dm(&c.dqdd_dqd), &dmr(&c.dforces_dqd)),
        &fd(&qd, &|x| vals(&q, x, &tau)),
        1e-6,
    );
    close(
        "constrained ∂/∂τ",
        &stack(&dm(&c.dqdd_dtau), &dmr(&c.dforces_dtau)),
        &fd(&tau, &|x| vals(&q, &qd, x)),
        1e-6,
    );
    let (a, b) = g::contact_drift_derivatives(&q, &qd);
    let drift = |q: &V, qd: &V| -> Vec<f64> {
        g::contact_drifts(q, qd)
            .iter()
            .flat_map(|v| v.iter().copied().collect::<Vec<_>>())
            .collect()
    };
    close("∂(J̇q̇)/∂q", &dmr(&a), &fd(&q, &|x| drift(x, &qd)), 1e-6);
    close("∂(J̇q̇)/∂q̇", &dmr(&b), &fd(&qd, &|x| drift(&q, x)), 1e-6);
}

#[test]
fn impulse_derivatives_stay_finite_at_and_near_straight_knees() {
    let qd = V::from([0.8, -0.3, 0.2, 1.0, -0.9]);
    let dm = |m: &nalgebra::SMatrix<f64, 5, 5>| DMatrix::from_column_slice(5, 5, m.as_slice());
    let dmr = |m: &nalgebra::SMatrix<f64, 4, 5>| DMatrix::from_column_slice(4, 5, m.as_slice());
    for eps in [0.0, 1e-12, 1e-8, 1e-4] {
        // stance knee and swing knee straight (to within eps), a normal stride otherwise
        let q = V::from([-0.3, eps, 0.3, 0.6, -eps]);
        let d = g::impulse_derivatives(&q, &qd, &[false, true])
            .expect("the swing foot's impulse is regular");
        for m in [d.dqd_plus_dq, d.dqd_plus_dqd] {
            assert!(
                m.iter().all(|x| x.is_finite()),
                "non-finite ∂q̇⁺ at eps = {eps}"
            );
        }
        let got_q = stack(&dm(&d.dqd_plus_dq), &dmr(&d.dimpulses_dq));
        let got_qd = stack(&dm(&d.dqd_plus_dqd), &dmr(&d.dimpulses_dqd));
        close(
            &format!("impulse ∂/∂q at eps {eps}"),
            &got_q,
            &fd(&q, &|x| impulse_values(x, &qd)),
            1e-6,
        );
        close(
            &format!("impulse ∂/∂q̇ at eps {eps}"),
            &got_qd,
            &fd(&qd, &|x| impulse_values(&q, x)),
            1e-6,
        );
    }
}
