//! Forward kinematics: link transforms, velocities, bias accelerations and contact-point
//! kinematics (position, velocity, Jacobian J_c and drift J̇_c q̇).

use crate::model::{Contact, Joint, JointKind, Model};
use crate::scalar::{name_motion, Scalar};
use crate::spatial::*;

/// Transforms of one configuration (Pinocchio's `data.liMi` and `data.oMi`).
pub struct Frames<S> {
    /// `i_X_λ(i)`: parent coordinates to link i.
    pub x_up: Vec<Transform<S>>,
    /// `i_X_0`: world coordinates to link i.
    pub x0: Vec<Transform<S>>,
    /// Motion subspace S_i of each joint, in link coordinates.
    pub s: Vec<Vec6<S>>,
}

/// `S_i` of a joint in its child's frame.
pub fn motion_subspace<S: Scalar>(joint: &Joint) -> Vec6<S> {
    let a = vec3::<S>(joint.axis);
    let z = S::zero();
    match joint.kind {
        JointKind::Revolute => [a[0], a[1], a[2], z, z, z],
        JointKind::Prismatic => [z, z, z, a[0], a[1], a[2]],
        JointKind::Fixed => [z; 6],
    }
}

/// `i_X_λ(i) = X_J(q_i) X_T` (RBDA eq. 4.x, `jcalc`).
pub fn joint_transform<S: Scalar>(joint: &Joint, q: S) -> Transform<S> {
    let xt = Transform::from_pose(&mat3(joint.origin.rot), vec3(joint.origin.pos));
    let xj = match joint.kind {
        JointKind::Revolute => {
            Transform::from_pose(&rotation_about(joint.axis, q.sin(), q.cos()), zero3())
        }
        JointKind::Prismatic => Transform::from_pose(&identity3(), scale3(q, vec3(joint.axis))),
        JointKind::Fixed => Transform::identity(),
    };
    xj.compose(&xt)
}

pub fn frames<S: Scalar>(model: &Model, q: &[S]) -> Frames<S> {
    S::section("Kinematics: each link's placement in the world, i_X_0 = i_X_λ(i) λ(i)_X_0");
    let n = model.links.len();
    let mut x_up = Vec::with_capacity(n);
    let mut x0: Vec<Transform<S>> = Vec::with_capacity(n);
    let mut s = Vec::with_capacity(n);
    for l in &model.links {
        let qi = l.joint.index.map_or(S::zero(), |k| q[k]);
        let x = joint_transform(&l.joint, qi);
        let mut xw = match l.parent {
            Some(p) => x.compose(&x0[p]),
            None => x,
        };
        for r in 0..3 {
            for c in 0..3 {
                xw.e[r][c] = xw.e[r][c].named(&|| format!("rot_{}_{r}{c}", l.name));
            }
            xw.r[r] = xw.r[r].named(&|| format!("pos_{}_{}", l.name, ["x", "y", "z"][r]));
        }
        x_up.push(x);
        x0.push(xw);
        s.push(motion_subspace(&l.joint));
    }
    Frames { x_up, x0, s }
}

pub fn dof<S: Scalar>(v: &[S], model: &Model, link: usize) -> S {
    model.links[link].joint.index.map_or(S::zero(), |k| v[k])
}

/// Link velocities `v_i` and accelerations `a_i` for given q̇, q̈ (no gravity).
pub fn velocities_accelerations<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    qdd: Option<&[S]>,
) -> (Vec<Vec6<S>>, Vec<Vec6<S>>) {
    velocities_accelerations_from(model, fr, qd, qdd, zero6())
}

/// The same with the world accelerating at `a0` (`−g` puts gravity into RNEA).
pub fn velocities_accelerations_from<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    qdd: Option<&[S]>,
    a0: Vec6<S>,
) -> (Vec<Vec6<S>>, Vec<Vec6<S>>) {
    S::section("Forward pass: link velocities v_i and accelerations a_i");
    let n = model.links.len();
    let mut v: Vec<Vec6<S>> = Vec::with_capacity(n);
    let mut a: Vec<Vec6<S>> = Vec::with_capacity(n);
    for (i, l) in model.links.iter().enumerate() {
        let vj = scale6(dof(qd, model, i), &fr.s[i]);
        let (vp, ap) = match l.parent {
            Some(p) => (
                fr.x_up[i].apply_motion(&v[p]),
                fr.x_up[i].apply_motion(&a[p]),
            ),
            None => (zero6(), fr.x_up[i].apply_motion(&a0)),
        };
        let vi = add6(&vp, &vj);
        let mut ai = add6(&ap, &cross_motion(&vi, &vj));
        if let Some(qdd) = qdd {
            ai = add6(&ai, &scale6(dof(qdd, model, i), &fr.s[i]));
        }
        v.push(name_motion(vi, &format!("v_{}", l.name)));
        a.push(name_motion(ai, &format!("a_{}", l.name)));
    }
    (v, a)
}

/// World position of a point given in link coordinates.
pub fn world_point<S: Scalar>(fr: &Frames<S>, link: usize, p: [f64; 3]) -> Vec3<S> {
    let x = &fr.x0[link];
    add3(x.r, mat_t_vec(&x.e, vec3(p)))
}

/// World position of a contact point.
pub fn contact_position<S: Scalar>(fr: &Frames<S>, c: &Contact) -> Vec3<S> {
    world_point(fr, c.link, c.point)
}

/// Columns of the contact Jacobian (world-frame point velocity per unit q̇_j), one per dof.
pub fn contact_jacobian<S: Scalar>(model: &Model, fr: &Frames<S>, c: &Contact) -> Vec<Vec3<S>> {
    let mut cols = vec![zero3::<S>(); model.nq];
    let p = contact_position(fr, c);
    let mut cur = Some(c.link);
    while let Some(j) = cur {
        let l = &model.links[j];
        if let Some(k) = l.joint.index {
            let axis = mat_t_vec(&fr.x0[j].e, vec3(l.joint.axis));
            cols[k] = match l.joint.kind {
                JointKind::Revolute => cross(axis, sub3(p, fr.x0[j].r)),
                JointKind::Prismatic => axis,
                JointKind::Fixed => zero3(),
            };
        }
        cur = l.parent;
    }
    cols
}

/// World-frame velocity of a contact point.
pub fn contact_velocity<S: Scalar>(fr: &Frames<S>, v: &[Vec6<S>], c: &Contact) -> Vec3<S> {
    let vi = &v[c.link];
    let w = [vi[0], vi[1], vi[2]];
    let p = vec3(c.point);
    let body = add3([vi[3], vi[4], vi[5]], cross(w, p));
    mat_t_vec(&fr.x0[c.link].e, body)
}

/// Classical world-frame acceleration of a contact point from the link's spatial velocity and
/// acceleration: a_lin + ω̇ × p + ω × (v + ω × p). At q̈ = 0 and no gravity this is J̇_c q̇.
pub fn contact_acceleration<S: Scalar>(
    fr: &Frames<S>,
    v: &[Vec6<S>],
    a: &[Vec6<S>],
    c: &Contact,
) -> Vec3<S> {
    let (vi, ai) = (&v[c.link], &a[c.link]);
    let w = [vi[0], vi[1], vi[2]];
    let wd = [ai[0], ai[1], ai[2]];
    let p = vec3(c.point);
    let vp = add3([vi[3], vi[4], vi[5]], cross(w, p));
    let body = add3(add3([ai[3], ai[4], ai[5]], cross(wd, p)), cross(w, vp));
    mat_t_vec(&fr.x0[c.link].e, body)
}
