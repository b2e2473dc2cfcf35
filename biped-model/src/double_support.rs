//! Phase 2, double support, as the full constrained system (an index-1 DAE): x = (q, q̇),
//! q̈ from the contact algorithm with the swing (front) foot held on the ground; the position and
//! velocity constraints hold at the phase start (set by the collision) and the acceleration
//! constraint keeps them. Path constraints: both feet's normal forces non-negative and inside the
//! friction cone |F_x| ≤ μ F_y. The rear (stance, base) foot's force is the rest of Newton's law
//! for the whole body, M (a_com + g ŷ) − F_front, with a_com by a fixed-step central difference.

use crate::collision::friction_cone;
use crate::robot::Robot;
use crate::single_support::{effort, effort_gradient, rate_jacobian, state_rates, torques};
use optimizer::collocation::Phase;
use optimizer::{EvalError, EvalResult};

pub struct DoubleSupport<'r> {
    pub robot: &'r dyn Robot,
    pub actuated: Vec<usize>,
    pub friction: f64,
}

/// Step of the central difference for the centre-of-mass acceleration.
const COM_STEP: f64 = 1e-3;

impl DoubleSupport<'_> {
    fn solve(&self, x: &[f64], u: &[f64]) -> Result<crate::WithDerivatives, EvalError> {
        let nq = self.robot.nq();
        let tau = torques(nq, &self.actuated, u);
        self.robot
            .double_support_dynamics(&x[..nq], &x[nq..], &tau)
            .ok_or_else(|| EvalError("double-support contact algorithm is degenerate".into()))
    }

    /// Ground reactions (front foot, rear foot), each (F_x, F_y), acting on the robot.
    pub fn reactions(&self, x: &[f64], u: &[f64]) -> Result<([f64; 2], [f64; 2]), EvalError> {
        let nq = self.robot.nq();
        let r = self.solve(x, u)?;
        let total = ground_force(self.robot, &x[..nq], &x[nq..], &r.value);
        let front = [r.extra[0], r.extra[1]];
        Ok((front, [total[0] - front[0], total[1] - front[1]]))
    }
}

/// The total force the ground exerts on the robot, M (a_com + g ŷ) by Newton's law for the
/// whole body, with a_com from a central difference of the centre of mass along (q̇, q̈).
pub fn ground_force(robot: &dyn Robot, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 2] {
    let h = COM_STEP;
    let shifted = |s: f64| -> Vec<f64> {
        (0..q.len())
            .map(|i| q[i] + s * h * qd[i] + 0.5 * h * h * qdd[i])
            .collect()
    };
    let (cp, c0, cm) = (
        robot.center_of_mass(&shifted(1.0)),
        robot.center_of_mass(q),
        robot.center_of_mass(&shifted(-1.0)),
    );
    let m = robot.total_mass();
    [
        m * (cp[0] - 2.0 * c0[0] + cm[0]) / (h * h),
        m * ((cp[1] - 2.0 * c0[1] + cm[1]) / (h * h) + robot.gravity()),
    ]
}

impl Phase for DoubleSupport<'_> {
    fn num_states(&self) -> usize {
        2 * self.robot.nq()
    }
    fn num_controls(&self) -> usize {
        self.actuated.len()
    }
    fn dynamics(&self, _t: f64, x: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        let r = self.solve(x, u)?;
        state_rates(self.robot.nq(), x, &r.value, xd);
        Ok(())
    }
    fn dynamics_jacobian(
        &self,
        _t: f64,
        x: &[f64],
        u: &[f64],
        fx: &mut [f64],
        fu: &mut [f64],
    ) -> EvalResult {
        let r = self.solve(x, u)?;
        rate_jacobian(self.robot.nq(), &self.actuated, &r.d_value, fx, fu);
        Ok(())
    }
    fn num_path_constraints(&self) -> usize {
        6
    }
    fn path_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = f64::INFINITY);
    }
    fn path(&self, x: &[f64], u: &[f64], g: &mut [f64]) -> EvalResult {
        let (front, rear) = self.reactions(x, u)?;
        g[..3].copy_from_slice(&friction_cone(front, self.friction));
        g[3..].copy_from_slice(&friction_cone(rear, self.friction));
        Ok(())
    }
    fn lagrange(&self, _x: &[f64], u: &[f64]) -> f64 {
        effort(u)
    }
    fn lagrange_gradient(&self, _x: &[f64], u: &[f64], dx: &mut [f64], du: &mut [f64]) {
        effort_gradient(u, dx, du)
    }
}
