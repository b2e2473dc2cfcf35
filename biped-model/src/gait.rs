//! The periodic minimum-energy gait (paper §5): one half step = single support (phase 1),
//! touch-down impact, double support (phase 2) until the rear foot lifts off; then the legs swap
//! roles and the state and control, relabelled, must equal those at the start (symmetric
//! periodicity). Cost ∫‖u‖² dt (paper eq. 9), transcribed by Hermite–Simpson collocation.

use crate::collision::Touchdown;
use crate::double_support::DoubleSupport;
use crate::leg_swap::{apply, inverse_transpose};
use crate::robot::{Foot, Robot};
use crate::single_support::SingleSupport;
use optimizer::collocation::ocp::{Boundary, EndpointPart, Endpoints};
use optimizer::collocation::{Duration, Guess, Ocp, PhaseSpec, Trajectory, Transcription};
use optimizer::{solve, EvalResult, SolveResult, SqpOptions};

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum KneeConstraint {
    /// Knees bend the human way (stance q₂ ≥ 0, swing q₅ ≤ 0 in the five-link coordinates).
    Human,
    Free,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct GaitOptions {
    /// Distance the body advances in one half step = feet separation at the collision [m].
    pub step_length: f64,
    /// Half-step duration [s].
    pub duration: f64,
    /// Fraction of the half step in double support, in (0, 1).
    pub double_support: f64,
    /// Actuate the stance ankle (the YAML's choice otherwise; the five-link default is passive).
    pub ankle_actuated: bool,
    pub friction: f64,
    pub torque_limit: Option<f64>,
    pub knees: KneeConstraint,
    /// Impose the leg-swapped control at the end equal to the start (the paper's pointwise form).
    pub control_periodicity: bool,
    pub single_support_segments: usize,
    pub double_support_segments: usize,
    #[serde(skip)]
    pub sqp: SqpOptions,
}

impl Default for GaitOptions {
    fn default() -> Self {
        Self {
            step_length: 0.5,
            duration: 1.0,
            double_support: 0.15,
            ankle_actuated: false,
            friction: 0.8,
            torque_limit: None,
            knees: KneeConstraint::Human,
            control_periodicity: true,
            single_support_segments: 20,
            double_support_segments: 5,
            sqp: SqpOptions::default(),
        }
    }
}

/// Rows: A q(T₂) − q(0) = 0, A q̇(T₂) − q̇(0) = 0 and, optionally, S u(T₂) − u(0) = 0 with S the
/// actuated block of A⁻ᵀ.
pub struct Periodicity {
    pub swap: Vec<f64>,
    pub control_swap: Vec<f64>,
    pub nq: usize,
    pub nu: usize,
    pub controls: bool,
    pub first: usize,
    pub last: usize,
}

impl Boundary for Periodicity {
    fn num_constraints(&self) -> usize {
        2 * self.nq + if self.controls { self.nu } else { 0 }
    }
    fn bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = 0.0);
    }
    fn eval(&self, e: &Endpoints, out: &mut [f64]) -> EvalResult {
        let nq = self.nq;
        let (xe, x0) = (e.final_state(self.last), e.initial_state(self.first));
        let q = apply(&self.swap, &xe[..nq]);
        let qd = apply(&self.swap, &xe[nq..]);
        for i in 0..nq {
            out[i] = q[i] - x0[i];
            out[nq + i] = qd[i] - x0[nq + i];
        }
        if self.controls {
            let ue = apply(&self.control_swap, e.final_control(self.last));
            let u0 = e.initial_control(self.first);
            for k in 0..self.nu {
                out[2 * nq + k] = ue[k] - u0[k];
            }
        }
        Ok(())
    }
    fn jacobian(&self, e: &Endpoints, jac: &mut [f64]) -> EvalResult {
        let (nq, nu) = (self.nq, self.nu);
        let len = e.as_slice().len();
        jac.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..2 * nq {
            jac[i * len + e.index(self.first, EndpointPart::InitialState, i)] = -1.0;
            let (block, r) = (i / nq, i % nq);
            for j in 0..nq {
                jac[i * len + e.index(self.last, EndpointPart::FinalState, block * nq + j)] = self.swap[r * nq + j];
            }
        }
        if self.controls {
            for k in 0..nu {
                let row = 2 * nq + k;
                jac[row * len + e.index(self.first, EndpointPart::InitialControl, k)] = -1.0;
                for j in 0..nu {
                    jac[row * len + e.index(self.last, EndpointPart::FinalControl, j)] = self.control_swap[k * nu + j];
                }
            }
        }
        Ok(())
    }
}

/// A pose with the stance foot at the origin and the swing foot at `target`, by damped
/// Gauss–Newton from `q` (minimum-norm corrections).
pub fn place_swing_foot(robot: &dyn Robot, mut q: Vec<f64>, target: [f64; 2]) -> Vec<f64> {
    let nq = q.len();
    for _ in 0..100 {
        let p = robot.foot_position(&q, Foot::Swing);
        let r = [p[0] - target[0], p[1] - target[1]];
        if r[0].abs().max(r[1].abs()) < 1e-12 {
            break;
        }
        let j = robot.foot_jacobian(&q, Foot::Swing);
        // Δq = −Jᵀ (J Jᵀ + εI)⁻¹ r
        let mut jjt = [[0.0; 2]; 2];
        for a in 0..2 {
            for b in 0..2 {
                jjt[a][b] = (0..nq).map(|k| j[a * nq + k] * j[b * nq + k]).sum::<f64>() + if a == b { 1e-9 } else { 0.0 };
            }
        }
        let det = jjt[0][0] * jjt[1][1] - jjt[0][1] * jjt[1][0];
        let w = [(jjt[1][1] * r[0] - jjt[0][1] * r[1]) / det, (-jjt[1][0] * r[0] + jjt[0][0] * r[1]) / det];
        for k in 0..nq {
            q[k] -= j[k] * w[0] + j[nq + k] * w[1];
        }
    }
    q
}

pub struct GaitSolution {
    pub result: SolveResult,
    pub trajectory: Trajectory,
    pub cost: f64,
    pub actuated: Vec<usize>,
    pub phase_durations: [f64; 2],
}

/// Checks the parameters; the message says which one is wrong and why.
pub fn validate(robot: &dyn Robot, o: &GaitOptions) -> Result<(), String> {
    let leg = robot.leg_length();
    if !(o.step_length > 0.0 && o.step_length.is_finite()) {
        return Err(format!("step length must be positive (got {})", o.step_length));
    }
    if o.step_length >= 1.8 * leg {
        return Err(format!(
            "step length {} m is out of reach: the feet can be at most {:.3} m apart (legs {leg} m, \
             knees slightly bent)",
            o.step_length,
            1.8 * leg
        ));
    }
    if !(o.duration > 0.0 && o.duration.is_finite()) {
        return Err(format!("half-step duration must be positive (got {})", o.duration));
    }
    if !(o.double_support > 0.0 && o.double_support < 1.0) {
        return Err(format!(
            "double-support fraction must lie in (0, 1) (got {}); an instantaneous double support is not supported yet",
            o.double_support
        ));
    }
    if !(o.friction > 0.0) {
        return Err(format!("friction coefficient must be positive (got {})", o.friction));
    }
    if o.single_support_segments < 2 || o.double_support_segments < 1 {
        return Err("need at least 2 single-support and 1 double-support segments".into());
    }
    Ok(())
}

/// Solves for the periodic gait from a naive guess (poses placed by inverse kinematics,
/// joint angles interpolated linearly, zero torques).
pub fn solve_gait(robot: &dyn Robot, o: &GaitOptions) -> Result<GaitSolution, String> {
    validate(robot, o)?;
    let nq = robot.nq();
    let mut act = robot.actuated();
    if o.ankle_actuated {
        act[0] = true;
    }
    let actuated: Vec<usize> = (0..nq).filter(|&j| act[j]).collect();
    let nu = actuated.len();
    let swap = robot.leg_swap();
    let swap_t = inverse_transpose(&swap, nq);
    let control_swap: Vec<f64> = actuated
        .iter()
        .flat_map(|&i| actuated.iter().map(move |&j| (i, j)))
        .map(|(i, j)| swap_t[i * nq + j])
        .collect();

    let ss = SingleSupport::new(robot, actuated.clone());
    let ds = DoubleSupport { robot, actuated: actuated.clone(), friction: o.friction };
    let t1 = (1.0 - o.double_support) * o.duration;
    let t2 = o.double_support * o.duration;

    // Naive guess: start pose (swing foot behind), collision pose (swing foot ahead), and the
    // end of double support = the start pose relabelled.
    let bent = {
        let mut q = vec![0.0; nq];
        if nq == 5 {
            q = vec![0.0, 0.2, -0.2, 0.0, -0.2];
        }
        q
    };
    let q_start = place_swing_foot(robot, bent.clone(), [-o.step_length, 0.0]);
    let q_coll = place_swing_foot(robot, bent, [o.step_length, 0.0]);
    let q_end = apply(&swap, &q_start); // A is an involution for a symmetric biped
    let linear = |a: &[f64], b: &[f64], t: f64| -> Guess {
        let rate: Vec<f64> = a.iter().zip(b).map(|(x, y)| (y - x) / t).collect();
        let x0: Vec<f64> = a.iter().chain(&rate).copied().collect();
        let xf: Vec<f64> = b.iter().chain(&rate).copied().collect();
        Guess::Linear { x0, xf, u: vec![0.0; nu] }
    };

    let (mut lo, mut hi) = (vec![-std::f64::consts::PI; 2 * nq], vec![std::f64::consts::PI; 2 * nq]);
    for i in nq..2 * nq {
        lo[i] = -30.0;
        hi[i] = 30.0;
    }
    if o.knees == KneeConstraint::Human && nq == 5 {
        lo[1] = 0.0;
        hi[4] = 0.0;
    }
    let lim = o.torque_limit.unwrap_or(f64::INFINITY);
    let phases = vec![
        PhaseSpec::new(&ss, o.single_support_segments, Duration::Fixed(t1))
            .state_bounds(lo.clone(), hi.clone())
            .control_bounds(vec![-lim; nu], vec![lim; nu])
            .guess(linear(&q_start, &q_coll, t1)),
        PhaseSpec::new(&ds, o.double_support_segments, Duration::Fixed(t2))
            .state_bounds(lo, hi)
            .control_bounds(vec![-lim; nu], vec![lim; nu])
            .guess(linear(&q_coll, &q_end, t2)),
    ];
    let touchdown = Touchdown { robot, step_length: o.step_length, friction: o.friction, before: 0, after: 1 };
    let periodic = Periodicity { swap, control_swap, nq, nu, controls: o.control_periodicity, first: 0, last: 1 };
    let ocp = Ocp::new(phases).boundary(&touchdown).boundary(&periodic);
    let tr = Transcription::new(&ocp).map_err(|e| e.to_string())?;
    let mut sqp = o.sqp.clone();
    sqp.derivative_test |= std::env::var_os("BIPED_DERIVATIVE_TEST").is_some();
    let result = solve(&tr, &sqp);
    if !result.status.is_success() && o.sqp.print_level > 0 {
        for (name, v) in optimizer::sqp::worst_violations(&tr, &result.x, 8) {
            println!("  violated: {name} by {v:.3e}");
        }
        if std::env::var_os("BIPED_DEBUG").is_some() {
            let last = tr.point_variable(0, tr.num_points(0) - 1);
            let first = tr.point_variable(1, 0);
            println!("  q_SS(T) = {:?}\n  q_DS(0) = {:?}", &result.x[last..last + 2 * nq], &result.x[first..first + 2 * nq]);
            let s0 = tr.point_variable(0, 0);
            let e1 = tr.point_variable(1, tr.num_points(1) - 1);
            println!("  x_SS(0) = {:?}\n  x_DS(T) = {:?}", &result.x[s0..s0 + 2 * nq + nu], &result.x[e1..e1 + 2 * nq + nu]);
        }
    }
    let trajectory = tr.trajectory(&result.x).map_err(|e| e.to_string())?;
    Ok(GaitSolution {
        cost: result.objective,
        result,
        trajectory,
        actuated,
        phase_durations: [t1, t2],
    })
}
