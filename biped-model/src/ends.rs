//! How a half step's ends are tied, and the boundary rows that tie them: periodic through the
//! leg swap (the gait, [`Periodicity`]), or to a given start and to the orbit's state at the
//! end (an off-orbit step, `off_orbit.rs`, [`OffOrbitBoundary`]). The gait's assembly
//! (`gait.rs`), its verification and the off-orbit steps all read it; it reads none of them.

use crate::error::Error;
use crate::leg_swap::apply;
use crate::reduced_dynamics::ReducedDoubleSupport;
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
    pub(crate) fn new(ends: &'a OffOrbitEnds, nq: usize, last: usize) -> Result<Self, Error> {
        // ξ = (θ₁, θ̇₁): all joints but the rear ankle and knee
        if ends.start.len() != 2 * nq || ends.end.len() + 4 != 2 * nq {
            return Err(Error::Solve(format!(
                "off-orbit ends have {} and {} entries (expected {} and {})",
                ends.start.len(),
                ends.end.len(),
                2 * nq,
                2 * nq - 4
            )));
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

/// Rows: A q(T) − q(0) = 0 and A q̇(T) − q̇(0) = 0 (with `states`) and, optionally,
/// S u(T) − u(0) = 0 with S the actuated block of A⁻ᵀ.
pub struct Periodicity<'a> {
    pub swap: Vec<f64>,
    pub control_swap: Vec<f64>,
    pub nq: usize,
    pub nu: usize,
    /// The state rows (off when an impact map ties the end to the start instead).
    pub states: bool,
    pub controls: bool,
    pub first: usize,
    pub last: usize,
    /// The last phase's state is reduced: its full state comes from this completion.
    pub completion: Option<&'a ReducedDoubleSupport<'a>>,
}

impl Periodicity<'_> {
    fn state_rows(&self) -> usize {
        if self.states {
            2 * self.nq
        } else {
            0
        }
    }
}

impl Boundary for Periodicity<'_> {
    fn num_constraints(&self) -> usize {
        self.state_rows() + if self.controls { self.nu } else { 0 }
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = 0.0);
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        let nq = self.nq;
        if self.states {
            let (xe, x0) = (e.final_state(self.last), e.initial_state(self.first));
            let xe = match self.completion {
                Some(c) => c.complete(xe)?.x,
                None => xe.to_vec(),
            };
            let q = apply(&self.swap, &xe[..nq]);
            let qd = apply(&self.swap, &xe[nq..]);
            for i in 0..nq {
                out[i] = q[i] - x0[i];
                out[nq + i] = qd[i] - x0[nq + i];
            }
        }
        if self.controls {
            let ue = apply(&self.control_swap, e.final_control(self.last));
            let u0 = e.initial_control(self.first);
            let r = self.state_rows();
            for k in 0..self.nu {
                out[r + k] = ue[k] - u0[k];
            }
        }
        Ok(())
    }
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        let (nq, nu) = (self.nq, self.nu);
        let len = e.as_slice().len();
        jac.iter_mut().for_each(|v| *v = 0.0);
        if self.states {
            let completion = match self.completion {
                Some(c) => Some(c.complete(e.final_state(self.last))?.jacobian),
                None => None,
            };
            for i in 0..2 * nq {
                jac[i * len + e.index(self.first, EndpointPart::InitialState, i)] = -1.0;
                let (block, r) = (i / nq, i % nq);
                // Row i of diag(A, A), times ∂x/∂ξ for a reduced last phase.
                let a = |m: usize| {
                    if m / nq == block {
                        self.swap[r * nq + m % nq]
                    } else {
                        0.0
                    }
                };
                match &completion {
                    None => {
                        for j in 0..nq {
                            jac[i * len
                                + e.index(self.last, EndpointPart::FinalState, block * nq + j)] =
                                a(block * nq + j);
                        }
                    }
                    Some(c) => {
                        let w = c.len() / (2 * nq);
                        for k in 0..w {
                            jac[i * len + e.index(self.last, EndpointPart::FinalState, k)] =
                                (0..2 * nq).map(|m| a(m) * c[m * w + k]).sum();
                        }
                    }
                }
            }
        }
        if self.controls {
            for k in 0..nu {
                let row = self.state_rows() + k;
                jac[row * len + e.index(self.first, EndpointPart::InitialControl, k)] = -1.0;
                for j in 0..nu {
                    jac[row * len + e.index(self.last, EndpointPart::FinalControl, j)] =
                        self.control_swap[k * nu + j];
                }
            }
        }
        Ok(())
    }
}
