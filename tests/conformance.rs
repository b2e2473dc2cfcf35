//! The conformance harness (DESIGN.md §3): every `tests/conformance/<case>/` and every case of
//! `$BIPED_CONFORMANCE_DIR` is compiled by build.rs through the same path as `models/`, and the
//! generated code is checked against the case's `cases.json`:
//! |got − want| ≤ 1e-9 · max(1, largest |want| of that quantity).
//!
//! Run your own cases: `BIPED_CONFORMANCE_DIR=/path/to/cases cargo test --release --test conformance`.

use biped::DynamicsModel;
use nalgebra::DVector;
use serde_json::Value;
use std::path::{Path, PathBuf};

const TOL: f64 = 1e-9;

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Number(n) => vec![n.as_f64().unwrap()],
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        _ => panic!("expected numbers, got {v}"),
    }
}

struct Checker {
    failures: Vec<String>,
    checked: usize,
}

impl Checker {
    fn quantity(&mut self, what: &str, got: &[f64], want: &Value) {
        let want = numbers(want);
        self.checked += 1;
        if got.len() != want.len() {
            self.failures.push(format!(
                "{what}: {} values, expected {}",
                got.len(),
                want.len()
            ));
            return;
        }
        let scale = want.iter().fold(1.0f64, |a, x| a.max(x.abs()));
        if let Some((i, (g, w))) = got
            .iter()
            .zip(&want)
            .enumerate()
            .find(|(_, (g, w))| (*g - *w).abs() > TOL * scale || !g.is_finite())
        {
            self.failures.push(format!(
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
/// (for modules generated without derivatives)
/// (error O(h⁶)), column by column.
fn qdd_jacobian(m: &dyn DynamicsModel, q: &[f64], qd: &[f64], tau: &[f64], wrt: usize) -> Vec<f64> {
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
    (0..n)
        .flat_map(|i| cols.iter().map(move |c| c[i]).collect::<Vec<_>>())
        .collect()
}

/// Keys a case may hold, by place (DESIGN §3, and what `biped dynamics` prints): a misspelt key
/// would otherwise leave its quantity silently unchecked.
fn unknown_keys(case: &Value, at: &str) -> Vec<String> {
    const CASE: &[&str] = &["q", "qd", "tau", "expect", "model", "name", "comment"];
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
        ch.failures.extend(unknown);
        return;
    }
    let get = |k: &str| -> Option<Vec<f64>> { case.get(k).map(numbers) };
    let n = m.nq();
    let q = get("q").expect("case has q");
    let qd = get("qd").unwrap_or_else(|| vec![0.0; n]);
    let tau = get("tau").unwrap_or_else(|| vec![0.0; n]);
    if q.len() != n || qd.len() != n || tau.len() != n {
        ch.failures.push(format!(
            "{name}[{i}]: q/qd/tau need {n} entries (joints: {})",
            m.joint_names().join(", ")
        ));
        return;
    }
    let Some(expect) = case.get("expect") else {
        return;
    };
    let at = |k: &str| format!("{name}[{i}].{k}");
    if let Some(w) = expect.get("mass_matrix") {
        ch.quantity(&at("mass_matrix"), &rows(&m.mass_matrix(&q)), w);
    }
    if let Some(w) = expect.get("bias") {
        ch.quantity(&at("bias"), m.bias(&q, &qd).as_slice(), w);
    }
    if let Some(w) = expect.get("qdd") {
        ch.quantity(&at("qdd"), m.aba(&q, &qd, &tau).as_slice(), w);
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
                ch.failures.push(format!(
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
                    &rows(&jac[c]),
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
                None => ch
                    .failures
                    .push(format!("{}: unknown contact `{a}`", at(key))),
            }
        }
        let result = if is_impact {
            m.impulse(&q, &qd, &active)
        } else {
            m.constrained_dynamics(&q, &qd, &tau, &active)
        };
        let Some((x, f)) = result else {
            ch.failures.push(format!(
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
            ch.quantity(&at(&format!("{key}.{xk}")), x.as_slice(), w);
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
    if let Some(w) = expect.get("qdd_jacobian") {
        for (k, wrt) in [("q", 0), ("qd", 1), ("tau", 2)] {
            if let Some(wk) = w.get(k) {
                ch.quantity(
                    &at(&format!("qdd_jacobian.{k}")),
                    &qdd_jacobian(m, &q, &qd, &tau, wrt),
                    wk,
                );
            }
        }
    }
}

fn case_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut d: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.join("cases.json").is_file())
                .collect()
        })
        .unwrap_or_default();
    d.sort();
    d
}

fn module_name(prefix: &str, dir: &Path) -> String {
    // the same name build.rs gives the case's compiled model
    format!(
        "{prefix}{}",
        dynamics_codegen::module_ident(&dir.file_name().unwrap().to_string_lossy())
    )
}

#[test]
fn conformance_cases() {
    let mut dirs: Vec<(String, PathBuf)> =
        case_dirs(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/conformance"))
            .into_iter()
            .map(|d| (module_name("conformance_", &d), d))
            .collect();
    assert!(dirs.len() >= 5, "the project's own cases are missing");
    if let Some(user) = std::env::var_os("BIPED_CONFORMANCE_DIR") {
        let user = PathBuf::from(user);
        let found = case_dirs(&user);
        assert!(
            !found.is_empty(),
            "BIPED_CONFORMANCE_DIR={} holds no <case>/cases.json",
            user.display()
        );
        dirs.extend(found.into_iter().map(|d| (module_name("user_", &d), d)));
    }
    let mut ch = Checker {
        failures: Vec::new(),
        checked: 0,
    };
    for (module, dir) in &dirs {
        let Some(m) = biped::find_model(module) else {
            panic!("{}: its model was not compiled into this build (module `{module}`); build with the same BIPED_CONFORMANCE_DIR", dir.display());
        };
        let text = std::fs::read_to_string(dir.join("cases.json")).unwrap();
        let cases: Value = serde_json::from_str(&text).unwrap_or_else(|e| {
            panic!(
                "{}/cases.json:{}:{}: {e}",
                dir.display(),
                e.line(),
                e.column()
            )
        });
        let cases = cases
            .as_array()
            .unwrap_or_else(|| panic!("{}/cases.json: expected a list of cases", dir.display()));
        let name = dir.file_name().unwrap().to_string_lossy().to_string();
        for (i, case) in cases.iter().enumerate() {
            check_case(&mut ch, m, &name, i, case);
        }
    }
    assert!(
        ch.failures.is_empty(),
        "{} of {} quantities disagree:\n{}",
        ch.failures.len(),
        ch.checked,
        ch.failures.join("\n")
    );
    eprintln!(
        "conformance: {} quantities in {} case directories agree",
        ch.checked,
        dirs.len()
    );
}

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
    let good: Value =
        serde_json::from_str(r#"{"q": [0], "model": "m", "expect": {"center_of_mass": [0, 0]}}"#)
            .unwrap();
    assert!(unknown_keys(&good, "c[0]").is_empty());
}
