//! The table a grid law is built from: off-orbit optimal steps (`off_orbit.rs`) from section
//! states around the orbit's z*, solved in parallel (rayon), each verified like the gait.
//! Failures are kept with their status. A table can be built in shards (`--shard I/N`: the
//! points whose index is I mod N) on separate machines and merged; the merge checks that the
//! shards describe the same problem and together hold every point once.
//!
//! The grid is a star: along each chosen coordinate of z, `points` offsets on each side up to
//! the coordinate's radius, plus the centre. A law interpolates along each axis and adds the
//! axes' corrections (first-order accurate in the deviation, like a gain; exact on the axes).

use crate::error::Error;
use crate::off_orbit::{section_dim, section_names, solve_off_orbit, OffOrbitStep, Orbit};
use crate::options::GaitOptions;
use crate::robot::Robot;
use rayon::prelude::*;

pub const FORMAT: &str = "biped-feedback-table";
pub const VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridSpec {
    /// Coordinates of z perturbed (indices into the section's coordinates).
    pub dims: Vec<usize>,
    /// Offsets on each side of the centre, per coordinate.
    pub points: usize,
    /// Largest offset per section coordinate (one for each of them).
    pub radius: Vec<f64>,
}

impl GridSpec {
    /// Every coordinate of the robot's section, two points a side: 0.02 rad on the joint
    /// angles, 0.1 rad/s on their rates, 1 cm on the feet's separation.
    pub fn for_robot(robot: &dyn Robot) -> Self {
        let dim = section_dim(robot);
        let m = (dim - 1) / 2;
        let mut radius = vec![0.02; m];
        radius.extend(vec![0.1; m]);
        radius.push(0.01);
        Self {
            dims: (0..dim).collect(),
            points: 2,
            radius,
        }
    }

    /// The spec fits a section of `dim` coordinates.
    pub fn validate(&self, dim: usize) -> Result<(), Error> {
        if self.radius.len() != dim {
            return Err(Error::Feedback(format!(
                "the grid needs a radius for each of the {dim} section coordinates (got {})",
                self.radius.len()
            )));
        }
        if let Some(r) = self.radius.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
            return Err(Error::Feedback(format!(
                "grid radii must be positive and finite (got {r})"
            )));
        }
        if let Some(d) = self.dims.iter().find(|&&d| d >= dim) {
            return Err(Error::Feedback(format!(
                "grid coordinate {d} does not exist (0..{dim})"
            )));
        }
        if self.points == 0 || self.points > 50 {
            return Err(Error::Feedback(format!(
                "points per side must lie in 1..=50 (got {})",
                self.points
            )));
        }
        Ok(())
    }

    /// Every point's offset from z*: the centre first, then each axis from −r to r.
    pub fn offsets(&self) -> Vec<Vec<f64>> {
        let dim = self.radius.len();
        let mut out = vec![vec![0.0; dim]];
        for &d in &self.dims {
            let n = self.points as i64;
            for k in (-n..=n).filter(|&k| k != 0) {
                let mut o = vec![0.0; dim];
                o[d] = self.radius[d] * k as f64 / n as f64;
                out.push(o);
            }
        }
        out
    }
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct GridPoint {
    pub index: usize,
    pub offset: Vec<f64>,
    pub step: OffOrbitStep,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FeedbackTable {
    pub format: String,
    pub version: u32,
    pub model: String,
    /// The gait options the orbit and the steps were solved with.
    pub design: serde_json::Value,
    pub orbit: Orbit,
    pub grid: GridSpec,
    pub coordinates: Vec<String>,
    /// (I, N) of a shard; none for a whole table.
    pub shard: Option<[usize; 2]>,
    pub points: Vec<GridPoint>,
}

impl FeedbackTable {
    /// The step at the centre and along each axis, by offset index.
    pub fn point(&self, index: usize) -> Option<&GridPoint> {
        self.points.iter().find(|p| p.index == index)
    }

    pub fn verified(&self) -> usize {
        self.points.iter().filter(|p| p.step.verified).count()
    }

    /// Reads a table, checking its format and version.
    pub fn from_json(text: &str, file: &str) -> Result<Self, Error> {
        let t: Self = serde_json::from_str(text).map_err(|e| {
            Error::Feedback({
                format!(
                    "{file}:{}:{}: not a feedback table: {e}",
                    e.line(),
                    e.column()
                )
            })
        })?;
        if t.format != FORMAT || t.version != VERSION {
            return Err(Error::Feedback(format!(
                "{file}: format {} version {} (this build reads {FORMAT} version {VERSION})",
                t.format, t.version
            )));
        }
        Ok(t)
    }
}

/// Solves the grid's points (those of the shard (I, N) if given) in parallel; `progress` is
/// called as each finishes.
pub fn build(
    robot: &dyn Robot,
    design: &GaitOptions,
    orbit: &Orbit,
    grid: &GridSpec,
    shard: Option<[usize; 2]>,
    progress: &(dyn Fn(&GridPoint) + Sync),
) -> Result<FeedbackTable, Error> {
    grid.validate(section_dim(robot))?;
    if let Some([i, n]) = shard {
        if n == 0 || i >= n {
            return Err(Error::Feedback(format!("shard {i}/{n}: need 0 ≤ I < N")));
        }
    }
    let offsets = grid.offsets();
    let mine: Vec<usize> = (0..offsets.len())
        .filter(|k| shard.is_none_or(|[i, n]| k % n == i))
        .collect();
    let mut points: Vec<GridPoint> = mine
        .par_iter()
        .map(|&index| {
            let z: Vec<f64> = orbit
                .section
                .iter()
                .zip(&offsets[index])
                .map(|(a, b)| a + b)
                .collect();
            let point = GridPoint {
                index,
                offset: offsets[index].clone(),
                step: solve_off_orbit(robot, design, orbit, &z),
            };
            progress(&point);
            point
        })
        .collect();
    points.sort_by_key(|p| p.index);
    Ok(FeedbackTable {
        format: FORMAT.into(),
        version: VERSION,
        model: robot.name().into(),
        design: serde_json::to_value(design).map_err(|e| Error::Feedback(e.to_string()))?,
        orbit: orbit.clone(),
        grid: grid.clone(),
        coordinates: section_names(robot),
        shard,
        points,
    })
}

/// One table from shards of the same problem, each point exactly once.
pub fn merge(shards: Vec<(String, FeedbackTable)>) -> Result<FeedbackTable, Error> {
    let mut it = shards.into_iter();
    let (first_name, mut out) = it
        .next()
        .ok_or_else(|| Error::Feedback("nothing to merge".into()))?;
    let mut seen: std::collections::BTreeMap<usize, String> = out
        .points
        .iter()
        .map(|p| (p.index, first_name.clone()))
        .collect();
    for (name, t) in it {
        let same = t.model == out.model
            && t.design == out.design
            && t.grid == out.grid
            && t.orbit == out.orbit;
        if !same {
            return Err(Error::Feedback(format!(
                "{name}: not a shard of the same problem as {first_name} (model, design options, grid or orbit differ)"
            )));
        }
        for p in t.points {
            if let Some(other) = seen.insert(p.index, name.clone()) {
                return Err(Error::Feedback(format!(
                    "grid point {} is in both {other} and {name}",
                    p.index
                )));
            }
            out.points.push(p);
        }
    }
    let total = out.grid.offsets().len();
    let missing: Vec<usize> = (0..total).filter(|k| !seen.contains_key(k)).collect();
    if !missing.is_empty() {
        return Err(Error::Feedback(format!(
            "the shards miss {} of {total} grid points (first: {:?})",
            missing.len(),
            &missing[..missing.len().min(10)]
        )));
    }
    out.points.sort_by_key(|p| p.index);
    out.shard = None;
    Ok(out)
}
