//! Phase 2, double support, by the Reduced Dynamics Algorithm (paper §3): the state is
//! ξ = (θ₁, θ̇₁) of the independent coordinates only; the dependent θ₂ follow from θ₁ by
//! inverse kinematics (the front foot held at (L, 0)), θ̇₂ = −J₂⁻¹ J₁ θ̇₁, θ̈ comes from the
//! contact algorithm, and only ξ̇ = (θ̇₁, θ̈₁) is integrated. The constraint cannot drift.
//!
//! Coordinates: θ₂ = the rear leg's ankle and knee (the first two joints of the robot's leg
//! chain), θ₁ = every other joint (for the five-link biped q₃, q₄, q₅). Measured on the optimal gait, the front knee is straight at touch-down (so the front leg's joints would make
//! J₂ singular at the phase start) while the rear knee stays bent; with the rear leg's joints
//! det J₂ = −L · (rear knee height), never small in walking. The inverse kinematics is closed
//! form: above the rear knee the robot is rigid for given θ₁, so the knee lies on the circle of
//! shin length about the rear foot and on the circle of radius |front foot − knee| about the
//! front foot; the intersection above the ground is the one.
//!
//! Path constraints and every derivative are those of the full model (`double_support.rs`)
//! chained through the completion Jacobian ∂(q, q̇)/∂ξ, exact: ∂θ₂/∂θ₁ = −J₂⁻¹J₁, and
//! ∂θ̇₂/∂θ₁ = −J₂⁻¹ ∂(J q̇)/∂q · ∂q/∂θ₁ with ∂(J q̇)/∂q = ½ ∂(J̇ q̇)/∂q̇ (generated).

use crate::double_support::DoubleSupport;
use crate::robot::{Foot, Robot};
use crate::single_support::walking_phase_methods;
use nalgebra::{Matrix2, Vector2};
use optimizer::collocation::{Phase, PointEval};
use optimizer::{EvalError, EvalResult};

/// The dependent joints θ₂ (the rear leg's ankle and knee) of a robot.
pub fn dependent_joints(robot: &dyn Robot) -> [usize; 2] {
    let chain = robot.leg_chain();
    [chain[0], chain[1]]
}

/// The independent joints θ₁: all but the rear leg's ankle and knee, in q order.
pub fn independent_joints(robot: &dyn Robot) -> Vec<usize> {
    let dep = dependent_joints(robot);
    (0..robot.nq()).filter(|j| !dep.contains(j)).collect()
}

pub struct ReducedDoubleSupport<'r> {
    pub full: DoubleSupport<'r>,
    pub step_length: f64,
    /// θ₂ and θ₁ as joint indices.
    pub dependent: [usize; 2],
    pub independent: Vec<usize>,
    /// The dependent joints with a finite range in the model (joint, lower, upper): their
    /// bounds become path rows (the five-link biped's rear knee, q₂ ≥ 0).
    pub limited: Vec<(usize, f64, f64)>,
}

/// The full state from ξ, and ∂x/∂ξ (row-major 2nq × 2m, m = |θ₁|).
pub struct Completion {
    pub x: Vec<f64>,
    pub jacobian: Vec<f64>,
}

fn angle(from: [f64; 2], to: [f64; 2]) -> f64 {
    let cross = from[0] * to[1] - from[1] * to[0];
    let dot = from[0] * to[0] + from[1] * to[1];
    cross.atan2(dot)
}

fn wrap(a: f64) -> f64 {
    let pi = std::f64::consts::PI;
    (a + pi).rem_euclid(2.0 * pi) - pi
}

impl<'r> ReducedDoubleSupport<'r> {
    pub fn new(full: DoubleSupport<'r>, step_length: f64) -> Self {
        let robot = full.robot;
        Self {
            full,
            step_length,
            dependent: dependent_joints(robot),
            independent: independent_joints(robot),
            limited: vec![],
        }
    }

    /// |θ₁|.
    fn m(&self) -> usize {
        self.independent.len()
    }

    /// Whether the model's joint ranges hold (`KneeConstraint::Human`): the dependent joints'
    /// as path rows (the independent ones are state bounds of ξ).
    pub fn human_knees(mut self, on: bool) -> Self {
        let limits = self.full.robot.joint_limits();
        self.limited = if on {
            self.dependent
                .iter()
                .map(|&j| (j, limits[j][0], limits[j][1]))
                .filter(|&(_, l, u)| l.is_finite() || u.is_finite())
                .collect()
        } else {
            vec![]
        };
        self
    }

    fn robot(&self) -> &'r dyn Robot {
        self.full.robot
    }

    /// θ₂ for θ₁ with the front foot at (L, 0), the rear knee above the ground.
    pub fn dependent(&self, theta1: &[f64]) -> Result<[f64; 2], EvalError> {
        let r = self.robot();
        let mut q = vec![0.0; r.nq()];
        for (k, &j) in self.independent.iter().enumerate() {
            q[j] = theta1[k];
        }
        let knee0 = r.joint_position(&q, self.dependent[1]);
        let foot0 = r.foot_position(&q, Foot::Swing);
        let shin = knee0[0].hypot(knee0[1]);
        let w0 = [foot0[0] - knee0[0], foot0[1] - knee0[1]];
        let rho = w0[0].hypot(w0[1]);
        let l = self.step_length;
        // Circles |k| = shin and |k − (L, 0)| = ρ.
        let a = (shin * shin - rho * rho + l * l) / (2.0 * l);
        let h2 = shin * shin - a * a;
        if h2.is_nan() || h2 < 0.0 {
            return Err(EvalError(format!(
                "reduced dynamics: the legs cannot close the loop (shin {shin:.3}, knee to front foot {rho:.3}, feet {l:.3} apart)"
            )));
        }
        let knee = [a, h2.sqrt()];
        let q0 = angle(knee0, knee);
        let w = [l - knee[0], -knee[1]];
        let q1 = wrap(angle(w0, w) - q0);
        Ok([wrap(q0), q1])
    }

    /// x = (q, q̇) from ξ and its Jacobian.
    pub fn complete(&self, xi: &[f64]) -> Result<Completion, EvalError> {
        let r = self.robot();
        let nq = r.nq();
        let m = self.m();
        let (theta1, theta1_d) = (&xi[..m], &xi[m..]);
        let t2 = self.dependent(theta1)?;
        let [d0, d1] = self.dependent;
        let mut q = vec![0.0; nq];
        for (k, &j) in self.independent.iter().enumerate() {
            q[j] = theta1[k];
        }
        for (k, &j) in self.dependent.iter().enumerate() {
            q[j] = t2[k];
        }
        let jac = r.foot_jacobian(&q, Foot::Swing);
        let col = |row: usize, j: usize| jac[row * nq + j];
        let j2 = Matrix2::new(col(0, d0), col(0, d1), col(1, d0), col(1, d1));
        let j2_inv = j2
            .try_inverse()
            .ok_or_else(|| EvalError("reduced dynamics: singular rear-leg Jacobian".into()))?;
        // G = −J₂⁻¹ J₁ (2 × m): θ̇₂ = G θ̇₁, ∂θ₂/∂θ₁ = G.
        let mut g = vec![vec![0.0; m]; 2];
        for (k, &j) in self.independent.iter().enumerate() {
            let c = -(j2_inv * Vector2::new(col(0, j), col(1, j)));
            g[0][k] = c[0];
            g[1][k] = c[1];
        }
        let mut qd = vec![0.0; nq];
        for (k, &j) in self.independent.iter().enumerate() {
            qd[j] = theta1_d[k];
        }
        for (i, &j) in self.dependent.iter().enumerate() {
            qd[j] = (0..m).map(|k| g[i][k] * theta1_d[k]).sum();
        }
        // P = ∂q/∂θ₁ (nq × m).
        let mut p = vec![vec![0.0; m]; nq];
        for (k, &j) in self.independent.iter().enumerate() {
            p[j][k] = 1.0;
        }
        for (i, &j) in self.dependent.iter().enumerate() {
            p[j] = g[i].clone();
        }
        // ∂θ̇₂/∂θ₁ at fixed θ̇₁ = −J₂⁻¹ ∂(J q̇)/∂q P, with ∂(J q̇)/∂q = ½ ∂(J̇q̇)/∂q̇.
        let dd = &r.foot_drift(&q, &qd, Foot::Swing).d_value[1];
        let mut jqp = vec![vec![0.0; m]; 2];
        for row in 0..2 {
            for k in 0..m {
                jqp[row][k] = (0..nq).map(|i| 0.5 * dd[row * nq + i] * p[i][k]).sum();
            }
        }
        let mut v = vec![vec![0.0; m]; nq];
        for k in 0..m {
            let c = -(j2_inv * Vector2::new(jqp[0][k], jqp[1][k]));
            v[d0][k] = c[0];
            v[d1][k] = c[1];
        }
        let w = 2 * m;
        let mut jacobian = vec![0.0; 2 * nq * w];
        for i in 0..nq {
            for k in 0..m {
                jacobian[i * w + k] = p[i][k];
                jacobian[(nq + i) * w + k] = v[i][k];
                jacobian[(nq + i) * w + m + k] = p[i][k];
            }
        }
        let x = q.into_iter().chain(qd).collect();
        Ok(Completion { x, jacobian })
    }

    fn reduce(&self, x: &[f64]) -> Vec<f64> {
        reduce(&self.independent, x)
    }
}

/// ξ of a full state x = (q, q̇): its independent coordinates and their rates.
pub fn reduce(independent: &[usize], x: &[f64]) -> Vec<f64> {
    let nq = x.len() / 2;
    independent
        .iter()
        .map(|&j| x[j])
        .chain(independent.iter().map(|&j| x[nq + j]))
        .collect()
}

/// out (rows × w) = a (rows × nx) · c (nx × w).
fn chain(a: &[f64], c: &[f64], rows: usize, nx: usize, w: usize, out: &mut [f64]) {
    for r in 0..rows {
        for k in 0..w {
            out[r * w + k] = (0..nx).map(|m| a[r * nx + m] * c[m * w + k]).sum();
        }
    }
}

impl ReducedDoubleSupport<'_> {
    /// ∂ξ̇/∂ξ = (rows θ₁ of ∂ẋ/∂x) · ∂x/∂ξ, and ∂ξ̇/∂u, from the full phase's Jacobians.
    fn reduce_dynamics_jacobian(
        &self,
        c: &Completion,
        full: &PointEval,
        fx: &mut [f64],
        fu: &mut [f64],
    ) {
        let nq = self.robot().nq();
        let (nx, nu) = (2 * nq, self.num_controls());
        // Rows of ξ̇ = (θ̇₁, θ̈₁) in the full rates.
        let rows: Vec<usize> = self
            .independent
            .iter()
            .copied()
            .chain(self.independent.iter().map(|&j| nq + j))
            .collect();
        let a: Vec<f64> = rows
            .iter()
            .flat_map(|&r| full.fx[r * nx..(r + 1) * nx].to_vec())
            .collect();
        let w = 2 * self.m();
        chain(&a, &c.jacobian, w, nx, w, fx);
        for (i, &r) in rows.iter().enumerate() {
            fu[i * nu..(i + 1) * nu].copy_from_slice(&full.fu[r * nu..(r + 1) * nu]);
        }
    }

    /// The full path rows chained through ∂x/∂ξ, and the human-knee row (the rear knee angle).
    fn reduce_path_jacobian(
        &self,
        c: &Completion,
        full: &PointEval,
        gx: &mut [f64],
        gu: &mut [f64],
    ) {
        let nx = 2 * self.robot().nq();
        let nu = self.num_controls();
        let n = self.full.num_path_constraints();
        let w = 2 * self.m();
        chain(&full.gx, &c.jacobian, n, nx, w, &mut gx[..n * w]);
        gu[..n * nu].copy_from_slice(&full.gu);
        for (i, &(r, _, _)) in self.limited.iter().enumerate() {
            let k = n + i;
            gx[k * w..(k + 1) * w].copy_from_slice(&c.jacobian[r * w..(r + 1) * w]);
            gu[k * nu..(k + 1) * nu].iter_mut().for_each(|v| *v = 0.0);
        }
    }
}

impl Phase for ReducedDoubleSupport<'_> {
    fn num_states(&self) -> usize {
        2 * self.m()
    }
    fn num_controls(&self) -> usize {
        self.full.actuated.len()
    }
    fn dynamics(&self, t: f64, xi: &[f64], u: &[f64], xd: &mut [f64]) -> EvalResult {
        let c = self.complete(xi)?;
        let nq = self.robot().nq();
        let mut full = vec![0.0; 2 * nq];
        self.full.dynamics(t, &c.x, u, &mut full)?;
        xd.copy_from_slice(&self.reduce(&full));
        Ok(())
    }
    fn dynamics_jacobian(
        &self,
        t: f64,
        xi: &[f64],
        u: &[f64],
        fx: &mut [f64],
        fu: &mut [f64],
    ) -> EvalResult {
        let c = self.complete(xi)?;
        let mut e = PointEval::for_phase(&self.full);
        self.full
            .dynamics_jacobian(t, &c.x, u, &mut e.fx, &mut e.fu)?;
        self.reduce_dynamics_jacobian(&c, &e, fx, fu);
        Ok(())
    }
    fn num_path_constraints(&self) -> usize {
        self.full.num_path_constraints() + self.limited.len()
    }
    fn path_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let n = self.full.num_path_constraints();
        self.full.path_bounds(&mut lower[..n], &mut upper[..n]);
        for (i, &(_, l, u)) in self.limited.iter().enumerate() {
            (lower[n + i], upper[n + i]) = (l, u);
        }
    }
    fn path(&self, xi: &[f64], u: &[f64], g: &mut [f64]) -> EvalResult {
        let c = self.complete(xi)?;
        let n = self.full.num_path_constraints();
        self.full.path(&c.x, u, &mut g[..n])?;
        for (i, &(j, _, _)) in self.limited.iter().enumerate() {
            g[n + i] = c.x[j];
        }
        Ok(())
    }
    fn path_jacobian(&self, xi: &[f64], u: &[f64], gx: &mut [f64], gu: &mut [f64]) -> EvalResult {
        let c = self.complete(xi)?;
        let mut e = PointEval::for_phase(&self.full);
        self.full.path_jacobian(&c.x, u, &mut e.gx, &mut e.gu)?;
        self.reduce_path_jacobian(&c, &e, gx, gu);
        Ok(())
    }
    /// One completion and one full evaluation (two contact solves) for everything at the point.
    fn evaluate(
        &self,
        t: f64,
        xi: &[f64],
        u: &[f64],
        derivatives: bool,
        e: &mut PointEval,
    ) -> EvalResult {
        let c = self.complete(xi)?;
        let mut full = PointEval::for_phase(&self.full);
        self.full.evaluate(t, &c.x, u, derivatives, &mut full)?;
        e.f.copy_from_slice(&self.reduce(&full.f));
        let n = self.full.num_path_constraints();
        e.g[..n].copy_from_slice(&full.g);
        for (i, &(j, _, _)) in self.limited.iter().enumerate() {
            e.g[n + i] = c.x[j];
        }
        if derivatives {
            self.reduce_dynamics_jacobian(&c, &full, &mut e.fx, &mut e.fu);
            self.reduce_path_jacobian(&c, &full, &mut e.gx, &mut e.gu);
        }
        Ok(())
    }
    walking_phase_methods!();
}
