//! Phase 2, double support, as the full constrained system (an index-1 DAE): x = (q, q̇),
//! q̈ from the contact algorithm with the swing (front) foot held on the ground; the position and
//! velocity constraints hold at the phase start (set by the collision) and the acceleration
//! constraint keeps them. Path constraints: both feet's normal forces non-negative and inside the
//! friction cone |F_x| ≤ μ F_y.
//!
//! The rear (stance, base) foot's reaction comes from the same contact algorithm in the
//! leg-swapped coordinates q' = A q, where that foot is the held one: both feet are fixed, so
//! the two descriptions are one physical system, and the swapped solve gives the rear force with
//! the generated exact derivatives (chain rule through the constant A and A⁻ᵀ).

use crate::collision::friction_cone;
use crate::leg_swap::{apply, inverse_transpose};
use crate::robot::Robot;
use crate::single_support::{
    cone_rows, rate_jacobian, state_rates, torques, walking_phase_methods,
};
use crate::WithDerivatives;
use optimizer::collocation::{Phase, PointEval};
use optimizer::{EvalError, EvalResult};

pub struct DoubleSupport<'r> {
    pub robot: &'r dyn Robot,
    pub actuated: Vec<usize>,
    pub friction: f64,
    /// Least normal force of the front foot [N] (0: it may unload; a margin for feedback).
    pub front_floor: f64,
    /// A and A⁻ᵀ of the leg swap, row-major.
    swap: Vec<f64>,
    swap_inv_t: Vec<f64>,
}

/// Step of the central difference for the centre-of-mass acceleration in [`ground_force`].
const COM_STEP: f64 = 1e-3;

impl<'r> DoubleSupport<'r> {
    pub fn new(robot: &'r dyn Robot, actuated: Vec<usize>, friction: f64) -> Self {
        let swap = robot.leg_swap();
        let swap_inv_t = inverse_transpose(&swap, robot.nq());
        Self {
            robot,
            actuated,
            friction,
            front_floor: 0.0,
            swap,
            swap_inv_t,
        }
    }

    fn solve(&self, x: &[f64], u: &[f64]) -> Result<WithDerivatives, EvalError> {
        let nq = self.robot.nq();
        let tau = torques(nq, &self.actuated, u);
        self.robot
            .double_support_dynamics(&x[..nq], &x[nq..], &tau)
            .ok_or_else(|| EvalError("double-support contact algorithm is degenerate".into()))
    }

    /// The contact algorithm in the leg-swapped coordinates: its `extra` is the rear foot's
    /// force, its derivatives are with respect to (q', q̇', τ').
    fn solve_swapped(&self, x: &[f64], u: &[f64]) -> Result<WithDerivatives, EvalError> {
        let nq = self.robot.nq();
        let tau = torques(nq, &self.actuated, u);
        let (q, qd) = (apply(&self.swap, &x[..nq]), apply(&self.swap, &x[nq..]));
        let tau = apply(&self.swap_inv_t, &tau);
        self.robot
            .double_support_dynamics(&q, &qd, &tau)
            .ok_or_else(|| {
                EvalError("double-support contact algorithm (rear foot) is degenerate".into())
            })
    }

    /// The contact algorithm with the front foot held: q̈ and the front foot's force on the robot.
    pub fn front_contact(&self, x: &[f64], u: &[f64]) -> Result<(Vec<f64>, [f64; 2]), EvalError> {
        let f = self.solve(x, u)?;
        Ok((f.value, [f.extra[0], f.extra[1]]))
    }

    /// Ground reactions (front foot, rear foot), each (F_x, F_y), acting on the robot.
    pub fn reactions(&self, x: &[f64], u: &[f64]) -> Result<([f64; 2], [f64; 2]), EvalError> {
        let (f, r) = (self.solve(x, u)?, self.solve_swapped(x, u)?);
        Ok(([f.extra[0], f.extra[1]], [r.extra[0], r.extra[1]]))
    }

    /// ∂(front, rear reactions)/∂x and ∂/∂u, row-major 4 × 2nq and 4 × nu (rows F_x, F_y of the
    /// front foot, then of the rear foot).
    /// From the front solve `f` and the leg-swapped solve `r` at one point.
    fn reaction_jacobian(&self, f: &WithDerivatives, r: &WithDerivatives) -> (Vec<f64>, Vec<f64>) {
        let nq = self.robot.nq();
        let (nx, nu) = (2 * nq, self.actuated.len());
        let mut fx = vec![0.0; 4 * nx];
        let mut fu = vec![0.0; 4 * nu];
        for i in 0..2 {
            for j in 0..nq {
                fx[i * nx + j] = f.d_extra[0][i * nq + j];
                fx[i * nx + nq + j] = f.d_extra[1][i * nq + j];
                // ∂/∂q = ∂/∂q' A, ∂/∂τ = ∂/∂τ' A⁻ᵀ.
                let row = (2 + i) * nx;
                for k in 0..nq {
                    fx[row + j] += r.d_extra[0][i * nq + k] * self.swap[k * nq + j];
                    fx[row + nq + j] += r.d_extra[1][i * nq + k] * self.swap[k * nq + j];
                }
            }
            for (c, &j) in self.actuated.iter().enumerate() {
                fu[i * nu + c] = f.d_extra[2][i * nq + j];
                fu[(2 + i) * nu + c] = (0..nq)
                    .map(|k| r.d_extra[2][i * nq + k] * self.swap_inv_t[k * nq + j])
                    .sum();
            }
        }
        (fx, fu)
    }

    /// The path rows (both feet's friction cones) and, with `derivatives`, their Jacobians from
    /// the two solves at one point.
    fn cones(
        &self,
        f: &WithDerivatives,
        r: &WithDerivatives,
        derivatives: bool,
        g: &mut [f64],
        gx: &mut [f64],
        gu: &mut [f64],
    ) {
        g[..3].copy_from_slice(&friction_cone([f.extra[0], f.extra[1]], self.friction));
        g[3..].copy_from_slice(&friction_cone([r.extra[0], r.extra[1]], self.friction));
        if derivatives {
            let (fx, fu) = self.reaction_jacobian(f, r);
            cone_jacobian(&fx, 2 * self.robot.nq(), self.friction, gx);
            cone_jacobian(&fu, self.actuated.len(), self.friction, gu);
        }
    }
}

/// Rows of the friction-cone constraints of both feet from the rows (F_x, F_y) of both feet's
/// force Jacobians (`width` columns each): the cone is linear.
fn cone_jacobian(d: &[f64], width: usize, mu: f64, out: &mut [f64]) {
    for foot in 0..2 {
        cone_rows(
            &d[2 * foot * width..],
            width,
            mu,
            &mut out[3 * foot * width..],
        );
    }
}

/// A derivative by central differences at steps h and h/2, Richardson-extrapolated (the O(h²)
/// error, large at high speeds, cancels): `d(h)` is the difference quotient at step h.
fn richardson(d: impl Fn(f64) -> [f64; 2]) -> [f64; 2] {
    let (coarse, fine) = (d(COM_STEP), d(0.5 * COM_STEP));
    [0, 1].map(|k| (4.0 * fine[k] - coarse[k]) / 3.0)
}

/// The total force the ground exerts on the robot, M (a_com + g ŷ) by Newton's law for the
/// whole body, with a_com the second derivative of the centre of mass along
/// q + s q̇ + s²/2 q̈ (Richardson-extrapolated differences). Used for reporting, as an
/// independent check of [`DoubleSupport::reactions`], and by the verification.
pub fn ground_force(robot: &dyn Robot, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 2] {
    let c0 = robot.center_of_mass(q);
    let a = richardson(|h| {
        let shifted = |s: f64| -> Vec<f64> {
            (0..q.len())
                .map(|i| q[i] + s * h * qd[i] + 0.5 * h * h * qdd[i])
                .collect()
        };
        let (cp, cm) = (
            robot.center_of_mass(&shifted(1.0)),
            robot.center_of_mass(&shifted(-1.0)),
        );
        [0, 1].map(|k| (cp[k] - 2.0 * c0[k] + cm[k]) / (h * h))
    });
    let m = robot.total_mass();
    [m * a[0], m * (a[1] + robot.gravity())]
}

/// The centre of mass's velocity J_com q̇ of the pinned robot, by differences along q̇
/// (Richardson-extrapolated): with [`ground_force`], momentum balance without the NLP.
pub fn com_velocity(robot: &dyn Robot, q: &[f64], qd: &[f64]) -> [f64; 2] {
    richardson(|h| {
        let at = |s: f64| -> [f64; 2] {
            let p: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + s * h * b).collect();
            robot.center_of_mass(&p)
        };
        let (p, m) = (at(1.0), at(-1.0));
        [0, 1].map(|k| (p[k] - m[k]) / (2.0 * h))
    })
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
        // Row 0: the front foot's normal force.
        lower[0] = self.front_floor;
    }
    fn path(&self, x: &[f64], u: &[f64], g: &mut [f64]) -> EvalResult {
        let (f, r) = (self.solve(x, u)?, self.solve_swapped(x, u)?);
        self.cones(&f, &r, false, g, &mut [], &mut []);
        Ok(())
    }
    fn path_jacobian(&self, x: &[f64], u: &[f64], gx: &mut [f64], gu: &mut [f64]) -> EvalResult {
        let (f, r) = (self.solve(x, u)?, self.solve_swapped(x, u)?);
        let mut g = [0.0; 6];
        self.cones(&f, &r, true, &mut g, gx, gu);
        Ok(())
    }
    /// Two contact solves (front foot held, and leg-swapped) for everything at the point.
    fn evaluate(
        &self,
        _t: f64,
        x: &[f64],
        u: &[f64],
        derivatives: bool,
        e: &mut PointEval,
    ) -> EvalResult {
        let (f, r) = (self.solve(x, u)?, self.solve_swapped(x, u)?);
        let nq = self.robot.nq();
        state_rates(nq, x, &f.value, &mut e.f);
        if derivatives {
            rate_jacobian(nq, &self.actuated, &f.d_value, &mut e.fx, &mut e.fu);
        }
        self.cones(&f, &r, derivatives, &mut e.g, &mut e.gx, &mut e.gu);
        Ok(())
    }
    walking_phase_methods!();
}
