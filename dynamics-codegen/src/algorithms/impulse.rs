//! The Collision Algorithm (paper eq. 6): an inelastic impact at the active contacts,
//! Λ = −Ω⁻¹ J_c q̇⁻ and q̇⁺ = q̇⁻ + M⁻¹ J_cᵀ Λ, so that J_c q̇⁺ = 0.

use super::aba::Articulated;
use super::contact::{dot, operational, Operational};
use super::kinematics::Frames;
use crate::model::Model;
use crate::scalar::Scalar;

pub struct ImpulseTerms<S> {
    pub op: Operational<S>,
    /// J q̇⁻ per row (the contact points' velocities before impact).
    pub rhs: Vec<S>,
}

pub fn impulse_terms<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    art: &Articulated<S>,
    qd: &[S],
) -> ImpulseTerms<S> {
    let op = operational(model, fr, art);
    let rhs = op.jac.iter().map(|row| dot(row, qd)).collect();
    ImpulseTerms { op, rhs }
}
