//! Multi-phase direct collocation (DIRCOL's method): each phase has its own dynamics
//! ẋ = f(x, u, t), path constraints and mesh; phases are tied together by boundary and linkage
//! constraints on their endpoints; the whole problem becomes one sparse NLP for the SQP.
//!
//! - [`phase`]: one phase's physics at a point (the `Phase` trait) and the schemes.
//! - [`ocp`]: the problem description (phases, boundary functions, costs, guesses).
//! - [`hermite_simpson`], [`trapezoidal`]: the schemes, as tables of defect coefficients.
//! - [`transcription`]: the NLP (variables, sparse Jacobian and Hessian patterns declared once).
//! - [`interpolation`]: the solution at any time (cubic states, linear controls), segment errors.
//! - [`mesh_refinement`]: split segments whose error exceeds a tolerance, re-solve warm-started.
//! - [`verification`]: every segment re-integrated by an adaptive Dormand–Prince integrator.

pub mod hermite_simpson;
pub mod interpolation;
pub mod mesh_refinement;
pub mod ocp;
pub mod phase;
pub mod transcription;
pub mod trapezoidal;
pub mod verification;

pub use interpolation::{PhaseTrajectory, Trajectory};
pub use mesh_refinement::{refine_and_solve, RefinementOptions, RefinementReport};
pub use ocp::{Boundary, Duration, Guess, Ocp, PhaseSpec};
pub use phase::{Phase, PointEval, Scheme};
pub use transcription::Transcription;

/// A scheme's defects written as linear combinations over the points of one segment:
/// defect = Σ a_p x_p + h Σ b_p f(x_p, u_p), with the segment's points numbered 0 (left node)
/// … `stride` (right node = next segment's left node).
#[derive(Debug, Clone)]
pub struct SchemeTable {
    /// Points per segment excluding the right node (1: nodes only; 2: nodes and midpoints).
    pub stride: usize,
    /// Local times τ ∈ [0, 1) of points 0..stride within the segment.
    pub local_times: Vec<f64>,
    pub defects: Vec<Defect>,
    /// Quadrature of ∫L dt over a segment: (point, weight) with Σ weights = 1 (times h).
    pub quadrature: Vec<(usize, f64)>,
}

#[derive(Debug, Clone)]
pub struct Defect {
    pub states: Vec<(usize, f64)>,
    pub rates: Vec<(usize, f64)>,
}

impl Scheme {
    pub fn table(self) -> SchemeTable {
        match self {
            Scheme::HermiteSimpson => hermite_simpson::table(),
            Scheme::Trapezoidal => trapezoidal::table(),
        }
    }
    /// Order of accuracy (local error ∝ h^(order+1)).
    pub fn order(self) -> f64 {
        match self {
            Scheme::HermiteSimpson => 4.0,
            Scheme::Trapezoidal => 2.0,
        }
    }
}
