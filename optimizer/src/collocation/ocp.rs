//! The optimal-control problem: phases with their own dynamics, meshes and bounds, boundary and
//! linkage constraints on the phases' endpoints, Lagrange and Mayer costs.

use crate::collocation::interpolation::PhaseTrajectory;
use crate::collocation::phase::{Phase, Scheme};
use crate::nlp::{EvalError, EvalResult};

/// A phase's duration: fixed, or a variable within bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Duration {
    Fixed(f64),
    Free { lower: f64, upper: f64, guess: f64 },
}

impl Duration {
    pub fn guess(self) -> f64 {
        match self {
            Duration::Fixed(t) => t,
            Duration::Free { guess, .. } => guess,
        }
    }
    pub fn is_free(self) -> bool {
        matches!(self, Duration::Free { .. })
    }
}

/// A guess as a function of normalised time τ ∈ [0, 1], returning (x, u).
pub type GuessFn = Box<dyn Fn(f64) -> (Vec<f64>, Vec<f64>)>;

/// Where the initial guess of a phase comes from.
pub enum Guess {
    /// States linear from `x0` to `xf`, controls constant `u`.
    Linear {
        x0: Vec<f64>,
        xf: Vec<f64>,
        u: Vec<f64>,
    },
    /// Any function of the normalised time τ ∈ [0, 1], returning (x, u).
    Function(GuessFn),
    /// A previous solution (possibly on another mesh or duration), interpolated at τ.
    Trajectory(PhaseTrajectory),
}

impl Guess {
    pub fn at(&self, tau: f64) -> (Vec<f64>, Vec<f64>) {
        match self {
            Guess::Linear { x0, xf, u } => (
                x0.iter().zip(xf).map(|(a, b)| a + tau * (b - a)).collect(),
                u.clone(),
            ),
            Guess::Function(f) => f(tau),
            Guess::Trajectory(t) => {
                let time = tau * t.duration;
                (t.state(time), t.control(time))
            }
        }
    }
}

/// One phase of the problem.
pub struct PhaseSpec<'a> {
    pub phase: &'a dyn Phase,
    /// Segment boundaries in normalised time, 0 = τ₀ < τ₁ < … < τ_N = 1.
    pub mesh: Vec<f64>,
    pub duration: Duration,
    pub scheme: Scheme,
    /// DIRCOL's piecewise-linear controls: u at a midpoint is the mean of its nodes'.
    pub linear_midpoint_controls: bool,
    pub state_bounds: (Vec<f64>, Vec<f64>),
    pub control_bounds: (Vec<f64>, Vec<f64>),
    pub guess: Guess,
    /// Path rows not imposed at the phase's first and last points (default none): those the
    /// boundary conditions fix there (e.g. a foot height that a touch-down condition sets to
    /// zero).
    pub interior_only_rows: Vec<usize>,
    /// Raises the path constraints' lower bounds at chosen points: called with each point's
    /// normalised time τ ∈ [0, 1] and its lower bounds (e.g. a swing foot's clearance at
    /// mid-swing).
    pub path_lower_bound: Option<PointBound<'a>>,
}

/// See [`PhaseSpec::path_lower_bound`].
pub type PointBound<'a> = Box<dyn Fn(f64, &mut [f64]) + 'a>;

impl<'a> PhaseSpec<'a> {
    /// A phase on a uniform mesh of `segments`, unbounded states and controls, zero guess.
    pub fn new(phase: &'a dyn Phase, segments: usize, duration: Duration) -> Self {
        let (nx, nu) = (phase.num_states(), phase.num_controls());
        Self {
            phase,
            mesh: uniform_mesh(segments),
            duration,
            scheme: Scheme::HermiteSimpson,
            linear_midpoint_controls: false,
            state_bounds: (vec![f64::NEG_INFINITY; nx], vec![f64::INFINITY; nx]),
            control_bounds: (vec![f64::NEG_INFINITY; nu], vec![f64::INFINITY; nu]),
            guess: Guess::Linear {
                x0: vec![0.0; nx],
                xf: vec![0.0; nx],
                u: vec![0.0; nu],
            },
            interior_only_rows: Vec::new(),
            path_lower_bound: None,
        }
    }
    pub fn scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }
    pub fn state_bounds(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.state_bounds = (lower, upper);
        self
    }
    pub fn control_bounds(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.control_bounds = (lower, upper);
        self
    }
    pub fn guess(mut self, guess: Guess) -> Self {
        self.guess = guess;
        self
    }
    pub fn mesh(mut self, mesh: Vec<f64>) -> Self {
        self.mesh = mesh;
        self
    }
    pub fn linear_midpoint_controls(mut self, on: bool) -> Self {
        self.linear_midpoint_controls = on;
        self
    }
    /// Leaves the path rows `rows` out at the phase's first and last points.
    pub fn interior_only(mut self, rows: impl IntoIterator<Item = usize>) -> Self {
        self.interior_only_rows = rows.into_iter().collect();
        self
    }
    pub fn path_lower_bound(mut self, f: impl Fn(f64, &mut [f64]) + 'a) -> Self {
        self.path_lower_bound = Some(Box::new(f));
        self
    }
}

pub fn uniform_mesh(segments: usize) -> Vec<f64> {
    (0..=segments).map(|k| k as f64 / segments as f64).collect()
}

/// The endpoint data boundary functions see, per phase: x(0), u(0), x(T), u(T), T.
#[derive(Debug, Clone)]
pub struct Endpoints {
    pub(crate) data: Vec<f64>,
    pub(crate) offsets: Vec<usize>,
    pub(crate) dims: Vec<(usize, usize)>,
}

impl Endpoints {
    fn part(&self, phase: usize, which: usize) -> &[f64] {
        let (nx, nu) = self.dims[phase];
        let o = self.offsets[phase];
        let (start, len) = match which {
            0 => (0, nx),
            1 => (nx, nu),
            2 => (nx + nu, nx),
            _ => (2 * nx + nu, nu),
        };
        &self.data[o + start..o + start + len]
    }
    pub fn initial_state(&self, phase: usize) -> &[f64] {
        self.part(phase, 0)
    }
    pub fn initial_control(&self, phase: usize) -> &[f64] {
        self.part(phase, 1)
    }
    pub fn final_state(&self, phase: usize) -> &[f64] {
        self.part(phase, 2)
    }
    pub fn final_control(&self, phase: usize) -> &[f64] {
        self.part(phase, 3)
    }
    pub fn duration(&self, phase: usize) -> f64 {
        let (nx, nu) = self.dims[phase];
        self.data[self.offsets[phase] + 2 * (nx + nu)]
    }
    /// All endpoint data as one vector (the layout boundary Jacobians use).
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }
    /// Index in [`Endpoints::as_slice`] of x(0), u(0), x(T), u(T) component `k` or T.
    pub fn index(&self, phase: usize, which: EndpointPart, k: usize) -> usize {
        let (nx, nu) = self.dims[phase];
        self.offsets[phase]
            + match which {
                EndpointPart::InitialState => k,
                EndpointPart::InitialControl => nx + k,
                EndpointPart::FinalState => nx + nu + k,
                EndpointPart::FinalControl => 2 * nx + nu + k,
                EndpointPart::Duration => 2 * (nx + nu),
            }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndpointPart {
    InitialState,
    InitialControl,
    FinalState,
    FinalControl,
    Duration,
}

/// Boundary and linkage constraints b_L ≤ b(endpoints) ≤ b_U (equal bounds: equalities).
pub trait Boundary {
    fn num_constraints(&self) -> usize;
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult;
    /// Dense row-major Jacobian (rows × endpoint length). Default: central differences.
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        let rows = self.num_constraints();
        let len = e.data.len();
        let mut ep = e.clone();
        let (mut bp, mut bm) = (vec![0.0; rows], vec![0.0; rows]);
        for j in 0..len {
            let v = e.data[j];
            let h = 1e-6 * v.abs().max(1.0);
            ep.data[j] = v + h;
            self.eval(&ep, &mut bp)?;
            ep.data[j] = v - h;
            self.eval(&ep, &mut bm)?;
            ep.data[j] = v;
            for i in 0..rows {
                jac[i * len + j] = (bp[i] - bm[i]) / (2.0 * h);
            }
        }
        Ok(())
    }
}

/// Boundary constraints from a closure, with finite-difference Jacobian.
pub struct FnBoundary<F: Fn(&Endpoints, &mut [f64]) -> EvalResult> {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
    pub f: F,
}

impl<F: Fn(&Endpoints, &mut [f64]) -> EvalResult> Boundary for FnBoundary<F> {
    fn num_constraints(&self) -> usize {
        self.lower.len()
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.copy_from_slice(&self.lower);
        upper.copy_from_slice(&self.upper);
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        (self.f)(e, out)
    }
}

/// Equality boundary constraints b(e) = 0 from a closure.
pub fn equalities<F: Fn(&Endpoints, &mut [f64]) -> EvalResult>(rows: usize, f: F) -> FnBoundary<F> {
    FnBoundary {
        lower: vec![0.0; rows],
        upper: vec![0.0; rows],
        f,
    }
}

/// The multi-phase problem.
pub struct Ocp<'a> {
    pub phases: Vec<PhaseSpec<'a>>,
    pub boundaries: Vec<&'a dyn Boundary>,
    /// Mayer term M(endpoints) (gradient and Hessian by central differences).
    pub mayer: Option<&'a dyn Fn(&Endpoints) -> f64>,
}

impl<'a> Ocp<'a> {
    pub fn new(phases: Vec<PhaseSpec<'a>>) -> Self {
        Self {
            phases,
            boundaries: Vec::new(),
            mayer: None,
        }
    }
    pub fn boundary(mut self, b: &'a dyn Boundary) -> Self {
        self.boundaries.push(b);
        self
    }
    pub fn mayer(mut self, m: &'a dyn Fn(&Endpoints) -> f64) -> Self {
        self.mayer = Some(m);
        self
    }

    /// Checks dimensions and meshes; the message names the phase and what is wrong.
    pub fn validate(&self) -> Result<(), EvalError> {
        for (i, p) in self.phases.iter().enumerate() {
            let (nx, nu) = (p.phase.num_states(), p.phase.num_controls());
            let bad = |what: String| Err(EvalError(format!("phase {i}: {what}")));
            if p.mesh.len() < 2 || p.mesh[0] != 0.0 || *p.mesh.last().unwrap() != 1.0 {
                return bad("mesh must run from 0 to 1 with at least one segment".into());
            }
            if p.mesh
                .windows(2)
                .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            {
                return bad("mesh points must increase strictly".into());
            }
            if p.state_bounds.0.len() != nx || p.state_bounds.1.len() != nx {
                return bad(format!("state bounds need {nx} entries"));
            }
            if p.control_bounds.0.len() != nu || p.control_bounds.1.len() != nu {
                return bad(format!("control bounds need {nu} entries"));
            }
            match p.duration {
                Duration::Fixed(t) if !(t > 0.0 && t.is_finite()) => {
                    return bad(format!("fixed duration {t} must be positive"))
                }
                Duration::Free {
                    lower,
                    upper,
                    guess,
                } if !(lower > 0.0 && lower <= guess && guess <= upper) => {
                    return bad(format!(
                    "free duration needs 0 < lower ≤ guess ≤ upper (got {lower}, {guess}, {upper})"
                ))
                }
                _ => {}
            }
        }
        Ok(())
    }
}
