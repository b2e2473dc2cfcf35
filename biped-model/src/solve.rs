//! Finding the gait from no user guess, and deciding whether it is one (DESIGN §1, facts 2–3):
//!
//! 1. the starts ([`starts`]: naive gaits of several shapes) solved in parallel on a coarse
//!    grid, racing — a start still running long after another converged is stopped;
//! 2. the cheapest converged start refined by doubling the grid up to the requested one;
//! 3. verification and mesh refinement until it passes (`refinement.rs`) — and if a
//!    refinement does not converge or the gait fails verification, 2–3 again from the next
//!    cheapest converged start.
//!
//! The outcome says which: a verified gait, a gait optimal on its grid that fails verification
//! (and which checks), or no converged solve.

use crate::ends::Ends;
use crate::error::Error;
use crate::gait::{
    guess_from, normalized_meshes, solve_stage, warm_start, Stage, StageOutcome, StageReport,
};
use crate::naive::{naive_gait_shaped, NaiveShape};
use crate::options::{actuated_joints, validate, GaitOptions, StartStrategy};
use crate::refinement::{verify_and_refine, Verdict};
use crate::robot::Robot;
use crate::verification::Verification;
use optimizer::collocation::ocp::uniform_mesh;
use optimizer::collocation::Trajectory;
use optimizer::{SolveResult, Status};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// Iteration limit of each start.
pub const START_ITERATIONS: usize = 300;

/// A start is stopped after 2k + this many iterations once another converged in k.
pub const STRAGGLER_MARGIN: usize = 20;

/// ... or after twice the time that start's solve took plus this many microseconds.
pub const STRAGGLER_MICROS: u64 = 100_000;

pub struct GaitSolution {
    pub result: SolveResult,
    /// Full coordinates in every phase.
    pub trajectory: Trajectory,
    pub cost: f64,
    pub actuated: Vec<usize>,
    pub phase_durations: [f64; 2],
    /// Every solve: the starts on the coarse grid, then the refinements.
    pub stages: Vec<StageReport>,
    /// Index in `stages` of the start that won.
    pub winner: usize,
    /// Wall time of the whole solve (starts, refinements, verifications) [s].
    pub seconds: f64,
    /// The checks of the final gait.
    pub verification: Verification,
    pub verdict: Verdict,
}

impl GaitSolution {
    pub fn verified(&self) -> bool {
        self.verdict == Verdict::Verified
    }

    /// The status line: "verified", or what fails.
    pub fn status(&self) -> String {
        match self.verdict {
            Verdict::Verified => "optimal and verified".into(),
            Verdict::FailsVerification => format!(
                "optimal on the grid, fails verification: {}",
                self.verification.summary()
            ),
            Verdict::RefinementFailed => format!(
                "a refined solve did not converge ({}); the last converged gait fails verification: {}",
                self.stages.last().map_or("", |s| s.status.as_str()),
                self.verification.summary()
            ),
        }
    }
}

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

/// How many solves the starts report (a continuation reports its relaxed stage too).
pub fn start_solves(o: &GaitOptions) -> usize {
    starts().len()
        * match o.strategy {
            StartStrategy::Direct => 1,
            StartStrategy::Continuation => 2,
            StartStrategy::Both => 3,
        }
}

/// Solves for the periodic gait from no user guess (see the module documentation).
pub fn solve_gait(robot: &dyn Robot, o: &GaitOptions) -> Result<GaitSolution, Error> {
    solve_gait_observed(robot, o, &|_| {})
}

/// Segments per phase of the starting grid.
fn requested(o: &GaitOptions) -> Vec<usize> {
    let mut g = vec![o.single_support_segments];
    if !o.instantaneous_double_support() {
        g.push(o.double_support_segments);
    }
    g
}

/// [`solve_gait`], calling `observer` as each solve ends (the starts from their threads).
pub fn solve_gait_observed(
    robot: &dyn Robot,
    o: &GaitOptions,
    observer: &(dyn Fn(&StageReport) + Sync),
) -> Result<GaitSolution, Error> {
    let started = std::time::Instant::now();
    validate(robot, o)?;
    let actuated = actuated_joints(robot, o);
    let fine = requested(o);
    let coarse: Vec<usize> = fine.iter().zip([10, 5]).map(|(&f, c)| f.min(c)).collect();
    let mut quiet = o.clone();
    quiet.solver.print_level = 0;
    // A start that has not converged in this many iterations is left behind: the others
    // decide, and the slowest start sets the wall time.
    quiet.solver.max_iter = quiet.solver.max_iter.min(START_ITERATIONS);
    // The starts race: once one has converged in k iterations and s seconds, a start still
    // running after 2k + 20 iterations, or 2s + 0.1 s of its own solve, is stopped (it is in a
    // worse basin or crawling through restoration, and would set the wall time).
    let fewest = AtomicUsize::new(usize::MAX);
    let quickest = AtomicU64::new(u64::MAX);
    let keep_going = |iter: usize, since: std::time::Instant| {
        let k = fewest.load(Ordering::Relaxed);
        let s = quickest.load(Ordering::Relaxed);
        k == usize::MAX
            || (iter <= 2 * k + STRAGGLER_MARGIN
                && since.elapsed().as_micros() as u64 <= 2 * s + STRAGGLER_MICROS)
    };
    let shapes = starts();
    let paths: &[bool] = match o.strategy {
        StartStrategy::Direct => &[false],
        StartStrategy::Continuation => &[true],
        StartStrategy::Both => &[false, true],
    };
    let jobs: Vec<(NaiveShape, bool)> = shapes
        .iter()
        .flat_map(|&s| paths.iter().map(move |&c| (s, c)))
        .collect();
    // Each job: its reports, and its final (full-problem) outcome.
    type Job = (Vec<StageReport>, Option<StageOutcome>);
    let runs: Vec<Job> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|&(shape, continuation)| {
                let (quiet, actuated, fewest, quickest, keep_going, coarse) =
                    (&quiet, &actuated, &fewest, &quickest, &keep_going, &coarse);
                scope.spawn(move || -> Job {
                    let name = format!(
                        "naive gait: {shape}{}",
                        if continuation {
                            ", via relaxed contacts"
                        } else {
                            ""
                        }
                    );
                    let failed = |status: String| StageReport {
                        name: name.clone(),
                        segments: coarse.clone(),
                        status,
                        cost: f64::NAN,
                        iterations: 0,
                        seconds: 0.0,
                    };
                    let naive = match naive_gait_shaped(robot, quiet, shape, 200) {
                        Ok(n) => n,
                        Err(e) => return (vec![failed(format!("no start: {e}"))], None),
                    };
                    let (n1, n2) = (naive.single_support, naive.double_support);
                    let meshes: Vec<Vec<f64>> = coarse.iter().map(|&n| uniform_mesh(n)).collect();
                    let mut guesses = vec![
                        guess_from(move |s| n1.at(s), actuated),
                        guess_from(move |s| n2.at(s), actuated),
                    ];
                    let mut reports = vec![];
                    if continuation {
                        let relaxed = GaitOptions {
                            relaxed_contacts: true,
                            ..quiet.clone()
                        };
                        let stage = Stage {
                            name: format!("naive gait: {shape}, relaxed contacts"),
                            meshes: meshes.clone(),
                            guesses,
                            trust_radius: 0.3,
                        };
                        match solve_stage(robot, &relaxed, stage, &|_| true) {
                            Ok(out) if out.result.status.is_success() => {
                                observer(&out.report);
                                reports.push(out.report);
                                guesses = warm_start(&out.trajectory);
                            }
                            Ok(out) => {
                                observer(&out.report);
                                reports.push(out.report);
                                return (reports, None);
                            }
                            Err(e) => return (vec![failed(e.to_string())], None),
                        }
                    }
                    let stage = Stage {
                        name: name.clone(),
                        meshes,
                        guesses,
                        trust_radius: if continuation { 0.01 } else { 0.3 },
                    };
                    let since = std::time::Instant::now();
                    match solve_stage(robot, quiet, stage, &|iter| keep_going(iter, since)) {
                        Ok(mut out) => {
                            if out.result.status.is_success() {
                                fewest.fetch_min(out.result.iterations, Ordering::Relaxed);
                                let took = since.elapsed().as_micros() as u64;
                                quickest.fetch_min(took, Ordering::Relaxed);
                            }
                            if out.result.status == Status::UserRequestedStop {
                                out.report.status = format!(
                                    "stopped: another start converged in {} iterations, {:.2} s",
                                    fewest.load(Ordering::Relaxed),
                                    quickest.load(Ordering::Relaxed) as f64 * 1e-6
                                );
                            }
                            observer(&out.report);
                            reports.push(out.report.clone());
                            (reports, Some(out))
                        }
                        Err(e) => {
                            reports.push(failed(e.to_string()));
                            (reports, None)
                        }
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|_| (vec![], None)))
            .collect()
    });
    let mut stages = Vec::new();
    let mut converged: Vec<(StageOutcome, usize)> = Vec::new();
    for (reports, out) in runs {
        stages.extend(reports);
        if let Some(out) = out.filter(|out| out.result.status.is_success()) {
            converged.push((out, stages.len() - 1));
        }
    }
    if converged.is_empty() {
        return Err(Error::Solve(format!(
            "no start converged on the {coarse:?} grid:\n{}",
            stages
                .iter()
                .map(|s| format!("  {}: {} (cost {:.4})", s.name, s.status, s.cost))
                .collect::<Vec<_>>()
                .join("\n")
        )));
    }
    // The cheapest start first; should its refinement or verification fail (a solve that
    // stalls on a finer grid, a basin whose gait cannot be verified), the next one, so that a
    // start that reaches a verified gait is not lost to one that does not. If none verifies,
    // the first gait that was optimal on its grid is reported with its failing checks, and
    // failing that the first error.
    converged.sort_by(|a, b| a.0.result.objective.total_cmp(&b.0.result.objective));
    let mut unverified: Option<(Refined, usize)> = None;
    let mut first_error: Option<Error> = None;
    for (current, winner) in converged {
        let mut report = |out: &StageReport| {
            observer(out);
            stages.push(out.clone());
        };
        match refine_and_verify(robot, o, &actuated, &coarse, &fine, current, &mut report) {
            Ok(refined) if refined.2 == Verdict::Verified => {
                return Ok(GaitSolution::new(
                    o, actuated, refined, stages, winner, started,
                ));
            }
            Ok(refined) => {
                unverified.get_or_insert((refined, winner));
            }
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    if let Some((refined, winner)) = unverified {
        return Ok(GaitSolution::new(
            o, actuated, refined, stages, winner, started,
        ));
    }
    Err(first_error.unwrap_or_else(|| Error::Solve("no converged start was refined".into())))
}

type Refined = (StageOutcome, Verification, Verdict);

/// A converged coarse gait doubled, warm-started, up to the requested grid, then verified and
/// refined where a check fails; each solve's report goes to `report` as it ends.
fn refine_and_verify(
    robot: &dyn Robot,
    o: &GaitOptions,
    actuated: &[usize],
    coarse: &[usize],
    fine: &[usize],
    mut current: StageOutcome,
    report: &mut dyn FnMut(&StageReport),
) -> Result<Refined, Error> {
    let mut run = |name: String, meshes: Vec<Vec<f64>>, from: &Trajectory| {
        let out = solve_stage(robot, o, Stage::warm(name, meshes, from), &|_| true)?;
        report(&out.report);
        Ok::<_, Error>(out)
    };
    let mut grid = coarse.to_vec();
    while grid != fine {
        grid = grid
            .iter()
            .zip(fine)
            .map(|(&g, &f)| (2 * g).min(f).max(g))
            .collect();
        let out = run(
            format!("refined: {grid:?} segments"),
            grid.iter().map(|&n| uniform_mesh(n)).collect(),
            &current.trajectory,
        )?;
        if !out.result.status.is_success() {
            return Err(Error::Solve(format!(
                "the refinement to {grid:?} segments did not converge: {}",
                out.result.message
            )));
        }
        current = out;
    }
    verify_and_refine(robot, o, Ends::Periodic, actuated, current, &mut run)
}

impl GaitSolution {
    /// The solution of a verified-and-refined stage, with the solves that led to it.
    fn new(
        o: &GaitOptions,
        actuated: Vec<usize>,
        (current, verification, verdict): (StageOutcome, Verification, Verdict),
        stages: Vec<StageReport>,
        winner: usize,
        started: std::time::Instant,
    ) -> Self {
        GaitSolution {
            cost: current.result.objective,
            result: current.result,
            trajectory: current.trajectory,
            actuated,
            phase_durations: o.phase_durations(),
            stages,
            winner,
            seconds: started.elapsed().as_secs_f64(),
            verification,
            verdict,
        }
    }
}

/// The gait of options `o` by continuation from another gait `from` of the same robot (other
/// margins, another friction): one solve warm-started from it on its meshes, then verified
/// and refined like [`solve_gait`]. For problems whose naive starts do not converge but whose
/// neighbour does.
pub fn solve_gait_from(
    robot: &dyn Robot,
    o: &GaitOptions,
    from: &GaitSolution,
) -> Result<GaitSolution, Error> {
    let started = std::time::Instant::now();
    validate(robot, o)?;
    let actuated = actuated_joints(robot, o);
    if actuated != from.actuated || o.phase_durations() != from.phase_durations {
        return Err(Error::Solve(
            "continuation between gaits of different actuation or phases".into(),
        ));
    }
    let mut stages = vec![];
    let mut run = |name: String, meshes: Vec<Vec<f64>>, from: &Trajectory| {
        let out = solve_stage(robot, o, Stage::warm(name, meshes, from), &|_| true)?;
        stages.push(out.report.clone());
        Ok::<_, Error>(out)
    };
    let meshes = normalized_meshes(&from.trajectory);
    let first = run("continuation".into(), meshes, &from.trajectory)?;
    if !first.result.status.is_success() {
        return Err(Error::Solve(format!(
            "the continuation did not converge: {}",
            first.result.message
        )));
    }
    let refined = verify_and_refine(robot, o, Ends::Periodic, &actuated, first, &mut run)?;
    Ok(GaitSolution::new(o, actuated, refined, stages, 0, started))
}
