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
pub use biped_robots::{find_model, models};
