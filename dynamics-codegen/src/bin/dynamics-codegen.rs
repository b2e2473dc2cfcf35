//! `dynamics-codegen MODEL.yaml -o OUT.rs`: compile a model to a Rust module.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    version,
    about = "Compile a YAML link description to straight-line Rust dynamics"
)]
struct Cli {
    /// The model file (YAML, see docs/model-format.md).
    model: PathBuf,
    /// Where to write the generated module ("-" for standard output).
    #[arg(short, long, default_value = "-")]
    output: PathBuf,
    /// Module name (default: the model's `name`).
    #[arg(long)]
    module: Option<String>,
    /// Only check the model; write nothing.
    #[arg(long)]
    check: bool,
    /// Compile the floating-base variant: the planar root set free by x and y joints.
    #[arg(long)]
    floating: bool,
    /// Leave out the derivative functions (for models beyond 40 joints, or a faster build).
    #[arg(long)]
    no_derivatives: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(m) = &cli.module {
        if let Some(why) = dynamics_codegen::identifier::problem(m) {
            eprintln!("error: --module: {why}");
            return ExitCode::from(2);
        }
    }
    let options = dynamics_codegen::Options {
        floating_base: cli.floating,
        derivatives: !cli.no_derivatives,
    };
    let result = if cli.check {
        dynamics_codegen::Model::from_file(&cli.model)
            .and_then(|m| {
                let m = if cli.floating {
                    m.with_floating_base()?
                } else {
                    m
                };
                let module = cli.module.clone().unwrap_or_else(|| m.name.clone());
                dynamics_codegen::generate::preflight(&m, &module, options)?;
                Ok(m)
            })
            .map(|m| {
                eprintln!(
                    "{}: ok: model `{}`, {} dofs, {} links, {} contacts",
                    cli.model.display(),
                    m.name,
                    m.nq,
                    m.links.len(),
                    m.contacts.len()
                );
            })
    } else {
        dynamics_codegen::compile_file_with(&cli.model, cli.module.as_deref(), options).and_then(
            |(_, code)| {
                if cli.output.as_os_str() == "-" {
                    print!("{code}");
                    Ok(())
                } else {
                    dynamics_codegen::write_if_changed(&cli.output, &code)
                }
            },
        )
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
