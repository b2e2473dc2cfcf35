//! Generation and compile time of the generated module for serial chains of n = 5, 20, 50 links.
//! `cargo run --release -p dynamics-codegen --example compile_time [-- --derivatives]`
//! (figures in docs/benchmarks.md).
//! Each module is compiled as the only code of a scratch crate (nalgebra prebuilt), in release.

use dynamics_codegen::testing::chain_model_yaml;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

fn build(dir: &PathBuf) -> f64 {
    let t = Instant::now();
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
    t.elapsed().as_secs_f64()
}

fn main() {
    let dir = std::env::temp_dir().join("dynamics-codegen-compile-time");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let runtime = concat!(env!("CARGO_MANIFEST_DIR"), "/../dynamics-model");
    std::fs::write(dir.join("Cargo.toml"), format!("[package]\nname = \"ct\"\nversion = \"0.0.0\"\nedition = \"2021\"\n[dependencies]\nnalgebra = \"0.35\"\ndynamics-model = {{ path = {runtime:?} }}\n[workspace]\n[profile.release]\ndebug = false\n")).unwrap();
    std::fs::write(dir.join("src/lib.rs"), "pub fn warm() {}\n").unwrap();
    build(&dir); // nalgebra, once
                 // `--derivatives` adds the derivative functions (n = 5 and 10 only: at n = 20 the module
                 // is ~63 000 statements and rustc needs minutes)
    let derivatives = std::env::args().any(|a| a == "--derivatives");
    let sizes: &[usize] = if derivatives { &[5, 10] } else { &[5, 20, 50] };
    println!("derivatives: {derivatives}");
    println!(
        "{:>4} {:>10} {:>12} {:>10} {:>10}",
        "n", "lines", "statements", "gen (s)", "rustc (s)"
    );
    for &n in sizes {
        let y = chain_model_yaml(n);
        let t = Instant::now();
        let model = dynamics_codegen::Model::from_yaml(&y, "chain.yaml").unwrap();
        let options = dynamics_codegen::Options {
            derivatives,
            ..Default::default()
        };
        let code = dynamics_codegen::generate_module_with(&model, "chain", &y, options).unwrap();
        let gen = t.elapsed().as_secs_f64();
        std::fs::write(dir.join("src/lib.rs"), &code).unwrap();
        let lets = code.matches("let ").count();
        let compile = build(&dir);
        println!(
            "{n:>4} {:>10} {lets:>12} {gen:>10.3} {compile:>10.2}",
            code.lines().count()
        );
    }
}
