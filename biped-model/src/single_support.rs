//! Phase 1, single support: the stance foot is the pinned base and the robot one open chain;
//! ẋ = (q̇, ABA(q, q̇, τ)) with x = (q, q̇) and τ the actuated joints' torques.
//! Path constraint: the swing foot stays above the ground.

use crate::robot::{Foot, Robot};
use optimizer::collocation::Phase;
use optimizer::{EvalError, EvalResult};

pub struct SingleSupport<'r> {
    pub robot: &'r dyn Robot,
    /// Joint index of each control.
    pub actuated: Vec<usize>,
}

impl<'r> SingleSupport<'r> {
    pub fn new(robot: &'r dyn Robot, actuated: Vec<usize>) -> Self {
        Self { robot, actuated }
    }
}

/// τ over all joints from the controls.
pub(crate) fn torques(nq: usize, actuated: &[usize], u: &[f64]) -> Vec<f64> {
    let mut tau = vec![0.0; nq];
    for (k, &j) in actuated.iter().enumerate() {
        tau[j] = u[k];
    }
    tau
}

/// ẋ = (q̇, q̈).
pub(crate) fn state_rates(nq: usize, x: &[f64], qdd: &[f64], xd: &mut [f64]) {
    xd[..nq].copy_from_slice(&x[nq..]);
    xd[nq..].copy_from_slice(qdd);
}

/// ∂ẋ/∂x and ∂ẋ/∂u from q̈'s [∂/∂q, ∂/∂q̇, ∂/∂τ].
pub(crate) fn rate_jacobian(
    nq: usize,
    actuated: &[usize],
    d: &[Vec<f64>],
    fx: &mut [f64],
    fu: &mut [f64],
) {
    let (nx, nu) = (2 * nq, actuated.len());
    fx.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..nq {
        fx[i * nx + nq + i] = 1.0;
        for j in 0..nq {
            fx[(nq + i) * nx + j] = d[0][i * nq + j];
            fx[(nq + i) * nx + nq + j] = d[1][i * nq + j];
        }
    }
    fu.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..nq {
        for (k, &j) in actuated.iter().enumerate() {
            fu[(nq + i) * nu + k] = d[2][i * nq + j];
        }
    }
}

/// The running cost of both phases, ‖u‖² (paper eq. 9).
pub(crate) fn effort(u: &[f64]) -> f64 {
    u.iter().map(|v| v * v).sum()
}

pub(crate) fn effort_gradient(u: &[f64], dx: &mut [f64], du: &mut [f64]) {
    dx.iter_mut().for_each(|v| *v = 0.0);
    for (d, v) in du.iter_mut().zip(u) {
        *d = 2.0 * v;
    }
}

/// The `Phase` methods every walking phase shares: the effort cost L = ‖u‖², exact (generated)
/// Jacobians, and dynamics and contact forces linear in the torques.
macro_rules! walking_phase_methods {
    () => {
        fn exact_jacobians(&self) -> bool {
            true
        }
        /// q̈ and the contact forces are linear in τ.
        fn controls_affine(&self) -> bool {
            true
        }
        fn lagrange(&self, _x: &[f64], u: &[f64]) -> f64 {
            $crate::single_support::effort(u)
        }
        fn lagrange_gradient(&self, _x: &[f64], u: &[f64], dx: &mut [f64], du: &mut [f64]) {
            $crate::single_support::effort_gradient(u, dx, du)
        }
    };
}
pub(crate) use walking_phase_methods;

impl SingleSupport<'_> {
    fn solve(&self, x: &[f64], u: &[f64]) -> Result<crate::WithDerivatives, EvalError> {
        let nq = self.robot.nq();
        let tau = torques(nq, &self.actuated, u);
        self.robot
            .forward_dynamics(&x[..nq], &x[nq..], &tau)
            .ok_or_else(|| EvalError("forward dynamics failed".into()))
    }
}

impl Phase for SingleSupport<'_> {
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
        1
    }
    fn path_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower[0] = 0.0;
        upper[0] = f64::INFINITY;
    }
    fn path(&self, x: &[f64], _u: &[f64], g: &mut [f64]) -> EvalResult {
        g[0] = self.robot.foot_position(&x[..self.robot.nq()], Foot::Swing)[1];
        Ok(())
    }
    fn path_jacobian(&self, x: &[f64], _u: &[f64], gx: &mut [f64], gu: &mut [f64]) -> EvalResult {
        let nq = self.robot.nq();
        let j = self.robot.foot_jacobian(&x[..nq], Foot::Swing);
        gx.iter_mut().for_each(|v| *v = 0.0);
        gx[..nq].copy_from_slice(&j[nq..2 * nq]);
        gu.iter_mut().for_each(|v| *v = 0.0);
        Ok(())
    }
    walking_phase_methods!();
}
