//! `biped feedback`: the closed-loop walking controller (paper §4) — build the off-orbit table,
//! merge shards of it, and simulate many steps under each law with the stability certificate.

use crate::cli_values;
use crate::plots::{write_charts, write_filmstrip, Chart, Series};
use crate::robot_adapter::GeneratedBiped;
use biped_model::feedback::contact_projection::ContactProjection;
use biped_model::feedback::grid::{self, FeedbackTable, GridSpec};
use biped_model::feedback::grid_law::GridLaw;
use biped_model::feedback::lqr::{LqrWeights, TvLqr};
use biped_model::feedback::simulation::{
    largest_push, simulate, Outcome, Push, PushSearch, SimOptions, SimResult,
};
use biped_model::feedback::{design_orbit, poincare, Clock, FeedbackLaw, OpenLoop, Sampled};
use biped_model::off_orbit::{section_names, Orbit};
use biped_model::{GaitOptions, Robot};
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Subcommand)]
pub enum FeedbackCommand {
    /// Solve the off-orbit optimal steps on a grid around the orbit (in parallel) into a table.
    Build(BuildArgs),
    /// Merge the shards of one table.
    Merge {
        /// Shard files written by `build --shard I/N`.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        #[arg(long, default_value = "feedback.json")]
        out: PathBuf,
    },
    /// Simulate many steps under the open loop and each law; print steps walked, energy per
    /// step and the step-to-step map's eigenvalues.
    Simulate(SimulateArgs),
}

#[derive(Args)]
pub struct BuildArgs {
    #[arg(long, default_value = "five_link_biped")]
    model: String,
    #[arg(long, default_value = "feedback.json")]
    out: PathBuf,
    /// Grid offsets on each side of the centre, per coordinate.
    #[arg(long, default_value_t = 2, value_parser = cli_values::grid_points)]
    points: usize,
    /// Largest offset of each of the 7 section coordinates (3 angles [rad], 3 rates [rad/s],
    /// the feet's separation [m]).
    #[arg(long, value_delimiter = ',', value_parser = cli_values::finite)]
    radius: Option<Vec<f64>>,
    /// Section coordinates to perturb (indices 0–6; default all).
    #[arg(long, value_delimiter = ',')]
    dims: Option<Vec<usize>>,
    /// Solve only the points I mod N (for an array job), as I/N.
    #[arg(long, value_parser = cli_values::shard)]
    shard: Option<[usize; 2]>,
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
pub struct SimulateArgs {
    /// A table from `build` (without it: the open loop and the LQR about a fresh orbit).
    #[arg(long)]
    table: Option<PathBuf>,
    #[arg(long, default_value = "five_link_biped")]
    model: String,
    /// The simulated robot, when it differs from the model the law was built on.
    #[arg(long)]
    plant: Option<String>,
    #[arg(long, default_value_t = 10, value_parser = cli_values::steps)]
    steps: usize,
    /// A horizontal push at the centre of mass [N s] ...
    #[arg(long, allow_hyphen_values = true, value_parser = cli_values::finite)]
    push: Option<f64>,
    /// ... in this step ...
    #[arg(long, default_value_t = 1, value_parser = cli_values::steps)]
    push_step: usize,
    /// ... at this fraction of single support.
    #[arg(long, default_value_t = 0.3, value_parser = cli_values::unit_interval)]
    push_phase: f64,
    /// Start off the orbit: the section coordinate's offset, as INDEX=VALUE (repeatable).
    #[arg(long, value_parser = cli_values::index_value)]
    perturb: Vec<(usize, f64)>,
    /// The plant's friction coefficient (the law plans with 7/8 of it).
    #[arg(long, default_value_t = 0.8, value_parser = cli_values::positive)]
    friction: f64,
    /// Search each closed-loop law's largest recovered push, forwards and backwards, up to
    /// this many N s (at --push-step and --push-phase).
    #[arg(long, value_parser = cli_values::positive)]
    largest_push: Option<f64>,
    /// Write the plots here (PNG and SVG): the deviation from the orbit step by step, and a
    /// filmstrip of the walk under the last law that walked every step.
    #[arg(long)]
    plots: Option<PathBuf>,
    /// Write the report as JSON here.
    #[arg(long)]
    report: Option<PathBuf>,
}

fn robot(name: &str, flag: &str) -> Result<GeneratedBiped, String> {
    let m = crate::find_model(name).ok_or_else(|| format!("{flag}: unknown model `{name}`"))?;
    GeneratedBiped::new(m).map_err(|e| format!("{flag} {name}: {e}"))
}

pub fn run(cmd: FeedbackCommand) -> Result<u8, String> {
    match cmd {
        FeedbackCommand::Build(a) => build(a),
        FeedbackCommand::Merge { shards, out } => {
            let mut tables = vec![];
            for path in &shards {
                let name = path.display().to_string();
                let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
                tables.push((name.clone(), FeedbackTable::from_json(&text, &name)?));
            }
            let merged = grid::merge(tables)?;
            write_json(&out, &merged)?;
            println!(
                "merged {} shards: {} points, {} verified → {}",
                shards.len(),
                merged.points.len(),
                merged.verified(),
                out.display()
            );
            Ok(0)
        }
        FeedbackCommand::Simulate(a) => simulate_cmd(a),
    }
}

fn write_json(path: &PathBuf, v: &impl serde::Serialize) -> Result<(), String> {
    let text = serde_json::to_string(v).map_err(|e| e.to_string())?;
    let tmp = path.with_extension("partial");
    std::fs::write(&tmp, text).map_err(|e| format!("{}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

fn build(a: BuildArgs) -> Result<u8, String> {
    let r = robot(&a.model, "--model")?;
    let mut spec = GridSpec {
        points: a.points,
        ..GridSpec::for_robot(&r)
    };
    if let Some(radius) = a.radius {
        spec.radius = radius;
    }
    if let Some(dims) = a.dims {
        spec.dims = dims;
    }
    spec.validate(biped_model::off_orbit::section_dim(&r))
        .map_err(|e| format!("--radius/--dims: {e}"))?;
    let started = std::time::Instant::now();
    let (design, orbit) = design_orbit(&r, &GaitOptions::default())?;
    let all = spec.offsets().len();
    let count = a.shard.map_or(all, |[i, n]| (i..all).step_by(n).count());
    if !a.quiet {
        println!(
            "orbit: cost {:.6} (design margins), {} grid points{}",
            orbit.cost,
            count,
            a.shard
                .map_or(String::new(), |[i, n]| format!(" (shard {i}/{n} of {all})"))
        );
    }
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(count as u64)
    };
    let names = section_names(&r);
    let table = grid::build(&r, &design, &orbit, &spec, a.shard, &|p| {
        let coordinate = p
            .offset
            .iter()
            .position(|v| *v != 0.0)
            .map_or("centre".to_string(), |k| {
                format!("{} {:+.4}", names[k], p.offset[k])
            });
        let line = format!(
            "  point {:>3} ({coordinate}): {} (cost {}, {} iterations, {:.2} s)",
            p.index,
            p.step.status,
            p.step.cost.map_or("-".into(), |c| format!("{c:.3}")),
            p.step.iterations,
            p.step.seconds
        );
        // A hidden bar (no terminal) prints nothing of its own.
        if !a.quiet && bar.is_hidden() {
            println!("{line}");
        } else if !a.quiet {
            bar.println(line);
        }
        bar.inc(1);
    })?;
    bar.finish_and_clear();
    write_json(&a.out, &table)?;
    let failed: Vec<usize> = table
        .points
        .iter()
        .filter(|p| !p.step.verified)
        .map(|p| p.index)
        .collect();
    println!(
        "{} of {} points verified ({:.1} s) → {}{}",
        table.verified(),
        table.points.len(),
        started.elapsed().as_secs_f64(),
        a.out.display(),
        if failed.is_empty() {
            String::new()
        } else {
            format!("; not verified: {failed:?} (kept with their status; a law skips them)")
        }
    );
    // A table whose centre failed cannot make a law.
    let centre_ok = table.point(0).is_none_or(|p| p.step.verified);
    Ok(if centre_ok { 0 } else { 1 })
}

#[derive(serde::Serialize)]
struct LawReport {
    law: String,
    steps_walked: usize,
    outcome: Outcome,
    /// ∫‖u‖² dt per completed step.
    costs: Vec<f64>,
    /// Single- and double-support durations of each completed step [s].
    durations: Vec<(f64, f64)>,
    /// max |z − z*| after each step.
    deviations: Vec<f64>,
    /// Eigenvalue moduli of the simulated step map's Jacobian (or why it could not be formed).
    step_map_multipliers: Result<Vec<f64>, String>,
    /// With --largest-push: the largest recovered push [N s] forwards and backwards (and the
    /// smallest that fell).
    largest_push: Option<PushReport>,
}

#[derive(serde::Serialize, Clone, Copy)]
struct PushReport {
    forwards: (f64, f64),
    backwards: (f64, f64),
}

fn simulate_cmd(a: SimulateArgs) -> Result<u8, String> {
    let r = robot(&a.model, "--model")?;
    let plant_model = match &a.plant {
        Some(p) => robot(p, "--plant")?,
        None => robot(&a.model, "--model")?,
    };
    let plant_options = GaitOptions {
        friction: a.friction,
        ..GaitOptions::default()
    };
    let table = match &a.table {
        Some(path) => {
            let name = path.display().to_string();
            let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
            let t = FeedbackTable::from_json(&text, &name)?;
            if t.model != r.name() {
                return Err(format!("{name}: built for {}, not {}", t.model, r.name()));
            }
            Some(t)
        }
        None => None,
    };
    let (design, orbit) = match &table {
        Some(t) => {
            let design: GaitOptions = serde_json::from_value(t.design.clone())
                .map_err(|e| format!("the table's design options: {e}"))?;
            (design, t.orbit.clone())
        }
        None => design_orbit(&r, &plant_options)?,
    };
    let sim_options = GaitOptions {
        friction: a.friction,
        ..design.clone()
    };
    let clock = Clock::new(&orbit, 1000.0);
    let lqr = TvLqr::new(&r, &design, &orbit, &clock, LqrWeights::default())?;
    let open = OpenLoop {
        nominal: Sampled::new(&orbit.trajectory.phases, &clock),
    };
    let grid_laws = match &table {
        Some(t) => vec![
            GridLaw::new(t, &clock, None)?,
            GridLaw::new(t, &clock, Some(&lqr))?,
        ],
        None => vec![],
    };
    let lqr_cones = ContactProjection::for_design(&lqr, &r, &design, &orbit, &clock);
    let grid_cones: Vec<ContactProjection> = grid_laws
        .iter()
        .skip(1)
        .map(|l| ContactProjection::for_design(l, &r, &design, &orbit, &clock))
        .collect();
    let mut laws: Vec<&dyn FeedbackLaw> = vec![&open, &lqr, &lqr_cones];
    laws.extend(grid_laws.iter().map(|l| l as &dyn FeedbackLaw));
    laws.extend(grid_cones.iter().map(|l| l as &dyn FeedbackLaw));
    let mut start = orbit.section.clone();
    for &(k, v) in &a.perturb {
        if k >= start.len() {
            return Err(format!(
                "--perturb {k}=…: the section has coordinates 0..{}",
                start.len()
            ));
        }
        start[k] += v;
    }
    let push = a.push.map(|impulse| Push {
        step: a.push_step,
        phase: a.push_phase,
        impulse,
    });
    println!(
        "orbit: cost {:.4} per step; LQR Floquet multipliers |λ| (linearisation): closed {:.3e}, open {:.3e}",
        orbit.cost,
        lqr.multipliers(true)[0].norm(),
        lqr.multipliers(false)[0].norm()
    );
    let mut reports = vec![];
    let mut walks = vec![];
    // The first law is the open loop; the others close it.
    for (k, law) in laws.into_iter().enumerate() {
        let sim = SimOptions {
            steps: a.steps,
            start: start.clone(),
            push,
            tolerance: 1e-9,
            record: a.plots.is_some(),
        };
        let res = simulate(&plant_model, &sim_options, &orbit, &clock, law, &sim);
        let closed_loop = k > 0;
        let largest_push = a.largest_push.filter(|_| closed_loop).map(|max| {
            let search = |sign: f64| {
                let s = PushSearch {
                    sign,
                    step: (max / 20.0).max(0.05),
                    max,
                    resolution: 0.02,
                };
                largest_push(&plant_model, &sim_options, &orbit, &clock, law, &sim, &s)
            };
            let (forwards, backwards) = std::thread::scope(|scope| {
                let back = scope.spawn(|| search(-1.0));
                (
                    search(1.0),
                    back.join().expect("the backwards push search panicked"),
                )
            });
            PushReport {
                forwards,
                backwards,
            }
        });
        let multipliers = poincare::multipliers(&plant_model, &sim_options, &orbit, &clock, law)
            .map(|v| v.iter().map(|c| c.norm()).collect::<Vec<f64>>());
        let deviations: Vec<f64> = res
            .steps
            .iter()
            .map(|s| orbit.deviation(&s.z_end))
            .collect();
        let mean = res.steps.iter().map(|s| s.cost).sum::<f64>() / res.steps.len() as f64;
        let energy = if res.steps.is_empty() {
            "-".to_string()
        } else {
            format!(
                "{mean:.2} ({:+.2} % vs orbit)",
                100.0 * (mean / orbit.cost - 1.0)
            )
        };
        println!(
            "{:<26} {:>4} of {} steps  {}  energy/step {energy}  |λ|max {}",
            law.name(),
            res.steps.len(),
            a.steps,
            match &res.outcome {
                Outcome::Walked => "walked".to_string(),
                Outcome::Fell { step, time, reason } =>
                    format!("fell in step {step} at {time:.3} s: {reason}"),
            },
            match &multipliers {
                Ok(m) => format!("{:.3e}", m[0]),
                Err(e) => format!("n/a ({e})"),
            }
        );
        if let Some(p) = &largest_push {
            let show = |(lo, hi): (f64, f64)| {
                if lo.is_nan() {
                    "none (falls without a push)".to_string()
                } else if hi.is_infinite() {
                    format!(
                        "≥ {lo:.2} N s (none up to {:.2} fell)",
                        a.largest_push.unwrap()
                    )
                } else {
                    format!("{lo:.2} N s (falls at {hi:.2})")
                }
            };
            println!(
                "{:<26} largest push recovered: forwards {}, backwards {}",
                "",
                show(p.forwards),
                show(p.backwards)
            );
        }
        reports.push(LawReport {
            law: law.name().to_string(),
            steps_walked: res.steps.len(),
            outcome: res.outcome.clone(),
            costs: res.steps.iter().map(|s| s.cost).collect(),
            durations: res
                .steps
                .iter()
                .map(|s| (s.single_support, s.double_support))
                .collect(),
            deviations,
            step_map_multipliers: multipliers,
            largest_push,
        });
        walks.push((law.name().to_string(), closed_loop, res));
    }
    if let Some(dir) = &a.plots {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let files = pictures(dir, &plant_model, &orbit, &walks, &start, push)?;
        println!("plots in {}: {}", dir.display(), files.join(", "));
    }
    if let Some(path) = &a.report {
        let v = serde_json::json!({
            "orbit_cost": orbit.cost,
            "lqr_multipliers_closed": lqr.multipliers(true).iter().map(|c| c.norm()).collect::<Vec<_>>(),
            "lqr_multipliers_open": lqr.multipliers(false).iter().map(|c| c.norm()).collect::<Vec<_>>(),
            "laws": reports,
        });
        write_json(path, &v)?;
    }
    if walks.iter().any(|(_, closed, res)| *closed && !res.fell()) {
        Ok(0)
    } else {
        println!("no closed-loop law walked {} steps", a.steps);
        Ok(1)
    }
}

/// The deviation from the orbit after each step, per law (log scale), and a filmstrip of the
/// last closed-loop law that walked every step.
fn pictures(
    dir: &std::path::Path,
    robot: &GeneratedBiped,
    orbit: &Orbit,
    walks: &[(String, bool, SimResult)],
    start: &[f64],
    push: Option<Push>,
) -> Result<Vec<String>, String> {
    let series = walks
        .iter()
        .filter(|(_, _, res)| !res.steps.is_empty())
        .map(|(name, _, res)| {
            let start = orbit.deviation(start);
            let points = std::iter::once(start)
                .chain(res.steps.iter().map(|s| orbit.deviation(&s.z_end)))
                .enumerate()
                .map(|(k, d)| (k as f64, d.max(1e-16).log10()))
                .collect();
            Series {
                name: name.clone(),
                points,
            }
        })
        .collect();
    let mut files = write_charts(
        dir,
        &[Chart {
            file: "deviation",
            // The 1 kHz sampled-data loop settles ~2e-3 from the continuous orbit (its own
            // fixed point; an unperturbed run shows the same level).
            title: "deviation from the orbit at each lift-off".into(),
            x_label: "step",
            y_label: "log10 max |z - z*|",
            series,
            markers: vec![],
        }],
    )?;
    let Some((name, _, res)) = walks.iter().rev().find(|(_, c, res)| *c && !res.fell()) else {
        return Ok(files);
    };
    // Every 0.15 s of three steps: the first, or the one before the push's and two after.
    let first = push.map_or(0, |p| p.step.saturating_sub(1));
    let mut frames = vec![];
    let mut next = f64::NEG_INFINITY;
    for s in res
        .samples
        .iter()
        .filter(|s| s.step >= first && s.step < first + 3)
    {
        if s.t >= next {
            let q = &s.x[..robot.nq()];
            frames.push(crate::gait_pictures::frame(
                robot,
                q,
                s.origin,
                s.step % 2 == 1,
            ));
            next = s.t + 0.15;
        }
    }
    let what = match push {
        Some(p) => format!("a push of {:+.2} N s in step {}", p.impulse, p.step),
        None => "the start".to_string(),
    };
    files.extend(write_filmstrip(
        dir,
        "filmstrip",
        &format!(
            "{name}: steps {first}–{} with {what}, every 0.15 s",
            first + 2
        ),
        &frames,
    )?);
    Ok(files)
}
