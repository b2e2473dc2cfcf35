//! The floating-base variant of a planar model: its root is set free in the plane by two
//! massless virtual links, x and y prismatic joints, before the root joint. With the root joint
//! a revolute (a pinned ankle), q becomes (x, y, q_pinned…): the same chain, free to fly.
//!
//! Walking needs both descriptions of one robot: pinned at the stance foot (single support is
//! an open chain) and free (the impact of the landing foot when the rear foot may leave the
//! ground, and the stance foot's reaction as a contact force). Generated from one YAML, they
//! cannot disagree.

use crate::error::ModelError;
use crate::model::{Inertia, Joint, JointKind, Link, Model, Pose};

/// Names of the two virtual joints (and links) the variant adds, in q order.
pub const BASE_JOINTS: [&str; 2] = ["base_x", "base_y"];

impl Model {
    /// The model with its single root link free in the plane: q = (x, y, q…), τ of the two new
    /// (passive) coordinates is a force on the base. The name gets the suffix `_floating`.
    pub fn with_floating_base(&self) -> Result<Model, ModelError> {
        let fail = |message: String| ModelError {
            file: self.source.clone(),
            line: 0,
            column: 0,
            field: "base".into(),
            message,
        };
        if !self.planar {
            return Err(fail(
                "a floating-base variant needs a planar model (spatial free-flyers are not supported)"
                    .into(),
            ));
        }
        let roots: Vec<&str> = self
            .links
            .iter()
            .filter(|l| l.parent.is_none())
            .map(|l| l.name.as_str())
            .collect();
        if roots.len() != 1 {
            return Err(fail(format!(
                "a floating-base variant needs exactly one link attached to the world (found {}: {})",
                roots.len(),
                roots.join(", ")
            )));
        }
        for name in BASE_JOINTS {
            if self.joint_names.iter().any(|j| j == name)
                || self.links.iter().any(|l| l.name == name)
            {
                return Err(fail(format!(
                    "the floating base adds a joint and a link `{name}`, which the model already has"
                )));
            }
        }
        let slide = |name: &str, axis: [f64; 3], parent: Option<usize>, index: usize| Link {
            name: name.to_string(),
            parent,
            joint: Joint {
                name: name.to_string(),
                kind: JointKind::Prismatic,
                origin: Pose::IDENTITY,
                axis,
                actuated: false,
                index: Some(index),
                limits: crate::model::Limits::NONE,
            },
            inertia: Inertia::ZERO,
        };
        let mut links = vec![
            slide(BASE_JOINTS[0], [1.0, 0.0, 0.0], None, 0),
            slide(BASE_JOINTS[1], [0.0, 1.0, 0.0], Some(0), 1),
        ];
        links.extend(self.links.iter().map(|l| {
            let mut l = l.clone();
            l.parent = Some(l.parent.map_or(1, |p| p + 2));
            l.joint.index = l.joint.index.map(|i| i + 2);
            l
        }));
        let mut contacts = self.contacts.clone();
        for c in &mut contacts {
            c.link += 2;
        }
        let mut joint_names: Vec<String> = BASE_JOINTS.iter().map(|s| s.to_string()).collect();
        joint_names.extend(self.joint_names.iter().cloned());
        Ok(Model {
            name: format!("{}_floating", self.name),
            links,
            contacts,
            nq: self.nq + 2,
            joint_names,
            // the relabelling is of the pinned robot's coordinates (the base x, y are not angles)
            leg_swap: None,
            ..self.clone()
        })
    }
}
