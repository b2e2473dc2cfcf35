//! The hybrid walking model of the paper, written against the [`Robot`] trait that generated
//! models implement (so another YAML biped plugs in without code changes):
//!
//! - [`options`]: the problem as a user states it, and the tolerances of a verified gait.
//! - [`single_support`]: phase 1, the stance foot as the pinned base, forward dynamics (ABA),
//!   the stance reaction in the friction cone.
//! - [`collision`]: the Collision Algorithm (paper eq. 6) at touch-down, both feet's impulses.
//! - [`liftoff`]: the rear foot's upward release at the end of double support.
//! - [`double_support`]: phase 2 with both feet on the ground, as the full index-1 DAE (the
//!   contact algorithm's q̈) with ground-reaction constraints.
//! - [`reduced_dynamics`]: phase 2 by the Reduced Dynamics Algorithm (paper §3).
//! - [`leg_swap`]: the relabelling of state and control when the legs exchange roles.
//! - [`gait`]: the periodic minimum-energy gait as a collocation problem (one stage).
//! - [`verification`]: checks of a gait by an independent integrator and on a fine grid.
//! - [`solve`]: starts, mesh refinement until the verification passes, the verdict.
// Index loops over several parallel arrays read better than zipped iterators in numeric code.
#![allow(clippy::needless_range_loop)]
pub mod collision;
pub mod double_support;
pub mod ends;
pub mod error;
pub mod gait;
pub mod leg_swap;
pub mod liftoff;
pub mod naive;
pub mod off_orbit;
pub mod options;
pub mod reduced_dynamics;
pub mod refinement;
pub mod robot;
pub mod single_support;
pub mod solve;
pub mod verification;

pub use error::Error;
pub use options::{GaitOptions, KneeConstraint, Tolerances};
pub use refinement::Verdict;
pub use robot::{Foot, Robot, WithDerivatives};
pub use solve::{solve_gait, GaitSolution};
pub mod feedback;
