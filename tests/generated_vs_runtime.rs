//! Generated code vs the runtime implementation, to 1e-12 relative:
//! - every model compiled into this crate (models/, conformance cases), 100 random states each;
//! - 20+ random tree models generated here (every other one with its functions split into parts),
//!   compiled through the generator into a scratch crate
//!   with rustc, run, and compared on 100 random states each.

use dynamics_codegen::runtime as rt;
use dynamics_codegen::testing::{random_model_yaml, Rng};
use dynamics_codegen::Model;
use nalgebra::{DMatrix, DVector};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const TOL: f64 = 1e-12;
/// Generated derivatives vs forward-mode dual numbers of the runtime.
const DTOL: f64 = 1e-10;

fn close(what: &str, got: &[f64], want: &[f64]) {
    close_tol(what, got, want, TOL)
}

fn close_tol(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * scale,
            "{what}[{i}]: generated {g} vs runtime {w} (scale {scale}, tolerance {tol:e})"
        );
    }
}

fn flat(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|r| m.row(r).iter().copied().collect::<Vec<_>>())
        .collect()
}

/// Value, forces, then per variable group the Jacobians of both, flattened.
fn pack(r: Option<rt::ContactDerivatives>) -> Vec<f64> {
    r.map_or(vec![], |(x, f, dx, df)| {
        let mut v = [x.as_slice(), f.as_slice()].concat();
        for k in 0..dx.len() {
            v.extend(flat(&dx[k]));
            v.extend(flat(&df[k]));
        }
        v
    })
}

/// Everything both implementations compute at one state, flattened in a fixed order.
fn runtime_values(
    m: &Model,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    active: &[bool],
) -> Vec<(String, Vec<f64>)> {
    let mut out = vec![
        ("mass_matrix".to_string(), flat(&rt::mass_matrix(m, q))),
        ("bias".into(), rt::bias(m, q, qd).as_slice().to_vec()),
        ("qdd".into(), rt::aba(m, q, qd, tau).as_slice().to_vec()),
        (
            "energy".into(),
            vec![rt::kinetic_energy(m, q, qd), rt::potential_energy(m, q)],
        ),
        ("com".into(), rt::center_of_mass(m, q).as_slice().to_vec()),
        (
            "placements".into(),
            rt::link_placements(m, q)
                .iter()
                .flat_map(|(r, o)| [flat(r), o.as_slice().to_vec()].concat())
                .collect(),
        ),
    ];
    for c in 0..m.contacts.len() {
        out.push((
            format!("position {c}"),
            rt::contact_position(m, q, c).as_slice().to_vec(),
        ));
        out.push((
            format!("jacobian {c}"),
            flat(&rt::contact_jacobian(m, q, c)),
        ));
        out.push((
            format!("drift {c}"),
            rt::contact_drift(m, q, qd, c).as_slice().to_vec(),
        ));
    }
    if !m.contacts.is_empty() {
        let dim = m.contact_dim();
        let full = |f: &[DVector<f64>]| -> Vec<f64> {
            let mut v = vec![0.0; m.contacts.len() * dim];
            let mut k = 0;
            for c in 0..m.contacts.len() {
                if active[c] {
                    v[c * dim..(c + 1) * dim].copy_from_slice(f[k].as_slice());
                    k += 1;
                }
            }
            v
        };
        match rt::constrained_dynamics(m, q, qd, tau, active) {
            Some((qdd, f)) => out.push((
                "constrained".into(),
                [qdd.as_slice().to_vec(), full(&f)].concat(),
            )),
            None => out.push(("constrained".into(), vec![])),
        }
        match rt::impulse(m, q, qd, active) {
            Some((qdp, l)) => out.push((
                "impulse".into(),
                [qdp.as_slice().to_vec(), full(&l)].concat(),
            )),
            None => out.push(("impulse".into(), vec![])),
        }
    }
    // exact first derivatives (generated) vs forward-mode dual numbers (runtime)
    let (_, d) = rt::aba_derivatives(m, q, qd, tau);
    out.push(("aba_derivatives".into(), d.iter().flat_map(flat).collect()));
    // (τ stands in for q̈ in the scratch crate)
    out.push((
        "rnea_derivatives".into(),
        rt::rnea_derivatives(m, q, qd, tau)
            .iter()
            .flat_map(flat)
            .collect(),
    ));
    if !m.contacts.is_empty() {
        out.push((
            "drift_derivatives".into(),
            rt::contact_drift_derivatives(m, q, qd)
                .iter()
                .flat_map(flat)
                .collect(),
        ));
        out.push((
            "constrained_derivatives".into(),
            pack(rt::constrained_dynamics_derivatives(m, q, qd, tau, active)),
        ));
        out.push((
            "impulse_derivatives".into(),
            pack(rt::impulse_derivatives(m, q, qd, active)),
        ));
    }
    out
}

/// Condition number of Ω_A = J_A M⁻¹ J_Aᵀ: the contact forces and impulses are solutions of
/// Ω_A λ = b, so two exact-arithmetic-equal evaluations may differ by κ(Ω_A)·ε there.
fn omega_condition(m: &Model, q: &[f64], active: &[bool]) -> f64 {
    let rows: Vec<DMatrix<f64>> = (0..m.contacts.len())
        .filter(|c| active[*c])
        .map(|c| rt::contact_jacobian(m, q, c))
        .collect();
    if rows.is_empty() {
        return 1.0;
    }
    let dim = m.contact_dim();
    let j = DMatrix::from_fn(rows.len() * dim, m.nq, |r, c| rows[r / dim][(r % dim, c)]);
    let minv = rt::mass_matrix(m, q).try_inverse().unwrap();
    let omega = &j * minv * j.transpose();
    let sv = omega.singular_values();
    (sv.max() / sv.min().max(1e-300)).max(1.0)
}

/// Compares one quantity; the contact algorithm's outputs with the tolerance scaled by κ(Ω_A).
fn compare(
    module: &str,
    name: &str,
    got: &[f64],
    want: &[f64],
    m: &Model,
    q: &[f64],
    active: &[bool],
) {
    let what = format!("{module} {name}");
    if name.starts_with("constrained") || name.starts_with("impulse") {
        let kappa = omega_condition(m, q, active);
        if kappa > 1e8 {
            return; // numerically degenerate active set: nothing meaningful to compare
        }
        let tol = if name.ends_with("derivatives") {
            DTOL
        } else {
            TOL
        };
        close_tol(&what, got, want, tol * kappa.max(1.0) * 10.0);
    } else if name.ends_with("derivatives") {
        close_tol(&what, got, want, DTOL);
    } else {
        close(&what, got, want);
    }
}

/// q, q̇, τ and the active contacts.
type State = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<bool>);

fn random_state(r: &mut Rng, n: usize, nc: usize) -> State {
    let mut active: Vec<bool> = (0..nc).map(|_| r.unit() < 0.6).collect();
    if nc > 0 && !active.iter().any(|a| *a) {
        active[0] = true;
    }
    (
        r.vec(n, -3.0, 3.0),
        r.vec(n, -3.0, 3.0),
        r.vec(n, -10.0, 10.0),
        active,
    )
}

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn compiled_models_agree_with_runtime() {
    let mut r = Rng::new(7);
    assert!(biped::all_models().count() > 0);
    for gm in biped::all_models() {
        let src = PathBuf::from(gm.source());
        let path = if src.is_absolute() {
            src
        } else {
            manifest().join(src)
        };
        let mut m = Model::from_file(&path).unwrap();
        if gm.name() == format!("{}_floating", m.name) {
            // The floating-base variant build.rs compiles beside each model.
            m = m.with_floating_base().unwrap();
        }
        let dim = m.contact_dim();
        for _ in 0..100 {
            let (q, qd, tau, active) = random_state(&mut r, m.nq, m.contacts.len());
            let mut got = vec![
                ("mass_matrix".to_string(), flat(&gm.mass_matrix(&q))),
                ("bias".into(), gm.bias(&q, &qd).as_slice().to_vec()),
                ("qdd".into(), gm.aba(&q, &qd, &tau).as_slice().to_vec()),
                (
                    "energy".into(),
                    vec![gm.kinetic_energy(&q, &qd), gm.potential_energy(&q)],
                ),
                ("com".into(), gm.center_of_mass(&q).as_slice().to_vec()),
                (
                    "placements".into(),
                    gm.link_placements(&q)
                        .iter()
                        .flat_map(|(r, o)| [flat(r), o.as_slice().to_vec()].concat())
                        .collect(),
                ),
            ];
            let (pos, jac, drift) = (
                gm.contact_positions(&q),
                gm.contact_jacobians(&q),
                gm.contact_drifts(&q, &qd),
            );
            for c in 0..m.contacts.len() {
                got.push((format!("position {c}"), pos[c].as_slice().to_vec()));
                got.push((format!("jacobian {c}"), flat(&jac[c])));
                got.push((format!("drift {c}"), drift[c].as_slice().to_vec()));
            }
            if !m.contacts.is_empty() {
                let all = |f: &[DVector<f64>]| -> Vec<f64> {
                    f.iter().flat_map(|v| v.as_slice().to_vec()).collect()
                };
                let _ = dim;
                got.push((
                    "constrained".into(),
                    gm.constrained_dynamics(&q, &qd, &tau, &active)
                        .map_or(vec![], |(a, f)| [a.as_slice().to_vec(), all(&f)].concat()),
                ));
                got.push((
                    "impulse".into(),
                    gm.impulse(&q, &qd, &active)
                        .map_or(vec![], |(a, f)| [a.as_slice().to_vec(), all(&f)].concat()),
                ));
            }
            let d = gm
                .aba_derivatives(&q, &qd, &tau)
                .expect("derivatives generated");
            got.push((
                "aba_derivatives".into(),
                d.1.iter().flat_map(flat).collect(),
            ));
            got.push((
                "rnea_derivatives".into(),
                gm.rnea_derivatives(&q, &qd, &tau)
                    .unwrap()
                    .iter()
                    .flat_map(flat)
                    .collect(),
            ));
            if !m.contacts.is_empty() {
                got.push((
                    "drift_derivatives".into(),
                    gm.contact_drift_derivatives(&q, &qd)
                        .unwrap()
                        .iter()
                        .flat_map(flat)
                        .collect(),
                ));
                got.push((
                    "constrained_derivatives".into(),
                    pack(gm.constrained_dynamics_derivatives(&q, &qd, &tau, &active)),
                ));
                got.push((
                    "impulse_derivatives".into(),
                    pack(gm.impulse_derivatives(&q, &qd, &active)),
                ));
            }
            let want = runtime_values(&m, &q, &qd, &tau, &active);
            assert_eq!(got.len(), want.len());
            for ((name, g), (_, w)) in got.iter().zip(&want) {
                compare(gm.module(), name, g, w, &m, &q, &active);
            }
        }
    }
}

/// Builds and runs a scratch crate of the generated `models` (module, model, states, code) at
/// `opt_level` with `-D warnings`; its output, one line per quantity ([`scratch_main`]).
fn run_scratch(
    name: &str,
    models: &[(String, Model, Vec<State>, String)],
    opt_level: u8,
) -> String {
    let mut files: Vec<(String, String)> = Vec::new();
    let mut modrs = String::new();
    for (module, _, _, code) in models {
        files.push((format!("models/{module}.rs"), code.clone()));
        writeln!(modrs, "include!(\"{module}.rs\");").unwrap();
    }
    files.push(("models/mod.rs".into(), modrs));
    let spec: Vec<_> = models
        .iter()
        .map(|(a, b, c, _)| (a.clone(), b.clone(), c.clone()))
        .collect();
    files.push(("main.rs".into(), scratch_main(&spec)));
    cargo_run_scratch(name, &files, Some(opt_level))
}

/// Writes a scratch crate that depends on nalgebra and dynamics-model (`files`: paths below
/// `src/` and their text) and `cargo run`s it: in release at `opt_level` with `-D warnings`, or
/// with `None` in the dev profile (full debug info). Its standard output.
fn cargo_run_scratch(name: &str, files: &[(String, String)], opt_level: Option<u8>) -> String {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let nalgebra_req = "0.35";
    let profile = opt_level.map_or(String::new(), |o| {
        format!("\n[profile.release]\nopt-level = {o}\ndebug = false\n")
    });
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(
        dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"{name}\"\nversion = \"0.0.0\"\nedition = \"2021\"\n\n[dependencies]\nnalgebra = \"{nalgebra_req}\"\ndynamics-model = {{ path = {:?} }}\n\n[workspace]\n{profile}",
            manifest().join("dynamics-model")
        ),
    )
    .unwrap();
    let _ = std::fs::copy(manifest().join("Cargo.lock"), dir.join("Cargo.lock"));
    for (path, text) in files {
        let path = dir.join("src").join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    let mut cargo = std::process::Command::new(env!("CARGO"));
    cargo
        .args(["run", "--quiet"])
        .current_dir(&dir)
        .env("CARGO_TARGET_DIR", dir.join("target"));
    if opt_level.is_some() {
        cargo.arg("--release").env("RUSTFLAGS", "-D warnings");
    }
    let out = cargo.output().expect("cargo runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "scratch crate {name} failed:\n{}",
        err.chars().take(6000).collect::<String>()
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Parses one output line of the scratch crate (`none`: no value).
fn parse_line(line: &str) -> Vec<f64> {
    if line == "none" {
        vec![]
    } else {
        line.split(' ').map(|x| x.parse().unwrap()).collect()
    }
}

/// Compares every line of the scratch crate's output with the runtime; the number compared.
fn compare_scratch_output(text: &str, spec: &[(String, Model, Vec<State>)]) -> usize {
    let mut lines = text.lines();
    let mut compared = 0;
    for (module, m, states) in spec {
        for (q, qd, tau, active) in states {
            for (name, want) in runtime_values(m, q, qd, tau, active) {
                let got = parse_line(lines.next().expect("enough output"));
                compare(module, &name, &got, &want, m, q, active);
                compared += 1;
            }
        }
    }
    compared
}

/// The scratch crate's main: evaluates every model at its states (a const table per model) and
/// prints one line of numbers per quantity (or `none`).
fn scratch_main(models: &[(String, Model, Vec<State>)]) -> String {
    let mut s = String::from("use nalgebra::SVector;\n#[allow(dead_code)] // a binary uses only part of each generated module\nmod models;\nfn p(x: &[f64]) {\n    let v: Vec<String> = x.iter().map(|a| format!(\"{a:e}\")).collect();\n    println!(\"{}\", v.join(\" \"));\n}\n");
    s += "/// Entries of a matrix, row by row.\nfn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<f64> {\n    (0..R).flat_map(|r| (0..C).map(move |c| m[(r, c)])).collect()\n}\nfn pm<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) {\n    p(&rows(m));\n}\n";
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut calls = String::new();
    for (module, m, states) in models {
        let (n, nc) = (m.nq, m.contacts.len());
        let rows: Vec<String> = states
            .iter()
            .map(|(q, qd, tau, a)| {
                let a: Vec<String> = a.iter().map(|b| b.to_string()).collect();
                format!(
                    "([{}], [{}], [{}], [{}])",
                    fmt(q),
                    fmt(qd),
                    fmt(tau),
                    a.join(", ")
                )
            })
            .collect();
        writeln!(s, "#[allow(clippy::type_complexity)]\nconst STATES_{}: [([f64; {n}], [f64; {n}], [f64; {n}], [bool; {nc}]); {}] = [{}];", module.to_uppercase(), rows.len(), rows.join(", ")).unwrap();
        writeln!(s, "fn run_{module}() {{\n    use models::{module} as m;\n    for (q, qd, tau, _active) in STATES_{}.iter() {{", module.to_uppercase()).unwrap();
        s += "        let (q, qd, tau) = (SVector::from(*q), SVector::from(*qd), SVector::from(*tau));\n";
        s += "        pm(&m::mass_matrix(&q));\n        p(m::bias(&q, &qd).as_slice());\n        p(m::aba(&q, &qd, &tau).as_slice());\n        p(&[m::kinetic_energy(&q, &qd), m::potential_energy(&q)]);\n        p(m::center_of_mass(&q).as_slice());\n";
        s += "        p(&m::link_placements(&q).iter().flat_map(|(r, o)| [rows(r), o.as_slice().to_vec()].concat()).collect::<Vec<f64>>());\n";
        if nc > 0 {
            s += "        let active = _active;\n        let (pos, jac, dr) = (m::contact_positions(&q), m::contact_jacobians(&q), m::contact_drifts(&q, &qd));\n";
            s += "        for c in 0..m::NC {\n            p(pos[c].as_slice());\n            pm(&jac[c]);\n            p(dr[c].as_slice());\n        }\n";
            s += "        let flat = |a: nalgebra::SVector<f64, { m::NQ }>, f: [nalgebra::SVector<f64, { m::DIM }>; m::NC]| {\n            let mut v = a.as_slice().to_vec();\n            for x in f.iter() {\n                v.extend_from_slice(x.as_slice());\n            }\n            p(&v)\n        };\n";
            s += "        match m::constrained_dynamics(&q, &qd, &tau, active) {\n            Some((a, f)) => flat(a, f),\n            None => println!(\"none\"),\n        }\n";
            s += "        match m::impulse(&q, &qd, active) {\n            Some((a, f)) => flat(a, f),\n            None => println!(\"none\"),\n        }\n";
        }
        s += "        let d = m::aba_derivatives(&q, &qd, &tau);\n        p(&[rows(&d.dq), rows(&d.dqd), rows(&d.dtau)].concat());\n";
        s += "        let (a, b) = m::rnea_derivatives(&q, &qd, &tau);\n        p(&[rows(&a), rows(&b)].concat());\n";
        if nc > 0 {
            s += "        let (a, b) = m::contact_drift_derivatives(&q, &qd);\n        p(&[rows(&a), rows(&b)].concat());\n";
            s += "        match m::constrained_dynamics_derivatives(&q, &qd, &tau, active) {\n            Some(d) => {\n                let mut v = [d.qdd.as_slice(), d.forces.as_slice()].concat();\n                for (a, b) in [(&d.dqdd_dq, &d.dforces_dq), (&d.dqdd_dqd, &d.dforces_dqd), (&d.dqdd_dtau, &d.dforces_dtau)] {\n                    v.extend(rows(a));\n                    v.extend(rows(b));\n                }\n                p(&v)\n            }\n            None => println!(\"none\"),\n        }\n";
            s += "        match m::impulse_derivatives(&q, &qd, active) {\n            Some(d) => {\n                let mut v = [d.qd_plus.as_slice(), d.impulses.as_slice()].concat();\n                for (a, b) in [(&d.dqd_plus_dq, &d.dimpulses_dq), (&d.dqd_plus_dqd, &d.dimpulses_dqd)] {\n                    v.extend(rows(a));\n                    v.extend(rows(b));\n                }\n                p(&v)\n            }\n            None => println!(\"none\"),\n        }\n";
        }
        s += "    }\n}\n";
        writeln!(calls, "    run_{module}();").unwrap();
    }
    s += "fn main() {\n";
    s += &calls;
    s += "}\n";
    s
}

#[test]
fn random_models_compiled_by_rustc_agree_with_runtime() {
    let mut r = Rng::new(2024);
    let mut models = Vec::new();
    let mut seed = 100;
    while models.len() < 20 {
        let planar = seed % 3 != 0;
        let links = 2 + (seed as usize * 5) % 6;
        let yaml = random_model_yaml(seed, links, planar);
        seed += 1;
        let Ok(m) = Model::from_yaml(&yaml, &format!("random_{seed}.yaml")) else {
            continue;
        };
        let module = format!("random_{}", models.len());
        // every other model with its functions cut into parts of ≤ 40 statements, so that the
        // split code (values passed through the slot array) is compared too
        let options = dynamics_codegen::Options {
            max_function_lets: if models.len() % 2 == 1 {
                40
            } else {
                usize::MAX
            },
            // and the three derivative algorithms in turn
            derivative_algorithm: match models.len() % 3 {
                0 => dynamics_codegen::DerivativeAlgorithm::ForwardMode,
                1 => dynamics_codegen::DerivativeAlgorithm::Unrolled,
                _ => dynamics_codegen::DerivativeAlgorithm::RneaMinv,
            },
            ..Default::default()
        };
        let code = dynamics_codegen::generate_module_with(&m, &module, &yaml, options).unwrap();
        assert_eq!(
            code.contains("_part1("),
            models.len() % 2 == 1,
            "{module}: split as asked"
        );
        let states: Vec<_> = (0..100)
            .map(|_| random_state(&mut r, m.nq, m.contacts.len()))
            .collect();
        models.push((module, m, states, code));
    }
    let spec: Vec<_> = models
        .iter()
        .map(|(a, b, c, _)| (a.clone(), b.clone(), c.clone()))
        .collect();
    let text = run_scratch("random-models", &models, 1);
    let compared = compare_scratch_output(&text, &spec);
    assert!(compared > 20 * 100 * 5);
}

/// Issue 18: the Panda (fixed base), Solo-12 (floating, four feet) and the G1 humanoid (floating,
/// 35 dofs, two feet), compiled from their URDFs *with* derivatives at `opt-level = 2` (split
/// functions make that a minute or two), then checked against the runtime (itself checked
/// against Pinocchio in dynamics-codegen/tests/urdf.rs) and against the physics directly on the
/// compiled values: q̈ = M⁻¹(τ − h), ∂q̈/∂τ = M⁻¹, held feet do not accelerate, an impact
/// zeroes every landing foot's velocity and takes energy, and the energy's rate along the free
/// motion is the power q̇ᵀτ.
#[test]
fn urdf_robots_compiled_with_derivatives_agree_with_runtime_and_physics() {
    use dynamics_codegen::urdf::{UrdfContact, UrdfOptions};
    let urdf = manifest().join("models/urdf");
    let robots = [
        (
            "panda",
            UrdfOptions {
                weld: vec!["panda_finger_joint1".into(), "panda_finger_joint2".into()],
                ..Default::default()
            },
        ),
        (
            "solo12",
            UrdfOptions {
                floating: true,
                contacts: ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]
                    .map(UrdfContact::at_origin)
                    .to_vec(),
                ..Default::default()
            },
        ),
        (
            "g1_29dof",
            UrdfOptions::from_overlay_file(urdf.join("g1_29dof.overlay.yaml")).unwrap(),
        ),
    ];
    let mut r = Rng::new(18);
    let mut models = Vec::new();
    for (name, o) in &robots {
        let (m, code) = dynamics_codegen::compile_file_urdf(
            &urdf.join(format!("{name}.urdf")),
            Some(name),
            dynamics_codegen::Options::default(),
            o,
        )
        .unwrap();
        assert!(code.contains("pub fn aba_derivatives("), "{name}");
        // each state with its neighbours along the free motion, (q ± h q̇, q̇ ± h q̈), for the
        // power balance; every foot held (and landing) at once: the hardest active set
        let mut states = Vec::new();
        for _ in 0..4 {
            let (q, qd, tau, _) = random_state(&mut r, m.nq, m.contacts.len());
            let qdd = dynamics_codegen::runtime::aba(&m, &q, &qd, &tau);
            for sign in [0.0, 1.0, -1.0] {
                let step = |x: &[f64], dx: &[f64]| -> Vec<f64> {
                    x.iter()
                        .zip(dx)
                        .map(|(a, b)| a + sign * POWER_STEP * b)
                        .collect()
                };
                states.push((
                    step(&q, &qd),
                    step(&qd, qdd.as_slice()),
                    tau.clone(),
                    vec![true; m.contacts.len()],
                ));
            }
        }
        models.push((name.to_string(), m, states, code));
    }
    let spec: Vec<_> = models
        .iter()
        .map(|(a, b, c, _)| (a.clone(), b.clone(), c.clone()))
        .collect();
    let text = run_scratch("urdf-robots", &models, 2);
    compare_scratch_output(&text, &spec);

    // the physics, on the compiled values alone
    let mut lines = text.lines();
    for (module, m, states) in &spec {
        let n = m.nq;
        let mut energies = Vec::new();
        for (q, qd, tau, active) in states {
            let got: std::collections::HashMap<String, Vec<f64>> =
                runtime_values(m, q, qd, tau, active)
                    .into_iter()
                    .map(|(name, _)| (name, parse_line(lines.next().unwrap())))
                    .collect();
            energies.push(got["energy"][0] + got["energy"][1]);
            let mass = DMatrix::from_row_slice(n, n, &got["mass_matrix"]);
            let minv = mass
                .clone()
                .cholesky()
                .expect("M positive definite")
                .inverse();
            let h = DVector::from_column_slice(&got["bias"]);
            let tau_v = DVector::from_column_slice(tau);
            close_tol(
                &format!("{module}: q̈ = M⁻¹(τ − h)"),
                &got["qdd"],
                (&minv * (&tau_v - &h)).as_slice(),
                1e-9,
            );
            let d = &got["aba_derivatives"];
            let dtau = DMatrix::from_row_slice(n, n, &d[2 * n * n..]);
            close_tol(
                &format!("{module}: ∂q̈/∂τ = M⁻¹"),
                dtau.as_slice(),
                minv.as_slice(),
                1e-9,
            );
            if m.contacts.is_empty() {
                continue;
            }
            let dim = m.contact_dim();
            let jac = |c: usize| DMatrix::from_row_slice(dim, n, &got[&format!("jacobian {c}")]);
            let (held, landed) = (&got["constrained"], &got["impulse"]);
            assert!(
                !held.is_empty() && !landed.is_empty(),
                "{module}: all feet held"
            );
            let qdd = DVector::from_column_slice(&held[..n]);
            let qd_plus = DVector::from_column_slice(&landed[..n]);
            for c in 0..m.contacts.len() {
                let drift = DVector::from_column_slice(&got[&format!("drift {c}")]);
                let acc = jac(c) * &qdd + drift;
                let vel = jac(c) * &qd_plus;
                let scale = 1.0 + qdd.amax() + DVector::from_column_slice(qd).amax();
                assert!(acc.amax() < 1e-8 * scale, "{module}: foot {c} accelerates");
                assert!(
                    vel.amax() < 1e-9 * scale,
                    "{module}: foot {c} moves after impact"
                );
            }
            let qd_minus = DVector::from_column_slice(qd);
            let ke = |v: &DVector<f64>| 0.5 * v.dot(&(&mass * v));
            assert!(
                ke(&qd_plus) <= ke(&qd_minus) * (1.0 + 1e-12),
                "{module}: the impact adds energy"
            );
        }
        // power balance of the free motion: dE/dt = q̇ᵀτ (central difference over ±h)
        for (k, e) in energies.chunks(3).enumerate() {
            let (_, qd, tau, _) = &states[3 * k];
            let power: f64 = qd.iter().zip(tau).map(|(a, b)| a * b).sum();
            let rate = (e[1] - e[2]) / (2.0 * POWER_STEP);
            assert!(
                (rate - power).abs() < 1e-5 * (1.0 + power.abs() + e[0].abs()),
                "{module}: dE/dt {rate} against q̇ᵀτ {power}"
            );
        }
    }
}

/// The time step of the power balance's central difference.
const POWER_STEP: f64 = 1e-6;

/// A debug build (full debug info, the dev profile's default) of a module with long
/// functions: unsplit, chain-10's forward-mode derivatives (6 560 nested `let`s in one
/// function) made rustc overflow its stack while it wrote the debug info; split (the default)
/// it builds, and runs.
#[test]
fn a_debug_build_of_long_generated_functions_compiles() {
    let yaml = dynamics_codegen::testing::chain_model_yaml(10);
    let m = Model::from_yaml(&yaml, "chain_10.yaml").unwrap();
    let options = dynamics_codegen::Options {
        derivative_algorithm: dynamics_codegen::DerivativeAlgorithm::ForwardMode,
        ..Default::default()
    };
    let code = dynamics_codegen::generate_module_with(&m, "chain", &yaml, options).unwrap();
    assert!(
        code.contains("fn contact_partials_part1("),
        "split by default"
    );
    let main = "#[allow(dead_code)]\nmod chain {\n    include!(\"chain.rs\");\n}\nfn main() {\n    let q = nalgebra::SVector::<f64, 10>::from_fn(|i, _| 0.1 * i as f64);\n    let d = chain::chain::aba_derivatives(&q, &q, &q);\n    let p = chain::chain::contact_partials(&q, &q, &q, &nalgebra::SVector::zeros());\n    println!(\"{} {}\", d.dq[(3, 4)], p.dg_dq[(1, 2)]);\n}\n";
    let files = [("chain.rs".into(), code), ("main.rs".into(), main.into())];
    let text = cargo_run_scratch("debug-build", &files, None);
    // the same numbers as the runtime's dual numbers
    let got: Vec<f64> = text
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    let q: Vec<f64> = (0..10).map(|i| 0.1 * i as f64).collect();
    let (_, d) = rt::aba_derivatives(&m, &q, &q, &q);
    assert!((got[0] - d[0][(3, 4)]).abs() < 1e-9 * d[0][(3, 4)].abs().max(1.0));
}

/// The per-active-set solves (`constrained_dynamics_swing_foot`, …: Ω_A's LDLᵀ unrolled)
/// that `constrained_dynamics` and `impulse` dispatch to give what the run-time masked solve
/// (`…_any`) gives, for every active set of the compiled bipeds, and refuse the same sets.
#[test]
fn per_active_set_solves_agree_with_the_masked_solve() {
    macro_rules! check {
        ($m:ident) => {{
            use biped::models::$m as m;
            use nalgebra::SVector;
            let mut r = Rng::new(11);
            let (mut solved, mut worst) = (0, 0.0f64);
            for _ in 0..200 {
                let q = SVector::<f64, { m::NQ }>::from_fn(|_, _| r.range(-3.0, 3.0));
                let qd = SVector::<f64, { m::NQ }>::from_fn(|_, _| r.range(-3.0, 3.0));
                let tau = SVector::<f64, { m::NQ }>::from_fn(|_, _| r.range(-10.0, 10.0));
                for mask in 0..1usize << m::NC {
                    let active: [bool; m::NC] = std::array::from_fn(|c| mask & (1 << c) != 0);
                    let pairs = [
                        (
                            m::constrained_dynamics(&q, &qd, &tau, &active),
                            m::constrained_dynamics_any(&q, &qd, &tau, &active),
                        ),
                        (
                            m::impulse(&q, &qd, &active),
                            m::impulse_any(&q, &qd, &active),
                        ),
                    ];
                    for (a, b) in pairs {
                        match (a, b) {
                            (Some((x, f)), Some((y, g))) => {
                                solved += 1;
                                worst = worst.max((x - y).amax() / (1.0 + y.amax()));
                                for (f, g) in f.iter().zip(&g) {
                                    worst = worst.max((f - g).amax() / (1.0 + g.amax()));
                                }
                            }
                            (None, None) => {}
                            (a, b) => panic!(
                                "{}: {active:?}: per-set {:?}, masked {:?}",
                                stringify!($m),
                                a.is_some(),
                                b.is_some()
                            ),
                        }
                    }
                }
            }
            println!("{}: {solved} solves, worst {worst:.1e}", stringify!($m));
            assert!(solved > 200, "{solved}");
            assert!(worst < 1e-10, "{}: {worst:e}", stringify!($m));
        }};
    }
    check!(five_link_biped);
    check!(seven_link_biped);
}
