//! The Contact Algorithm (paper eqs. 3–5): with a set of contact points held,
//! f_c = −Ω⁻¹ (J_c q̈_f + J̇_c q̇) with Ω = J_c M⁻¹ J_cᵀ, and q̈ = q̈_f + M⁻¹ J_cᵀ f_c.
//!
//! The symbolic part builds, for *every* contact row, J, J̇q̇, M⁻¹Jᵀ (by the articulated-body
//! recursion, O(N) per row) and Ω; the choice of the active set is left to a small numeric
//! Cholesky solve at run time ([`solve_active`]), so one generated function serves any active set.

use super::aba::{aba, minv_times, Articulated};
use super::kinematics::{contact_acceleration, contact_jacobian, velocities_accelerations, Frames};
use super::ldlt::Ldlt;
use crate::model::Model;
use crate::scalar::Scalar;

/// Operational-space quantities of all contact rows (row `c·dim + k` is component k of contact c).
pub struct Operational<S> {
    /// J: one row of length nq per contact component.
    pub jac: Vec<Vec<S>>,
    /// M⁻¹ Jᵀ, one column (length nq) per row.
    pub minv_jt: Vec<Vec<S>>,
    /// Ω = J M⁻¹ Jᵀ (the inverse of Khatib's operational-space inertia).
    pub omega: Vec<Vec<S>>,
}

pub fn operational<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    art: &Articulated<S>,
) -> Operational<S> {
    let (jac, rows) = jacobian_rows(model, fr);
    let minv_jt: Vec<Vec<S>> = jac
        .iter()
        .zip(&rows)
        .map(|(row, name)| {
            let title = format!("M⁻¹ J_cᵀ, column {name}: ABA passes 2–3 on the row");
            minv_times(model, fr, art, row, &title)
        })
        .collect();
    S::section("Ω = J_c M⁻¹ J_cᵀ (the inverse operational-space inertia)");
    let omega = jac
        .iter()
        .map(|row| minv_jt.iter().map(|col| dot(row, col)).collect())
        .collect();
    Operational {
        jac,
        minv_jt,
        omega,
    }
}

/// J_c, one row of length nq per contact component, and the rows' names (`foot_x`, ...).
pub fn jacobian_rows<S: Scalar>(model: &Model, fr: &Frames<S>) -> (Vec<Vec<S>>, Vec<String>) {
    let dim = model.contact_dim();
    let axes = ["x", "y", "z"];
    S::section("Contact Jacobians J_c (world frame), one row per contact component");
    let mut jac = Vec::new();
    let mut rows = Vec::new();
    for c in &model.contacts {
        let cols = contact_jacobian(model, fr, c);
        for k in 0..dim {
            let row = format!("{}_{}", c.name, axes[k]);
            jac.push(
                cols.iter()
                    .enumerate()
                    .map(|(j, col)| col[k].named(&|| format!("j_{row}_{}", model.joint_names[j])))
                    .collect::<Vec<S>>(),
            );
            rows.push(row);
        }
    }
    (jac, rows)
}

/// J_cᵀ λ: the joint torques of contact forces (or impulses) λ stacked per row.
pub fn jacobian_transpose_times<S: Scalar>(jac: &[Vec<S>], lambda: &[S], nq: usize) -> Vec<S> {
    (0..nq)
        .map(|i| {
            jac.iter()
                .zip(lambda)
                .fold(S::zero(), |acc, (row, l)| acc + row[i] * *l)
        })
        .collect()
}

pub fn dot<S: Scalar>(a: &[S], b: &[S]) -> S {
    a.iter().zip(b).fold(S::zero(), |acc, (x, y)| acc + *x * *y)
}

/// J̇ q̇ of every contact row: the contact points' accelerations at q̈ = 0 without gravity.
pub fn drift<S: Scalar>(model: &Model, fr: &Frames<S>, qd: &[S]) -> Vec<S> {
    let (v, a) = velocities_accelerations(model, fr, qd, None);
    S::section("Contact drifts J̇_c q̇: the points' accelerations at q̈ = 0, no gravity");
    let dim = model.contact_dim();
    model
        .contacts
        .iter()
        .flat_map(|c| contact_acceleration(fr, &v, &a, c)[..dim].to_vec())
        .collect()
}

/// Everything the contact algorithm needs before the active set is chosen.
pub struct ContactTerms<S> {
    pub qdd_free: Vec<S>,
    pub op: Operational<S>,
    /// J q̈_f + J̇ q̇ per row.
    pub rhs: Vec<S>,
}

pub fn contact_terms<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    art: &Articulated<S>,
    qd: &[S],
    tau: &[S],
) -> ContactTerms<S> {
    let qdd_free = aba(model, fr, art, qd, tau);
    let op = operational(model, fr, art);
    let d = drift(model, fr, qd);
    let rhs = op
        .jac
        .iter()
        .zip(&d)
        .map(|(row, dr)| dot(row, &qdd_free) + *dr)
        .collect();
    ContactTerms { qdd_free, op, rhs }
}

/// λ = −Ω_A⁻¹ rhs_A on the active rows (zero elsewhere), by Cholesky; `None` when the active
/// contacts are degenerate (Ω_A not positive definite, e.g. a contact that cannot move).
pub fn solve_active(omega: &[Vec<f64>], rhs: &[f64], active_rows: &[bool]) -> Option<Vec<f64>> {
    let idx: Vec<usize> = (0..rhs.len()).filter(|&r| active_rows[r]).collect();
    let m = idx.len();
    let a = nalgebra::DMatrix::from_fn(m, m, |i, j| omega[idx[i]][idx[j]]);
    let b = nalgebra::DVector::from_fn(m, |i, _| -rhs[idx[i]]);
    let scale = (0..m).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    let chol = a.cholesky()?;
    if (0..m).any(|i| chol.l_dirty()[(i, i)].powi(2) <= 1e-12 * scale) {
        return None;
    }
    let x = chol.solve(&b);
    let mut out = vec![0.0; rhs.len()];
    for (i, &r) in idx.iter().enumerate() {
        out[r] = x[i];
    }
    Some(out)
}

/// Rows belonging to the active contacts.
pub fn active_rows(model: &Model, active: &[bool]) -> Vec<bool> {
    let dim = model.contact_dim();
    active
        .iter()
        .flat_map(|&a| std::iter::repeat_n(a, dim))
        .collect()
}

/// λ = −Ω_A⁻¹ rhs_A by an unpivoted, square-root-free Cholesky (LDLᵀ) over any scalar (Ω_A is
/// symmetric positive definite); used with dual numbers for the runtime derivatives. No
/// degeneracy check: callers check the f64 problem with [`solve_active`] first.
pub fn solve_active_generic<S: Scalar>(
    omega: &[Vec<S>],
    rhs: &[S],
    active_rows: &[bool],
) -> Vec<S> {
    ldlt_solve(omega, rhs, active_rows).0
}

/// [`solve_active_generic`] and the pivots of Ω_A's factorisation (Ω_jj − Σ_k L_jk² of a
/// Cholesky before its square roots): the generated per-active-set solves return them, so that
/// the caller can refuse a degenerate set (a pivot ≤ 1e-12 of Ω_A's largest diagonal entry) as
/// [`solve_active`] does, without a branch in the straight-line code.
pub fn ldlt_solve<S: Scalar>(
    omega: &[Vec<S>],
    rhs: &[S],
    active_rows: &[bool],
) -> (Vec<S>, Vec<S>) {
    let idx: Vec<usize> = (0..rhs.len()).filter(|&r| active_rows[r]).collect();
    let omega_a: Vec<Vec<S>> = idx
        .iter()
        .map(|&r| idx.iter().map(|&c| omega[r][c]).collect())
        .collect();
    let f = Ldlt::new(&omega_a);
    let y = f.solve(&idx.iter().map(|&r| -rhs[r]).collect::<Vec<S>>());
    let mut out = vec![S::zero(); rhs.len()];
    for (i, &r) in idx.iter().enumerate() {
        out[r] = y[i];
    }
    (out, f.pivots().to_vec())
}
