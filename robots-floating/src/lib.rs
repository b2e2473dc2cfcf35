//! `biped-robots-floating`: the floating-base variant of every `models/*.yaml`, each a module
//! `<module>_floating` of [`models`], all of them in [`models::ALL`]. The root crate
//! re-exports it as `biped::floating_models`.

/// The generated modules, one per model, and [`models::ALL`].
pub mod models {
    include!(concat!(env!("OUT_DIR"), "/registry.rs"));
}
