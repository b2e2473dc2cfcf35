//! The step-to-step (Poincaré) map at lift-off, z_{k+1} = P(z_k), of the simulated closed loop,
//! and its Jacobian by central differences: eigenvalues inside the unit circle mean the gait
//! is orbitally stable under the law (to first order). Independent of the LQR's linearisation:
//! it integrates the nonlinear hybrid system, impacts and touch-down timing included.

use super::simulation::{simulate, SimOptions};
use super::{Clock, FeedbackLaw};
use crate::error::Error;
use crate::off_orbit::Orbit;
use crate::options::GaitOptions;
use crate::robot::Robot;
use nalgebra::{Complex, DMatrix};

/// Difference steps for a section of `dim` coordinates: 1e-5 on the angles, 1e-4 on the
/// rates, 1e-5 on the feet's separation.
pub fn steps(dim: usize) -> Vec<f64> {
    let m = (dim - 1) / 2;
    (0..dim)
        .map(|k| if k >= m && k < 2 * m { 1e-4 } else { 1e-5 })
        .collect()
}

/// ∂P/∂z at `z` (square, of z's dimension), or why a simulated step failed.
pub fn step_map_jacobian(
    plant: &dyn Robot,
    o: &GaitOptions,
    orbit: &Orbit,
    clock: &Clock,
    law: &dyn FeedbackLaw,
    z: &[f64],
) -> Result<DMatrix<f64>, Error> {
    let step = |z: Vec<f64>| -> Result<Vec<f64>, Error> {
        let sim = SimOptions {
            steps: 1,
            start: z,
            push: None,
            tolerance: 1e-11,
            record: false,
        };
        let r = simulate(plant, o, orbit, clock, law, &sim);
        match (&r.outcome, r.steps.first()) {
            (super::simulation::Outcome::Walked, Some(s)) => Ok(s.z_end.clone()),
            (outcome, _) => Err(Error::Feedback(format!(
                "a step of the difference quotient fails: {outcome:?}"
            ))),
        }
    };
    let dim = z.len();
    let h = steps(dim);
    let mut j = DMatrix::zeros(dim, dim);
    for c in 0..dim {
        let (mut zp, mut zm) = (z.to_vec(), z.to_vec());
        zp[c] += h[c];
        zm[c] -= h[c];
        let (p, m) = (step(zp)?, step(zm)?);
        for r in 0..dim {
            j[(r, c)] = (p[r] - m[r]) / (2.0 * h[c]);
        }
    }
    Ok(j)
}

/// Eigenvalues of the step map's Jacobian at the orbit, largest modulus first.
pub fn multipliers(
    plant: &dyn Robot,
    o: &GaitOptions,
    orbit: &Orbit,
    clock: &Clock,
    law: &dyn FeedbackLaw,
) -> Result<Vec<Complex<f64>>, String> {
    let j = step_map_jacobian(plant, o, orbit, clock, law, &orbit.section)?;
    Ok(super::lqr::sorted_eigenvalues(j))
}
