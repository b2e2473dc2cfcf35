//! Articulated-Body Algorithm (RBDA Table 7.1): q̈ = FD(q, q̇, τ) in O(N), never through M⁻¹.
//!
//! Pass 2 is split: the articulated inertias `I^A_i`, `U_i = I^A_i S_i`, `D_i⁻¹` depend on q only
//! ([`articulated`]), so the contact and impulse algorithms reuse them to apply M⁻¹ to several
//! generalized forces ([`solve`]) at O(N) each.
//!
//! Generated code of small trees ([`Articulated::coupled`]) runs passes 2–3 as the two
//! substitutions of the leaves-first factorisation M = (1 + L)ᵀ D (1 + L) that ABA's
//! articulated inertias compute (the LᵀDL of Featherstone's RBDA, ch. 6):
//! L_kj = D_k⁻¹ U_kᵀ ^kX_j S_j for j an ancestor of k.
//! The recursion chains a spatial transform and a dot product per link through u_i and q̈_i;
//! the substitutions chain one multiply and one subtraction, which shortens the critical path
//! (the L_kj run off it; docs/benchmarks.md, 2026-12-22).

use super::kinematics::{dof, Frames};
use super::rnea::{gravity_acceleration, link_inertias};
use crate::model::Model;
use crate::scalar::{name_force, name_motion, Scalar};
use crate::spatial::*;

/// The velocity-independent part of pass 2.
pub struct Articulated<S> {
    /// `I^A_i`, link i's articulated inertia (its subtree's, each child's joint projected out).
    pub ia: Vec<Mat6<S>>,
    pub u: Vec<Vec6<S>>,
    pub d_inv: Vec<S>,
    /// The factor's couplings, when passes 2–3 run as substitutions ([`Articulated::coupled`]).
    pub coupling: Option<Coupling<S>>,
}

/// Up to this many dofs generated code solves by [`Coupling`] (O(N·depth) multiply-adds,
/// a short serial chain); beyond it by the O(N) recursion.
pub const COUPLED_UP_TO: usize = 8;

/// The strictly lower part of the unit factor 1 + L in M = (1 + L)ᵀ D (1 + L), D_k = S_kᵀ U_k.
pub struct Coupling<S> {
    /// `l[k]`: (j, L_kj = D_k⁻¹ U_kᵀ ^kX_j S_j) for each strict ancestor j of k, root first.
    pub l: Vec<Vec<(usize, S)>>,
}

impl<S: Scalar> Articulated<S> {
    /// With the couplings of [`Coupling`] when the model has at most [`COUPLED_UP_TO`] dofs
    /// (generated code; the run-time oracle keeps the recursion).
    pub fn coupled(mut self, model: &Model, fr: &Frames<S>) -> Self {
        if model.nq <= COUPLED_UP_TO {
            self.coupling = Some(coupling(model, fr, &self));
        }
        self
    }

    /// `I^a_i v = I^A_i v − U_i D_i⁻¹ (U_iᵀ v)`: the inertia link i passes to its parent, applied.
    pub fn passed(&self, i: usize, v: &Vec6<S>) -> Vec6<S> {
        let k = self.d_inv[i] * dot6(&self.u[i], v);
        sub6(&mat6_vec(&self.ia[i], v), &scale6(k, &self.u[i]))
    }
}

/// `L_kj`: joint j's axis carried down to link k (`^kX_j S_j`, q only), then projected on U_k.
pub fn coupling<S: Scalar>(model: &Model, fr: &Frames<S>, art: &Articulated<S>) -> Coupling<S> {
    S::section("ABA's factor: L_kj = D_k⁻¹ U_kᵀ ^kX_j S_j, j an ancestor of k");
    let n = model.links.len();
    let mut axes: Vec<Vec<(usize, Vec6<S>)>> = Vec::with_capacity(n);
    let mut l = Vec::with_capacity(n);
    for (k, link) in model.links.iter().enumerate() {
        let inherited: Vec<(usize, Vec6<S>)> = match link.parent {
            Some(p) => axes[p]
                .iter()
                .map(|(j, s)| (*j, fr.x_up[k].apply_motion(s)))
                .collect(),
            None => Vec::new(),
        };
        l.push(
            inherited
                .iter()
                .map(|(j, s)| {
                    let lkj = (art.d_inv[k] * dot6(&art.u[k], s))
                        .named(&|| format!("l_{}_{}", link.name, model.links[*j].name));
                    (*j, lkj)
                })
                .collect(),
        );
        let mut own = inherited;
        own.push((k, fr.s[k]));
        axes.push(own);
    }
    Coupling { l }
}

pub fn articulated<S: Scalar>(model: &Model, fr: &Frames<S>) -> Articulated<S> {
    let n = model.links.len();
    let mut ia: Vec<Mat6<S>> = link_inertias::<S>(model)
        .iter()
        .map(|i| i.matrix())
        .collect();
    let mut u = vec![zero6::<S>(); n];
    let mut d_inv = vec![S::zero(); n];
    S::section("ABA pass 2: articulated inertias I^A_i, U_i = I^A_i S_i, D_i = S_iᵀ U_i");
    for i in (0..n).rev() {
        let name = &model.links[i].name;
        for r in 0..6 {
            for col in 0..6 {
                ia[i][r][col] = ia[i][r][col].named(&|| format!("ia_{name}_{r}{col}"));
            }
        }
        let ui = name_force(mat6_vec(&ia[i], &fr.s[i]), &format!("ias_{name}"));
        let di = dot6(&fr.s[i], &ui);
        let dinv = (S::one() / di).named(&|| format!("d_inv_{name}"));
        if let Some(p) = model.links[i].parent {
            // X_iᵀ (I^A_i − U_i D_i⁻¹ U_iᵀ) X_i = X_iᵀ I^A_i X_i − D_i⁻¹ w wᵀ with w = X_iᵀ U_i:
            // the congruence and w wᵀ run while D_i⁻¹ is divided, which then costs one
            // multiply and one subtraction on the way to the parent's D (the serial chain).
            // A constant D_i (a joint whose subtree turns about its own axis) is no division:
            // projecting first folds more (docs/benchmarks.md, 2026-12-22).
            let moved = if dinv.is_constant() {
                let mut pass = ia[i];
                for r in 0..6 {
                    for col in 0..6 {
                        pass[r][col] = ia[i][r][col] - ui[r] * dinv * ui[col];
                    }
                }
                congruence(&pass, &fr.x_up[i])
            } else {
                let c = congruence(&ia[i], &fr.x_up[i]);
                let w = fr.x_up[i].apply_force_transpose(&ui);
                let mut moved = c;
                for r in 0..6 {
                    for col in 0..6 {
                        moved[r][col] = c[r][col] - w[r] * w[col] * dinv;
                    }
                }
                moved
            };
            for r in 0..6 {
                for col in 0..6 {
                    ia[p][r][col] = ia[p][r][col] + moved[r][col];
                }
            }
        }
        u[i] = ui;
        d_inv[i] = dinv;
    }
    Articulated {
        ia,
        u,
        d_inv,
        coupling: None,
    }
}

/// The bias part of pass 2 and pass 3: q̈ for generalized forces `tau`, velocity-product
/// accelerations `c_i`, bias forces `p_i` and base acceleration `a0`. `passes`: the banner of
/// a use other than forward dynamics (M⁻¹ times a column), whose locals are left unnamed.
///
/// With the factor ([`Coupling`]) the recursion leaves out its U_k D_k⁻¹ u_k forces and S_i q̈_i
/// accelerations, which become the substitutions' terms:
///   u_j = τ_j − S_jᵀ F_j − Σ_{k below j} L_kj u_k          (leaves first),
///   q̈_j = D_j⁻¹ (u_j − U_jᵀ ā_j) − Σ_{l above j} L_jl q̈_l  (root first),
/// with F_j the subtree's bias forces alone and ā_j the accelerations at q̈ = 0; each sum is
/// ordered so that the value computed last (a child's u, the parent's q̈) comes last.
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
    let cp = art.coupling.as_ref();
    let mut below: Vec<Vec<(usize, S)>> = vec![Vec::new(); n];
    for (k, row) in cp.map_or(&[][..], |cp| &cp.l[..]).iter().enumerate().rev() {
        for &(j, lkj) in row {
            below[j].push((k, lkj));
        }
    }
    let mut u_small = vec![S::zero(); n];
    let named = passes.is_none();
    S::section(passes.unwrap_or(match cp {
        None => "ABA pass 2: bias forces p^A_i, u_i = τ_i − S_iᵀ p^A_i",
        Some(_) => "ABA pass 2 as LᵀD substitution: u_j = τ_j − S_jᵀ F_j − Σ L_kj u_k",
    }));
    for i in (0..n).rev() {
        let name = &model.links[i].name;
        if named {
            pa[i] = name_force(pa[i], &format!("pa_{name}"));
        }
        let mut ui = dof(tau, model, i) - dot6(&fr.s[i], &pa[i]);
        for &(k, lki) in &below[i] {
            ui = ui - lki * u_small[k];
        }
        if named {
            ui = ui.named(&|| format!("u_{name}"));
        }
        u_small[i] = ui;
        if let Some(p) = model.links[i].parent {
            let mut pass = add6(&pa[i], &art.passed(i, &c_acc[i]));
            if cp.is_none() {
                pass = add6(&pass, &scale6(ui * art.d_inv[i], &art.u[i]));
            }
            let moved = fr.x_up[i].apply_force_transpose(&pass);
            pa[p] = add6(&pa[p], &moved);
        }
    }
    let mut qdd = vec![S::zero(); model.nq];
    let mut qdd_link = vec![S::zero(); n];
    let mut a: Vec<Vec6<S>> = Vec::with_capacity(n);
    if named {
        S::section(match cp {
            None => "ABA pass 3: accelerations a_i and q̈_i = D_i⁻¹ (u_i − U_iᵀ a_i)",
            Some(_) => {
                "ABA pass 3 as (1 + L) substitution: q̈_j = D_j⁻¹ (u_j − U_jᵀ ā_j) − Σ L_jl q̈_l"
            }
        });
    }
    for (i, l) in model.links.iter().enumerate() {
        let ap = match l.parent {
            Some(p) => fr.x_up[i].apply_motion(&a[p]),
            None => fr.x_up[i].apply_motion(&a0),
        };
        let mut ai = add6(&ap, &c_acc[i]);
        let mut qddi = art.d_inv[i] * (u_small[i] - dot6(&art.u[i], &ai));
        for &(j, lij) in cp.map_or(&[][..], |cp| &cp.l[i][..]) {
            qddi = qddi - lij * qdd_link[j];
        }
        if named {
            qddi = qddi.named(&|| format!("qdd_{}", l.joint.name));
        }
        if cp.is_none() {
            ai = add6(&ai, &scale6(qddi, &fr.s[i]));
            if named {
                ai = name_motion(ai, &format!("a_{}", l.name));
            }
        }
        if let Some(k) = l.joint.index {
            qdd[k] = qddi;
        }
        qdd_link[i] = qddi;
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
