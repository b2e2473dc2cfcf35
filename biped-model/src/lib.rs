//! The hybrid walking model of the paper, written against the [`Robot`] trait that generated
//! models implement (so another YAML biped plugs in without code changes):
//!
//! - [`single_support`]: phase 1, the stance foot as the pinned base, forward dynamics (ABA).
//! - [`collision`]: the Collision Algorithm (paper eq. 6) at touch-down.
//! - [`double_support`]: phase 2 with both feet on the ground, as the full index-1 DAE (the
//!   contact algorithm's q̈) with ground-reaction constraints.
//! - [`reduced_dynamics`]: phase 2 by the Reduced Dynamics Algorithm (paper §3).
//! - [`leg_swap`]: the relabelling of state and control when the legs exchange roles.
//! - [`gait`]: the periodic minimum-energy gait as a two-phase collocation problem.
//! - [`verification`]: checks of an optimum by an independent integrator and on a fine grid.
// Index loops over several parallel arrays read better than zipped iterators in numeric code.
#![allow(clippy::needless_range_loop)]
pub mod collision;
pub mod double_support;
pub mod gait;
pub mod leg_swap;
pub mod naive;
pub mod reduced_dynamics;
pub mod robot;
pub mod single_support;
pub mod verification;

pub use gait::{GaitOptions, GaitSolution, KneeConstraint};
pub use robot::{Foot, Robot, WithDerivatives};
