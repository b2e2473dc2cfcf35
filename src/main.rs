//! The `biped` command line.

use biped::dynamics_cmd::{evaluate, State};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    version,
    about = "Generated rigid-body dynamics and minimum-energy walking for YAML robots"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a compiled model (M, h, q̈, contacts, constrained dynamics, impact) and print JSON.
    Dynamics {
        /// Model: module name, model name or source path (see `biped models`).
        #[arg(long, default_value = "five_link_biped")]
        model: String,
        /// JSON file with a list of states {q, qd?, tau?, active?} (a conformance cases.json works).
        #[arg(long, conflicts_with_all = ["q", "qd", "tau"])]
        states: Option<PathBuf>,
        /// Joint positions, comma-separated (default: a generic pose inside the joint ranges).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = biped::cli_values::finite)]
        q: Option<Vec<f64>>,
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = biped::cli_values::finite)]
        qd: Option<Vec<f64>>,
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = biped::cli_values::finite)]
        tau: Option<Vec<f64>>,
        /// Contacts held by the contact algorithm and the impact (default: all that can move).
        #[arg(long, value_delimiter = ',')]
        active: Option<Vec<String>>,
    },
    /// Solve for the periodic minimum-energy walking gait (the paper's experiment).
    Walk(biped::walk_cmd::WalkArgs),
    /// The closed-loop controller: off-orbit table, laws, simulation, stability (paper §4).
    #[command(subcommand)]
    Feedback(biped::feedback_cmd::FeedbackCommand),
    /// List the compiled models.
    Models,
}

/// Ok(exit code) or an error message (exit 1).
fn run(cli: Cli) -> Result<u8, String> {
    match cli.command {
        Command::Walk(args) => biped::walk_cmd::run(args),
        Command::Feedback(cmd) => biped::feedback_cmd::run(cmd),
        Command::Models => {
            for m in biped::all_models() {
                println!(
                    "{:<32} {:>3} dofs  {:>2} contacts  {}",
                    m.module(),
                    m.nq(),
                    m.contact_names().len(),
                    m.source()
                );
            }
            Ok(0)
        }
        Command::Dynamics {
            model,
            states,
            q,
            qd,
            tau,
            active,
        } => {
            let m = biped::find_model(&model).ok_or_else(|| {
                let names: Vec<&str> = biped::all_models().map(|m| m.module()).collect();
                format!(
                    "--model: unknown model `{model}` (compiled: {})",
                    names.join(", ")
                )
            })?;
            let list: Vec<State> = match states {
                Some(path) => {
                    let text = std::fs::read_to_string(&path)
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                    serde_json::from_str(&text).map_err(|e| {
                        format!("{}:{}:{}: {e}", path.display(), e.line(), e.column())
                    })?
                }
                None => {
                    // A generic state (no special angles, inside the joints' ranges), the
                    // same for every model of the same size.
                    let (lo, hi) = (m.lower(), m.upper());
                    let sample: Vec<f64> = (0..m.nq())
                        .map(|i| (0.3 * (1.7 * i as f64 + 0.5).sin()).clamp(lo[i], hi[i]))
                        .collect();
                    let sample_qd: Vec<f64> = (0..m.nq())
                        .map(|i| 0.8 * (1.3 * i as f64 + 0.2).cos())
                        .collect();
                    vec![State {
                        model: None,
                        expect: None,
                        joints: None,
                        name: None,
                        comment: None,
                        q: q.unwrap_or(sample),
                        qd: Some(qd.unwrap_or(sample_qd)),
                        tau,
                        active,
                    }]
                }
            };
            let mut out = Vec::new();
            for (i, s) in list.iter().enumerate() {
                out.push(evaluate(m, s, &format!("state {i}"))?);
            }
            let v = if out.len() == 1 {
                out.pop().unwrap()
            } else {
                serde_json::Value::Array(out)
            };
            println!(
                "{}",
                serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
            );
            Ok(0)
        }
    }
}

fn main() -> ExitCode {
    // bad arguments exit 1 like every other bad input (clap's own 2 is `walk`'s "no solution")
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::FAILURE
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match run(cli) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
