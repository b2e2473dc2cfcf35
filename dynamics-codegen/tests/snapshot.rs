//! Golden snapshot of the generated code for a tiny fixture robot (prost-build style): a diff in
//! review shows what a generator change does to the output. Refresh with
//! `UPDATE_SNAPSHOTS=1 cargo test --release -p dynamics-codegen --test snapshot`.

const FIXTURE: &str = "name: pendulum_cart
planar: true
gravity: [0.0, -9.81]
links:
  - name: cart
    parent: world
    joint: { name: slide, type: prismatic, axis: [1.0, 0.0], limits: { lower: -1.0, upper: 1.0, effort: 50.0 } }
    mass: 2.0
  - name: pole
    parent: cart
    joint: { name: hinge, type: revolute, actuated: false }
    mass: 0.5
    shape: { rod: { length: 1.0 }, along: [0.0, -1.0] }
contacts:
  - { name: tip, link: pole, point: [0.0, -1.0] }
";

#[test]
fn generated_code_matches_the_snapshot() {
    let model = dynamics_codegen::Model::from_yaml(FIXTURE, "fixture/pendulum_cart.yaml").unwrap();
    let code = dynamics_codegen::generate_module(&model, "pendulum_cart", FIXTURE).unwrap();
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots/pendulum_cart.rs");
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some() {
        std::fs::write(&path, &code).unwrap();
    }
    let want =
        std::fs::read_to_string(&path).expect("snapshot exists (UPDATE_SNAPSHOTS=1 writes it)");
    if code != want {
        let first = code
            .lines()
            .zip(want.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(code.lines().count().min(want.lines().count()));
        panic!(
            "generated code differs from tests/snapshots/pendulum_cart.rs from line {}:\n  got:  {}\n  want: {}\n(UPDATE_SNAPSHOTS=1 to accept)",
            first + 1,
            code.lines().nth(first).unwrap_or(""),
            want.lines().nth(first).unwrap_or("")
        );
    }
    // a prismatic joint needs no trigonometry; the hinge gets one sin_cos per function at most
    // (whole identifiers: `qd_minus_slide` is an input)
    let mut words = code.split(|c: char| !c.is_ascii_alphanumeric() && c != '_');
    assert!(!words.any(|w| w == "s_slide" || w == "c_slide"));
    for f in code.split("pub fn ").skip(1) {
        assert!(
            f.matches(".sin_cos()").count() <= 1,
            "more than one sin_cos in `{}`",
            &f[..f.find('(').unwrap()]
        );
        // a function needing both sin and cos of the hinge gets them from one sin_cos
        assert!(
            !(f.contains(".sin()") && f.contains(".cos()")),
            "sin and cos computed separately"
        );
    }
}

/// `Trigonometry`: by default the joint angles' sines and cosines come four joints per call of
/// `width.sin_cos4` (four lanes in the AVX2 copy, two pairs in the other), a last one or two
/// joints from `width.sin_cos2` (an odd one out padded; the four-lane kernel in the AVX2 copy);
/// with `Libm` one `sin_cos` each, and no AVX2 copy of `aba`.
#[test]
fn trigonometry_option_selects_batches_or_one_libm_call_per_joint() {
    let gen = |n: usize, t| {
        let yaml = dynamics_codegen::testing::chain_model_yaml(n);
        let model = dynamics_codegen::Model::from_yaml(&yaml, "chain.yaml").unwrap();
        let options = dynamics_codegen::Options {
            trigonometry: t,
            ..Default::default()
        };
        dynamics_codegen::generate_module_with(&model, "chain", &yaml, options).unwrap()
    };
    // `aba` and its copies (the dispatching `aba`, `aba_avx2`, `aba_body`), up to the next
    // public function, without whitespace (prettyplease breaks lines where it likes).
    let aba = |code: &str| {
        let f = &code[code.find("pub fn aba(").unwrap()..];
        let f = &f[..f[1..].find("pub fn ").unwrap()];
        f.split_whitespace().collect::<String>()
    };
    let three = aba(&gen(3, dynamics_codegen::Trigonometry::Batched));
    assert_eq!(three.matches("width.sin_cos4(").count(), 1, "{three}");
    assert!(
        three.contains("[s_joint0,s_joint1,s_joint2,_]")
            && three.contains("q_joint2,0.0)")
            && !three.contains("sin_cos2")
            && !three.contains(".sin_cos()")
            && three.contains("#[target_feature(enable=\"avx2,fma\")]")
            && three.contains("dynamics_model::trig::Avx2::detect()"),
        "{three}"
    );
    let five = aba(&gen(5, dynamics_codegen::Trigonometry::Batched));
    assert_eq!(five.matches("width.sin_cos4(").count(), 1, "{five}");
    assert_eq!(five.matches("width.sin_cos2(").count(), 1, "{five}");
    assert!(!five.contains("trig::sin_cos2("), "{five}");
    assert!(five.contains("[s_joint4,_]"), "{five}");
    let libm = gen(3, dynamics_codegen::Trigonometry::Libm);
    let l = aba(&libm);
    assert_eq!(l.matches(".sin_cos()").count(), 3, "{l}");
    assert!(!libm.contains("sin_cos2") && !libm.contains("sin_cos4"));
    assert!(!l.contains("target_feature"), "{l}");
}
