//! The numeric runtime implementation: the recursive algorithms run on `f64` directly over the
//! checked model, no code generation. It is the oracle the generated code is tested against and
//! the baseline the benchmarks compare with.

use crate::algorithms::{aba, contact, crba, energy, impulse, kinematics, rnea};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

fn dv(v: Vec<f64>) -> DVector<f64> {
    DVector::from_vec(v)
}

pub fn mass_matrix(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let fr = kinematics::frames(model, q);
    let m = crba::crba(model, &fr);
    DMatrix::from_fn(model.nq, model.nq, |i, j| m[i][j])
}

/// h(q, q̇) with M q̈ + h = τ.
pub fn bias(model: &Model, q: &[f64], qd: &[f64]) -> DVector<f64> {
    let fr = kinematics::frames(model, q);
    dv(rnea::rnea(model, &fr, qd, &vec![0.0; model.nq], true))
}

pub fn rnea(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
    let fr = kinematics::frames(model, q);
    dv(rnea::rnea(model, &fr, qd, qdd, true))
}

pub fn aba(model: &Model, q: &[f64], qd: &[f64], tau: &[f64]) -> DVector<f64> {
    let fr = kinematics::frames(model, q);
    let art = aba::articulated(model, &fr);
    dv(aba::aba(model, &fr, &art, qd, tau))
}

pub fn kinetic_energy(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let fr = kinematics::frames(model, q);
    energy::kinetic_energy(model, &fr, qd)
}

pub fn potential_energy(model: &Model, q: &[f64]) -> f64 {
    let fr = kinematics::frames(model, q);
    energy::potential_energy(model, &fr)
}

pub fn center_of_mass(model: &Model, q: &[f64]) -> DVector<f64> {
    let fr = kinematics::frames(model, q);
    let c = energy::center_of_mass(model, &fr);
    dv(c[..model.contact_dim()].to_vec())
}

/// Each link's placement: rotation link → world (DIM × DIM) and frame origin (DIM).
pub fn link_placements(model: &Model, q: &[f64]) -> Vec<(DMatrix<f64>, DVector<f64>)> {
    let d = model.contact_dim();
    kinematics::frames(model, q)
        .x0
        .iter()
        .map(|x| {
            (
                DMatrix::from_fn(d, d, |r, c| x.e[c][r]),
                dv(x.r[..d].to_vec()),
            )
        })
        .collect()
}

pub fn contact_position(model: &Model, q: &[f64], contact: usize) -> DVector<f64> {
    let fr = kinematics::frames(model, q);
    let p = kinematics::contact_position(&fr, &model.contacts[contact]);
    dv(p[..model.contact_dim()].to_vec())
}

pub fn contact_velocity(model: &Model, q: &[f64], qd: &[f64], contact: usize) -> DVector<f64> {
    let fr = kinematics::frames(model, q);
    let (v, _) = kinematics::velocities_accelerations(model, &fr, qd, None);
    let p = kinematics::contact_velocity(&fr, &v, &model.contacts[contact]);
    dv(p[..model.contact_dim()].to_vec())
}

pub fn contact_jacobian(model: &Model, q: &[f64], contact: usize) -> DMatrix<f64> {
    let fr = kinematics::frames(model, q);
    let cols = kinematics::contact_jacobian(model, &fr, &model.contacts[contact]);
    DMatrix::from_fn(model.contact_dim(), model.nq, |r, c| cols[c][r])
}

/// J̇ q̇ of one contact point.
pub fn contact_drift(model: &Model, q: &[f64], qd: &[f64], contact: usize) -> DVector<f64> {
    let fr = kinematics::frames(model, q);
    let d = contact::drift(model, &fr, qd);
    let dim = model.contact_dim();
    dv(d[contact * dim..(contact + 1) * dim].to_vec())
}

/// Forces of the active contacts (in the order of `model.contacts`), one vector each.
fn split_forces(model: &Model, lambda: &[f64], active: &[bool]) -> Vec<DVector<f64>> {
    let dim = model.contact_dim();
    (0..model.contacts.len())
        .filter(|&c| active[c])
        .map(|c| dv(lambda[c * dim..(c + 1) * dim].to_vec()))
        .collect()
}

fn apply(base: &[f64], minv_jt: &[Vec<f64>], lambda: &[f64]) -> DVector<f64> {
    let mut out = dv(base.to_vec());
    for (col, l) in minv_jt.iter().zip(lambda) {
        for (o, x) in out.iter_mut().zip(col) {
            *o += x * l;
        }
    }
    out
}

/// The contact algorithm: q̈ and the active contacts' forces (acting on the robot). `None` when
/// the active contacts are degenerate.
pub fn constrained_dynamics(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    active: &[bool],
) -> Option<(DVector<f64>, Vec<DVector<f64>>)> {
    let fr = kinematics::frames(model, q);
    let art = aba::articulated(model, &fr);
    let t = contact::contact_terms(model, &fr, &art, qd, tau);
    let rows = contact::active_rows(model, active);
    let lambda = contact::solve_active(&t.op.omega, &t.rhs, &rows)?;
    Some((
        apply(&t.qdd_free, &t.op.minv_jt, &lambda),
        split_forces(model, &lambda, active),
    ))
}

/// The impulse map: q̇⁺ and the impulses of the active contacts.
pub fn impulse(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    active: &[bool],
) -> Option<(DVector<f64>, Vec<DVector<f64>>)> {
    let fr = kinematics::frames(model, q);
    let art = aba::articulated(model, &fr);
    let t = impulse::impulse_terms(model, &fr, &art, qd);
    let rows = contact::active_rows(model, active);
    let lambda = contact::solve_active(&t.op.omega, &t.rhs, &rows)?;
    Some((
        apply(qd, &t.op.minv_jt, &lambda),
        split_forces(model, &lambda, active),
    ))
}

// ---- derivatives, by forward-mode dual numbers (one tangent per evaluation) ----

use crate::dual::{seed, Dual};

/// A function of (q, q̇, τ) in dual numbers.
type DualFn<'a> = dyn Fn(&[Dual], &[Dual], &[Dual]) -> Vec<Dual> + 'a;

/// Runs `f` once per input entry of the groups selected by `wrt` (0 = q, 1 = q̇, 2 = τ) with that
/// entry's tangent seeded, and returns the tangents of its outputs as one matrix per group
/// (rows = outputs, columns = entries).
fn jacobians(n: usize, inputs: [&[f64]; 3], groups: &[usize], f: &DualFn) -> Vec<DMatrix<f64>> {
    groups
        .iter()
        .map(|&g| {
            let cols: Vec<Vec<f64>> = (0..n)
                .map(|k| {
                    let x: Vec<Vec<Dual>> = (0..3)
                        .map(|i| seed(inputs[i], if i == g { Some(k) } else { None }))
                        .collect();
                    f(&x[0], &x[1], &x[2]).iter().map(|d| d.d).collect()
                })
                .collect();
            DMatrix::from_fn(cols[0].len(), n, |r, c| cols[c][r])
        })
        .collect()
}

/// q̈ and ∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ.
pub fn aba_derivatives(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> (DVector<f64>, Vec<DMatrix<f64>>) {
    let f = |q: &[Dual], qd: &[Dual], tau: &[Dual]| {
        let fr = kinematics::frames(model, q);
        let art = aba::articulated(model, &fr);
        aba::aba(model, &fr, &art, qd, tau)
    };
    (
        aba(model, q, qd, tau),
        jacobians(model.nq, [q, qd, tau], &[0, 1, 2], &f),
    )
}

/// ∂τ/∂q and ∂τ/∂q̇ of τ = RNEA(q, q̇, q̈) at fixed q̈ (the third argument).
pub fn rnea_derivatives(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<DMatrix<f64>> {
    let f = |q: &[Dual], qd: &[Dual], qdd: &[Dual]| {
        rnea::rnea(model, &kinematics::frames(model, q), qd, qdd, true)
    };
    jacobians(model.nq, [q, qd, qdd], &[0, 1], &f)
}

/// ∂(J̇ q̇)/∂q and ∂(J̇ q̇)/∂q̇ of all contact rows.
pub fn contact_drift_derivatives(model: &Model, q: &[f64], qd: &[f64]) -> Vec<DMatrix<f64>> {
    let f = |q: &[Dual], qd: &[Dual], _tau: &[Dual]| {
        contact::drift(model, &kinematics::frames(model, q), qd)
    };
    jacobians(model.nq, [q, qd, qd], &[0, 1], &f)
}

/// The contact algorithm's q̈ and stacked forces (zero rows for inactive contacts) with their
/// derivatives with respect to q, q̇, τ: `(qdd, forces, [dqdd..], [dforces..])`, as the
/// generated modules report them through `dynamics_model::DynamicsModel`.
pub use dynamics_model::ContactDerivatives;

/// `base + Σ_r (M⁻¹Jᵀ)_r λ_r` followed by λ: the outputs whose tangents the contact and impulse
/// derivatives report.
fn with_lambda(mut base: Vec<Dual>, minv_jt: &[Vec<Dual>], lambda: Vec<Dual>) -> Vec<Dual> {
    for (col, l) in minv_jt.iter().zip(&lambda) {
        for (o, x) in base.iter_mut().zip(col) {
            *o = *o + *x * *l;
        }
    }
    base.extend(lambda);
    base
}

/// Splits the value and Jacobians of [`with_lambda`]'s outputs into (x, λ) parts.
fn split_derivatives(n: usize, value: Vec<Dual>, jac: Vec<DMatrix<f64>>) -> ContactDerivatives {
    let value: Vec<f64> = value.iter().map(|d| d.v).collect();
    let nr = value.len() - n;
    (
        DVector::from_column_slice(&value[..n]),
        DVector::from_column_slice(&value[n..]),
        jac.iter().map(|j| j.rows(0, n).into_owned()).collect(),
        jac.iter().map(|j| j.rows(n, nr).into_owned()).collect(),
    )
}

pub fn constrained_dynamics_derivatives(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    active: &[bool],
) -> Option<ContactDerivatives> {
    constrained_dynamics(model, q, qd, tau, active)?;
    let rows = contact::active_rows(model, active);
    let f = |q: &[Dual], qd: &[Dual], tau: &[Dual]| {
        let fr = kinematics::frames(model, q);
        let art = aba::articulated(model, &fr);
        let t = contact::contact_terms(model, &fr, &art, qd, tau);
        let lambda = contact::solve_active_generic(&t.op.omega, &t.rhs, &rows);
        with_lambda(t.qdd_free, &t.op.minv_jt, lambda)
    };
    let value = f(&seed(q, None), &seed(qd, None), &seed(tau, None));
    Some(split_derivatives(
        model.nq,
        value,
        jacobians(model.nq, [q, qd, tau], &[0, 1, 2], &f),
    ))
}

/// The impulse map's q̇⁺ and stacked impulses with their derivatives with respect to q, q̇⁻.
pub fn impulse_derivatives(
    model: &Model,
    q: &[f64],
    qd: &[f64],
    active: &[bool],
) -> Option<ContactDerivatives> {
    impulse(model, q, qd, active)?;
    let rows = contact::active_rows(model, active);
    let f = |q: &[Dual], qd: &[Dual], _tau: &[Dual]| {
        let fr = kinematics::frames(model, q);
        let art = aba::articulated(model, &fr);
        let t = impulse::impulse_terms(model, &fr, &art, qd);
        let lambda = contact::solve_active_generic(&t.op.omega, &t.rhs, &rows);
        with_lambda(qd.to_vec(), &t.op.minv_jt, lambda)
    };
    let value = f(&seed(q, None), &seed(qd, None), &seed(qd, None));
    Some(split_derivatives(
        model.nq,
        value,
        jacobians(model.nq, [q, qd, qd], &[0, 1], &f),
    ))
}
