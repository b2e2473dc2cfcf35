//! ∂q̈/∂(q, q̇, τ) of forward dynamics by Carpentier & Mansard's identities (RSS 2018) in one
//! pass: differentiating RNEA(q, q̇, q̈(q, q̇, τ)) = τ gives ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at
//! the solution q̈, and ∂q̈/∂τ = M⁻¹. M by CRBA and its LDLᵀ, q̈ = M⁻¹(τ − h) by one more solve
//! (the factorisation is needed anyway: 3–7 % faster on the biped than a separate ABA, whose
//! articulated inertias would be a second chain of divisions), ∂RNEA by the world-frame
//! recursion, M⁻¹ from the factors and the two products by it — written once over [`Scalar`],
//! so that generated code shares the kinematics and the joints' sin/cos among all four and has
//! no call or loop left (the composed `aba_derivatives` of a large model calls four functions
//! instead).

use super::kinematics::Frames;
use super::{crba, ldlt::Ldlt, rnea, rnea_derivatives};
use crate::model::Model;
use crate::scalar::Scalar;

/// q̈ and its Jacobians, each `nq × nq` as `[row][column]`.
pub struct AbaDerivatives<S> {
    pub qdd: Vec<S>,
    pub dq: Vec<Vec<S>>,
    pub dqd: Vec<Vec<S>>,
    pub dtau: Vec<Vec<S>>,
}

pub fn aba_derivatives<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    tau: &[S],
) -> AbaDerivatives<S> {
    let n = model.nq;
    let m = crba::crba(model, fr);
    let h = rnea::rnea(model, fr, qd, &vec![S::zero(); n], true);
    S::section("LDLᵀ of M, q̈ = M⁻¹ (τ − h), ∂q̈/∂τ = M⁻¹, then ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇)");
    let f = Ldlt::new(&m);
    let qdd = f.solve(&(0..n).map(|i| tau[i] - h[i]).collect::<Vec<S>>());
    let (rq, rqd) = rnea_derivatives::rnea_derivatives(model, fr, qd, &qdd, true);
    // −M⁻¹ R as products with the symmetric inverse: the same multiply-adds as nq solves
    // (nq² per column), but independent ones instead of substitution chains: 6–9 % faster on
    // the biped in three same-run A/B pairs (245/262, 249/265, 252/277 ns).
    let dtau = f.inverse();
    let times = |r: &[Vec<S>]| -> Vec<Vec<S>> {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).fold(S::zero(), |s, k| s - dtau[i][k] * r[k][j]))
                    .collect()
            })
            .collect()
    };
    let dq = times(&rq);
    let dqd = times(&rqd);
    AbaDerivatives { qdd, dq, dqd, dtau }
}
