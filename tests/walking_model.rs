//! The hybrid walking model's physics on the generated five-link biped (and, where the code is
//! topology-generic, on the seven-link biped with arms too): the leg swap relabels the same
//! posture, double support keeps the front foot still, the touch-down impact stops the foot
//! without adding energy, and the ground reactions balance Newton's law.

// Index loops over parallel arrays read better than zipped iterators in numeric tests.
#![allow(clippy::needless_range_loop)]

use biped::robot_adapter::GeneratedBiped;
use biped_model::leg_swap::apply;
use biped_model::{Foot, Robot};

fn robot() -> GeneratedBiped {
    named("five_link_biped")
}

fn named(name: &str) -> GeneratedBiped {
    GeneratedBiped::new(biped::find_model(name).unwrap()).unwrap()
}

/// The models of another topology checked beside the five-link biped.
const BIPEDS: [&str; 2] = ["five_link_biped", "seven_link_biped"];

/// Deterministic pseudo-random numbers in [−1, 1] (xorshift).
fn samples(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

#[test]
fn leg_swap_puts_the_new_swing_foot_where_the_old_stance_foot_was() {
    for r in BIPEDS.map(named) {
        for seed in 0..20 {
            let q = samples(seed, r.nq());
            let p = r.foot_position(&q, Foot::Swing);
            let qs = apply(&r.leg_swap(), &q);
            let ps = r.foot_position(&qs, Foot::Swing);
            assert!(
                (ps[0] + p[0]).abs() < 1e-12 && (ps[1] + p[1]).abs() < 1e-12,
                "{p:?} → {ps:?}"
            );
            // The same posture: the centre of mass relative to the stance foot moves with it.
            let (c, cs) = (r.center_of_mass(&q), r.center_of_mass(&qs));
            assert!((cs[0] - (c[0] - p[0])).abs() < 1e-12 && (cs[1] - (c[1] - p[1])).abs() < 1e-12);
        }
    }
}

#[test]
fn double_support_holds_the_front_foot_and_balances_forces() {
    let r = robot();
    let model = biped::find_model("five_link_biped").unwrap();
    for seed in 0..10 {
        let q = samples(100 + seed, 5);
        let j = r.foot_jacobian(&q, Foot::Swing);
        let qd = holding_velocity(&r, &q, 200 + seed);
        let tau = samples(300 + seed, 5);
        let out = r.double_support_dynamics(&q, &qd, &tau).unwrap();
        // d/dt (J q̇) = J q̈ + J̇ q̇ = 0, with J̇ q̇ by a central difference along q̇.
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        let (jp, jm) = (
            r.foot_jacobian(&qp, Foot::Swing),
            r.foot_jacobian(&qm, Foot::Swing),
        );
        for row in 0..2 {
            let acc: f64 = (0..5)
                .map(|k| {
                    j[row * 5 + k] * out.value[k]
                        + (jp[row * 5 + k] - jm[row * 5 + k]) / (2.0 * h) * qd[k]
                })
                .sum();
            assert!(
                acc.abs() < 1e-6,
                "front-foot acceleration {acc:e} (seed {seed})"
            );
        }
        // Newton–Euler with the front foot's force: M q̈ + h = τ + Jᵀ F.
        let (m, h) = (model.mass_matrix(&q), model.bias(&q, &qd));
        let f = &out.extra;
        for i in 0..5 {
            let lhs: f64 = (0..5).map(|k| m[(i, k)] * out.value[k]).sum::<f64>() + h[i];
            let rhs = tau[i] + j[i] * f[0] + j[5 + i] * f[1];
            assert!(
                (lhs - rhs).abs() < 1e-9 * (1.0 + lhs.abs()),
                "row {i}: {lhs} vs {rhs}"
            );
        }
    }
}

/// A velocity that keeps the front foot still: q̇ projected onto the null space of its Jacobian.
fn holding_velocity(r: &GeneratedBiped, q: &[f64], seed: u64) -> Vec<f64> {
    let j = r.foot_jacobian(q, Foot::Swing);
    let mut qd = samples(seed, 5);
    for _ in 0..3 {
        for row in 0..2 {
            let jr = &j[row * 5..row * 5 + 5];
            let a: f64 = jr.iter().zip(&qd).map(|(x, y)| x * y).sum::<f64>()
                / jr.iter().map(|x| x * x).sum::<f64>();
            qd.iter_mut().zip(jr).for_each(|(v, x)| *v -= a * x);
        }
    }
    qd
}

#[test]
fn both_feet_reactions_add_up_to_newtons_law_and_have_exact_derivatives() {
    // The rear foot's force comes from the leg-swapped contact solve; Newton's law for the
    // whole body, M (a_com + g ŷ) with a_com by differences, is an independent check.
    use biped_model::double_support::{ground_force, DoubleSupport};
    use optimizer::collocation::Phase;
    let r = robot();
    for actuated in [vec![1, 2, 3, 4], vec![0, 1, 2, 3, 4]] {
        let ds = DoubleSupport::new(&r, actuated.clone(), 0.8);
        let nu = actuated.len();
        for seed in 0..10 {
            let q: Vec<f64> = samples(400 + seed, 5).iter().map(|v| 0.6 * v).collect();
            let mut x = q.clone();
            x.extend(holding_velocity(&r, &q, 500 + seed));
            let u: Vec<f64> = samples(600 + seed, nu).iter().map(|v| 20.0 * v).collect();
            let (front, rear) = ds.reactions(&x, &u).unwrap();
            let mut xd = vec![0.0; 10];
            ds.dynamics(0.0, &x, &u, &mut xd).unwrap();
            let total = ground_force(&r, &x[..5], &x[5..], &xd[5..]);
            for k in 0..2 {
                let sum = front[k] + rear[k];
                assert!(
                    (sum - total[k]).abs() < 1e-6 * (1.0 + total[k].abs()),
                    "seed {seed}, axis {k}: front + rear = {sum}, M (a_com + g) = {}",
                    total[k]
                );
            }
            // The cone rows' exact Jacobian against central differences.
            let (mut gx, mut gu) = (vec![0.0; 60], vec![0.0; 6 * nu]);
            ds.path_jacobian(&x, &u, &mut gx, &mut gu).unwrap();
            let h = 1e-6;
            let g = |x: &[f64], u: &[f64]| {
                let mut out = vec![0.0; 6];
                ds.path(x, u, &mut out).unwrap();
                out
            };
            for c in 0..10 + nu {
                let (mut xp, mut xm, mut up, mut um) = (x.clone(), x.clone(), u.clone(), u.clone());
                if c < 10 {
                    xp[c] += h;
                    xm[c] -= h;
                } else {
                    up[c - 10] += h;
                    um[c - 10] -= h;
                }
                let (gp, gm) = (g(&xp, &up), g(&xm, &um));
                for row in 0..6 {
                    let fd = (gp[row] - gm[row]) / (2.0 * h);
                    let exact = if c < 10 {
                        gx[row * 10 + c]
                    } else {
                        gu[row * nu + c - 10]
                    };
                    assert!(
                        (fd - exact).abs() < 1e-5 * (1.0 + fd.abs()),
                        "seed {seed}, row {row}, column {c}: exact {exact}, differences {fd}"
                    );
                }
            }
        }
    }
}

#[test]
fn impact_stops_the_feet_balances_momentum_and_never_adds_energy() {
    // Both variants of the free robot's impact: with the rear foot held (double support
    // follows) and with the rear foot free to leave (instantaneous double support).
    use biped_model::double_support::com_velocity;
    for name in BIPEDS {
        let r = named(name);
        let model = biped::find_model(name).unwrap();
        let (m, n) = (r.total_mass(), r.nq());
        for seed in 0..20 {
            let q = samples(400 + seed, n);
            let qd: Vec<f64> = samples(500 + seed, n).iter().map(|v| 3.0 * v).collect();
            let held = r.impact(&q, &qd, true).unwrap();
            let free = r.impact(&q, &qd, false).unwrap();
            // Held: the pinned model's impact, and both feet at rest after it.
            let (pinned_qd, pinned_imp) = model.impulse(&q, &qd, &[false, true]).unwrap();
            for k in 0..n {
                assert!((held.value[k] - pinned_qd[k]).abs() < 1e-9 * (1.0 + pinned_qd[k].abs()));
            }
            for k in 0..2 {
                assert!(
                    (held.extra[k] - pinned_imp[1][k]).abs()
                        < 1e-9 * (1.0 + pinned_imp[1][k].abs())
                );
                assert!(held.value[n + k].abs() < 1e-12, "held rear foot moves");
                assert!(
                    free.extra[2 + k] == 0.0,
                    "a free rear foot takes an impulse"
                );
            }
            let j = r.foot_jacobian(&q, Foot::Swing);
            let v_com = com_velocity(&r, &q, &qd);
            for (out, name) in [(&held, "held"), (&free, "free")] {
                for row in 0..2 {
                    let v: f64 = (0..n).map(|k| j[row * n + k] * out.value[k]).sum::<f64>()
                        + out.value[n + row];
                    assert!(
                        v.abs() < 1e-10,
                        "{name}: front foot velocity after impact {v:e}"
                    );
                }
                // Momentum balance: m Δv_com = Λ_front + Λ_rear (gravity gives no impulse). The
                // free robot's COM velocity includes its base (rear foot) velocity.
                let after = com_velocity(&r, &q, &out.value[..n]);
                for k in 0..2 {
                    let dp = m * (after[k] + out.value[n + k] - v_com[k]);
                    let sum = out.extra[k] + out.extra[2 + k];
                    assert!(
                        (dp - sum).abs() < 1e-6 * (1.0 + dp.abs()),
                        "{name}, seed {seed}, axis {k}: m Δv_com = {dp}, impulses {sum}"
                    );
                }
            }
            let e0 = model.kinetic_energy(&q, &qd);
            let e_held = model.kinetic_energy(&q, &held.value[..n]);
            let floating = r.floating;
            let qf: Vec<f64> = [0.0, 0.0].iter().chain(&q).copied().collect();
            let qdf: Vec<f64> = free.value[n..]
                .iter()
                .chain(&free.value[..n])
                .copied()
                .collect();
            let e_free = floating.kinetic_energy(&qf, &qdf);
            assert!(
                e_held <= e0 * (1.0 + 1e-12),
                "impact added energy: {e0} → {e_held}"
            );
            assert!(
                e_free <= e0 * (1.0 + 1e-12),
                "free impact added energy: {e0} → {e_free}"
            );
            // Holding the rear foot too can only take more energy out.
            assert!(e_held <= e_free * (1.0 + 1e-12));
        }
    }
}

#[test]
fn the_stance_reaction_is_newtons_law_for_the_whole_body() {
    // The free robot's contact force at the held stance foot against M (a_com + g ŷ), with
    // a_com by differences; and its q̈ against the pinned model's ABA.
    use biped_model::double_support::ground_force;
    let r = robot();
    for seed in 0..20 {
        let q: Vec<f64> = samples(700 + seed, 5).iter().map(|v| 0.7 * v).collect();
        let qd: Vec<f64> = samples(800 + seed, 5).iter().map(|v| 2.0 * v).collect();
        let tau: Vec<f64> = samples(900 + seed, 5).iter().map(|v| 30.0 * v).collect();
        let s = r.stance_dynamics(&q, &qd, &tau).unwrap();
        let aba = r.forward_dynamics(&q, &qd, &tau).unwrap();
        for k in 0..5 {
            assert!((s.value[k] - aba.value[k]).abs() < 1e-9 * (1.0 + aba.value[k].abs()));
        }
        let f = ground_force(&r, &q, &qd, &s.value);
        for k in 0..2 {
            assert!(
                (s.extra[k] - f[k]).abs() < 1e-5 * (1.0 + f[k].abs()),
                "seed {seed}, axis {k}: contact force {} vs Newton {}",
                s.extra[k],
                f[k]
            );
        }
    }
}

#[test]
fn naive_gait_meets_the_boundary_conditions() {
    // Touch-down at rest, so the impact is trivial, and the end of double support relabelled is
    // the start of single support.
    use biped_model::naive::naive_gait;
    for r in BIPEDS.map(named) {
        let o = biped_model::GaitOptions::default();
        let nq = r.nq();
        let n = naive_gait(&r, &o, 200).unwrap();
        let (ss, ds) = (&n.single_support, &n.double_support);
        let foot = |x: &[f64]| r.foot_position(&x[..nq], Foot::Swing);
        let (a, b) = (foot(&ss.states[0]), foot(ss.states.last().unwrap()));
        assert!(
            (a[0] + 0.5).abs() < 1e-9 && a[1].abs() < 1e-9,
            "lift-off at {a:?}"
        );
        assert!(
            (b[0] - 0.5).abs() < 1e-9 && b[1].abs() < 1e-9,
            "touch-down at {b:?}"
        );
        for x in &ds.states {
            let p = foot(x);
            assert!(
                (p[0] - 0.5).abs() < 1e-9 && p[1].abs() < 1e-9,
                "front foot at {p:?}"
            );
        }
        let peak = |s: &biped_model::naive::PhaseSamples| {
            s.torques
                .iter()
                .flatten()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        // The knees bend the human way throughout, and the torques are those of walking, not of
        // a jerk (an ankle torque of a few hundred N m at most).
        let limits = r.joint_limits();
        for x in ss.states.iter().chain(&ds.states) {
            assert!(x[1] >= 0.0 && x[4] <= 0.0, "knees {x:?}");
            for (v, [lo, hi]) in x.iter().zip(&limits) {
                assert!(lo <= v && v <= hi, "{} out of its range: {x:?}", r.name());
            }
        }
        assert!(peak(ss) < 500.0 && peak(ds) < 500.0);
        let (last_ds, first_ss) = (ds.states.last().unwrap(), &ss.states[0]);
        let swap = r.leg_swap();
        let (q, qd) = (apply(&swap, &last_ds[..nq]), apply(&swap, &last_ds[nq..]));
        for i in 0..nq {
            assert!(
                (q[i] - first_ss[i]).abs() < 1e-8 && (qd[i] - first_ss[nq + i]).abs() < 1e-6,
                "periodicity {i}"
            );
        }
        let x = ss.states.last().unwrap();
        let jq: f64 = (0..nq)
            .map(|k| r.foot_jacobian(&x[..nq], Foot::Swing)[nq + k] * x[nq + k])
            .sum();
        // (the rates come from a forward-difference task Jacobian: 1e-8 of that)
        assert!(
            jq.abs() < 1e-8,
            "{}: touch-down vertical foot speed {jq}",
            r.name()
        );
    }
}

#[test]
fn reduced_dynamics_holds_the_front_foot_and_has_exact_derivatives() {
    // ξ = (θ₁, θ̇₁) completed by the closed-form loop closure: the front foot sits at (L, 0)
    // at rest; ξ̇ is the full contact algorithm's; both Jacobians against central differences.
    use biped_model::double_support::DoubleSupport;
    use biped_model::reduced_dynamics::ReducedDoubleSupport;
    use optimizer::collocation::Phase;
    for r in BIPEDS.map(named) {
        let l = 0.5;
        let (nq, m) = (r.nq(), r.nq() - 2);
        let actuated: Vec<usize> = (1..nq).collect();
        let rds = ReducedDoubleSupport::new(DoubleSupport::new(&r, actuated.clone(), 0.8), l);
        assert_eq!(
            rds.dependent,
            [0, 1],
            "{}: the rear ankle and knee",
            r.name()
        );
        for seed in 0..10 {
            let s = samples(700 + seed, 2 * m);
            // Independent joints near a double-support posture: torso over the rear thigh, front
            // hip and knee (the arms anywhere), and any rates.
            let mut xi = vec![-0.3 + 0.2 * s[0], 0.6 + 0.2 * s[1], -0.2 + 0.1 * s[2]];
            xi.extend((3..m).map(|k| 0.5 * s[k]));
            xi.extend(&s[m..]);
            let c = rds.complete(&xi).unwrap();
            let (q, qd) = (&c.x[..nq], &c.x[nq..]);
            let p = r.foot_position(q, Foot::Swing);
            assert!(
                (p[0] - l).abs() < 1e-12 && p[1].abs() < 1e-12,
                "front foot at {p:?}"
            );
            let j = r.foot_jacobian(q, Foot::Swing);
            for row in 0..2 {
                let v: f64 = (0..nq).map(|k| j[row * nq + k] * qd[k]).sum();
                assert!(v.abs() < 1e-12, "front foot moves at {v}");
            }
            assert!(
                r.joint_position(q, 1)[1] > 0.0,
                "rear knee below the ground"
            );
            let h = 1e-6;
            let shifted = |k: usize, d: f64| {
                let mut x = xi.clone();
                x[k] += d;
                x
            };
            for k in 0..2 * m {
                let (cp, cm) = (
                    rds.complete(&shifted(k, h)).unwrap(),
                    rds.complete(&shifted(k, -h)).unwrap(),
                );
                for i in 0..2 * nq {
                    let fd = (cp.x[i] - cm.x[i]) / (2.0 * h);
                    let exact = c.jacobian[i * 2 * m + k];
                    assert!(
                        (fd - exact).abs() < 1e-6 * (1.0 + fd.abs()),
                        "∂x{i}/∂ξ{k}: exact {exact}, differences {fd}"
                    );
                }
            }
            let mut u = vec![5.0 * s[0], -3.0, 2.0 * s[2], 1.0];
            u.resize(actuated.len(), 0.5);
            let (mut fx, mut fu) = (vec![0.0; 4 * m * m], vec![0.0; 2 * m * actuated.len()]);
            rds.dynamics_jacobian(0.0, &xi, &u, &mut fx, &mut fu)
                .unwrap();
            let rates = |x: &[f64]| {
                let mut xd = vec![0.0; 2 * m];
                rds.dynamics(0.0, x, &u, &mut xd).unwrap();
                xd
            };
            for k in 0..2 * m {
                let (fp, fm) = (rates(&shifted(k, h)), rates(&shifted(k, -h)));
                for i in 0..2 * m {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let exact = fx[i * 2 * m + k];
                    assert!(
                        (fd - exact).abs() < 1e-5 * (1.0 + fd.abs()),
                        "∂ξ̇{i}/∂ξ{k}: exact {exact}, differences {fd}"
                    );
                }
            }
        }
    }
}

#[test]
fn the_joint_ranges_come_from_the_model() {
    // five_link_biped.yaml: `limits: { lower: 0.0 }` on the stance knee, `{ upper: 0.0 }` on
    // the swing knee — the human knees the gait keeps (KneeConstraint::Human).
    let limits = robot().joint_limits();
    let inf = f64::INFINITY;
    assert_eq!(
        limits,
        vec![
            [-inf, inf],
            [0.0, inf],
            [-inf, inf],
            [-inf, inf],
            [-inf, 0.0]
        ]
    );
}

#[test]
fn the_pictures_draw_each_link_at_its_length_and_follow_the_bodies_through_the_swap() {
    use biped::robot_adapter::Side;
    // Segment lengths from models/*.yaml: shins and thighs 0.5 m, the torso 0.72 m (the arms
    // hang from 0.6 m up it), the arms 0.55 m.
    for (name, expected) in [
        ("five_link_biped", vec![0.5, 0.5, 0.72, 0.5, 0.5]),
        (
            "seven_link_biped",
            vec![0.5, 0.5, 0.6, 0.72, 0.5, 0.5, 0.55, 0.55],
        ),
    ] {
        let r = named(name);
        let q = samples(31, r.nq());
        let mut lengths: Vec<f64> = r
            .figure(&q, false)
            .iter()
            .map(|(l, _)| (l[1][0] - l[0][0]).hypot(l[1][1] - l[0][1]))
            .collect();
        let mut want = expected.clone();
        lengths.sort_by(f64::total_cmp);
        want.sort_by(f64::total_cmp);
        for (a, b) in lengths.iter().zip(&want) {
            assert!(
                (a - b).abs() < 1e-12,
                "{name}: lengths {lengths:?}, YAML {want:?}"
            );
        }
        assert_eq!(lengths.len(), want.len(), "{name}");
        // Legs (and arms) in the two leg colours, as many of each; the torso apart.
        let sides: Vec<Side> = r.figure(&q, false).iter().map(|l| l.1).collect();
        let count = |s: Side| sides.iter().filter(|&&x| x == s).count();
        assert_eq!(count(Side::Stance), count(Side::Swing), "{name}");
        assert!(count(Side::Body) >= 1);
        // At the swap the figure is the same: the swapped labelling, seen from the old swing
        // foot, draws every line of the unswapped one point for point.
        let p = r.foot_position(&q, Foot::Swing);
        let before = r.figure(&q, false);
        let after = r.figure(&apply(&r.leg_swap(), &q), true);
        for ((a, sa), (b, sb)) in before.iter().zip(&after) {
            assert_eq!(sa, sb);
            for (u, v) in a.iter().zip(b) {
                assert!(
                    (u[0] - v[0] - p[0]).abs() < 1e-12 && (u[1] - v[1] - p[1]).abs() < 1e-12,
                    "{name}: {a:?} drawn as {b:?} after the swap"
                );
            }
        }
    }
}

/// The five-link biped with its `leg_swap` or mass matrix replaced: for the symmetry check.
struct Altered {
    inner: &'static dyn biped::DynamicsModel,
    pairs: Option<&'static [(usize, usize)]>,
    heavier_swing_shin: f64,
}

macro_rules! forward {
    ($($name:ident($($a:ident: $t:ty),*) -> $r:ty;)*) => {
        $(fn $name(&self, $($a: $t),*) -> $r { self.inner.$name($($a),*) })*
    };
}

impl biped::DynamicsModel for Altered {
    forward! {
        module() -> &'static str;
        name() -> &'static str;
        source() -> &'static str;
        nq() -> usize;
        total_mass() -> f64;
        gravity() -> &'static [f64];
        actuated() -> &'static [bool];
        lower() -> &'static [f64];
        upper() -> &'static [f64];
        dim() -> usize;
        joint_names() -> &'static [&'static str];
        contact_names() -> &'static [&'static str];
        link_names() -> &'static [&'static str];
        link_parents() -> &'static [Option<usize>];
        link_joints() -> &'static [Option<usize>];
        contact_links() -> &'static [usize];
        skeleton() -> &'static [(usize, [f64; 3], [f64; 3])];
        link_placements(q: &[f64]) -> Vec<(nalgebra::DMatrix<f64>, nalgebra::DVector<f64>)>;
        bias(q: &[f64], qd: &[f64]) -> nalgebra::DVector<f64>;
        rnea(q: &[f64], qd: &[f64], qdd: &[f64]) -> nalgebra::DVector<f64>;
        aba(q: &[f64], qd: &[f64], tau: &[f64]) -> nalgebra::DVector<f64>;
        kinetic_energy(q: &[f64], qd: &[f64]) -> f64;
        potential_energy(q: &[f64]) -> f64;
        center_of_mass(q: &[f64]) -> nalgebra::DVector<f64>;
        contact_positions(q: &[f64]) -> Vec<nalgebra::DVector<f64>>;
        contact_velocities(q: &[f64], qd: &[f64]) -> Vec<nalgebra::DVector<f64>>;
        contact_jacobians(q: &[f64]) -> Vec<nalgebra::DMatrix<f64>>;
        contact_drifts(q: &[f64], qd: &[f64]) -> Vec<nalgebra::DVector<f64>>;
        constrained_dynamics(q: &[f64], qd: &[f64], tau: &[f64], active: &[bool]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DVector<f64>>)>;
        impulse(q: &[f64], qd: &[f64], active: &[bool]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DVector<f64>>)>;
        aba_derivatives(q: &[f64], qd: &[f64], tau: &[f64]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DMatrix<f64>>)>;
        rnea_derivatives(q: &[f64], qd: &[f64], qdd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>>;
        contact_drift_derivatives(q: &[f64], qd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>>;
        constrained_dynamics_derivatives(q: &[f64], qd: &[f64], tau: &[f64], active: &[bool]) -> Option<dynamics_model::ContactDerivatives>;
        impulse_derivatives(q: &[f64], qd: &[f64], active: &[bool]) -> Option<dynamics_model::ContactDerivatives>;
    }
    fn leg_swap(&self) -> Option<dynamics_model::LegSwap> {
        let mut s = self.inner.leg_swap()?;
        if let Some(p) = self.pairs {
            s.pairs = p;
        }
        Some(s)
    }
    fn mass_matrix(&self, q: &[f64]) -> nalgebra::DMatrix<f64> {
        // More rotational inertia c on the swing shin: its absolute angle is q₁ + … + q₅, so
        // it adds c 11ᵀ to M.
        let mut m = self.inner.mass_matrix(q);
        m.iter_mut().for_each(|v| *v += self.heavier_swing_shin);
        m
    }
}

#[test]
fn a_leg_swap_that_is_no_symmetry_is_refused_with_what_differs() {
    let five = biped::find_model("five_link_biped").unwrap();
    let refused = |a: Altered| match GeneratedBiped::new(Box::leak(Box::new(a))) {
        Ok(_) => panic!("accepted an asymmetric leg swap"),
        Err(e) => {
            assert!(matches!(e, biped_model::Error::Robot(_)), "{e:?}");
            e.to_string()
        }
    };
    // The thighs left out of the pairs: each keeps its label, so the stance thigh would have
    // to be drawn where the swing thigh was.
    let e = refused(Altered {
        inner: five,
        pairs: Some(&[(0, 4)]),
        heavier_swing_shin: 0.0,
    });
    assert!(
        e.contains("`leg_swap` is not a symmetry") && e.contains("stance_thigh"),
        "{e}"
    );
    // One shin heavier than the other: the kinetic energy changes with the labels.
    let e = refused(Altered {
        inner: five,
        pairs: None,
        heavier_swing_shin: 0.01,
    });
    assert!(e.contains("the kinetic energy changes"), "{e}");
    // Unaltered, it is accepted.
    assert!(GeneratedBiped::new(Box::leak(Box::new(Altered {
        inner: five,
        pairs: None,
        heavier_swing_shin: 0.0,
    })))
    .is_ok());
}
