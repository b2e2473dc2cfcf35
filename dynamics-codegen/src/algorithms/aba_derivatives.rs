//! ∂q̈/∂(q, q̇, τ) of forward dynamics by Carpentier & Mansard's identities (RSS 2018) in one
//! pass: differentiating RNEA(q, q̇, q̈(q, q̇, τ)) = τ gives ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at
//! the solution q̈, and ∂q̈/∂τ = M⁻¹. M by CRBA and its LDLᵀ, q̈ = M⁻¹(τ − h) by one more solve
//! (the factorisation is needed anyway: 3–7 % faster on the biped than a separate ABA, whose
//! articulated inertias would be a second chain of divisions), ∂RNEA by the world-frame
//! recursion, then 3·nq solves — written once over [`Scalar`], so that generated code shares
//! the kinematics and the joints' sin/cos among all four and has no call, loop or dense product
//! left (the composed `aba_derivatives` of a large model calls four functions instead).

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
    S::section("LDLᵀ of M, q̈ = M⁻¹ (τ − h), then ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) and ∂q̈/∂τ = M⁻¹ by columns");
    let f = Ldlt::new(&m);
    let qdd = f.solve(&(0..n).map(|i| tau[i] - h[i]).collect::<Vec<S>>());
    let (rq, rqd) = rnea_derivatives::rnea_derivatives(model, fr, qd, &qdd, true);
    // Column j of −M⁻¹ R, written into row-major [row][column].
    let times = |r: &dyn Fn(usize, usize) -> S| -> Vec<Vec<S>> {
        let cols: Vec<Vec<S>> = (0..n)
            .map(|j| f.solve(&(0..n).map(|i| r(i, j)).collect::<Vec<S>>()))
            .collect();
        (0..n)
            .map(|i| (0..n).map(|j| cols[j][i]).collect())
            .collect()
    };
    let dq = times(&|i, j| -rq[i][j]);
    let dqd = times(&|i, j| -rqd[i][j]);
    let dtau = f.inverse();
    AbaDerivatives { qdd, dq, dqd, dtau }
}
