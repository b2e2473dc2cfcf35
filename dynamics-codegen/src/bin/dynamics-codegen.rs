//! `dynamics-codegen MODEL.yaml -o OUT.rs`: compile a model (YAML, or URDF) to a Rust module;
//! `dynamics-codegen convert ROBOT.urdf -o ROBOT.yaml`: a URDF as this generator's YAML;
//! `dynamics-codegen export-urdf MODEL.yaml -o MODEL.urdf`: a model as URDF.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Clone, Copy, clap::ValueEnum)]
enum Algorithm {
    Auto,
    ForwardMode,
    RneaMinv,
    Unrolled,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Trig {
    Batched,
    Libm,
}

#[derive(Parser)]
#[command(
    version,
    about = "Compile a YAML link description to straight-line Rust dynamics"
)]
struct Cli {
    /// The model file (YAML, see docs/model-format.md; or `*.urdf`).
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
    /// Leave out the derivative functions (for models beyond 64 joints, or a faster build).
    #[arg(long)]
    no_derivatives: bool,
    /// Emit a function longer than this many statements as parts (rustc's time stays linear)
    #[arg(long, default_value_t = dynamics_codegen::generate::Options::default().max_function_lets)]
    max_function_lets: usize,
    /// How aba_derivatives is computed: −M⁻¹ ∂RNEA unrolled into one function (small
    /// models), composed from calls (large ones), or forward-mode tangents of ABA; auto picks
    /// by the number of dofs
    #[arg(long, value_enum, default_value_t = Algorithm::Auto)]
    derivative_algorithm: Algorithm,
    /// The joints' sines and cosines: all at once, vectorised (within one ulp of libm), or one
    /// libm `sin_cos` per joint (libm's values bit for bit)
    #[arg(long, value_enum, default_value_t = Trig::Batched)]
    trigonometry: Trig,
    /// URDF only: weld these joints at their zero (mimic joints, a gripper's fingers).
    #[arg(long, value_delimiter = ',')]
    weld: Vec<String>,
    /// URDF only: contact points at the origins of these links (feet), named after them.
    #[arg(long, value_delimiter = ',')]
    contacts: Vec<String>,
    /// URDF only: the overlay YAML beside it (floating, weld, contacts with their points; see
    /// docs/model-format.md); the flags above add to it.
    #[arg(long)]
    overlay: Option<PathBuf>,
}

#[derive(Parser)]
#[command(about = "Convert a URDF to the generator's YAML model format")]
struct ConvertCli {
    /// The URDF file.
    urdf: PathBuf,
    /// Where to write the YAML ("-" for standard output).
    #[arg(short, long, default_value = "-")]
    output: PathBuf,
    /// Weld these joints at their zero (mimic joints, a gripper's fingers).
    #[arg(long, value_delimiter = ',')]
    weld: Vec<String>,
    /// Set the root link free: six virtual joints (x, y, z, yaw, pitch, roll) before it.
    #[arg(long)]
    floating: bool,
    /// Contact points at the origins of these links (feet), named after them.
    #[arg(long, value_delimiter = ',')]
    contacts: Vec<String>,
    /// The overlay YAML beside the URDF (floating, weld, contacts with their points); the flags
    /// above add to it.
    #[arg(long)]
    overlay: Option<PathBuf>,
}

#[derive(Parser)]
#[command(about = "Write a model as URDF (gravity turned to -z, contact points as fixed links)")]
struct ExportCli {
    /// The model file (YAML, or `*.urdf`).
    model: PathBuf,
    /// Where to write the URDF ("-" for standard output).
    #[arg(short, long, default_value = "-")]
    output: PathBuf,
}

/// `export-urdf`: the model is checked as it is read.
fn export_urdf(cli: ExportCli) -> ExitCode {
    let result = dynamics_codegen::Model::from_file(&cli.model)
        .and_then(|m| write_output(&cli.output, &dynamics_codegen::urdf_export::to_urdf(&m)));
    exit(result)
}

/// Writes `text` to `path` ("-": standard output).
fn write_output(path: &std::path::Path, text: &str) -> Result<(), dynamics_codegen::Error> {
    if path.as_os_str() == "-" {
        to_stdout(text)
    } else {
        dynamics_codegen::write_if_changed(path, text)
    }
}

/// The exit status of a command, its error on standard error.
fn exit<E: std::fmt::Display>(result: Result<(), E>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The URDF options: the overlay file's, then the flags'.
fn urdf_options(
    overlay: &Option<PathBuf>,
    weld: &[String],
    floating: bool,
    contacts: &[String],
) -> Result<dynamics_codegen::urdf::UrdfOptions, String> {
    use dynamics_codegen::urdf::{UrdfContact, UrdfOptions};
    let base = match overlay {
        Some(p) => UrdfOptions::from_overlay_file(p).map_err(|e| e.to_string())?,
        None => UrdfOptions::default(),
    };
    Ok(base.merged(UrdfOptions {
        weld: weld.to_vec(),
        floating,
        contacts: contacts.iter().map(|c| UrdfContact::at_origin(c)).collect(),
    }))
}

/// `convert`: the YAML is checked as a model before it is written.
fn convert(cli: ConvertCli) -> ExitCode {
    let file = cli.urdf.display().to_string();
    let result = std::fs::read_to_string(&cli.urdf)
        .map_err(|e| format!("{file}: {e}"))
        .and_then(|text| {
            let o = urdf_options(&cli.overlay, &cli.weld, cli.floating, &cli.contacts)?;
            let c = dynamics_codegen::urdf::to_yaml(&text, &file, &o).map_err(|e| e.to_string())?;
            dynamics_codegen::urdf::model(&text, &file, &o).map_err(|e| e.to_string())?;
            write_output(&cli.output, &c.yaml).map_err(|e| e.to_string())
        });
    exit(result)
}

/// Writes to standard output; a reader that closed the pipe early (`| head`) is no error.
fn to_stdout(text: &str) -> Result<(), dynamics_codegen::Error> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(dynamics_codegen::Error::Io {
            path: "standard output".into(),
            source: e,
        }),
        _ => Ok(()),
    }
}

fn main() -> ExitCode {
    let subcommand = std::env::args_os().nth(1);
    let rest = || {
        std::env::args_os()
            .enumerate()
            .filter(|(k, _)| *k != 1)
            .map(|(_, a)| a)
    };
    if subcommand.as_ref().is_some_and(|a| a == "convert") {
        return convert(ConvertCli::parse_from(rest()));
    }
    if subcommand.as_ref().is_some_and(|a| a == "export-urdf") {
        return export_urdf(ExportCli::parse_from(rest()));
    }
    let cli = Cli::parse();
    if let Some(m) = &cli.module {
        if let Some(why) = dynamics_codegen::identifier::problem(m) {
            eprintln!("error: --module: {why}");
            return ExitCode::from(2);
        }
    }
    // A URDF's floating base is the converter's (six joints); a YAML's, the planar variant.
    let is_urdf = cli
        .model
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    if !is_urdf && (!cli.weld.is_empty() || !cli.contacts.is_empty() || cli.overlay.is_some()) {
        eprintln!(
            "error: --weld, --contacts and --overlay are for URDF models; {} is read as YAML \
             (its contacts are in the file)",
            cli.model.display()
        );
        return ExitCode::from(2);
    }
    let urdf = match urdf_options(
        &cli.overlay,
        &cli.weld,
        cli.floating && is_urdf,
        &cli.contacts,
    ) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let options = dynamics_codegen::Options {
        floating_base: cli.floating && !is_urdf,
        derivatives: !cli.no_derivatives,
        max_function_lets: cli.max_function_lets,
        derivative_algorithm: match cli.derivative_algorithm {
            Algorithm::Auto => dynamics_codegen::DerivativeAlgorithm::Auto,
            Algorithm::ForwardMode => dynamics_codegen::DerivativeAlgorithm::ForwardMode,
            Algorithm::RneaMinv => dynamics_codegen::DerivativeAlgorithm::RneaMinv,
            Algorithm::Unrolled => dynamics_codegen::DerivativeAlgorithm::Unrolled,
        },
        trigonometry: match cli.trigonometry {
            Trig::Batched => dynamics_codegen::Trigonometry::Batched,
            Trig::Libm => dynamics_codegen::Trigonometry::Libm,
        },
    };
    let result = if cli.check {
        dynamics_codegen::Model::from_file_with(&cli.model, &urdf)
            .and_then(|m| {
                let m = if options.floating_base {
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
        dynamics_codegen::compile_file_urdf(&cli.model, cli.module.as_deref(), options, &urdf)
            .and_then(|(_, code)| write_output(&cli.output, &code))
    };
    exit(result)
}
