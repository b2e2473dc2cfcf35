//! Checks of a collocated trajectory against an independent adaptive integrator
//! ([`crate::dormand_prince`]): each segment re-integrated from its collocated start under the
//! interpolated controls (its end must match the next node: the one-segment error), and the
//! whole phase integrated open-loop (its drift measures the trajectory's stability, not error).

use super::interpolation::PhaseTrajectory;
use super::phase::Phase;
use crate::dormand_prince::integrate;
use crate::nlp::EvalError;

#[derive(Debug, Clone)]
pub struct SegmentCheck {
    /// Per segment, max |x_integrated(t_{k+1}) − x_{k+1}| relative to (1 + max |xᵢ|).
    pub errors: Vec<f64>,
    pub max_error: f64,
    /// Integrator steps over all segments.
    pub steps: usize,
}

fn stride(t: &PhaseTrajectory) -> usize {
    (t.times.len() - 1) / (t.mesh.len() - 1)
}

fn scales(t: &PhaseTrajectory) -> Vec<f64> {
    let nx = t.states[0].len();
    let mut s = vec![1.0f64; nx];
    for x in &t.states {
        for i in 0..nx {
            s[i] = s[i].max(1.0 + x[i].abs());
        }
    }
    s
}

/// Re-integrates every segment of `traj` (tolerance `tol`, e.g. 1e-10).
pub fn check_segments(
    phase: &dyn Phase,
    traj: &PhaseTrajectory,
    tol: f64,
) -> Result<SegmentCheck, EvalError> {
    let st = stride(traj);
    let scale = scales(traj);
    let mut errors = Vec::new();
    let mut steps = 0;
    for k in 0..traj.mesh.len() - 1 {
        let (t0, t1) = (traj.mesh[k], traj.mesh[k + 1]);
        let mut rhs =
            |t: f64, x: &[f64], xd: &mut [f64]| phase.dynamics(t, x, &traj.control(t), xd);
        let (x1, stats) = integrate(&mut rhs, t0, t1, &traj.states[k * st], tol)?;
        steps += stats.steps;
        let target = &traj.states[(k + 1) * st];
        errors.push((0..x1.len()).fold(0.0f64, |m, i| m.max((x1[i] - target[i]).abs() / scale[i])));
    }
    let max_error = errors.iter().fold(0.0f64, |m, e| m.max(*e));
    Ok(SegmentCheck {
        errors,
        max_error,
        steps,
    })
}

/// Open-loop re-simulation of the whole phase from its first state: the final-state deviation
/// (relative, as above). Unstable trajectories drift however exact the collocation.
pub fn open_loop_drift(
    phase: &dyn Phase,
    traj: &PhaseTrajectory,
    tol: f64,
) -> Result<f64, EvalError> {
    let scale = scales(traj);
    let mut rhs = |t: f64, x: &[f64], xd: &mut [f64]| phase.dynamics(t, x, &traj.control(t), xd);
    let (x1, _) = integrate(&mut rhs, 0.0, traj.duration, &traj.states[0], tol)?;
    let target = traj.states.last().unwrap();
    Ok((0..x1.len()).fold(0.0f64, |m, i| m.max((x1[i] - target[i]).abs() / scale[i])))
}
