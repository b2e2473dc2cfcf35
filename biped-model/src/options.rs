//! The walking problem as a user states it: the paper's three parameters (step length, half-step
//! duration, double-support fraction), the robot's limits, the starting grid, and the
//! tolerances a gait must meet to be called verified.

use crate::error::Error;
use crate::robot::Robot;
use optimizer::SolverOptions;

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum KneeConstraint {
    /// The model's joint ranges hold (its `limits`; in `five_link_biped.yaml` the knees bend the
    /// human way: stance q₂ ≥ 0, swing q₅ ≤ 0) — state bounds, and path rows for the dependent
    /// joints of the reduced double support.
    Human,
    /// The joints' ranges are ignored.
    Free,
}

/// What the verification (`verification.rs`) accepts. Forces are checked against a floor of
/// `force` × body weight, impulses against `force` × body mass × 1 m/s.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Tolerances {
    /// Largest one-segment error of the independent re-integration (relative to 1 + |x|).
    pub segment_error: f64,
    /// Deepest the swing foot may dip below the ground between collocation points [m].
    pub penetration: f64,
    /// Relative slack of the friction cone: |F_x| ≤ μ F_y (1 + cone) + floor.
    pub cone: f64,
    /// Absolute floor of forces and impulses, as a fraction of body weight (resp. momentum at
    /// 1 m/s).
    pub force: f64,
    /// Boundary conditions (impact map, periodicity, touch-down position) re-applied.
    pub boundary: f64,
    /// Held front foot's drift from (L, 0) in double support [m].
    pub foot_drift: f64,
    /// Signs of the touch-down and lift-off velocities [m/s] and the lift-off acceleration
    /// [m/s²].
    pub kinematic: f64,
    /// Relative slack of the joint-speed and touch-down-speed limits and knee bounds (rad).
    pub limits: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            segment_error: 1e-3,
            penetration: 1e-3,
            cone: 0.01,
            force: 1e-3,
            boundary: 1e-6,
            foot_drift: 1e-3,
            kinematic: 1e-4,
            limits: 0.01,
        }
    }
}

/// How each naive start reaches the problem (`solve.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum StartStrategy {
    /// Solve the full problem from the naive gait.
    Direct,
    /// Solve with the contact conditions relaxed first, then the full problem from there.
    Continuation,
    /// Both, for every start: the cheapest verified outcome wins.
    Both,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct GaitOptions {
    /// Distance the body advances in one half step = feet separation at the collision [m].
    pub step_length: f64,
    /// Half-step duration [s].
    pub duration: f64,
    /// Fraction of the half step in double support, in [0, 1); 0 is an instantaneous double
    /// support (the impact of the free robot with the front foot, the rear foot leaving).
    pub double_support: f64,
    /// Actuate the stance ankle (the YAML's choice otherwise; the five-link default is passive).
    pub ankle_actuated: bool,
    pub friction: f64,
    pub torque_limit: Option<f64>,
    pub knees: KneeConstraint,
    /// Impose the leg-swapped control at the end equal to the start (the paper's pointwise form).
    pub control_periodicity: bool,
    /// Minimum swing-foot height at mid-swing [m] (0: only never below the ground), imposed on
    /// the collocation points of the segment(s) at mid-swing.
    pub clearance: f64,
    /// Bound on every joint speed |q̇ᵢ| [rad/s].
    pub max_joint_speed: f64,
    /// Bound on the landing foot's speed just before touch-down [m/s] (∞: none).
    #[serde(with = "extended_real")]
    pub max_touchdown_speed: f64,
    /// Least downward speed of the landing foot just before touch-down [m/s]. The optimum
    /// without it lands grazing (v_y⁻ = 0): the touch-down time is then infinitely sensitive
    /// to a perturbation, and a feedback law needs a definite landing (`feedback/lqr.rs`).
    pub min_touchdown_descent: f64,
    /// Least normal force of the landed (front) foot in double support [N]. The optimum
    /// without it unloads that foot to nothing for an instant before lift-off: no margin for a
    /// perturbed robot.
    pub min_front_force: f64,
    /// Least normal impulse on the rear foot at touch-down [N s], when it stays on the ground.
    /// The optimum loads it barely (its impulse sits on the cone with Λ_y ≈ 0.5 N s): a
    /// perturbation of millimetres then asks it for more friction than the ground has.
    pub min_rear_impulse: f64,
    /// The starting grid: collocation segments of single and double support.
    pub single_support_segments: usize,
    pub double_support_segments: usize,
    /// Rounds of mesh refinement when the verification fails.
    pub refinements: usize,
    pub tolerances: Tolerances,
    /// How the starts reach the problem.
    pub strategy: StartStrategy,
    /// Leave out the conditions a pinned stance foot hides (its reaction's cone in single
    /// support, the rear impulse, the approach and lift-off signs): the problem as it was posed
    /// before they were found missing. Not a gait a robot can walk; a continuation's first
    /// stage (`solve.rs`).
    pub relaxed_contacts: bool,
    /// Double support by the Reduced Dynamics Algorithm (paper §3, 3 coordinates integrated)
    /// instead of the full DAE (5 coordinates, the constraint held at the acceleration level).
    pub reduced_double_support: bool,
    #[serde(skip)]
    pub solver: SolverOptions,
}

impl GaitOptions {
    /// Durations of single and double support.
    pub fn phase_durations(&self) -> [f64; 2] {
        let single = (1.0 - self.double_support) * self.duration;
        [single, self.duration - single]
    }

    /// Double support as an instant: one phase, the impact of the free robot.
    pub fn instantaneous_double_support(&self) -> bool {
        self.double_support == 0.0
    }

    /// Phases of the half step (1 or 2).
    pub fn num_phases(&self) -> usize {
        if self.instantaneous_double_support() {
            1
        } else {
            2
        }
    }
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
            clearance: 0.0,
            max_joint_speed: 30.0,
            max_touchdown_speed: f64::INFINITY,
            min_touchdown_descent: 0.0,
            min_front_force: 0.0,
            min_rear_impulse: 0.0,
            single_support_segments: 20,
            double_support_segments: 5,
            refinements: 4,
            tolerances: Tolerances::default(),
            strategy: StartStrategy::Continuation,
            relaxed_contacts: false,
            reduced_double_support: true,
            // One factorisation per iteration instead of the SQP's ~15: 5–20× faster here
            // (docs/benchmarks.md); the SQP stays available and is cross-checked in the tests.
            // The constraints to 1e-11 (scaled): the SQP's final Newton steps reach that
            // anyway, and the verification re-applies the collision map to this accuracy.
            solver: SolverOptions {
                algorithm: optimizer::Algorithm::InteriorPoint,
                tol_primal: 1e-11,
                ..SolverOptions::default()
            },
        }
    }
}

/// Checks the parameters; the message says which one is wrong and why.
pub fn validate(robot: &dyn Robot, o: &GaitOptions) -> Result<(), Error> {
    let leg = robot.leg_length();
    let positive = |name: &str, v: f64| {
        if v > 0.0 && v.is_finite() {
            Ok(())
        } else {
            Err(Error::Options(format!(
                "{name} must be positive and finite (got {v})"
            )))
        }
    };
    positive("step length", o.step_length)?;
    if o.step_length >= 1.8 * leg {
        return Err(Error::Options(format!(
            "step length {} m is out of reach: the feet can be at most {:.3} m apart (legs {leg} m, \
             knees slightly bent)",
            o.step_length,
            1.8 * leg
        )));
    }
    positive("half-step duration", o.duration)?;
    if !(o.double_support >= 0.0 && o.double_support < 1.0) {
        return Err(Error::Options(format!(
            "double-support fraction must lie in [0, 1) (got {}); 0 is an instantaneous double support",
            o.double_support
        )));
    }
    if o.double_support > 0.0 && o.double_support * o.duration < 1e-3 {
        return Err(Error::Options(format!(
            "double support of {:.1e} s is too short to resolve; use 0 for an instantaneous one",
            o.double_support * o.duration
        )));
    }
    positive("friction coefficient", o.friction)?;
    if !(o.clearance >= 0.0 && o.clearance < leg) {
        return Err(Error::Options(format!(
            "mid-swing clearance must lie in [0, {leg}) m, the leg length (got {})",
            o.clearance
        )));
    }
    positive("joint-speed limit", o.max_joint_speed)?;
    if o.max_touchdown_speed.is_nan() || o.max_touchdown_speed <= 0.0 {
        return Err(Error::Options(format!(
            "touch-down speed limit must be positive (got {})",
            o.max_touchdown_speed
        )));
    }
    if !(o.min_touchdown_descent >= 0.0 && o.min_touchdown_descent < o.max_touchdown_speed) {
        return Err(Error::Options(format!(
            "least touch-down descent speed must lie in [0, {}) m/s (got {})",
            o.max_touchdown_speed, o.min_touchdown_descent
        )));
    }
    if !(o.min_front_force >= 0.0 && o.min_front_force < robot.total_mass() * robot.gravity()) {
        return Err(Error::Options(format!(
            "least front-foot force must lie in [0, body weight) N (got {})",
            o.min_front_force
        )));
    }
    if !(o.min_rear_impulse >= 0.0 && o.min_rear_impulse.is_finite()) {
        return Err(Error::Options(format!(
            "least rear-foot impulse must be finite and ≥ 0 N s (got {})",
            o.min_rear_impulse
        )));
    }
    if let Some(t) = o.torque_limit {
        positive("torque limit", t)?;
    }
    if o.single_support_segments < 2 || o.double_support_segments < 1 {
        return Err(Error::Options(
            "need at least 2 single-support and 1 double-support segments".into(),
        ));
    }
    Ok(())
}

/// The joints that carry a motor under the options.
pub fn actuated_joints(robot: &dyn Robot, o: &GaitOptions) -> Vec<usize> {
    let act = robot.actuated();
    (0..robot.nq())
        .filter(|&j| act[j] || (j == 0 && o.ankle_actuated))
        .collect()
}

/// An f64 that may be ±∞, in JSON (which has no infinities) as a number or "inf" / "-inf".
mod extended_real {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        match *v {
            f64::INFINITY => s.serialize_str("inf"),
            f64::NEG_INFINITY => s.serialize_str("-inf"),
            v => s.serialize_f64(v),
        }
    }

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Value {
        Number(f64),
        Text(String),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        match Value::deserialize(d)? {
            Value::Number(v) => Ok(v),
            Value::Text(t) if t == "inf" => Ok(f64::INFINITY),
            Value::Text(t) if t == "-inf" => Ok(f64::NEG_INFINITY),
            Value::Text(t) => Err(serde::de::Error::custom(format!(
                "`{t}` is not a number, \"inf\" or \"-inf\""
            ))),
        }
    }
}
