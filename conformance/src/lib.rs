//! The conformance checker (DESIGN.md §3): a case's `cases.json` against a generated module,
//! every quantity compared with the function users call — `aba_derivatives` for
//! `qdd_jacobian` — with |got − want| ≤ 1e-9 · max(1, largest |want| of that quantity).
//! Finite differences of `aba` are reported beside it as a cross-check, never compared.
//!
//! Each case is compiled as a crate of its own (see `tests/conformance.rs` of the workspace),
//! whose `main` is [`main`]: `case_binary CASES.json CASE_NAME` prints a [`Report`] as JSON.

use dynamics_model::DynamicsModel;
use nalgebra::DVector;
use serde_json::{json, Value};

pub const TOL: f64 = 1e-9;

/// What was verified in one case directory.
#[derive(Debug, Default, Clone, serde::Serialize, serde::Deserialize)]
pub struct Report {
    pub case: String,
    /// Quantities compared (a matrix counts once).
    pub checked: usize,
    /// Largest |got − want| / max(1, max |want|) over them.
    pub worst_relative: f64,
    /// Where it was reached.
    pub worst_at: String,
    /// Largest relative difference between `aba_derivatives` and central differences of `aba`
    /// (reported, not compared); `None` when no case has a `qdd_jacobian`.
    pub finite_difference_cross_check: Option<f64>,
    pub failures: Vec<String>,
}

/// The numbers of a JSON value (a number or nested lists of them), or why not.
fn numbers(v: &Value) -> Result<Vec<f64>, String> {
    match v {
        Value::Number(n) => n
            .as_f64()
            .map(|x| vec![x])
            .ok_or_else(|| format!("{n} is not a number")),
        Value::Array(a) => Ok(a
            .iter()
            .map(numbers)
            .collect::<Result<Vec<_>, _>>()?
            .concat()),
        _ => Err(format!("expected numbers, got {v}")),
    }
}

struct Checker {
    report: Report,
}

impl Checker {
    fn quantity(&mut self, what: &str, got: &[f64], want: &Value) {
        let want = match numbers(want) {
            Ok(w) => w,
            Err(e) => {
                self.report.failures.push(format!("{what}: {e}"));
                return;
            }
        };
        self.report.checked += 1;
        if got.len() != want.len() {
            self.report.failures.push(format!(
                "{what}: {} values, expected {}",
                got.len(),
                want.len()
            ));
            return;
        }
        let scale = want.iter().fold(1.0f64, |a, x| a.max(x.abs()));
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            let rel = if g.is_finite() {
                (g - w).abs() / scale
            } else {
                f64::INFINITY
            };
            if rel > self.report.worst_relative {
                self.report.worst_relative = rel;
                self.report.worst_at = format!("{what}[{i}]");
            }
        }
        if let Some((i, (g, w))) = got
            .iter()
            .zip(&want)
            .enumerate()
            .find(|(_, (g, w))| (*g - *w).abs() > TOL * scale || !g.is_finite())
        {
            self.report.failures.push(format!(
                "{what}[{i}]: got {g:e}, expected {w:e} (tolerance {:e})",
                TOL * scale
            ));
        }
    }
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|r| m.row(r).iter().copied().collect::<Vec<_>>())
        .collect()
}

/// ∂q̈/∂x of the generated forward dynamics by Richardson-extrapolated central differences
/// (error O(h⁶)), column by column: the cross-check beside `aba_derivatives`.
fn qdd_jacobian_by_differences(
    m: &dyn DynamicsModel,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    wrt: usize,
) -> nalgebra::DMatrix<f64> {
    let n = m.nq();
    let f = |x: &[Vec<f64>; 3]| m.aba(&x[0], &x[1], &x[2]);
    let mut cols = Vec::new();
    for k in 0..n {
        let d = |h: f64| -> DVector<f64> {
            let mut p = [q.to_vec(), qd.to_vec(), tau.to_vec()];
            let mut mi = p.clone();
            p[wrt][k] += h;
            mi[wrt][k] -= h;
            (f(&p) - f(&mi)) / (2.0 * h)
        };
        let h = 1e-2 * (1.0 + [q, qd, tau][wrt][k].abs());
        let (d1, d2, d3) = (d(h), d(h / 2.0), d(h / 4.0));
        let r1 = (&d2 * 4.0 - &d1) / 3.0;
        let r2 = (&d3 * 4.0 - &d2) / 3.0;
        cols.push((&r2 * 16.0 - &r1) / 15.0);
    }
    if cols.is_empty() {
        return nalgebra::DMatrix::zeros(0, 0); // a model without joints
    }
    nalgebra::DMatrix::from_columns(&cols)
}

/// The joint order of a case: the model's, or the one its `joints` key names (a case made by
/// another tool, from a URDF say, may number the joints differently).
struct Joints {
    /// `perm[k]`: the model's index of the case's joint k; `None` for the model's own order.
    perm: Option<Vec<usize>>,
}

impl Joints {
    fn of(m: &dyn DynamicsModel, joints: Option<&Value>) -> Result<Joints, String> {
        let Some(v) = joints else {
            return Ok(Joints { perm: None });
        };
        let names: Vec<&str> = v
            .as_array()
            .map(|a| a.iter().filter_map(|x| x.as_str()).collect())
            .unwrap_or_default();
        let model = m.joint_names();
        let mut perm = Vec::new();
        for n in &names {
            match model.iter().position(|j| j == n) {
                Some(k) if !perm.contains(&k) => perm.push(k),
                Some(_) => return Err(format!("joint `{n}` named twice")),
                None => {
                    return Err(format!(
                        "no joint `{n}` in the model (it has: {})",
                        model.join(", ")
                    ))
                }
            }
        }
        if perm.len() != model.len() {
            return Err(format!(
                "names {} joints, the model has {} ({})",
                perm.len(),
                model.len(),
                model.join(", ")
            ));
        }
        let identity = perm.iter().enumerate().all(|(k, &p)| k == p);
        Ok(Joints {
            perm: (!identity).then_some(perm),
        })
    }

    /// A vector over the case's joints, in the model's order.
    fn input(&self, v: &[f64]) -> Vec<f64> {
        match &self.perm {
            None => v.to_vec(),
            Some(p) => {
                let mut out = vec![0.0; v.len()];
                for (k, &pk) in p.iter().enumerate() {
                    out[pk] = v[k];
                }
                out
            }
        }
    }

    /// A vector over the model's joints, in the case's order.
    fn vector(&self, v: &[f64]) -> Vec<f64> {
        match &self.perm {
            None => v.to_vec(),
            Some(p) => p.iter().map(|&pk| v[pk]).collect(),
        }
    }

    /// A matrix, row-major, in the case's order: its first `joint_rows` rows and (if
    /// `joint_cols`) its columns are over joints.
    fn matrix(&self, a: &nalgebra::DMatrix<f64>, joint_rows: usize, joint_cols: bool) -> Vec<f64> {
        let Some(p) = &self.perm else {
            return rows(a);
        };
        let r = |i: usize| if i < joint_rows { p[i] } else { i };
        let c = |j: usize| if joint_cols { p[j] } else { j };
        (0..a.nrows())
            .flat_map(|i| (0..a.ncols()).map(move |j| a[(r(i), c(j))]))
            .collect()
    }
}

/// Keys a case may hold, by place (DESIGN §3, and what `biped dynamics` prints): a misspelt key
/// would otherwise leave its quantity silently unchecked.
fn unknown_keys(case: &Value, at: &str) -> Vec<String> {
    const CASE: &[&str] = &[
        "joints", "q", "qd", "tau", "expect", "model", "name", "comment",
    ];
    const EXPECT: &[&str] = &[
        "mass_matrix",
        "bias",
        "qdd",
        "kinetic_energy",
        "potential_energy",
        "center_of_mass",
        "contacts",
        "constrained",
        "impact",
        "qdd_jacobian",
        "constrained_jacobian",
        "impact_jacobian",
    ];
    let mut bad = Vec::new();
    let mut check = |v: Option<&Value>, allowed: &[&str], path: &str| {
        if let Some(Value::Object(o)) = v {
            for k in o.keys().filter(|k| !allowed.contains(&k.as_str())) {
                bad.push(format!(
                    "{at}{path}: unknown key `{k}` (expected one of {})",
                    allowed.join(", ")
                ));
            }
        }
    };
    check(Some(case), CASE, "");
    let expect = case.get("expect");
    check(expect, EXPECT, ".expect");
    if let Some(e) = expect {
        check(
            e.get("constrained"),
            &["active", "qdd", "forces", "error"],
            ".expect.constrained",
        );
        check(
            e.get("impact"),
            &["active", "qd_plus", "impulse", "error"],
            ".expect.impact",
        );
        check(
            e.get("qdd_jacobian"),
            &["q", "qd", "tau"],
            ".expect.qdd_jacobian",
        );
        if let Some(Value::Object(cs)) = e.get("contacts") {
            for (c, v) in cs {
                check(
                    Some(v),
                    &["position", "jacobian", "drift"],
                    &format!(".expect.contacts.{c}"),
                );
            }
        }
    }
    bad
}

fn check_case(ch: &mut Checker, m: &dyn DynamicsModel, name: &str, i: usize, case: &Value) {
    let unknown = unknown_keys(case, &format!("{name}[{i}]"));
    if !unknown.is_empty() {
        ch.report.failures.extend(unknown);
        return;
    }
    let get = |k: &str| -> Option<Result<Vec<f64>, String>> { case.get(k).map(numbers) };
    let n = m.nq();
    let field = |k: &str| -> Result<Option<Vec<f64>>, String> {
        get(k)
            .transpose()
            .map_err(|e| format!("{name}[{i}].{k}: {e}"))
    };
    let (q, qd, tau) = match (field("q"), field("qd"), field("tau")) {
        (Ok(Some(q)), Ok(qd), Ok(tau)) => (q, qd, tau),
        (Ok(None), ..) => {
            ch.report
                .failures
                .push(format!("{name}[{i}]: the case has no `q`"));
            return;
        }
        (Err(e), ..) | (_, Err(e), _) | (.., Err(e)) => {
            ch.report.failures.push(e);
            return;
        }
    };
    let qd = qd.unwrap_or_else(|| vec![0.0; n]);
    let tau = tau.unwrap_or_else(|| vec![0.0; n]);
    if q.len() != n || qd.len() != n || tau.len() != n {
        ch.report.failures.push(format!(
            "{name}[{i}]: q/qd/tau need {n} entries (joints: {})",
            m.joint_names().join(", ")
        ));
        return;
    }
    let order = match Joints::of(m, case.get("joints")) {
        Ok(o) => o,
        Err(e) => {
            ch.report.failures.push(format!("{name}[{i}].joints: {e}"));
            return;
        }
    };
    let (q, qd, tau) = (order.input(&q), order.input(&qd), order.input(&tau));
    let Some(expect) = case.get("expect") else {
        return;
    };
    let at = |k: &str| format!("{name}[{i}].{k}");
    if let Some(w) = expect.get("mass_matrix") {
        ch.quantity(
            &at("mass_matrix"),
            &order.matrix(&m.mass_matrix(&q), n, true),
            w,
        );
    }
    if let Some(w) = expect.get("bias") {
        ch.quantity(&at("bias"), &order.vector(m.bias(&q, &qd).as_slice()), w);
    }
    if let Some(w) = expect.get("qdd") {
        ch.quantity(
            &at("qdd"),
            &order.vector(m.aba(&q, &qd, &tau).as_slice()),
            w,
        );
    }
    if let Some(w) = expect.get("kinetic_energy") {
        ch.quantity(&at("kinetic_energy"), &[m.kinetic_energy(&q, &qd)], w);
    }
    if let Some(w) = expect.get("potential_energy") {
        ch.quantity(&at("potential_energy"), &[m.potential_energy(&q)], w);
    }
    if let Some(w) = expect.get("center_of_mass") {
        ch.quantity(&at("center_of_mass"), m.center_of_mass(&q).as_slice(), w);
    }
    let names = m.contact_names();
    if let Some(Value::Object(cs)) = expect.get("contacts") {
        let (pos, jac, drift) = (
            m.contact_positions(&q),
            m.contact_jacobians(&q),
            m.contact_drifts(&q, &qd),
        );
        for (cname, want) in cs {
            let Some(c) = names.iter().position(|x| x == cname) else {
                ch.report.failures.push(format!(
                    "{}: no contact `{cname}` in the model",
                    at("contacts")
                ));
                continue;
            };
            if let Some(w) = want.get("position") {
                ch.quantity(
                    &at(&format!("contacts.{cname}.position")),
                    pos[c].as_slice(),
                    w,
                );
            }
            if let Some(w) = want.get("jacobian") {
                ch.quantity(
                    &at(&format!("contacts.{cname}.jacobian")),
                    &order.matrix(&jac[c], 0, true),
                    w,
                );
            }
            if let Some(w) = want.get("drift") {
                ch.quantity(
                    &at(&format!("contacts.{cname}.drift")),
                    drift[c].as_slice(),
                    w,
                );
            }
        }
    }
    for (key, is_impact) in [("constrained", false), ("impact", true)] {
        let Some(want) = expect.get(key) else {
            continue;
        };
        let list: Vec<String> = want
            .get("active")
            .and_then(|a| a.as_array())
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str().map(String::from))
                    .collect()
            })
            .unwrap_or_default();
        let mut active = vec![false; names.len()];
        for a in &list {
            match names.iter().position(|x| x == a) {
                Some(c) => active[c] = true,
                None => ch.report.failures.push(format!(
                    "{}: unknown contact `{a}` (the model has: {})",
                    at(key),
                    names.join(", ")
                )),
            }
        }
        let result = if is_impact {
            m.impulse(&q, &qd, &active)
        } else {
            m.constrained_dynamics(&q, &qd, &tau, &active)
        };
        let Some((x, f)) = result else {
            ch.report.failures.push(format!(
                "{}: the generated code found the active set degenerate",
                at(key)
            ));
            continue;
        };
        let (xk, fk) = if is_impact {
            ("qd_plus", "impulse")
        } else {
            ("qdd", "forces")
        };
        if let Some(w) = want.get(xk) {
            ch.quantity(&at(&format!("{key}.{xk}")), &order.vector(x.as_slice()), w);
        }
        if let Some(w) = want.get(fk) {
            let got: Vec<f64> = list
                .iter()
                .filter_map(|a| names.iter().position(|x| x == a))
                .flat_map(|c| f[c].as_slice().to_vec())
                .collect();
            ch.quantity(&at(&format!("{key}.{fk}")), &got, w);
        }
    }
    for (key, is_impact) in [("constrained_jacobian", false), ("impact_jacobian", true)] {
        let Some(want) = expect.get(key) else {
            continue;
        };
        // the active set is the one of `constrained` / `impact` in the same case
        let base = if is_impact { "impact" } else { "constrained" };
        let list: Vec<&str> = expect
            .get(base)
            .and_then(|b| b.get("active"))
            .and_then(|a| a.as_array())
            .map(|a| a.iter().filter_map(|x| x.as_str()).collect())
            .unwrap_or_default();
        let active: Vec<bool> = names.iter().map(|c| list.contains(c)).collect();
        let derivatives = if is_impact {
            m.impulse_derivatives(&q, &qd, &active)
        } else {
            m.constrained_dynamics_derivatives(&q, &qd, &tau, &active)
        };
        let Some((_, _, dx, df)) = derivatives else {
            ch.report.failures.push(format!(
                "{}: no derivatives to check (generated without them, or the active set `{}` is degenerate; it is `{base}.active`)",
                at(key),
                list.join(", ")
            ));
            continue;
        };
        let dim = m.dim();
        // rows of the active contacts in the stacked forces
        let force_rows: Vec<usize> = list
            .iter()
            .filter_map(|a| names.iter().position(|x| x == a))
            .flat_map(|c| c * dim..(c + 1) * dim)
            .collect();
        let wrt: &[&str] = if is_impact {
            &["q", "qd"]
        } else {
            &["q", "qd", "tau"]
        };
        for (k, w) in wrt.iter().enumerate() {
            let Some(wk) = want.get(*w) else { continue };
            // [∂x/∂w; ∂f_active/∂w], joints in the file's order
            let fa =
                nalgebra::DMatrix::from_fn(force_rows.len(), n, |r, c| df[k][(force_rows[r], c)]);
            let mut got = order.matrix(&dx[k], n, true);
            got.extend(order.matrix(&fa, 0, true));
            ch.quantity(&at(&format!("{key}.{w}")), &got, wk);
        }
    }
    if let Some(w) = expect.get("qdd_jacobian") {
        let Some((_, d)) = m.aba_derivatives(&q, &qd, &tau) else {
            ch.report.failures.push(format!(
                "{}: the module was generated without derivatives, so there is no aba_derivatives to check",
                at("qdd_jacobian")
            ));
            return;
        };
        for (k, wrt) in [("q", 0), ("qd", 1), ("tau", 2)] {
            let generated = order.matrix(&d[wrt], n, true);
            let differences =
                order.matrix(&qdd_jacobian_by_differences(m, &q, &qd, &tau, wrt), n, true);
            let scale = generated.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            let cross = generated
                .iter()
                .zip(&differences)
                .fold(0.0f64, |a, (g, f)| a.max((g - f).abs() / scale));
            ch.report.finite_difference_cross_check = Some(
                ch.report
                    .finite_difference_cross_check
                    .unwrap_or(0.0)
                    .max(cross),
            );
            if let Some(wk) = w.get(k) {
                ch.quantity(&at(&format!("qdd_jacobian.{k}")), &generated, wk);
            }
        }
    }
}

/// Checks every case of a `cases.json` text against `model`; `case` names the directory.
pub fn check(model: &dyn DynamicsModel, case: &str, text: &str) -> Report {
    let mut ch = Checker {
        report: Report {
            case: case.to_string(),
            ..Default::default()
        },
    };
    let cases: Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(e) => {
            ch.report.failures.push(format!(
                "{case}/cases.json:{}:{}: {e}",
                e.line(),
                e.column()
            ));
            return ch.report;
        }
    };
    let Some(list) = cases.as_array() else {
        ch.report
            .failures
            .push(format!("{case}/cases.json: expected a list of cases"));
        return ch.report;
    };
    for (i, c) in list.iter().enumerate() {
        check_case(&mut ch, model, case, i, c);
    }
    ch.report
}

/// The `main` of a compiled case: `BINARY CASES.json CASE_NAME` prints the [`Report`] as JSON
/// on standard output (failures are in the report; the exit code is 0 once it is printed).
pub fn main(model: &dyn DynamicsModel) -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let (Some(path), Some(case)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: {} CASES.json CASE_NAME", args[0]);
        return std::process::ExitCode::from(2);
    };
    let report = match std::fs::read_to_string(path) {
        Ok(text) => check(model, case, &text),
        Err(e) => Report {
            case: case.clone(),
            failures: vec![format!("{path}: {e}")],
            ..Default::default()
        },
    };
    println!("{}", json!(report));
    std::process::ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn misspelt_keys_are_failures_not_skipped_checks() {
        let case: Value = serde_json::from_str(
            r#"{"q": [0, 0], "tua": [1, 1], "expect": {"mass_matrx": [[1]], "impact": {"qd_pls": []},
                "contacts": {"tip": {"positon": [0, 0]}}}}"#,
        )
        .unwrap();
        let bad = unknown_keys(&case, "c[0]");
        assert_eq!(bad.len(), 4, "{bad:#?}");
        assert!(bad[0].contains("c[0]: unknown key `tua`"));
        let good: Value = serde_json::from_str(
            r#"{"q": [0], "model": "m", "expect": {"center_of_mass": [0, 0]}}"#,
        )
        .unwrap();
        assert!(unknown_keys(&good, "c[0]").is_empty());
    }
}
