//! `biped`: the generated models (compiled from `models/*.yaml` by `build.rs`), a uniform
//! dynamic-size view of them ([`DynamicsModel`]), and the `biped` command line.

pub mod cli_values;
pub mod dynamics_cmd;
pub mod html;
pub mod output_dir;
pub mod plots;
pub mod robot_adapter;
pub mod walk_cmd;

pub use dynamics_model::{dyn_model, ContactDerivatives, DynamicsModel};

/// The generated modules, one per model, and [`models::ALL`].
pub mod models {
    include!(concat!(env!("OUT_DIR"), "/registry.rs"));
}

/// Finds a compiled model by module name, model name or source path.
pub fn find_model(key: &str) -> Option<&'static dyn DynamicsModel> {
    models::ALL
        .iter()
        .copied()
        .find(|m| m.module() == key || m.name() == key || m.source() == key)
}
