//! The Collision Algorithm (paper eq. 6) at touch-down: the swing foot hits the ground
//! inelastically, q is continuous and q̇⁺ = q̇⁻ + M⁻¹Jᵀ Λ with J q̇⁺ = 0 (the foot stops).
//! Here as the boundary conditions tying single support's end to the phase after it, plus every
//! condition a real impact needs:
//!
//! - the landing foot approaches the ground (v_y⁻ ≤ 0), optionally no faster than a limit;
//! - its impulse is compressive and inside the friction cone;
//! - followed by double support, the rear foot stays on the ground and its impulse (from the
//!   free robot's impact with both feet held, = m Δv_com − Λ_front) is compressive and inside
//!   the cone too: nothing else stops the ground from pulling the chain's pinned base down;
//! - as an instantaneous double support, only the front foot is hit and the rear foot must
//!   leave the ground (v_y⁺ ≥ 0); the next phase is the first one, legs relabelled.

use crate::leg_swap::apply as mat_vec;
use crate::options::GaitOptions;
use crate::robot::{Foot, Robot, WithDerivatives};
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
    /// The rear foot stays on the ground (double support follows); otherwise it leaves at the
    /// impact (instantaneous double support).
    pub rear_held: bool,
    /// The leg swap A (row-major), when the impact ends the half step: the phase after then
    /// starts from (A q, A q̇⁺).
    pub relabel: Option<Vec<f64>>,
    /// Largest speed of the landing foot just before impact [m/s] (∞: no limit).
    pub max_foot_speed: f64,
    /// Least downward speed of the landing foot just before impact [m/s] (0: it may graze).
    pub min_descent: f64,
    /// Least normal impulse of the held rear foot [N s].
    pub min_rear_impulse: f64,
    /// The approach and rear-foot rows left free (a continuation's relaxed first stage).
    pub relaxed: bool,
}

/// A force (or impulse) (F_x, F_y) inside the friction cone: all three entries ≥ 0 —
/// F_y ≥ 0, μF_y − F_x ≥ 0, μF_y + F_x ≥ 0.
pub(crate) fn friction_cone(f: [f64; 2], mu: f64) -> [f64; 3] {
    [f[1], mu * f[1] - f[0], mu * f[1] + f[0]]
}

/// A force (or impulse) against the cone with a relative slack and an absolute `floor`:
/// F_y ≥ −floor and |F_x| ≤ μ F_y (1 + slack) + floor.
pub(crate) fn in_friction_cone(f: [f64; 2], mu: f64, slack: f64, floor: f64) -> bool {
    f[1] >= -floor && f[0].abs() <= mu * f[1].max(0.0) * (1.0 + slack) + floor
}

/// The impact's outcome.
#[derive(Debug, Clone)]
pub struct Impact {
    pub qd_plus: Vec<f64>,
    /// The rear foot's velocity after the impact (zero when it is held).
    pub rear_velocity: [f64; 2],
    /// Impulses on the robot, (Λ_x, Λ_y), of the front and the rear foot.
    pub front: [f64; 2],
    pub rear: [f64; 2],
}

impl<'r> Touchdown<'r> {
    /// The touch-down of the gait `o`, ending phase 0. The phase after is double support
    /// (phase 1), holding `after_joints`; or, for an instantaneous double support, phase 0
    /// again, relabelled by the leg swap.
    pub fn for_gait(robot: &'r dyn Robot, o: &GaitOptions, after_joints: Vec<usize>) -> Self {
        let instant = o.instantaneous_double_support();
        Touchdown {
            robot,
            step_length: o.step_length,
            friction: o.friction,
            before: 0,
            after: usize::from(!instant),
            after_joints,
            rear_held: !instant,
            relabel: instant.then(|| robot.leg_swap()),
            max_foot_speed: o.max_touchdown_speed,
            min_descent: o.min_touchdown_descent,
            min_rear_impulse: o.min_rear_impulse,
            relaxed: o.relaxed_contacts,
        }
    }
}

impl Touchdown<'_> {
    fn map(&self, q: &[f64], qd: &[f64]) -> Result<WithDerivatives, EvalError> {
        self.robot
            .impact(q, qd, self.rear_held)
            .ok_or_else(|| EvalError("impact map is degenerate".into()))
    }

    /// The impact for the state just before it.
    pub fn apply(&self, q: &[f64], qd: &[f64]) -> Result<Impact, EvalError> {
        let r = self.map(q, qd)?;
        let nq = q.len();
        Ok(Impact {
            qd_plus: r.value[..nq].to_vec(),
            rear_velocity: [r.value[nq], r.value[nq + 1]],
            front: [r.extra[0], r.extra[1]],
            rear: [r.extra[2], r.extra[3]],
        })
    }

    fn limits_speed(&self) -> bool {
        self.max_foot_speed.is_finite()
    }

    /// Rows after the continuity ones: front cone (3), approach (1), speed (0/1), rear cone (3)
    /// or lift-off velocity (1).
    fn contact_rows(&self) -> usize {
        3 + 1 + usize::from(self.limits_speed()) + if self.rear_held { 3 } else { 1 }
    }

    /// A v, or v without relabelling.
    fn relabelled(&self, v: &[f64]) -> Vec<f64> {
        match &self.relabel {
            Some(a) => mat_vec(a, v),
            None => v.to_vec(),
        }
    }
    /// Entry (i, j) of A, or of the identity without relabelling.
    fn coefficient(&self, i: usize, j: usize, n: usize) -> f64 {
        match &self.relabel {
            Some(a) => a[i * n + j],
            None => f64::from(u8::from(i == j)),
        }
    }
}

impl Boundary for Touchdown<'_> {
    /// Rows: swing foot at (L, 0) (2); q⁺ = q⁻ (k); q̇⁺ = Δ(q⁻) q̇⁻ (k) on the k joints the next
    /// phase holds (relabelled); then the contact rows, all ≥ 0 or ≤ 0 as bounded:
    /// front impulse in the cone (3), v_y⁻ ≤ 0 (1), |v⁻|² ≤ v_max² (if limited), and the rear
    /// impulse in the cone (3) or the rear foot's v_y⁺ ≥ 0 (1).
    fn num_constraints(&self) -> usize {
        2 + 2 * self.after_joints.len() + self.contact_rows()
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        let n = self.num_constraints();
        let k = n - self.contact_rows();
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = 0.0);
        upper[k..].iter_mut().for_each(|v| *v = f64::INFINITY);
        // v_y⁻ ≤ −v_min (≤ 0).
        (lower[k + 3], upper[k + 3]) = (f64::NEG_INFINITY, -self.min_descent);
        if self.limits_speed() {
            (lower[k + 4], upper[k + 4]) = (f64::NEG_INFINITY, self.max_foot_speed.powi(2));
        }
        let rear = k + 4 + usize::from(self.limits_speed());
        if self.rear_held {
            // Λ_y ≥ Λ_min, the cone's first row.
            lower[rear] = self.min_rear_impulse;
        }
        if self.relaxed {
            upper[k + 3] = f64::INFINITY;
            lower[rear..]
                .iter_mut()
                .for_each(|v| *v = f64::NEG_INFINITY);
        }
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        let nq = self.robot.nq();
        let xm = e.final_state(self.before);
        let xp = e.initial_state(self.after);
        let (q, qd) = (&xm[..nq], &xm[nq..]);
        let foot = self.robot.foot_position(q, Foot::Swing);
        out[0] = foot[0] - self.step_length;
        out[1] = foot[1];
        let imp = self.apply(q, qd)?;
        let n = self.after_joints.len();
        let (q_after, qd_after) = (self.relabelled(q), self.relabelled(&imp.qd_plus));
        for (i, &a) in self.after_joints.iter().enumerate() {
            out[2 + i] = xp[i] - q_after[a];
            out[2 + n + i] = xp[n + i] - qd_after[a];
        }
        let mut k = 2 + 2 * n;
        out[k..k + 3].copy_from_slice(&friction_cone(imp.front, self.friction));
        k += 3;
        let v = self.foot_velocity(q, qd);
        out[k] = v[1];
        k += 1;
        if self.limits_speed() {
            out[k] = v[0] * v[0] + v[1] * v[1];
            k += 1;
        }
        if self.rear_held {
            out[k..k + 3].copy_from_slice(&friction_cone(imp.rear, self.friction));
        } else {
            out[k] = imp.rear_velocity[1];
        }
        Ok(())
    }
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        // Exact: the foot Jacobian, its drift derivatives and the impact map's derivatives.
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
        let d = self.map(q, qd)?;
        let n = self.after_joints.len();
        for (i, &a) in self.after_joints.iter().enumerate() {
            let r = 2 + i;
            jac[r * len + col_after(i)] = 1.0;
            for j in 0..nq {
                jac[r * len + col_q(j)] = -self.coefficient(a, j, nq);
            }
            let r = 2 + n + i;
            jac[r * len + col_after(n + i)] = 1.0;
            for j in 0..nq {
                let (mut dq, mut dqd) = (0.0, 0.0);
                for m in 0..nq {
                    let c = self.coefficient(a, m, nq);
                    if c != 0.0 {
                        dq += c * d.d_value[0][m * nq + j];
                        dqd += c * d.d_value[1][m * nq + j];
                    }
                }
                jac[r * len + col_q(j)] = -dq;
                jac[r * len + col_qd(j)] = -dqd;
            }
        }
        let mu = self.friction;
        // Rows of a cone on the impulse whose (Λ_x, Λ_y) are rows `ix`, `ix + 1` of d_extra.
        let cone = |jac: &mut [f64], row: usize, ix: usize| {
            for j in 0..nq {
                for (col, b) in [(col_q(j), 0), (col_qd(j), 1)] {
                    let (dx, dy) = (d.d_extra[b][ix * nq + j], d.d_extra[b][(ix + 1) * nq + j]);
                    jac[row * len + col] = dy;
                    jac[(row + 1) * len + col] = mu * dy - dx;
                    jac[(row + 2) * len + col] = mu * dy + dx;
                }
            }
        };
        let mut k = 2 + 2 * n;
        cone(jac, k, 0);
        k += 3;
        // v = J q̇: ∂v/∂q = ∂(J q̇)/∂q = ½ ∂(J̇q̇)/∂q̇, ∂v/∂q̇ = J.
        let dv_dq = &self.robot.foot_drift(q, qd, Foot::Swing).d_value[1];
        let v = self.foot_velocity(q, qd);
        for j in 0..nq {
            let gq = [0.5 * dv_dq[j], 0.5 * dv_dq[nq + j]];
            let gqd = [jf[j], jf[nq + j]];
            jac[k * len + col_q(j)] = gq[1];
            jac[k * len + col_qd(j)] = gqd[1];
            if self.limits_speed() {
                let r = (k + 1) * len;
                jac[r + col_q(j)] = 2.0 * (v[0] * gq[0] + v[1] * gq[1]);
                jac[r + col_qd(j)] = 2.0 * (v[0] * gqd[0] + v[1] * gqd[1]);
            }
        }
        k += 1 + usize::from(self.limits_speed());
        if self.rear_held {
            cone(jac, k, 2);
        } else {
            // The rear foot's v_y⁺ is entry nq + 1 of the impact's value.
            for j in 0..nq {
                jac[k * len + col_q(j)] = d.d_value[0][(nq + 1) * nq + j];
                jac[k * len + col_qd(j)] = d.d_value[1][(nq + 1) * nq + j];
            }
        }
        Ok(())
    }
}

impl Touchdown<'_> {
    /// The landing foot's velocity J(q) q̇.
    pub fn foot_velocity(&self, q: &[f64], qd: &[f64]) -> [f64; 2] {
        let nq = q.len();
        let j = self.robot.foot_jacobian(q, Foot::Swing);
        [0, 1].map(|r| (0..nq).map(|c| j[r * nq + c] * qd[c]).sum())
    }
}
