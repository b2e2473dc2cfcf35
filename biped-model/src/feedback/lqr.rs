//! A periodic time-varying LQR about the orbit, on the controller's clock.
//!
//! Each tick's map x_{k+1} = Φ_k x_k + Γ_k u_k is the linearised flow under a held control,
//! from the phases' exact (generated) Jacobians A(t) = ∂f/∂x, B(t) = ∂f/∂u along the orbit
//! (one RK4 step of Φ̇ = AΦ, Γ̇ = AΓ + B per tick). The touch-down is state-triggered and the
//! clock restarts at it, so its linearisation is the reset's saltation matrix
//! Ξ = DR (I − f⁻ ∇gᵀ / ∇gᵀf⁻), with R(x) = (q, Δ(q) q̇) the impact map (paper eq. 6) and g the
//! swing foot's height: a perturbed robot lands earlier or later, and Ξ accounts for it. The
//! lift-off is timed, its linearisation the relabelling S = diag(A, A). The discrete Riccati
//! recursion runs backwards through the phases and both transitions, period after period, until
//! the cost-to-go at the step's start repeats: the periodic solution, and the gains K_k.
//!
//! The closed loop's monodromy S ∏(Φ − ΓK) Ξ ∏(Φ − ΓK) maps a deviation at one step's start
//! to the next's; its eigenvalues (Floquet multipliers) inside the unit circle certify
//! orbital stability of the linearisation. With K = 0 the same product is the open loop's.

use super::{Clock, FeedbackLaw, LawContext, Sampled};
use crate::double_support::DoubleSupport;
use crate::error::Error;
use crate::off_orbit::Orbit;
use crate::options::GaitOptions;
use crate::robot::{Foot, Robot};
use crate::single_support::SingleSupport;
use nalgebra::{Complex, DMatrix, DVector};
use optimizer::collocation::Phase;

/// Bryson's rule: each entry's acceptable size. Q = diag(1/σ²), R = diag(1/σ_u²). The
/// defaults were chosen on the perturbed starts of `examples/region_of_attraction.rs`: stiffer
/// weights (0.01 rad, 0.1 rad/s) contract faster on paper (|λ| 4e-3) but ask for torques the
/// feet's cones cannot carry; these (|λ| 1.6e-2) walk from 14 of 14 starts.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct LqrWeights {
    /// Joint angle [rad].
    pub angle: f64,
    /// Joint rate [rad/s].
    pub rate: f64,
    /// Torque [N m].
    pub torque: f64,
}

impl Default for LqrWeights {
    fn default() -> Self {
        Self {
            angle: 0.05,
            rate: 1.0,
            torque: 20.0,
        }
    }
}

/// The gains on the clock, and the linearisation they were computed from.
pub struct TvLqr {
    pub nominal: Sampled,
    /// Per phase and tick, K_k (nu × nx).
    pub gains: [Vec<DMatrix<f64>>; 2],
    /// Φ_k and Γ_k per phase and tick.
    pub transition: [Vec<(DMatrix<f64>, DMatrix<f64>)>; 2],
    pub saltation: DMatrix<f64>,
    pub relabel: DMatrix<f64>,
    /// Periods of the Riccati recursion until the cost-to-go repeated.
    pub periods: usize,
}

fn matrix(rows: usize, cols: usize, row_major: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, row_major)
}

/// Φ, Γ over one tick of length h from t, the control u held: one RK4 step of the variational
/// equations with A, B evaluated along the orbit's interpolant.
fn tick_map(
    phase: &dyn Phase,
    traj: &optimizer::collocation::PhaseTrajectory,
    t: f64,
    h: f64,
    u: &[f64],
) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
    let (nx, nu) = (phase.num_states(), phase.num_controls());
    let ab = |s: f64| -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
        let x = traj.state(s.min(traj.duration));
        let (mut fx, mut fu) = (vec![0.0; nx * nx], vec![0.0; nx * nu]);
        phase
            .dynamics_jacobian(s, &x, u, &mut fx, &mut fu)
            .map_err(|e| format!("linearising at t = {s:.4} s: {e}"))?;
        Ok((matrix(nx, nx, &fx), matrix(nx, nu, &fu)))
    };
    let (a0, b0) = ab(t)?;
    let (am, bm) = ab(t + 0.5 * h)?;
    let (a1, b1) = ab(t + h)?;
    // Y = [Φ Γ], Ẏ = A Y + [0 B].
    let f = |a: &DMatrix<f64>, b: &DMatrix<f64>, y: &DMatrix<f64>| {
        let mut d = a * y;
        let mut g = d.columns_mut(nx, nu);
        g += b;
        d
    };
    let mut y0 = DMatrix::zeros(nx, nx + nu);
    y0.view_mut((0, 0), (nx, nx)).fill_with_identity();
    let k1 = f(&a0, &b0, &y0);
    let k2 = f(&am, &bm, &(&y0 + &k1 * (0.5 * h)));
    let k3 = f(&am, &bm, &(&y0 + &k2 * (0.5 * h)));
    let k4 = f(&a1, &b1, &(&y0 + &k3 * h));
    let y = y0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    Ok((
        y.columns(0, nx).into_owned(),
        y.columns(nx, nu).into_owned(),
    ))
}

/// The touch-down's saltation matrix at the orbit's impact.
pub fn touchdown_saltation(
    robot: &dyn Robot,
    ss: &SingleSupport,
    x: &[f64],
    u: &[f64],
) -> Result<DMatrix<f64>, Error> {
    let nq = robot.nq();
    let nx = 2 * nq;
    let (q, qd) = (&x[..nq], &x[nq..]);
    let imp = robot.impact(q, qd, true).ok_or_else(|| {
        Error::Feedback("the impact map is degenerate at the orbit's touch-down".into())
    })?;
    let mut dr = DMatrix::zeros(nx, nx);
    for i in 0..nq {
        dr[(i, i)] = 1.0;
        for j in 0..nq {
            dr[(nq + i, j)] = imp.d_value[0][i * nq + j];
            dr[(nq + i, nq + j)] = imp.d_value[1][i * nq + j];
        }
    }
    let mut f = vec![0.0; nx];
    ss.dynamics(0.0, x, u, &mut f)
        .map_err(|e| Error::Feedback(e.to_string()))?;
    let jac = robot.foot_jacobian(q, Foot::Swing);
    let mut grad = DVector::zeros(nx);
    for j in 0..nq {
        grad[j] = jac[nq + j];
    }
    let f = DVector::from_vec(f);
    let rate = grad.dot(&f);
    if rate.abs() < 1e-9 {
        return Err(Error::Feedback(
            "the orbit's swing foot reaches the ground tangentially: no saltation".into(),
        ));
    }
    Ok(&dr * (DMatrix::identity(nx, nx) - &f * grad.transpose() / rate))
}

/// S = diag(A, A), the leg swap on (q, q̇).
pub fn relabel_matrix(robot: &dyn Robot) -> DMatrix<f64> {
    let nq = robot.nq();
    let a = robot.leg_swap();
    let mut s = DMatrix::zeros(2 * nq, 2 * nq);
    for i in 0..nq {
        for j in 0..nq {
            s[(i, j)] = a[i * nq + j];
            s[(nq + i, nq + j)] = a[i * nq + j];
        }
    }
    s
}

impl TvLqr {
    pub fn new(
        robot: &dyn Robot,
        o: &GaitOptions,
        orbit: &Orbit,
        clock: &Clock,
        w: LqrWeights,
    ) -> Result<Self, Error> {
        let nq = robot.nq();
        let nx = 2 * nq;
        let nu = orbit.actuated.len();
        let ss = SingleSupport::new(robot, orbit.actuated.clone(), o.friction);
        let ds = DoubleSupport::new(robot, orbit.actuated.clone(), o.friction);
        let phases: [&dyn Phase; 2] = [&ss, &ds];
        let nominal = Sampled::new(&orbit.trajectory.phases, clock);
        let mut transition: [Vec<(DMatrix<f64>, DMatrix<f64>)>; 2] = [vec![], vec![]];
        for k in 0..2 {
            let traj = &orbit.trajectory.phases[k];
            for i in 0..clock.ticks[k] {
                let t = i as f64 * clock.dt[k];
                transition[k].push(
                    tick_map(phases[k], traj, t, clock.dt[k], nominal.control(k, i))
                        .map_err(Error::Feedback)?,
                );
            }
        }
        let p1 = &orbit.trajectory.phases[0];
        let saltation = touchdown_saltation(
            robot,
            &ss,
            p1.states.last().unwrap(),
            p1.controls.last().unwrap(),
        )?;
        let relabel = relabel_matrix(robot);
        let q = DMatrix::from_diagonal(&DVector::from_fn(nx, |i, _| {
            let s = if i < nq { w.angle } else { w.rate };
            1.0 / (s * s)
        }));
        let r = DMatrix::identity(nu, nu) / (w.torque * w.torque);
        // One phase backwards from P at its end: the gains, and P at its start.
        let backward = |k: usize, mut p: DMatrix<f64>| -> Result<_, Error> {
            let mut gains = vec![DMatrix::zeros(nu, nx); clock.ticks[k]];
            // ∫ xᵀQx + uᵀRu dt, one tick at a time.
            let (q, r) = (&q * clock.dt[k], &r * clock.dt[k]);
            for i in (0..clock.ticks[k]).rev() {
                let (phi, gamma) = &transition[k][i];
                let pg = &p * gamma;
                let s = &r + gamma.transpose() * &pg;
                let gain = s
                    .cholesky()
                    .ok_or_else(|| {
                        Error::Feedback("the Riccati recursion lost positive definiteness".into())
                    })?
                    .solve(&(pg.transpose() * phi));
                let closed = phi - gamma * &gain;
                p = &q + closed.transpose() * &p * &closed + gain.transpose() * &r * &gain;
                p = (&p + p.transpose()) * 0.5;
                gains[i] = gain;
            }
            Ok((gains, p))
        };
        let mut p_end = q.clone();
        let mut previous: Option<DMatrix<f64>> = None;
        let mut periods = 0;
        let gains = loop {
            periods += 1;
            let (g_ds, p_ds0) = backward(1, p_end.clone())?;
            let (g_ss, p_ss0) = backward(0, saltation.transpose() * &p_ds0 * &saltation)?;
            p_end = relabel.transpose() * &p_ss0 * &relabel;
            let settled = previous
                .as_ref()
                .is_some_and(|prev| (&p_ss0 - prev).norm() <= 1e-9 * p_ss0.norm());
            if settled || periods == 200 {
                if !settled {
                    return Err(Error::Feedback(
                        "the periodic Riccati recursion did not settle in 200 periods".into(),
                    ));
                }
                break [g_ss, g_ds];
            }
            previous = Some(p_ss0);
        };
        Ok(Self {
            nominal,
            gains,
            transition,
            saltation,
            relabel,
            periods,
        })
    }

    /// The step-to-step map of deviations at the step's start, closed (with the gains) or open.
    pub fn monodromy(&self, closed: bool) -> DMatrix<f64> {
        let nx = self.saltation.nrows();
        let mut m = DMatrix::identity(nx, nx);
        for k in 0..2 {
            for (i, (phi, gamma)) in self.transition[k].iter().enumerate() {
                m = if closed {
                    (phi - gamma * &self.gains[k][i]) * m
                } else {
                    phi * m
                };
            }
            if k == 0 {
                m = &self.saltation * m;
            }
        }
        &self.relabel * m
    }

    /// u −= K_k (x − x_ref) at a tick (the last gain past the phase's end), x_ref the orbit's
    /// state shifted by `shift` when given.
    pub fn feedback(&self, ctx: &LawContext, x: &[f64], shift: Option<&[f64]>, u: &mut [f64]) {
        let gains = &self.gains[ctx.phase];
        let k = &gains[ctx.tick.min(gains.len() - 1)];
        let xs = self.nominal.state(ctx.phase, ctx.tick);
        for c in 0..x.len() {
            let e = x[c] - xs[c] - shift.map_or(0.0, |s| s[c]);
            for (r, ur) in u.iter_mut().enumerate() {
                *ur -= k[(r, c)] * e;
            }
        }
    }

    /// Eigenvalues of [`TvLqr::monodromy`], largest modulus first.
    pub fn multipliers(&self, closed: bool) -> Vec<Complex<f64>> {
        sorted_eigenvalues(self.monodromy(closed))
    }
}

/// Eigenvalues of a real square matrix, largest modulus first.
pub fn sorted_eigenvalues(m: DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut ev: Vec<Complex<f64>> = m.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    ev
}

impl FeedbackLaw for TvLqr {
    fn name(&self) -> &str {
        "time-varying LQR"
    }
    fn control(&self, ctx: &LawContext, x: &[f64]) -> Vec<f64> {
        let mut u = self.nominal.control(ctx.phase, ctx.tick).to_vec();
        self.feedback(ctx, x, None, &mut u);
        u
    }
}
