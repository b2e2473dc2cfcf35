//! What `biped walk` writes: `gait.json` and `gait.csv`, the pictures and `index.html`,
//! staged in the output directory and committed at once (`output_dir.rs`).

use crate::gait_evaluation::{NaiveComparison, Sample, Summary};
use crate::gait_pictures::{pictures, PLOTS};
use crate::output_dir::OutputDir;
use crate::robot_adapter::GeneratedBiped;
use biped_model::gait::StageReport;
use biped_model::options::GaitOptions;
use biped_model::solve::GaitSolution;
use biped_model::verification::Verification;
use biped_model::Robot;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Serialize)]
pub(crate) struct GaitFile<'a> {
    pub(crate) model: &'a str,
    pub(crate) source: &'a str,
    pub(crate) options: &'a GaitOptions,
    pub(crate) joints: Vec<String>,
    pub(crate) actuated: Vec<String>,
    pub(crate) summary: &'a Summary,
    /// Every solve (the starts on the coarse grid, then the refinements) and the winner.
    pub(crate) solves: &'a [StageReport],
    pub(crate) winner: usize,
    pub(crate) naive: &'a NaiveComparison,
    pub(crate) verification: &'a Verification,
    pub(crate) samples: &'a [Sample],
}

/// What `biped walk` found out about the gait, besides the samples.
pub(crate) struct Report<'a> {
    pub(crate) summary: &'a Summary,
    pub(crate) naive: &'a NaiveComparison,
    pub(crate) verification: &'a Verification,
}

pub(crate) fn write_outputs(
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
pub(crate) fn page<'a>(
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
