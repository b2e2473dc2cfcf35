//! Checks of an optimal gait that do not trust the optimizer (DESIGN §1, issue 6 §5):
//! (a) every collocation segment re-integrated by adaptive Dormand–Prince from its collocated
//! state under the interpolated controls; (b) the generated collision map re-applied to the
//! collocated pre-impact state; (c) contact forces, the impulse and the swing-foot clearance on a
//! fine time grid of the interpolant, and the drift of the held front foot; (d) the whole-phase
//! open-loop drift — a stability figure, not an error: the optimal gait is open-loop unstable.

use crate::double_support::DoubleSupport;
use crate::gait::{touchdown, GaitOptions, GaitSolution};
use crate::leg_swap::apply;
use crate::robot::{Foot, Robot};
use crate::single_support::SingleSupport;
use optimizer::collocation::verification::{check_segments, open_loop_drift};
use optimizer::collocation::PhaseTrajectory;

fn e<T>(r: Result<T, optimizer::EvalError>) -> Result<T, String> {
    r.map_err(|e| e.to_string())
}

/// Integrator tolerance of the re-integrations.
pub const TOLERANCE: f64 = 1e-10;

#[derive(Debug, Clone, serde::Serialize)]
pub struct Verification {
    /// Largest one-segment error (relative to 1 + |x|) in single and double support, and the
    /// segment where it occurs (with the paper's pointwise control periodicity, the first
    /// single-support segment carries a control spike: DESIGN §1, fact 1).
    pub segment_error: [f64; 2],
    pub worst_segment: [usize; 2],
    /// Largest one-segment error of single support outside its first and last segments.
    pub interior_segment_error: f64,
    /// Dormand–Prince steps over all segments.
    pub integrator_steps: usize,
    /// |x⁺ − (q⁻, Δ(q⁻) q̇⁻)|∞: the collision map re-applied to the collocated state.
    pub collision_error: f64,
    /// Swing foot at touch-down minus (L, 0), largest component.
    pub touchdown_position_error: f64,
    /// Impulse (Λ_x, Λ_y) on the landing foot [N s].
    pub impulse: [f64; 2],
    /// |A x(T) − x(0)|∞ (state periodicity).
    pub periodicity_error: f64,
    /// Lowest swing-foot height on the fine grid of single support [m] (its ends are on the
    /// ground), and the height at mid-swing.
    pub min_swing_height: f64,
    pub mid_swing_height: f64,
    /// Lowest normal force of each foot (front, rear) on the fine grid of double support [N].
    pub min_normal_force: [f64; 2],
    /// Largest |F_x| / F_y of either foot in double support (must stay ≤ μ).
    pub max_friction_ratio: f64,
    /// Largest distance of the held front foot from (L, 0) in double support [m] (the DAE's
    /// drift between collocation points).
    pub front_foot_drift: f64,
    /// Whole-phase open-loop re-simulation: final deviation (relative), per phase.
    pub open_loop_drift: [f64; 2],
    /// Points of the fine grid per phase.
    pub fine_points: usize,
}

/// Runs all the checks on `sol` (fine grid of `fine` intervals per phase).
pub fn verify(
    robot: &dyn Robot,
    o: &GaitOptions,
    sol: &GaitSolution,
    fine: usize,
) -> Result<Verification, String> {
    let nq = robot.nq();
    let ss = SingleSupport::new(robot, sol.actuated.clone());
    let ds = DoubleSupport::new(robot, sol.actuated.clone(), o.friction);
    let [p1, p2] = [&sol.trajectory.phases[0], &sol.trajectory.phases[1]];
    let (c1, c2) = (
        e(check_segments(&ss, p1, TOLERANCE))?,
        e(check_segments(&ds, p2, TOLERANCE))?,
    );
    let drift = [
        e(open_loop_drift(&ss, p1, TOLERANCE))?,
        e(open_loop_drift(&ds, p2, TOLERANCE))?,
    ];

    let (xm, xp) = (p1.states.last().unwrap(), &p2.states[0]);
    let touchdown = touchdown(robot, o, (0..nq).collect());
    let (qd_plus, impulse) = e(touchdown.apply(&xm[..nq], &xm[nq..]))?;
    let collision_error = (0..nq)
        .map(|i| (xp[i] - xm[i]).abs().max((xp[nq + i] - qd_plus[i]).abs()))
        .fold(0.0, f64::max);
    let foot = robot.foot_position(&xm[..nq], Foot::Swing);
    let touchdown_position_error = (foot[0] - o.step_length).abs().max(foot[1].abs());

    let swap = robot.leg_swap();
    let (xe, x0) = (p2.states.last().unwrap(), &p1.states[0]);
    let (qe, qde) = (apply(&swap, &xe[..nq]), apply(&swap, &xe[nq..]));
    let periodicity_error = (0..nq)
        .map(|i| (qe[i] - x0[i]).abs().max((qde[i] - x0[nq + i]).abs()))
        .fold(0.0, f64::max);

    let grid = |p: &PhaseTrajectory| -> Vec<f64> {
        (0..=fine)
            .map(|k| p.duration * k as f64 / fine as f64)
            .collect()
    };
    let height = |t: f64| robot.foot_position(&p1.state(t)[..nq], Foot::Swing)[1];
    let min_swing_height = grid(p1)
        .into_iter()
        .map(height)
        .fold(f64::INFINITY, f64::min);
    let mid_swing_height = height(0.5 * p1.duration);

    let mut min_normal_force = [f64::INFINITY; 2];
    let mut max_friction_ratio = 0.0f64;
    let mut front_foot_drift = 0.0f64;
    for t in grid(p2) {
        let x = p2.state(t);
        let (front, rear) = e(ds.reactions(&x, &p2.control(t)))?;
        for (k, f) in [front, rear].into_iter().enumerate() {
            min_normal_force[k] = min_normal_force[k].min(f[1]);
            if f[1] > 0.0 {
                max_friction_ratio = max_friction_ratio.max(f[0].abs() / f[1]);
            }
        }
        let p = robot.foot_position(&x[..nq], Foot::Swing);
        front_foot_drift = front_foot_drift.max((p[0] - o.step_length).hypot(p[1]));
    }
    Ok(Verification {
        segment_error: [c1.max_error, c2.max_error],
        worst_segment: [argmax(&c1.errors), argmax(&c2.errors)],
        interior_segment_error: c1.errors[1..c1.errors.len() - 1]
            .iter()
            .fold(0.0, |m, v| m.max(*v)),
        integrator_steps: c1.steps + c2.steps,
        collision_error,
        touchdown_position_error,
        impulse,
        periodicity_error,
        min_swing_height,
        mid_swing_height,
        min_normal_force,
        max_friction_ratio,
        front_foot_drift,
        open_loop_drift: drift,
        fine_points: fine + 1,
    })
}

fn argmax(v: &[f64]) -> usize {
    (0..v.len()).fold(0, |b, i| if v[i] > v[b] { i } else { b })
}

impl Verification {
    /// The report `biped walk` prints.
    pub fn print(&self, friction: f64) {
        println!("Verification (independent of the optimizer)");
        println!(
            "  one-segment error, Dormand–Prince tol {TOLERANCE:.0e} .. SS {:.2e} (segment {}), DS {:.2e} (segment {}); {} steps",
            self.segment_error[0],
            self.worst_segment[0],
            self.segment_error[1],
            self.worst_segment[1],
            self.integrator_steps
        );
        println!(
            "  one-segment error, SS interior segments .. {:.2e}",
            self.interior_segment_error
        );
        println!(
            "  collision map re-applied ........ {:.2e}; touch-down position error {:.2e} m",
            self.collision_error, self.touchdown_position_error
        );
        println!(
            "  impulse (Λx, Λy) ................ ({:.4}, {:.4}) N s",
            self.impulse[0], self.impulse[1]
        );
        println!(
            "  periodicity |A x(T) − x(0)| ..... {:.2e}",
            self.periodicity_error
        );
        println!(
            "  swing foot, {} points .......... lowest {:.2e} m, mid-swing {:.4} m",
            self.fine_points, self.min_swing_height, self.mid_swing_height
        );
        println!(
            "  normal forces in DS ............. front ≥ {:.3} N, rear ≥ {:.3} N; max |Fx|/Fy {:.3} (μ = {friction})",
            self.min_normal_force[0], self.min_normal_force[1], self.max_friction_ratio
        );
        println!(
            "  front-foot drift in DS .......... {:.2e} m",
            self.front_foot_drift
        );
        println!(
            "  open-loop drift (stability, not error): SS {:.2e}, DS {:.2e}",
            self.open_loop_drift[0], self.open_loop_drift[1]
        );
    }
}
