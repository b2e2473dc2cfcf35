//! The README's embedding section, word for word: its four code blocks become a fresh crate
//! outside the workspace (the `path` of `dynamics-codegen` set to this repository, as the README
//! says), which must build, run and print what the README says it prints.
//!
//! Ignored by default (it compiles nalgebra and the generator in a crate of its own, about a
//! minute); CI runs it: `cargo test --release -p dynamics-codegen --test readme -- --ignored`.

use std::path::Path;
use std::process::Command;

/// The fenced code blocks of a Markdown text: (language, body).
fn blocks(md: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut lines = md.lines();
    while let Some(l) = lines.next() {
        if let Some(lang) = l.strip_prefix("```") {
            let body: Vec<&str> = lines
                .by_ref()
                .take_while(|l| !l.starts_with("```"))
                .collect();
            out.push((lang.trim().to_string(), body.join("\n") + "\n"));
        }
    }
    out
}

#[test]
#[ignore = "builds a crate of its own (about a minute); CI runs it with --ignored"]
fn the_embedding_readme_builds_word_for_word() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let md = std::fs::read_to_string(here.join("README.md")).unwrap();
    let section = md
        .split("## From your build.rs")
        .nth(1)
        .and_then(|s| s.split("\n## ").next())
        .expect("the README has the embedding section");
    let crate_dir = std::env::temp_dir().join(format!("biped-readme-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&crate_dir);
    let mut files = Vec::new();
    for (_, body) in blocks(section) {
        // each block names its file on its first line (`# Cargo.toml`, `// build.rs`)
        let first = body.lines().next().unwrap();
        let name = first
            .trim_start_matches(['#', '/', ' '])
            .split_whitespace()
            .next()
            .unwrap()
            .to_string();
        let mut text = body.clone();
        if name == "Cargo.toml" {
            assert!(text.contains("/path/to/biped/dynamics-codegen"));
            text = text.replace(
                "/path/to/biped/dynamics-codegen",
                &here.display().to_string(),
            );
            text = text.replace(
                "/path/to/biped/dynamics-model",
                &here.join("../dynamics-model").display().to_string(),
            );
        }
        let path = crate_dir.join(&name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        files.push(name);
    }
    assert_eq!(
        files,
        ["Cargo.toml", "robot.yaml", "build.rs", "src/main.rs"]
    );
    // its own target directory under this workspace's, so a second run is quick
    let target = here.join("../target/readme-crate");
    let out = Command::new(env!("CARGO"))
        .args(["run", "--quiet", "--manifest-path"])
        .arg(crate_dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "the README's crate fails:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // what the README says it prints
    let promised = section
        .split("`cargo run` prints `")
        .nth(1)
        .and_then(|s| s.split('`').next())
        .unwrap();
    assert_eq!(stdout.trim(), promised);
    std::fs::remove_dir_all(&crate_dir).unwrap();
}
