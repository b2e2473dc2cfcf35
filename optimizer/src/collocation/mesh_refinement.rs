//! Mesh refinement: solve, estimate each segment's error ([`PhaseTrajectory::segment_errors`]),
//! split every segment above the tolerance (into up to four, by the scheme's order), and
//! re-solve warm-started from the interpolated previous solution, until all segments pass.

use super::interpolation::{PhaseTrajectory, Trajectory};
use super::ocp::{Guess, Ocp};
use super::transcription::Transcription;
use crate::driver::solve;
use crate::solver::{SolveResult, SolverOptions, Status};

#[derive(Debug, Clone)]
pub struct RefinementOptions {
    pub tolerance: f64,
    pub max_rounds: usize,
    /// Most segments a phase may have.
    pub max_segments: usize,
    pub sqp: SolverOptions,
}

impl Default for RefinementOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            max_rounds: 6,
            max_segments: 2000,
            sqp: SolverOptions::default(),
        }
    }
}

#[derive(Debug, Clone)]
pub struct RefinementRound {
    pub segments: Vec<usize>,
    pub iterations: usize,
    pub objective: f64,
    pub max_error: f64,
    pub status: Status,
    pub seconds: f64,
}

#[derive(Debug, Clone)]
pub struct RefinementReport {
    pub rounds: Vec<RefinementRound>,
    pub result: SolveResult,
    pub trajectory: Trajectory,
    /// Per phase, the error estimate of every segment of the final mesh.
    pub errors: Vec<Vec<f64>>,
    pub converged: bool,
}

/// Solves `ocp` and refines its meshes in place until every segment error ≤ tolerance.
pub fn refine_and_solve(
    ocp: &mut Ocp,
    opts: &RefinementOptions,
) -> Result<RefinementReport, crate::EvalError> {
    let mut rounds = Vec::new();
    loop {
        let tr = Transcription::new(ocp)?;
        let result = solve(&tr, &opts.sqp);
        let trajectory = tr.trajectory(&result.x)?;
        let mut errors = Vec::new();
        for (spec, traj) in ocp.phases.iter().zip(&trajectory.phases) {
            errors.push(traj.segment_errors(spec.phase)?);
        }
        let max_error = errors.iter().flatten().fold(0.0f64, |m, e| m.max(*e));
        rounds.push(RefinementRound {
            segments: ocp.phases.iter().map(|p| p.mesh.len() - 1).collect(),
            iterations: result.iterations,
            objective: result.objective,
            max_error,
            status: result.status,
            seconds: result.timings.total.as_secs_f64(),
        });
        let converged = result.status.is_success() && max_error <= opts.tolerance;
        let too_big = ocp.phases.iter().any(|p| p.mesh.len() > opts.max_segments);
        if converged || !result.status.is_success() || rounds.len() >= opts.max_rounds || too_big {
            return Ok(RefinementReport {
                rounds,
                result,
                trajectory,
                errors,
                converged,
            });
        }
        drop(tr);
        for ((spec, traj), errs) in ocp.phases.iter_mut().zip(trajectory.phases).zip(&errors) {
            let order = spec.scheme.order();
            let parts: Vec<usize> = errs
                .iter()
                .map(|&e| parts_for_error(e, opts.tolerance, order))
                .collect();
            spec.mesh = split(&spec.mesh, &parts);
            if spec.duration.is_free() {
                if let super::Duration::Free { lower, upper, .. } = spec.duration {
                    spec.duration = super::Duration::Free {
                        lower,
                        upper,
                        guess: traj.duration.clamp(lower, upper),
                    };
                }
            }
            spec.guess = Guess::Trajectory(traj);
        }
    }
}

/// Into how many equal parts a segment with error `error` is cut so that each meets `tol` at
/// the scheme's `order` (local error ∝ h^(order+1)): 1 if it already does, else 2 to 4.
pub fn parts_for_error(error: f64, tol: f64, order: f64) -> usize {
    if error > tol {
        ((error / tol).powf(1.0 / (order + 1.0)).ceil() as usize).clamp(2, 4)
    } else {
        1
    }
}

/// The mesh with segment k cut into `parts[k]` equal parts.
pub fn split(mesh: &[f64], parts: &[usize]) -> Vec<f64> {
    let mut out = vec![mesh[0]];
    for k in 0..mesh.len() - 1 {
        let n = parts[k].max(1);
        for j in 1..=n {
            out.push(mesh[k] + (mesh[k + 1] - mesh[k]) * j as f64 / n as f64);
        }
    }
    *out.last_mut().unwrap() = 1.0;
    out
}

impl PhaseTrajectory {
    /// The states and controls at normalised time τ (for warm starts onto other meshes).
    pub fn at_normalised(&self, tau: f64) -> (Vec<f64>, Vec<f64>) {
        let t = tau * self.duration;
        (self.state(t), self.control(t))
    }
}
