//! How a half step's ends are tied: periodic through the leg swap (the gait), or to a given
//! start and to the orbit's state at the end (an off-orbit step, `off_orbit.rs`). The gait's
//! assembly (`gait.rs`), its verification and the off-orbit steps all read it; it reads none
//! of them.

use optimizer::collocation::ocp::{Boundary, EndpointPart, Endpoints};
use optimizer::EvalResult;

/// How the half step's ends are tied.
#[derive(Clone, Copy)]
pub enum Ends<'a> {
    /// The gait: the relabelled end equals the start (states, and controls when the options
    /// ask).
    Periodic,
    /// One step from a given start that ends on the periodic orbit (`off_orbit.rs`).
    OffOrbit(&'a OffOrbitEnds),
}

/// The ends of an off-orbit step: its full start state (single support, after the relabel),
/// and the orbit's reduced state ξ at the end of double support.
#[derive(Debug, Clone)]
pub struct OffOrbitEnds {
    pub start: Vec<f64>,
    pub end: Vec<f64>,
}

/// Rows x(0) − x₀ (2 nq) and ξ(T) − ξ* (2 nq − 4), all = 0. The controls at both ends are free: the
/// law re-plans at every lift-off and the torques may jump there. (Fixing u(T) as well would
/// over-determine the end: the rear foot's normal force vanishes at lift-off, a path row
/// that is active at the orbit's end state and control.)
pub(crate) struct OffOrbitBoundary<'a> {
    ends: &'a OffOrbitEnds,
    nq: usize,
    last: usize,
}

impl<'a> OffOrbitBoundary<'a> {
    pub(crate) fn new(ends: &'a OffOrbitEnds, nq: usize, last: usize) -> Result<Self, String> {
        // ξ = (θ₁, θ̇₁): all joints but the rear ankle and knee
        if ends.start.len() != 2 * nq || ends.end.len() + 4 != 2 * nq {
            return Err(format!(
                "off-orbit ends have {} and {} entries (expected {} and {})",
                ends.start.len(),
                ends.end.len(),
                2 * nq,
                2 * nq - 4
            ));
        }
        Ok(Self { ends, nq, last })
    }

    fn parts(&self) -> [(usize, EndpointPart, &[f64]); 2] {
        [
            (0, EndpointPart::InitialState, &self.ends.start[..]),
            (self.last, EndpointPart::FinalState, &self.ends.end[..]),
        ]
    }
}

impl Boundary for OffOrbitBoundary<'_> {
    fn num_constraints(&self) -> usize {
        2 * self.nq + self.ends.end.len()
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(0.0);
        upper.fill(0.0);
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        let mut row = 0;
        for (phase, part, target) in self.parts() {
            let v = match part {
                EndpointPart::InitialState => e.initial_state(phase),
                _ => e.final_state(phase),
            };
            for (a, b) in v.iter().zip(target) {
                out[row] = a - b;
                row += 1;
            }
        }
        Ok(())
    }
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        let len = e.as_slice().len();
        jac.fill(0.0);
        let mut row = 0;
        for (phase, part, target) in self.parts() {
            for k in 0..target.len() {
                jac[row * len + e.index(phase, part, k)] = 1.0;
                row += 1;
            }
        }
        Ok(())
    }
}
