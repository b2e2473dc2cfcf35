//! `biped dynamics`: evaluate a compiled model at given states and print JSON with the key names
//! of the conformance format (DESIGN.md §3).

use crate::DynamicsModel;
use serde::Deserialize;
use serde_json::{json, Map, Value};

/// One state to evaluate (the conformance `cases.json` entries and this command's own output are
/// accepted as they are; any other key is an error, so a misspelt `tua` is not silently τ = 0).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// The model the state is for (this command's output names it); must be the one evaluated.
    #[serde(default)]
    pub model: Option<String>,
    /// Expected values (conformance cases); not read here.
    #[serde(default)]
    pub expect: Option<Value>,
    /// The joint order of q, q̇, τ (conformance cases); must be the model's.
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// A case's name or comment (conformance cases); not read here.
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub comment: Option<String>,
    pub q: Vec<f64>,
    #[serde(default)]
    pub qd: Option<Vec<f64>>,
    #[serde(default)]
    pub tau: Option<Vec<f64>>,
    /// Contacts held for the contact algorithm and the impact (default: all that can move).
    #[serde(default)]
    pub active: Option<Vec<String>>,
}

fn vec_json(v: &nalgebra::DVector<f64>) -> Value {
    json!(v.iter().copied().collect::<Vec<f64>>())
}

fn mat_json(m: &nalgebra::DMatrix<f64>) -> Value {
    json!((0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect::<Vec<f64>>())
        .collect::<Vec<_>>())
}

/// q̇, τ and the active contacts of a checked state.
pub type Checked = (Vec<f64>, Vec<f64>, Vec<bool>);

/// Checks lengths and names; the message says which field is wrong.
pub fn validate(model: &dyn DynamicsModel, s: &State, what: &str) -> Result<Checked, String> {
    let n = model.nq();
    if let Some(m) = &s.model {
        if m != model.name() {
            return Err(format!(
                "{what}: the state is for model `{m}`, not `{}` (choose it with --model)",
                model.name()
            ));
        }
    }
    if let Some(j) = &s.joints {
        if j.iter()
            .map(String::as_str)
            .ne(model.joint_names().iter().copied())
        {
            return Err(format!(
                "{what}: `joints` is [{}], model `{}` numbers its joints [{}]",
                j.join(", "),
                model.name(),
                model.joint_names().join(", ")
            ));
        }
    }
    let check = |name: &str, v: &[f64]| -> Result<(), String> {
        if v.len() != n {
            return Err(format!(
                "{what}: `{name}` has {} entries, model `{}` has {n} joints ({})",
                v.len(),
                model.name(),
                model.joint_names().join(", ")
            ));
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(format!("{what}: `{name}` holds a non-finite value {x}"));
        }
        Ok(())
    };
    check("q", &s.q)?;
    let qd = s.qd.clone().unwrap_or_else(|| vec![0.0; n]);
    check("qd", &qd)?;
    let tau = s.tau.clone().unwrap_or_else(|| vec![0.0; n]);
    check("tau", &tau)?;
    let names = model.contact_names();
    let active = match &s.active {
        // default: every contact that can move (one fixed to the world, such as the stance foot
        // of a pinned biped, would make the contact algorithm degenerate)
        None => model
            .contact_jacobians(&s.q)
            .iter()
            .map(|j| j.amax() > 0.0)
            .collect(),
        Some(list) => {
            let mut a = vec![false; names.len()];
            for c in list {
                match names.iter().position(|n| n == c) {
                    Some(i) => a[i] = true,
                    None => {
                        return Err(format!(
                            "{what}: unknown contact `{c}` (model `{}` has: {})",
                            model.name(),
                            names.join(", ")
                        ))
                    }
                }
            }
            a
        }
    };
    Ok((qd, tau, active))
}

/// Everything the model computes at one state, as JSON.
pub fn evaluate(model: &dyn DynamicsModel, s: &State, what: &str) -> Result<Value, String> {
    let (qd, tau, active) = validate(model, s, what)?;
    let q = &s.q;
    let mut out = Map::new();
    out.insert("mass_matrix".into(), mat_json(&model.mass_matrix(q)));
    out.insert("bias".into(), vec_json(&model.bias(q, &qd)));
    out.insert("qdd".into(), vec_json(&model.aba(q, &qd, &tau)));
    out.insert("kinetic_energy".into(), json!(model.kinetic_energy(q, &qd)));
    out.insert("potential_energy".into(), json!(model.potential_energy(q)));
    out.insert("center_of_mass".into(), vec_json(&model.center_of_mass(q)));
    if let Some((_, d)) = model.aba_derivatives(q, &qd, &tau) {
        out.insert(
            "qdd_jacobian".into(),
            json!({ "q": mat_json(&d[0]), "qd": mat_json(&d[1]), "tau": mat_json(&d[2]) }),
        );
    }
    let names = model.contact_names();
    if !names.is_empty() {
        let pos = model.contact_positions(q);
        let jac = model.contact_jacobians(q);
        let drift = model.contact_drifts(q, &qd);
        let mut contacts = Map::new();
        for (i, n) in names.iter().enumerate() {
            contacts.insert(n.to_string(), json!({ "position": vec_json(&pos[i]), "jacobian": mat_json(&jac[i]), "drift": vec_json(&drift[i]) }));
        }
        out.insert("contacts".into(), Value::Object(contacts));
        let active_names: Vec<&str> = names
            .iter()
            .zip(&active)
            .filter(|(_, a)| **a)
            .map(|(n, _)| *n)
            .collect();
        let pick = |f: &[nalgebra::DVector<f64>]| -> Value {
            json!(f
                .iter()
                .zip(&active)
                .filter(|(_, a)| **a)
                .map(|(v, _)| vec_json(v))
                .collect::<Vec<_>>())
        };
        out.insert(
            "constrained".into(),
            match model.constrained_dynamics(q, &qd, &tau, &active) {
                Some((qdd, f)) => json!({ "active": active_names, "qdd": vec_json(&qdd), "forces": pick(&f) }),
                None => json!({ "active": active_names, "error": "the active contacts are degenerate (Ω = J M⁻¹ Jᵀ is singular)" }),
            },
        );
        out.insert(
            "impact".into(),
            match model.impulse(q, &qd, &active) {
                Some((qdp, l)) => json!({ "active": active_names, "qd_plus": vec_json(&qdp), "impulse": pick(&l) }),
                None => json!({ "active": active_names, "error": "the active contacts are degenerate (Ω = J M⁻¹ Jᵀ is singular)" }),
            },
        );
    }
    let expect = Value::Object(out);
    // serde_json writes a non-finite number as `null`: name the first one instead
    if let Some(at) = first_null(&expect, "expect") {
        return Err(format!(
            "{what}: `{at}` is not finite at this state (the dynamics overflow for |q̇| up to {:e}, |τ| up to {:e})",
            qd.iter().fold(0.0f64, |m, x| m.max(x.abs())),
            tau.iter().fold(0.0f64, |m, x| m.max(x.abs())),
        ));
    }
    Ok(json!({ "model": model.name(), "q": q, "qd": qd, "tau": tau, "expect": expect }))
}

/// The path of the first `null` in `v`: where a computed number was not finite.
fn first_null(v: &Value, path: &str) -> Option<String> {
    match v {
        Value::Null => Some(path.to_string()),
        Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| first_null(x, &format!("{path}[{i}]"))),
        Value::Object(o) => o
            .iter()
            .find_map(|(k, x)| first_null(x, &format!("{path}.{k}"))),
        _ => None,
    }
}
