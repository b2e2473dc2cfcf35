//! The grid law (paper §4): the off-orbit optimal controls interpolated over the table, as a
//! function of the deviation δz = z − z* measured at the step's lift-off and of the phase.
//!
//! u(k) = u*(k) + Σ_d [U(δz_d e_d)(k) − U(0)(k)], each axis's term interpolated through its grid
//! points: the parabola through the centre and its two neighbours between them, linear beyond
//! (held past the last point, failed points skipped). At δz = 0 it is
//! the orbit's control exactly. Within a step it is a plan, open loop; optionally an LQR
//! (`lqr.rs`) tracks the planned states X(δz) = x* + Σ_d [X_d − X(0)] with the orbit's gains.

use super::grid::FeedbackTable;
use super::lqr::TvLqr;
use super::{Clock, FeedbackLaw, LawContext, Sampled};
use crate::error::Error;
use crate::off_orbit::Orbit;

struct Axis {
    dim: usize,
    /// Offsets along the axis (ascending, the centre among them) with their samples.
    points: Vec<(f64, Sampled)>,
}

pub struct GridLaw<'a> {
    name: String,
    orbit: &'a Orbit,
    nominal: Sampled,
    centre: Sampled,
    axes: Vec<Axis>,
    tracking: Option<&'a TvLqr>,
}

impl<'a> GridLaw<'a> {
    pub fn new(
        table: &'a FeedbackTable,
        clock: &Clock,
        tracking: Option<&'a TvLqr>,
    ) -> Result<Self, Error> {
        let sampled = |index: usize| {
            table
                .point(index)
                .filter(|p| p.step.verified)
                .and_then(|p| p.step.trajectory.as_ref())
                .map(|t| Sampled::new(&t.phases, clock))
        };
        let centre = sampled(0).ok_or_else(|| {
            Error::Feedback("the table's centre point has no verified solution".into())
        })?;
        let offsets = table.grid.offsets();
        let mut axes = vec![];
        for &dim in &table.grid.dims {
            let mut points: Vec<(f64, Sampled)> = offsets
                .iter()
                .enumerate()
                .skip(1)
                .filter(|(_, o)| o[dim] != 0.0)
                .filter_map(|(k, o)| sampled(k).map(|s| (o[dim], s)))
                .collect();
            points.push((0.0, centre.clone()));
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            axes.push(Axis { dim, points });
        }
        Ok(Self {
            name: if tracking.is_some() {
                "grid + LQR".into()
            } else {
                "grid".into()
            },
            orbit: &table.orbit,
            nominal: Sampled::new(&table.orbit.trajectory.phases, clock),
            centre,
            axes,
            tracking,
        })
    }

    /// Σ_d [V_d(δ_d) − V(0)] of the samples `pick` chooses (a control or a state at the tick).
    fn correction(&self, delta: &[f64], pick: &dyn Fn(&Sampled) -> Vec<f64>) -> Vec<f64> {
        let base = pick(&self.centre);
        let mut out = vec![0.0; base.len()];
        // An axis whose every offset failed holds only the centre: no correction.
        for axis in self.axes.iter().filter(|a| a.points.len() >= 2) {
            let (d, pts) = (delta[axis.dim], &axis.points);
            // Between the centre's two neighbours: the parabola through the three, smooth at
            // δ = 0. A kink there (piecewise-linear, as first built) made the sampled-data
            // loop's own 2e-3 offset grow step after step: grid + LQR fell in step 5.
            let c = pts.iter().position(|p| p.0 == 0.0).unwrap_or(0);
            if c >= 1 && c + 1 < pts.len() && d >= pts[c - 1].0 && d <= pts[c + 1].0 {
                let (x0, x2) = (pts[c - 1].0, pts[c + 1].0);
                let l0 = d * (d - x2) / (x0 * (x0 - x2));
                let l2 = d * (d - x0) / (x2 * (x2 - x0));
                let (v0, v2) = (pick(&pts[c - 1].1), pick(&pts[c + 1].1));
                for i in 0..out.len() {
                    out[i] += l0 * (v0[i] - base[i]) + l2 * (v2[i] - base[i]);
                }
                continue;
            }
            // Beyond them (or with a neighbour missing): linear between neighbouring points.
            let j = pts.partition_point(|p| p.0 <= d).clamp(1, pts.len() - 1);
            let (a, b) = (&pts[j - 1], &pts[j]);
            let w = ((d - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
            let (va, vb) = (pick(&a.1), pick(&b.1));
            for i in 0..out.len() {
                out[i] += (1.0 - w) * va[i] + w * vb[i] - base[i];
            }
        }
        out
    }
}

impl FeedbackLaw for GridLaw<'_> {
    fn name(&self) -> &str {
        &self.name
    }
    fn control(&self, ctx: &LawContext, x: &[f64]) -> Vec<f64> {
        let delta = self.orbit.offset(ctx.z_step);
        let (ph, k) = (ctx.phase, ctx.tick);
        let du = self.correction(&delta, &|s| s.control(ph, k).to_vec());
        let mut u: Vec<f64> = self
            .nominal
            .control(ph, k)
            .iter()
            .zip(&du)
            .map(|(a, b)| a + b)
            .collect();
        if let Some(lqr) = self.tracking {
            let dx = self.correction(&delta, &|s| s.state(ph, k).to_vec());
            lqr.feedback(ctx, x, Some(&dx), &mut u);
        }
        u
    }
}
