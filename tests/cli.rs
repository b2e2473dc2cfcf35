//! The `biped` command line: the main job's output, and clear errors with a non-zero exit.

use std::process::Command;

fn biped(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_biped"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn dynamics_prints_the_conformance_keys() {
    let (ok, out, err) = biped(&["dynamics"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let e = &v["expect"];
    for key in [
        "mass_matrix",
        "bias",
        "qdd",
        "kinetic_energy",
        "potential_energy",
        "contacts",
        "constrained",
        "impact",
        "qdd_jacobian",
    ] {
        assert!(!e[key].is_null(), "missing {key}");
    }
    // the pinned stance foot cannot move, so by default only the swing foot is held
    assert_eq!(
        e["constrained"]["active"],
        serde_json::json!(["swing_foot"])
    );
    assert_eq!(e["mass_matrix"].as_array().unwrap().len(), 5);
}

#[test]
fn states_file_in_the_conformance_format_is_accepted() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/conformance/double_pendulum/cases.json"
    );
    let (ok, out, err) = biped(&[
        "dynamics",
        "--model",
        "conformance_double_pendulum",
        "--states",
        path,
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v.as_array().unwrap().len(), 4);
}

#[test]
fn bad_input_gives_a_clear_error_and_a_nonzero_exit() {
    for (args, needle) in [
        (
            vec!["dynamics", "--q", "1,2"],
            "`q` has 2 entries, model `five_link_biped` has 5 joints",
        ),
        (vec!["dynamics", "--model", "nope"], "unknown model `nope`"),
        (
            vec!["dynamics", "--active", "left_foot"],
            "unknown contact `left_foot`",
        ),
        (
            vec!["dynamics", "--states", "/nonexistent.json"],
            "/nonexistent.json",
        ),
        (vec!["dynamics", "--q", "1,2,x,4,5"], "invalid value"),
    ] {
        let (ok, out, err) = biped(&args);
        assert!(!ok, "{args:?} succeeded");
        assert!(out.is_empty(), "{args:?} printed output");
        assert!(err.contains(needle), "{args:?}: `{needle}` not in {err}");
    }
}

#[test]
fn walk_rejects_impossible_parameters_before_solving() {
    let dir = std::env::temp_dir().join(format!("biped-walk-bad-{}", std::process::id()));
    let out = dir.to_str().unwrap();
    for (args, needle) in [
        (vec!["--stride", "2.5"], "out of reach"),
        (vec!["--stride", "-0.1"], "step length must be positive"),
        (vec!["--duration", "-1"], "duration must be positive"),
        (
            vec!["--double-support", "1.2"],
            "double-support fraction must lie in [0, 1)",
        ),
        (vec!["--double-support", "1e-6"], "too short to resolve"),
        (
            vec!["--max-joint-speed", "0"],
            "joint-speed limit must be positive",
        ),
        (
            vec!["--max-touchdown-speed", "-1"],
            "touch-down speed limit must be positive",
        ),
        (vec!["--mu", "0"], "friction coefficient must be positive"),
        (
            vec!["--clearance", "-0.1"],
            "mid-swing clearance must lie in",
        ),
        (vec!["--grid", "1,1"], "segments"),
        (vec!["--model", "no_such_model"], "unknown model"),
    ] {
        let mut all = vec!["walk", "--quiet", "--out", out];
        all.extend(&args);
        let (ok, _, err) = biped(&all);
        assert!(!ok, "{args:?} was accepted");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!dir.exists(), "{args:?} left partial output in {out}");
    }
}
