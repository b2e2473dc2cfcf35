//! Kinetic and potential energy and the centre of mass.

use super::kinematics::{velocities_accelerations, world_point, Frames};
use super::rnea::link_inertias;
use crate::model::Model;
use crate::scalar::Scalar;
use crate::spatial::*;

/// T = ½ Σ v_iᵀ I_i v_i.
pub fn kinetic_energy<S: Scalar>(model: &Model, fr: &Frames<S>, qd: &[S]) -> S {
    let (v, _) = velocities_accelerations(model, fr, qd, None);
    let inertia = link_inertias::<S>(model);
    let mut t = S::zero();
    for (vi, ii) in v.iter().zip(&inertia) {
        t = t + dot6(vi, &ii.apply(vi));
    }
    c::<S>(0.5) * t
}

/// V = −Σ m_i g·c_i (zero at the world origin).
pub fn potential_energy<S: Scalar>(model: &Model, fr: &Frames<S>) -> S {
    let g = vec3::<S>(model.gravity);
    let mut v = S::zero();
    for (i, l) in model.links.iter().enumerate() {
        if l.inertia.mass != 0.0 {
            let ci = world_point(fr, i, l.inertia.com);
            v = v - c::<S>(l.inertia.mass) * dot3(g, ci);
        }
    }
    v
}

/// Position of the centre of mass in world coordinates.
pub fn center_of_mass<S: Scalar>(model: &Model, fr: &Frames<S>) -> Vec3<S> {
    let total = model.total_mass();
    let mut acc = zero3::<S>();
    for (i, l) in model.links.iter().enumerate() {
        if l.inertia.mass != 0.0 {
            let ci = world_point(fr, i, l.inertia.com);
            acc = add3(acc, scale3(c(l.inertia.mass / total), ci));
        }
    }
    acc
}
