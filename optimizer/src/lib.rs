//! Model-agnostic nonlinear programming: a sparse SQP solver (and direct collocation on top).
//!
//! - [`nlp`]: the problem interface (bounds, sparse Jacobian, optional exact Hessian).
//! - [`interior_point`]: the primal–dual barrier method (IPOPT's algorithm), one KKT
//!   factorisation per iteration.
//! - [`solver`]: what both algorithms share (options, statuses, set-up, KKT tests, the log);
//!   `driver.rs` removes fixed variables and runs the chosen one.
//! - [`sqp`]: the SQP — filter or ℓ1 merit line search, second-order correction.
//! - [`qp_interior_point`]: the elastic QP subproblem, Mehrotra predictor–corrector.
//! - [`kkt`] / [`ldlt`]: the sparse KKT system and faer's LDLᵀ with inertia.
//! - `restoration`: the feasibility phase entered when the linearisation is inconsistent.
//! - [`bfgs`]: damped (block) BFGS when no exact Hessian is given.
//! - [`scaling`]: gradient-based scaling and timed, checked evaluations.
//! - [`derivative_check`]: finite-difference test of user derivatives.
// Index loops over several parallel arrays read better than zipped iterators in numeric code.
#![allow(clippy::needless_range_loop)]
pub mod bfgs;
pub mod collocation;
pub mod derivative_check;
pub mod dormand_prince;
mod driver;
pub mod filter;
mod fixed_variables;
pub mod interior_point;
pub mod kkt;
pub mod ldlt;
pub mod nlp;
mod problem_check;
pub mod qp_interior_point;
mod restoration;
pub mod scaling;
pub mod solver;
pub mod sqp;

pub use driver::{solve, solve_with_observer};
pub use nlp::{EvalError, EvalResult, Nlp};
pub use solver::{
    Algorithm, IterationInfo, LineSearch, SolveResult, SolverOptions, Status, Timings,
};
