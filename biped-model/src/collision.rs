//! The Collision Algorithm (paper eq. 6) at touch-down: the swing foot hits the ground
//! inelastically, q is continuous and q̇⁺ = q̇⁻ + M⁻¹Jᵀ Λ with J q̇⁺ = 0 (the foot stops).
//! Here as the boundary conditions tying single support's end to double support's start,
//! plus the impulse's unilateral and friction conditions.

use crate::robot::{Foot, Robot};
use optimizer::collocation::ocp::{Boundary, EndpointPart, Endpoints};
use optimizer::{EvalError, EvalResult};

pub struct Touchdown<'r> {
    pub robot: &'r dyn Robot,
    pub step_length: f64,
    pub friction: f64,
    /// Phases: the single-support phase ending in the impact and the one after it.
    pub before: usize,
    pub after: usize,
    /// The joints whose (q, q̇) the phase after holds: all of them for the full model, the
    /// independent coordinates for the reduced one (`reduced_dynamics.rs`).
    pub after_joints: Vec<usize>,
}

/// A force (or impulse) (F_x, F_y) inside the friction cone: all three entries ≥ 0 —
/// F_y ≥ 0, μF_y − F_x ≥ 0, μF_y + F_x ≥ 0.
pub(crate) fn friction_cone(f: [f64; 2], mu: f64) -> [f64; 3] {
    [f[1], mu * f[1] - f[0], mu * f[1] + f[0]]
}

impl Touchdown<'_> {
    /// q̇⁺ and the impulse for the state just before impact.
    pub fn apply(&self, q: &[f64], qd: &[f64]) -> Result<(Vec<f64>, [f64; 2]), EvalError> {
        let r = self
            .robot
            .impact(q, qd)
            .ok_or_else(|| EvalError("impact map is degenerate".into()))?;
        Ok((r.value, [r.extra[0], r.extra[1]]))
    }
}

impl Boundary for Touchdown<'_> {
    /// Rows: swing foot at (L, 0) (2); q⁺ = q⁻ (k); q̇⁺ = Δ(q⁻) q̇⁻ (k) on the k joints the next
    /// phase holds; impulse Λ_y ≥ 0 and μΛ_y ∓ Λ_x ≥ 0 (3).
    fn num_constraints(&self) -> usize {
        2 + 2 * self.after_joints.len() + 3
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let n = self.num_constraints();
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper[..n - 3].iter_mut().for_each(|v| *v = 0.0);
        upper[n - 3..].iter_mut().for_each(|v| *v = f64::INFINITY);
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        let nq = self.robot.nq();
        let xm = e.final_state(self.before);
        let xp = e.initial_state(self.after);
        let (q, qd) = (&xm[..nq], &xm[nq..]);
        let foot = self.robot.foot_position(q, Foot::Swing);
        out[0] = foot[0] - self.step_length;
        out[1] = foot[1];
        let (qd_plus, lambda) = self.apply(q, qd)?;
        let n = self.after_joints.len();
        for (i, &a) in self.after_joints.iter().enumerate() {
            out[2 + i] = xp[i] - q[a];
            out[2 + n + i] = xp[n + i] - qd_plus[a];
        }
        let k = 2 + 2 * n;
        out[k..k + 3].copy_from_slice(&friction_cone(lambda, self.friction));
        Ok(())
    }
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        // Exact: the foot Jacobian and the impact map's derivatives.
        let nq = self.robot.nq();
        let len = e.as_slice().len();
        jac.iter_mut().for_each(|v| *v = 0.0);
        let xm = e.final_state(self.before);
        let (q, qd) = (&xm[..nq], &xm[nq..]);
        let col_q = |j: usize| e.index(self.before, EndpointPart::FinalState, j);
        let col_qd = |j: usize| e.index(self.before, EndpointPart::FinalState, nq + j);
        let col_after = |j: usize| e.index(self.after, EndpointPart::InitialState, j);
        let jf = self.robot.foot_jacobian(q, Foot::Swing);
        for r in 0..2 {
            for j in 0..nq {
                jac[r * len + col_q(j)] = jf[r * nq + j];
            }
        }
        let d = self
            .robot
            .impact(q, qd)
            .ok_or_else(|| EvalError("impact map is degenerate".into()))?;
        let n = self.after_joints.len();
        for (i, &a) in self.after_joints.iter().enumerate() {
            let r = 2 + i;
            jac[r * len + col_after(i)] = 1.0;
            jac[r * len + col_q(a)] = -1.0;
            let r = 2 + n + i;
            jac[r * len + col_after(n + i)] = 1.0;
            for j in 0..nq {
                jac[r * len + col_q(j)] = -d.d_value[0][a * nq + j];
                jac[r * len + col_qd(j)] = -d.d_value[1][a * nq + j];
            }
        }
        let k = 2 + 2 * n;
        let mu = self.friction;
        for j in 0..nq {
            let (dx_q, dy_q) = (d.d_extra[0][j], d.d_extra[0][nq + j]);
            let (dx_qd, dy_qd) = (d.d_extra[1][j], d.d_extra[1][nq + j]);
            for (col, dx, dy) in [(col_q(j), dx_q, dy_q), (col_qd(j), dx_qd, dy_qd)] {
                jac[k * len + col] = dy;
                jac[(k + 1) * len + col] = mu * dy - dx;
                jac[(k + 2) * len + col] = mu * dy + dx;
            }
        }
        Ok(())
    }
}
