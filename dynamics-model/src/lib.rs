//! The run-time view of a generated dynamics module: [`DynamicsModel`] (dynamic-size vectors,
//! for tools that pick a model at run time) and [`dyn_model!`], which implements it for a
//! module, [`contact`], the active-set solve every generated contact algorithm shares, and
//! [`cholesky`] and [`dense`], the vectorised M⁻¹ and products of the large models'
//! derivatives. No
//! syn, no serde: what the generated code and its users need at run time, apart from nalgebra.

use nalgebra::{DMatrix, DVector};

pub mod cholesky;
pub mod contact;
pub mod dense;
mod lanes;
pub mod trig;

/// Whether this x86-64 CPU has AVX2 and FMA: the generated forward dynamics and derivatives
/// (through the token [`trig::Avx2`]), [`cholesky::spd_inverse`] and
/// [`dense::tree_pair_products`] then run a copy compiled for them (four-lane kernels,
/// three-operand VEX code), chosen per call. The detection is cached by the standard library.
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}

/// A compiled model seen through dynamic-size vectors (for the CLI, tests and tools that pick
/// a model at run time). Embedding code should call the generated module's functions directly.
pub trait DynamicsModel: Sync {
    fn module(&self) -> &'static str;
    fn name(&self) -> &'static str;
    /// The YAML the module was generated from.
    fn source(&self) -> &'static str;
    fn nq(&self) -> usize;
    fn total_mass(&self) -> f64;
    fn gravity(&self) -> &'static [f64];
    /// Which joints carry a motor (`actuated` in the YAML).
    fn actuated(&self) -> &'static [bool];
    /// Each coordinate's range (the model's `limits`; ±∞ where it gives none).
    fn lower(&self) -> &'static [f64];
    fn upper(&self) -> &'static [f64];
    /// Components of a contact point (2 planar, 3 spatial).
    fn dim(&self) -> usize;
    fn joint_names(&self) -> &'static [&'static str];
    fn contact_names(&self) -> &'static [&'static str];
    /// Link names in topological order, each link's parent (`None`: the world) and its joint
    /// (an index into q).
    fn link_names(&self) -> &'static [&'static str];
    fn link_parents(&self) -> &'static [Option<usize>];
    fn link_joints(&self) -> &'static [Option<usize>];
    /// The link each contact point is on.
    fn contact_links(&self) -> &'static [usize];
    /// Stick-figure segments (link, from, to) in link coordinates (z = 0 in planar models).
    fn skeleton(&self) -> &'static [(usize, [f64; 3], [f64; 3])];
    /// Each link's placement (Pinocchio's `oMi`): rotation link → world and origin, DIM-sized.
    fn link_placements(&self, q: &[f64]) -> Vec<(DMatrix<f64>, DVector<f64>)>;
    /// The model's `leg_swap` (walking robots), if it declares one.
    fn leg_swap(&self) -> Option<LegSwap>;
    fn mass_matrix(&self, q: &[f64]) -> DMatrix<f64>;
    fn bias(&self, q: &[f64], qd: &[f64]) -> DVector<f64>;
    fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64>;
    fn aba(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> DVector<f64>;
    fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64;
    fn potential_energy(&self, q: &[f64]) -> f64;
    fn center_of_mass(&self, q: &[f64]) -> DVector<f64>;
    fn contact_positions(&self, q: &[f64]) -> Vec<DVector<f64>>;
    fn contact_velocities(&self, q: &[f64], qd: &[f64]) -> Vec<DVector<f64>>;
    fn contact_jacobians(&self, q: &[f64]) -> Vec<DMatrix<f64>>;
    fn contact_drifts(&self, q: &[f64], qd: &[f64]) -> Vec<DVector<f64>>;
    /// q̈ and the forces of all contacts (zero when inactive); `None` if degenerate.
    fn constrained_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        active: &[bool],
    ) -> Option<(DVector<f64>, Vec<DVector<f64>>)>;
    /// q̇⁺ and the impulses of all contacts (zero when inactive); `None` if degenerate.
    fn impulse(
        &self,
        q: &[f64],
        qd: &[f64],
        active: &[bool],
    ) -> Option<(DVector<f64>, Vec<DVector<f64>>)>;
    /// q̈ and [∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ]; `None` if the module has no derivatives.
    fn aba_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<(DVector<f64>, Vec<DMatrix<f64>>)>;
    /// [∂τ/∂q, ∂τ/∂q̇] of τ = RNEA(q, q̇, q̈) at fixed q̈; `None` if the module has no derivatives.
    fn rnea_derivatives(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Option<Vec<DMatrix<f64>>>;
    /// [∂(J̇q̇)/∂q, ∂(J̇q̇)/∂q̇] of all contact rows; `None` without derivatives or contacts.
    fn contact_drift_derivatives(&self, q: &[f64], qd: &[f64]) -> Option<Vec<DMatrix<f64>>>;
    /// The contact algorithm with derivatives w.r.t. q, q̇, τ (forces stacked per row).
    fn constrained_dynamics_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        active: &[bool],
    ) -> Option<ContactDerivatives>;
    /// The impulse map with derivatives w.r.t. q, q̇⁻ (impulses stacked per row).
    fn impulse_derivatives(
        &self,
        q: &[f64],
        qd: &[f64],
        active: &[bool],
    ) -> Option<ContactDerivatives>;
}

/// The relabelling when a walking robot's legs exchange roles (a generated `leg_swap` module).
#[derive(Clone, Debug)]
pub struct LegSwap {
    /// q' = A q.
    pub a: DMatrix<f64>,
    /// Contact indices of the stance foot and the swing foot.
    pub feet: [usize; 2],
    /// Link pairs (stance side, swing side) that exchange labels.
    pub pairs: &'static [(usize, usize)],
}

impl LegSwap {
    /// The link whose label `link` takes after the swap (itself if unpaired).
    pub fn partner(&self, link: usize) -> usize {
        leg_swap_partner(self.pairs, link)
    }
}

/// The partner of `link` in the (stance side, swing side) `pairs` of a leg swap; itself if
/// it is in no pair. The generator's and the run-time view of a leg swap both use it.
pub fn leg_swap_partner(pairs: &[(usize, usize)], link: usize) -> usize {
    pairs
        .iter()
        .find_map(|&(a, b)| match link {
            l if l == a => Some(b),
            l if l == b => Some(a),
            _ => None,
        })
        .unwrap_or(link)
}

/// (value, forces or impulses stacked per row, [∂value/∂x…], [∂forces/∂x…]).
pub type ContactDerivatives = (
    DVector<f64>,
    DVector<f64>,
    Vec<DMatrix<f64>>,
    Vec<DMatrix<f64>>,
);

#[doc(hidden)]
pub fn dm<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

#[doc(hidden)]
pub fn dv<const R: usize>(v: &nalgebra::SVector<f64, R>) -> DVector<f64> {
    DVector::from_column_slice(v.as_slice())
}

/// Implements [`DynamicsModel`] for a generated module (used by the generated registry).
#[doc(hidden)]
#[macro_export]
macro_rules! dyn_model {
    ($m:ident, $kind:ident, $derivs:ident, $src:expr) => {
        $crate::dyn_model!($m, $kind, $derivs, no_leg_swap, $src);
    };
    ($m:ident, $kind:ident, $derivs:ident, $swap:ident, $src:expr) => {
        impl $m::Handle {
            fn v(x: &[f64]) -> nalgebra::SVector<f64, { $m::NQ }> {
                nalgebra::SVector::<f64, { $m::NQ }>::from_column_slice(x)
            }
        }
        impl $crate::DynamicsModel for $m::Handle {
            fn module(&self) -> &'static str { stringify!($m) }
            fn name(&self) -> &'static str { $m::NAME }
            fn source(&self) -> &'static str { $src }
            fn nq(&self) -> usize { $m::NQ }
            fn total_mass(&self) -> f64 { $m::TOTAL_MASS }
            fn gravity(&self) -> &'static [f64] { &$m::GRAVITY }
            fn actuated(&self) -> &'static [bool] { &$m::ACTUATED }
            fn lower(&self) -> &'static [f64] { &$m::LOWER }
            fn upper(&self) -> &'static [f64] { &$m::UPPER }
            fn dim(&self) -> usize { $m::DIM }
            fn joint_names(&self) -> &'static [&'static str] { &$m::JOINT_NAMES }
            fn contact_names(&self) -> &'static [&'static str] { &$m::CONTACT_NAMES }
            fn link_names(&self) -> &'static [&'static str] { &$m::LINK_NAMES }
            fn link_parents(&self) -> &'static [Option<usize>] { &$m::LINK_PARENTS }
            fn link_joints(&self) -> &'static [Option<usize>] { &$m::LINK_JOINTS }
            fn contact_links(&self) -> &'static [usize] { &$m::CONTACT_LINKS }
            fn skeleton(&self) -> &'static [(usize, [f64; 3], [f64; 3])] { &$m::SKELETON }
            fn link_placements(&self, q: &[f64]) -> Vec<(nalgebra::DMatrix<f64>, nalgebra::DVector<f64>)> {
                $m::link_placements(&Self::v(q))
                    .iter()
                    .map(|(r, p)| ($crate::dm(r), $crate::dv(p)))
                    .collect()
            }
            $crate::dyn_model!(@swap $m, $swap);
            fn mass_matrix(&self, q: &[f64]) -> nalgebra::DMatrix<f64> {
                let m = $m::mass_matrix(&Self::v(q));
                nalgebra::DMatrix::from_column_slice($m::NQ, $m::NQ, m.as_slice())
            }
            fn bias(&self, q: &[f64], qd: &[f64]) -> nalgebra::DVector<f64> {
                nalgebra::DVector::from_column_slice($m::bias(&Self::v(q), &Self::v(qd)).as_slice())
            }
            fn rnea(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> nalgebra::DVector<f64> {
                nalgebra::DVector::from_column_slice($m::rnea(&Self::v(q), &Self::v(qd), &Self::v(qdd)).as_slice())
            }
            fn aba(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> nalgebra::DVector<f64> {
                nalgebra::DVector::from_column_slice($m::aba(&Self::v(q), &Self::v(qd), &Self::v(tau)).as_slice())
            }
            fn kinetic_energy(&self, q: &[f64], qd: &[f64]) -> f64 { $m::kinetic_energy(&Self::v(q), &Self::v(qd)) }
            fn potential_energy(&self, q: &[f64]) -> f64 { $m::potential_energy(&Self::v(q)) }
            fn center_of_mass(&self, q: &[f64]) -> nalgebra::DVector<f64> {
                nalgebra::DVector::from_column_slice($m::center_of_mass(&Self::v(q)).as_slice())
            }
            $crate::dyn_model!(@contacts $m, $kind);
            $crate::dyn_model!(@derivs $m, $kind, $derivs);
        }
    };
    (@swap $m:ident, no_leg_swap) => {
        fn leg_swap(&self) -> Option<$crate::LegSwap> { None }
    };
    (@swap $m:ident, leg_swap) => {
        fn leg_swap(&self) -> Option<$crate::LegSwap> {
            Some($crate::LegSwap {
                a: nalgebra::DMatrix::from_fn($m::NQ, $m::NQ, |i, j| $m::leg_swap::A[i][j]),
                feet: $m::leg_swap::FEET,
                pairs: &$m::leg_swap::PAIRS,
            })
        }
    };
    (@derivs $m:ident, $kind:ident, no_derivatives) => {
        fn aba_derivatives(&self, _q: &[f64], _qd: &[f64], _tau: &[f64]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DMatrix<f64>>)> { None }
        fn rnea_derivatives(&self, _q: &[f64], _qd: &[f64], _qdd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>> { None }
        fn contact_drift_derivatives(&self, _q: &[f64], _qd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>> { None }
        fn constrained_dynamics_derivatives(&self, _q: &[f64], _qd: &[f64], _tau: &[f64], _active: &[bool]) -> Option<$crate::ContactDerivatives> { None }
        fn impulse_derivatives(&self, _q: &[f64], _qd: &[f64], _active: &[bool]) -> Option<$crate::ContactDerivatives> { None }
    };
    (@derivs $m:ident, no_contacts, derivatives) => {
        fn aba_derivatives(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DMatrix<f64>>)> {
            let d = $m::aba_derivatives(&Self::v(q), &Self::v(qd), &Self::v(tau));
            Some(($crate::dv(&d.qdd), vec![$crate::dm(&d.dq), $crate::dm(&d.dqd), $crate::dm(&d.dtau)]))
        }
        fn rnea_derivatives(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>> {
            let (a, b) = $m::rnea_derivatives(&Self::v(q), &Self::v(qd), &Self::v(qdd));
            Some(vec![$crate::dm(&a), $crate::dm(&b)])
        }
        fn contact_drift_derivatives(&self, _q: &[f64], _qd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>> { None }
        fn constrained_dynamics_derivatives(&self, _q: &[f64], _qd: &[f64], _tau: &[f64], _active: &[bool]) -> Option<$crate::ContactDerivatives> { None }
        fn impulse_derivatives(&self, _q: &[f64], _qd: &[f64], _active: &[bool]) -> Option<$crate::ContactDerivatives> { None }
    };
    (@derivs $m:ident, contacts, derivatives) => {
        fn aba_derivatives(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DMatrix<f64>>)> {
            let d = $m::aba_derivatives(&Self::v(q), &Self::v(qd), &Self::v(tau));
            Some(($crate::dv(&d.qdd), vec![$crate::dm(&d.dq), $crate::dm(&d.dqd), $crate::dm(&d.dtau)]))
        }
        fn rnea_derivatives(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>> {
            let (a, b) = $m::rnea_derivatives(&Self::v(q), &Self::v(qd), &Self::v(qdd));
            Some(vec![$crate::dm(&a), $crate::dm(&b)])
        }
        fn contact_drift_derivatives(&self, q: &[f64], qd: &[f64]) -> Option<Vec<nalgebra::DMatrix<f64>>> {
            let (a, b) = $m::contact_drift_derivatives(&Self::v(q), &Self::v(qd));
            Some(vec![$crate::dm(&a), $crate::dm(&b)])
        }
        fn constrained_dynamics_derivatives(&self, q: &[f64], qd: &[f64], tau: &[f64], active: &[bool]) -> Option<$crate::ContactDerivatives> {
            let a: [bool; $m::NC] = core::array::from_fn(|i| active[i]);
            let d = $m::constrained_dynamics_derivatives(&Self::v(q), &Self::v(qd), &Self::v(tau), &a)?;
            Some((
                $crate::dv(&d.qdd),
                $crate::dv(&d.forces),
                vec![$crate::dm(&d.dqdd_dq), $crate::dm(&d.dqdd_dqd), $crate::dm(&d.dqdd_dtau)],
                vec![$crate::dm(&d.dforces_dq), $crate::dm(&d.dforces_dqd), $crate::dm(&d.dforces_dtau)],
            ))
        }
        fn impulse_derivatives(&self, q: &[f64], qd: &[f64], active: &[bool]) -> Option<$crate::ContactDerivatives> {
            let a: [bool; $m::NC] = core::array::from_fn(|i| active[i]);
            let d = $m::impulse_derivatives(&Self::v(q), &Self::v(qd), &a)?;
            Some((
                $crate::dv(&d.qd_plus),
                $crate::dv(&d.impulses),
                vec![$crate::dm(&d.dqd_plus_dq), $crate::dm(&d.dqd_plus_dqd)],
                vec![$crate::dm(&d.dimpulses_dq), $crate::dm(&d.dimpulses_dqd)],
            ))
        }
    };
    (@contacts $m:ident, contacts) => {
        fn contact_positions(&self, q: &[f64]) -> Vec<nalgebra::DVector<f64>> {
            $m::contact_positions(&Self::v(q)).iter().map(|p| nalgebra::DVector::from_column_slice(p.as_slice())).collect()
        }
        fn contact_velocities(&self, q: &[f64], qd: &[f64]) -> Vec<nalgebra::DVector<f64>> {
            $m::contact_velocities(&Self::v(q), &Self::v(qd)).iter().map(|p| nalgebra::DVector::from_column_slice(p.as_slice())).collect()
        }
        fn contact_jacobians(&self, q: &[f64]) -> Vec<nalgebra::DMatrix<f64>> {
            $m::contact_jacobians(&Self::v(q)).iter().map(|j| nalgebra::DMatrix::from_column_slice($m::DIM, $m::NQ, j.as_slice())).collect()
        }
        fn contact_drifts(&self, q: &[f64], qd: &[f64]) -> Vec<nalgebra::DVector<f64>> {
            $m::contact_drifts(&Self::v(q), &Self::v(qd)).iter().map(|p| nalgebra::DVector::from_column_slice(p.as_slice())).collect()
        }
        fn constrained_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64], active: &[bool]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DVector<f64>>)> {
            let a: [bool; $m::NC] = core::array::from_fn(|i| active[i]);
            let (qdd, f) = $m::constrained_dynamics(&Self::v(q), &Self::v(qd), &Self::v(tau), &a)?;
            Some((nalgebra::DVector::from_column_slice(qdd.as_slice()), f.iter().map(|p| nalgebra::DVector::from_column_slice(p.as_slice())).collect()))
        }
        fn impulse(&self, q: &[f64], qd: &[f64], active: &[bool]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DVector<f64>>)> {
            let a: [bool; $m::NC] = core::array::from_fn(|i| active[i]);
            let (qdp, f) = $m::impulse(&Self::v(q), &Self::v(qd), &a)?;
            Some((nalgebra::DVector::from_column_slice(qdp.as_slice()), f.iter().map(|p| nalgebra::DVector::from_column_slice(p.as_slice())).collect()))
        }
    };
    (@contacts $m:ident, no_contacts) => {
        fn contact_positions(&self, _q: &[f64]) -> Vec<nalgebra::DVector<f64>> { Vec::new() }
        fn contact_velocities(&self, _q: &[f64], _qd: &[f64]) -> Vec<nalgebra::DVector<f64>> { Vec::new() }
        fn contact_jacobians(&self, _q: &[f64]) -> Vec<nalgebra::DMatrix<f64>> { Vec::new() }
        fn contact_drifts(&self, _q: &[f64], _qd: &[f64]) -> Vec<nalgebra::DVector<f64>> { Vec::new() }
        fn constrained_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64], _active: &[bool]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DVector<f64>>)> {
            Some((self.aba(q, qd, tau), Vec::new()))
        }
        fn impulse(&self, _q: &[f64], qd: &[f64], _active: &[bool]) -> Option<(nalgebra::DVector<f64>, Vec<nalgebra::DVector<f64>>)> {
            Some((nalgebra::DVector::from_column_slice(qd), Vec::new()))
        }
    };
}
