//! URDF in (issue 18, first part): the conversion's conventions checked against hand
//! calculations, the real robots of `models/urdf/` (from `scripts/fetch_urdf.sh`) checked for
//! physics with the runtime recursive algorithms, and every malformed file a located error.

use dynamics_codegen::urdf::UrdfOptions;
use dynamics_codegen::{runtime, urdf, urdf_export, Model};
use nalgebra::DVector;

fn convert(text: &str) -> Model {
    urdf::model(text, "test.urdf", &UrdfOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

/// Two links: the first turns about z with its inertial frame rolled by π/2 (so its I_zz in
/// the link frame is the URDF's I_yy); the second on a joint pitched by π/2 (its axis z becomes
/// the world's −x… at q = 0: Ry(π/2) z = x), a point mass at (0, 0.5, 0) of its frame.
const TWO_LINKS: &str = r#"<?xml version="1.0"?>
<robot name="two-links">
  <link name="world"/>
  <joint name="world_joint" type="fixed"><parent link="world"/><child link="base"/></joint>
  <link name="base"/>
  <joint name="j1" type="continuous">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.5 0 0" rpy="1.5707963267948966 0 0"/>
      <mass value="2"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="3"/>
    </inertial>
  </link>
  <joint name="j-2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="1 0 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="2"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0 0.5 0"/><mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
  </link>
  <joint name="tool" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="0 1 0"/></joint>
  <link name="tip"><inertial><mass value="0.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
</robot>
"#;

#[test]
fn origins_axes_and_inertial_frames_follow_urdf() {
    let m = convert(TWO_LINKS);
    assert_eq!(m.nq, 2);
    assert_eq!(m.joint_names, ["j1", "j_2"]);
    assert!((m.total_mass() - 3.5).abs() < 1e-12);
    // COM of l2 + tip at q = 0: l2's point mass at (1, 0.5, 0), the tip at (1, 1, 0).
    let c0 = runtime::center_of_mass(&m, &[0.0, 0.0]);
    let expect = (2.0 * 0.5 + 1.0 * 1.0 + 0.5 * 1.0) / 3.5;
    assert!((c0[0] - expect).abs() < 1e-12, "{c0}");
    // j2 turns about the world's x at q1 = 0 (pitched z): by π/2 it takes (1, 0.5, 0) to
    // (1, 0, 0.5).
    let c1 = runtime::center_of_mass(&m, &[0.0, std::f64::consts::FRAC_PI_2]);
    let z = (1.0 * 0.5 + 0.5 * 1.0) / 3.5;
    assert!((c1[2] - z).abs() < 1e-12 && c1[1].abs() < 1e-12, "{c1}");
    // M₁₁ at q = (0, π/2): l1's I_zz in its link frame is the URDF's I_yy = 2 (the inertial
    // frame is rolled), plus m r² = 2·0.25; l2 at distance 1 from z (at (1, 0, 0.5)), the tip
    // at (1, 0, 1): 1·1 + 0.5·(1 + 0.01 about its own z: I_zz of the tip in the world = 0.01).
    let mm = runtime::mass_matrix(&m, &[0.0, std::f64::consts::FRAC_PI_2]);
    let m11 = 2.0 + 0.5 + 1.0 + 0.5 * 1.0 + 0.01;
    assert!((mm[(0, 0)] - m11).abs() < 1e-12, "M = {mm}");
}

#[test]
fn the_converted_yaml_is_a_model_of_its_own() {
    let c = urdf::to_yaml(TWO_LINKS, "test.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(c.yaml.lines().count(), c.source_lines.len());
    assert!(c
        .yaml
        .contains("limits: { lower: -1.0, upper: 1.0, velocity: 2.0, effort: 10.0 }"));
    let limits = convert(TWO_LINKS).limits();
    let j2 = limits[1];
    assert_eq!(
        (j2.lower, j2.upper, j2.velocity, j2.effort),
        (-1.0, 1.0, 2.0, 10.0)
    );
    // The continuous joint has no range.
    assert_eq!(limits[0], dynamics_codegen::model::Limits::NONE);
    let back = Model::from_yaml(&c.yaml, "converted.yaml").unwrap();
    let direct = convert(TWO_LINKS);
    let q = [0.3, -0.7];
    assert_eq!(
        runtime::mass_matrix(&back, &q),
        runtime::mass_matrix(&direct, &q)
    );
}

/// Physics of a converted robot at random states: M symmetric positive definite, ABA equal to
/// M⁻¹(τ − h), and energy conserved along a passive motion (RK4, 2 ms steps, 0.2 s).
fn physics(m: &Model, seed: u64) {
    let n = m.nq;
    let mut s = seed;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..5 {
        let q: Vec<f64> = (0..n).map(|_| 1.5 * rnd()).collect();
        let qd: Vec<f64> = (0..n).map(|_| rnd()).collect();
        let tau: Vec<f64> = (0..n).map(|_| 5.0 * rnd()).collect();
        let mm = runtime::mass_matrix(m, &q);
        assert!((&mm - mm.transpose()).amax() < 1e-12 * mm.amax());
        let chol = mm.clone().cholesky().expect("M positive definite");
        let h = runtime::bias(m, &q, &qd);
        let qdd = chol.solve(&(DVector::from_vec(tau.clone()) - h));
        let aba = runtime::aba(m, &q, &qd, &tau);
        assert!(
            (&aba - &qdd).amax() < 1e-9 * (1.0 + qdd.amax()),
            "{aba} vs {qdd}"
        );
    }
    let energy =
        |q: &[f64], qd: &[f64]| runtime::kinetic_energy(m, q, qd) + runtime::potential_energy(m, q);
    let mut x: Vec<f64> = (0..2 * n)
        .map(|i| if i < n { rnd() } else { 0.5 * rnd() })
        .collect();
    let e0 = energy(&x[..n], &x[n..]);
    let f = |x: &[f64]| -> Vec<f64> {
        let a = runtime::aba(m, &x[..n], &x[n..], &vec![0.0; n]);
        x[n..].iter().copied().chain(a.iter().copied()).collect()
    };
    let h = 2e-3;
    for _ in 0..100 {
        let k1 = f(&x);
        let k2 = f(&x
            .iter()
            .zip(&k1)
            .map(|(a, b)| a + 0.5 * h * b)
            .collect::<Vec<_>>());
        let k3 = f(&x
            .iter()
            .zip(&k2)
            .map(|(a, b)| a + 0.5 * h * b)
            .collect::<Vec<_>>());
        let k4 = f(&x
            .iter()
            .zip(&k3)
            .map(|(a, b)| a + h * b)
            .collect::<Vec<_>>());
        for i in 0..2 * n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let e1 = energy(&x[..n], &x[n..]);
    let scale = m.total_mass() * 9.81;
    assert!((e1 - e0).abs() < 1e-6 * scale, "energy {e0} → {e1}");
}

fn welding(joints: &[&str]) -> UrdfOptions {
    UrdfOptions {
        weld: joints.iter().map(|s| s.to_string()).collect(),
        ..UrdfOptions::default()
    }
}

fn robot(file: &str, o: &UrdfOptions) -> Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models/urdf")
        .join(file);
    Model::from_file_with(&path, o).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_panda_and_the_ur5_convert_and_obey_the_physics() {
    // The Panda's second finger mimics the first: both welded, a 7-joint arm.
    let panda = robot(
        "panda.urdf",
        &welding(&["panda_finger_joint1", "panda_finger_joint2"]),
    );
    assert_eq!(panda.nq, 7);
    assert_eq!(panda.joint_names[0], "panda_joint1");
    // Total mass: the URDF's masses summed (link0 and the welded hand and fingers included).
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/urdf/panda.urdf"),
    )
    .unwrap();
    // The base link is welded to the world: it never moves, its mass leaves the model.
    let all = urdf_masses(&text);
    let base = urdf_masses(&text[..text.find("</link>").unwrap()]);
    assert!(base > 0.5);
    assert!(
        (panda.total_mass() - (all - base)).abs() < 1e-9,
        "{} vs {all} − {base}",
        panda.total_mass()
    );
    physics(&panda, 7);
    let ur5 = robot("ur5_robot.urdf", &UrdfOptions::default());
    assert_eq!(ur5.nq, 6);
    assert_eq!(ur5.joint_names[0], "shoulder_pan_joint");
    physics(&ur5, 11);
}

/// Σ of `<mass value>` in a URDF, read independently of the converter (a plain text scan).
fn urdf_masses(text: &str) -> f64 {
    text.split("<mass")
        .skip(1)
        .map(|s| {
            let v = s.split("value=\"").nth(1).unwrap();
            v[..v.find('"').unwrap()].parse::<f64>().unwrap()
        })
        .sum()
}

#[test]
fn a_malformed_urdf_is_an_error_at_its_line() {
    let mimic = r#"<robot name="r">
  <link name="a"/>
  <link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <mimic joint="k"/></joint>
</robot>"#;
    let plain = mimic.replace("<mimic joint=\"k\"/>", "");
    let mimic = mimic.to_string();
    let cases: Vec<(String, &str)> = vec![
        (mimic.clone(), "test.urdf:5:5: joint `j`: mimics `k`"),
        (plain.replace("type=\"revolute\"", "type=\"floating\""), "test.urdf:4:3: joint `j`: type `floating`"),
        (plain.replace("type=\"revolute\"", "type=\"spherical\""), "type `spherical`: expected"),
        (plain.replace("<child link=\"b\"/>", "<child link=\"c\"/>"), "test.urdf:4:3: joint `j`: names link `c`"),
        (plain.replace("value=\"1\"", "value=\"heavy\""), "test.urdf:3:28: link `b`: `value=\"heavy\"`"),
        (plain.replace("xyz=\"0 0 1\"", "xyz=\"0 0\""), "expected 3 finite numbers"),
        (plain.replace("</robot>", ""), "test.urdf:1:1: xml: the root node was opened but never closed"),
        (plain.replace("<robot", "<robt").replace("</robot>", "</robt>"), "not <robot>"),
        // A check of the model (a joint that moves no mass) reported at the URDF's line.
        (plain.replace("<mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/>", ""), "test.urdf:"),
    ];
    for (text, expect) in cases {
        let e = urdf::model(&text, "test.urdf", &UrdfOptions::default())
            .expect_err(expect)
            .to_string();
        assert!(e.contains(expect), "expected `{expect}` in: {e}");
    }
    // Welding the mimic joint makes it a model (the other joint moves the welded link's mass);
    // welding a joint the file lacks is an error.
    let two = mimic.replace(
        "</robot>",
        r#"<link name="c"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="k" type="revolute"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/></joint>
</robot>"#,
    );
    assert!(urdf::model(&two, "test.urdf", &UrdfOptions::default()).is_err());
    let welded = urdf::model(&two, "test.urdf", &welding(&["j"])).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(welded.joint_names, ["k"]);
    let e = urdf::model(TWO_LINKS, "test.urdf", &welding(&["nope"])).unwrap_err();
    assert!(e.to_string().contains("`nope` is no joint"), "{e}");
}

#[test]
fn solo12_with_a_floating_base_and_four_feet() {
    let feet = ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"];
    let o = UrdfOptions {
        floating: true,
        contacts: feet.map(urdf::UrdfContact::at_origin).to_vec(),
        ..UrdfOptions::default()
    };
    let solo = robot("solo12.urdf", &o);
    assert_eq!(solo.nq, 18);
    assert_eq!(&solo.joint_names[..6], urdf::FLOATING_JOINTS.map(|j| j.0));
    assert_eq!(solo.contacts.len(), 4);
    physics(&solo, 5);
    // Standing with the legs bent, moving: the contact algorithm with all four feet held
    // (12 rows) gives accelerations that keep every foot still (J q̈ + J̇ q̇ = 0), and the
    // impulse map of a landing zeroes every foot's velocity and takes energy out.
    let n = solo.nq;
    let mut q = vec![0.0; n];
    q[2] = 0.25;
    for leg in 0..4 {
        q[6 + 3 * leg + 1] = if leg < 2 { 0.8 } else { -0.8 };
        q[6 + 3 * leg + 2] = if leg < 2 { -1.6 } else { 1.6 };
    }
    let qd: Vec<f64> = (0..n).map(|i| 0.3 * ((i as f64) * 1.7).sin()).collect();
    let tau: Vec<f64> = (0..n)
        .map(|i| if i < 6 { 0.0 } else { (i as f64).cos() })
        .collect();
    feet_held_then_landing(&solo, &q, &qd, &tau);
}

/// All the model's contacts held by the contact algorithm (J q̈ + J̇ q̇ = 0 for each), then all
/// landing at once: the impulse map zeroes each contact's velocity and takes energy out.
fn feet_held_then_landing(m: &Model, q: &[f64], qd: &[f64], tau: &[f64]) {
    let nc = m.contacts.len();
    let all = vec![true; nc];
    let (qdd, forces) = runtime::constrained_dynamics(m, q, qd, tau, &all).unwrap();
    assert_eq!(forces.len(), nc);
    for c in 0..nc {
        let j = runtime::contact_jacobian(m, q, c);
        let acc = &j * &qdd + runtime::contact_drift(m, q, qd, c);
        assert!(acc.amax() < 1e-9, "contact {c}: {acc}");
    }
    let (qd_plus, impulses) = runtime::impulse(m, q, qd, &all).unwrap();
    assert_eq!(impulses.len(), nc);
    for c in 0..nc {
        let v = runtime::contact_jacobian(m, q, c) * &qd_plus;
        assert!(v.amax() < 1e-10, "contact {c} after the impact: {v}");
    }
    let before = runtime::kinetic_energy(m, q, qd);
    let after = runtime::kinetic_energy(m, q, qd_plus.as_slice());
    assert!(after <= before + 1e-12, "{before} → {after}");
}

/// M(q), h(q, q̇) and q̈ of the converted Panda, UR5, Solo-12 and G1 against Pinocchio reading
/// the same URDF (`tests/urdf_oracle/*.json`, written by `scripts/pinocchio_oracle.py`; the
/// Panda's fingers locked at zero as the converter welds them; the floating bases as Pinocchio's
/// composite root joint of prismatic x, y, z and revolute z, y, x — the converter's
/// coordinates): an independent check of the conversion's conventions.
#[test]
fn the_urdf_robots_agree_with_pinocchio() {
    let floating = UrdfOptions {
        floating: true,
        ..UrdfOptions::default()
    };
    for (file, o) in [
        (
            "panda",
            welding(&["panda_finger_joint1", "panda_finger_joint2"]),
        ),
        ("ur5_robot", UrdfOptions::default()),
        ("solo12", floating.clone()),
        ("g1_29dof", floating),
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../tests/urdf_oracle")
            .join(format!("{file}.json"));
        let text = std::fs::read_to_string(&path).unwrap();
        let oracle: serde_json::Value = serde_json::from_str(&text).unwrap();
        let m = robot(&format!("{file}.urdf"), &o);
        let joints: Vec<&str> = oracle["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap())
            .collect();
        assert_eq!(m.joint_names, joints, "{file}: joint order");
        let vec = |v: &serde_json::Value| -> Vec<f64> {
            v.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        let mut worst: f64 = 0.0;
        for case in oracle["cases"].as_array().unwrap() {
            let (q, qd, tau) = (vec(&case["q"]), vec(&case["qd"]), vec(&case["tau"]));
            let mm = runtime::mass_matrix(&m, &q);
            for (i, row) in case["mass_matrix"].as_array().unwrap().iter().enumerate() {
                for (j, v) in vec(row).iter().enumerate() {
                    worst = worst.max((mm[(i, j)] - v).abs() / (1.0 + v.abs()));
                }
            }
            let pairs = [
                (runtime::bias(&m, &q, &qd), vec(&case["bias"])),
                (runtime::aba(&m, &q, &qd, &tau), vec(&case["qdd"])),
            ];
            for (ours, theirs) in pairs {
                for (a, b) in ours.iter().zip(&theirs) {
                    worst = worst.max((a - b).abs() / (1.0 + b.abs()));
                }
            }
        }
        println!(
            "{file}: worst relative difference from {} {worst:.1e}",
            oracle["oracle"]
        );
        assert!(worst < 1e-10, "{file}: {worst:e}");
    }
}

#[test]
fn the_cli_converts_compiles_and_locates_errors() {
    let bin = env!("CARGO_BIN_EXE_dynamics-codegen");
    let dir = std::env::temp_dir().join(format!("urdf-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("two.urdf");
    std::fs::write(&urdf, TWO_LINKS).unwrap();
    let run = |args: &[&str]| std::process::Command::new(bin).args(args).output().unwrap();
    // convert writes a YAML that is a model; compiling the URDF writes a module.
    let yaml = dir.join("two.yaml");
    let out = run(&[
        "convert",
        urdf.to_str().unwrap(),
        "-o",
        yaml.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(Model::from_file(&yaml).is_ok());
    let rs = dir.join("two.rs");
    let out = run(&[urdf.to_str().unwrap(), "-o", rs.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read_to_string(&rs)
        .unwrap()
        .contains("pub mod two_links"));
    // A URDF error: exit 1, file:line:col and the element.
    let bad = dir.join("bad.urdf");
    std::fs::write(
        &bad,
        TWO_LINKS.replace("type=\"continuous\"", "type=\"floating\""),
    )
    .unwrap();
    let out = run(&[bad.to_str().unwrap(), "--check"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("bad.urdf:6:3: joint `j1`: type `floating`"),
        "{err}"
    );
    // export-urdf writes a URDF that reads back; a model error is its file and line, exit 1.
    let exported = dir.join("two_again.urdf");
    let out = run(&[
        "export-urdf",
        yaml.to_str().unwrap(),
        "-o",
        exported.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        Model::from_file(&exported).unwrap().joint_names,
        Model::from_file(&yaml).unwrap().joint_names
    );
    let bad_yaml = dir.join("bad.yaml");
    std::fs::write(&bad_yaml, "name: x\nplanar: true\nlinks: 3\n").unwrap();
    let out = run(&["export-urdf", bad_yaml.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("bad.yaml:3"), "{err}");
    assert!(out.stdout.is_empty());
    // URDF-only flags on a YAML model: exit 2, said why.
    let out = run(&[yaml.to_str().unwrap(), "--weld", "j1", "--check"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--weld, --contacts and --overlay are for URDF models"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The overlay beside a URDF: a floating base, welds, and contacts at a link's origin or at a
/// point of it; its errors located in the overlay file.
#[test]
fn an_overlay_sets_the_floating_base_welds_and_contact_points() {
    let overlay = "floating: true\n\
                   contacts:\n  \
                     - FL_FOOT\n  \
                     - { name: fl_knee_pad, link: FL_LOWER_LEG, point: [0.0, 0.01, -0.05] }\n";
    let o = UrdfOptions::from_overlay(overlay, "solo12.overlay.yaml").unwrap();
    assert!(o.floating);
    assert_eq!(o.contacts[0], urdf::UrdfContact::at_origin("FL_FOOT"));
    let solo = robot("solo12.urdf", &o);
    assert_eq!(solo.nq, 18);
    let names: Vec<&str> = solo.contacts.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["FL_FOOT", "fl_knee_pad"]);
    assert_eq!(solo.contacts[1].point, [0.0, 0.01, -0.05]);
    assert_eq!(
        solo.links[solo.contacts[1].link].name, "FL_LOWER_LEG",
        "the pad is on the lower leg"
    );
    // The pad is 5 cm below the knee-to-foot segment's origin: its Jacobian differs from the
    // foot's and from the link origin's by the lever arm.
    let q: Vec<f64> = (0..18).map(|i| 0.2 * (i as f64).sin()).collect();
    let (foot, pad) = (
        runtime::contact_jacobian(&solo, &q, 0),
        runtime::contact_jacobian(&solo, &q, 1),
    );
    assert!((foot - &pad).amax() > 1e-3);
    // Flags add to the overlay.
    let both = o.clone().merged(UrdfOptions {
        contacts: vec![urdf::UrdfContact::at_origin("FR_FOOT")],
        ..UrdfOptions::default()
    });
    assert_eq!(both.contacts.len(), 3);
    assert!(both.floating);
    // Errors: an unknown key, a malformed contact, a link the URDF does not have.
    let e = UrdfOptions::from_overlay("floating: true\nfloat: 1\n", "o.yaml").unwrap_err();
    assert_eq!((e.file.as_str(), e.line), ("o.yaml", 2), "{e}");
    assert!(e.to_string().contains("float"), "{e}");
    let e = UrdfOptions::from_overlay("contacts:\n  - { link: X, point: [1, 2] }\n", "o.yaml")
        .unwrap_err();
    assert!(e.to_string().contains("a contact is a link name or"), "{e}");
    assert_eq!(e.line, 2, "{e}");
    let o = UrdfOptions::from_overlay("contacts: [NO_SUCH_LINK]\n", "o.yaml").unwrap();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/urdf/solo12.urdf");
    let e = Model::from_file_with(&path, &o).unwrap_err();
    assert!(
        e.to_string()
            .contains("`NO_SUCH_LINK` is no link of the file"),
        "{e}"
    );
    let e = UrdfOptions::from_overlay_file("no/such/overlay.yaml").unwrap_err();
    assert!(e.to_string().contains("no/such/overlay.yaml"), "{e}");
}

#[test]
fn the_cli_reads_an_overlay() {
    let bin = env!("CARGO_BIN_EXE_dynamics-codegen");
    let dir = std::env::temp_dir().join(format!("urdf-overlay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let overlay = dir.join("solo12.overlay.yaml");
    std::fs::write(
        &overlay,
        "floating: true\ncontacts: [FL_FOOT, FR_FOOT, HL_FOOT, HR_FOOT]\n",
    )
    .unwrap();
    let solo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/urdf/solo12.urdf");
    let run = |args: &[&str]| std::process::Command::new(bin).args(args).output().unwrap();
    let check = |model: &std::path::Path| {
        let out = run(&[
            model.to_str().unwrap(),
            "--check",
            "--overlay",
            overlay.to_str().unwrap(),
        ]);
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (code, err) = check(&solo);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("18 dofs") && err.contains("4 contacts"),
        "{err}"
    );
    // An overlay's error: exit 1, the overlay's file and line.
    std::fs::write(&overlay, "floating: yes please\n").unwrap();
    let (code, err) = check(&solo);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("solo12.overlay.yaml:1:"), "{err}");
    // On a YAML model the overlay is an error of usage (exit 2).
    let yaml = dir.join("m.yaml");
    std::fs::write(&yaml, dynamics_codegen::testing::chain_model_yaml(2)).unwrap();
    let (code, err) = check(&yaml);
    assert_eq!(code, Some(2), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A humanoid: the Unitree G1 (29 joints, floating base: 35 dofs) from its URDF and the overlay
/// beside it (`models/urdf/g1_29dof.overlay.yaml`: the floating base and both feet). Physics
/// by the runtime recursive algorithms on the converted model — M, ABA against M⁻¹(τ − h),
/// energy, power balance under constant torques — then the contact algorithm with both feet
/// held and the impulse map of a landing.
#[test]
fn the_g1_humanoid_from_its_urdf_and_overlay() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/urdf");
    let o = UrdfOptions::from_overlay_file(dir.join("g1_29dof.overlay.yaml")).unwrap();
    let g1 = robot("g1_29dof.urdf", &o);
    let n = g1.nq;
    assert_eq!(n, 35);
    let names: Vec<&str> = g1.contacts.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["left_foot", "right_foot"]);
    assert!((g1.total_mass() - 33.3).abs() < 2.0, "{}", g1.total_mass());
    physics(&g1, 11);

    // Power balance: with constant joint torques (none on the six virtual joints),
    // E(T) − E(0) = ∫ q̇ᵀτ dt along the motion (RK4 on (q, q̇, W)).
    let tau: Vec<f64> = (0..n)
        .map(|i| if i < 6 { 0.0 } else { 0.5 * (i as f64).sin() })
        .collect();
    let energy = |q: &[f64], qd: &[f64]| {
        runtime::kinetic_energy(&g1, q, qd) + runtime::potential_energy(&g1, q)
    };
    let f = |x: &[f64]| -> Vec<f64> {
        let a = runtime::aba(&g1, &x[..n], &x[n..2 * n], &tau);
        let power: f64 = x[n..2 * n].iter().zip(&tau).map(|(v, t)| v * t).sum();
        x[n..2 * n]
            .iter()
            .copied()
            .chain(a.iter().copied())
            .chain([power])
            .collect()
    };
    let mut x: Vec<f64> = (0..2 * n + 1)
        .map(|i| match i {
            _ if i < n => 0.2 * ((i as f64) * 0.9).sin(),
            _ if i < 2 * n => 0.3 * ((i as f64) * 1.3).cos(),
            _ => 0.0,
        })
        .collect();
    let e0 = energy(&x[..n], &x[n..2 * n]);
    // The wrists' small inertias make the motion stiff: RK4 needs h = 2.5e-4 for a 1e-7
    // relative balance over 0.2 s (at 1e-3 the integration error is 3.6e-4 J of 42 J).
    let h = 2.5e-4;
    for _ in 0..800 {
        let step = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> {
            x.iter().zip(k).map(|(a, b)| a + s * b).collect()
        };
        let k1 = f(&x);
        let k2 = f(&step(&x, &k1, 0.5 * h));
        let k3 = f(&step(&x, &k2, 0.5 * h));
        let k4 = f(&step(&x, &k3, h));
        for i in 0..2 * n + 1 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    let e1 = energy(&x[..n], &x[n..2 * n]);
    let work = x[2 * n];
    assert!(
        (e1 - e0 - work).abs() < 1e-7 * g1.total_mass() * 9.81,
        "ΔE = {} against the work {work}",
        e1 - e0
    );

    // Standing, moving: both feet held (6 rows), then both landing.
    let q: Vec<f64> = (0..n)
        .map(|i| if i == 2 { 0.75 } else { 0.1 * (i as f64).sin() })
        .collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.4 * ((i as f64) * 0.7).cos()).collect();
    feet_held_then_landing(&g1, &q, &qd, &tau);
}

/// `export-urdf`, read back by the URDF reader, is the same robot: M, q̈ = ABA, the energies and
/// JᵀJ of every contact agree to round-off at random states (the world turned so that gravity
/// is −z changes none of them), for the bipeds, chains and random planar and spatial trees with
/// prismatic joints, unbounded and bounded.
#[test]
fn an_exported_urdf_reads_back_to_the_same_dynamics() {
    use dynamics_codegen::testing::{chain_model_yaml, random_model_yaml, Rng};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut models: Vec<Model> = ["five_link_biped", "seven_link_biped"]
        .iter()
        .map(|f| Model::from_file(&root.join(format!("models/{f}.yaml"))).unwrap())
        .collect();
    for n in [5, 10] {
        models.push(Model::from_yaml(&chain_model_yaml(n), "chain.yaml").unwrap());
    }
    for seed in 0..12 {
        let yaml = random_model_yaml(seed, 3 + seed as usize % 6, seed % 2 == 0);
        models.push(Model::from_yaml(&yaml, "random.yaml").unwrap());
    }
    for m in &mut models {
        // URDF has no gravity: its readers assume 9.81 m/s² (the random trees' is 9.817).
        let norm = m.gravity.iter().map(|g| g * g).sum::<f64>().sqrt();
        m.gravity = m.gravity.map(|g| g * urdf_export::STANDARD_GRAVITY / norm);
    }
    let mut rng = Rng::new(7);
    for m in &models {
        let text = urdf_export::to_urdf(m);
        let o = UrdfOptions {
            contacts: m
                .contacts
                .iter()
                .map(|c| urdf::UrdfContact::at_origin(&c.name))
                .collect(),
            ..UrdfOptions::default()
        };
        let back = urdf::model(&text, "exported.urdf", &o)
            .unwrap_or_else(|e| panic!("{}: {e}\n{text}", m.name));
        assert_eq!(back.joint_names, m.joint_names, "{}", m.name);
        assert_eq!(back.contacts.len(), m.contacts.len(), "{}", m.name);
        let n = m.nq;
        let mut worst: f64 = 0.0;
        let mut differ = |a: &[f64], b: &[f64]| {
            for (x, y) in a.iter().zip(b) {
                worst = worst.max((x - y).abs() / (1.0 + y.abs()));
            }
        };
        for _ in 0..5 {
            let (q, qd, tau) = (
                rng.vec(n, -1.0, 1.0),
                rng.vec(n, -1.0, 1.0),
                rng.vec(n, -1.0, 1.0),
            );
            differ(
                runtime::mass_matrix(&back, &q).as_slice(),
                runtime::mass_matrix(m, &q).as_slice(),
            );
            differ(
                runtime::aba(&back, &q, &qd, &tau).as_slice(),
                runtime::aba(m, &q, &qd, &tau).as_slice(),
            );
            differ(
                &[
                    runtime::kinetic_energy(&back, &q, &qd),
                    runtime::potential_energy(&back, &q),
                ],
                &[
                    runtime::kinetic_energy(m, &q, &qd),
                    runtime::potential_energy(m, &q),
                ],
            );
            for k in 0..m.contacts.len() {
                let (a, b) = (
                    runtime::contact_jacobian(&back, &q, k),
                    runtime::contact_jacobian(m, &q, k),
                );
                differ(
                    (a.transpose() * &a).as_slice(),
                    (b.transpose() * &b).as_slice(),
                );
            }
        }
        println!("{}: worst relative difference {worst:.1e}", m.name);
        assert!(worst < 1e-11, "{}: {worst:e}", m.name);
    }
}
