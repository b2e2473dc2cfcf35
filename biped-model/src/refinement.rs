//! Verification decides (DESIGN §1, fact 3): a converged gait is verified (`verification.rs`);
//! while a check fails, the mesh is refined where the error or the violation is (segments
//! split by the error's size, or in two) and the problem solved again warm-started, up to
//! `GaitOptions::refinements` rounds. The gait's solve (`solve.rs`) and the off-orbit steps
//! (`off_orbit.rs`) both end here.

use crate::ends::Ends;
use crate::error::Error;
use crate::gait::StageOutcome;
use crate::options::GaitOptions;
use crate::robot::Robot;
use crate::verification::{verify_for, Verification};
use optimizer::collocation::mesh_refinement::{parts_for_error, split};
use optimizer::collocation::{Scheme, Trajectory};

/// Intervals of the verification's fine grid, per phase.
pub const FINE_GRID: usize = 2000;

/// Most segments a phase may reach by refinement.
pub const MAX_SEGMENTS: usize = 320;

/// How a gait solve ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Verdict {
    /// Optimal on its grid and passes every check.
    Verified,
    /// Optimal on its grid, but a check still fails after the refinements.
    FailsVerification,
    /// A refinement's solve did not converge; the last converged gait is kept (and fails
    /// verification).
    RefinementFailed,
}

/// The meshes of the next round: each segment split by its one-segment error, and in two
/// where a check fails.
fn refined_meshes(traj: &Trajectory, v: &Verification, tol: f64) -> Vec<Vec<f64>> {
    traj.phases
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let order = Scheme::HermiteSimpson.order();
            let mut parts: Vec<usize> = v.segment_errors[k]
                .iter()
                .map(|&e| parts_for_error(e, tol, order))
                .collect();
            let mesh: Vec<f64> = p.mesh.iter().map(|t| t / p.duration).collect();
            for f in &v.failures {
                for &(phase, t) in &f.at {
                    if phase == k {
                        let s = (t / p.duration).clamp(0.0, 1.0);
                        let seg = mesh.partition_point(|&m| m <= s).clamp(1, mesh.len() - 1) - 1;
                        parts[seg] = parts[seg].max(2);
                    }
                }
            }
            split(&mesh, &parts)
        })
        .collect()
}

/// A stage's solve on the given meshes, warm-started from a trajectory.
pub(crate) type StageRun<'a> =
    dyn FnMut(String, Vec<Vec<f64>>, &Trajectory) -> Result<StageOutcome, Error> + 'a;

/// Verification decides: the mesh is refined where a check fails, up to the options' rounds.
pub(crate) fn verify_and_refine(
    robot: &dyn Robot,
    o: &GaitOptions,
    ends: Ends,
    actuated: &[usize],
    mut current: StageOutcome,
    run: &mut StageRun,
) -> Result<(StageOutcome, Verification, Verdict), Error> {
    let mut verification = verify_for(robot, o, &current.trajectory, actuated, FINE_GRID, ends)?;
    let mut verdict = Verdict::Verified;
    let mut round = 0;
    while !verification.passed {
        let meshes = refined_meshes(
            &current.trajectory,
            &verification,
            o.tolerances.segment_error,
        );
        if round == o.refinements || meshes.iter().any(|m| m.len() - 1 > MAX_SEGMENTS) {
            verdict = Verdict::FailsVerification;
            break;
        }
        round += 1;
        let segments: Vec<usize> = meshes.iter().map(|m| m.len() - 1).collect();
        let out = run(
            format!(
                "verification round {round}: {segments:?} segments ({})",
                verification
                    .failures
                    .iter()
                    .map(|f| f.check.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            meshes,
            &current.trajectory,
        )?;
        if !out.result.status.is_success() {
            verdict = Verdict::RefinementFailed;
            break;
        }
        current = out;
        verification = verify_for(robot, o, &current.trajectory, actuated, FINE_GRID, ends)?;
    }
    Ok((current, verification, verdict))
}
