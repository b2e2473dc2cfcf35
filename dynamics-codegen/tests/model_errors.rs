//! Every malformed model is rejected with file, line:column, field and reason, and no input
//! makes the compiler panic.

use dynamics_codegen::testing::Rng;
use dynamics_codegen::{Model, ModelError};

const BIPED: &str = include_str!("../../models/five_link_biped.yaml");

fn err(yaml: &str) -> ModelError {
    match Model::from_yaml(yaml, "bad.yaml") {
        Ok(_) => panic!("accepted a malformed model:\n{yaml}"),
        Err(e) => e,
    }
}

/// The biped with one textual substitution (which must apply).
fn biped_with(from: &str, to: &str) -> String {
    assert!(
        BIPED.contains(from),
        "fixture text `{from}` not in the biped"
    );
    BIPED.replacen(from, to, 1)
}

fn line_of(yaml: &str, needle: &str) -> usize {
    yaml.lines()
        .position(|l| l.contains(needle))
        .expect("needle present")
        + 1
}

fn check(e: &ModelError, yaml: &str, line_needle: &str, field: &str, reason: &str) {
    let shown = e.to_string();
    assert_eq!(e.file, "bad.yaml");
    assert_eq!(
        e.line,
        line_of(yaml, line_needle),
        "line of `{line_needle}` in: {shown}"
    );
    assert!(e.column > 0, "{shown}");
    assert_eq!(e.field, field, "{shown}");
    assert!(e.message.contains(reason), "`{reason}` not in: {shown}");
    assert!(
        shown.starts_with(&format!("bad.yaml:{}:{}: {field}: ", e.line, e.column)),
        "{shown}"
    );
}

#[test]
fn unknown_parent() {
    let y = biped_with("parent: stance_thigh", "parent: stance_thig");
    check(
        &err(&y),
        &y,
        "parent: stance_thig",
        "links[2].parent",
        "unknown parent link `stance_thig`",
    );
}

#[test]
fn cycle_of_parents() {
    let y = biped_with("parent: world", "parent: swing_shin");
    let e = err(&y);
    check(&e, &y, "parent: swing_shin", "links[0].parent", "cycle");
}

#[test]
fn duplicate_link_name() {
    let y = biped_with("- name: torso", "- name: stance_thigh");
    // the second `stance_thigh` stands where `torso` stood
    check(
        &err(&y),
        BIPED,
        "- name: torso",
        "links[2].name",
        "duplicate link name `stance_thigh`",
    );
}

#[test]
fn duplicate_joint_name() {
    let y = biped_with("name: swing_knee,", "name: swing_hip,");
    check(
        &err(&y),
        &y,
        "swing_hip, type: revolute, origin: [0.0, -0.5]",
        "links[4].joint.name",
        "duplicate joint name",
    );
}

#[test]
fn unknown_key() {
    let y = biped_with("    mass: 20.0", "    mass: 20.0\n    colour: red");
    let e = err(&y);
    check(
        &e,
        &y,
        "colour: red",
        "links[2].colour",
        "unknown field `colour`",
    );
}

#[test]
fn negative_mass() {
    let y = biped_with("mass: 20.0", "mass: -20.0");
    check(
        &err(&y),
        &y,
        "mass: -20.0",
        "links[2].mass",
        "must be non-negative",
    );
}

#[test]
fn massless_leaf_makes_m_singular() {
    let y = biped_with("    mass: 4.0\n    shape: { ellipsoid: { length: 0.5, radius: 0.05 }, along: [0.0, -1.0] }", "    mass: 0.0");
    let e = err(&y);
    check(&e, &y, "- name: swing_shin", "links[4]", "singular");
}

#[test]
fn zero_mass_virtual_link_is_allowed_when_m_stays_regular() {
    // a massless link between two joints, with mass beyond it
    let y = biped_with(
        "  - name: swing_shin\n    parent: swing_thigh",
        "  - name: knee_virtual\n    parent: swing_thigh\n    joint: { name: knee_offset, type: fixed, origin: [0.0, -0.25] }\n    mass: 0.0\n  - name: swing_shin\n    parent: knee_virtual",
    )
    .replace("swing_knee, type: revolute, origin: [0.0, -0.5]", "swing_knee, type: revolute, origin: [0.0, -0.25]");
    let m = Model::from_yaml(&y, "ok.yaml").unwrap();
    assert_eq!(m.nq, 5);
    assert_eq!(
        m.welded,
        [("knee_virtual".to_string(), "swing_thigh".to_string())]
    );
}

const SPATIAL: &str = "name: s\ngravity: [0.0, 0.0, -9.81]\nlinks:\n  - name: a\n    parent: world\n    joint: { name: j, type: revolute, axis: [0.0, 0.0, 1.0] }\n    mass: 1.0\n    inertia: [0.1, 0.1, 0.1, 0.0, 0.0, 0.0]\n";

#[test]
fn inertia_not_positive_definite() {
    let y = SPATIAL.replace(
        "[0.1, 0.1, 0.1, 0.0, 0.0, 0.0]",
        "[0.1, 0.1, 0.1, 0.5, 0.0, 0.0]",
    );
    check(
        &err(&y),
        &y,
        "inertia:",
        "links[0].inertia",
        "not positive definite",
    );
}

#[test]
fn inertia_breaking_the_triangle_inequality() {
    let y = SPATIAL.replace(
        "[0.1, 0.1, 0.1, 0.0, 0.0, 0.0]",
        "[0.1, 0.1, 0.5, 0.0, 0.0, 0.0]",
    );
    check(
        &err(&y),
        &y,
        "inertia:",
        "links[0].inertia",
        "triangle inequality",
    );
}

#[test]
fn zero_axis() {
    let y = SPATIAL.replace("axis: [0.0, 0.0, 1.0]", "axis: [0.0, 0.0, 0.0]");
    check(
        &err(&y),
        &y,
        "axis:",
        "links[0].joint.axis",
        "must not be zero",
    );
}

#[test]
fn nan_and_infinity() {
    let y = biped_with(
        "origin: [0.0, 0.5], limits: { lower: 0.0 } }",
        "origin: [0.0, .nan], limits: { lower: 0.0 } }",
    );
    check(&err(&y), &y, ".nan", "links[1].joint.origin[1]", "finite");
    let y = biped_with("mass: 7.0", "mass: .inf");
    check(&err(&y), &y, ".inf", "links[1].mass", "finite");
}

#[test]
fn contact_on_a_missing_link() {
    let y = biped_with("link: swing_shin,  point", "link: swing_foot,  point");
    check(
        &err(&y),
        &y,
        "name: swing_foot,  link: swing_foot",
        "contacts[1].link",
        "unknown link `swing_foot`",
    );
}

#[test]
fn wrong_vector_length_and_bad_base() {
    let y = biped_with("gravity: [0.0, -9.81]", "gravity: [0.0, -9.81, 0.0]");
    check(
        &err(&y),
        &y,
        "gravity:",
        "gravity",
        "expected 2 numbers in a planar model",
    );
    let y = biped_with("base: stance_shin", "base: ankle");
    check(&err(&y), &y, "base: ankle", "base", "unknown link `ankle`");
    let y = biped_with(
        "base: stance_shin",
        "base: { link: swing_shin, at: stance_foot }",
    );
    check(
        &err(&y),
        &y,
        "base: {",
        "base.at",
        "not on link `swing_shin`",
    );
}

#[test]
fn syntax_errors_carry_a_position() {
    let e = err("name: x\nlinks: [\n");
    assert_eq!(e.file, "bad.yaml");
    assert!(e.line >= 2, "{e}");
    let e = err(&biped_with("mass: 7.0", "mass: seven"));
    assert_eq!(e.line, line_of(BIPED, "mass: 7.0"), "{e}");
}

/// Mutated versions of valid models: every one is accepted or rejected with an error, none
/// panics.
#[test]
fn mutated_yaml_never_panics() {
    let seeds = [BIPED, SPATIAL];
    let tokens = [
        "-",
        "0",
        "1e308",
        ".nan",
        "[",
        "]",
        "{",
        "}",
        ":",
        ",",
        " ",
        "\n",
        "world",
        "torso",
        "fixed",
        "prismatic",
        "axis: [0, 0]",
        "mass: 0",
        "base: torso",
        "- ",
        "'",
        "\"",
        "#",
        "&a",
        "*a",
        "!!str",
    ];
    let mut r = Rng::new(99);
    let mut rejected = 0;
    let mut n = 0;
    for round in 0..3000 {
        let base = seeds[round % seeds.len()];
        let mut text: Vec<char> = base.chars().collect();
        for _ in 0..1 + r.below(4) {
            let pos = r.below(text.len() + 1);
            match r.below(4) {
                0 if pos < text.len() => {
                    text.remove(pos);
                }
                1 => {
                    let t = tokens[r.below(tokens.len())];
                    for (k, ch) in t.chars().enumerate() {
                        text.insert((pos + k).min(text.len()), ch);
                    }
                }
                2 if pos < text.len() => {
                    // swap a digit for another number-ish character
                    text[pos] = ['0', '9', '-', '.', 'e'][r.below(5)];
                }
                _ => {
                    // delete a whole line
                    let s: String = text.iter().collect();
                    let lines: Vec<&str> = s.lines().collect();
                    let k = r.below(lines.len().max(1));
                    let kept: Vec<&str> = lines
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| *i != k)
                        .map(|(_, l)| *l)
                        .collect();
                    text = (kept.join("\n") + "\n").chars().collect();
                }
            }
        }
        let y: String = text.iter().collect();
        // the derivative generator too, on every tenth accepted mutant (it is the slow part)
        let options = dynamics_codegen::Options {
            derivatives: round % 10 == 0,
            ..Default::default()
        };
        let result = std::panic::catch_unwind(|| match Model::from_yaml(&y, "fuzz.yaml") {
            Ok(m) => dynamics_codegen::generate_module_with(&m, "fuzz", &y, options)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            Err(e) => {
                assert!(!e.message.is_empty());
                Err(e.to_string())
            }
        });
        match result {
            Ok(Err(_)) => rejected += 1,
            Ok(Ok(())) => {}
            Err(_) => panic!("the compiler panicked on:\n{y}"),
        }
        n += 1;
    }
    assert!(
        rejected > n / 4,
        "mutations should mostly break the model ({rejected}/{n})"
    );
}

#[test]
fn joint_limits_out_of_order_or_not_positive() {
    let knee =
        "joint: { name: stance_knee, type: revolute, origin: [0.0, 0.5], limits: { lower: 0.0 } }";
    let with = |limits: &str| {
        biped_with(
            knee,
            &format!("joint: {{ name: stance_knee, type: revolute, origin: [0.0, 0.5], limits: {limits} }}"),
        )
    };
    let y = with("{ lower: 1.0, upper: -1.0 }");
    check(
        &err(&y),
        &y,
        "limits:",
        "links[1].joint.limits",
        "lower 1 is above upper -1",
    );
    let y = with("{ velocity: 0.0 }");
    check(
        &err(&y),
        &y,
        "limits:",
        "links[1].joint.limits.velocity",
        "must be positive",
    );
    let y = with("{ effort: -3.0 }");
    check(
        &err(&y),
        &y,
        "limits:",
        "links[1].joint.limits.effort",
        "must be positive",
    );
    let y = with("{ lower: 0.0, upper: 2.6, torque: 5.0 }");
    assert!(err(&y).to_string().contains("torque"), "{}", err(&y));
    // Given, they reach the model in q order; absent, they are infinite.
    let y = with("{ lower: 0.0, upper: 2.6, velocity: 10.0 }");
    let m = Model::from_yaml(&y, "ok.yaml").unwrap();
    let k = m
        .joint_names
        .iter()
        .position(|j| j == "stance_knee")
        .unwrap();
    let l = m.limits()[k];
    assert_eq!((l.lower, l.upper, l.velocity), (0.0, 2.6, 10.0));
    assert_eq!(l.effort, f64::INFINITY);
    assert_eq!(m.limits()[0], dynamics_codegen::model::Limits::NONE);
}

#[test]
fn leg_swap_mistakes_are_located_at_their_key() {
    let swap = "  links: [[stance_shin, swing_shin], [stance_thigh, swing_thigh]]";
    let cases: [(&str, &str, &str, &str, &str); 6] = [
        (
            "  feet: [stance_foot, swing_foot]",
            "  feet: [stance_foot, swing_fot]",
            "leg_swap.feet[1]",
            "unknown contact `swing_fot`",
            "feet:",
        ),
        (
            "  feet: [stance_foot, swing_foot]",
            "  feet: [stance_foot]",
            "leg_swap.feet",
            "name two contacts",
            "feet:",
        ),
        (
            swap,
            "  links: [[stance_shin, swing_shin], [stance_thigh, swing_thig]]",
            "leg_swap.links[1][1]",
            "unknown link `swing_thig`",
            "links: [[",
        ),
        (
            swap,
            "  links: [[stance_shin, swing_shin], [stance_thigh, swing_shin]]",
            "leg_swap.links[1][1]",
            "link `swing_shin` is in two pairs",
            "links: [[",
        ),
        (
            swap,
            "  links: [[stance_shin, swing_shin], [torso]]",
            "leg_swap.links[1]",
            "a pair is two links",
            "links: [[",
        ),
        (
            swap,
            "  links: [[stance_shin, swing_thigh], [stance_thigh, swing_shin]]",
            "leg_swap.links",
            "the feet's links must be a pair, [stance_shin, swing_shin]",
            "links: [[",
        ),
    ];
    for (from, to, field, reason, line) in cases {
        let y = biped_with(from, to);
        check(&err(&y), &y, line, field, reason);
    }
    // A prismatic joint has no angle to relabel.
    let y = biped_with(
        "joint: { name: stance_hip, type: revolute, origin: [0.0, 0.5] }",
        "joint: { name: stance_hip, type: prismatic, origin: [0.0, 0.5], axis: [0.0, 1.0] }",
    );
    // (a mapping's position is that of its first key)
    check(
        &err(&y),
        &y,
        "  feet:",
        "leg_swap",
        "revolute joints only (joint `stance_hip` is prismatic)",
    );
}

#[test]
fn the_leg_swap_is_design_s_matrix_and_an_involution() {
    let m = Model::from_yaml(BIPED, "models/five_link_biped.yaml").unwrap();
    let a = m.leg_swap_matrix().unwrap();
    // DESIGN §2
    let design = [
        1., 1., 1., 1., 1., 0., 0., 0., 0., -1., 0., 0., 0., -1., 0., 0., 0., -1., 0., 0., 0., -1.,
        0., 0., 0.,
    ];
    assert_eq!(a, design);
    // The seven-link biped's arms: each takes the other's shoulder angle; A² = I.
    let seven = include_str!("../../models/seven_link_biped.yaml");
    let m = Model::from_yaml(seven, "models/seven_link_biped.yaml").unwrap();
    let a = m.leg_swap_matrix().unwrap();
    let n = m.nq;
    for i in 0..n {
        for j in 0..n {
            let aa: f64 = (0..n).map(|k| a[i * n + k] * a[k * n + j]).sum();
            assert_eq!(aa, if i == j { 1.0 } else { 0.0 }, "A² at ({i}, {j})");
        }
    }
    let (s, w) = (5, 6);
    assert_eq!(m.joint_names[s], "stance_shoulder");
    assert_eq!(a[w * n + s], 1.0);
    assert_eq!(a[s * n + w], 1.0);
    // Without the key there is none, and the floating-base variant has none either.
    let plain = BIPED.split("leg_swap:").next().unwrap();
    assert!(Model::from_yaml(plain, "x.yaml")
        .unwrap()
        .leg_swap
        .is_none());
    assert!(m.with_floating_base().unwrap().leg_swap.is_none());
}
