//! The periodic minimum-energy gait (paper §5) as a multi-phase collocation problem: one half
//! step = single support (phase 1), the touch-down impact, double support (phase 2) until the
//! rear foot lifts off; then the legs swap roles and the state and control, relabelled, must
//! equal those at the start (symmetric periodicity). Cost ∫‖u‖² dt (paper eq. 9),
//! Hermite–Simpson collocation. With an instantaneous double support the half step is single
//! support and the impact of the free robot, whose outcome, relabelled, is the start.
//!
//! Every contact condition is a constraint: the stance reaction in single support
//! (`single_support.rs`), both impulses and the approach at touch-down (`collision.rs`), both
//! reactions in double support (`double_support.rs`), the upward release at lift-off
//! (`liftoff.rs`). This file builds and solves one stage (a mesh and a guess); `solve.rs`
//! chooses the starts and refines until the verification passes.

use crate::collision::Touchdown;
use crate::double_support::DoubleSupport;
use crate::ends::{Ends, OffOrbitBoundary, Periodicity};
use crate::error::Error;
use crate::leg_swap::inverse_transpose;
use crate::liftoff::Liftoff;
use crate::options::{actuated_joints, GaitOptions, KneeConstraint};
use crate::reduced_dynamics::{independent_joints, reduce, ReducedDoubleSupport};
use crate::robot::Robot;
use crate::single_support::{SingleSupport, SWING_HEIGHT_ROW};
use optimizer::collocation::ocp::Boundary;
use optimizer::collocation::Phase;
use optimizer::collocation::{
    Duration, Guess, Ocp, PhaseSpec, PhaseTrajectory, Trajectory, Transcription,
};
use optimizer::{solve_with_observer, SolveResult};

/// One solve (a start or a refinement): what it started from and how it ended.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageReport {
    pub name: String,
    /// Segments per phase.
    pub segments: Vec<usize>,
    pub status: String,
    pub cost: f64,
    pub iterations: usize,
    pub seconds: f64,
}

/// A phase guess from samples of (x, all joint torques), keeping the `actuated` columns.
pub(crate) fn guess_from(
    f: impl Fn(f64) -> (Vec<f64>, Vec<f64>) + 'static,
    actuated: &[usize],
) -> Guess {
    let actuated = actuated.to_vec();
    Guess::Function(Box::new(move |s| {
        let (x, tau) = f(s);
        (x, actuated.iter().map(|&j| tau[j]).collect())
    }))
}

/// Every phase of a previous solve (same actuation, full coordinates) as guesses.
pub fn warm_start(traj: &Trajectory) -> Vec<Guess> {
    traj.phases
        .iter()
        .map(|p| {
            let pt = p.clone();
            Guess::Function(Box::new(move |s| pt.at_normalised(s)))
        })
        .collect()
}

/// Double support in both formulations: the reduced phase holds the full one.
pub(crate) fn double_support<'r>(
    robot: &'r dyn Robot,
    o: &GaitOptions,
    actuated: Vec<usize>,
) -> ReducedDoubleSupport<'r> {
    let mut full = DoubleSupport::new(robot, actuated, o.friction);
    full.front_floor = o.min_front_force;
    ReducedDoubleSupport::new(full, o.step_length).human_knees(o.knees == KneeConstraint::Human)
}

/// One solve; the actuation and bounds come from the options.
pub struct Stage {
    pub name: String,
    /// Segment boundaries in normalised time, per phase.
    pub meshes: Vec<Vec<f64>>,
    /// Per phase, in full coordinates (a reduced phase takes its independent ones).
    pub guesses: Vec<Guess>,
    /// Initial SQP trust region (unless the options set one): wide from a naive guess, narrow
    /// from a converged coarser grid, whose neighbourhood holds the optimum.
    pub trust_radius: f64,
}

impl Stage {
    /// A stage warm-started from a converged trajectory `from` (a finer grid, other margins,
    /// other ends), with a narrow trust region: its neighbourhood holds the optimum.
    pub fn warm(name: String, meshes: Vec<Vec<f64>>, from: &Trajectory) -> Self {
        Stage {
            name,
            meshes,
            guesses: warm_start(from),
            trust_radius: 0.01,
        }
    }
}

/// Segment boundaries of every phase of `traj` in normalised time (a [`Stage`]'s meshes).
pub fn normalized_meshes(traj: &Trajectory) -> Vec<Vec<f64>> {
    traj.phases
        .iter()
        .map(|p| p.mesh.iter().map(|t| t / p.duration).collect())
        .collect()
}

/// A stage's outcome; the trajectory is in full coordinates (x = (q, q̇)) in every phase.
pub struct StageOutcome {
    pub result: SolveResult,
    pub trajectory: Trajectory,
    pub report: StageReport,
}

/// State bounds (q, q̇) of the full model: |q| ≤ π, |q̇| ≤ the joint-speed limit, and with
/// [`KneeConstraint::Human`] the model's joint ranges (the five-link biped's human knees).
fn state_bounds(robot: &dyn Robot, o: &GaitOptions) -> (Vec<f64>, Vec<f64>) {
    let nq = robot.nq();
    let pi = std::f64::consts::PI;
    let mut lo: Vec<f64> = (0..2 * nq)
        .map(|i| if i < nq { -pi } else { -o.max_joint_speed })
        .collect();
    let mut hi: Vec<f64> = lo.iter().map(|v| -v).collect();
    if o.knees == KneeConstraint::Human {
        for (j, [l, u]) in robot.joint_limits().into_iter().enumerate() {
            lo[j] = lo[j].max(l);
            hi[j] = hi[j].min(u);
        }
    }
    (lo, hi)
}

/// The τ interval within half a segment of mid-swing (τ = ½) on `mesh`: the clearance holds on
/// the collocation points in it.
fn mid_swing(mesh: &[f64]) -> (f64, f64) {
    let k = mesh.partition_point(|&m| m <= 0.5).clamp(1, mesh.len() - 1);
    let half = 0.5 * (mesh[k] - mesh[k - 1]);
    (0.5 - half, 0.5 + half)
}

/// Builds the stage's collocation problem and hands its transcription to `f` (the problem
/// borrows its phases and boundaries, so it lives in this call). Also returns whether double
/// support is in reduced coordinates, and the phase that completes them.
pub fn with_transcription<R>(
    robot: &dyn Robot,
    o: &GaitOptions,
    st: Stage,
    f: impl FnOnce(&Transcription, Option<&ReducedDoubleSupport>) -> R,
) -> Result<R, Error> {
    with_transcription_for(robot, o, st, Ends::Periodic, f)
}

/// [`with_transcription`] with the ends tied as `ends` says.
pub fn with_transcription_for<R>(
    robot: &dyn Robot,
    o: &GaitOptions,
    st: Stage,
    ends: Ends,
    f: impl FnOnce(&Transcription, Option<&ReducedDoubleSupport>) -> R,
) -> Result<R, Error> {
    let nq = robot.nq();
    let actuated = actuated_joints(robot, o);
    let nu = actuated.len();
    let limits = vec![o.torque_limit.unwrap_or(f64::INFINITY); nu];
    let ulo: Vec<f64> = limits.iter().map(|l| -l).collect();
    let swap = robot.leg_swap();
    let swap_t = inverse_transpose(&swap, nq);
    let control_swap: Vec<f64> = actuated
        .iter()
        .flat_map(|&i| actuated.iter().map(move |&j| (i, j)))
        .map(|(i, j)| swap_t[i * nq + j])
        .collect();
    let ss = SingleSupport::new(robot, actuated.clone(), o.friction);
    let rds = double_support(robot, o, actuated.clone());
    let instant = o.instantaneous_double_support();
    let reduced = o.reduced_double_support && !instant;
    let [t1, t2] = o.phase_durations();
    let (lo, hi) = state_bounds(robot, o);
    let (clearance, relaxed) = (o.clearance, o.relaxed_contacts);
    let mid = mid_swing(&st.meshes[0]);
    let mut guesses = st.guesses.into_iter();
    let mut phases = vec![PhaseSpec::new(&ss, 1, Duration::Fixed(t1))
        .mesh(st.meshes[0].clone())
        .state_bounds(lo.clone(), hi.clone())
        .control_bounds(ulo.clone(), limits.clone())
        .guess(
            guesses
                .next()
                .ok_or_else(|| Error::Solve("no single-support guess".into()))?,
        )
        // The swing foot is on the ground at both ends: lift-off by periodicity (or the
        // impact's relabelling), touch-down by the collision condition.
        .interior_only([SWING_HEIGHT_ROW])
        .path_lower_bound(move |tau, lower| {
            if tau >= mid.0 - 1e-12 && tau <= mid.1 + 1e-12 {
                lower[SWING_HEIGHT_ROW] = lower[SWING_HEIGHT_ROW].max(clearance);
            }
            if relaxed {
                lower[SWING_HEIGHT_ROW + 1..].fill(f64::NEG_INFINITY);
            }
        })
        .linear_midpoint_controls(true)];
    if !instant {
        let g2 = guesses
            .next()
            .ok_or_else(|| Error::Solve("no double-support guess".into()))?;
        let independent = rds.independent.clone();
        let (g2, lo2, hi2) = if reduced {
            // ξ = (θ₁, θ̇₁): the independent joints of a full guess.
            let g2 = match g2 {
                Guess::Function(f) => Guess::Function(Box::new(move |s| {
                    let (x, u) = f(s);
                    let xi = if x.len() == 2 * nq {
                        reduce(&independent, &x)
                    } else {
                        x
                    };
                    (xi, u)
                })),
                other => other,
            };
            (
                g2,
                reduce(&rds.independent, &lo),
                reduce(&rds.independent, &hi),
            )
        } else {
            (g2, lo.clone(), hi.clone())
        };
        let phase2: &dyn Phase = if reduced { &rds } else { &rds.full };
        phases.push(
            PhaseSpec::new(phase2, 1, Duration::Fixed(t2))
                .mesh(st.meshes[1].clone())
                .state_bounds(lo2, hi2)
                .control_bounds(ulo, limits)
                .guess(g2)
                .linear_midpoint_controls(true),
        );
    }
    let after_joints = if reduced {
        independent_joints(robot)
    } else {
        (0..nq).collect()
    };
    let touchdown = Touchdown::for_gait(robot, o, after_joints);
    let last = phases.len() - 1;
    let off_orbit = match ends {
        Ends::Periodic => None,
        Ends::OffOrbit(e) => {
            if !reduced {
                return Err(Error::Options(
                    "an off-orbit step needs a double support of its own in reduced coordinates \
                     (double_support > 0, reduced_double_support)"
                        .into(),
                ));
            }
            Some(OffOrbitBoundary::new(e, nq, last)?)
        }
    };
    let periodic = Periodicity {
        swap,
        control_swap,
        nq,
        nu,
        // An instantaneous double support ties the end to the start through the impact; an
        // off-orbit step ties its ends to the orbit instead.
        states: !instant && off_orbit.is_none(),
        controls: o.control_periodicity && off_orbit.is_none(),
        first: 0,
        last,
        completion: reduced.then_some(&rds),
    };
    let liftoff = Liftoff {
        robot,
        actuated: actuated.clone(),
        phase: 0,
    };
    let mut ocp = Ocp::new(phases).boundary(&touchdown);
    if periodic.num_constraints() > 0 {
        ocp = ocp.boundary(&periodic);
    }
    if let Some(b) = &off_orbit {
        ocp = ocp.boundary(b);
    }
    if !instant && !relaxed {
        // The instantaneous form releases the rear foot with v_y⁺ ≥ 0 in the impact instead.
        ocp = ocp.boundary(&liftoff);
    }
    let tr = Transcription::new(&ocp).map_err(|e| Error::Solve(e.to_string()))?;
    Ok(f(&tr, reduced.then_some(&rds)))
}

/// Transcribes and solves one stage; the solve stops early once `keep_going(iteration)` is
/// false.
pub fn solve_stage(
    robot: &dyn Robot,
    o: &GaitOptions,
    st: Stage,
    keep_going: &dyn Fn(usize) -> bool,
) -> Result<StageOutcome, Error> {
    solve_stage_for(robot, o, st, Ends::Periodic, keep_going)
}

/// [`solve_stage`] with the ends tied as `ends` says.
pub fn solve_stage_for(
    robot: &dyn Robot,
    o: &GaitOptions,
    st: Stage,
    ends: Ends,
    keep_going: &dyn Fn(usize) -> bool,
) -> Result<StageOutcome, Error> {
    let (name, trust_radius) = (st.name.clone(), st.trust_radius);
    with_transcription_for(robot, o, st, ends, |tr, completion| {
        let mut sqp = o.solver.clone();
        if !sqp.trust_radius.is_finite() {
            // From a guess the Lagrangian has no curvature in the states: keep the first steps
            // in the region the linearisation describes.
            sqp.trust_radius = trust_radius;
        }
        let segments: Vec<usize> = tr.ocp.phases.iter().map(|p| p.mesh.len() - 1).collect();
        if sqp.print_level > 0 {
            println!("— stage: {name} ({segments:?} segments)");
        }
        if sqp.print_level >= 3 {
            use optimizer::Nlp;
            let mut x0 = vec![0.0; tr.num_variables()];
            tr.initial_point(&mut x0);
            for (name, v) in optimizer::solver::worst_violations(tr, &x0, 5) {
                println!("  guess violates {name} by {v:.3e}");
            }
        }
        let result = solve_with_observer(tr, &sqp, &mut |info| keep_going(info.iter));
        if !result.status.is_success() && sqp.print_level > 0 {
            for (name, v) in optimizer::solver::worst_violations(tr, &result.x, 5) {
                println!("  violated: {name} by {v:.3e}");
            }
        }
        let mut trajectory = tr
            .trajectory(&result.x)
            .map_err(|e| Error::Solve(e.to_string()))?;
        if let Some(rds) = completion {
            // Outputs, checks and warm starts see the full state: complete ξ at every point.
            trajectory.phases[1] = full_coordinates(rds, &trajectory.phases[1])
                .map_err(|e| Error::Solve(e.to_string()))?;
        }
        let report = StageReport {
            name,
            segments,
            status: result.status.to_string(),
            cost: result.objective,
            iterations: result.iterations,
            seconds: result.timings.total.as_secs_f64(),
        };
        Ok(StageOutcome {
            result,
            trajectory,
            report,
        })
    })?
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
