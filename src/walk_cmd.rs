//! `biped walk`: the paper's experiment — the periodic minimum-energy gait. This file holds
//! the command's arguments and its orchestration (validate, solve, evaluate, write); the
//! evaluation is `gait_evaluation.rs`, the files `gait_files.rs`, the pictures
//! `gait_pictures.rs`.
//!
//! Exit codes: 0 a verified gait; 1 bad input or an internal error (nothing written);
//! 2 no solve converged (nothing written); 3 a gait optimal on its grid that fails
//! verification after the refinements (written, with the failed checks in gait.json).

use crate::cli_values::{finite, iterations, print_level, refinements, segments};
use crate::gait_evaluation::{evaluate, naive_comparison, print_naive, print_summary};
use crate::gait_files::{is_output, write_outputs, Report};
use crate::output_dir::OutputDir;
use crate::robot_adapter::GeneratedBiped;
use biped_model::options::{validate, GaitOptions, StartStrategy};
use biped_model::solve::{solve_gait_observed, start_solves, starts};
use biped_model::{KneeConstraint, Robot};
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct WalkArgs {
    /// Model (module name, model name or source path; see `biped models`).
    #[arg(long, default_value = "five_link_biped")]
    pub model: String,
    /// Step length: distance the body advances per half step [m].
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true, value_parser = finite)]
    pub stride: f64,
    /// Half-step duration [s].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true, value_parser = finite)]
    pub duration: f64,
    /// Fraction of the half step in double support, in [0, 1); 0: instantaneous (the free
    /// robot's impact with the front foot, the rear foot leaving at once).
    #[arg(
        long = "double-support",
        default_value_t = 0.15,
        allow_hyphen_values = true,
        value_parser = finite
    )]
    pub double_support: f64,
    /// Stance ankle: passive (point foot, the default) or actuated.
    #[arg(long, value_enum, default_value_t = Ankle::Passive)]
    pub ankle: Ankle,
    /// Joint ranges: the model's `limits` hold (default: `human`, the five-link biped's knees
    /// bend the human way, the seven-link biped's shoulders stay within ±0.8 rad) or `free`.
    #[arg(long, value_enum, default_value_t = Knees::Human)]
    pub knees: Knees,
    /// Friction coefficient of the ground.
    #[arg(long, default_value_t = 0.8, allow_hyphen_values = true, value_parser = finite)]
    pub mu: f64,
    /// Bound on every joint torque [N m] (none by default).
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    pub torque_limit: Option<f64>,
    /// Starting grid, collocation segments: single support[,double support]; refined where
    /// the verification fails.
    #[arg(long, value_delimiter = ',', default_value = "20,5", allow_hyphen_values = true, value_parser = segments)]
    pub grid: Vec<usize>,
    /// Rounds of mesh refinement when the verification fails.
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = refinements)]
    pub refinements: usize,
    /// Bound on every joint speed [rad/s].
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true, value_parser = finite)]
    pub max_joint_speed: f64,
    /// Bound on the landing foot's speed just before touch-down [m/s] (none by default).
    #[arg(long, allow_hyphen_values = true, value_parser = finite)]
    pub max_touchdown_speed: Option<f64>,
    /// Drop the paper's pointwise control periodicity (u at the end, swapped, = u at the start).
    #[arg(long)]
    pub relaxed_controls: bool,
    /// Output directory for gait.json and gait.csv.
    #[arg(long, default_value = "walk-output")]
    pub out: PathBuf,
    /// No solver iteration log.
    #[arg(long)]
    pub quiet: bool,
    /// Solver log detail: 0 silent, 2 one line per iteration (default), 4 QP or KKT details, 5 rows the
    /// linearisation leaves violated.
    #[arg(long, default_value_t = 2, allow_hyphen_values = true, value_parser = print_level)]
    pub print_level: u8,
    /// Check the NLP's derivatives by finite differences at each stage's start.
    #[arg(long)]
    pub derivative_test: bool,
    /// Iteration limit per solve (either algorithm).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = iterations)]
    pub max_iter: usize,
    /// Minimum swing-foot height at mid-swing [m].
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = finite)]
    pub clearance: f64,
    /// Double support by the Reduced Dynamics Algorithm (paper §3) or as the full DAE.
    #[arg(long, value_enum, default_value_t = DoubleSupportModel::Reduced)]
    pub double_support_model: DoubleSupportModel,
    /// Only evaluate the naive walking trajectory (the paper's comparison) and exit.
    #[arg(long)]
    pub naive: bool,
    /// How the naive starts reach the problem: directly, by a continuation from the relaxed
    /// contact conditions, or both.
    #[arg(long, value_enum, default_value_t = Starts::Continuation)]
    pub starts: Starts,
    /// NLP algorithm: the primal–dual interior-point method (default) or SQP.
    #[arg(long, value_enum, default_value_t = Solver::Ip)]
    pub solver: Solver,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Solver {
    /// Sequential quadratic programming (an interior-point QP per iteration).
    Sqp,
    /// Primal–dual barrier method with a filter line search (IPOPT's algorithm).
    Ip,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Starts {
    Direct,
    Continuation,
    Both,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Ankle {
    Passive,
    Actuated,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum DoubleSupportModel {
    Reduced,
    Full,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Knees {
    Human,
    Free,
}

/// Exit code of a gait that fails verification.
pub const EXIT_UNVERIFIED: u8 = 3;
/// Exit code when no solve converged.
pub const EXIT_NO_SOLUTION: u8 = 2;

/// Runs `biped walk`; Ok(exit code) once the problem is valid (0 verified, 2 no solution,
/// 3 fails verification), Err for bad input.
pub fn run(args: WalkArgs) -> Result<u8, String> {
    let model = crate::find_model(&args.model)
        .ok_or_else(|| format!("unknown model `{}` (see `biped models`)", args.model))?;
    let robot = GeneratedBiped::new(model)?;
    let mut opts = GaitOptions {
        step_length: args.stride,
        duration: args.duration,
        double_support: args.double_support,
        ankle_actuated: matches!(args.ankle, Ankle::Actuated),
        friction: args.mu,
        torque_limit: args.torque_limit,
        knees: match args.knees {
            Knees::Human => KneeConstraint::Human,
            Knees::Free => KneeConstraint::Free,
        },
        control_periodicity: !args.relaxed_controls,
        clearance: args.clearance,
        max_joint_speed: args.max_joint_speed,
        max_touchdown_speed: args.max_touchdown_speed.unwrap_or(f64::INFINITY),
        refinements: args.refinements,
        strategy: match args.starts {
            Starts::Direct => StartStrategy::Direct,
            Starts::Continuation => StartStrategy::Continuation,
            Starts::Both => StartStrategy::Both,
        },
        reduced_double_support: matches!(args.double_support_model, DoubleSupportModel::Reduced),
        ..Default::default()
    };
    match args.grid.as_slice() {
        [ss] => opts.single_support_segments = *ss,
        [ss, ds] => {
            opts.single_support_segments = *ss;
            opts.double_support_segments = *ds;
        }
        _ => {
            return Err(format!(
                "--grid takes one or two segment counts (got {:?})",
                args.grid
            ))
        }
    }
    opts.solver.print_level = if args.quiet { 0 } else { args.print_level };
    opts.solver.derivative_test = args.derivative_test;
    opts.solver.max_iter = args.max_iter;
    opts.solver.algorithm = match args.solver {
        Solver::Sqp => optimizer::Algorithm::Sqp,
        Solver::Ip => optimizer::Algorithm::InteriorPoint,
    };
    validate(&robot, &opts)?;
    // before any work: an unusable --out fails now, not after the solve
    let out_dir = OutputDir::prepare(&args.out, &is_output)?;
    let mut naive = naive_comparison(&robot, &opts)?;
    if args.naive {
        print_naive(&naive);
        return Ok(0);
    }
    println!(
        "biped walk: {} ({}), step {} m in {} s, {:.0} % double support, {} ankle, joint ranges {}",
        robot.name(),
        robot.source(),
        opts.step_length,
        opts.duration,
        100.0 * opts.double_support,
        if opts.ankle_actuated {
            "actuated"
        } else {
            "passive"
        },
        if opts.knees == KneeConstraint::Human {
            "of the model"
        } else {
            "free"
        },
    );
    if !args.quiet {
        println!(
            "solving from {} naive starts in parallel on the coarse grid, then refining the best (the next one if it fails)",
            starts().len()
        );
    }
    // A bar over the silent parallel starts (stderr, drawn only on a terminal).
    let bar = if args.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(start_solves(&opts) as u64)
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{spinner} starts {pos}/{len} [{elapsed}] {msg}")
            .map_err(|e| e.to_string())?,
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    let n_starts = bar.length().unwrap_or(0);
    let sol = solve_gait_observed(&robot, &opts, &|report| {
        // The starts report first (the refinements only after all of them have ended).
        if bar.position() < n_starts {
            bar.inc(1);
            bar.set_message(format!("last: cost {:.4}, {}", report.cost, report.status));
            if bar.position() == n_starts {
                bar.finish_and_clear();
            }
        }
    });
    bar.finish_and_clear();
    let sol = match sol {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: the gait solve failed: {e}");
            return Ok(EXIT_NO_SOLUTION);
        }
    };
    println!("\nsolves (* = the start that won):");
    println!(
        "  {:<64} {:>9} {:>12} {:>6} {:>8}  status",
        "start", "segments", "cost", "iter", "time"
    );
    for (k, s) in sol.stages.iter().enumerate() {
        let segs: Vec<String> = s.segments.iter().map(|n| n.to_string()).collect();
        println!(
            "{} {:<64} {:>9} {:>12.4} {:>6} {:>7.2}s  {}",
            if k == sol.winner { "*" } else { " " },
            s.name,
            segs.join(" + "),
            s.cost,
            s.iterations,
            s.seconds,
            s.status
        );
    }
    let (summary, samples) = evaluate(&robot, &opts, &sol)?;
    print_summary(&summary);
    naive.ratio = Some((naive.cost + naive.unactuated_cost) / sol.cost);
    print_naive(&naive);
    sol.verification.print(&opts, &robot.joint_names());
    let report = Report {
        summary: &summary,
        naive: &naive,
        verification: &sol.verification,
    };
    let files = write_outputs(&out_dir, &robot, &opts, &sol, &report, &samples)?;
    println!("wrote into {}: {}", args.out.display(), files.join(", "));
    if sol.verified() {
        Ok(0)
    } else {
        eprintln!("error: {}", sol.status());
        Ok(EXIT_UNVERIFIED)
    }
}
