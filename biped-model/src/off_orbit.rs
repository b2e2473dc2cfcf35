//! Off-orbit optimal steps (paper §4): from a state beside the periodic orbit, the
//! minimum-energy half step that returns to it. A grid of them (`feedback/grid.rs`) tabulates
//! how the optimal control changes with the state the step starts from: a closed-loop law.
//!
//! The states live on the Poincaré section at lift-off — the end of double support, before the
//! legs are relabelled — where both feet are on the ground and at rest. Its coordinates are
//! z = (θ₁, θ̇₁, L): the reduced state of `reduced_dynamics.rs` and the distance between the
//! feet (the previous touch-down may land short or long). Every z is a consistent state.
//!
//! The step from z is the gait's half step (the same phases, contact conditions and mesh) with
//! its ends tied differently: x(0) is the relabelled state of z, and at the end the reduced
//! state and the control are the orbit's, so that the periodic gait continues with no jump.
//! At z = z* the periodic optimum is feasible for this problem and every feasible step is a
//! feasible periodic gait, so it is the step's optimum too.

use crate::double_support::DoubleSupport;
use crate::ends::{Ends, OffOrbitEnds};
use crate::error::Error;
use crate::gait::{normalized_meshes, solve_stage_for, Stage};
use crate::leg_swap::relabel_state;
use crate::options::{actuated_joints, GaitOptions, KneeConstraint};
use crate::reduced_dynamics::{independent_joints, reduce, ReducedDoubleSupport};
use crate::refinement::{verify_and_refine, Verdict};
use crate::robot::{Foot, Robot};
use crate::solve::GaitSolution;
use optimizer::collocation::Trajectory;

/// Coordinates of the Poincaré section at lift-off: z = (θ₁ (3), θ̇₁ (3), L).
pub struct Section<'r> {
    pub robot: &'r dyn Robot,
    pub actuated: Vec<usize>,
    pub friction: f64,
    pub human_knees: bool,
}

/// Names of the section's coordinates, for files and messages.
pub fn section_names(robot: &dyn Robot) -> Vec<String> {
    let names = robot.joint_names();
    let joints: Vec<&String> = independent_joints(robot)
        .iter()
        .map(|&j| &names[j])
        .collect();
    joints
        .iter()
        .map(|n| format!("q.{n}"))
        .chain(joints.iter().map(|n| format!("qd.{n}")))
        .chain(["step_length".to_string()])
        .collect()
}

/// dim z = 2 |θ₁| + 1 (7 for the five-link biped).
pub fn section_dim(robot: &dyn Robot) -> usize {
    2 * independent_joints(robot).len() + 1
}

impl<'r> Section<'r> {
    pub fn new(robot: &'r dyn Robot, o: &GaitOptions) -> Self {
        Self {
            robot,
            actuated: actuated_joints(robot, o),
            friction: o.friction,
            human_knees: o.knees == KneeConstraint::Human,
        }
    }

    /// z of a full double-support state (front foot on the ground at (L, 0)).
    pub fn coordinates(&self, x: &[f64]) -> Vec<f64> {
        let nq = self.robot.nq();
        let mut z = reduce(&independent_joints(self.robot), x);
        z.push(self.robot.foot_position(&x[..nq], Foot::Swing)[0]);
        z
    }

    /// The full double-support state of z.
    pub fn state(&self, z: &[f64]) -> Result<Vec<f64>, Error> {
        let ds = DoubleSupport::new(self.robot, self.actuated.clone(), self.friction);
        let n = z.len() - 1;
        let rds = ReducedDoubleSupport::new(ds, z[n]).human_knees(self.human_knees);
        Ok(rds
            .complete(&z[..n])
            .map_err(|e| Error::Solve(e.to_string()))?
            .x)
    }

    /// The single-support state that starts the next half step from z (legs relabelled).
    pub fn step_start(&self, z: &[f64]) -> Result<Vec<f64>, Error> {
        Ok(relabel_state(&self.robot.leg_swap(), &self.state(z)?))
    }
}

/// The periodic orbit a feedback law is built about.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Orbit {
    pub trajectory: Trajectory,
    pub cost: f64,
    pub actuated: Vec<usize>,
    /// z* (the section's coordinates of the end of double support).
    pub section: Vec<f64>,
}

impl Orbit {
    pub fn new(robot: &dyn Robot, o: &GaitOptions, sol: &GaitSolution) -> Result<Self, Error> {
        if sol.trajectory.phases.len() != 2 || !o.reduced_double_support {
            return Err(Error::Options(
                "a feedback law needs a gait with a double support of its own in reduced \
                 coordinates (double_support > 0)"
                    .into(),
            ));
        }
        let ds = &sol.trajectory.phases[1];
        Ok(Self {
            trajectory: sol.trajectory.clone(),
            cost: sol.cost,
            actuated: sol.actuated.clone(),
            section: Section::new(robot, o).coordinates(ds.states.last().unwrap()),
        })
    }

    /// z − z*.
    pub fn offset(&self, z: &[f64]) -> Vec<f64> {
        z.iter().zip(&self.section).map(|(a, b)| a - b).collect()
    }

    /// max |z − z*|.
    pub fn deviation(&self, z: &[f64]) -> f64 {
        self.offset(z).iter().fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// The outcome of one off-orbit step.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct OffOrbitStep {
    pub z: Vec<f64>,
    /// "verified", or what went wrong (solver status, failed checks).
    pub status: String,
    pub verified: bool,
    /// ∫‖u‖² dt of the solved step (none when no solve converged).
    pub cost: Option<f64>,
    pub iterations: usize,
    pub seconds: f64,
    pub trajectory: Option<Trajectory>,
}

/// Solves the step from z, warm-started from the orbit on its mesh, refined until verified.
pub fn solve_off_orbit(
    robot: &dyn Robot,
    o: &GaitOptions,
    orbit: &Orbit,
    z: &[f64],
) -> OffOrbitStep {
    let started = std::time::Instant::now();
    let failed = |status: String, iterations: usize| OffOrbitStep {
        z: z.to_vec(),
        status,
        verified: false,
        cost: None,
        iterations,
        seconds: started.elapsed().as_secs_f64(),
        trajectory: None,
    };
    let start = match Section::new(robot, o).step_start(z) {
        Ok(x) => x,
        Err(e) => return failed(format!("no consistent start: {e}"), 0),
    };
    let ends = OffOrbitEnds {
        start,
        end: orbit.section[..orbit.section.len() - 1].to_vec(),
    };
    let mut quiet = o.clone();
    quiet.solver.print_level = 0;
    let mut iterations = 0;
    let mut run = |name: String, meshes: Vec<Vec<f64>>, from: &Trajectory| {
        let stage = Stage::warm(name, meshes, from);
        let out = solve_stage_for(robot, &quiet, stage, Ends::OffOrbit(&ends), &|_| true)?;
        iterations += out.result.iterations;
        Ok::<_, Error>(out)
    };
    let meshes = normalized_meshes(&orbit.trajectory);
    let first = match run("off-orbit step".into(), meshes, &orbit.trajectory) {
        Ok(out) if out.result.status.is_success() => out,
        Ok(out) => {
            return failed(
                format!("solver: {}", out.result.status),
                out.result.iterations,
            )
        }
        Err(e) => return failed(e.to_string(), 0),
    };
    let refined = verify_and_refine(
        robot,
        &quiet,
        Ends::OffOrbit(&ends),
        &orbit.actuated,
        first,
        &mut run,
    );
    match refined {
        Ok((out, v, verdict)) => OffOrbitStep {
            z: z.to_vec(),
            status: if verdict == Verdict::Verified {
                "verified".into()
            } else {
                format!("fails verification: {}", v.summary())
            },
            verified: verdict == Verdict::Verified,
            cost: Some(out.result.objective),
            iterations,
            seconds: started.elapsed().as_secs_f64(),
            trajectory: Some(out.trajectory),
        },
        Err(e) => failed(e.to_string(), iterations),
    }
}
