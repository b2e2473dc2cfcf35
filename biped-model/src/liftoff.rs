//! Lift-off at the end of double support: the rear foot, at rest on the ground, is released and
//! must leave it upwards. In the next single-support phase it is the swing foot, at rest at
//! t = 0, so its vertical acceleration there must be ≥ 0 — otherwise it would accelerate into
//! the ground. (With continuous torques this asks the rear normal force to fade out by the end
//! of double support: a released foot accelerates by −Ω F, Ω positive definite.) There is no
//! impulse: the velocities are continuous.

use crate::robot::{Foot, Robot};
use crate::single_support::torques;
use optimizer::collocation::ocp::{Boundary, EndpointPart, Endpoints};
use optimizer::{EvalError, EvalResult};

pub struct Liftoff<'r> {
    pub robot: &'r dyn Robot,
    pub actuated: Vec<usize>,
    /// The single-support phase whose start is the lift-off.
    pub phase: usize,
}

impl Liftoff<'_> {
    /// The swing foot's acceleration J q̈ + J̇ q̇ under ABA, at (q, q̇, τ(u)), with its
    /// derivatives [∂/∂q, ∂/∂q̇, ∂/∂u] (each 2 × n) when asked.
    pub fn foot_acceleration(
        &self,
        q: &[f64],
        qd: &[f64],
        u: &[f64],
    ) -> Result<([f64; 2], [Vec<f64>; 3]), EvalError> {
        let r = self.robot;
        let nq = r.nq();
        let tau = torques(nq, &self.actuated, u);
        let fd = r
            .forward_dynamics(q, qd, &tau)
            .ok_or_else(|| EvalError("forward dynamics failed".into()))?;
        let qdd = &fd.value;
        let j = r.foot_jacobian(q, Foot::Swing);
        let drift = r.foot_drift(q, qd, Foot::Swing);
        // ∂(J q̈)/∂q at fixed q̈ = ½ ∂(J̇q̇)/∂q̇ evaluated at q̇ = q̈.
        let jq = &r.foot_drift(q, qdd, Foot::Swing).d_value[1];
        let nu = self.actuated.len();
        let mut a = [0.0; 2];
        let mut dq = vec![0.0; 2 * nq];
        let mut dqd = vec![0.0; 2 * nq];
        let mut du = vec![0.0; 2 * nu];
        for row in 0..2 {
            a[row] = drift.value[row] + (0..nq).map(|m| j[row * nq + m] * qdd[m]).sum::<f64>();
            for c in 0..nq {
                let through = |d: &[f64]| {
                    (0..nq)
                        .map(|m| j[row * nq + m] * d[m * nq + c])
                        .sum::<f64>()
                };
                dq[row * nq + c] = through(&fd.d_value[0])
                    + 0.5 * jq[row * nq + c]
                    + drift.d_value[0][row * nq + c];
                dqd[row * nq + c] = through(&fd.d_value[1]) + drift.d_value[1][row * nq + c];
            }
            for (k, &c) in self.actuated.iter().enumerate() {
                du[row * nu + k] = (0..nq)
                    .map(|m| j[row * nq + m] * fd.d_value[2][m * nq + c])
                    .sum();
            }
        }
        Ok((a, [dq, dqd, du]))
    }
}

impl Boundary for Liftoff<'_> {
    /// One row: the released foot's vertical acceleration ≥ 0.
    fn num_constraints(&self) -> usize {
        1
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        (lower[0], upper[0]) = (0.0, f64::INFINITY);
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        let nq = self.robot.nq();
        let x = e.initial_state(self.phase);
        let (a, _) = self.foot_acceleration(&x[..nq], &x[nq..], e.initial_control(self.phase))?;
        out[0] = a[1];
        Ok(())
    }
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        let nq = self.robot.nq();
        jac.iter_mut().for_each(|v| *v = 0.0);
        let x = e.initial_state(self.phase);
        let (_, [dq, dqd, du]) =
            self.foot_acceleration(&x[..nq], &x[nq..], e.initial_control(self.phase))?;
        for c in 0..nq {
            jac[e.index(self.phase, EndpointPart::InitialState, c)] = dq[nq + c];
            jac[e.index(self.phase, EndpointPart::InitialState, nq + c)] = dqd[nq + c];
        }
        let nu = self.actuated.len();
        for k in 0..nu {
            jac[e.index(self.phase, EndpointPart::InitialControl, k)] = du[nu + k];
        }
        Ok(())
    }
}
