//! `biped`: the generated models (compiled from `models/*.yaml` by `build.rs`), a uniform
//! dynamic-size view of them ([`DynamicsModel`]), and the `biped` command line.

pub mod cli_values;
pub mod dynamics_cmd;
pub mod feedback_cmd;
pub mod gait_evaluation;
pub mod gait_files;
pub mod gait_pictures;
pub mod html;
pub mod output_dir;
pub mod plots;
pub mod robot_adapter;
pub mod walk_cmd;

pub use dynamics_model::{dyn_model, ContactDerivatives, DynamicsModel, LegSwap};

/// The generated models (crate `biped-robots`, rebuilt only when a model changes).
pub use biped_robots::models;
/// Their floating-base variants `<module>_floating` (crate `biped-robots-floating`, built in
/// parallel with `biped-robots`).
pub use biped_robots_floating::models as floating_models;

/// Every compiled model: the models, then their floating-base variants.
pub fn all_models() -> impl Iterator<Item = &'static dyn DynamicsModel> {
    models::ALL.iter().chain(floating_models::ALL).copied()
}

/// Finds a compiled model by module name, model name or source path.
pub fn find_model(key: &str) -> Option<&'static dyn DynamicsModel> {
    all_models().find(|m| m.module() == key || m.name() == key || m.source() == key)
}
