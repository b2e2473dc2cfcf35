//! What the walking model needs from a robot: a planar open chain rooted at the stance foot,
//! with a swing foot, its contact algorithm and impact map, and their exact derivatives. Some
//! quantities need the robot free of its pinned base (the stance foot's reaction, an impact
//! after which the rear foot may leave the ground): a generated robot computes them with the
//! floating-base variant of its model, at base position and velocity zero.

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
    /// Each joint's range [lower, upper] (the model's `limits`: the five-link biped's human
    /// knees, stance q₂ ≥ 0 and swing q₅ ≤ 0); ±∞ where the model gives none.
    fn joint_limits(&self) -> Vec<[f64; 2]> {
        vec![[f64::NEG_INFINITY, f64::INFINITY]; self.nq()]
    }
    fn total_mass(&self) -> f64;
    /// Gravity's magnitude (it points along −y).
    fn gravity(&self) -> f64;
    /// Leg swap: q' = A q (row-major nq × nq) relabels stance and swing legs.
    fn leg_swap(&self) -> Vec<f64>;
    /// The joints from the stance foot to the swing foot, in order: the stance ankle (the
    /// root), its knee, …, the swing knee. The first two are the rear leg's ankle and knee.
    fn leg_chain(&self) -> Vec<usize>;
    /// Length of one leg (hip to foot, straight).
    fn leg_length(&self) -> f64;
    /// World position of joint `j`'s axis.
    fn joint_position(&self, q: &[f64], j: usize) -> [f64; 2];
    fn foot_position(&self, q: &[f64], foot: Foot) -> [f64; 2];
    /// ∂(foot position)/∂q, 2 × nq.
    fn foot_jacobian(&self, q: &[f64], foot: Foot) -> Vec<f64>;
    /// A foot's drift J̇ q̇ (its acceleration at q̈ = 0) as `value` (2), with [∂/∂q, ∂/∂q̇]
    /// (2 × nq each). The drift is quadratic in q̇, so ∂(J̇q̇)/∂q̇ = 2 ∂(J q̇)/∂q, and at q̇ = v
    /// half of it is ∂(J v)/∂q.
    fn foot_drift(&self, q: &[f64], qd: &[f64], foot: Foot) -> WithDerivatives;
    fn center_of_mass(&self, q: &[f64]) -> [f64; 2];
    /// The stick figure, as polylines (the links from their generated placements).
    fn skeleton(&self, q: &[f64]) -> Vec<Vec<[f64; 2]>>;
    /// The link each line of [`Robot::skeleton`] draws (for messages).
    fn skeleton_links(&self) -> Vec<String>;
    /// Joint torques τ = M(q) q̈ + h(q, q̇) of the open chain (RNEA).
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64>;
    /// Single support: q̈ = ABA(q, q̇, τ) with [∂/∂q, ∂/∂q̇, ∂/∂τ].
    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<WithDerivatives>;
    /// Single support with the stance foot's ground reaction: q̈ and (F_x, F_y) acting on the
    /// robot (the free robot's contact force with the stance foot held), with
    /// [∂/∂q, ∂/∂q̇, ∂/∂τ].
    fn stance_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<WithDerivatives>;
    /// Double support (swing foot held on the ground): q̈ and the swing foot's force (2), with
    /// [∂/∂q, ∂/∂q̇, ∂/∂τ]. `None` when the contact is degenerate.
    fn double_support_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<WithDerivatives>;
    /// Inelastic impact of the swing foot on the free robot (the stance foot at rest before it),
    /// with [∂/∂q, ∂/∂q̇⁻]. `value`: q̇⁺ (nq) and the rear (stance) foot's velocity after it (2);
    /// `extra`: the impulses on the robot (Λ_x, Λ_y) of the front foot, then of the rear foot.
    /// With `rear_held` the rear foot stays on the ground (double support follows): it takes an
    /// impulse and keeps zero velocity. Without, only the front foot is hit and the rear foot
    /// may leave (instantaneous double support), with no impulse of its own.
    fn impact(&self, q: &[f64], qd: &[f64], rear_held: bool) -> Option<WithDerivatives>;
}
