//! Mutation fuzzing of the model compiler: every model in the repository, mutated thousands of
//! times (hostile tokens, deleted/duplicated/swapped lines, stray bytes, truncation, re-indenting),
//! must give either a module or a located error — never a panic, never a hang, never an error
//! without `file:line:col`, and a field wherever the error is about one.
//!
//! `cargo test --release -p dynamics-codegen --test fuzz_models` runs 3 000 mutants; the
//! ignored `fuzz_models_100k` runs 100 000 (`-- --ignored`, a few minutes on 2 cores).

use dynamics_codegen::testing::Rng;
use dynamics_codegen::{generate_module_with, Error, Model, Options};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// Values a user (or a mangled file) might put anywhere.
const HOSTILE: &[&str] = &[
    "1_000",
    "1E309",
    "0x7fff",
    "-1",
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "1e200",
    ".nan",
    ".inf",
    "-.inf",
    "99999999999999999999999",
    "type",
    "fn",
    "self",
    "Self",
    "_",
    "world",
    "~",
    "null",
    "[]",
    "{}",
    "\"\"",
    "'a b'",
    "é",
    "[[[[",
    "]]",
    "}",
    "{",
    "true",
    "no",
    "!!binary aGk=",
    "&a x",
    "*a",
    "*b",
    "<<: *a",
    "- x",
    ": :",
    "\t",
    "\"\\u0001\"",
    "1.0.0",
    "0.5",
    "-0.5",
    "3",
    "revolute",
    "prismatic",
    "fixed",
    "stance_shin",
    "torso",
    "l0",
    "[0.0, 1.0]",
    "[1, 2, 3]",
    "{ link: torso, at: stance_foot }",
    "[1e12, 1e12]",
    "1e12",
    "1e13",
];

struct Corpus {
    name: String,
    text: String,
}

fn corpus() -> Vec<Corpus> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files: Vec<PathBuf> = Vec::new();
    let mut add_dir = |dir: PathBuf, nested: bool| {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if nested && p.join("model.yaml").is_file() {
                files.push(p.join("model.yaml"));
            } else if p.extension().is_some_and(|x| x == "yaml") {
                files.push(p);
            }
        }
    };
    add_dir(root.join("models"), false);
    add_dir(root.join("tests/conformance"), true);
    add_dir(root.join("dynamics-codegen/examples/embed"), false);
    files.sort();
    assert!(files.len() >= 5, "the corpus is the repository's models");
    files
        .into_iter()
        .map(|f| Corpus {
            name: f.display().to_string(),
            text: std::fs::read_to_string(&f).unwrap(),
        })
        .collect()
}

/// Spans of plain tokens (numbers, names) a mutation may replace.
fn tokens(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let word = |c: u8| c.is_ascii_alphanumeric() || b"_.-+".contains(&c);
        if word(b[i]) {
            let s = i;
            while i < b.len() && word(b[i]) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

fn mutate(base: &str, r: &mut Rng) -> String {
    let mut text = base.to_string();
    for _ in 0..1 + r.below(3) {
        let lines: Vec<&str> = text.lines().collect();
        let n = lines.len().max(1);
        text = match r.below(8) {
            0..=2 => {
                let t = tokens(&text);
                if t.is_empty() {
                    text
                } else {
                    let (s, e) = t[r.below(t.len())];
                    format!(
                        "{}{}{}",
                        &text[..s],
                        HOSTILE[r.below(HOSTILE.len())],
                        &text[e..]
                    )
                }
            }
            3 => {
                let k = r.below(n);
                let mut l = lines.clone();
                if !l.is_empty() {
                    l.remove(k);
                }
                l.join("\n")
            }
            4 => {
                let k = r.below(n);
                let mut l = lines.clone();
                if let Some(&x) = l.get(k) {
                    l.insert(k, x);
                }
                l.join("\n")
            }
            5 => {
                let (a, b) = (r.below(n), r.below(n));
                let mut l = lines.clone();
                if a < l.len() && b < l.len() {
                    l.swap(a, b);
                }
                l.join("\n")
            }
            6 => {
                // stray bytes, control characters included
                let mut bytes = text.into_bytes();
                let at = r.below(bytes.len() + 1);
                let junk = [
                    b'\x01', b'\x7f', b':', b'[', b'{', b'"', b'\'', b'#', b'&', b'*', b'|',
                ];
                bytes.insert(at, junk[r.below(junk.len())]);
                String::from_utf8_lossy(&bytes).into_owned()
            }
            _ => {
                if r.below(2) == 0 {
                    let mut at = r.below(text.len() + 1);
                    while !text.is_char_boundary(at) {
                        at -= 1;
                    }
                    text.truncate(at);
                    text
                } else {
                    let k = r.below(n);
                    let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
                    if let Some(x) = l.get_mut(k) {
                        *x = format!("{}{x}", " ".repeat(r.below(5)));
                    }
                    l.join("\n")
                }
            }
        };
    }
    text
}

#[derive(Default, Debug)]
struct Tally {
    mutants: usize,
    compiled: usize,
    errors: usize,
    unlocated: Vec<String>,
    fieldless: Vec<String>,
    generation_errors: Vec<String>,
    slowest: Duration,
}

/// What happened to one mutant.
enum Outcome {
    Compiled,
    Rejected {
        located: bool,
        field: bool,
        shown: String,
    },
    GenerationFailed(String),
}

fn run_one(text: &str) -> Outcome {
    match Model::from_yaml(text, "mutant.yaml") {
        Err(e) => Outcome::Rejected {
            located: e.line > 0 && e.column > 0,
            // a syntax error sits between fields, a comment or the document's own type or
            // keys are none; everything else is about one
            field: !e.field.is_empty()
                || e.message.starts_with("not valid YAML")
                || e.message.ends_with("(in a comment)")
                || e.message.ends_with("(outside any field)")
                || e.message.ends_with("expected struct RawModel")
                || e.message.starts_with("a mapping key must be"),
            shown: format!(
                "{e}\n    line: {:?}",
                text.lines().nth(e.line.saturating_sub(1)).unwrap_or("")
            ),
        },
        Ok(model) => {
            let options = Options {
                derivatives: false,
                ..Options::default()
            };
            match generate_module_with(&model, &model.name, text, options) {
                Ok(_) => Outcome::Compiled,
                Err(Error::Generate { message, .. }) => Outcome::GenerationFailed(message),
                Err(e) => Outcome::GenerationFailed(e.to_string()),
            }
        }
    }
}

/// Runs `count` mutants over the corpus on two workers, each mutant under a time limit.
fn fuzz(count: usize, seed: u64) -> Tally {
    let corpus = corpus();
    let limit = Duration::from_secs(20);
    let workers = 2;
    let tallies: Vec<Tally> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let corpus = &corpus;
                s.spawn(move || {
                    let mut r = Rng::new(seed + w as u64);
                    let mut t = Tally::default();
                    for k in (w..count).step_by(workers) {
                        let base = &corpus[k % corpus.len()];
                        let text = mutate(&base.text, &mut r);
                        let (tx, rx) = mpsc::channel();
                        let job = text.clone();
                        let start = Instant::now();
                        std::thread::spawn(move || {
                            let out = std::panic::catch_unwind(|| run_one(&job));
                            let _ = tx.send(out);
                        });
                        let out = match rx.recv_timeout(limit) {
                            Ok(Ok(o)) => o,
                            Ok(Err(_)) => {
                                panic!("mutant {k} of {} panicked; the mutant:\n{text}", base.name)
                            }
                            Err(_) => panic!(
                                "mutant {k} of {} took over {limit:?}; the mutant:\n{text}",
                                base.name
                            ),
                        };
                        t.slowest = t.slowest.max(start.elapsed());
                        t.mutants += 1;
                        match out {
                            Outcome::Compiled => t.compiled += 1,
                            Outcome::Rejected {
                                located,
                                field,
                                shown,
                            } => {
                                t.errors += 1;
                                if !located {
                                    t.unlocated.push(shown.clone());
                                }
                                if !field {
                                    t.fieldless.push(shown);
                                }
                            }
                            Outcome::GenerationFailed(m) => t
                                .generation_errors
                                .push(format!("{m}\n--- mutant:\n{text}")),
                        }
                    }
                    t
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut total = Tally::default();
    for t in tallies {
        total.mutants += t.mutants;
        total.compiled += t.compiled;
        total.errors += t.errors;
        total.unlocated.extend(t.unlocated);
        total.fieldless.extend(t.fieldless);
        total.generation_errors.extend(t.generation_errors);
        total.slowest = total.slowest.max(t.slowest);
    }
    total
}

fn check(t: &Tally) {
    eprintln!(
        "{} mutants: {} compiled, {} located errors, {} unlocated, {} without a field, {} generation failures; slowest {:?}",
        t.mutants,
        t.compiled,
        t.errors,
        t.unlocated.len(),
        t.fieldless.len(),
        t.generation_errors.len(),
        t.slowest
    );
    assert!(
        t.unlocated.is_empty(),
        "unlocated errors: {:#?}",
        &t.unlocated[..t.unlocated.len().min(10)]
    );
    assert!(
        t.fieldless.is_empty(),
        "errors without a field: {:#?}",
        &t.fieldless[..t.fieldless.len().min(10)]
    );
    assert!(
        t.generation_errors.is_empty(),
        "models that validate but fail to generate: {:#?}",
        &t.generation_errors[..t.generation_errors.len().min(3)]
    );
    // the mutator must exercise both paths
    assert!(
        t.compiled > t.mutants / 50,
        "too few mutants compiled: {t:?}"
    );
    assert!(t.errors > t.mutants / 4, "too few mutants rejected: {t:?}");
}

#[test]
fn fuzz_models_3k() {
    check(&fuzz(3_000, 1));
}

#[test]
#[ignore = "100 000 mutants: a few minutes; run with --ignored"]
fn fuzz_models_100k() {
    check(&fuzz(100_000, 7));
}

/// Each defect the first fuzz run found, as a case of its own.
#[test]
fn found_by_fuzzing() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/five_link_biped.yaml"),
    )
    .unwrap();
    let cases: &[(&str, &str, &str)] = &[
        // a contact named like a number: quote panicked ("Ident cannot be a number")
        ("name: swing_foot", "name: 1_000", "contacts[1].name"),
        ("name: swing_foot", "name: 0x7fff", "contacts[1].name"),
        ("name: swing_knee", "name: 1E309", "links[4].joint.name"),
        // a keyword as the module name: an internal syn error after validation passed
        ("name: five_link_biped", "name: type", "name"),
        // overflowing physics validated, then gave NaN and "non-finite constant"
        ("mass: 20.0", "mass: 1e308", "links[2].mass"),
        (
            "length: 0.72",
            "length: 1e200",
            "links[2].shape.ellipsoid.length",
        ),
        // two joints that are one constant once upper-cased
        (
            "name: swing_knee",
            "name: STANCE_KNEE",
            "links[4].joint.name",
        ),
        // errors serde_yaml reports without a field
        ("planar: true", "planar: true\nplanar: true", "planar"),
        (
            "    mass: 20.0",
            "    mass: 20.0\n    colour: red",
            "links[2].colour",
        ),
        ("name: five_link_biped", "name: five\u{1}link", "name"),
    ];
    for (from, to, field) in cases {
        assert!(base.contains(from));
        let text = base.replacen(from, to, 1);
        let e = Model::from_yaml(&text, "case.yaml").expect_err(to);
        assert_eq!(&e.field, field, "{to}: {e}");
        assert!(e.line > 0, "{to}: {e}");
    }
    // nesting: linear time, refused before serde_yaml (whose time grows with depth²)
    for text in [
        "[".repeat(100_000),
        format!("links: {}1{}", "{a: ".repeat(30_000), "}".repeat(30_000)),
        format!(
            "name: x\nlinks: {}{}",
            "[".repeat(30_000),
            "]".repeat(30_000)
        ),
    ] {
        let t = Instant::now();
        let e = Model::from_yaml(&text, "deep.yaml").unwrap_err();
        assert!(e.message.contains("nested deeper"), "{e}");
        assert!(
            t.elapsed() < Duration::from_millis(500),
            "{:?}",
            t.elapsed()
        );
    }
    // sizes refused up front
    let e = Model::from_yaml(
        &format!("name: x\nlinks: [{}]", "1, ".repeat(5000)),
        "long.yaml",
    )
    .unwrap_err();
    assert!(e.message.contains("at most"), "{e}");
    let e = Model::from_yaml(&"#".repeat(2 << 20), "big.yaml").unwrap_err();
    assert!(e.message.contains("bytes"), "{e}");
}

#[test]
fn syntax_errors_say_so() {
    for text in [
        "name: x\n: :: true\n",
        "name: x\nlinks:\n  \t name: rod\n",
        "&# comment\nname: x\n",
        "name:\u{1} \n",
    ] {
        let e = Model::from_yaml(text, "s.yaml").unwrap_err();
        assert!(e.line > 0, "{e}");
        assert!(
            !e.field.is_empty()
                || e.message.starts_with("not valid YAML")
                || e.message.ends_with("(outside any field)"),
            "{text:?}: {e}"
        );
    }
}
