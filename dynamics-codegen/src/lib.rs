//! `dynamics-codegen`: a build-time compiler from a YAML link description to unrolled,
//! straight-line Rust rigid-body dynamics.
//!
//! Pipeline: YAML → [`Model`] (checked, re-rooted, fixed joints welded) → the recursive algorithms
//! of [`algorithms`] run once over the symbolic [`expr::Expr`] → [`emit`] → prettyplease.
//! The same algorithms run on `f64` are the [`runtime`] oracle.
//!
//! From a `build.rs`:
//! ```no_run
//! let out = std::env::var("OUT_DIR").unwrap();
//! dynamics_codegen::Builder::new()
//!     .model("models/five_link_biped.yaml")
//!     .out_dir(&out)
//!     .compile()
//!     .unwrap_or_else(|e| panic!("{e}"));
//! // then in the crate: include!(concat!(env!("OUT_DIR"), "/five_link_biped.rs"));
//! ```

// The recursive algorithms index several per-link arrays by link number, as RBDA writes them.
#![allow(clippy::needless_range_loop)]

pub mod algorithms;
pub mod derivative;
pub mod dual;
mod emit;
pub mod error;
pub mod expr;
pub mod floating_base;
mod format;
pub mod generate;
mod generate_derivatives;
pub mod identifier;
mod load;
mod locate;
pub mod model;
mod parse;
mod reroot;
pub mod runtime;
pub mod scalar;
mod schedule;
pub mod spatial;
mod spec;
mod split;
pub mod testing;
pub mod urdf;
pub mod urdf_export;

pub use error::{Error, ModelError};
pub use generate::{
    generate_module, generate_module_with, DerivativeAlgorithm, Options, Trigonometry, GENERATOR,
};
pub use model::Model;

use std::path::{Path, PathBuf};

/// A Rust module identifier from any name (`my-case` → `my_case`), for generated module names.
pub fn module_ident(name: &str) -> String {
    let mut m: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if m.is_empty() || m.starts_with(|c: char| c.is_ascii_digit()) {
        m.insert(0, '_');
    }
    m
}

/// Reads, checks and compiles one model file to module source.
pub fn compile_file(path: &Path, module: Option<&str>) -> Result<(Model, String), Error> {
    compile_file_with(path, module, Options::default())
}

/// [`compile_file`] with generator [`Options`]. A file named `*.urdf` is read as URDF
/// ([`urdf`]).
pub fn compile_file_with(
    path: &Path,
    module: Option<&str>,
    options: Options,
) -> Result<(Model, String), Error> {
    compile_file_urdf(path, module, options, &urdf::UrdfOptions::default())
}

/// [`compile_file_with`] with the options a URDF is read with ([`urdf::UrdfOptions`]; a YAML
/// file ignores them).
pub fn compile_file_urdf(
    path: &Path,
    module: Option<&str>,
    options: Options,
    urdf_options: &urdf::UrdfOptions,
) -> Result<(Model, String), Error> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        source: e,
    })?;
    let file = path.display().to_string();
    let mut model = if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
    {
        urdf::model(&text, &file, urdf_options)?
    } else {
        Model::from_yaml(&text, &file)?
    };
    if options.floating_base {
        model = model.with_floating_base()?;
    }
    let module = module
        .map(str::to_string)
        .unwrap_or_else(|| model.name.clone());
    let code = generate_module_with(&model, &module, &text, options)?;
    Ok((model, code))
}

/// Generated statements beyond which a build warns: rustc needs about 0.4 ms per statement at
/// `opt-level = 2` (0.6 ms at 3) once long functions are split, so this is about a minute.
const LARGE_MODULE: usize = 150_000;

/// One compiled model, as reported by [`Builder::compile`].
#[derive(Debug, Clone)]
pub struct Compiled {
    pub module: String,
    pub source: PathBuf,
    pub output: PathBuf,
    pub model: Model,
    /// Whether the module has the derivative functions.
    pub derivatives: bool,
}

/// The build.rs helper (prost-build style): compiles models into `OUT_DIR`, writes a file only
/// when its content changed and prints `cargo:rerun-if-changed` for every input.
#[derive(Default)]
pub struct Builder {
    models: Vec<(PathBuf, Option<String>)>,
    out_dir: Option<PathBuf>,
    cargo_directives: bool,
    floating_variants: bool,
    floating_only: bool,
    options: Options,
    urdf: urdf::UrdfOptions,
}

impl Builder {
    pub fn new() -> Self {
        Builder {
            cargo_directives: true,
            ..Default::default()
        }
    }

    /// Adds a model; its module is named after the model's `name`.
    pub fn model(mut self, path: impl AsRef<Path>) -> Self {
        self.models.push((path.as_ref().to_path_buf(), None));
        self
    }

    /// Adds a model under an explicit module name.
    pub fn model_as(mut self, path: impl AsRef<Path>, module: &str) -> Self {
        self.models
            .push((path.as_ref().to_path_buf(), Some(module.to_string())));
        self
    }

    /// Adds every `*.yaml` file of a directory (sorted by name).
    pub fn models_in(mut self, dir: impl AsRef<Path>) -> Result<Self, Error> {
        let dir = dir.as_ref();
        let io = |e| Error::Io {
            path: dir.display().to_string(),
            source: e,
        };
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(io)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "yaml" || x == "yml"))
            .collect();
        files.sort();
        if self.cargo_directives {
            println!("cargo:rerun-if-changed={}", dir.display());
        }
        self.models.extend(files.into_iter().map(|f| (f, None)));
        Ok(self)
    }

    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// How the `*.urdf` models are read: joints to weld, a floating base, contact links.
    pub fn urdf_options(mut self, o: urdf::UrdfOptions) -> Self {
        self.urdf = o;
        self
    }

    /// Split generated functions longer than `lets` statements into parts
    /// ([`Options::max_function_lets`]).
    pub fn max_function_lets(mut self, lets: usize) -> Self {
        self.options.max_function_lets = lets;
        self
    }

    /// How `aba_derivatives` is computed ([`DerivativeAlgorithm`], default `Auto`).
    pub fn derivative_algorithm(mut self, a: DerivativeAlgorithm) -> Self {
        self.options.derivative_algorithm = a;
        self
    }

    /// How the joints' sines and cosines are evaluated ([`Trigonometry`], default batched).
    pub fn trigonometry(mut self, t: Trigonometry) -> Self {
        self.options.trigonometry = t;
        self
    }

    /// Whether to generate the derivative functions (default on).
    pub fn derivatives(mut self, on: bool) -> Self {
        self.options.derivatives = on;
        self
    }

    /// Whether to compile, beside each model, its floating-base variant
    /// ([`Model::with_floating_base`]) as the module `<module>_floating` (default off).
    pub fn floating_variants(mut self, on: bool) -> Self {
        self.floating_variants = on;
        self
    }

    /// Compile only the floating-base variants (`<module>_floating`), not the models
    /// themselves: a second crate can then build them in parallel with the first.
    pub fn floating_only(mut self, on: bool) -> Self {
        self.floating_only = on;
        self
    }

    /// Whether to print `cargo:` directives (on by default; off outside build scripts).
    pub fn cargo_directives(mut self, on: bool) -> Self {
        self.cargo_directives = on;
        self
    }

    pub fn compile(self) -> Result<Vec<Compiled>, Error> {
        let out_dir = match self.out_dir {
            Some(d) => d,
            None => PathBuf::from(std::env::var_os("OUT_DIR").ok_or_else(|| Error::Io {
                path: "OUT_DIR".into(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "OUT_DIR is not set; call out_dir()",
                ),
            })?),
        };
        let mut done = Vec::new();
        for (path, module) in &self.models {
            if self.cargo_directives {
                println!("cargo:rerun-if-changed={}", path.display());
            }
            let variants: &[bool] = if self.floating_only {
                &[true]
            } else if self.floating_variants {
                &[false, true]
            } else {
                &[false]
            };
            for &floating_base in variants {
                let options = Options {
                    floating_base,
                    ..self.options
                };
                let (model, code) =
                    compile_file_urdf(path, module.as_deref(), options, &self.urdf)?;
                let mut module = module.clone().unwrap_or_else(|| model.name.clone());
                if floating_base && !module.ends_with("_floating") {
                    module.push_str("_floating");
                }
                if done.iter().any(|c: &Compiled| c.module == module) {
                    return Err(Error::Generate {
                        model: model.name.clone(),
                        message: format!(
                            "two models compile to the module `{module}` ({})",
                            path.display()
                        ),
                    });
                }
                let statements = generate::statement_count(&code);
                if self.cargo_directives && statements > LARGE_MODULE {
                    println!(
                        "cargo:warning={}: the generated module has {statements} statements and will take long to compile{}",
                        path.display(),
                        if options.derivatives { "; Builder::derivatives(false) leaves out the derivative functions" } else { "" }
                    );
                }
                let output = out_dir.join(format!("{module}.rs"));
                write_if_changed(&output, &code)?;
                done.push(Compiled {
                    module,
                    source: path.clone(),
                    output,
                    model,
                    derivatives: options.derivatives,
                });
            }
        }
        Ok(done)
    }
}

/// The source of a registry of compiled modules: each `include!`d and given
/// `dynamics_model::DynamicsModel` by `dyn_model!`, and all of them in `ALL` (include it in a
/// module of a crate that depends on `dynamics-model`).
pub fn registry_source(compiled: &[Compiled]) -> String {
    use std::fmt::Write as _;
    let mut registry = String::from("// @generated by build.rs: every compiled model.\n");
    for c in compiled {
        let kind = if c.model.contacts.is_empty() {
            "no_contacts"
        } else {
            "contacts"
        };
        let derivs = if c.derivatives {
            "derivatives"
        } else {
            "no_derivatives"
        };
        let swap = if c.model.leg_swap.is_some() {
            "leg_swap"
        } else {
            "no_leg_swap"
        };
        writeln!(registry, "include!({:?});", c.output.display().to_string()).unwrap();
        writeln!(
            registry,
            "dynamics_model::dyn_model!({}, {kind}, {derivs}, {swap}, {:?});",
            c.module,
            c.source.display().to_string()
        )
        .unwrap();
    }
    let list: Vec<String> = compiled
        .iter()
        .map(|c| format!("&{}::Handle", c.module))
        .collect();
    writeln!(
        registry,
        "/// Every model compiled into this crate.\npub static ALL: &[&dyn dynamics_model::DynamicsModel] = &[{}];",
        list.join(", ")
    )
    .unwrap();
    registry
}

/// Writes `content` unless the file already holds exactly that (keeps mtimes, avoids rebuilds).
pub fn write_if_changed(path: &Path, content: &str) -> Result<(), Error> {
    if std::fs::read_to_string(path).ok().as_deref() == Some(content) {
        return Ok(());
    }
    std::fs::write(path, content).map_err(|e| Error::Io {
        path: path.display().to_string(),
        source: e,
    })
}
