//! The generated models seen as walking robots: `biped_model::Robot` for any compiled model with
//! the five-link topology of DESIGN §2 (joints stance_ankle, stance_knee, stance_hip, swing_hip,
//! swing_knee; contacts stance_foot, swing_foot) — whatever its masses and lengths. The free
//! robot's quantities (stance reaction, impacts) come from the model's floating-base variant
//! `<module>_floating` (build.rs compiles it beside each model), evaluated at base position and
//! velocity zero: q_f = (0, 0, q).

use crate::DynamicsModel;
use biped_model::{Foot, Robot, WithDerivatives};
use nalgebra::DMatrix;

pub struct GeneratedBiped {
    pub model: &'static dyn DynamicsModel,
    /// The same robot with its stance foot free (q_f = (x, y, q)).
    pub floating: &'static dyn DynamicsModel,
    leg: f64,
}

/// Coordinates the floating base adds before q.
const BASE: usize = 2;

const JOINTS: [&str; 5] = [
    "stance_ankle",
    "stance_knee",
    "stance_hip",
    "swing_hip",
    "swing_knee",
];

impl GeneratedBiped {
    /// Wraps a compiled model; the message says what does not fit.
    pub fn new(model: &'static dyn DynamicsModel) -> Result<Self, String> {
        if model.joint_names() != JOINTS {
            return Err(format!(
                "model `{}` ({}) is not a five-link biped: joints {:?}, expected {:?}",
                model.name(),
                model.source(),
                model.joint_names(),
                JOINTS
            ));
        }
        if model.contact_names() != ["stance_foot", "swing_foot"] || model.dim() != 2 {
            return Err(format!(
                "model `{}` needs planar contacts stance_foot and swing_foot (has {:?})",
                model.name(),
                model.contact_names()
            ));
        }
        // (The contact algorithm is degenerate at q = 0, both feet at one point: not a test.)
        if model
            .aba_derivatives(&[0.0; 5], &[0.0; 5], &[0.0; 5])
            .is_none()
            || model
                .contact_drift_derivatives(&[0.0; 5], &[0.0; 5])
                .is_none()
        {
            return Err(format!(
                "model `{}` was compiled without derivatives",
                model.name()
            ));
        }
        let floating_name = format!("{}_floating", model.module());
        let floating = crate::find_model(&floating_name)
            .filter(|f| f.nq() == 5 + BASE && f.contact_names() == model.contact_names())
            .ok_or_else(|| {
                format!(
                    "model `{}` has no floating-base variant `{floating_name}` (build.rs compiles \
                     one beside every model in models/, Builder::floating_variants)",
                    model.name()
                )
            })?;
        // The stance foot must be the pinned base (its Jacobian vanishes), so that the free
        // robot's base velocity is the rear foot's.
        let q = [0.1, 0.2, -0.3, 0.4, -0.5];
        if model.contact_jacobians(&q)[0].amax() > 1e-12 {
            return Err(format!(
                "model `{}`: the stance foot must sit at the root joint (it moves with q)",
                model.name()
            ));
        }
        // Leg length: the swing foot circles the swing hip; at q = 0 (legs together) its speed
        // per unit hip rate is the hip–foot distance.
        let j = &model.contact_jacobians(&[0.0; 5])[1];
        let leg = (j[(0, 3)].powi(2) + j[(1, 3)].powi(2)).sqrt();
        Ok(Self {
            model,
            floating,
            leg,
        })
    }
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

fn rows(m: &DMatrix<f64>, r: std::ops::Range<usize>) -> Vec<f64> {
    r.flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// Rows `r` and the columns of q (past the base) of a floating-model matrix, row-major.
fn block(m: &DMatrix<f64>, r: impl Iterator<Item = usize>) -> Vec<f64> {
    r.flat_map(|i| (BASE..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// (0, 0, v): a pinned-model vector in floating coordinates at rest base.
fn float(v: &[f64]) -> Vec<f64> {
    [0.0; BASE].iter().chain(v).copied().collect()
}

impl Robot for GeneratedBiped {
    fn name(&self) -> &str {
        self.model.name()
    }
    fn source(&self) -> &str {
        self.model.source()
    }
    fn nq(&self) -> usize {
        5
    }
    fn joint_names(&self) -> Vec<String> {
        self.model
            .joint_names()
            .iter()
            .map(|s| s.to_string())
            .collect()
    }
    fn actuated(&self) -> Vec<bool> {
        self.model.actuated().to_vec()
    }
    fn joint_limits(&self) -> Vec<[f64; 2]> {
        let (lo, hi) = (self.model.lower(), self.model.upper());
        (0..self.nq()).map(|j| [lo[j], hi[j]]).collect()
    }
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }
    fn gravity(&self) -> f64 {
        -self.model.gravity()[1]
    }
    fn leg_swap(&self) -> Vec<f64> {
        // DESIGN §2: q' = A q.
        vec![
            1.0, 1.0, 1.0, 1.0, 1.0, //
            0.0, 0.0, 0.0, 0.0, -1.0, //
            0.0, 0.0, 0.0, -1.0, 0.0, //
            0.0, 0.0, -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0, 0.0, 0.0,
        ]
    }
    fn leg_length(&self) -> f64 {
        self.leg
    }
    fn foot_position(&self, q: &[f64], foot: Foot) -> [f64; 2] {
        let p = &self.model.contact_positions(q)[foot as usize];
        [p[0], p[1]]
    }
    fn foot_jacobian(&self, q: &[f64], foot: Foot) -> Vec<f64> {
        row_major(&self.model.contact_jacobians(q)[foot as usize])
    }
    fn foot_drift(&self, q: &[f64], qd: &[f64], foot: Foot) -> WithDerivatives {
        let d = self
            .model
            .contact_drift_derivatives(q, qd)
            .expect("checked in new(): the model has derivatives");
        let k = foot as usize;
        let drift = &self.model.contact_drifts(q, qd)[k];
        WithDerivatives {
            value: vec![drift[0], drift[1]],
            extra: vec![],
            d_value: vec![rows(&d[0], 2 * k..2 * k + 2), rows(&d[1], 2 * k..2 * k + 2)],
            d_extra: vec![],
        }
    }
    fn center_of_mass(&self, q: &[f64]) -> [f64; 2] {
        let c = self.model.center_of_mass(q);
        [c[0], c[1]]
    }
    fn skeleton(&self, q: &[f64]) -> Vec<Vec<[f64; 2]>> {
        // For a revolute joint i the swing foot's Jacobian column is ẑ × (p − rᵢ): the joint
        // positions follow from it. The torso is drawn 0.72 m along its absolute angle.
        let p = &self.model.contact_positions(q)[1];
        let j = &self.model.contact_jacobians(q)[1];
        let joint = |i: usize| [p[0] - j[(1, i)], p[1] + j[(0, i)]];
        let hip = joint(2);
        let torso = q[0] + q[1] + q[2];
        vec![
            vec![joint(0), joint(1), hip, joint(4), [p[0], p[1]]],
            vec![
                hip,
                [hip[0] - 0.72 * torso.sin(), hip[1] + 0.72 * torso.cos()],
            ],
        ]
    }
    fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
        self.model.rnea(q, qd, qdd).iter().copied().collect()
    }
    fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<WithDerivatives> {
        let (qdd, d) = self.model.aba_derivatives(q, qd, tau)?;
        Some(WithDerivatives {
            value: qdd.iter().copied().collect(),
            extra: vec![],
            d_value: d.iter().map(row_major).collect(),
            d_extra: vec![],
        })
    }
    fn stance_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Option<WithDerivatives> {
        let (qdd, forces, dq, df) = self.floating.constrained_dynamics_derivatives(
            &float(q),
            &float(qd),
            &float(tau),
            &[true, false],
        )?;
        let n = qdd.len();
        Some(WithDerivatives {
            value: qdd.iter().skip(BASE).copied().collect(),
            extra: forces.iter().take(2).copied().collect(),
            d_value: dq.iter().map(|m| block(m, BASE..n)).collect(),
            d_extra: df.iter().map(|m| block(m, 0..2)).collect(),
        })
    }
    fn double_support_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<WithDerivatives> {
        let (qdd, forces, dq, df) =
            self.model
                .constrained_dynamics_derivatives(q, qd, tau, &[false, true])?;
        Some(WithDerivatives {
            value: qdd.iter().copied().collect(),
            extra: forces.iter().skip(2).copied().collect(),
            d_value: dq.iter().map(row_major).collect(),
            d_extra: df.iter().map(|m| rows(m, 2..4)).collect(),
        })
    }
    fn impact(&self, q: &[f64], qd: &[f64], rear_held: bool) -> Option<WithDerivatives> {
        let (qd_plus, imp, dq, di) =
            self.floating
                .impulse_derivatives(&float(q), &float(qd), &[rear_held, true])?;
        let n = qd_plus.len();
        // q̇⁺ of the joints, then the base's (= the rear foot's) velocity.
        let order = || (BASE..n).chain(0..BASE);
        // Impulses: the front (swing) foot's, then the rear (stance) foot's.
        let feet = || (2..4).chain(0..2);
        Some(WithDerivatives {
            value: order().map(|i| qd_plus[i]).collect(),
            extra: feet().map(|i| imp[i]).collect(),
            d_value: dq.iter().map(|m| block(m, order())).collect(),
            d_extra: di.iter().map(|m| block(m, feet())).collect(),
        })
    }
}
