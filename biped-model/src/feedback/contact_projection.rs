//! A law's torques projected onto the contact conditions: a small QP per tick.
//!
//! A tracking law (the LQR) knows the dynamics but not that the ground only pushes and holds
//! only so much friction; far enough from the orbit its torques ask the feet for forces the
//! ground cannot give, and the robot slips. The reactions are affine in the torques at a given
//! state (f = f₀ + G u), so the conditions are linear inequalities c(u) = a + C u ≥ 0 (the
//! cone rows [F_y, μF_y − F_x, μF_y + F_x] of each loaded foot, with the design's friction), and
//!
//! - in double support the chain is closed and the torques are redundant (nu − (nq − 2)
//!   directions move no joint, only the internal force between the feet): the law's motion is
//!   kept and the internal force chosen inside both cones, min ‖u − u₀‖ over u₀ + N s;
//! - just after lift-off the released foot may not be pressed back into the ground (its
//!   vertical acceleration, affine in u too, is a row while it is below [`LIFTOFF_HEIGHT`]);
//! - otherwise (single support, or no internal force satisfies both cones) the least change
//!   of the torques that satisfies the conditions, min ‖u − u₀‖² s.t. c(u) ≥ 0.
//!
//! Both QPs have a handful of variables and rows: solved exactly by enumerating active sets
//! (the KKT point of a strictly convex QP is unique). When no torque satisfies the rows the
//! law's own torques are returned and the plant decides.

use super::{Clock, FeedbackLaw, LawContext};
use crate::double_support::DoubleSupport;
use crate::liftoff::Liftoff;
use crate::off_orbit::Orbit;
use crate::options::GaitOptions;
use crate::robot::{Foot, Robot};
use crate::single_support::SingleSupport;
use nalgebra::{DMatrix, DVector};
use optimizer::collocation::{Phase, PointEval};

/// The rear foot's least normal force at the start of double support, as a fraction of body
/// weight. Without it a correction unloads the rear foot early, the robot lifts it 120 ms
/// before the orbit does and starts the next step far from it.
pub const REAR_FLOOR: f64 = 0.05;

/// ... and at the orbit's lift-off: above the 1 % at which the simulated foot leaves by itself
/// (`simulation.rs`), so that a perturbed robot does not lift it a tick early and settle on a
/// neighbouring orbit with a shorter double support.
pub const REAR_HOLD: f64 = 0.02;

/// Below this height [m] the swing foot counts as just released: its vertical acceleration is
/// a row (≥ 0). Otherwise the LQR's correction at lift-off can press it back, the robot stays
/// a tick longer in double support, and the closed loop settles on a neighbouring orbit.
pub const LIFTOFF_HEIGHT: f64 = 1e-3;

pub struct ContactProjection<'a> {
    name: String,
    inner: &'a dyn FeedbackLaw,
    ss: SingleSupport<'a>,
    ds: DoubleSupport<'a>,
    liftoff: Liftoff<'a>,
    /// Least normal force on the rear foot [N] at the start of double support, ramped down to
    /// `rear_hold` at the orbit's lift-off (`ds_ticks`), none after: the rear foot is kept on
    /// the ground until the law lifts it, not unloaded early by a correction.
    pub rear_floor: f64,
    pub rear_hold: f64,
    pub ds_ticks: usize,
}

impl<'a> ContactProjection<'a> {
    /// `ss` and `ds` are the law's model of the phases, their friction the one to keep within.
    pub fn new(inner: &'a dyn FeedbackLaw, ss: SingleSupport<'a>, ds: DoubleSupport<'a>) -> Self {
        Self {
            name: format!("{} + cones", inner.name()),
            inner,
            liftoff: Liftoff {
                robot: ss.robot,
                actuated: ss.actuated.clone(),
                phase: 0,
            },
            ss,
            ds,
            rear_floor: 0.0,
            rear_hold: 0.0,
            ds_ticks: 1,
        }
    }

    /// The projection with the model and friction the law was designed with.
    pub fn for_design(
        inner: &'a dyn FeedbackLaw,
        robot: &'a dyn Robot,
        design: &GaitOptions,
        orbit: &Orbit,
        clock: &Clock,
    ) -> Self {
        let ss = SingleSupport::new(robot, orbit.actuated.clone(), design.friction);
        let ds = DoubleSupport::new(robot, orbit.actuated.clone(), design.friction);
        Self {
            rear_floor: REAR_FLOOR * robot.total_mass() * robot.gravity(),
            rear_hold: REAR_HOLD * robot.total_mass() * robot.gravity(),
            ds_ticks: clock.ticks[1],
            ..Self::new(inner, ss, ds)
        }
    }

    /// The rows a + C u at the state x, and in double support D = ∂q̈/∂u: the phase's exact
    /// derivatives at the law's torques (the rows are affine in u, so C is exact everywhere).
    fn rows(&self, ctx: &LawContext, x: &[f64], u: &[f64]) -> Option<Rows> {
        let nq = self.ss.robot.nq();
        let nu = u.len();
        let (q, qd) = (&x[..nq], &x[nq..]);
        let phase: &dyn Phase = if ctx.phase == 0 { &self.ss } else { &self.ds };
        let mut e = PointEval::for_phase(phase);
        phase.evaluate(0.0, x, u, true, &mut e).ok()?;
        // Single support: rows 1–3 are the stance foot's cone (row 0 the swing height);
        // double support: both feet's cones.
        let first = if ctx.phase == 0 { 1 } else { 0 };
        let m = e.g.len() - first;
        let mut a = DVector::from_fn(m, |i, _| e.g[first + i]);
        let mut c = DMatrix::from_fn(m, nu, |i, j| e.gu[(first + i) * nu + j]);
        if ctx.phase == 0 {
            // The released foot still at the ground may not be driven into it.
            if self.ss.robot.foot_position(q, Foot::Swing)[1] < LIFTOFF_HEIGHT {
                let (acc, d) = self.liftoff.foot_acceleration(q, qd, u).ok()?;
                a = a.push(acc[1]);
                c = c.insert_row(m, 0.0);
                for j in 0..nu {
                    c[(m, j)] = d[2][nu + j];
                }
            }
            return Some(Rows { a, c, qdd: None });
        }
        let s = ctx.tick as f64 / self.ds_ticks as f64;
        if s < 1.0 {
            // The rear foot's normal force (row 3) above its floor.
            a[3] -= self.rear_floor + (self.rear_hold - self.rear_floor) * s;
        }
        let qdd = DMatrix::from_fn(nq, nu, |i, j| e.fu[(nq + i) * nu + j]);
        Some(Rows {
            a,
            c,
            qdd: Some(qdd),
        })
    }
}

/// The conditions a + C u ≥ 0 at the law's torques, and ∂q̈/∂u where the torques are redundant.
struct Rows {
    a: DVector<f64>,
    c: DMatrix<f64>,
    qdd: Option<DMatrix<f64>>,
}

/// The directions of u that move no joint (orthonormal columns): the null space of ∂q̈/∂u.
fn internal_forces(d: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let nu = d.ncols();
    let svd = d.clone().svd(false, true);
    let vt = svd.v_t?;
    let scale = svd.singular_values.max();
    let null: Vec<usize> = (0..nu)
        .filter(|&k| k >= svd.singular_values.len() || svd.singular_values[k] <= 1e-9 * scale)
        .collect();
    if null.is_empty() {
        return None;
    }
    Some(DMatrix::from_fn(nu, null.len(), |i, c| vt[(null[c], i)]))
}

/// min ½‖s‖² s.t. a + C s ≥ 0, by enumerating the active sets (at most as many rows as
/// variables, linearly independent); None when no s satisfies the rows.
pub fn least_norm_feasible(a: &DVector<f64>, c: &DMatrix<f64>) -> Option<DVector<f64>> {
    let (m, n) = c.shape();
    let tol = 1e-9 * (1.0 + a.amax());
    let feasible = |s: &DVector<f64>| (a + c * s).iter().all(|&v| v >= -tol);
    let zero = DVector::zeros(n);
    if feasible(&zero) {
        return Some(zero);
    }
    let mut best: Option<DVector<f64>> = None;
    for mask in 1u32..(1 << m) {
        let set: Vec<usize> = (0..m).filter(|i| mask & (1 << i) != 0).collect();
        if set.len() > n {
            continue;
        }
        // Active rows at zero: s = C_Sᵀ ν with C_S C_Sᵀ ν = −a_S, ν ≥ 0 (KKT of the QP).
        let cs = DMatrix::from_fn(set.len(), n, |i, j| c[(set[i], j)]);
        let rhs = DVector::from_fn(set.len(), |i, _| -a[set[i]]);
        let Some(nu) = (&cs * cs.transpose()).cholesky().map(|ch| ch.solve(&rhs)) else {
            continue;
        };
        if nu.iter().any(|&v| v < -1e-12) {
            continue;
        }
        let s = cs.transpose() * nu;
        if feasible(&s) && best.as_ref().is_none_or(|b| s.norm() < b.norm()) {
            best = Some(s);
        }
    }
    best
}

impl FeedbackLaw for ContactProjection<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn control(&self, ctx: &LawContext, x: &[f64]) -> Vec<f64> {
        let u0 = self.inner.control(ctx, x);
        let Some(Rows { a, c, qdd }) = self.rows(ctx, x, &u0) else {
            return u0;
        };
        let shift = |du: DVector<f64>| u0.iter().zip(du.iter()).map(|(u, d)| u + d).collect();
        if let Some(n) = qdd.as_ref().and_then(internal_forces) {
            if let Some(s) = least_norm_feasible(&a, &(&c * &n)) {
                return shift(n * s);
            }
        }
        match least_norm_feasible(&a, &c) {
            Some(du) => shift(du),
            None => u0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_norm_feasible_is_the_projection_onto_the_rows() {
        // s ≥ (1, 2) from 0: the corner; then one row s₀ + s₁ ≥ 2: (1, 1).
        let a = DVector::from_vec(vec![-1.0, -2.0]);
        let c = DMatrix::identity(2, 2);
        let s = least_norm_feasible(&a, &c).unwrap();
        assert!((s - DVector::from_vec(vec![1.0, 2.0])).norm() < 1e-12);
        let s = least_norm_feasible(
            &DVector::from_vec(vec![-2.0]),
            &DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
        )
        .unwrap();
        assert!((s - DVector::from_vec(vec![1.0, 1.0])).norm() < 1e-12);
        // Already feasible: no change. Contradictory rows (s ≥ 1, −s ≥ 0): none.
        let s = least_norm_feasible(&DVector::from_vec(vec![1.0]), &DMatrix::identity(1, 1));
        assert_eq!(s.unwrap()[0], 0.0);
        let none = least_norm_feasible(
            &DVector::from_vec(vec![-1.0, 0.0]),
            &DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
        );
        assert!(none.is_none());
    }
}
