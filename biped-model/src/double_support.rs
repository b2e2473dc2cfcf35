//! Phase 2, double support, as the full constrained system (an index-1 DAE): x = (q, q̇),
//! q̈ from the contact algorithm with the swing (front) foot held on the ground; the position and
//! velocity constraints hold at the phase start (set by the collision) and the acceleration
//! constraint keeps them. Path constraints: both feet's normal forces non-negative and inside the
//! friction cone |F_x| ≤ μ F_y. The rear (stance, base) foot's force is the rest of Newton's law
//! for the whole body, M (a_com + g ŷ) − F_front, with a_com by a fixed-step central difference.

use crate::robot::Robot;
use crate::single_support::{state_rates, torques};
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
        let (q, qd, qdd) = (&x[..nq], &x[nq..], &r.value);
        let h = COM_STEP;
        let shifted = |s: f64| -> Vec<f64> {
            (0..nq)
                .map(|i| q[i] + s * h * qd[i] + 0.5 * h * h * qdd[i])
                .collect()
        };
        let (cp, c0, cm) = (
            self.robot.center_of_mass(&shifted(1.0)),
            self.robot.center_of_mass(q),
            self.robot.center_of_mass(&shifted(-1.0)),
        );
        let m = self.robot.total_mass();
        let a = [
            (cp[0] - 2.0 * c0[0] + cm[0]) / (h * h),
            (cp[1] - 2.0 * c0[1] + cm[1]) / (h * h),
        ];
        let front = [r.extra[0], r.extra[1]];
        let rear = [
            m * a[0] - front[0],
            m * (a[1] + self.robot.gravity()) - front[1],
        ];
        Ok((front, rear))
    }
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
        state_rates(
            self.robot.nq(),
            &self.actuated,
            x,
            &r.value,
            &r.d_value,
            xd,
            None,
        );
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
        let mut xd = vec![0.0; x.len()];
        state_rates(
            self.robot.nq(),
            &self.actuated,
            x,
            &r.value,
            &r.d_value,
            &mut xd,
            Some((fx, fu)),
        );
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
        let mu = self.friction;
        g.copy_from_slice(&[
            front[1],
            mu * front[1] - front[0],
            mu * front[1] + front[0],
            rear[1],
            mu * rear[1] - rear[0],
            mu * rear[1] + rear[0],
        ]);
        Ok(())
    }
    fn lagrange(&self, _x: &[f64], u: &[f64]) -> f64 {
        u.iter().map(|v| v * v).sum()
    }
    fn lagrange_gradient(&self, _x: &[f64], u: &[f64], dx: &mut [f64], du: &mut [f64]) {
        dx.iter_mut().for_each(|v| *v = 0.0);
        for (d, v) in du.iter_mut().zip(u) {
            *d = 2.0 * v;
        }
    }
}
