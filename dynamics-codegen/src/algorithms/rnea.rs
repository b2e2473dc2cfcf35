//! Recursive Newton–Euler inverse dynamics (RBDA Table 5.1): τ = M(q) q̈ + h(q, q̇).

use super::kinematics::{velocities_accelerations_from, Frames};
use crate::model::Model;
use crate::scalar::{name_force, Scalar};
use crate::spatial::*;

/// Spatial inertia of each link in its own frame.
pub fn link_inertias<S: Scalar>(model: &Model) -> Vec<RigidInertia<S>> {
    model
        .links
        .iter()
        .map(|l| RigidInertia::from_com(l.inertia.mass, l.inertia.com, l.inertia.icom))
        .collect()
}

/// The base's fictitious acceleration −g that puts gravity into the recursion.
pub fn gravity_acceleration<S: Scalar>(model: &Model) -> Vec6<S> {
    let g = model.gravity;
    let z = S::zero();
    [z, z, z, c(-g[0]), c(-g[1]), c(-g[2])]
}

/// τ = RNEA(q, q̇, q̈); with `gravity = false` the gravity term is left out.
pub fn rnea<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    qdd: &[S],
    gravity: bool,
) -> Vec<S> {
    let n = model.links.len();
    let inertia = link_inertias::<S>(model);
    let a0 = if gravity {
        gravity_acceleration(model)
    } else {
        zero6()
    };
    // forward pass: velocities, accelerations, body forces
    let (v, a) = velocities_accelerations_from(model, fr, qd, Some(qdd), a0);
    S::section("RNEA forward pass: body forces f_i = I_i a_i + v_i ×* I_i v_i");
    let mut f: Vec<Vec6<S>> = (0..n)
        .map(|i| {
            add6(
                &inertia[i].apply(&a[i]),
                &cross_force(&v[i], &inertia[i].apply(&v[i])),
            )
        })
        .collect();
    S::section("RNEA backward pass: joint forces f_λ(i) += λ(i)_X_i* f_i, τ_i = S_iᵀ f_i");
    let mut tau = vec![S::zero(); model.nq];
    for i in (0..n).rev() {
        f[i] = name_force(f[i], &format!("f_{}", model.links[i].name));
        if let Some(k) = model.links[i].joint.index {
            tau[k] = dot6(&fr.s[i], &f[i]);
        }
        if let Some(p) = model.links[i].parent {
            let fp = fr.x_up[i].apply_force_transpose(&f[i]);
            f[p] = add6(&f[p], &fp);
        }
    }
    tau
}
