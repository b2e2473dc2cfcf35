//! Optimal-control problems of the COPS 3.0 collection (Dolan, Moré & Munson, "Benchmarking
//! optimization software with COPS 3.0", ANL/MCS-TM-273, 2004) through the collocation crate,
//! with COPS's data and starting guesses, against its published optima. Dynamics are written
//! once; their Jacobians and the Hessian come from the `Phase` trait's finite differences, as a
//! user's first OCP would. Both algorithms, exact (differenced) Hessians.
use optimizer::collocation::ocp::{equalities, Endpoints};
use optimizer::collocation::{Duration, Guess, Ocp, Phase, PhaseSpec, Transcription};
use optimizer::{solve, Algorithm, EvalResult, SolveResult, SolverOptions};
use std::f64::consts::PI;

const ALGORITHMS: [Algorithm; 2] = [Algorithm::InteriorPoint, Algorithm::Sqp];

fn run(name: &str, ocp: &Ocp, algorithm: Algorithm) -> SolveResult {
    let tr = Transcription::new(ocp).unwrap();
    let print = std::env::var("COPS_PRINT").map_or(0, |v| v.parse().unwrap());
    let r = solve(
        &tr,
        &SolverOptions {
            print_level: print,
            algorithm,
            ..Default::default()
        },
    );
    println!(
        "{name:10} {algorithm:?}: {:?} in {} iterations, objective {:.8}",
        r.status, r.iterations, r.objective
    );
    r
}

/// Runs that fail, with their reason (docs/optimizer.md): the test requires them to fail
/// still, so that the table stays true when a fix lands.
const KNOWN_FAILURES: [(&str, Algorithm, &str); 1] = [(
    "hang glider",
    Algorithm::Sqp,
    "max_iter: with the elastic multipliers replaced (docs/optimizer.md) the iterates wander \
     past the optimum (x(t_f) ≈ 1300, real multipliers ≈ 1e4) and the filter does not bring \
     them back",
)];

fn check(name: &str, algorithm: Algorithm, r: &SolveResult, value: f64, published: f64, tol: f64) {
    let ok = r.status.is_success() && (value - published).abs() <= tol * published.abs();
    let known = KNOWN_FAILURES
        .iter()
        .find(|(n, a, _)| *n == name && *a == algorithm);
    match known {
        Some((_, _, why)) => assert!(
            !ok,
            "{name} {algorithm:?} is listed as failing ({why}) but now solves: update the list"
        ),
        None => assert!(
            ok,
            "{name} {algorithm:?}: {:?} {} — {value} against the published {published}",
            r.status, r.message
        ),
    }
}

/// Goddard rocket (COPS 3.0 §10): maximise the final altitude of a rocket with drag and
/// inverse-square gravity, the thrust bounded, the final mass given; the arc is bang–singular–
/// bang. Normalised data: h₀ = m₀ = g₀ = 1, T_max = 3.5, drag D = 310 v² e^{−500(h−1)},
/// fuel rate T/c with c = ½. Published h(t_f) = 1.01283.
struct Goddard;
impl Phase for Goddard {
    fn num_states(&self) -> usize {
        3
    }
    fn num_controls(&self) -> usize {
        1
    }
    fn dynamics(&self, _: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        let (h, v, m) = (x[0], x[1], x[2]);
        let drag = 310.0 * v * v * (-500.0 * (h - 1.0)).exp();
        xd[0] = v;
        xd[1] = (u[0] - drag) / m - 1.0 / (h * h);
        xd[2] = -u[0] / 0.5;
        Ok(())
    }
}

#[test]
fn goddard_rocket_reaches_the_cops_altitude() {
    let b = equalities(4, |e: &Endpoints, o: &mut [f64]| {
        let (a, f) = (e.initial_state(0), e.final_state(0));
        o.copy_from_slice(&[a[0] - 1.0, a[1], a[2] - 1.0, f[2] - 0.6]);
        Ok(())
    });
    let mayer = |e: &Endpoints| -e.final_state(0)[0];
    for algorithm in ALGORITHMS {
        // COPS's start: t_f = 1, h = 1, v = τ(1 − τ), m linear from 1 to 0.6, T = T_max/2.
        let spec = PhaseSpec::new(
            &Goddard,
            100,
            Duration::Free {
                lower: 0.01,
                upper: 2.0,
                guess: 1.0,
            },
        )
        .state_bounds(vec![1.0, 0.0, 0.6], vec![f64::INFINITY, f64::INFINITY, 1.0])
        .control_bounds(vec![0.0], vec![3.5])
        .guess(Guess::Function(Box::new(|t| {
            (vec![1.0, t * (1.0 - t), 1.0 - 0.4 * t], vec![1.75])
        })));
        let ocp = Ocp::new(vec![spec]).boundary(&b).mayer(&mayer);
        let r = run("goddard", &ocp, algorithm);
        check("goddard", algorithm, &r, -r.objective, 1.01283, 1e-4);
    }
}

/// Particle steering (COPS §11): a particle pushed by a thrust of constant magnitude a = 100
/// in a chosen direction u reaches height 5 with horizontal speed 45 and no vertical speed in
/// minimum time. Published t_f = 0.554570879.
struct Steering;
impl Phase for Steering {
    fn num_states(&self) -> usize {
        4
    }
    fn num_controls(&self) -> usize {
        1
    }
    fn dynamics(&self, _: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        xd[0] = x[2];
        xd[1] = x[3];
        xd[2] = 100.0 * u[0].cos();
        xd[3] = 100.0 * u[0].sin();
        Ok(())
    }
}

#[test]
fn particle_steering_reaches_the_cops_time() {
    let b = equalities(7, |e: &Endpoints, o: &mut [f64]| {
        let (a, f) = (e.initial_state(0), e.final_state(0));
        o.copy_from_slice(&[a[0], a[1], a[2], a[3], f[1] - 5.0, f[2] - 45.0, f[3]]);
        Ok(())
    });
    let mayer = |e: &Endpoints| e.duration(0);
    for algorithm in ALGORITHMS {
        // COPS's start: t_f = 1, u = 0, states linear between the boundary values.
        let spec = PhaseSpec::new(
            &Steering,
            100,
            Duration::Free {
                lower: 0.01,
                upper: 10.0,
                guess: 1.0,
            },
        )
        .control_bounds(vec![-PI / 2.0], vec![PI / 2.0])
        .guess(Guess::Linear {
            x0: vec![0.0; 4],
            xf: vec![0.0, 5.0, 45.0, 0.0],
            u: vec![0.0],
        });
        let ocp = Ocp::new(vec![spec]).boundary(&b).mayer(&mayer);
        let r = run("steering", &ocp, algorithm);
        check("steering", algorithm, &r, r.objective, 0.554570879, 1e-5);
        if algorithm == Algorithm::Sqp {
            // Issue 17, defect 7: the QP's inertia test at its converged rows (D → 1e-14)
            // came out wrong from round-off, δ rose to 1e-2 > ‖H‖ and the SQP crept to
            // "Acceptable" in 411 iterations; and the working-set shift decayed only ×3 per
            // iteration from a large first one.
            assert!(
                r.status == optimizer::Status::Solved && r.iterations <= 40,
                "steering, SQP: {:?} in {} iterations",
                r.status,
                r.iterations
            );
        }
    }
}

/// Robot arm (COPS §9, Monk's arm): rotate and retract a 5 m arm of unit masses between two
/// configurations at rest in minimum time, |u| ≤ 1 on each axis. States ρ, θ, φ and their
/// rates; inertias I_θ = ((L−ρ)³ + ρ³)/3 · sin²φ, I_φ = ((L−ρ)³ + ρ³)/3. Published
/// t_f = 9.14101.
struct RobotArm;
impl Phase for RobotArm {
    fn num_states(&self) -> usize {
        6
    }
    fn num_controls(&self) -> usize {
        3
    }
    fn dynamics(&self, _: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        const L: f64 = 5.0;
        let (rho, phi) = (x[0], x[2]);
        let i_phi = ((L - rho).powi(3) + rho.powi(3)) / 3.0;
        let i_theta = i_phi * phi.sin().powi(2);
        xd[0] = x[3];
        xd[1] = x[4];
        xd[2] = x[5];
        xd[3] = u[0] / L;
        xd[4] = u[1] / i_theta;
        xd[5] = u[2] / i_phi;
        Ok(())
    }
}

#[test]
fn robot_arm_reaches_the_cops_time() {
    let (start, goal) = (
        [4.5, 0.0, PI / 4.0, 0.0, 0.0, 0.0],
        [4.5, 2.0 * PI / 3.0, PI / 4.0, 0.0, 0.0, 0.0],
    );
    let b = equalities(12, move |e: &Endpoints, o: &mut [f64]| {
        let (a, f) = (e.initial_state(0), e.final_state(0));
        for k in 0..6 {
            o[k] = a[k] - start[k];
            o[6 + k] = f[k] - goal[k];
        }
        Ok(())
    });
    let mayer = |e: &Endpoints| e.duration(0);
    for algorithm in ALGORITHMS {
        // COPS's start: t_f = 1, states linear between the two configurations, u = 0.
        let inf = f64::INFINITY;
        let spec = PhaseSpec::new(
            &RobotArm,
            100,
            Duration::Free {
                lower: 0.1,
                upper: 50.0,
                guess: 1.0,
            },
        )
        .state_bounds(
            vec![0.0, -PI, 0.0, -inf, -inf, -inf],
            vec![5.0, PI, PI, inf, inf, inf],
        )
        .control_bounds(vec![-1.0; 3], vec![1.0; 3])
        .guess(Guess::Linear {
            x0: start.to_vec(),
            xf: goal.to_vec(),
            u: vec![0.0; 3],
        });
        let ocp = Ocp::new(vec![spec]).boundary(&b).mayer(&mayer);
        let r = run("robot arm", &ocp, algorithm);
        check("robot arm", algorithm, &r, r.objective, 9.14101, 1e-4);
        if algorithm == Algorithm::Sqp {
            // Issue 17, defect 5: the SQP's restoration here meets constraint curvature that
            // needs a shift far above its proximal term; convexified uniformly it crawled to
            // "Acceptable" in 255 iterations. The proximal-linear step restores in a few.
            assert!(
                r.status == optimizer::Status::Solved && r.iterations <= 60,
                "robot arm, SQP: {:?} in {} iterations",
                r.status,
                r.iterations
            );
        }
    }
}

/// Hang glider (COPS §8, Bulirsch et al.): fly as far as possible in a thermal updraft
/// u_a = 2.5 (1 − r) e^{−r}, r = (x/100 − 2.5)², from (0, 1000) to height 900 with the same
/// velocity (13.2275675, −1.28750052) at both ends; the lift coefficient c_L ∈ [0, 1.4] is the
/// control. Published x(t_f) = 1248.03 (n_h = 100).
struct HangGlider;
impl Phase for HangGlider {
    fn num_states(&self) -> usize {
        4
    }
    fn num_controls(&self) -> usize {
        1
    }
    fn dynamics(&self, _: f64, s: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        let (m, g, rho, area) = (100.0, 9.81, 1.13, 14.0);
        let (x, vx, vy, cl) = (s[0], s[2], s[3], u[0]);
        let r = (x / 100.0 - 2.5).powi(2);
        let updraft = 2.5 * (1.0 - r) * (-r).exp();
        let w = vy - updraft;
        let v = (vx * vx + w * w).sqrt();
        let drag = 0.5 * (0.034 + 0.069662 * cl * cl) * rho * area * v * v;
        let lift = 0.5 * cl * rho * area * v * v;
        xd[0] = vx;
        xd[1] = vy;
        xd[2] = (-lift * w / v - drag * vx / v) / m;
        xd[3] = (lift * vx / v - drag * w / v) / m - g;
        Ok(())
    }
}

#[test]
fn hang_glider_reaches_the_cops_range() {
    let (vx0, vy0) = (13.2275675, -1.28750052);
    let b = equalities(7, move |e: &Endpoints, o: &mut [f64]| {
        let (a, f) = (e.initial_state(0), e.final_state(0));
        o.copy_from_slice(&[
            a[0],
            a[1] - 1000.0,
            a[2] - vx0,
            a[3] - vy0,
            f[1] - 900.0,
            f[2] - vx0,
            f[3] - vy0,
        ]);
        Ok(())
    });
    let mayer = |e: &Endpoints| -e.final_state(0)[0];
    for algorithm in ALGORITHMS {
        // COPS's start: t_f = 1 s per unit of its grid (here 100 s), x = v_x0 t, y linear,
        // velocities constant, c_L = 1 … as COPS's c_L,max / 2 = 0.7.
        let spec = PhaseSpec::new(
            &HangGlider,
            100,
            Duration::Free {
                lower: 10.0,
                upper: 400.0,
                guess: 100.0,
            },
        )
        .state_bounds(
            vec![0.0, f64::NEG_INFINITY, 0.0, f64::NEG_INFINITY],
            vec![f64::INFINITY; 4],
        )
        .control_bounds(vec![0.0], vec![1.4])
        .guess(Guess::Function(Box::new(move |t| {
            (
                vec![vx0 * 100.0 * t, 1000.0 - 100.0 * t, vx0, vy0],
                vec![0.7],
            )
        })));
        let ocp = Ocp::new(vec![spec]).boundary(&b).mayer(&mayer);
        let r = run("hang glider", &ocp, algorithm);
        check("hang glider", algorithm, &r, -r.objective, 1248.03, 1e-3);
    }
}
