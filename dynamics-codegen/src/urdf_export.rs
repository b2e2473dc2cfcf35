//! A checked model as URDF (`dynamics-codegen export-urdf MODEL.yaml`), for the tools that read
//! URDF and not this generator's YAML: Pinocchio in `scripts/pinocchio_bench.sh` times the same
//! biped and chains as `cargo bench`.
//!
//! The world is turned so that gravity points along −z (URDF readers assume it; Pinocchio's
//! default is (0, 0, −9.81)): the root joints' origins carry that turn, so every joint-space
//! quantity (M, h, q̈, the energies) is the model's own, provided |g| = 9.81 (URDF has no
//! gravity; a different magnitude is noted in a comment). Each contact point becomes a massless
//! link on a fixed joint, named after the contact, so that a reader has a frame there
//! (re-import with `--contacts NAME,…`). A joint without limits carries ±1e9: URDF requires a
//! `<limit>`, and its `continuous` joint is a unit-circle joint to its readers. URDF cannot
//! say that a joint is passive (the bipeds' ankle): every exported joint is an ordinary one.

use crate::model::{JointKind, Model, Pose};
use crate::spatial::{cross, dot3, mat_mul};
use std::fmt::Write;

/// The magnitude URDF readers assume (URDF has no gravity element).
pub const STANDARD_GRAVITY: f64 = 9.81;

/// The URDF text of `model`: one `<link>` per link and contact point, one `<joint>` per joint.
pub fn to_urdf(model: &Model) -> String {
    let turn = gravity_down(model.gravity);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- {} from {} by dynamics-codegen {}: gravity turned to -z -->",
        model.name,
        model.source,
        env!("CARGO_PKG_VERSION")
    );
    let g_norm = dot3(model.gravity, model.gravity).sqrt();
    if (g_norm - STANDARD_GRAVITY).abs() > 1e-12 {
        let _ = writeln!(
            s,
            "<!-- gravity is {g_norm} m/s^2 here: URDF cannot say so, its readers assume 9.81 -->"
        );
    }
    let _ = writeln!(s, "<robot name=\"{}\">", model.name);
    let _ = writeln!(s, "  <link name=\"world\"/>");
    for link in &model.links {
        let i = &link.inertia;
        let mut m = i.icom;
        if model.planar {
            // A planar model's links turn only about z, so its joint-space dynamics read I_zz
            // alone (its other entries may be absent, or no 3-D body's, after welding): a flat
            // disc's (I_zz / 2 in the plane) gives a reader expecting a 3-D inertia a physical
            // one with the same planar motion.
            let izz = m[2][2];
            m = [
                [0.5 * izz, 0.0, 0.0],
                [0.0, 0.5 * izz, 0.0],
                [0.0, 0.0, izz],
            ];
        }
        let _ = writeln!(s, "  <link name=\"{}\">", link.name);
        let _ = writeln!(s, "    <inertial>");
        let _ = writeln!(s, "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>", v3(i.com));
        let _ = writeln!(s, "      <mass value=\"{}\"/>", f(i.mass));
        let _ = writeln!(
            s,
            "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
            f(m[0][0]),
            f(m[0][1]),
            f(m[0][2]),
            f(m[1][1]),
            f(m[1][2]),
            f(m[2][2])
        );
        let _ = writeln!(s, "    </inertial>");
        let _ = writeln!(s, "  </link>");
        let j = &link.joint;
        let (parent, origin) = match link.parent {
            Some(p) => (model.links[p].name.as_str(), j.origin),
            None => ("world", turn.compose(&j.origin)),
        };
        // Never `continuous`: readers make that a unit-circle joint (Pinocchio's RUBZ, with
        // q = (cos θ, sin θ)), not the model's one angle.
        let kind = match j.kind {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        };
        let _ = writeln!(s, "  <joint name=\"{}\" type=\"{kind}\">", j.name);
        let _ = writeln!(s, "    <parent link=\"{parent}\"/>");
        let _ = writeln!(s, "    <child link=\"{}\"/>", link.name);
        let _ = writeln!(s, "    {}", origin_tag(&origin));
        if j.kind != JointKind::Fixed {
            let _ = writeln!(s, "    <axis xyz=\"{}\"/>", v3(j.axis));
            let finite = |v: f64, default: f64| if v.is_finite() { v } else { default };
            let effort = finite(j.limits.effort, 1e9);
            let velocity = finite(j.limits.velocity, 1e9);
            let _ = writeln!(
                s,
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
                f(finite(j.limits.lower, -1e9)),
                f(finite(j.limits.upper, 1e9)),
                f(effort),
                f(velocity)
            );
        }
        let _ = writeln!(s, "  </joint>");
    }
    for c in &model.contacts {
        let at = Pose {
            pos: c.point,
            ..Pose::IDENTITY
        };
        let _ = writeln!(s, "  <link name=\"{}\"/>", c.name);
        let _ = writeln!(s, "  <joint name=\"{}_frame\" type=\"fixed\">", c.name);
        let _ = writeln!(s, "    <parent link=\"{}\"/>", model.links[c.link].name);
        let _ = writeln!(s, "    <child link=\"{}\"/>", c.name);
        let _ = writeln!(s, "    {}", origin_tag(&at));
        let _ = writeln!(s, "  </joint>");
    }
    let _ = writeln!(s, "</robot>");
    s
}

/// The turn of the world that takes the model's gravity to −z (the identity without gravity).
fn gravity_down(g: [f64; 3]) -> Pose {
    let norm = dot3(g, g).sqrt();
    if norm == 0.0 {
        return Pose::IDENTITY;
    }
    let a = g.map(|x| x / norm);
    let b = [0.0, 0.0, -1.0];
    let cos = dot3(a, b);
    if cos < -1.0 + 1e-12 {
        // Gravity along +z: half a turn about x.
        return Pose {
            rot: [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
            pos: [0.0; 3],
        };
    }
    // Rodrigues' formula for the turn a → b: R = I + [v]× + [v]×² / (1 + cos), v = a × b.
    let v = cross(a, b);
    let k = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    let k2 = mat_mul(&k, &k);
    let rot = std::array::from_fn(|r| {
        std::array::from_fn(|c| (if r == c { 1.0 } else { 0.0 }) + k[r][c] + k2[r][c] / (1.0 + cos))
    });
    Pose { rot, pos: [0.0; 3] }
}

/// `<origin xyz rpy>` with URDF's R = Rz(yaw) Ry(pitch) Rx(roll).
fn origin_tag(p: &Pose) -> String {
    let r = &p.rot;
    let cos_pitch = (r[2][1] * r[2][1] + r[2][2] * r[2][2]).sqrt();
    let pitch = (-r[2][0]).atan2(cos_pitch);
    let (roll, yaw) = if cos_pitch > 1e-12 {
        (r[2][1].atan2(r[2][2]), r[1][0].atan2(r[0][0]))
    } else {
        // Pitch ±π/2: only roll ∓ yaw is defined; put it all in yaw.
        (0.0, (-r[0][1]).atan2(r[1][1]))
    };
    format!(
        "<origin xyz=\"{}\" rpy=\"{} {} {}\"/>",
        v3(p.pos),
        f(roll),
        f(pitch),
        f(yaw)
    )
}

/// Shortest text that reads back to the same f64.
fn f(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{v:?}")
}

fn v3(v: [f64; 3]) -> String {
    format!("{} {} {}", f(v[0]), f(v[1]), f(v[2]))
}
