//! `biped walk --out DIR` is atomic: killed at any moment it leaves the old complete DIR or the new
//! complete one, the next run removes what the killed one left beside it, and a write error
//! leaves nothing.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn walk(out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_biped"));
    c.args(["walk", "--quiet", "--out"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    c
}

fn names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into())
        .collect()
}

/// Leftovers beside DIR: staging, old copies, probes.
fn beside(root: &Path) -> Vec<String> {
    names(root)
        .into_iter()
        .filter(|n| n.starts_with('.'))
        .collect()
}

fn scratch(tag: &str) -> PathBuf {
    let root = std::env::temp_dir().join(format!("biped-atomic-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    root
}

#[test]
fn sigkill_at_random_moments_leaves_a_complete_directory() {
    let root = scratch("kill");
    let dir = root.join("out");
    let t = Instant::now();
    assert!(walk(&dir).status().unwrap().success());
    // The run's length, shortened whenever a run ends before its kill: the reference run may
    // have been slowed by a loaded machine (other tests in parallel), the later ones not.
    let mut full = t.elapsed();
    let complete = names(&dir);
    assert!(
        complete.contains("gait.json") && complete.len() >= 13,
        "{complete:?}"
    );
    let mut seed = 0x9E3779B97F4A7C15u64;
    let mut killed = 0;
    for trial in 0..20 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let frac = (seed >> 11) as f64 / (1u64 << 53) as f64;
        // most of the run is the solve: half the trials aim at its last fifth, the writing
        let at = if trial % 2 == 0 {
            frac
        } else {
            0.8 + 0.3 * frac
        };
        let mut child = walk(&dir).spawn().unwrap();
        std::thread::sleep(full.mul_f64(at));
        if child.try_wait().unwrap().is_none() {
            killed += 1;
        } else {
            full = full.mul_f64(0.8);
        }
        let _ = child.kill(); // SIGKILL
        child.wait().unwrap();
        assert_eq!(
            names(&dir),
            complete,
            "trial {trial}: DIR incomplete after a kill at {at:.2} of the run"
        );
        let text = std::fs::read_to_string(dir.join("gait.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text)
            .unwrap_or_else(|e| panic!("trial {trial}: gait.json does not parse: {e}"));
        assert!(v["summary"]["verified"].as_bool().unwrap());
    }
    assert!(
        killed >= 10,
        "only {killed} of 20 runs were killed before they ended"
    );
    // the next complete run cleans what the killed ones left
    assert!(walk(&dir).status().unwrap().success());
    assert_eq!(beside(&root), Vec::<String>::new());
    assert_eq!(names(&dir), complete);
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn write_errors_leave_nothing_and_come_before_the_solve() {
    let root = scratch("errors");
    // --out at an existing file
    let file = root.join("file");
    std::fs::write(&file, "mine").unwrap();
    // a directory holding what biped walk does not write (here a directory named gait.json)
    let odd = root.join("odd");
    std::fs::create_dir_all(odd.join("gait.json")).unwrap();
    let mine = root.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "keep").unwrap();
    for (out, needle) in [
        (file.clone(), "is not a directory"),
        (odd.clone(), "gait.json"),
        (mine.clone(), "notes.txt"),
        (root.join("missing/out"), "does not exist"),
        (PathBuf::from("/proc/biped-out"), "/proc"),
    ] {
        let t = Instant::now();
        let o = walk(&out).stderr(Stdio::piped()).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{out:?}: {err}");
        assert!(err.contains(needle), "{out:?}: `{needle}` not in {err}");
        assert!(
            t.elapsed() < Duration::from_secs(1),
            "{out:?}: refused only after solving"
        );
        assert_eq!(beside(&root), Vec::<String>::new(), "{out:?}");
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    assert_eq!(
        std::fs::read_to_string(mine.join("notes.txt")).unwrap(),
        "keep"
    );
    std::fs::remove_dir_all(&root).unwrap();
}
