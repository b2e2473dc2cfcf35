//! Direct collocation on problems with known answers, the schemes' orders measured, a
//! derivative check of the transcription, warm starts and mesh refinement.
mod common;
use common::swing_up::{swing_up, Pendulum};
use optimizer::collocation::ocp::{equalities, uniform_mesh, Endpoints, FnBoundary};
use optimizer::collocation::{
    refine_and_solve, Duration, Guess, Ocp, Phase, PhaseSpec, RefinementOptions, Scheme,
    Transcription,
};
use optimizer::derivative_check::{check_derivatives, DerivativeCheckOptions};
use optimizer::{solve, EvalResult, Nlp, SolverOptions, Status};

fn quiet() -> SolverOptions {
    SolverOptions {
        print_level: 0,
        ..Default::default()
    }
}

/// ẍ = u with cost weights: L = ½ q x² + ½ r u² (q = 0: minimum energy).
struct DoubleIntegrator {
    q: f64,
    r: f64,
}

impl Phase for DoubleIntegrator {
    fn num_states(&self) -> usize {
        2
    }
    fn num_controls(&self) -> usize {
        1
    }
    fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        xd[0] = x[1];
        xd[1] = u[0];
        Ok(())
    }
    fn dynamics_jacobian(
        &self,
        _t: f64,
        _x: &[f64],
        _u: &[f64],
        fx: &mut [f64],
        fu: &mut [f64],
    ) -> EvalResult {
        fx.copy_from_slice(&[0.0, 1.0, 0.0, 0.0]);
        fu.copy_from_slice(&[0.0, 1.0]);
        Ok(())
    }
    fn lagrange(&self, x: &[f64], u: &[f64]) -> f64 {
        0.5 * self.q * x[0] * x[0] + 0.5 * self.r * u[0] * u[0]
    }
    fn lagrange_gradient(&self, x: &[f64], u: &[f64], dx: &mut [f64], du: &mut [f64]) {
        dx[0] = self.q * x[0];
        dx[1] = 0.0;
        du[0] = self.r * u[0];
    }
}

/// Boundary rows fixing x(0) and x(T) of phase 0.
fn fix_ends(x0: [f64; 2], xf: [f64; 2]) -> impl optimizer::collocation::Boundary {
    equalities(4, move |e: &Endpoints, out: &mut [f64]| {
        let (a, b) = (e.initial_state(0), e.final_state(0));
        out.copy_from_slice(&[a[0] - x0[0], a[1] - x0[1], b[0] - xf[0], b[1] - xf[1]]);
        Ok(())
    })
}

fn solve_ocp(ocp: &Ocp) -> (optimizer::SolveResult, optimizer::collocation::Trajectory) {
    let tr = Transcription::new(ocp).unwrap();
    let r = solve(&tr, &quiet());
    assert!(r.status.is_success(), "{}", r.message);
    let traj = tr.trajectory(&r.x).unwrap();
    (r, traj)
}

#[test]
fn minimum_energy_double_integrator_is_exact_for_hermite_simpson() {
    // ∫u² from (0,0) to (1,0) in 1 s: u = 6 − 12t, cost ∫½u² = 6. Cubic states, linear u:
    // Hermite–Simpson represents it exactly on any grid.
    let di = DoubleIntegrator { q: 0.0, r: 1.0 };
    let b = fix_ends([0.0, 0.0], [1.0, 0.0]);
    for segments in [2, 5, 10] {
        let ocp = Ocp::new(vec![PhaseSpec::new(&di, segments, Duration::Fixed(1.0))]).boundary(&b);
        let (r, traj) = solve_ocp(&ocp);
        assert!(
            (r.objective - 6.0).abs() < 1e-9,
            "{segments} segments: {}",
            r.objective
        );
        for t in [0.1, 0.37, 0.8] {
            let u = traj.phases[0].control(t)[0];
            assert!((u - (6.0 - 12.0 * t)).abs() < 1e-5, "u({t}) = {u}");
            let x = traj.phases[0].state(t)[0];
            assert!(
                (x - (3.0 * t * t - 2.0 * t * t * t)).abs() < 1e-7,
                "x({t}) = {x}"
            );
        }
    }
}

/// Fit of log|error| against log(segments).
fn slope(ns: &[usize], errs: &[f64]) -> f64 {
    let xs: Vec<f64> = ns.iter().map(|&n| (n as f64).ln()).collect();
    let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
    let (mx, my) = (
        xs.iter().sum::<f64>() / xs.len() as f64,
        ys.iter().sum::<f64>() / ys.len() as f64,
    );
    let num: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let den: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    -num / den
}

#[test]
fn cost_error_shrinks_at_the_schemes_orders() {
    // ẋ = u, min ∫₀¹ ½(x² + u²) dt, x(0) = 1, x(1) free: J* = ½ tanh(1) (Riccati P = tanh(1 − t)).
    struct Scalar;
    impl Phase for Scalar {
        fn num_states(&self) -> usize {
            1
        }
        fn num_controls(&self) -> usize {
            1
        }
        fn dynamics(&self, _: f64, _x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
            xd[0] = u[0];
            Ok(())
        }
        fn lagrange(&self, x: &[f64], u: &[f64]) -> f64 {
            0.5 * (x[0] * x[0] + u[0] * u[0])
        }
    }
    let exact = 0.5 * 1f64.tanh();
    let b = FnBoundary {
        lower: vec![0.0],
        upper: vec![0.0],
        f: |e: &Endpoints, o: &mut [f64]| {
            o[0] = e.initial_state(0)[0] - 1.0;
            Ok(())
        },
    };
    let ns = [4, 8, 16, 32];
    for (scheme, order) in [(Scheme::HermiteSimpson, 4.0), (Scheme::Trapezoidal, 2.0)] {
        let mut errs = Vec::new();
        for &n in &ns {
            let ocp = Ocp::new(vec![
                PhaseSpec::new(&Scalar, n, Duration::Fixed(1.0)).scheme(scheme)
            ])
            .boundary(&b);
            let (r, _) = solve_ocp(&ocp);
            errs.push((r.objective - exact).abs());
        }
        let p = slope(&ns, &errs);
        println!("{scheme:?}: cost errors {errs:?}, measured order {p:.2}");
        assert!(
            (p - order).abs() < 0.3,
            "{scheme:?}: order {p} (errors {errs:?})"
        );
    }
}

/// Brachistochrone: ẋ = v sin θ, ẏ = v cos θ (y down), v̇ = g cos θ.
struct Brachistochrone;
impl Phase for Brachistochrone {
    fn num_states(&self) -> usize {
        3
    }
    fn num_controls(&self) -> usize {
        1
    }
    fn dynamics(&self, _: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        let (s, c) = u[0].sin_cos();
        xd[0] = x[2] * s;
        xd[1] = x[2] * c;
        xd[2] = 9.81 * c;
        Ok(())
    }
}

#[test]
fn brachistochrone_reaches_the_cycloid_time() {
    // Cycloid through (1, 0.65): (φ − sin φ)/(1 − cos φ) = 1/0.65, R = 0.65/(1 − cos φ),
    // T = φ √(R/g).
    let (xf, yf) = (1.0, 0.65);
    let (mut lo, mut hi) = (1e-3, 2.0 * std::f64::consts::PI - 1e-3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (mid - mid.sin()) / (1.0 - mid.cos()) < xf / yf {
            lo = mid
        } else {
            hi = mid
        }
    }
    let phi = 0.5 * (lo + hi);
    let r = yf / (1.0 - phi.cos());
    let t_exact = phi * (r / 9.81).sqrt();
    let b = equalities(5, move |e: &Endpoints, o: &mut [f64]| {
        let (a, f) = (e.initial_state(0), e.final_state(0));
        o.copy_from_slice(&[a[0], a[1], a[2], f[0] - xf, f[1] - yf]);
        Ok(())
    });
    let mayer = |e: &Endpoints| e.duration(0);
    let spec = PhaseSpec::new(
        &Brachistochrone,
        20,
        Duration::Free {
            lower: 0.1,
            upper: 3.0,
            guess: 1.0,
        },
    )
    .guess(Guess::Linear {
        x0: vec![0.0, 0.0, 0.0],
        xf: vec![xf, yf, 4.0],
        u: vec![1.0],
    });
    let ocp = Ocp::new(vec![spec]).boundary(&b).mayer(&mayer);
    let (r, _) = solve_ocp(&ocp);
    println!("T = {} (cycloid {t_exact})", r.objective);
    assert!(
        (r.objective - t_exact).abs() < 1e-6 * t_exact,
        "{} vs {t_exact}",
        r.objective
    );
}

/// The minimum-time double integrator's phase: T ∈ [0.5, 5] guessed at 3, |u| ≤ 1, states
/// linear from rest at 0 to rest at 1.
fn minimum_time_spec(di: &DoubleIntegrator, segments: usize) -> PhaseSpec<'_> {
    PhaseSpec::new(
        di,
        segments,
        Duration::Free {
            lower: 0.5,
            upper: 5.0,
            guess: 3.0,
        },
    )
    .control_bounds(vec![-1.0], vec![1.0])
    .guess(Guess::Linear {
        x0: vec![0.0, 0.0],
        xf: vec![1.0, 0.0],
        u: vec![0.0],
    })
}

#[test]
fn minimum_time_double_integrator_is_bang_bang() {
    // From rest at 0 to rest at 1 with |u| ≤ 1: T* = 2 (switch at t = 1).
    let di = DoubleIntegrator { q: 0.0, r: 0.0 };
    let b = fix_ends([0.0, 0.0], [1.0, 0.0]);
    let mayer = |e: &Endpoints| e.duration(0);
    let ocp = Ocp::new(vec![minimum_time_spec(&di, 40)])
        .boundary(&b)
        .mayer(&mayer);
    let (r, traj) = solve_ocp(&ocp);
    assert!((r.objective - 2.0).abs() < 1e-6, "T = {}", r.objective);
    assert!((traj.phases[0].control(0.5)[0] - 1.0).abs() < 1e-6);
    assert!((traj.phases[0].control(1.5)[0] + 1.0).abs() < 1e-6);
}

#[test]
fn minimum_time_double_integrator_on_every_grid_with_both_algorithms() {
    // Issue 17, defect 6: the interior point was reported to drive T to its lower bound and end
    // "Infeasible" on all six grids (trapezoidal and Hermite–Simpson, three sizes each) of this
    // problem. Not reproduced here; the test keeps it so: T* = 2 on every grid, both algorithms,
    // from the same linear guess and a T guess of 3 within [0.5, 5].
    let di = DoubleIntegrator { q: 0.0, r: 0.0 };
    let b = fix_ends([0.0, 0.0], [1.0, 0.0]);
    let mayer = |e: &Endpoints| e.duration(0);
    for scheme in [Scheme::Trapezoidal, Scheme::HermiteSimpson] {
        for segments in [10, 40, 160] {
            for algorithm in [
                optimizer::Algorithm::InteriorPoint,
                optimizer::Algorithm::Sqp,
            ] {
                let spec = minimum_time_spec(&di, segments).scheme(scheme);
                let ocp = Ocp::new(vec![spec]).boundary(&b).mayer(&mayer);
                let tr = Transcription::new(&ocp).unwrap();
                let r = solve(
                    &tr,
                    &SolverOptions {
                        algorithm,
                        ..quiet()
                    },
                );
                println!(
                    "{scheme:?} N = {segments} {algorithm:?}: {:?} T = {} in {}",
                    r.status, r.objective, r.iterations
                );
                assert!(
                    r.status.is_success(),
                    "{scheme:?} {segments} {algorithm:?}: {}",
                    r.message
                );
                // An even N puts the switch at a node, which Hermite–Simpson's piecewise
                // quadratic controls then represent; the trapezoid's piecewise linear ones
                // smear it over a segment, an O(h) error in T.
                let tol = match scheme {
                    Scheme::HermiteSimpson => 1e-5,
                    Scheme::Trapezoidal => 0.5 / segments as f64,
                };
                assert!((r.objective - 2.0).abs() < tol, "T = {}", r.objective);
            }
        }
    }
}

#[test]
fn state_constrained_bryson_denham() {
    // ẍ = u, x(0) = 0, v(0) = 1, x(1) = 0, v(1) = −1, x ≤ ℓ = 1/9, min ½∫u²: J* = 4/(9ℓ) = 4.
    struct Bounded(DoubleIntegrator);
    impl Phase for Bounded {
        fn num_states(&self) -> usize {
            2
        }
        fn num_controls(&self) -> usize {
            1
        }
        fn dynamics(&self, t: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
            self.0.dynamics(t, x, u, xd)
        }
        fn lagrange(&self, x: &[f64], u: &[f64]) -> f64 {
            self.0.lagrange(x, u)
        }
        fn num_path_constraints(&self) -> usize {
            1
        }
        fn path_bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
            lo[0] = f64::NEG_INFINITY;
            hi[0] = 1.0 / 9.0;
        }
        fn path(&self, x: &[f64], _u: &[f64], g: &mut [f64]) -> EvalResult {
            g[0] = x[0];
            Ok(())
        }
    }
    let p = Bounded(DoubleIntegrator { q: 0.0, r: 1.0 });
    let b = fix_ends([0.0, 1.0], [0.0, -1.0]);
    let mut errs = Vec::new();
    for n in [30, 60] {
        let ocp = Ocp::new(vec![PhaseSpec::new(&p, n, Duration::Fixed(1.0))]).boundary(&b);
        let (r, traj) = solve_ocp(&ocp);
        assert!(traj.phases[0]
            .times
            .iter()
            .all(|&t| traj.phases[0].state(t)[0] <= 1.0 / 9.0 + 1e-8));
        errs.push((r.objective - 4.0).abs());
    }
    println!("Bryson–Denham cost errors {errs:?}");
    assert!(errs[1] < 2e-3 && errs[1] < errs[0], "{errs:?}");
}

#[test]
fn two_phases_linked_through_a_jump() {
    // Two 0.5 s phases of ẍ = u; linkage x₂(0) = x₁(T) + 0.25, v₂(0) = v₁(T) (a displacement,
    // like an impact map); from (0,0) to (1,0); min ½∫u². For a transfer (x₀,v₀) → (x₁,v₁) in
    // τ: J = 6/τ³ (Δx − τ(v₀+v₁)/2)² + (v₁−v₀)²/(2τ); by symmetry the link state is
    // (a, b) with a = 0.375, and J(b) is minimised in closed form below.
    let di = DoubleIntegrator { q: 0.0, r: 1.0 };
    let tau: f64 = 0.5;
    let j = |dx: f64, v0: f64, v1: f64| {
        6.0 / tau.powi(3) * (dx - tau * (v0 + v1) / 2.0).powi(2) + (v1 - v0).powi(2) / (2.0 * tau)
    };
    // J(b) = 2 j(0.375, 0, b): minimise the quadratic in b exactly (three samples).
    let jb = |b: f64| j(0.375, 0.0, b) + j(1.0 - 0.625, b, 0.0);
    let (j0, j1, j2) = (jb(0.0), jb(1.0), jb(2.0));
    let (a2, a1) = (
        (j2 - 2.0 * j1 + j0) / 2.0,
        (j1 - j0) - (j2 - 2.0 * j1 + j0) / 2.0,
    );
    let b_star = -a1 / (2.0 * a2);
    let expected = jb(b_star);
    let ends = equalities(4, |e: &Endpoints, o: &mut [f64]| {
        let (a, f) = (e.initial_state(0), e.final_state(1));
        o.copy_from_slice(&[a[0], a[1], f[0] - 1.0, f[1]]);
        Ok(())
    });
    let link = equalities(2, |e: &Endpoints, o: &mut [f64]| {
        let (x1, x2) = (e.final_state(0), e.initial_state(1));
        o.copy_from_slice(&[x2[0] - x1[0] - 0.25, x2[1] - x1[1]]);
        Ok(())
    });
    let phases = vec![
        PhaseSpec::new(&di, 6, Duration::Fixed(0.5)),
        PhaseSpec::new(&di, 6, Duration::Fixed(0.5)),
    ];
    let ocp = Ocp::new(phases).boundary(&ends).boundary(&link);
    let (r, traj) = solve_ocp(&ocp);
    assert!(
        (r.objective - expected).abs() < 1e-8,
        "{} vs {expected}",
        r.objective
    );
    let (x1, x2) = (traj.phases[0].state(0.5), traj.phases[1].state(0.0));
    assert!(
        (x2[0] - x1[0] - 0.25).abs() < 1e-9 && (x1[1] - b_star).abs() < 1e-6,
        "{x1:?} {x2:?} b* = {b_star}"
    );
    // Without the jump the optimum is the single-phase one (6): the linkage matters.
    assert!((expected - 6.0).abs() > 0.5);
}

#[test]
fn pendulum_swing_up_from_a_naive_guess_then_warm_started_on_a_finer_grid() {
    // |u| ≤ 1 < g/l: the pendulum has to pump. The naive guess is all zeros.
    let zero = Guess::Linear {
        x0: vec![0.0, 0.0],
        xf: vec![0.0, 0.0],
        u: vec![0.0],
    };
    let ocp = swing_up(25, zero);
    let (r, traj) = solve_ocp(&ocp);
    let final_state = traj.phases[0].state(5.0);
    assert!(
        (final_state[0] - std::f64::consts::PI).abs() < 1e-8,
        "{final_state:?}"
    );
    // Warm start on a different grid: the previous solution, interpolated, converges faster.
    let cold = {
        let o = swing_up(
            50,
            Guess::Linear {
                x0: vec![0.0; 2],
                xf: vec![0.0; 2],
                u: vec![0.0],
            },
        );
        let tr = Transcription::new(&o).unwrap();
        solve(&tr, &quiet())
    };
    let warm = {
        let o = swing_up(50, Guess::Trajectory(traj.phases[0].clone()));
        let tr = Transcription::new(&o).unwrap();
        // The SQP's interior-point QP leaves multipliers whose complementarity stalls
        // near 1e-7 here (docs/optimizer.md, known limits): IPOPT's 1e-8 would end at
        // Acceptable with the primal and dual errors at 1e-11.
        solve(
            &tr,
            &SolverOptions {
                tol_complementarity: 1e-6,
                ..quiet()
            },
        )
    };
    println!(
        "25 segments: {} it, cost {:.6}; 50: cold {} it, warm {} it, cost {:.6}",
        r.iterations, r.objective, cold.iterations, warm.iterations, warm.objective
    );
    assert_eq!(warm.status, Status::Solved);
    assert!(
        warm.iterations < cold.iterations,
        "warm {} vs cold {}",
        warm.iterations,
        cold.iterations
    );
    assert!((warm.objective - r.objective).abs() < 1e-2 * r.objective);
}

#[test]
fn mesh_refinement_meets_the_tolerance() {
    let mut ocp = swing_up(
        10,
        Guess::Linear {
            x0: vec![0.0; 2],
            xf: vec![std::f64::consts::PI, 0.0],
            u: vec![0.0],
        },
    );
    let opts = RefinementOptions {
        tolerance: 1e-6,
        sqp: quiet(),
        ..Default::default()
    };
    let report = refine_and_solve(&mut ocp, &opts).unwrap();
    for round in &report.rounds {
        println!(
            "{:?} segments: {} it, cost {:.8}, max error {:.2e}",
            round.segments, round.iterations, round.objective, round.max_error
        );
    }
    assert!(report.converged, "{:?}", report.rounds.last());
    assert!(report.rounds.len() >= 2 && report.rounds[0].max_error > 1e-6);
    assert!(report.errors[0].iter().all(|&e| e <= 1e-6));
}

#[test]
fn transcription_derivatives_match_finite_differences() {
    // Free duration, path constraint, boundary rows, Mayer term, two phases, both schemes.
    let b = FnBoundary {
        lower: vec![0.0, 0.0, 0.0, -1.0],
        upper: vec![0.0, 0.0, 0.0, 1.0],
        f: |e: &Endpoints, o: &mut [f64]| {
            o[0] = e.initial_state(0)[0];
            o[1] = e.final_state(0)[0] - e.initial_state(1)[0].sin();
            o[2] = e.final_state(1)[1] * e.duration(1) - 0.3;
            o[3] = e.final_control(0)[0] * e.initial_control(1)[0];
            Ok(())
        },
    };
    let mayer = |e: &Endpoints| e.duration(0).powi(2) + e.final_state(1)[0] * e.duration(1);
    let phases = vec![
        PhaseSpec::new(
            &Brachistochrone,
            3,
            Duration::Free {
                lower: 0.1,
                upper: 5.0,
                guess: 1.3,
            },
        ),
        PhaseSpec::new(
            &Pendulum,
            4,
            Duration::Free {
                lower: 0.1,
                upper: 5.0,
                guess: 0.7,
            },
        )
        .scheme(Scheme::Trapezoidal)
        .mesh(vec![0.0, 0.1, 0.5, 0.6, 1.0]),
    ];
    let ocp = Ocp::new(phases).boundary(&b).mayer(&mayer);
    let tr = Transcription::new(&ocp).unwrap();
    let mut x = vec![0.0; tr.num_variables()];
    tr.initial_point(&mut x);
    for (k, v) in x.iter_mut().enumerate() {
        *v += 0.4 * ((k * 7 % 11) as f64 / 11.0 - 0.3);
    }
    // 2e-4: the checker differences the Mayer gradient, itself a central difference (noise
    // ε/h² ≈ 1e-4); every other entry agrees to ~1e-7.
    let report = check_derivatives(
        &tr,
        &x,
        &DerivativeCheckOptions {
            tolerance: 2e-4,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(report.max_error < 2e-4, "{report}");
    assert!(report.passed(), "{report}");
    assert!(report.entries_checked > 500);
}

#[test]
fn linear_midpoint_controls_and_bad_problems() {
    let di = DoubleIntegrator { q: 0.0, r: 1.0 };
    let b = fix_ends([0.0, 0.0], [1.0, 0.0]);
    let ocp = Ocp::new(vec![
        PhaseSpec::new(&di, 4, Duration::Fixed(1.0)).linear_midpoint_controls(true)
    ])
    .boundary(&b);
    let (r, traj) = solve_ocp(&ocp);
    assert!((r.objective - 6.0).abs() < 1e-9);
    let p = &traj.phases[0];
    assert!((p.controls[1][0] - 0.5 * (p.controls[0][0] + p.controls[2][0])).abs() < 1e-10);
    // Invalid descriptions are reported with the phase and the reason.
    let bad = Ocp::new(vec![PhaseSpec::new(&di, 4, Duration::Fixed(-1.0))]);
    let e = Transcription::new(&bad).err().unwrap();
    assert!(e.0.contains("phase 0") && e.0.contains("positive"), "{e}");
    let bad = Ocp::new(vec![PhaseSpec::new(&di, 4, Duration::Fixed(1.0))
        .mesh(uniform_mesh(4).into_iter().rev().collect())]);
    assert!(Transcription::new(&bad).is_err());
}

#[test]
fn segments_agree_with_an_adaptive_integrator_and_errors_shrink() {
    use optimizer::collocation::verification::{check_segments, open_loop_drift};
    let mut errs = Vec::new();
    // Unbounded controls: a smooth optimum (bound switches would cap the order).
    let ends = fix_ends([0.0, 0.0], [std::f64::consts::PI, 0.0]);
    let ns = [10, 20, 40, 80];
    for &n in &ns {
        let guess = Guess::Linear {
            x0: vec![0.0; 2],
            xf: vec![std::f64::consts::PI, 0.0],
            u: vec![0.0],
        };
        let ocp = Ocp::new(vec![
            PhaseSpec::new(&Pendulum, n, Duration::Fixed(5.0)).guess(guess)
        ])
        .boundary(&ends);
        let (_, traj) = solve_ocp(&ocp);
        let check = check_segments(&Pendulum, &traj.phases[0], 1e-10).unwrap();
        let drift = open_loop_drift(&Pendulum, &traj.phases[0], 1e-10).unwrap();
        println!("{n} segments: largest one-segment error {:.3e} ({} RK45 steps), open-loop drift {drift:.3e}", check.max_error, check.steps);
        errs.push(check.max_error);
    }
    let p = slope(&ns, &errs);
    println!("one-segment error order {p:.2}");
    assert!(errs[3] < 1e-7, "{errs:?}");
    assert!(p > 3.5, "one-segment errors {errs:?} shrink at order {p}");
}

/// A phase with exact Jacobians whose f and g are affine in u with state-dependent
/// coefficients, and a running cost coupling x and u: the Hessian's forward-difference and
/// affine-control shortcuts must still give the exact second derivatives.
struct AffineInControls;
impl Phase for AffineInControls {
    fn num_states(&self) -> usize {
        2
    }
    fn num_controls(&self) -> usize {
        2
    }
    fn dynamics(&self, _: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        xd[0] = x[1] + x[0].sin() * u[1];
        xd[1] = u[0] * x[0].cos() - x[1].sin() + x[0] * x[1] * u[1];
        Ok(())
    }
    fn dynamics_jacobian(
        &self,
        _: f64,
        x: &[f64],
        u: &[f64],
        fx: &mut [f64],
        fu: &mut [f64],
    ) -> EvalResult {
        fx.copy_from_slice(&[
            x[0].cos() * u[1],
            1.0,
            -u[0] * x[0].sin() + x[1] * u[1],
            -x[1].cos() + x[0] * u[1],
        ]);
        fu.copy_from_slice(&[0.0, x[0].sin(), x[0].cos(), x[0] * x[1]]);
        Ok(())
    }
    fn num_path_constraints(&self) -> usize {
        1
    }
    fn path_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = -10.0;
        upper[0] = 10.0;
    }
    fn path(&self, x: &[f64], u: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = x[0].sin() * u[0] + x[1] * x[1] - x[0] * u[1];
        Ok(())
    }
    fn path_jacobian(&self, x: &[f64], u: &[f64], gx: &mut [f64], gu: &mut [f64]) -> EvalResult {
        gx.copy_from_slice(&[x[0].cos() * u[0] - u[1], 2.0 * x[1]]);
        gu.copy_from_slice(&[x[0].sin(), -x[0]]);
        Ok(())
    }
    fn lagrange(&self, x: &[f64], u: &[f64]) -> f64 {
        u[0] * u[0] + u[0] * u[1] * x[1] + 2.0 * u[1] * u[1] + x[0] * x[0] * x[1]
    }
    fn lagrange_gradient(&self, x: &[f64], u: &[f64], dx: &mut [f64], du: &mut [f64]) {
        dx.copy_from_slice(&[2.0 * x[0] * x[1], u[0] * u[1] + x[0] * x[0]]);
        du.copy_from_slice(&[2.0 * u[0] + u[1] * x[1], u[0] * x[1] + 4.0 * u[1]]);
    }
    fn exact_jacobians(&self) -> bool {
        true
    }
    fn controls_affine(&self) -> bool {
        true
    }
}

#[test]
fn hessian_shortcuts_for_exact_affine_phases_match_finite_differences() {
    let b = FnBoundary {
        lower: vec![0.0],
        upper: vec![0.0],
        f: |e: &Endpoints, o: &mut [f64]| {
            o[0] = e.final_state(0)[0] - e.initial_state(0)[1];
            Ok(())
        },
    };
    for scheme in [Scheme::HermiteSimpson, Scheme::Trapezoidal] {
        let phases =
            vec![PhaseSpec::new(&AffineInControls, 4, Duration::Fixed(1.3)).scheme(scheme)];
        let ocp = Ocp::new(phases).boundary(&b);
        let tr = Transcription::new(&ocp).unwrap();
        let mut x = vec![0.0; tr.num_variables()];
        tr.initial_point(&mut x);
        for (k, v) in x.iter_mut().enumerate() {
            *v += 0.5 * ((k * 5 % 13) as f64 / 13.0 - 0.4);
        }
        let report = check_derivatives(&tr, &x, &DerivativeCheckOptions::default()).unwrap();
        assert!(report.passed(), "{scheme:?}: {report}");
        assert!(report.entries_checked > 100, "{report}");
    }
}
