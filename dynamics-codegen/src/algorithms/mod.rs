//! The recursive algorithms, generic over [`crate::scalar::Scalar`]: run with `f64` they are the
//! numeric runtime ([`crate::runtime`]); run with [`crate::expr::Expr`] they record the DAG the
//! emitter writes out. Links are visited in topological order (parent index < child index):
//! `for i in 0..n` is a forward pass, `for i in (0..n).rev()` a backward pass.

pub mod aba;
pub mod aba_derivatives;
pub mod contact;
pub mod crba;
pub mod energy;
pub mod impulse;
pub mod kinematics;
pub mod ldlt;
pub mod rnea;
pub mod rnea_derivatives;
