//! ∂q̈/∂(q, q̇, τ) of forward dynamics by Carpentier & Mansard's identities (RSS 2018) in one
//! pass: differentiating RNEA(q, q̇, q̈(q, q̇, τ)) = τ gives ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇) at
//! the solution q̈, and ∂q̈/∂τ = M⁻¹. M by CRBA and its LDLᵀ, q̈ = M⁻¹(τ − h) by one more solve
//! (the factorisation is needed anyway: 3–7 % faster on the biped than a separate ABA, whose
//! articulated inertias would be a second chain of divisions), ∂RNEA by the world-frame
//! recursion, M⁻¹ from the factors — written once over [`Scalar`], so that generated code
//! shares the kinematics and the joints' sin/cos among all of them ([`partials`]); the two
//! products by M⁻¹ finish it in vector code, column by column on the values in registers.
//! Large models generate only [`terms`] straight-line: ∂RNEA's pairwise dot products (nq² of
//! them) and the two products with M⁻¹ (nq³ multiply-adds) are matrix products at run time,
//! vectorised for the CPU.

use super::kinematics::Frames;
use super::rnea_derivatives::{self, JointTerms};
use super::{crba, ldlt::Ldlt, rnea};
use crate::model::Model;
use crate::scalar::Scalar;

/// q̈ and its Jacobians, each `nq × nq` as `[row][column]`.
pub struct AbaDerivatives<S> {
    pub qdd: Vec<S>,
    pub dq: Vec<Vec<S>>,
    pub dqd: Vec<Vec<S>>,
    pub dtau: Vec<Vec<S>>,
}

/// What a large model's Jacobians are computed from at run time: q̈, M⁻¹ (= ∂q̈/∂τ) and the
/// joint terms whose pairwise dot products are ∂RNEA/∂(q, q̇) at q̈.
pub struct Terms<S> {
    pub qdd: Vec<S>,
    pub minv: Vec<Vec<S>>,
    pub joints: Vec<JointTerms<S>>,
}

/// Up to this [`unrolled_inverse_cost`] the large models' `aba_derivatives` is one
/// straight-line pass through [`terms`] (a 20-link chain: 2 870); beyond, it composes the
/// generated ABA, M and ∂RNEA with a Cholesky at run time, so that the generated code does not
/// grow as nq³: one pass made chain-50 compile in 158 s of rustc CPU against 50 s composed.
pub const UNROLLED_INVERSE_UP_TO: usize = 3000;

/// Σ over dofs of (depth + 1)²: the order of the straight-line LᵀDL's and M⁻¹'s terms.
pub fn unrolled_inverse_cost(model: &Model) -> usize {
    let parents = model.dof_parents();
    (0..model.nq)
        .map(|i| {
            let depth = std::iter::successors(parents[i], |&j| parents[j]).count();
            (depth + 1) * (depth + 1)
        })
        .sum()
}

/// The [`Terms`] in one pass, sharing the kinematics and the joints' sin/cos: one LᵀDL of M
/// serves both q̈ and M⁻¹.
pub fn terms<S: Scalar>(model: &Model, fr: &Frames<S>, qd: &[S], tau: &[S]) -> Terms<S> {
    let (qdd, f) = acceleration(model, fr, qd, tau);
    let joints = rnea_derivatives::joint_terms(model, fr, qd, &qdd, true);
    let minv = f.inverse();
    Terms { qdd, minv, joints }
}

/// q̈ = M⁻¹ (τ − h) with M by CRBA, h by RNEA and the leaves-first LᵀDL of M, which it returns.
fn acceleration<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    tau: &[S],
) -> (Vec<S>, Ldlt<S>) {
    let n = model.nq;
    let m = crba::crba(model, fr);
    let h = rnea::rnea(model, fr, qd, &vec![S::zero(); n], true);
    S::section("LᵀDL of M (leaves first), q̈ = M⁻¹ (τ − h), ∂q̈/∂τ = M⁻¹");
    let f = Ldlt::tree(&m);
    let qdd = f.solve(&(0..n).map(|i| tau[i] - h[i]).collect::<Vec<S>>());
    (qdd, f)
}

/// What the small models' `aba_derivatives` computes straight-line: q̈, M⁻¹ (= ∂q̈/∂τ) and
/// ∂RNEA/∂(q, q̇) at q̈, `[row][column]`. The two products −M⁻¹ ∂RNEA that finish it are left
/// to vector code at run time (`dynamics_model::trig::Width::minus_column`): as scalars they
/// were a third of the biped's instructions.
pub struct Partials<S> {
    pub qdd: Vec<S>,
    pub minv: Vec<Vec<S>>,
    pub rq: Vec<Vec<S>>,
    pub rqd: Vec<Vec<S>>,
}

/// The [`Partials`] in one pass, for models of up to `FORWARD_MODE_UP_TO` dofs (M⁻¹ from the
/// factors grows as nq³).
pub fn partials<S: Scalar>(model: &Model, fr: &Frames<S>, qd: &[S], tau: &[S]) -> Partials<S> {
    let (qdd, f) = acceleration(model, fr, qd, tau);
    let (rq, rqd) = rnea_derivatives::rnea_derivatives(model, fr, qd, &qdd, true);
    let minv = f.inverse();
    Partials { qdd, minv, rq, rqd }
}

/// The whole of it: the [`Partials`] and ∂q̈/∂(q, q̇) = −M⁻¹ ∂RNEA/∂(q, q̇), each entry
/// 0 − Σ_k M⁻¹_ik R_kj in k order, as the generated code's vector products form it.
pub fn aba_derivatives<S: Scalar>(
    model: &Model,
    fr: &Frames<S>,
    qd: &[S],
    tau: &[S],
) -> AbaDerivatives<S> {
    let n = model.nq;
    let Partials { qdd, minv, rq, rqd } = partials(model, fr, qd, tau);
    let times = |r: &[Vec<S>]| -> Vec<Vec<S>> {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (0..n).fold(S::zero(), |s, k| s - minv[i][k] * r[k][j]))
                    .collect()
            })
            .collect()
    };
    let dq = times(&rq);
    let dqd = times(&rqd);
    AbaDerivatives {
        qdd,
        dq,
        dqd,
        dtau: minv,
    }
}
