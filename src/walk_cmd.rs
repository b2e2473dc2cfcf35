//! `biped walk`: the paper's experiment — the periodic minimum-energy gait — with a summary on
//! the terminal and `gait.json` / `gait.csv` in the output directory.
//!
//! Exit codes: 0 a verified gait; 1 bad input or an internal error (nothing written);
//! 2 no solve converged (nothing written); 3 a gait optimal on its grid that fails
//! verification after the refinements (written, with the failed checks in gait.json).

use crate::cli_values::{finite, iterations, print_level, refinements, segments};
use crate::output_dir::OutputDir;
use crate::plots::{
    animated_gif, animated_svg, write_charts, write_filmstrip, Chart, Frame, Series,
};
use crate::robot_adapter::{GeneratedBiped, Side};
use biped_model::double_support::DoubleSupport;
use biped_model::gait::StageReport;
use biped_model::naive::naive_gait;
use biped_model::options::{actuated_joints, validate, GaitOptions, StartStrategy};
use biped_model::single_support::SingleSupport;
use biped_model::solve::{solve_gait_observed, start_solves, starts, GaitSolution};
use biped_model::verification::Verification;
use biped_model::{KneeConstraint, Robot};
use plotters::style::RGBColor;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
    /// Knees: bend the human way only (default) or free.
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

#[derive(Serialize)]
struct Summary {
    /// "optimal and verified", or what fails.
    status: String,
    verified: bool,
    /// The final solve's NLP status.
    solver_status: String,
    /// The NLP algorithm that produced the gait.
    solver: String,
    cost: f64,
    cost_per_metre: f64,
    mean_mechanical_power: f64,
    peak_torques: Vec<(String, f64)>,
    /// Iterations and time of the final solve (on the requested grid).
    iterations: usize,
    solve_seconds: f64,
    /// Wall time of the whole solve: every start (in parallel) and every refinement.
    total_solve_seconds: f64,
    /// Iterations of all solves together.
    total_iterations: usize,
    constraint_violation: f64,
}

/// The paper's comparison: the naive trajectory's cost against the optimum's.
#[derive(Serialize)]
struct NaiveComparison {
    /// ∫‖u‖² dt over the robot's actuated joints.
    cost: f64,
    /// ∫ τ² dt the naive motion needs at joints without a motor (it is not realisable without
    /// them; counted here so the comparison is not flattered).
    unactuated_cost: f64,
    /// (cost + unactuated_cost) / optimal cost.
    ratio: Option<f64>,
}

#[derive(Serialize)]
struct Sample {
    t: f64,
    phase: &'static str,
    q: Vec<f64>,
    qd: Vec<f64>,
    u: Vec<f64>,
    /// (F_x, F_y) on the stance (rear) foot and the swing (front) foot, acting on the robot.
    stance_force: [f64; 2],
    swing_force: [f64; 2],
}

#[derive(Serialize)]
struct GaitFile<'a> {
    model: &'a str,
    source: &'a str,
    options: &'a GaitOptions,
    joints: Vec<String>,
    actuated: Vec<String>,
    summary: &'a Summary,
    /// Every solve (the starts on the coarse grid, then the refinements) and the winner.
    solves: &'a [StageReport],
    winner: usize,
    naive: &'a NaiveComparison,
    verification: &'a Verification,
    samples: &'a [Sample],
}

/// The naive gait's cost with the solution's actuation.
fn naive_comparison(robot: &GeneratedBiped, opts: &GaitOptions) -> Result<NaiveComparison, String> {
    let naive = naive_gait(robot, opts, 400)?;
    let actuated = actuated_joints(robot, opts);
    let passive: Vec<usize> = (0..robot.nq()).filter(|j| !actuated.contains(j)).collect();
    let cost =
        |joints: &[usize]| naive.single_support.cost(joints) + naive.double_support.cost(joints);
    Ok(NaiveComparison {
        cost: cost(&actuated),
        unactuated_cost: cost(&passive),
        ratio: None,
    })
}

fn print_naive(n: &NaiveComparison) {
    println!(
        "naive gait (key poses, inverse-dynamics torques): ∫‖u‖² dt = {:.3} on the motors, \
         plus {:.3} on joints without one",
        n.cost, n.unactuated_cost
    );
    if let Some(r) = n.ratio {
        println!("  naive / optimal cost = {r:.1}");
    }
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
        "biped walk: {} ({}), step {} m in {} s, {:.0} % double support, {} ankle, {} knees",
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
            "human"
        } else {
            "free"
        },
    );
    if !args.quiet {
        println!(
            "solving from {} naive starts in parallel on the coarse grid, then refining the best",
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

fn evaluate(
    robot: &GeneratedBiped,
    opts: &GaitOptions,
    sol: &GaitSolution,
) -> Result<(Summary, Vec<Sample>), String> {
    let nq = robot.nq();
    let names = robot.joint_names();
    let ds = DoubleSupport::new(robot, sol.actuated.clone(), opts.friction);
    let ss = SingleSupport::new(robot, sol.actuated.clone(), opts.friction);
    let mut samples = Vec::new();
    let mut peak = vec![0.0f64; sol.actuated.len()];
    let mut energy = 0.0;
    let dt = 0.005;
    let mut t0 = 0.0;
    for (k, phase) in sol.trajectory.phases.iter().enumerate() {
        let n = (phase.duration / dt).ceil() as usize;
        for i in 0..=n {
            let t = phase.duration * i as f64 / n as f64;
            let x = phase.state(t);
            let u = phase.control(t);
            let (stance_force, swing_force) = if k == 0 {
                // Single support: the stance foot carries the whole body.
                let f = ss.stance_reaction(&x, &u).map_err(|e| e.to_string())?;
                (f, [0.0, 0.0])
            } else {
                let (front, rear) = ds.reactions(&x, &u).map_err(|e| e.to_string())?;
                (rear, front)
            };
            for (p, v) in peak.iter_mut().zip(&u) {
                *p = p.max(v.abs());
            }
            if i < n {
                let w = phase.duration / n as f64;
                energy += w * sol
                    .actuated
                    .iter()
                    .zip(&u)
                    .map(|(&j, v)| (v * x[nq + j]).abs())
                    .sum::<f64>();
            }
            samples.push(Sample {
                t: t0 + t,
                phase: if k == 0 {
                    "single_support"
                } else {
                    "double_support"
                },
                q: x[..nq].to_vec(),
                qd: x[nq..].to_vec(),
                u,
                stance_force,
                swing_force,
            });
        }
        t0 += phase.duration;
    }
    let r = &sol.result;
    Ok((
        Summary {
            status: sol.status(),
            verified: sol.verified(),
            solver_status: format!("{:?}", r.status),
            solver: match opts.solver.algorithm {
                optimizer::Algorithm::InteriorPoint => "interior point".into(),
                optimizer::Algorithm::Sqp => "SQP".into(),
            },
            cost: sol.cost,
            cost_per_metre: sol.cost / opts.step_length,
            mean_mechanical_power: energy / opts.duration,
            peak_torques: sol
                .actuated
                .iter()
                .zip(&peak)
                .map(|(&j, p)| (names[j].clone(), *p))
                .collect(),
            iterations: r.iterations,
            solve_seconds: r.timings.total.as_secs_f64(),
            total_solve_seconds: sol.seconds,
            total_iterations: sol.stages.iter().map(|s| s.iterations).sum(),
            constraint_violation: r.constraint_violation,
        },
        samples,
    ))
}

fn print_summary(s: &Summary) {
    println!();
    println!("Gait: {} ({}, {})", s.status, s.solver_status, s.solver);
    println!("  cost ∫‖u‖² dt ........ {:.6} N²m²s", s.cost);
    println!("  cost per metre ....... {:.6} N²m²s/m", s.cost_per_metre);
    println!("  mean |mech. power| ... {:.3} W", s.mean_mechanical_power);
    for (j, p) in &s.peak_torques {
        println!("  peak torque {j:<12} {p:8.3} N m");
    }
    println!(
        "  iterations ........... {} in the final solve ({:.3} s); {} in all solves",
        s.iterations, s.solve_seconds, s.total_iterations
    );
    println!(
        "  solve time ........... {:.3} s wall (starts in parallel, refinements, verifications)",
        s.total_solve_seconds
    );
}

/// What `biped walk` found out about the gait, besides the samples.
struct Report<'a> {
    summary: &'a Summary,
    naive: &'a NaiveComparison,
    verification: &'a Verification,
}

fn write_outputs(
    dir: &OutputDir,
    robot: &GeneratedBiped,
    opts: &GaitOptions,
    sol: &GaitSolution,
    report: &Report,
    samples: &[Sample],
) -> Result<Vec<String>, String> {
    let names = robot.joint_names();
    let file = GaitFile {
        model: robot.name(),
        source: robot.source(),
        options: opts,
        joints: names.clone(),
        actuated: sol.actuated.iter().map(|&j| names[j].clone()).collect(),
        summary: report.summary,
        solves: &sol.stages,
        winner: sol.winner,
        naive: report.naive,
        verification: report.verification,
        samples,
    };
    let json = serde_json::to_string_pretty(&file).map_err(|e| e.to_string())?;
    let mut csv = String::from("t,phase");
    for n in &names {
        write!(csv, ",q_{n}").unwrap();
    }
    for n in &names {
        write!(csv, ",qd_{n}").unwrap();
    }
    for &j in &sol.actuated {
        write!(csv, ",u_{}", names[j]).unwrap();
    }
    csv.push_str(",stance_fx,stance_fy,swing_fx,swing_fy\n");
    for s in samples {
        write!(csv, "{},{}", s.t, s.phase).unwrap();
        for v in
            s.q.iter()
                .chain(&s.qd)
                .chain(&s.u)
                .chain(&s.stance_force)
                .chain(&s.swing_force)
        {
            write!(csv, ",{v}").unwrap();
        }
        csv.push('\n');
    }
    // Everything goes to a staging directory first and replaces DIR only when complete.
    let stage = dir.stage()?;
    let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    let mut files = vec!["gait.json".to_string(), "gait.csv".to_string()];
    for (name, text) in [("gait.json", &json), ("gait.csv", &csv)] {
        let path = stage.path().join(name);
        std::fs::write(&path, text).map_err(|e| io(&path, e))?;
    }
    files.extend(pictures(stage.path(), robot, opts, sol, samples)?);
    let page = page(robot, opts, report);
    let path = stage.path().join("index.html");
    std::fs::write(&path, crate::html::render(&page)).map_err(|e| io(&path, e))?;
    files.push("index.html".into());
    debug_assert!(files.iter().all(|f| is_output(f)), "{files:?}");
    stage.commit()?;
    Ok(files)
}

/// The HTML page's text: the summary of the terminal, the failed checks.
fn page<'a>(
    robot: &GeneratedBiped,
    opts: &GaitOptions,
    report: &'a Report,
) -> crate::html::Page<'a> {
    let s = report.summary;
    let mut rows = vec![
        (
            "model".to_string(),
            format!("{} ({})", robot.name(), robot.source()),
        ),
        (
            "gait".to_string(),
            format!(
                "step {} m in {} s, {:.0} % double support",
                opts.step_length,
                opts.duration,
                100.0 * opts.double_support
            ),
        ),
        ("cost ∫‖u‖² dt".to_string(), format!("{:.6} N²m²s", s.cost)),
        (
            "cost per metre".to_string(),
            format!("{:.6} N²m²s/m", s.cost_per_metre),
        ),
        (
            "mean |mechanical power|".to_string(),
            format!("{:.3} W", s.mean_mechanical_power),
        ),
    ];
    for (j, p) in &s.peak_torques {
        rows.push((format!("peak torque, {j}"), format!("{p:.3} N m")));
    }
    rows.push((
        "solver".to_string(),
        format!("{} ({})", s.solver, s.solver_status),
    ));
    rows.push((
        "iterations".to_string(),
        format!(
            "{} in the final solve, {} in all",
            s.iterations, s.total_iterations
        ),
    ));
    rows.push((
        "solve time".to_string(),
        format!("{:.3} s wall", s.total_solve_seconds),
    ));
    if let Some(r) = report.naive.ratio {
        rows.push(("naive / optimal cost".to_string(), format!("{r:.1}")));
    }
    crate::html::Page {
        title: format!("biped walk — {}", robot.name()),
        status: &s.status,
        verified: s.verified,
        rows,
        failures: report
            .verification
            .failures
            .iter()
            .map(|f| format!("{}: {}", f.check, f.message))
            .collect(),
        charts: PLOTS
            .iter()
            .map(|(f, c)| (format!("{f}.png"), c.to_string()))
            .collect(),
    }
}

/// The line charts `biped walk` draws, each as PNG and SVG: file stem and what it shows (the
/// chart's title and the page's caption). The filmstrip `walking` is drawn besides them.
const PLOTS: [(&str, &str); 4] = [
    ("joint_angles", "joint angles"),
    ("torques", "joint torques"),
    ("ground_reactions", "ground reactions on the robot"),
    ("phase_portrait", "phase portrait"),
];

/// Whether `name` is a file `biped walk` writes (the output directory holds nothing else).
pub fn is_output(name: &str) -> bool {
    let fixed = [
        "gait.json",
        "gait.csv",
        "walking_animation.svg",
        "walking_animation.gif",
        "index.html",
    ];
    fixed.contains(&name)
        || name.rsplit_once('.').is_some_and(|(stem, ext)| {
            (stem == "walking" || PLOTS.iter().any(|p| p.0 == stem))
                && (ext == "png" || ext == "svg")
        })
}

/// Leg colours: the stance leg of the first half step, the other leg, the rest of the body.
const LEG_A: RGBColor = RGBColor(31, 119, 180);
const LEG_B: RGBColor = RGBColor(214, 39, 40);
const TORSO: RGBColor = RGBColor(40, 40, 40);

/// The stick figure at configuration q, shifted by `dx`: one line per drawn segment of a link
/// (from the model's generated link placements), always in the same order and colour — the
/// links of the first half step's stance side in leg A's, their partners in leg B's, the rest
/// in the torso's. The legs exchange the stance and swing roles every half step, so in a
/// `swapped` half step leg A is the swing leg: each line then follows its physical body.
pub(crate) fn frame(robot: &GeneratedBiped, q: &[f64], dx: f64, swapped: bool) -> Frame {
    Frame {
        lines: robot
            .figure(q, swapped)
            .into_iter()
            .map(|(line, side)| {
                let colour = match side {
                    Side::Stance => LEG_A,
                    Side::Swing => LEG_B,
                    Side::Body => TORSO,
                };
                (line.iter().map(|p| (p[0] + dx, p[1])).collect(), colour)
            })
            .collect(),
    }
}

/// Plots, the filmstrip and the animation of a gait (files written into `dir`).
fn pictures(
    dir: &Path,
    robot: &GeneratedBiped,
    opts: &GaitOptions,
    sol: &GaitSolution,
    samples: &[Sample],
) -> Result<Vec<String>, String> {
    let names = robot.joint_names();
    let nq = robot.nq();
    let touchdown = sol.phase_durations[0];
    let curve = |name: String, f: &dyn Fn(&Sample) -> f64| Series {
        name,
        points: samples.iter().map(|s| (s.t, f(s))).collect(),
    };
    let title = |what: &str| {
        format!(
            "{what} — {}, step {} m in {} s",
            robot.name(),
            opts.step_length,
            opts.duration
        )
    };
    let charts = vec![
        Chart {
            file: PLOTS[0].0,
            title: title(PLOTS[0].1),
            x_label: "t [s]",
            y_label: "q [rad]",
            series: (0..nq)
                .map(|j| curve(names[j].clone(), &|s| s.q[j]))
                .collect(),
            markers: vec![touchdown],
        },
        Chart {
            file: PLOTS[1].0,
            title: title(PLOTS[1].1),
            x_label: "t [s]",
            y_label: "u [N m]",
            series: sol
                .actuated
                .iter()
                .enumerate()
                .map(|(k, &j)| curve(names[j].clone(), &|s| s.u[k]))
                .collect(),
            markers: vec![touchdown],
        },
        Chart {
            file: PLOTS[2].0,
            title: title(PLOTS[2].1),
            x_label: "t [s]",
            y_label: "F [N]",
            series: vec![
                curve("stance foot F_x".into(), &|s| s.stance_force[0]),
                curve("stance foot F_y".into(), &|s| s.stance_force[1]),
                curve("swing foot F_x".into(), &|s| s.swing_force[0]),
                curve("swing foot F_y".into(), &|s| s.swing_force[1]),
            ],
            markers: vec![touchdown],
        },
        Chart {
            file: PLOTS[3].0,
            title: title(PLOTS[3].1),
            x_label: "q [rad]",
            y_label: "q̇ [rad/s]",
            series: (0..nq)
                .map(|j| Series {
                    name: names[j].clone(),
                    points: samples.iter().map(|s| (s.q[j], s.qd[j])).collect(),
                })
                .collect(),
            markers: vec![],
        },
    ];
    let mut files = write_charts(dir, &charts)?;
    // Half step k is the first relabelled (legs exchanged when k is odd), k step lengths on.
    let at = |t: f64| -> &Sample {
        let k = samples.partition_point(|s| s.t < t).min(samples.len() - 1);
        &samples[k]
    };
    let (half_steps, per_strip) = (4, 6);
    let strip: Vec<Frame> = (0..half_steps * per_strip)
        .map(|k| {
            let half = k / per_strip;
            let t = opts.duration * (k % per_strip) as f64 / per_strip as f64;
            frame(
                robot,
                &at(t).q,
                half as f64 * opts.step_length,
                half % 2 == 1,
            )
        })
        .collect();
    files.extend(write_filmstrip(
        dir,
        "walking",
        &title(&format!(
            "{half_steps} half steps, every 1/{per_strip} of a half step (blue and red: the two legs)"
        )),
        &strip,
    )?);
    // The animation: two half steps (one stride) per loop, the camera following the body at the
    // mean speed while the ground ticks scroll back by one stride, so the loop is seamless.
    let per_half = 40;
    let speed = opts.step_length / opts.duration;
    let moving: Vec<Frame> = (0..2 * per_half)
        .map(|k| {
            let second = k >= per_half;
            let t = opts.duration * (k % per_half) as f64 / per_half as f64;
            let dx = if second { opts.step_length } else { 0.0 };
            let time = opts.duration * k as f64 / per_half as f64;
            frame(robot, &at(t).q, dx - speed * time, second)
        })
        .collect();
    let (period, advance) = (2.0 * opts.duration, 2.0 * opts.step_length);
    let path = dir.join("walking_animation.svg");
    std::fs::write(&path, animated_svg(&moving, period, advance))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    files.push("walking_animation.svg".into());
    let half_rate: Vec<Frame> = moving.into_iter().step_by(2).collect();
    let gif = animated_gif(&half_rate, period, advance)?;
    let path = dir.join("walking_animation.gif");
    std::fs::write(&path, gif).map_err(|e| format!("{}: {e}", path.display()))?;
    files.push("walking_animation.gif".into());
    Ok(files)
}
