//! Articulated-Body Algorithm (RBDA Table 7.1): q̈ = FD(q, q̇, τ) in O(N), never through M⁻¹.
//!
//! Pass 2 is split: the articulated inertias `I^A_i`, `U_i = I^A_i S_i`, `D_i⁻¹` depend on q only
//! ([`articulated`]), so the contact and impulse algorithms reuse them to apply M⁻¹ to several
//! generalized forces ([`solve`]) at O(N) each.

use super::kinematics::{dof, Frames};
use super::rnea::{gravity_acceleration, link_inertias};
use crate::model::Model;
use crate::scalar::{name_force, name_motion, Scalar};
use crate::spatial::*;

/// The velocity-independent part of pass 2.
pub struct Articulated<S> {
    /// `I^a_i = I^A_i − U_i D_i⁻¹ U_iᵀ`, the inertia link i passes to its parent.
    pub ia_pass: Vec<Mat6<S>>,
    pub u: Vec<Vec6<S>>,
    pub d_inv: Vec<S>,
}

pub fn articulated<S: Scalar>(model: &Model, fr: &Frames<S>) -> Articulated<S> {
    let n = model.links.len();
    let mut ia: Vec<Mat6<S>> = link_inertias::<S>(model)
        .iter()
        .map(|i| i.matrix())
        .collect();
    let mut ia_pass = vec![[[S::zero(); 6]; 6]; n];
    let mut u = vec![zero6::<S>(); n];
    let mut d_inv = vec![S::zero(); n];
    S::section("ABA pass 2: articulated inertias I^A_i, U_i = I^A_i S_i, D_i = S_iᵀ U_i");
    for i in (0..n).rev() {
        let name = &model.links[i].name;
        let ui = name_force(mat6_vec(&ia[i], &fr.s[i]), &format!("ias_{name}"));
        let di = dot6(&fr.s[i], &ui);
        let dinv = (S::one() / di).named(&|| format!("d_inv_{name}"));
        let mut pass = ia[i];
        for r in 0..6 {
            for col in 0..6 {
                pass[r][col] = (ia[i][r][col] - ui[r] * dinv * ui[col])
                    .named(&|| format!("ia_{name}_{r}{col}"));
            }
        }
        if let Some(p) = model.links[i].parent {
            let moved = congruence(&pass, &fr.x_up[i]);
            for r in 0..6 {
                for col in 0..6 {
                    ia[p][r][col] = ia[p][r][col] + moved[r][col];
                }
            }
        }
        ia_pass[i] = pass;
        u[i] = ui;
        d_inv[i] = dinv;
    }
    Articulated { ia_pass, u, d_inv }
}

/// The bias part of pass 2 and pass 3: q̈ for generalized forces `tau`, velocity-product
/// accelerations `c_i`, bias forces `p_i` and base acceleration `a0`. `passes`: the banner of
/// a use other than forward dynamics (M⁻¹ times a column), whose locals are left unnamed.
#[allow(clippy::too_many_arguments)]
pub fn solve<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    art: &Articulated<S>,
    c_acc: &[Vec6<S>],
    mut pa: Vec<Vec6<S>>,
    tau: &[S],
    a0: Vec6<S>,
    passes: Option<&str>,
) -> Vec<S> {
    let n = model.links.len();
    let mut u_small = vec![S::zero(); n];
    let named = passes.is_none();
    S::section(passes.unwrap_or("ABA pass 2: bias forces p^A_i, u_i = τ_i − S_iᵀ p^A_i"));
    for i in (0..n).rev() {
        let name = &model.links[i].name;
        if named {
            pa[i] = name_force(pa[i], &format!("pa_{name}"));
        }
        let mut ui = dof(tau, model, i) - dot6(&fr.s[i], &pa[i]);
        if named {
            ui = ui.named(&|| format!("u_{name}"));
        }
        u_small[i] = ui;
        if let Some(p) = model.links[i].parent {
            let pass = add6(
                &add6(&pa[i], &mat6_vec(&art.ia_pass[i], &c_acc[i])),
                &scale6(ui * art.d_inv[i], &art.u[i]),
            );
            let moved = fr.x_up[i].apply_force_transpose(&pass);
            pa[p] = add6(&pa[p], &moved);
        }
    }
    let mut qdd = vec![S::zero(); model.nq];
    let mut a: Vec<Vec6<S>> = Vec::with_capacity(n);
    if named {
        S::section("ABA pass 3: accelerations a_i and q̈_i = D_i⁻¹ (u_i − U_iᵀ a_i)");
    }
    for (i, l) in model.links.iter().enumerate() {
        let ap = match l.parent {
            Some(p) => fr.x_up[i].apply_motion(&a[p]),
            None => fr.x_up[i].apply_motion(&a0),
        };
        let ai = add6(&ap, &c_acc[i]);
        let mut qddi = art.d_inv[i] * (u_small[i] - dot6(&art.u[i], &ai));
        let mut ai = add6(&ai, &scale6(qddi, &fr.s[i]));
        if named {
            qddi = qddi.named(&|| format!("qdd_{}", l.joint.name));
            ai = name_motion(ai, &format!("a_{}", l.name));
        }
        if let Some(k) = l.joint.index {
            qdd[k] = qddi;
        }
        a.push(ai);
    }
    qdd
}

/// Pass 1: link velocities, `c_i = v_i ×m S_i q̇_i` and `p_i = v_i ×* I_i v_i`.
pub fn velocity_terms<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
) -> (Vec<Vec6<S>>, Vec<Vec6<S>>) {
    S::section("ABA pass 1: velocities v_i, velocity products c_i, bias forces p_i");
    let inertia = link_inertias::<S>(model);
    let n = model.links.len();
    let mut v: Vec<Vec6<S>> = Vec::with_capacity(n);
    let mut c_acc = Vec::with_capacity(n);
    let mut pa = Vec::with_capacity(n);
    for (i, l) in model.links.iter().enumerate() {
        let vj = scale6(dof(qd, model, i), &fr.s[i]);
        let vi = match l.parent {
            Some(p) => add6(&fr.x_up[i].apply_motion(&v[p]), &vj),
            None => vj,
        };
        let vi = name_motion(vi, &format!("v_{}", l.name));
        c_acc.push(name_motion(
            cross_motion(&vi, &vj),
            &format!("c_{}", l.name),
        ));
        pa.push(cross_force(&vi, &inertia[i].apply(&vi)));
        v.push(vi);
    }
    (c_acc, pa)
}

/// Forward dynamics q̈ = ABA(q, q̇, τ) with gravity.
pub fn aba<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    art: &Articulated<S>,
    qd: &[S],
    tau: &[S],
) -> Vec<S> {
    let (c_acc, pa) = velocity_terms(model, fr, qd);
    solve(
        model,
        fr,
        art,
        &c_acc,
        pa,
        tau,
        gravity_acceleration(model),
        None,
    )
}

/// M⁻¹ τ (no velocity, no gravity), reusing the articulated inertias; `title` heads its
/// passes in generated code.
pub fn minv_times<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    art: &Articulated<S>,
    tau: &[S],
    title: &str,
) -> Vec<S> {
    let n = model.links.len();
    solve(
        model,
        fr,
        art,
        &vec![zero6(); n],
        vec![zero6(); n],
        tau,
        zero6(),
        Some(title),
    )
}
