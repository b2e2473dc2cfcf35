//! YAML text → checked [`Model`]: the format's syntax (serde, errors located by
//! `locate.rs`), the tree's checks (`model.rs`), re-rooting (`reroot.rs`), welding and order,
//! then the numeric regularity of M(q) (with the runtime algorithms).

use crate::error::ModelError;
use crate::format::RawModel;
use crate::locate::Locations;
use crate::model::{check, finish, Ctx, JointKind, Model};
use crate::reroot;

impl Model {
    /// Parses and checks a model; `file` names the source in error messages.
    pub fn from_yaml(text: &str, file: &str) -> Result<Model, ModelError> {
        // limits first: serde_yaml's time grows with the square of the nesting depth
        let loc = Locations::index(text).map_err(|o| ModelError {
            file: file.to_string(),
            line: o.line,
            column: o.column,
            field: o.field,
            message: o.message,
        })?;
        let raw: RawModel = serde_yaml::from_str(text).map_err(|e| serde_error(e, file, &loc))?;
        let ctx = Ctx { file, loc: &loc };
        let tree = check(&raw, &ctx)?;
        let tree = match &raw.base {
            Some(b) => reroot::apply(tree, b, &ctx)?,
            None => tree,
        };
        let model = finish(tree, &raw, &ctx)?;
        check_regular(&model, &ctx)?;
        Ok(model)
    }
}

fn serde_error(e: serde_yaml::Error, file: &str, loc: &Locations) -> ModelError {
    let (line, column) = e
        .location()
        .map(|l| (l.line(), l.column()))
        .unwrap_or((0, 0));
    let mut msg = e.to_string();
    if let Some(i) = msg.rfind(" at line ") {
        msg.truncate(i);
    }
    // serde_yaml prefixes the path of the offending field (`links[1].joint: unknown field ..`)
    // when the error is below the top level; otherwise the index knows what is at the position
    // anything but a data error of serde's is libyaml refusing the syntax
    let data_errors = [
        "invalid type",
        "invalid value",
        "invalid length",
        "unknown variant",
        "unknown field",
        "missing field",
        "duplicate field",
        "recursion limit",
        "repetition limit",
    ];
    let syntax =
        !msg.contains(": ") || msg.contains("while scanning") || msg.contains("while parsing");
    if syntax && !data_errors.iter().any(|d| msg.contains(d)) {
        msg = format!("not valid YAML: {msg}");
    }
    let named = ["unknown field `", "missing field `", "duplicate field `"];
    let (mut field, message) = match msg.split_once(": ") {
        Some((p, m)) if !p.contains(' ') => (p.to_string(), m.to_string()),
        _ => {
            let of_mapping = named.iter().any(|n| msg.starts_with(n));
            (
                loc.path_at(line, column, of_mapping).unwrap_or_default(),
                msg,
            )
        }
    };
    // errors about a named field of a mapping name that field
    for what in named {
        if let Some(rest) = message.strip_prefix(what) {
            let name = match rest.split('`').next().unwrap_or("") {
                "" => "<empty key>",
                n => n,
            };
            if !field.ends_with(name) {
                field = if field.is_empty() {
                    name.to_string()
                } else {
                    format!("{field}.{name}")
                };
            }
        }
    }
    ModelError {
        file: file.to_string(),
        line,
        column,
        field,
        message,
    }
}

/// M(q) must be regular: every joint must move some mass. Checked structurally (a massless
/// subtree) and numerically at a few random configurations.
fn check_regular(model: &Model, ctx: &Ctx) -> Result<(), ModelError> {
    let field_of = |name: &str| -> String {
        ctx.loc
            .path_of_link(name)
            .unwrap_or_else(|| "links".to_string())
    };
    let n = model.links.len();
    let mut subtree_mass = vec![0.0; n];
    for i in (0..n).rev() {
        subtree_mass[i] += model.links[i].inertia.mass;
        if let Some(p) = model.links[i].parent {
            subtree_mass[p] += subtree_mass[i];
        }
    }
    for (i, l) in model.links.iter().enumerate() {
        let rot_inertia: f64 = (0..3).map(|k| l.inertia.icom[k][k]).sum();
        if subtree_mass[i] == 0.0 && (l.joint.kind == JointKind::Prismatic || rot_inertia == 0.0) {
            return Err(ctx.err(
                &field_of(&l.name),
                format!(
                    "joint `{}` moves no mass (link `{}` and everything beyond it are massless), so the mass matrix is singular",
                    l.joint.name, l.name
                ),
            ));
        }
    }
    if model.nq == 0 {
        return Ok(());
    }
    let mut rng = 0x2545F4914F6CDD1Du64;
    for _ in 0..3 {
        let q: Vec<f64> = (0..model.nq)
            .map(|_| {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                (rng >> 11) as f64 / (1u64 << 53) as f64 * 6.0 - 3.0
            })
            .collect();
        let qd: Vec<f64> = q.iter().map(|x| -x).collect();
        let m = crate::runtime::mass_matrix(model, &q);
        let h = crate::runtime::bias(model, &q, &qd);
        // huge (but finite) numbers can still overflow in the products of the algorithms
        let bad = (0..model.nq)
            .find(|&i| !h[i].is_finite() || (0..model.nq).any(|j| !m[(i, j)].is_finite()));
        if let Some(k) = bad {
            let link = model.link_of_dof(k);
            return Err(ctx.err(
                &field_of(&model.links[link].name),
                format!(
                    "the dynamics overflow: the mass matrix or bias forces of joint `{}` are not finite (at q = {q:?}); check the magnitudes of masses, lengths and inertias",
                    model.joint_names[k]
                ),
            ));
        }
        let scale = (0..model.nq)
            .map(|i| m[(i, i)])
            .fold(0.0, f64::max)
            .max(1e-300);
        // pivots of an unpivoted Cholesky name the first joint that adds no inertia
        let mut a = m.clone();
        for k in 0..model.nq {
            let d = a[(k, k)];
            if d <= 1e-12 * scale {
                let link = model.link_of_dof(k);
                return Err(ctx.err(
                    &field_of(&model.links[link].name),
                    format!(
                        "the mass matrix is singular: joint `{}` adds no inertia independent of the joints before it (at q = {:?})",
                        model.joint_names[k], q
                    ),
                ));
            }
            for i in k + 1..model.nq {
                let f = a[(i, k)] / d;
                for j in k..model.nq {
                    a[(i, j)] -= f * a[(k, j)];
                }
            }
        }
    }
    Ok(())
}
