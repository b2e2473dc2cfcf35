//! Analytical derivatives of inverse dynamics, ∂τ/∂q and ∂τ/∂q̇ of τ = RNEA(q, q̇, q̈), in the
//! world frame (after Carpentier & Mansard, RSS 2018), in O(N·depth) instead of the O(N²)
//! links × tangents of forward-mode differentiation.
//!
//! In world coordinates a change of q_j moves the subtree of link j rigidly about its joint's
//! axis s_j, so every world quantity of that subtree changes by the action of s_j (s_j × for
//! motions, s_j ×* for forces, the congruence for inertias), apart from what is measured from the
//! parent λ(j). Writing u_j = s_j × v_λ(j) and p_j = u_j × v_λ(j) − s_j × a_λ(j), for k in the
//! subtree of j:
//!
//! - ∂v_k/∂q_j = s_j × v_k − u_j, ∂a_k/∂q_j = s_j × a_k + v_k × u_j + p_j,
//! - ∂f_k/∂q_j = s_j ×* f_k − B_k u_j + Y_k p_j,
//! - ∂v_k/∂q̇_j = s_j, ∂f_k/∂q̇_j = B_k s_j − 2 Y_k u_j,
//!
//! with Y_k the link's world inertia, f_k = Y_k a_k + v_k ×* Y_k v_k its force and
//! B_k x = Y_k (x × v_k) + x ×* (Y_k v_k) + v_k ×* (Y_k x). Summed over a subtree these need only
//! the composites Y^C, B^C and F^C; with τ_i = s_i · F_i^C and ∂s_i/∂q_j = s_j × s_i (whose term
//! cancels s_j ×* F_i^C), each nonzero entry is two dot products:
//!
//! - i in the subtree of j: ∂τ_i/∂q_j = −b_i · u_j + y_i · p_j, ∂τ_i/∂q̇_j = b_i · s_j − 2 y_i · u_j,
//!   with y_i = Y_i^C s_i and b_i = B_i^Cᵀ s_i;
//! - i a strict ancestor of j: ∂τ_i/∂q_j = s_i · (s_j ×* F_j^C − B_j^C u_j + Y_j^C p_j),
//!   ∂τ_i/∂q̇_j = s_i · (B_j^C s_j − 2 Y_j^C u_j);
//! - otherwise 0.

use super::kinematics::{velocities_accelerations_from, Frames};
use super::rnea::{gravity_acceleration, link_inertias};
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::*;

/// B^C split as P^C x + x ×* H^C: P = Σ (v_k ×* Y_k x − Y_k (v_k × x)) as a 6×6 matrix (rows),
/// H = Σ Y_k v_k the momentum.
struct Composite<S> {
    y: RigidInertia<S>,
    p: Mat6<S>,
    h: Vec6<S>,
    f: Vec6<S>,
}

impl<S: Scalar> Composite<S> {
    fn b_times(&self, x: &Vec6<S>) -> Vec6<S> {
        add6(&mat6_vec(&self.p, x), &cross_force(x, &self.h))
    }
    /// B^Cᵀ s as a motion-dual row: s · B^C x = b · x for all x (s · (x ×* H) = −x · (s ×* H)).
    fn bt_times(&self, s: &Vec6<S>) -> Vec6<S> {
        let pt: Vec6<S> =
            std::array::from_fn(|c| (0..6).fold(S::zero(), |acc, r| acc + self.p[r][c] * s[r]));
        sub6(&pt, &cross_force(s, &self.h))
    }
}

/// Per joint j (by dof): its world axis s_j, u_j = s_j × v_λ(j), p_j = u_j × v_λ(j) −
/// s_j × a_λ(j), the subtree's responses e_j (to q_j) and g_j (to q̇_j), and the joint's rows
/// y_j = Y_j^C s_j and b_j = B_j^Cᵀ s_j: every entry of ∂RNEA is a dot product of two of them.
pub struct JointTerms<S> {
    pub s: Vec6<S>,
    pub u: Vec6<S>,
    pub p: Vec6<S>,
    pub e: Vec6<S>,
    pub g: Vec6<S>,
    pub y: Vec6<S>,
    pub b: Vec6<S>,
}

/// The [`JointTerms`] of every dof, in dof order; with `gravity = false` of RNEA without
/// gravity.
pub fn joint_terms<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    qdd: &[S],
    gravity: bool,
) -> Vec<JointTerms<S>> {
    let n = model.links.len();
    let base = if gravity {
        gravity_acceleration::<S>(model)
    } else {
        zero6()
    };
    let (vb, ab) = velocities_accelerations_from(model, fr, qd, Some(qdd), base);
    S::section("RNEA derivatives: world-frame axes, velocities, accelerations and inertias");
    let world = |k: usize, m: &Vec6<S>| fr.x0[k].apply_motion_inverse(m);
    let s: Vec<Vec6<S>> = (0..n).map(|k| world(k, &fr.s[k])).collect();
    let v: Vec<Vec6<S>> = (0..n).map(|k| world(k, &vb[k])).collect();
    let a: Vec<Vec6<S>> = (0..n).map(|k| world(k, &ab[k])).collect();
    let inertia = link_inertias::<S>(model);
    let mut comp: Vec<Composite<S>> = (0..n)
        .map(|k| {
            let y = inertia[k].transform_to_parent(&fr.x0[k]);
            let h = y.apply(&v[k]);
            let f = add6(&y.apply(&a[k]), &cross_force(&v[k], &h));
            let mut p = [[S::zero(); 6]; 6];
            for c in 0..6 {
                let e: Vec6<S> = std::array::from_fn(|r| if r == c { S::one() } else { S::zero() });
                let col = sub6(
                    &cross_force(&v[k], &y.apply(&e)),
                    &y.apply(&cross_motion(&v[k], &e)),
                );
                for r in 0..6 {
                    p[r][c] = col[r];
                }
            }
            Composite { y, p, h, f }
        })
        .collect();
    S::section("RNEA derivatives: composites Y^C, B^C, F^C of each subtree (backward pass)");
    for k in (0..n).rev() {
        if let Some(par) = model.links[k].parent {
            let c = &comp[k];
            let (y, h, f) = (c.y, c.h, c.f);
            let p = c.p;
            let up = &mut comp[par];
            up.y = up.y.add(&y);
            up.h = add6(&up.h, &h);
            up.f = add6(&up.f, &f);
            for r in 0..6 {
                for cc in 0..6 {
                    up.p[r][cc] = up.p[r][cc] + p[r][cc];
                }
            }
        }
    }
    let two = c::<S>(2.0);
    let mut out: Vec<Option<JointTerms<S>>> = (0..model.nq).map(|_| None).collect();
    for j in 0..n {
        let Some(dof) = model.links[j].joint.index else {
            continue;
        };
        let (vp, ap) = match model.links[j].parent {
            Some(par) => (v[par], a[par]),
            None => (zero6(), base),
        };
        let cj = &comp[j];
        let u = cross_motion(&s[j], &vp);
        let p = sub6(&cross_motion(&u, &vp), &cross_motion(&s[j], &ap));
        let e = add6(
            &sub6(&cross_force(&s[j], &cj.f), &cj.b_times(&u)),
            &cj.y.apply(&p),
        );
        let g = sub6(&cj.b_times(&s[j]), &scale6(two, &cj.y.apply(&u)));
        out[dof] = Some(JointTerms {
            s: s[j],
            u,
            p,
            e,
            g,
            y: cj.y.apply(&s[j]),
            b: cj.bt_times(&s[j]),
        });
    }
    out.into_iter()
        .map(|t| t.expect("every dof has its joint"))
        .collect()
}

/// (∂τ/∂q, ∂τ/∂q̇), each `nq × nq` row-major as `[row][column]`; with `gravity = false` of
/// RNEA without gravity (∂(M(q) q̈)/∂q at q̇ = 0).
pub fn rnea_derivatives<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    qdd: &[S],
    gravity: bool,
) -> (Vec<Vec<S>>, Vec<Vec<S>>) {
    pair_products(model, &joint_terms(model, fr, qd, qdd, gravity))
}

/// ∂RNEA from the [`JointTerms`]: two dot products per joint pair on a path to the root.
pub fn pair_products<S: Scalar>(model: &Model, t: &[JointTerms<S>]) -> (Vec<Vec<S>>, Vec<Vec<S>>) {
    S::section("RNEA derivatives: two dot products per joint pair on a path to the root");
    let two = c::<S>(2.0);
    let mut dq = vec![vec![S::zero(); model.nq]; model.nq];
    let mut dqd = vec![vec![S::zero(); model.nq]; model.nq];
    let parents = model.dof_parents();
    for i in 0..model.nq {
        let ti = &t[i];
        // j over i itself and its ancestors
        let mut cur = Some(i);
        while let Some(j) = cur {
            let tj = &t[j];
            // i in the subtree of j
            dq[i][j] = dot6(&tj.p, &ti.y) - dot6(&tj.u, &ti.b);
            dqd[i][j] = dot6(&tj.s, &ti.b) - two * dot6(&tj.u, &ti.y);
            if j != i {
                // j a strict ancestor of i
                dq[j][i] = dot6(&tj.s, &ti.e);
                dqd[j][i] = dot6(&tj.s, &ti.g);
            }
            cur = parents[j];
        }
    }
    (dq, dqd)
}
