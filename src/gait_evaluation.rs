//! The solved gait evaluated for the report: samples on a fine grid with both feet's ground
//! forces, mechanical power and peak torques (the summary), and the paper's comparison with
//! the naive gait.

use crate::robot_adapter::GeneratedBiped;
use biped_model::double_support::DoubleSupport;
use biped_model::naive::naive_gait;
use biped_model::options::{actuated_joints, GaitOptions};
use biped_model::single_support::SingleSupport;
use biped_model::solve::GaitSolution;
use biped_model::Robot;
use serde::Serialize;

#[derive(Serialize)]
pub(crate) struct Summary {
    /// "optimal and verified", or what fails.
    pub(crate) status: String,
    pub(crate) verified: bool,
    /// The final solve's NLP status.
    pub(crate) solver_status: String,
    /// The NLP algorithm that produced the gait.
    pub(crate) solver: String,
    pub(crate) cost: f64,
    pub(crate) cost_per_metre: f64,
    pub(crate) mean_mechanical_power: f64,
    pub(crate) peak_torques: Vec<(String, f64)>,
    /// Iterations and time of the final solve (on the requested grid).
    pub(crate) iterations: usize,
    pub(crate) solve_seconds: f64,
    /// Wall time of the whole solve: every start (in parallel) and every refinement.
    pub(crate) total_solve_seconds: f64,
    /// Iterations of all solves together.
    pub(crate) total_iterations: usize,
    pub(crate) constraint_violation: f64,
}

/// The paper's comparison: the naive trajectory's cost against the optimum's.
#[derive(Serialize)]
pub(crate) struct NaiveComparison {
    /// ∫‖u‖² dt over the robot's actuated joints.
    pub(crate) cost: f64,
    /// ∫ τ² dt the naive motion needs at joints without a motor (it is not realisable without
    /// them; counted here so the comparison is not flattered).
    pub(crate) unactuated_cost: f64,
    /// (cost + unactuated_cost) / optimal cost.
    pub(crate) ratio: Option<f64>,
}

#[derive(Serialize)]
pub(crate) struct Sample {
    pub(crate) t: f64,
    pub(crate) phase: &'static str,
    pub(crate) q: Vec<f64>,
    pub(crate) qd: Vec<f64>,
    pub(crate) u: Vec<f64>,
    /// (F_x, F_y) on the stance (rear) foot and the swing (front) foot, acting on the robot.
    pub(crate) stance_force: [f64; 2],
    pub(crate) swing_force: [f64; 2],
}

/// The naive gait's cost with the solution's actuation.
pub(crate) fn naive_comparison(
    robot: &GeneratedBiped,
    opts: &GaitOptions,
) -> Result<NaiveComparison, String> {
    let naive = naive_gait(robot, opts, 400)?;
    let actuated = actuated_joints(robot, opts);
    let passive: Vec<usize> = (0..robot.nq()).filter(|j| !actuated.contains(j)).collect();
    let cost =
        |joints: &[usize]| naive.single_support.cost(joints) + naive.double_support.cost(joints);
    Ok(NaiveComparison {
        cost: cost(&actuated),
        unactuated_cost: cost(&passive),
        ratio: None,
    })
}

pub(crate) fn print_naive(n: &NaiveComparison) {
    println!(
        "naive gait (key poses, inverse-dynamics torques): ∫‖u‖² dt = {:.3} on the motors, \
         plus {:.3} on joints without one",
        n.cost, n.unactuated_cost
    );
    if let Some(r) = n.ratio {
        println!("  naive / optimal cost = {r:.1}");
    }
}

pub(crate) fn evaluate(
    robot: &GeneratedBiped,
    opts: &GaitOptions,
    sol: &GaitSolution,
) -> Result<(Summary, Vec<Sample>), String> {
    let nq = robot.nq();
    let names = robot.joint_names();
    let ds = DoubleSupport::new(robot, sol.actuated.clone(), opts.friction);
    let ss = SingleSupport::new(robot, sol.actuated.clone(), opts.friction);
    let mut samples = Vec::new();
    let mut peak = vec![0.0f64; sol.actuated.len()];
    let mut energy = 0.0;
    let dt = 0.005;
    let mut t0 = 0.0;
    for (k, phase) in sol.trajectory.phases.iter().enumerate() {
        let n = (phase.duration / dt).ceil() as usize;
        for i in 0..=n {
            let t = phase.duration * i as f64 / n as f64;
            let x = phase.state(t);
            let u = phase.control(t);
            let (stance_force, swing_force) = if k == 0 {
                // Single support: the stance foot carries the whole body.
                let f = ss.stance_reaction(&x, &u).map_err(|e| e.to_string())?;
                (f, [0.0, 0.0])
            } else {
                let (front, rear) = ds.reactions(&x, &u).map_err(|e| e.to_string())?;
                (rear, front)
            };
            for (p, v) in peak.iter_mut().zip(&u) {
                *p = p.max(v.abs());
            }
            if i < n {
                let w = phase.duration / n as f64;
                energy += w * sol
                    .actuated
                    .iter()
                    .zip(&u)
                    .map(|(&j, v)| (v * x[nq + j]).abs())
                    .sum::<f64>();
            }
            samples.push(Sample {
                t: t0 + t,
                phase: if k == 0 {
                    "single_support"
                } else {
                    "double_support"
                },
                q: x[..nq].to_vec(),
                qd: x[nq..].to_vec(),
                u,
                stance_force,
                swing_force,
            });
        }
        t0 += phase.duration;
    }
    let r = &sol.result;
    Ok((
        Summary {
            status: sol.status(),
            verified: sol.verified(),
            solver_status: format!("{:?}", r.status),
            solver: match opts.solver.algorithm {
                optimizer::Algorithm::InteriorPoint => "interior point".into(),
                optimizer::Algorithm::Sqp => "SQP".into(),
            },
            cost: sol.cost,
            cost_per_metre: sol.cost / opts.step_length,
            mean_mechanical_power: energy / opts.duration,
            peak_torques: sol
                .actuated
                .iter()
                .zip(&peak)
                .map(|(&j, p)| (names[j].clone(), *p))
                .collect(),
            iterations: r.iterations,
            solve_seconds: r.timings.total.as_secs_f64(),
            total_solve_seconds: sol.seconds,
            total_iterations: sol.stages.iter().map(|s| s.iterations).sum(),
            constraint_violation: r.constraint_violation,
        },
        samples,
    ))
}

pub(crate) fn print_summary(s: &Summary) {
    println!();
    println!("Gait: {} ({}, {})", s.status, s.solver_status, s.solver);
    println!("  cost ∫‖u‖² dt ........ {:.6} N²m²s", s.cost);
    println!("  cost per metre ....... {:.6} N²m²s/m", s.cost_per_metre);
    println!("  mean |mech. power| ... {:.3} W", s.mean_mechanical_power);
    for (j, p) in &s.peak_torques {
        println!("  peak torque {j:<12} {p:8.3} N m");
    }
    println!(
        "  iterations ........... {} in the final solve ({:.3} s); {} in all solves",
        s.iterations, s.solve_seconds, s.total_iterations
    );
    println!(
        "  solve time ........... {:.3} s wall (starts in parallel, refinements, verifications)",
        s.total_solve_seconds
    );
}
