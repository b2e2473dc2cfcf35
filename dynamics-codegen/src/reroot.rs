//! Re-rooting the tree at another link (the paper, §6: "choose which link in the robot is to
//! serve as the base").
//!
//! The *root chain* is the joint chain from the world to the first body with mass (for a pinned
//! biped: the ankle; for a floating planar base: x, y, θ through massless virtual links). Re-rooting
//! at link B moves that chain to B, attached at a point `at` of B (a contact name or a point in B's
//! frame; default B's frame origin), and reverses every joint on the path from the old base body to
//! B. Conventions (docs/model-format.md):
//! - a reversed joint keeps its name, type, axis and actuation; its coordinate is negated
//!   (q' = −q, τ' = −τ: the child-on-parent torque becomes parent-on-child);
//! - a link on the reversed path gets its frame at its new parent joint, with the orientation of
//!   that joint's frame, so at q = 0 the robot has the same shape;
//! - the dofs are numbered in depth-first order from the new root (root chain first), children in
//!   file order.

use crate::error::ModelError;
use crate::model::{reorder, Ctx, JointKind, Pose, Tree};

pub(crate) fn apply(tree: Tree, base: &serde_yaml::Value, ctx: &Ctx) -> Result<Tree, ModelError> {
    let (name, at, at_field) = match base {
        serde_yaml::Value::String(s) => (s.clone(), None, "base"),
        serde_yaml::Value::Mapping(m) => {
            let mut name = None;
            let mut at = None;
            for (k, v) in m {
                match k.as_str() {
                    Some("link") => {
                        name = Some(
                            v.as_str()
                                .ok_or_else(|| ctx.err("base.link", "expected a link name"))?
                                .to_string(),
                        )
                    }
                    Some("at") => at = Some(v.clone()),
                    other => {
                        return Err(ctx.err(
                            "base",
                            format!(
                                "unknown key `{}`, expected `link` or `at`",
                                other.unwrap_or("?")
                            ),
                        ))
                    }
                }
            }
            let name = name.ok_or_else(|| ctx.err("base", "missing field `link`"))?;
            (name, at, "base.at")
        }
        _ => {
            return Err(ctx.err(
                "base",
                "expected a link name or `{ link: NAME, at: CONTACT | [x, y] }`",
            ))
        }
    };
    let b = tree
        .links
        .iter()
        .position(|l| l.name == name)
        .ok_or_else(|| {
            ctx.err(
                if at_field == "base" {
                    "base"
                } else {
                    "base.link"
                },
                format!("unknown link `{name}`"),
            )
        })?;
    let planar_point = |v: &serde_yaml::Value| -> Option<[f64; 3]> {
        let s = v.as_sequence()?;
        let n: Option<Vec<f64>> = s.iter().map(|x| x.as_f64()).collect();
        let n = n?;
        match n.len() {
            2 => Some([n[0], n[1], 0.0]),
            3 => Some([n[0], n[1], n[2]]),
            _ => None,
        }
    };
    let point = match &at {
        None => [0.0; 3],
        Some(serde_yaml::Value::String(c)) => {
            let contact = tree
                .contacts
                .iter()
                .find(|k| &k.name == c)
                .ok_or_else(|| ctx.err(at_field, format!("unknown contact `{c}`")))?;
            if contact.link != b {
                return Err(ctx.err(at_field, format!("contact `{c}` is not on link `{name}`")));
            }
            contact.point
        }
        Some(v) => match planar_point(v) {
            Some(p) if p.iter().all(|x| x.is_finite()) => p,
            _ => {
                return Err(ctx.err(
                    at_field,
                    "expected a contact name or a point [x, y(, z)] in the link's frame",
                ))
            }
        },
    };

    let links = &tree.links;
    let children = |i: usize| -> Vec<usize> {
        (0..links.len())
            .filter(|&j| links[j].parent == Some(i))
            .collect()
    };
    // the tree root of B and its root chain of virtual links
    let mut root = b;
    while let Some(p) = links[root].parent {
        root = p;
    }
    let mut body = root;
    loop {
        let ch = children(body);
        let virtual_link = links[body].inertia.mass == 0.0
            && ch.len() == 1
            && !tree.contacts.iter().any(|c| c.link == body);
        if !virtual_link {
            break;
        }
        body = ch[0];
    }
    // path body = L0 → … → Lk = B
    let mut path = vec![b];
    while *path.last().unwrap() != body {
        match links[*path.last().unwrap()].parent {
            Some(p) => path.push(p),
            None => {
                return Err(ctx.err(
                    "base",
                    format!(
                        "`{name}` is a massless link of the base joint chain; re-root at a body"
                    ),
                ))
            }
        }
    }
    path.reverse();
    let k = path.len() - 1;
    // new frame of each path link, as a pose in its old frame
    let frames: Vec<Pose> = (0..=k)
        .map(|i| {
            if i < k {
                links[path[i + 1]].joint.origin
            } else {
                Pose {
                    rot: Pose::IDENTITY.rot,
                    pos: point,
                }
            }
        })
        .collect();

    let mut new = links.clone();
    let mut contacts = tree.contacts.clone();
    for (i, &li) in path.iter().enumerate() {
        let f = &frames[i];
        new[li].inertia = links[li].inertia.in_frame(f);
        for c in contacts.iter_mut().filter(|c| c.link == li) {
            c.point = f.apply_inverse(c.point);
        }
        let finv = f.inverse();
        for ch in children(li) {
            if !path.contains(&ch) {
                new[ch].joint.origin = finv.compose(&links[ch].joint.origin);
            }
        }
    }
    // the root chain's last joint now carries B; path joints are reversed
    new[b].joint = links[body].joint.clone();
    new[b].parent = links[body].parent;
    for i in 1..=k {
        let (child, parent) = (path[i - 1], path[i]);
        let mut j = links[parent].joint.clone();
        j.origin = frames[i].inverse();
        // Its coordinate is negated: so is its range.
        j.limits = j.limits.negated();
        if j.kind == JointKind::Fixed {
            j.actuated = false;
        }
        new[child].joint = j;
        new[child].parent = Some(parent);
    }

    // depth-first order from the roots, children in file order
    let mut order = Vec::with_capacity(new.len());
    let mut stack: Vec<usize> = (0..new.len())
        .filter(|&i| new[i].parent.is_none())
        .rev()
        .collect();
    while let Some(i) = stack.pop() {
        order.push(i);
        let mut ch: Vec<usize> = (0..new.len())
            .filter(|&j| new[j].parent == Some(i))
            .collect();
        ch.reverse();
        stack.extend(ch);
    }
    let links = reorder(&new, &mut contacts, &order);
    let paths = order.iter().map(|&i| tree.paths[i].clone()).collect();
    Ok(Tree {
        links,
        contacts,
        paths,
    })
}
