//! One phase's physics, as the collocation schemes see it: the [`Phase`] trait (dynamics, path
//! rows, running cost and their derivatives at a point), [`PointEval`] (everything at one
//! point) and the [`Scheme`]s. The problem (`ocp.rs`), its transcription and the interpolation
//! of a solution all read this; it reads none of them.

use crate::nlp::EvalResult;

/// One phase's physics. Matrices are row-major; t runs from 0 at the phase start. `Sync`: the
/// transcription evaluates the points of long phases in parallel.
pub trait Phase: Sync {
    fn num_states(&self) -> usize;
    fn num_controls(&self) -> usize;
    /// ẋ = f(x, u, t).
    fn dynamics(&self, t: f64, x: &[f64], u: &[f64], xdot: &mut [f64]) -> EvalResult;
    /// ∂f/∂x (nx × nx) and ∂f/∂u (nx × nu). Default: central differences of `dynamics`; a model
    /// with exact derivatives (the generated ones) should override it.
    fn dynamics_jacobian(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        dfdx: &mut [f64],
        dfdu: &mut [f64],
    ) -> EvalResult {
        let nx = self.num_states();
        central_difference(nx, x, u, dfdx, dfdu, |x, u, out| {
            self.dynamics(t, x, u, out)
        })
    }
    /// Number of path constraints g(x, u), imposed at every collocation point.
    fn num_path_constraints(&self) -> usize {
        0
    }
    fn path_bounds(&self, _lower: &mut [f64], _upper: &mut [f64]) {}
    fn path(&self, _x: &[f64], _u: &[f64], _g: &mut [f64]) -> EvalResult {
        Ok(())
    }
    /// ∂g/∂x, ∂g/∂u. Default: central differences of `path`.
    fn path_jacobian(
        &self,
        x: &[f64],
        u: &[f64],
        dgdx: &mut [f64],
        dgdu: &mut [f64],
    ) -> EvalResult {
        let ng = self.num_path_constraints();
        central_difference(ng, x, u, dgdx, dgdu, |x, u, out| self.path(x, u, out))
    }
    /// Running cost L(x, u) of ∫L dt.
    fn lagrange(&self, _x: &[f64], _u: &[f64]) -> f64 {
        0.0
    }
    /// ∇ₓL, ∇ᵤL. Default: central differences of `lagrange`.
    fn lagrange_gradient(&self, x: &[f64], u: &[f64], dx: &mut [f64], du: &mut [f64]) {
        let _ = central_difference(1, x, u, dx, du, |x, u, out| {
            out[0] = self.lagrange(x, u);
            Ok(())
        });
    }
    /// Whether `dynamics_jacobian` and `path_jacobian` are exact (overridden with analytic
    /// derivatives). The transcription then builds the Hessian by forward differences of them
    /// (w Jacobian evaluations per point instead of central differences' 2w); differencing
    /// the default finite-difference Jacobians needs the central scheme.
    fn exact_jacobians(&self) -> bool {
        false
    }
    /// Whether f and g are affine in u (rigid-body dynamics are: accelerations and contact
    /// forces are linear in the joint torques). The Hessian then differences only the states
    /// of f and g (and the running cost along u).
    fn controls_affine(&self) -> bool {
        false
    }
    /// f, g and, with `derivatives`, their Jacobians at one point — what the transcription
    /// asks for at every collocation point. The default calls the separate methods; a phase
    /// whose dynamics and path constraints share work (one contact solve for both) overrides it.
    fn evaluate(
        &self,
        t: f64,
        x: &[f64],
        u: &[f64],
        derivatives: bool,
        e: &mut PointEval,
    ) -> EvalResult {
        self.dynamics(t, x, u, &mut e.f)?;
        self.path(x, u, &mut e.g)?;
        if derivatives {
            self.dynamics_jacobian(t, x, u, &mut e.fx, &mut e.fu)?;
            self.path_jacobian(x, u, &mut e.gx, &mut e.gu)?;
        }
        Ok(())
    }
}

/// A phase's values at one point: f (nx), g (ng) and the row-major Jacobians ∂f/∂x, ∂f/∂u,
/// ∂g/∂x, ∂g/∂u.
#[derive(Debug, Clone)]
pub struct PointEval {
    pub f: Vec<f64>,
    pub g: Vec<f64>,
    pub fx: Vec<f64>,
    pub fu: Vec<f64>,
    pub gx: Vec<f64>,
    pub gu: Vec<f64>,
}

impl PointEval {
    pub fn new(nx: usize, nu: usize, ng: usize) -> Self {
        Self {
            f: vec![0.0; nx],
            g: vec![0.0; ng],
            fx: vec![0.0; nx * nx],
            fu: vec![0.0; nx * nu],
            gx: vec![0.0; ng * nx],
            gu: vec![0.0; ng * nu],
        }
    }

    /// Sized for `phase`.
    pub fn for_phase(phase: &(impl Phase + ?Sized)) -> Self {
        Self::new(
            phase.num_states(),
            phase.num_controls(),
            phase.num_path_constraints(),
        )
    }
}

/// Central differences of a vector function of (x, u): rows × nx and rows × nu, row-major.
pub(crate) fn central_difference(
    rows: usize,
    x: &[f64],
    u: &[f64],
    dx: &mut [f64],
    du: &mut [f64],
    mut f: impl FnMut(&[f64], &[f64], &mut [f64]) -> EvalResult,
) -> EvalResult {
    let (nx, nu) = (x.len(), u.len());
    let (mut xp, mut up) = (x.to_vec(), u.to_vec());
    let (mut fp, mut fm) = (vec![0.0; rows], vec![0.0; rows]);
    for j in 0..nx + nu {
        let v = if j < nx { x[j] } else { u[j - nx] };
        let h = 1e-6 * v.abs().max(1.0);
        let set = |val: f64, xp: &mut Vec<f64>, up: &mut Vec<f64>| {
            if j < nx {
                xp[j] = val
            } else {
                up[j - nx] = val
            }
        };
        set(v + h, &mut xp, &mut up);
        f(&xp, &up, &mut fp)?;
        set(v - h, &mut xp, &mut up);
        f(&xp, &up, &mut fm)?;
        set(v, &mut xp, &mut up);
        for i in 0..rows {
            let d = (fp[i] - fm[i]) / (2.0 * h);
            if j < nx {
                dx[i * nx + j] = d
            } else {
                du[i * nu + j - nx] = d
            }
        }
    }
    Ok(())
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Scheme {
    /// Separated Hermite–Simpson (cubic states, controls at nodes and midpoints), order 4.
    HermiteSimpson,
    /// Trapezoidal (controls at nodes), order 2.
    Trapezoidal,
}
