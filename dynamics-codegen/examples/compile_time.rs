//! Generation and compile time of the generated module for serial chains of n = 5 … 50 links.
//! `cargo run --release -p dynamics-codegen --example compile_time [-- --derivatives]
//! [--max-function-lets N] [--sizes 5,10,20] [--opt-level 2] [--robots]` (figures in
//! docs/benchmarks.md). `--robots` compiles the Panda, Solo-12 and G1 of models/urdf/ instead of
//! the chains (with derivatives, as the workspace's bench-models do).
//! Each module is compiled as the only code of a scratch crate (nalgebra prebuilt), in release;
//! rustc's time is the CPU time of the build (user + system of the waited-for children), which
//! a shared machine disturbs less than the wall clock.

use dynamics_codegen::testing::chain_model_yaml;
use dynamics_codegen::urdf::{UrdfContact, UrdfOptions};
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

/// CPU seconds (user + system) of all waited-for children so far.
fn children_cpu() -> f64 {
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes into the struct it is given.
    unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) };
    let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    s(u.ru_utime) + s(u.ru_stime)
}

/// Builds the scratch crate: (wall, CPU) seconds.
fn build(dir: &PathBuf) -> (f64, f64) {
    let (t, cpu) = (Instant::now(), children_cpu());
    let out = Command::new(env!("CARGO"))
        .args(["build", "--release", "--quiet"])
        .current_dir(dir)
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    (t.elapsed().as_secs_f64(), children_cpu() - cpu)
}

fn arg_value(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1).cloned())
}

fn main() {
    let dir = std::env::temp_dir().join("dynamics-codegen-compile-time");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let runtime = concat!(env!("CARGO_MANIFEST_DIR"), "/../dynamics-model");
    let opt_level = arg_value("--opt-level").unwrap_or_else(|| "2".into());
    std::fs::write(dir.join("Cargo.toml"), format!("[package]\nname = \"ct\"\nversion = \"0.0.0\"\nedition = \"2021\"\n[dependencies]\nnalgebra = \"0.35\"\ndynamics-model = {{ path = {runtime:?} }}\n[workspace]\n[profile.release]\ndebug = false\nopt-level = {opt_level}\n")).unwrap();
    std::fs::write(dir.join("src/lib.rs"), "pub fn warm() {}\n").unwrap();
    build(&dir); // nalgebra, once
    let robots = std::env::args().any(|a| a == "--robots");
    let derivatives = robots || std::env::args().any(|a| a == "--derivatives");
    let max_function_lets = arg_value("--max-function-lets")
        .map(|v| v.parse().expect("--max-function-lets N"))
        .unwrap_or(dynamics_codegen::Options::default().max_function_lets);
    let options = dynamics_codegen::Options {
        derivatives,
        max_function_lets,
        ..Default::default()
    };
    // (name, generate the module)
    type Job = (String, Box<dyn Fn() -> String>);
    let jobs: Vec<Job> = if robots {
        let urdf = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/urdf");
        let robot = |file: &str, o: UrdfOptions| -> Job {
            let path = urdf.join(file);
            (
                file.trim_end_matches(".urdf").to_string(),
                Box::new(move || {
                    dynamics_codegen::compile_file_urdf(&path, Some("robot"), options, &o)
                        .unwrap()
                        .1
                }),
            )
        };
        let weld = vec!["panda_finger_joint1".into(), "panda_finger_joint2".into()];
        let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"].map(UrdfContact::at_origin);
        vec![
            robot(
                "panda.urdf",
                UrdfOptions {
                    weld,
                    ..Default::default()
                },
            ),
            robot(
                "solo12.urdf",
                UrdfOptions {
                    floating: true,
                    contacts: feet.to_vec(),
                    ..Default::default()
                },
            ),
            robot(
                "g1_29dof.urdf",
                UrdfOptions::from_overlay_file(urdf.join("g1_29dof.overlay.yaml")).unwrap(),
            ),
        ]
    } else {
        let sizes: Vec<usize> = match arg_value("--sizes") {
            Some(v) => v
                .split(',')
                .map(|n| n.parse().expect("--sizes 5,10,20"))
                .collect(),
            None if derivatives => vec![5, 10, 20],
            None => vec![5, 20, 50],
        };
        sizes
            .into_iter()
            .map(|n| -> Job {
                (
                    format!("chain-{n}"),
                    Box::new(move || {
                        let y = chain_model_yaml(n);
                        let model = dynamics_codegen::Model::from_yaml(&y, "chain.yaml").unwrap();
                        dynamics_codegen::generate_module_with(&model, "chain", &y, options)
                            .unwrap()
                    }),
                )
            })
            .collect()
    };
    println!(
        "derivatives: {derivatives}, functions split above {max_function_lets} statements, opt-level {opt_level}"
    );
    println!(
        "{:>10} {:>10} {:>12} {:>10} {:>12} {:>12}",
        "model", "lines", "statements", "gen (s)", "rustc wall", "rustc CPU"
    );
    for (name, generate) in &jobs {
        let t = Instant::now();
        let code = generate();
        let gen = t.elapsed().as_secs_f64();
        std::fs::write(dir.join("src/lib.rs"), &code).unwrap();
        let lets = dynamics_codegen::generate::statement_count(&code);
        let (wall, cpu) = build(&dir);
        println!(
            "{name:>10} {:>10} {lets:>12} {gen:>10.3} {wall:>12.2} {cpu:>12.2}",
            code.lines().count()
        );
    }
}
