//! `biped-robots`: the generated dynamics of every `models/*.yaml` (and its floating-base
//! variant), each a module of [`models`], all of them in [`models::ALL`] behind
//! [`DynamicsModel`]. The root crate re-exports it as `biped::models`.

pub use dynamics_model::DynamicsModel;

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
