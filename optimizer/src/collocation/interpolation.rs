//! The collocated solution between its points: states by the cubic Hermite interpolant of
//! (x_k, f_k), (x_{k+1}, f_{k+1}) on each segment (the polynomial Hermite–Simpson collocates;
//! its midpoint is x_m), controls piecewise linear through the points; and the per-segment
//! error estimate: the dynamics residual ẋ − f(x, u) of the interpolant at the segment's
//! quarter points (where the scheme does not enforce it), integrated over the segment.

use super::phase::{Phase, Scheme};
use crate::nlp::EvalError;

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PhaseTrajectory {
    pub scheme: Scheme,
    pub duration: f64,
    /// Time of every collocation point (nodes, and midpoints for Hermite–Simpson).
    pub times: Vec<f64>,
    /// Segment boundaries in time.
    pub mesh: Vec<f64>,
    pub states: Vec<Vec<f64>>,
    pub controls: Vec<Vec<f64>>,
    /// f(x_p, u_p) at every point.
    pub rates: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Trajectory {
    pub phases: Vec<PhaseTrajectory>,
}

impl PhaseTrajectory {
    fn stride(&self) -> usize {
        match self.scheme {
            Scheme::HermiteSimpson => 2,
            Scheme::Trapezoidal => 1,
        }
    }

    /// Segment containing t (clamped to the phase) and the local coordinate s ∈ [0, 1].
    fn locate(&self, t: f64) -> (usize, f64) {
        let n = self.mesh.len() - 1;
        let t = t.clamp(self.mesh[0], self.mesh[n]);
        let k = match self.mesh.binary_search_by(|m| m.partial_cmp(&t).unwrap()) {
            Ok(i) => i.min(n - 1),
            Err(i) => i.saturating_sub(1).min(n - 1),
        };
        let h = self.mesh[k + 1] - self.mesh[k];
        (k, (t - self.mesh[k]) / h)
    }

    /// x(t), from the cubic Hermite interpolant on t's segment.
    pub fn state(&self, t: f64) -> Vec<f64> {
        self.state_and_rate(t).0
    }

    /// x(t) and dx/dt of the interpolant.
    pub fn state_and_rate(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let (k, s) = self.locate(t);
        let h = self.mesh[k + 1] - self.mesh[k];
        let (a, b) = (k * self.stride(), (k + 1) * self.stride());
        let (x0, x1, f0, f1) = (
            &self.states[a],
            &self.states[b],
            &self.rates[a],
            &self.rates[b],
        );
        let (h00, h10, h01, h11) = (
            2.0 * s * s * s - 3.0 * s * s + 1.0,
            s * s * s - 2.0 * s * s + s,
            -2.0 * s * s * s + 3.0 * s * s,
            s * s * s - s * s,
        );
        let (d00, d10, d01, d11) = (
            6.0 * s * s - 6.0 * s,
            3.0 * s * s - 4.0 * s + 1.0,
            -6.0 * s * s + 6.0 * s,
            3.0 * s * s - 2.0 * s,
        );
        let x = (0..x0.len())
            .map(|i| h00 * x0[i] + h * h10 * f0[i] + h01 * x1[i] + h * h11 * f1[i])
            .collect();
        let xd = (0..x0.len())
            .map(|i| (d00 * x0[i] + d01 * x1[i]) / h + d10 * f0[i] + d11 * f1[i])
            .collect();
        (x, xd)
    }

    /// u(t), linear between consecutive collocation points.
    pub fn control(&self, t: f64) -> Vec<f64> {
        let (k, s) = self.locate(t);
        let stride = self.stride();
        let (a, frac) = if stride == 2 {
            if s <= 0.5 {
                (2 * k, 2.0 * s)
            } else {
                (2 * k + 1, 2.0 * s - 1.0)
            }
        } else {
            (k, s)
        };
        let (u0, u1) = (&self.controls[a], &self.controls[a + 1]);
        u0.iter().zip(u1).map(|(p, q)| p + frac * (q - p)).collect()
    }

    /// Per-segment error estimate: ∫ |ẋ − f(x, u)| dt over the segment, by the two-point
    /// Gauss–like rule at its quarter points, largest component relative to (1 + max |xᵢ|).
    pub fn segment_errors(&self, phase: &dyn Phase) -> Result<Vec<f64>, EvalError> {
        let nx = self.states[0].len();
        let mut scale = vec![1.0f64; nx];
        for x in &self.states {
            for i in 0..nx {
                scale[i] = scale[i].max(1.0 + x[i].abs());
            }
        }
        let mut out = Vec::with_capacity(self.mesh.len() - 1);
        for k in 0..self.mesh.len() - 1 {
            let h = self.mesh[k + 1] - self.mesh[k];
            let mut err = vec![0.0; nx];
            for s in [0.25, 0.75] {
                let t = self.mesh[k] + s * h;
                let (x, xd) = self.state_and_rate(t);
                let u = self.control(t);
                let mut f = vec![0.0; nx];
                phase.dynamics(t, &x, &u, &mut f)?;
                for i in 0..nx {
                    err[i] += 0.5 * h * (xd[i] - f[i]).abs();
                }
            }
            out.push((0..nx).fold(0.0f64, |m, i| m.max(err[i] / scale[i])));
        }
        Ok(out)
    }
}
