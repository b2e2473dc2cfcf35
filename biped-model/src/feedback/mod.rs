//! Closed-loop walking (paper §4): laws that return the robot to the periodic orbit after a
//! perturbation, the hybrid system they drive, and their stability.
//!
//! - [`contact_projection`]: a law's torques projected onto the feet's friction cones (a QP
//!   per tick);
//! - [`grid`]: off-orbit optimal steps over a grid around the orbit's lift-off state, in
//!   parallel, sharded and merged (the table a law is built from);
//! - [`grid_law`]: the optimal control interpolated over that grid, re-planned at each
//!   lift-off from the state there (optionally tracked by the LQR below);
//! - [`lqr`]: a periodic time-varying LQR about the orbit, the impact linearised by its
//!   saltation matrix, and the closed loop's monodromy (Floquet multipliers);
//! - [`simulation`]: many steps of the hybrid system under a law (adaptive integration,
//!   touch-down located, the impact map, every contact condition checked), with pushes;
//! - [`poincare`]: the step-to-step map's eigenvalues by finite differences of simulated steps.
//!
//! The controller runs on a clock of fixed ticks (zero-order hold, 1 kHz by default) that
//! restarts at each touch-down and each lift-off, as a robot's contact sensors would restart
//! it; a law sees the phase, the tick, the state, and the section coordinates z of the last
//! lift-off.

pub mod contact_projection;
pub mod grid;
pub mod grid_law;
pub mod lqr;
pub mod poincare;
pub mod simulation;

use crate::error::Error;
use crate::off_orbit::Orbit;
use crate::options::GaitOptions;
use crate::robot::Robot;
use optimizer::collocation::PhaseTrajectory;

/// The design's least rear-foot impulse at touch-down, as the momentum of the whole body at
/// this speed [m/s]: the optimum's rear impulse (0.39, 0.55) N s sits on the cone, and 2 mm of
/// step length push it out.
pub const REAR_IMPULSE_SPEED: f64 = 0.05;

/// The gait a law is built about: the paper's problem with the margins a perturbed robot needs.
/// The minimum-energy optimum sits on its constraints — the swing foot grazes the ground at
/// mid-swing and at touch-down, the landed foot unloads to nothing before lift-off, the
/// friction cones are active — and a perturbation then breaks one of them at once. The design
/// plans with a friction coefficient 7/8 of the plant's, 2 cm of mid-swing clearance, a
/// landing at ≥ 0.1 m/s downwards, ≥ 10 % of body weight on the front foot and a rear-foot
/// impulse at touch-down of at least [`REAR_IMPULSE_SPEED`] × body mass.
pub fn design_options(robot: &dyn Robot, plant: &GaitOptions) -> GaitOptions {
    GaitOptions {
        friction: 0.875 * plant.friction,
        clearance: plant.clearance.max(0.02),
        min_touchdown_descent: plant.min_touchdown_descent.max(0.1),
        min_front_force: plant
            .min_front_force
            .max(0.1 * robot.total_mass() * robot.gravity()),
        min_rear_impulse: plant
            .min_rear_impulse
            .max(REAR_IMPULSE_SPEED * robot.total_mass()),
        ..plant.clone()
    }
}

/// Where the controller is: single (0) or double (1) support, the tick since the phase began,
/// and the section coordinates of the lift-off that began the step.
#[derive(Debug, Clone)]
pub struct LawContext<'a> {
    pub phase: usize,
    pub tick: usize,
    pub z_step: &'a [f64],
}

/// A feedback law u = κ(phase, tick, x, z_step).
pub trait FeedbackLaw: Sync {
    fn name(&self) -> &str;
    /// The actuated torques (the orbit's control layout) for the state x.
    fn control(&self, ctx: &LawContext, x: &[f64]) -> Vec<f64>;
}

/// The design gait ([`design_options`] of the plant's options) solved, verified, as an orbit.
pub fn design_orbit(robot: &dyn Robot, plant: &GaitOptions) -> Result<(GaitOptions, Orbit), Error> {
    let mut design = design_options(robot, plant);
    design.solver.print_level = 0;
    // The margins' problem from the naive starts; failing that, by continuation from the
    // plant's own optimum (the naive starts do not converge with the margins on the 30 kg
    // torso, the plain problem does).
    let direct = crate::solve::solve_gait(robot, &design);
    let sol = match direct {
        Ok(sol) if sol.verified() => sol,
        direct => {
            let mut quiet = plant.clone();
            quiet.solver.print_level = 0;
            let plain = crate::solve::solve_gait(robot, &quiet)
                .map_err(|e| Error::Feedback(format!("the design gait: {e}")))?;
            let from = crate::solve::solve_gait_from(robot, &design, &plain);
            match from {
                Ok(sol) if sol.verified() => sol,
                from => {
                    let why = |r: Result<crate::solve::GaitSolution, Error>| match r {
                        Ok(sol) => sol.status(),
                        Err(e) => e.to_string(),
                    };
                    return Err(Error::Feedback(format!(
                        "the design gait is not verified: from the naive starts: {}; by \
                         continuation from the plain optimum: {}",
                        why(direct),
                        why(from)
                    )));
                }
            }
        }
    };
    let orbit = Orbit::new(robot, &design, &sol)?;
    Ok((design, orbit))
}

/// The controller's clock: ticks per phase and their length, from the orbit's durations.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Clock {
    pub ticks: [usize; 2],
    pub dt: [f64; 2],
}

impl Clock {
    /// About `rate` ticks per second, a whole number in each phase.
    pub fn new(orbit: &Orbit, rate: f64) -> Self {
        let d = [0, 1].map(|k| orbit.trajectory.phases[k].duration);
        let ticks = d.map(|d| ((d * rate).round() as usize).max(1));
        Self {
            ticks,
            dt: [d[0] / ticks[0] as f64, d[1] / ticks[1] as f64],
        }
    }
}

/// A trajectory sampled on the clock: the state at each tick and the control held over it
/// (taken at the tick's midpoint, so the held control errs by O(dt²)).
#[derive(Debug, Clone)]
pub struct Sampled {
    /// Per phase: states at ticks 0..=n, controls for ticks 0..n.
    pub states: [Vec<Vec<f64>>; 2],
    pub controls: [Vec<Vec<f64>>; 2],
}

impl Sampled {
    pub fn new(phases: &[PhaseTrajectory], clock: &Clock) -> Self {
        let f = |k: usize| {
            let (n, h, p) = (clock.ticks[k], clock.dt[k], &phases[k]);
            let states = (0..=n).map(|i| p.state(i as f64 * h)).collect();
            let controls = (0..n).map(|i| p.control((i as f64 + 0.5) * h)).collect();
            (states, controls)
        };
        let ((s0, c0), (s1, c1)) = (f(0), f(1));
        Self {
            states: [s0, s1],
            controls: [c0, c1],
        }
    }

    /// The control at a tick, held at the last one past the phase's end.
    pub fn control(&self, phase: usize, tick: usize) -> &[f64] {
        let c = &self.controls[phase];
        &c[tick.min(c.len() - 1)]
    }

    pub fn state(&self, phase: usize, tick: usize) -> &[f64] {
        let s = &self.states[phase];
        &s[tick.min(s.len() - 1)]
    }
}

/// The orbit's controls replayed on the clock, whatever the state: the open loop.
pub struct OpenLoop {
    pub nominal: Sampled,
}

impl FeedbackLaw for OpenLoop {
    fn name(&self) -> &str {
        "open loop"
    }
    fn control(&self, ctx: &LawContext, _x: &[f64]) -> Vec<f64> {
        self.nominal.control(ctx.phase, ctx.tick).to_vec()
    }
}
