//! `biped-robots`: the generated dynamics of every `models/*.yaml`, each a module of
//! [`models`], all of them in [`models::ALL`] behind [`DynamicsModel`] (their floating-base
//! variants are `biped-robots-floating`). The root crate re-exports it as `biped::models`.

pub use dynamics_model::DynamicsModel;

/// The generated modules, one per model, and [`models::ALL`].
pub mod models {
    include!(concat!(env!("OUT_DIR"), "/registry.rs"));
}
