//! Phase 1, single support: the stance foot is the pinned base and the robot one open chain;
//! ẋ = (q̇, ABA(q, q̇, τ)) with x = (q, q̇) and τ the actuated joints' torques.
//! Path constraints: the swing foot stays above the ground (row 0), and the stance foot's
//! reaction — the ground's force on the pinned base, m (a_com + g ŷ) — is compressive and inside
//! the friction cone (rows 1–3): a pin holds any force, the ground only pushes.

use crate::collision::friction_cone;
use crate::robot::{Foot, Robot};
use optimizer::collocation::{Phase, PointEval};
use optimizer::{EvalError, EvalResult};

pub struct SingleSupport<'r> {
    pub robot: &'r dyn Robot,
    /// Joint index of each control.
    pub actuated: Vec<usize>,
    pub friction: f64,
}

/// Path rows: the swing foot's height, then the stance reaction's cone.
pub const SWING_HEIGHT_ROW: usize = 0;

impl<'r> SingleSupport<'r> {
    pub fn new(robot: &'r dyn Robot, actuated: Vec<usize>, friction: f64) -> Self {
        Self {
            robot,
            actuated,
            friction,
        }
    }

    /// The stance foot's ground reaction (F_x, F_y) on the robot.
    pub fn stance_reaction(&self, x: &[f64], u: &[f64]) -> Result<[f64; 2], EvalError> {
        let r = self.solve_stance(x, u)?;
        Ok([r.extra[0], r.extra[1]])
    }

    fn solve_stance(&self, x: &[f64], u: &[f64]) -> Result<crate::WithDerivatives, EvalError> {
        let nq = self.robot.nq();
        let tau = torques(nq, &self.actuated, u);
        self.robot
            .stance_dynamics(&x[..nq], &x[nq..], &tau)
            .ok_or_else(|| EvalError("stance-foot contact algorithm is degenerate".into()))
    }
}

/// Rows of the friction cone [F_y, μF_y − F_x, μF_y + F_x] (out: 3 × width) from the rows
/// (F_x, F_y) of a force's Jacobian (d: 2 × width).
pub(crate) fn cone_rows(d: &[f64], width: usize, mu: f64, out: &mut [f64]) {
    let (dfx, dfy) = (&d[..width], &d[width..2 * width]);
    for c in 0..width {
        out[c] = dfy[c];
        out[width + c] = mu * dfy[c] - dfx[c];
        out[2 * width + c] = mu * dfy[c] + dfx[c];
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
        4
    }
    fn path_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = f64::INFINITY);
    }
    fn path(&self, x: &[f64], u: &[f64], g: &mut [f64]) -> EvalResult {
        let mut e = PointEval::for_phase(self);
        self.evaluate(0.0, x, u, false, &mut e)?;
        g.copy_from_slice(&e.g);
        Ok(())
    }
    fn path_jacobian(&self, x: &[f64], u: &[f64], gx: &mut [f64], gu: &mut [f64]) -> EvalResult {
        let mut e = PointEval::for_phase(self);
        self.evaluate(0.0, x, u, true, &mut e)?;
        gx.copy_from_slice(&e.gx);
        gu.copy_from_slice(&e.gu);
        Ok(())
    }
    /// One contact solve of the free robot with the stance foot held: q̈ (= ABA's) and the
    /// stance reaction, with their derivatives.
    fn evaluate(
        &self,
        _t: f64,
        x: &[f64],
        u: &[f64],
        derivatives: bool,
        e: &mut PointEval,
    ) -> EvalResult {
        let nq = self.robot.nq();
        let (nx, nu) = (2 * nq, self.actuated.len());
        let r = self.solve_stance(x, u)?;
        state_rates(nq, x, &r.value, &mut e.f);
        let q = &x[..nq];
        e.g[SWING_HEIGHT_ROW] = self.robot.foot_position(q, Foot::Swing)[1];
        e.g[1..].copy_from_slice(&friction_cone([r.extra[0], r.extra[1]], self.friction));
        if derivatives {
            rate_jacobian(nq, &self.actuated, &r.d_value, &mut e.fx, &mut e.fu);
            let j = self.robot.foot_jacobian(q, Foot::Swing);
            e.gx[..nx].iter_mut().for_each(|v| *v = 0.0);
            e.gx[..nq].copy_from_slice(&j[nq..2 * nq]);
            e.gu[..nu].iter_mut().for_each(|v| *v = 0.0);
            // ∂F/∂x (2 × nx) and ∂F/∂u (2 × nu) of the reaction.
            let mut fx = vec![0.0; 2 * nx];
            let mut fu = vec![0.0; 2 * nu];
            for i in 0..2 {
                for j in 0..nq {
                    fx[i * nx + j] = r.d_extra[0][i * nq + j];
                    fx[i * nx + nq + j] = r.d_extra[1][i * nq + j];
                }
                for (c, &j) in self.actuated.iter().enumerate() {
                    fu[i * nu + c] = r.d_extra[2][i * nq + j];
                }
            }
            cone_rows(&fx, nx, self.friction, &mut e.gx[nx..]);
            cone_rows(&fu, nu, self.friction, &mut e.gu[nu..]);
        }
        Ok(())
    }
    walking_phase_methods!();
}
