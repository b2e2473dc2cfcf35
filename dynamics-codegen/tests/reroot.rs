//! Re-rooting: the five-link biped re-rooted at the swing shin is the leg-swapped robot, and
//! re-rooting a floating-base model describes the same physics in other coordinates.

use dynamics_codegen::algorithms::kinematics;
use dynamics_codegen::runtime as rt;
use dynamics_codegen::testing::Rng;
use dynamics_codegen::Model;
use nalgebra::{DMatrix, DVector};

const BIPED: &str = include_str!("../../models/five_link_biped.yaml");

fn swapped() -> Model {
    let y = BIPED.replace(
        "base: stance_shin ",
        "base: { link: swing_shin, at: swing_foot } ",
    );
    assert_ne!(y, BIPED);
    Model::from_yaml(&y, "swapped.yaml").unwrap()
}

/// The leg swap of DESIGN.md §2: q' = A q.
fn swap_matrix() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        5,
        5,
        &[
            1., 1., 1., 1., 1., 0., 0., 0., 0., -1., 0., 0., 0., -1., 0., 0., 0., -1., 0., 0., 0.,
            -1., 0., 0., 0.,
        ],
    )
}

#[test]
fn rerooted_biped_orders_joints_from_the_new_base() {
    let b = swapped();
    assert_eq!(
        b.joint_names,
        [
            "stance_ankle",
            "swing_knee",
            "swing_hip",
            "stance_hip",
            "stance_knee"
        ]
    );
    assert_eq!(
        b.links.iter().map(|l| l.name.as_str()).collect::<Vec<_>>(),
        [
            "swing_shin",
            "swing_thigh",
            "torso",
            "stance_thigh",
            "stance_shin"
        ]
    );
}

#[test]
fn rerooting_at_the_swing_shin_gives_the_leg_swapped_robot() {
    let a = Model::from_yaml(BIPED, "biped.yaml").unwrap();
    let b = swapped();
    let s = swap_matrix();
    let mut r = Rng::new(3);
    for _ in 0..50 {
        let q = DVector::from_vec(r.vec(5, -1.5, 1.5));
        let qd = DVector::from_vec(r.vec(5, -2.0, 2.0));
        let (qs, qds) = (&s * &q, &s * &qd);
        // the swapped robot has the same mass properties: at the mirrored state its M and h are
        // those of the original at that state
        let (ma, mb) = (
            rt::mass_matrix(&a, qs.as_slice()),
            rt::mass_matrix(&b, qs.as_slice()),
        );
        assert!((&ma - &mb).amax() < 1e-12, "M differs:\n{ma}\n{mb}");
        let (ha, hb) = (
            rt::bias(&a, qs.as_slice(), qds.as_slice()),
            rt::bias(&b, qs.as_slice(), qds.as_slice()),
        );
        assert!((&ha - &hb).amax() < 1e-11, "h differs: {ha} vs {hb}");
        // and (Aq) is the same physical pose pinned at the other foot: the feet swap places
        let pa = rt::contact_position(&a, q.as_slice(), 1); // swing foot relative to stance foot
        let pb = rt::contact_position(&b, qs.as_slice(), 0); // old stance foot relative to old swing foot
        assert!((&pa + &pb).amax() < 1e-12, "feet: {pa} vs {pb}");
        assert!(rt::contact_position(&b, qs.as_slice(), 1).amax() < 1e-12);
    }
}

#[test]
fn double_support_is_the_same_closed_chain_from_either_foot() {
    let a = Model::from_yaml(BIPED, "biped.yaml").unwrap();
    let b = swapped();
    let s = swap_matrix();
    let mut r = Rng::new(4);
    for _ in 0..50 {
        let q = DVector::from_vec(r.vec(5, -1.0, 1.0));
        // velocities that keep the swing foot still (both feet on the ground)
        let j = rt::contact_jacobian(&a, q.as_slice(), 1);
        let eig = (j.transpose() * &j).symmetric_eigen();
        let mut order: Vec<usize> = (0..5).collect();
        order.sort_by(|x, y| eig.eigenvalues[*x].total_cmp(&eig.eigenvalues[*y]));
        let basis = DMatrix::from_fn(5, 3, |r, c| eig.eigenvectors[(r, order[c])]);
        let qd = &basis * DVector::from_vec(r.vec(3, -2.0, 2.0));
        let tau_int = r.vec(4, -20.0, 20.0);
        let tau_a = DVector::from_vec([vec![0.0], tau_int.clone()].concat());
        // parent-on-child torques of reversed joints change sign
        let tau_b = DVector::from_vec(vec![
            0.0,
            -tau_int[3],
            -tau_int[2],
            -tau_int[1],
            -tau_int[0],
        ]);
        let (qs, qds) = (&s * &q, &s * &qd);
        let ka = rt::kinetic_energy(&a, q.as_slice(), qd.as_slice());
        let kb = rt::kinetic_energy(&b, qs.as_slice(), qds.as_slice());
        assert!(
            (ka - kb).abs() < 1e-11 * (1.0 + ka),
            "kinetic energy {ka} vs {kb}"
        );
        let (qdd_a, _) = rt::constrained_dynamics(
            &a,
            q.as_slice(),
            qd.as_slice(),
            tau_a.as_slice(),
            &[false, true],
        )
        .unwrap();
        let (qdd_b, _) = rt::constrained_dynamics(
            &b,
            qs.as_slice(),
            qds.as_slice(),
            tau_b.as_slice(),
            &[true, false],
        )
        .unwrap();
        let want = &s * &qdd_a;
        assert!(
            (&qdd_b - &want).amax() < 1e-8 * (1.0 + want.amax()),
            "q̈ {qdd_b} vs A q̈ {want}"
        );
    }
}

/// A planar floating-base tree: x, y through massless virtual links, then θ of the body.
const FLOATING: &str = r#"
name: floating
planar: true
gravity: [0.0, -9.81]
links:
  - { name: vx, parent: world, mass: 0.0, joint: { name: base_x, type: prismatic, axis: [1.0, 0.0], actuated: false } }
  - { name: vy, parent: vx, mass: 0.0, joint: { name: base_y, type: prismatic, axis: [0.0, 1.0], actuated: false } }
  - name: body
    parent: vy
    joint: { name: base_theta, type: revolute, actuated: false }
    mass: 5.0
    shape: { box: { size: [0.4, 0.2] }, along: [1.0, 0.0] }
  - name: arm
    parent: body
    joint: { name: shoulder, type: revolute, origin: [0.4, 0.1], angle: 0.3 }
    mass: 1.5
    shape: { ellipsoid: { length: 0.5, radius: 0.05 }, along: [1.0, 0.0] }
  - name: hand
    parent: arm
    joint: { name: wrist, type: prismatic, origin: [0.5, 0.0], axis: [1.0, 0.2] }
    mass: 0.5
    com: [0.05, 0.01]
    inertia: 0.002
  - name: leg
    parent: body
    joint: { name: hip, type: revolute, origin: [0.0, -0.1] }
    mass: 2.0
    shape: { cylinder: { length: 0.6, radius: 0.04 }, along: [0.0, -1.0] }
contacts:
  - { name: fingertip, link: hand, point: [0.1, 0.0] }
  - { name: foot, link: leg, point: [0.0, -0.6] }
  - { name: nose, link: body, point: [0.4, 0.0] }
"#;

#[test]
fn rerooting_a_floating_base_keeps_kinetic_energy_and_contact_accelerations() {
    let a = Model::from_yaml(FLOATING, "floating.yaml").unwrap();
    let b = Model::from_yaml(
        &FLOATING.replace(
            "links:\n",
            "base: { link: hand, at: [0.02, 0.03] }\nlinks:\n",
        ),
        "floating_rerooted.yaml",
    )
    .unwrap();
    assert_eq!(
        b.joint_names,
        ["base_x", "base_y", "base_theta", "wrist", "shoulder", "hip"]
    );
    let reversed = ["shoulder", "wrist"];
    let hand_b = b.links.iter().position(|l| l.name == "hand").unwrap();
    let hand_a = a.links.iter().position(|l| l.name == "hand").unwrap();
    let at = [0.02, 0.03, 0.0];
    // q' from q: the base chain from the hand's world pose, reversed joints negated
    let map = |q: &[f64]| -> Vec<f64> {
        let fr = kinematics::frames(&a, q);
        let p = kinematics::world_point(&fr, hand_a, at);
        let e = fr.x0[hand_a].e; // world → hand rotation
        let theta = e[0][1].atan2(e[0][0]);
        let _ = hand_b;
        b.joint_names
            .iter()
            .map(|n| match n.as_str() {
                "base_x" => p[0],
                "base_y" => p[1],
                "base_theta" => theta,
                other => {
                    let k = a.joint_names.iter().position(|x| x == other).unwrap();
                    if reversed.contains(&other) {
                        -q[k]
                    } else {
                        q[k]
                    }
                }
            })
            .collect()
    };
    let mut r = Rng::new(5);
    for _ in 0..30 {
        let q = r.vec(a.nq, -1.2, 1.2);
        let qd = r.vec(a.nq, -1.5, 1.5);
        let qb = map(&q);
        let h = 1e-6;
        let shifted = |s: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(x, v)| x + s * v).collect() };
        let qdb: Vec<f64> = map(&shifted(h))
            .iter()
            .zip(map(&shifted(-h)))
            .map(|(p, m)| (p - m) / (2.0 * h))
            .collect();
        for (ca, contact) in a.contacts.iter().enumerate() {
            let cb = b
                .contacts
                .iter()
                .position(|c| c.name == contact.name)
                .unwrap();
            let (pa, pb) = (
                rt::contact_position(&a, &q, ca),
                rt::contact_position(&b, &qb, cb),
            );
            assert!(
                (&pa - &pb).amax() < 1e-12,
                "{}: position {pa} vs {pb} (q' = {qb:?})",
                contact.name
            );
        }
        let (pa, pb) = (rt::potential_energy(&a, &q), rt::potential_energy(&b, &qb));
        assert!(
            (pa - pb).abs() < 1e-10 * (1.0 + pa.abs()),
            "potential energy {pa} vs {pb}"
        );
        let (ka, kb) = (
            rt::kinetic_energy(&a, &q, &qd),
            rt::kinetic_energy(&b, &qb, &qdb),
        );
        assert!(
            (ka - kb).abs() < 1e-7 * (1.0 + ka),
            "kinetic energy {ka} vs {kb}"
        );
        // the same internal torques (sign flipped on reversed joints), passive base
        let tau_a: Vec<f64> = a
            .joint_names
            .iter()
            .map(|n| {
                if n.starts_with("base") {
                    0.0
                } else {
                    r.range(-3.0, 3.0)
                }
            })
            .collect();
        let tau_b: Vec<f64> = b
            .joint_names
            .iter()
            .map(|n| match a.joint_names.iter().position(|x| x == n) {
                Some(k) if reversed.contains(&n.as_str()) => -tau_a[k],
                Some(k) => tau_a[k],
                None => 0.0,
            })
            .collect();
        let (qdd_a, qdd_b) = (rt::aba(&a, &q, &qd, &tau_a), rt::aba(&b, &qb, &qdb, &tau_b));
        for (ca, contact) in a.contacts.iter().enumerate() {
            let cb = b
                .contacts
                .iter()
                .position(|c| c.name == contact.name)
                .unwrap();
            let pa = rt::contact_position(&a, &q, ca);
            let pb = rt::contact_position(&b, &qb, cb);
            assert!(
                (&pa - &pb).amax() < 1e-12,
                "{}: position {pa} vs {pb}",
                contact.name
            );
            let acc_a =
                rt::contact_jacobian(&a, &q, ca) * &qdd_a + rt::contact_drift(&a, &q, &qd, ca);
            let acc_b =
                rt::contact_jacobian(&b, &qb, cb) * &qdd_b + rt::contact_drift(&b, &qb, &qdb, cb);
            assert!(
                (&acc_a - &acc_b).amax() < 1e-5 * (1.0 + acc_a.amax()),
                "{}: acceleration {acc_a} vs {acc_b}",
                contact.name
            );
        }
    }
}

#[test]
fn a_reversed_joint_keeps_its_range_with_its_coordinate_negated() {
    // The stance knee bends one way (q ∈ [0, 2.6]); re-rooted at the swing shin the joint is
    // reversed (its coordinate negated: the leg swap's row −1): its range becomes [−2.6, 0].
    let knee =
        "joint: { name: stance_knee, type: revolute, origin: [0.0, 0.5], limits: { lower: 0.0 } }";
    let limited = BIPED.replace(
        knee,
        "joint: { name: stance_knee, type: revolute, origin: [0.0, 0.5], limits: { lower: 0.0, upper: 2.6, effort: 80.0 } }",
    );
    assert_ne!(limited, BIPED);
    let a = Model::from_yaml(&limited, "a.yaml").unwrap();
    let ka = a
        .joint_names
        .iter()
        .position(|j| j == "stance_knee")
        .unwrap();
    assert_eq!((a.limits()[ka].lower, a.limits()[ka].upper), (0.0, 2.6));
    let y = limited.replace(
        "base: stance_shin ",
        "base: { link: swing_shin, at: swing_foot } ",
    );
    let b = Model::from_yaml(&y, "b.yaml").unwrap();
    let kb = b
        .joint_names
        .iter()
        .position(|j| j == "stance_knee")
        .unwrap();
    let l = b.limits()[kb];
    assert_eq!((l.lower, l.upper, l.effort), (-2.6, 0.0, 80.0));
}
