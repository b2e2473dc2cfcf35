//! Composite-Rigid-Body Algorithm (RBDA Table 6.2): the joint-space mass matrix M(q).
//! Only ancestor pairs are visited, so the zeros of a branched tree never appear.

use super::kinematics::Frames;
use super::rnea::link_inertias;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::*;

/// M(q) as rows; entries of non-ancestor pairs are exactly zero.
pub fn crba<S: Scalar>(model: &Model, fr: &Frames<S>) -> Vec<Vec<S>> {
    S::section("CRBA backward pass: composite inertias I^c_λ(i) += λ(i)_X_i* I^c_i i_X_λ(i)");
    let n = model.links.len();
    let mut ic = link_inertias::<S>(model);
    for i in (0..n).rev() {
        if let Some(p) = model.links[i].parent {
            let moved = ic[i].transform_to_parent(&fr.x_up[i]);
            ic[p] = ic[p].add(&moved);
        }
    }
    S::section("CRBA: M_ij = S_jᵀ j_X_i* I^c_i S_i along each link's ancestors");
    let mut m = vec![vec![S::zero(); model.nq]; model.nq];
    for i in 0..n {
        let Some(ki) = model.links[i].joint.index else {
            continue;
        };
        let mut force = ic[i].apply(&fr.s[i]);
        m[ki][ki] = dot6(&fr.s[i], &force);
        let mut j = i;
        while let Some(p) = model.links[j].parent {
            force = fr.x_up[j].apply_force_transpose(&force);
            j = p;
            if let Some(kj) = model.links[j].joint.index {
                let mij = dot6(&fr.s[j], &force);
                m[ki][kj] = mij;
                m[kj][ki] = mij;
            }
        }
    }
    m
}
