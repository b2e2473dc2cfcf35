//! What the walking model needs from a robot: a planar open chain rooted at the stance foot,
//! with a swing foot, its contact algorithm and impact map, and their exact derivatives.

/// A value with its Jacobians: `value` (n) and `extra` (k, e.g. contact forces), and for each
/// input block (q, q̇, τ …) row-major n × nᵢ and k × nᵢ matrices.
#[derive(Debug, Clone)]
pub struct WithDerivatives {
    pub value: Vec<f64>,
    pub extra: Vec<f64>,
    pub d_value: Vec<Vec<f64>>,
    pub d_extra: Vec<Vec<f64>>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Foot {
    Stance,
    Swing,
}

pub trait Robot: Sync {
    fn name(&self) -> &str;
    /// The YAML the dynamics were generated from.
    fn source(&self) -> &str;
    fn nq(&self) -> usize;
    fn joint_names(&self) -> Vec<String>;
    /// Joints with a motor.
    fn actuated(&self) -> Vec<bool>;
    fn total_mass(&self) -> f64;
    /// Gravity's magnitude (it points along −y).
    fn gravity(&self) -> f64;
    /// Leg swap: q' = A q (row-major nq × nq) relabels stance and swing legs.
    fn leg_swap(&self) -> Vec<f64>;
    /// Length of one leg (hip to foot, straight).
    fn leg_length(&self) -> f64;
    fn foot_position(&self, q: &[f64], foot: Foot) -> [f64; 2];
    /// ∂(foot position)/∂q, 2 × nq.
    fn foot_jacobian(&self, q: &[f64], foot: Foot) -> Vec<f64>;
    /// ∂(J̇ q̇)/∂q̇ of a foot, 2 × nq (= 2 ∂(J q̇)/∂q: the drift is quadratic in q̇).
    fn foot_drift_velocity_jacobian(&self, q: &[f64], qd: &[f64], foot: Foot) -> Vec<f64>;
    fn center_of_mass(&self, q: &[f64]) -> [f64; 2];
    /// Points of the stick figure (joint and end positions) for pictures, as polylines.
    fn skeleton(&self, q: &[f64]) -> Vec<Vec<[f64; 2]>>;
    /// Joint torques τ = M(q) q̈ + h(q, q̇) of the open chain (RNEA).
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64>;
    /// Single support: q̈ = ABA(q, q̇, τ) with [∂/∂q, ∂/∂q̇, ∂/∂τ].
    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<WithDerivatives>;
    /// Double support (swing foot held on the ground): q̈ and the swing foot's force (2), with
    /// [∂/∂q, ∂/∂q̇, ∂/∂τ]. `None` when the contact is degenerate.
    fn double_support_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<WithDerivatives>;
    /// Inelastic impact of the swing foot: q̇⁺ and the impulse (2), with [∂/∂q, ∂/∂q̇⁻].
    fn impact(&self, q: &[f64], qd: &[f64]) -> Option<WithDerivatives>;
}
