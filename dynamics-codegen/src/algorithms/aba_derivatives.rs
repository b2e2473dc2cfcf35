//! ∂q̈/∂(q, q̇, τ) of forward dynamics by Carpentier & Mansard's identities (RSS 2018) in one
//! pass: differentiating RNEA(q, q̇, q̈(q, q̇, τ)) = τ gives ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at
//! the solution q̈, and ∂q̈/∂τ = M⁻¹. q̈ by ABA, ∂RNEA by the world-frame recursion, M by CRBA
//! and its LDLᵀ, then 3·nq solves — written once over [`Scalar`], so that generated code shares
//! the kinematics and the joints' sin/cos among all four and has no call, loop or dense product
//! left (the composed `aba_derivatives` of a large model calls four functions instead).

use super::kinematics::Frames;
use super::{aba, crba, ldlt::Ldlt, rnea_derivatives};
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
    let art = aba::articulated(model, fr);
    let qdd = aba::aba(model, fr, &art, qd, tau);
    let (rq, rqd) = rnea_derivatives::rnea_derivatives(model, fr, qd, &qdd, true);
    let m = crba::crba(model, fr);
    S::section("LDLᵀ of M, then ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) and ∂q̈/∂τ = M⁻¹ by columns");
    let f = Ldlt::new(&m);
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
