//! Physics of the recursive algorithms (runtime implementation) on random tree models and on the
//! five-link biped: properties that hold whatever the model, so they catch what a single example
//! would not.

use dynamics_codegen::runtime as rt;
use dynamics_codegen::testing::{random_model_yaml, Rng};
use dynamics_codegen::Model;
use nalgebra::{DMatrix, DVector};

fn biped() -> Model {
    Model::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../models/five_link_biped.yaml"
    )))
    .unwrap()
}

/// At least `n` accepted random models (planar and spatial, 1–9 links).
fn random_models(n: usize) -> Vec<Model> {
    let mut out = Vec::new();
    let mut seed = 1;
    while out.len() < n {
        let planar = seed % 2 == 0;
        let links = 1 + (seed as usize * 7) % 9;
        let y = random_model_yaml(seed, links, planar);
        if let Ok(m) = Model::from_yaml(&y, &format!("random_{seed}.yaml")) {
            out.push(m);
        }
        seed += 1;
    }
    out
}

fn models() -> Vec<Model> {
    let mut m = random_models(24);
    m.push(biped());
    m
}

fn state(r: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (
        r.vec(n, -2.0, 2.0),
        r.vec(n, -2.0, 2.0),
        r.vec(n, -5.0, 5.0),
    )
}

fn rel(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / (1.0 + b.amax())
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_gives_kinetic_energy() {
    let mut r = Rng::new(11);
    for m in models() {
        for _ in 0..10 {
            let (q, qd, _) = state(&mut r, m.nq);
            let mm = rt::mass_matrix(&m, &q);
            assert!(
                (&mm - mm.transpose()).amax() <= 1e-12 * mm.amax(),
                "{}: M not symmetric",
                m.name
            );
            let eig = mm.clone().symmetric_eigen().eigenvalues;
            assert!(
                eig.min() > 0.0,
                "{}: M not positive definite, eigenvalues {eig}",
                m.name
            );
            let qdv = DVector::from_vec(qd.clone());
            let t = 0.5 * qdv.dot(&(&mm * &qdv));
            let ke = rt::kinetic_energy(&m, &q, &qd);
            assert!(
                (t - ke).abs() <= 1e-11 * (1.0 + ke.abs()),
                "{}: ½q̇ᵀMq̇ = {t}, Σ½vᵀIv = {ke}",
                m.name
            );
        }
    }
}

#[test]
fn aba_equals_minv_tau_minus_h_and_rnea_inverts_it() {
    let mut r = Rng::new(12);
    for m in models() {
        for _ in 0..10 {
            let (q, qd, tau) = state(&mut r, m.nq);
            let mm = rt::mass_matrix(&m, &q);
            let h = rt::bias(&m, &q, &qd);
            let want = mm
                .clone()
                .lu()
                .solve(&(DVector::from_vec(tau.clone()) - &h))
                .unwrap();
            let qdd = rt::aba(&m, &q, &qd, &tau);
            assert!(
                rel(&qdd, &want) < 1e-9 * mm.clone().try_inverse().unwrap().amax().max(1.0),
                "{}: ABA {qdd} vs M⁻¹(τ−h) {want}",
                m.name
            );
            let back = rt::rnea(&m, &q, &qd, qdd.as_slice());
            assert!(
                rel(&back, &DVector::from_vec(tau.clone())) < 1e-9,
                "{}: RNEA(ABA(τ)) = {back} ≠ τ",
                m.name
            );
        }
    }
}

/// ABA's articulated inertias are the leaves-first factorisation of M: with D_k = S_kᵀ U_k and
/// L_kj = D_k⁻¹ U_kᵀ ^kX_j S_j, M = (1 + L)ᵀ D (1 + L); and the substitutions the generated code
/// runs on that factor give the recursion's q̈ and M⁻¹ τ (branching trees included).
#[test]
fn aba_factorises_the_mass_matrix_and_its_substitutions_solve_like_the_recursion() {
    use dynamics_codegen::algorithms::{aba, kinematics};
    let mut r = Rng::new(31);
    let mut branched = 0;
    for m in models() {
        branched += usize::from((1..m.links.len()).any(|i| m.links[i].parent != Some(i - 1)));
        let dof = |link: usize| m.links[link].joint.index.unwrap();
        for _ in 0..5 {
            let (q, qd, tau) = state(&mut r, m.nq);
            let fr = kinematics::frames(&m, &q);
            let art = aba::articulated(&m, &fr);
            let cp = aba::coupling(&m, &fr, &art);
            let n = m.nq;
            let mut unit_l = DMatrix::<f64>::identity(n, n);
            let mut d = DMatrix::<f64>::zeros(n, n);
            for (k, row) in cp.l.iter().enumerate() {
                d[(dof(k), dof(k))] = 1.0 / art.d_inv[k];
                for &(j, lkj) in row {
                    unit_l[(dof(k), dof(j))] = lkj;
                }
            }
            let mm = rt::mass_matrix(&m, &q);
            let rebuilt = unit_l.transpose() * d * &unit_l;
            assert!(
                (&rebuilt - &mm).amax() < 1e-10 * (1.0 + mm.amax()),
                "{}: (1 + L)ᵀ D (1 + L) = {rebuilt} ≠ M = {mm}",
                m.name
            );
            let recursive = aba::aba(&m, &fr, &art, &qd, &tau);
            let minv = aba::minv_times(&m, &fr, &art, &tau, "");
            let coupled = aba::articulated(&m, &fr);
            let coupled = aba::Articulated {
                coupling: Some(aba::coupling(&m, &fr, &coupled)),
                ..coupled
            };
            let scale = mm.clone().try_inverse().unwrap().amax().max(1.0);
            for (want, got) in [
                (recursive, aba::aba(&m, &fr, &coupled, &qd, &tau)),
                (minv, aba::minv_times(&m, &fr, &coupled, &tau, "")),
            ] {
                let (want, got) = (DVector::from_vec(want), DVector::from_vec(got));
                assert!(
                    rel(&got, &want) < 1e-10 * scale,
                    "{}: substitutions {got} ≠ recursion {want}",
                    m.name
                );
            }
        }
    }
    assert!(
        branched >= 5,
        "only {branched} branching trees among the models"
    );
}

fn energy(m: &Model, q: &[f64], qd: &[f64]) -> f64 {
    rt::kinetic_energy(m, q, qd) + rt::potential_energy(m, q)
}

fn rk4_step(m: &Model, x: &[f64], tau: &dyn Fn(f64) -> Vec<f64>, t: f64, h: f64) -> Vec<f64> {
    let n = m.nq;
    let f = |t: f64, x: &[f64]| -> Vec<f64> {
        let qdd = rt::aba(m, &x[..n], &x[n..], &tau(t));
        x[n..].iter().copied().chain(qdd.iter().copied()).collect()
    };
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + s * b).collect()
    };
    let k1 = f(t, x);
    let k2 = f(t + h / 2.0, &add(x, &k1, h / 2.0));
    let k3 = f(t + h / 2.0, &add(x, &k2, h / 2.0));
    let k4 = f(t + h, &add(x, &k3, h));
    (0..2 * n)
        .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

#[test]
fn energy_is_conserved_without_torques_and_power_balances_with_them() {
    let mut r = Rng::new(13);
    for m in models().into_iter().step_by(3) {
        let n = m.nq;
        let (q, qd, _) = state(&mut r, n);
        let qd: Vec<f64> = qd.iter().map(|x| x * 0.5).collect();
        // τ = 0: E constant
        let mut x: Vec<f64> = q.iter().chain(&qd).copied().collect();
        let e0 = energy(&m, &x[..n], &x[n..]);
        let h = 1e-3;
        let zero = |_t: f64| vec![0.0; n];
        for k in 0..300 {
            x = rk4_step(&m, &x, &zero, k as f64 * h, h);
        }
        let e1 = energy(&m, &x[..n], &x[n..]);
        let scale = 1.0 + e0.abs() + rt::kinetic_energy(&m, &x[..n], &x[n..]);
        assert!(
            (e1 - e0).abs() < 1e-7 * scale,
            "{}: energy drift {} over 0.3 s",
            m.name,
            e1 - e0
        );
        // τ(t) smooth: E(T) − E(0) = ∫ q̇ᵀτ dt (Simpson on the RK4 grid)
        let amp = r.vec(n, -3.0, 3.0);
        let tau = move |t: f64| -> Vec<f64> {
            amp.iter()
                .enumerate()
                .map(|(i, a)| a * (3.0 * t + i as f64).cos())
                .collect()
        };
        let mut x: Vec<f64> = q.iter().chain(&qd).copied().collect();
        let e0 = energy(&m, &x[..n], &x[n..]);
        let power =
            |t: f64, x: &[f64]| -> f64 { x[n..].iter().zip(tau(t)).map(|(v, f)| v * f).sum() };
        let steps = 200;
        let mut work = 0.0;
        let mut p_prev = power(0.0, &x);
        for k in 0..steps {
            let t = k as f64 * h;
            let mid = rk4_step(&m, &x, &tau, t, h / 2.0);
            let next = rk4_step(&m, &mid, &tau, t + h / 2.0, h / 2.0);
            let (pm, pn) = (power(t + h / 2.0, &mid), power(t + h, &next));
            work += h / 6.0 * (p_prev + 4.0 * pm + pn);
            p_prev = pn;
            x = next;
        }
        let e1 = energy(&m, &x[..n], &x[n..]);
        assert!(
            (e1 - e0 - work).abs() < 1e-6 * (1.0 + work.abs() + e0.abs()),
            "{}: ΔE = {} but ∫q̇ᵀτ = {work}",
            m.name,
            e1 - e0
        );
    }
}

#[test]
fn contact_jacobian_and_drift_match_finite_differences() {
    let mut r = Rng::new(14);
    for m in models() {
        for c in 0..m.contacts.len() {
            let (q, qd, _) = state(&mut r, m.nq);
            let h = 1e-6;
            let at = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + s * b).collect() };
            let fd_vel = (rt::contact_position(&m, &at(h), c)
                - rt::contact_position(&m, &at(-h), c))
                / (2.0 * h);
            let j = rt::contact_jacobian(&m, &q, c);
            let jqd = &j * DVector::from_vec(qd.clone());
            assert!(
                rel(&jqd, &fd_vel) < 1e-7,
                "{} contact {c}: J q̇ {jqd} vs FD {fd_vel}",
                m.name
            );
            let v = rt::contact_velocity(&m, &q, &qd, c);
            assert!(rel(&v, &jqd) < 1e-12, "{}: contact velocity ≠ J q̇", m.name);
            // at q̈ = 0 the point accelerates by d/dt (J(q + t q̇) q̇) = J̇ q̇
            let vel_at =
                |s: f64| rt::contact_jacobian(&m, &at(s), c) * DVector::from_vec(qd.clone());
            let fd_acc = (vel_at(h) - vel_at(-h)) / (2.0 * h);
            let drift = rt::contact_drift(&m, &q, &qd, c);
            assert!(
                rel(&drift, &fd_acc) < 1e-6,
                "{} contact {c}: J̇q̇ {drift} vs FD {fd_acc}",
                m.name
            );
        }
    }
}

/// Random active sets of contacts that can move (a contact fixed to the world is degenerate).
fn active_sets(m: &Model, r: &mut Rng) -> Vec<Vec<bool>> {
    let nc = m.contacts.len();
    let mut sets = Vec::new();
    for _ in 0..3 {
        let mut a: Vec<bool> = (0..nc).map(|_| r.unit() < 0.5).collect();
        if nc > 0 && !a.iter().any(|x| *x) {
            a[r.below(nc)] = true;
        }
        sets.push(a);
    }
    sets
}

#[test]
fn contact_algorithm_holds_the_contacts() {
    let mut r = Rng::new(15);
    let mut solved = 0;
    for m in models() {
        if m.contacts.is_empty() {
            continue;
        }
        for active in active_sets(&m, &mut r) {
            let (q, qd, tau) = state(&mut r, m.nq);
            let Some((qdd, forces)) = rt::constrained_dynamics(&m, &q, &qd, &tau, &active) else {
                continue;
            };
            solved += 1;
            let mut k = 0;
            for (c, on) in active.iter().enumerate() {
                if !on {
                    continue;
                }
                let acc =
                    rt::contact_jacobian(&m, &q, c) * &qdd + rt::contact_drift(&m, &q, &qd, c);
                assert!(
                    acc.amax() < 1e-8 * (1.0 + qdd.amax()),
                    "{} contact {c}: J q̈ + J̇ q̇ = {acc}",
                    m.name
                );
                k += 1;
            }
            assert_eq!(forces.len(), k);
            // M q̈ + h = τ + Σ Jᵀ f
            let mut rhs = DVector::from_vec(tau.clone()) - rt::bias(&m, &q, &qd);
            for (i, c) in (0..m.contacts.len()).filter(|c| active[*c]).enumerate() {
                rhs += rt::contact_jacobian(&m, &q, c).transpose() * &forces[i];
            }
            let lhs = rt::mass_matrix(&m, &q) * &qdd;
            assert!(rel(&lhs, &rhs) < 1e-8, "{}: M q̈ + h ≠ τ + Jᵀf", m.name);
        }
    }
    assert!(solved >= 20, "only {solved} non-degenerate contact cases");
}

#[test]
fn impulse_zeroes_contact_velocity_never_adds_energy_and_is_idempotent() {
    let mut r = Rng::new(16);
    let mut solved = 0;
    for m in models() {
        if m.contacts.is_empty() {
            continue;
        }
        for active in active_sets(&m, &mut r) {
            let (q, qd, _) = state(&mut r, m.nq);
            let Some((qdp, _)) = rt::impulse(&m, &q, &qd, &active) else {
                continue;
            };
            solved += 1;
            for c in (0..m.contacts.len()).filter(|c| active[*c]) {
                let v = rt::contact_velocity(&m, &q, qdp.as_slice(), c);
                assert!(
                    v.amax() < 1e-9 * (1.0 + qdp.amax()),
                    "{} contact {c}: velocity after impact {v}",
                    m.name
                );
            }
            let (t0, t1) = (
                rt::kinetic_energy(&m, &q, &qd),
                rt::kinetic_energy(&m, &q, qdp.as_slice()),
            );
            assert!(
                t1 <= t0 * (1.0 + 1e-12) + 1e-12,
                "{}: impact added energy {t0} → {t1}",
                m.name
            );
            let (again, _) = rt::impulse(&m, &q, qdp.as_slice(), &active).unwrap();
            assert!(
                rel(&again, &qdp) < 1e-9,
                "{}: impulse map not idempotent",
                m.name
            );
        }
    }
    assert!(solved >= 20, "only {solved} non-degenerate impact cases");
}

#[test]
fn double_pendulum_matches_its_closed_form_mass_matrix() {
    let y = "name: dp\nplanar: true\ngravity: [0.0, -9.81]\nlinks:\n  - name: a\n    parent: world\n    joint: { name: j1, type: revolute }\n    mass: 2.0\n    shape: { rod: { length: 1.0 }, along: [1.0, 0.0] }\n  - name: b\n    parent: a\n    joint: { name: j2, type: revolute, origin: [1.0, 0.0] }\n    mass: 1.5\n    shape: { rod: { length: 0.8 }, along: [1.0, 0.0] }\n";
    let m = Model::from_yaml(y, "dp.yaml").unwrap();
    let (m1, l1, m2, l2) = (2.0, 1.0, 1.5, 0.8);
    let (i1, i2) = (m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0);
    for q2 in [-1.0f64, 0.0, 0.7, 2.5] {
        let mm = rt::mass_matrix(&m, &[0.3, q2]);
        let c2 = q2.cos();
        let m11 = i1 + i2 + m1 * l1 * l1 / 4.0 + m2 * (l1 * l1 + l2 * l2 / 4.0 + l1 * l2 * c2);
        let m12 = i2 + m2 * (l2 * l2 / 4.0 + l1 * l2 * c2 / 2.0);
        let m22 = i2 + m2 * l2 * l2 / 4.0;
        let want = DMatrix::from_row_slice(2, 2, &[m11, m12, m12, m22]);
        assert!((mm - want).amax() < 1e-13);
    }
}
