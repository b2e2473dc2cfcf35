//! The periodic minimum-energy gait (paper §5): one half step = single support (phase 1),
//! touch-down impact, double support (phase 2) until the rear foot lifts off; then the legs swap
//! roles and the state and control, relabelled, must equal those at the start (symmetric
//! periodicity). Cost ∫‖u‖² dt (paper eq. 9), transcribed by Hermite–Simpson collocation.

use crate::collision::Touchdown;
use crate::double_support::DoubleSupport;
use crate::leg_swap::{apply, inverse_transpose};
use crate::naive::{naive_gait_shaped, NaiveShape};
use crate::reduced_dynamics::{ReducedDoubleSupport, INDEPENDENT};
use crate::robot::Robot;
use crate::single_support::SingleSupport;
use optimizer::collocation::ocp::{Boundary, EndpointPart, Endpoints};
use optimizer::collocation::Phase;
use optimizer::collocation::{
    Duration, Guess, Ocp, PhaseSpec, PhaseTrajectory, Trajectory, Transcription,
};
use optimizer::{solve_with_observer, EvalResult, SolveResult, SqpOptions, Status};
use std::sync::atomic::{AtomicUsize, Ordering};

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum KneeConstraint {
    /// Knees bend the human way (stance q₂ ≥ 0, swing q₅ ≤ 0 in the five-link coordinates).
    Human,
    Free,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct GaitOptions {
    /// Distance the body advances in one half step = feet separation at the collision [m].
    pub step_length: f64,
    /// Half-step duration [s].
    pub duration: f64,
    /// Fraction of the half step in double support, in (0, 1).
    pub double_support: f64,
    /// Actuate the stance ankle (the YAML's choice otherwise; the five-link default is passive).
    pub ankle_actuated: bool,
    pub friction: f64,
    pub torque_limit: Option<f64>,
    pub knees: KneeConstraint,
    /// Impose the leg-swapped control at the end equal to the start (the paper's pointwise form).
    pub control_periodicity: bool,
    /// Minimum swing-foot height at mid-swing [m] (0: only never below the ground), imposed on
    /// the collocation points within half a segment of mid-swing.
    pub clearance: f64,
    pub single_support_segments: usize,
    pub double_support_segments: usize,
    /// Double support by the Reduced Dynamics Algorithm (paper §3, 3 coordinates integrated)
    /// instead of the full DAE (5 coordinates, the constraint held at the acceleration level).
    pub reduced_double_support: bool,
    #[serde(skip)]
    pub sqp: SqpOptions,
}

impl GaitOptions {
    /// Durations of single and double support.
    pub fn phase_durations(&self) -> [f64; 2] {
        let single = (1.0 - self.double_support) * self.duration;
        [single, self.duration - single]
    }
}

impl Default for GaitOptions {
    fn default() -> Self {
        Self {
            step_length: 0.5,
            duration: 1.0,
            double_support: 0.15,
            ankle_actuated: false,
            friction: 0.8,
            torque_limit: None,
            knees: KneeConstraint::Human,
            control_periodicity: true,
            clearance: 0.0,
            single_support_segments: 20,
            double_support_segments: 5,
            reduced_double_support: true,
            // One factorisation per iteration instead of the SQP's ~15: 5–20× faster here
            // (docs/benchmarks.md); the SQP stays available and is cross-checked in the tests.
            // The constraints to 1e-11 (scaled): the SQP's final Newton steps reach that
            // anyway, and the verification re-applies the collision map to this accuracy.
            sqp: SqpOptions {
                algorithm: optimizer::Algorithm::InteriorPoint,
                tol_primal: 1e-11,
                ..SqpOptions::default()
            },
        }
    }
}

/// Rows: A q(T₂) − q(0) = 0, A q̇(T₂) − q̇(0) = 0 and, optionally, S u(T₂) − u(0) = 0 with S the
/// actuated block of A⁻ᵀ.
pub struct Periodicity<'a> {
    pub swap: Vec<f64>,
    pub control_swap: Vec<f64>,
    pub nq: usize,
    pub nu: usize,
    pub controls: bool,
    pub first: usize,
    pub last: usize,
    /// The last phase's state is reduced: its full state comes from this completion.
    pub completion: Option<&'a ReducedDoubleSupport<'a>>,
}

impl Boundary for Periodicity<'_> {
    fn num_constraints(&self) -> usize {
        2 * self.nq + if self.controls { self.nu } else { 0 }
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = 0.0);
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        let nq = self.nq;
        let (xe, x0) = (e.final_state(self.last), e.initial_state(self.first));
        let xe = match self.completion {
            Some(c) => c.complete(xe)?.x,
            None => xe.to_vec(),
        };
        let q = apply(&self.swap, &xe[..nq]);
        let qd = apply(&self.swap, &xe[nq..]);
        for i in 0..nq {
            out[i] = q[i] - x0[i];
            out[nq + i] = qd[i] - x0[nq + i];
        }
        if self.controls {
            let ue = apply(&self.control_swap, e.final_control(self.last));
            let u0 = e.initial_control(self.first);
            for k in 0..self.nu {
                out[2 * nq + k] = ue[k] - u0[k];
            }
        }
        Ok(())
    }
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        let (nq, nu) = (self.nq, self.nu);
        let len = e.as_slice().len();
        jac.iter_mut().for_each(|v| *v = 0.0);
        let completion = match self.completion {
            Some(c) => Some(c.complete(e.final_state(self.last))?.jacobian),
            None => None,
        };
        for i in 0..2 * nq {
            jac[i * len + e.index(self.first, EndpointPart::InitialState, i)] = -1.0;
            let (block, r) = (i / nq, i % nq);
            // Row i of diag(A, A), times ∂x/∂ξ for a reduced last phase.
            let a = |m: usize| {
                if m / nq == block {
                    self.swap[r * nq + m % nq]
                } else {
                    0.0
                }
            };
            match &completion {
                None => {
                    for j in 0..nq {
                        jac[i * len
                            + e.index(self.last, EndpointPart::FinalState, block * nq + j)] =
                            a(block * nq + j);
                    }
                }
                Some(c) => {
                    for k in 0..6 {
                        jac[i * len + e.index(self.last, EndpointPart::FinalState, k)] =
                            (0..2 * nq).map(|m| a(m) * c[m * 6 + k]).sum();
                    }
                }
            }
        }
        if self.controls {
            for k in 0..nu {
                let row = 2 * nq + k;
                jac[row * len + e.index(self.first, EndpointPart::InitialControl, k)] = -1.0;
                for j in 0..nu {
                    jac[row * len + e.index(self.last, EndpointPart::FinalControl, j)] =
                        self.control_swap[k * nu + j];
                }
            }
        }
        Ok(())
    }
}

/// One solve (a start or the refinement): what it started from and how it ended.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageReport {
    pub name: String,
    pub segments: [usize; 2],
    pub status: String,
    pub cost: f64,
    pub iterations: usize,
    pub seconds: f64,
}

pub struct GaitSolution {
    pub result: SolveResult,
    pub trajectory: Trajectory,
    pub cost: f64,
    pub actuated: Vec<usize>,
    pub phase_durations: [f64; 2],
    /// Every solve: the starts on the coarse grid, then the refinement.
    pub stages: Vec<StageReport>,
    /// Index in `stages` of the start that won.
    pub winner: usize,
    /// Wall time of the whole solve (starts and refinements) [s].
    pub seconds: f64,
}

/// Checks the parameters; the message says which one is wrong and why.
pub fn validate(robot: &dyn Robot, o: &GaitOptions) -> Result<(), String> {
    let leg = robot.leg_length();
    if !(o.step_length > 0.0 && o.step_length.is_finite()) {
        return Err(format!(
            "step length must be positive (got {})",
            o.step_length
        ));
    }
    if o.step_length >= 1.8 * leg {
        return Err(format!(
            "step length {} m is out of reach: the feet can be at most {:.3} m apart (legs {leg} m, \
             knees slightly bent)",
            o.step_length,
            1.8 * leg
        ));
    }
    if !(o.duration > 0.0 && o.duration.is_finite()) {
        return Err(format!(
            "half-step duration must be positive (got {})",
            o.duration
        ));
    }
    if !(o.double_support > 0.0 && o.double_support < 1.0) {
        return Err(format!(
            "double-support fraction must lie in (0, 1) (got {}); an instantaneous double support is not supported yet",
            o.double_support
        ));
    }
    if o.friction.is_nan() || o.friction <= 0.0 {
        return Err(format!(
            "friction coefficient must be positive (got {})",
            o.friction
        ));
    }
    if !(o.clearance >= 0.0 && o.clearance < leg) {
        return Err(format!(
            "mid-swing clearance must lie in [0, {leg}) m, the leg length (got {})",
            o.clearance
        ));
    }
    if o.single_support_segments < 2 || o.double_support_segments < 1 {
        return Err("need at least 2 single-support and 1 double-support segments".into());
    }
    Ok(())
}

/// The joints that carry a motor under the options.
pub fn actuated_joints(robot: &dyn Robot, o: &GaitOptions) -> Vec<usize> {
    let act = robot.actuated();
    (0..robot.nq())
        .filter(|&j| act[j] || (j == 0 && o.ankle_actuated))
        .collect()
}

/// A phase guess from samples of (x, all joint torques), keeping the `actuated` columns.
fn guess_from(f: impl Fn(f64) -> (Vec<f64>, Vec<f64>) + 'static, actuated: &[usize]) -> Guess {
    let actuated = actuated.to_vec();
    Guess::Function(Box::new(move |s| {
        let (x, tau) = f(s);
        (x, actuated.iter().map(|&j| tau[j]).collect())
    }))
}

/// Both phases of a previous solve (same actuation) as guesses, from their interpolants.
fn warm_start(traj: &Trajectory) -> [Guess; 2] {
    [0, 1].map(|k| {
        let pt = traj.phases[k].clone();
        Guess::Function(Box::new(move |s| {
            let t = s * pt.duration;
            (pt.state(t), pt.control(t))
        }))
    })
}

/// Double support in both formulations: the reduced phase holds the full one.
fn double_support<'r>(
    robot: &'r dyn Robot,
    o: &GaitOptions,
    actuated: Vec<usize>,
) -> ReducedDoubleSupport<'r> {
    ReducedDoubleSupport::new(
        DoubleSupport::new(robot, actuated, o.friction),
        o.step_length,
    )
    .human_knees(o.knees == KneeConstraint::Human)
}

/// One solve; the actuation and torque bounds come from the options.
struct Stage {
    name: String,
    segments: [usize; 2],
    guesses: [Guess; 2],
    /// Initial SQP trust region (unless the options set one): wide from a naive guess, narrow
    /// from a converged coarser grid, whose neighbourhood holds the optimum.
    trust_radius: f64,
}

/// Transcribes and solves one stage; the solve stops early once `keep_going(iteration)` is
/// false.
fn solve_stage(
    robot: &dyn Robot,
    o: &GaitOptions,
    st: Stage,
    keep_going: &dyn Fn(usize) -> bool,
) -> Result<(SolveResult, Trajectory, StageReport), String> {
    let nq = robot.nq();
    let actuated = actuated_joints(robot, o);
    let nu = actuated.len();
    let limits = vec![o.torque_limit.unwrap_or(f64::INFINITY); nu];
    let swap = robot.leg_swap();
    let swap_t = inverse_transpose(&swap, nq);
    let control_swap: Vec<f64> = actuated
        .iter()
        .flat_map(|&i| actuated.iter().map(move |&j| (i, j)))
        .map(|(i, j)| swap_t[i * nq + j])
        .collect();
    let ss = SingleSupport::new(robot, actuated.clone());
    let rds = double_support(robot, o, actuated.clone());
    let reduced = o.reduced_double_support;
    let [t1, t2] = o.phase_durations();
    let (mut lo, mut hi) = (
        vec![-std::f64::consts::PI; 2 * nq],
        vec![std::f64::consts::PI; 2 * nq],
    );
    for i in nq..2 * nq {
        lo[i] = -30.0;
        hi[i] = 30.0;
    }
    if o.knees == KneeConstraint::Human && nq == 5 {
        lo[1] = 0.0;
        hi[4] = 0.0;
    }
    let ulo: Vec<f64> = limits.iter().map(|l| -l).collect();
    let (clearance, half_segment) = (o.clearance, 0.5 / st.segments[0] as f64);
    let [g1, g2] = st.guesses;
    let (g2, lo2, hi2) = if reduced {
        // ξ = (θ₁, θ̇₁): the independent joints of a full guess.
        let g2 = match g2 {
            Guess::Function(f) => Guess::Function(Box::new(move |s| {
                let (x, u) = f(s);
                let xi = if x.len() == 2 * nq {
                    ReducedDoubleSupport::reduce(&x, nq)
                } else {
                    x
                };
                (xi, u)
            })),
            other => other,
        };
        (
            g2,
            ReducedDoubleSupport::reduce(&lo, nq),
            ReducedDoubleSupport::reduce(&hi, nq),
        )
    } else {
        (g2, lo.clone(), hi.clone())
    };
    let phase2: &dyn Phase = if reduced { &rds } else { &rds.full };
    let phases = vec![
        PhaseSpec::new(&ss, st.segments[0], Duration::Fixed(t1))
            .state_bounds(lo.clone(), hi.clone())
            .control_bounds(ulo.clone(), limits.clone())
            .guess(g1)
            // The swing foot is on the ground at both ends: lift-off by periodicity, touch-down
            // by the collision condition.
            .path_at_endpoints(false)
            .path_lower_bound(move |tau, lower| {
                // The minimum clearance at mid-swing: on the points of the segment(s) at τ = ½.
                if (tau - 0.5).abs() <= half_segment + 1e-12 {
                    lower[0] = lower[0].max(clearance);
                }
            })
            .linear_midpoint_controls(true),
        PhaseSpec::new(phase2, st.segments[1], Duration::Fixed(t2))
            .state_bounds(lo2, hi2)
            .control_bounds(ulo, limits)
            .guess(g2)
            .linear_midpoint_controls(true),
    ];
    let touchdown = touchdown(
        robot,
        o,
        if reduced {
            INDEPENDENT.to_vec()
        } else {
            (0..nq).collect()
        },
    );
    let periodic = Periodicity {
        swap,
        control_swap,
        nq,
        nu,
        controls: o.control_periodicity,
        first: 0,
        last: 1,
        completion: reduced.then_some(&rds),
    };
    let ocp = Ocp::new(phases).boundary(&touchdown).boundary(&periodic);
    let tr = Transcription::new(&ocp).map_err(|e| e.to_string())?;
    let mut sqp = o.sqp.clone();
    if !sqp.trust_radius.is_finite() {
        // From a guess the Lagrangian has no curvature in the states: keep the first steps
        // in the region the linearisation describes.
        sqp.trust_radius = st.trust_radius;
    }
    if sqp.print_level > 0 {
        println!(
            "— stage: {} ({} + {} segments)",
            st.name, st.segments[0], st.segments[1]
        );
    }
    if sqp.print_level >= 3 {
        use optimizer::Nlp;
        let mut x0 = vec![0.0; tr.num_variables()];
        tr.initial_point(&mut x0);
        for (name, v) in optimizer::sqp::worst_violations(&tr, &x0, 5) {
            println!("  guess violates {name} by {v:.3e}");
        }
    }
    let result = solve_with_observer(&tr, &sqp, &mut |info| keep_going(info.iter));
    if !result.status.is_success() && sqp.print_level > 0 {
        for (name, v) in optimizer::sqp::worst_violations(&tr, &result.x, 5) {
            println!("  violated: {name} by {v:.3e}");
        }
    }
    let trajectory = tr.trajectory(&result.x).map_err(|e| e.to_string())?;
    let report = StageReport {
        name: st.name,
        segments: st.segments,
        status: result.status.to_string(),
        cost: result.objective,
        iterations: result.iterations,
        seconds: result.timings.total.as_secs_f64(),
    };
    Ok((result, trajectory, report))
}

/// A reduced double-support trajectory in full coordinates: every point's ξ completed to
/// (q, q̇), its rates from the full model (the cubic interpolant then differs from the reduced
/// one by the scheme's error).
fn full_coordinates(
    rds: &ReducedDoubleSupport,
    pt: &PhaseTrajectory,
) -> Result<PhaseTrajectory, optimizer::EvalError> {
    let mut out = pt.clone();
    for p in 0..pt.states.len() {
        let x = rds.complete(&pt.states[p])?.x;
        let mut xd = vec![0.0; x.len()];
        rds.full
            .dynamics(pt.times[p], &x, &pt.controls[p], &mut xd)?;
        out.states[p] = x;
        out.rates[p] = xd;
    }
    Ok(out)
}

/// The touch-down between the gait's phase 0 and phase 1, the latter holding `after_joints`.
pub(crate) fn touchdown<'r>(
    robot: &'r dyn Robot,
    o: &GaitOptions,
    after_joints: Vec<usize>,
) -> Touchdown<'r> {
    Touchdown {
        robot,
        step_length: o.step_length,
        friction: o.friction,
        before: 0,
        after: 1,
        after_joints,
    }
}

/// Iteration limit of each start.
pub const START_ITERATIONS: usize = 300;

/// A start is stopped after 2k + this many iterations once another converged in k.
pub const STRAGGLER_MARGIN: usize = 20;

/// The starts `solve_gait` tries: naive gaits of different shapes (DESIGN §1: the problem has
/// local minima far apart in cost, and one start often lands in a poor one).
pub fn starts() -> Vec<NaiveShape> {
    let base = NaiveShape::default();
    vec![
        base,
        NaiveShape {
            extension: 0.90,
            ..base
        },
        NaiveShape {
            lean: -0.15,
            ..base
        },
        NaiveShape {
            extension: 0.93,
            lift: 0.10,
            ..base
        },
    ]
}

/// Solves for the periodic gait from no user guess: each of [`starts`] on a coarse grid, with
/// the robot's own actuation from the start (the naive gait's torques on the passive joints
/// are dropped: the NLP solver restores the dynamics); the cheapest converged one is refined by
/// doubling the grid up to the requested one, each solve warm-started from the last. The starts
/// run in parallel.
pub fn solve_gait(robot: &dyn Robot, o: &GaitOptions) -> Result<GaitSolution, String> {
    solve_gait_observed(robot, o, &|_| {})
}

/// [`solve_gait`], calling `observer` as each solve ends (the starts from their threads).
pub fn solve_gait_observed(
    robot: &dyn Robot,
    o: &GaitOptions,
    observer: &(dyn Fn(&StageReport) + Sync),
) -> Result<GaitSolution, String> {
    let started = std::time::Instant::now();
    validate(robot, o)?;
    let actuated = actuated_joints(robot, o);
    let coarse = [
        o.single_support_segments.min(10),
        o.double_support_segments.min(5),
    ];
    let fine = [o.single_support_segments, o.double_support_segments];
    let mut quiet = o.clone();
    quiet.sqp.print_level = 0;
    // A start that has not converged in this many iterations is left behind: the others
    // decide, and the slowest start sets the wall time.
    quiet.sqp.max_iter = quiet.sqp.max_iter.min(START_ITERATIONS);
    // The starts race: once one has converged in k iterations, a start still running after
    // 2k + 20 is stopped (it is in a worse basin or crawling, and would set the wall time).
    let fewest = AtomicUsize::new(usize::MAX);
    let keep_going = |iter: usize| {
        let k = fewest.load(Ordering::Relaxed);
        k == usize::MAX || iter <= 2 * k + STRAGGLER_MARGIN
    };
    let shapes = starts();
    let runs: Vec<Result<(SolveResult, Trajectory, StageReport), String>> =
        std::thread::scope(|scope| {
            let handles: Vec<_> = shapes
                .iter()
                .map(|&shape| {
                    let (quiet, actuated, fewest, keep_going) =
                        (&quiet, &actuated, &fewest, &keep_going);
                    scope.spawn(move || {
                        let naive = naive_gait_shaped(robot, quiet, shape, 200)?;
                        let (n1, n2) = (naive.single_support, naive.double_support);
                        let mut run = solve_stage(
                            robot,
                            quiet,
                            Stage {
                                name: format!("naive gait: {shape}"),
                                segments: coarse,
                                guesses: [
                                    guess_from(move |s| n1.at(s), actuated),
                                    guess_from(move |s| n2.at(s), actuated),
                                ],
                                trust_radius: 0.3,
                            },
                            keep_going,
                        );
                        if let Ok((result, _, report)) = &mut run {
                            if result.status.is_success() {
                                fewest.fetch_min(result.iterations, Ordering::Relaxed);
                            }
                            if result.status == Status::UserRequestedStop {
                                report.status = format!(
                                    "stopped: another start converged in {} iterations",
                                    fewest.load(Ordering::Relaxed)
                                );
                            }
                            observer(report);
                        }
                        run
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|_| Err("a start panicked".into())))
                .collect()
        });
    let mut stages = Vec::new();
    let mut best: Option<(SolveResult, Trajectory, usize)> = None;
    for (k, run) in runs.into_iter().enumerate() {
        let (result, traj, report) = match run {
            Ok(r) => r,
            Err(e) => {
                stages.push(StageReport {
                    name: format!("naive gait: {}", shapes[k]),
                    segments: coarse,
                    status: format!("no start: {e}"),
                    cost: f64::NAN,
                    iterations: 0,
                    seconds: 0.0,
                });
                continue;
            }
        };
        stages.push(report);
        if result.status.is_success()
            && best
                .as_ref()
                .is_none_or(|(b, _, _)| result.objective < b.objective)
        {
            best = Some((result, traj, k));
        }
    }
    let Some((mut result, mut traj, winner)) = best else {
        return Err(format!(
            "no start converged on the {} + {} grid:\n{}",
            coarse[0],
            coarse[1],
            stages
                .iter()
                .map(|s| format!("  {}: {} (cost {:.4})", s.name, s.status, s.cost))
                .collect::<Vec<_>>()
                .join("\n")
        ));
    };
    // Mesh refinement: double the grid, warm-started, until it is the requested one.
    let mut grid = coarse;
    while grid != fine && result.status.is_success() {
        grid = [0, 1].map(|k| (2 * grid[k]).min(fine[k]).max(grid[k]));
        let (r, t, rep) = solve_stage(
            robot,
            o,
            Stage {
                name: format!("refined: {} + {} segments", grid[0], grid[1]),
                segments: grid,
                guesses: warm_start(&traj),
                trust_radius: 0.01,
            },
            &|_| true,
        )?;
        observer(&rep);
        stages.push(rep);
        (result, traj) = (r, t);
    }
    if o.reduced_double_support {
        // Outputs and checks see the full state: complete ξ at every point.
        let rds = double_support(robot, o, actuated.clone());
        traj.phases[1] = full_coordinates(&rds, &traj.phases[1]).map_err(|e| e.to_string())?;
    }
    Ok(GaitSolution {
        cost: result.objective,
        result,
        trajectory: traj,
        actuated,
        phase_durations: o.phase_durations(),
        stages,
        winner,
        seconds: started.elapsed().as_secs_f64(),
    })
}
