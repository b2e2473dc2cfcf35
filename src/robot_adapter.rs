//! The generated models seen as walking robots: `biped_model::Robot` for any compiled planar
//! model rooted at its stance foot that declares a `leg_swap` (docs/model-format.md): which
//! contacts are the feet, which links exchange labels when the legs exchange roles. Nothing
//! here names a joint or fixes a dimension. The free robot's quantities (stance reaction,
//! impacts) come from the model's floating-base variant `<module>_floating` (the crate
//! `biped-robots-floating` compiles one for each model), evaluated at base position and
//! velocity zero: q_f = (0, 0, q).
//!
//! The declared swap is checked to be a symmetry of the model before anything uses it: the
//! kinetic energy of motions that keep the swing foot still (Pᵀ M(q) P = Pᵀ Aᵀ M(Aq) A P), the
//! centre of mass and every drawn segment of a link must be those of its partner after the
//! swap, seen from the other foot.

use crate::DynamicsModel;
use biped_model::{Error, Foot, Robot, WithDerivatives};
use nalgebra::{DMatrix, DVector};

/// Which side a drawn segment belongs to: a link paired as the stance side, its partner on the
/// swing side, or a link that keeps its label (torso, arms declared unpaired).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Stance,
    Swing,
    Body,
}

/// One segment of the stick figure: link coordinates on `link`, and the segment that draws the
/// same body after the leg swap (`reversed`: with its ends exchanged).
#[derive(Debug, Clone)]
struct Segment {
    link: usize,
    ends: [[f64; 2]; 2],
    side: Side,
    partner: usize,
    reversed: bool,
}

pub struct GeneratedBiped {
    pub model: &'static dyn DynamicsModel,
    /// The same robot with its stance foot free (q_f = (x, y, q)).
    pub floating: &'static dyn DynamicsModel,
    /// Contact indices of the stance and swing feet.
    feet: [usize; 2],
    /// q' = A q, row-major.
    swap: Vec<f64>,
    /// Joints from the stance foot to the swing foot.
    chain: Vec<usize>,
    /// The link each joint moves.
    joint_link: Vec<usize>,
    segments: Vec<Segment>,
    leg: f64,
}

/// Coordinates the floating base adds before q.
const BASE: usize = 2;

/// A generic configuration for the symmetry checks (no special angles).
fn probe(nq: usize) -> Vec<f64> {
    (0..nq).map(|i| 0.31 - 0.17 * i as f64).collect()
}

impl GeneratedBiped {
    /// Wraps a compiled model; the message says what does not fit.
    pub fn new(model: &'static dyn DynamicsModel) -> Result<Self, Error> {
        let name = format!("model `{}` ({})", model.name(), model.source());
        if model.dim() != 2 {
            return Err(Error::Robot(format!(
                "{name} is not planar: the walking model is planar"
            )));
        }
        let swap = model.leg_swap().ok_or_else(|| {
            Error::Robot(format!(
                "{name} declares no `leg_swap`: name its feet and the links the legs exchange, \
                 e.g. `leg_swap: {{ feet: [stance_foot, swing_foot], links: [[stance_shin, \
                 swing_shin], [stance_thigh, swing_thigh]] }}` (docs/model-format.md)"
            ))
        })?;
        let nq = model.nq();
        let zeros = vec![0.0; nq];
        // (The contact algorithm is degenerate at q = 0, both feet at one point: not a test.)
        if model.aba_derivatives(&zeros, &zeros, &zeros).is_none()
            || model.contact_drift_derivatives(&zeros, &zeros).is_none()
        {
            return Err(Error::Robot(format!(
                "{name} was compiled without derivatives"
            )));
        }
        let floating_name = format!("{}_floating", model.module());
        let floating = crate::find_model(&floating_name)
            .filter(|f| f.nq() == nq + BASE && f.contact_names() == model.contact_names())
            .ok_or_else(|| {
                Error::Robot(format!(
                    "{name} has no floating-base variant `{floating_name}` (robots-floating/ \
                     compiles one for every model in models/, Builder::floating_only)"
                ))
            })?;
        let [stance, swing] = swap.feet;
        let q = probe(nq);
        // The stance foot must be the pinned base (its Jacobian vanishes), so that the free
        // robot's base velocity is the rear foot's.
        if model.contact_jacobians(&q)[stance].amax() > 1e-12 {
            return Err(Error::Robot(format!(
                "{name}: the stance foot `{}` must sit at the root joint (it moves with q)",
                model.contact_names()[stance]
            )));
        }
        let mut joint_link = vec![usize::MAX; nq];
        for (l, j) in model.link_joints().iter().enumerate() {
            if let Some(j) = *j {
                joint_link[j] = l;
            }
        }
        // The chain of joints from the stance foot up to the swing foot's link.
        let mut chain = Vec::new();
        let mut cur = Some(model.contact_links()[swing]);
        while let Some(l) = cur {
            chain.extend(model.link_joints()[l]);
            cur = model.link_parents()[l];
        }
        chain.reverse();
        let partner = |l: usize| swap.partner(l);
        // Leg length: the joint-to-joint distances from the stance foot to the hip, the first
        // link on the chain that keeps its label.
        let placements = model.link_placements(&zeros);
        let mut leg = 0.0;
        let mut prev = [0.0, 0.0];
        for &j in &chain[1..] {
            let l = joint_link[j];
            let o = [placements[l].1[0], placements[l].1[1]];
            leg += (o[0] - prev[0]).hypot(o[1] - prev[1]);
            prev = o;
            if partner(l) == l {
                break;
            }
        }
        let mut robot = Self {
            model,
            floating,
            feet: swap.feet,
            swap: (0..nq * nq).map(|k| swap.a[(k / nq, k % nq)]).collect(),
            chain,
            joint_link,
            segments: model
                .skeleton()
                .iter()
                .map(|&(link, a, b)| Segment {
                    link,
                    ends: [[a[0], a[1]], [b[0], b[1]]],
                    side: match swap.pairs.iter().find(|p| p.0 == link || p.1 == link) {
                        Some(p) if p.0 == link => Side::Stance,
                        Some(_) => Side::Swing,
                        None => Side::Body,
                    },
                    partner: usize::MAX,
                    reversed: false,
                })
                .collect(),
            leg,
        };
        robot.check_symmetry(&name, &partner)?;
        Ok(robot)
    }

    /// The declared swap is a symmetry: energy, centre of mass, feet and every segment agree
    /// after relabelling, seen from the swing foot. Also pairs each segment with its partner.
    fn check_symmetry(
        &mut self,
        name: &str,
        partner: &dyn Fn(usize) -> usize,
    ) -> Result<(), Error> {
        let nq = self.model.nq();
        let q = probe(nq);
        let qs = biped_model::leg_swap::apply(&self.swap, &q);
        let p = self.foot_position(&q, Foot::Swing);
        let scale = self.leg.max(1e-3);
        let far = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]) > 1e-9 * scale;
        let not_symmetric = |what: String| {
            Error::Robot(format!(
                "{name}: its `leg_swap` is not a symmetry of the model ({what}); paired links \
                 need the same lengths, masses and inertias, and the legs must exchange roles \
                 at the swing foot"
            ))
        };
        // The kinetic energy of motions that keep the swing foot still (it is the pinned base
        // after the swap): Pᵀ M(q) P = Pᵀ Aᵀ M(Aq) A P, P the projector onto ker J_swing.
        let a = DMatrix::from_row_slice(nq, nq, &self.swap);
        let j = DMatrix::from_row_slice(2, nq, &self.foot_jacobian(&q, Foot::Swing));
        let jjt = (&j * j.transpose())
            .try_inverse()
            .ok_or_else(|| not_symmetric("the swing foot cannot move".into()))?;
        let p_null = DMatrix::identity(nq, nq) - j.transpose() * jjt * &j;
        let m = self.model.mass_matrix(&q);
        let ms = a.transpose() * self.model.mass_matrix(&qs) * &a;
        let diff = (p_null.transpose() * (&m - &ms) * &p_null).amax() / m.amax();
        if diff > 1e-9 {
            return Err(not_symmetric(format!(
                "the kinetic energy changes: M(q) and Aᵀ M(Aq) A differ by {diff:.1e} relative \
                 on motions that keep the swing foot still"
            )));
        }
        let (c, cs) = (self.center_of_mass(&q), self.center_of_mass(&qs));
        if far(c, [cs[0] + p[0], cs[1] + p[1]]) {
            return Err(not_symmetric("the centre of mass moves".into()));
        }
        let back = self.foot_position(&qs, Foot::Swing);
        if far(back, [-p[0], -p[1]]) {
            return Err(not_symmetric(
                "the new swing foot is not where the stance foot was".into(),
            ));
        }
        let (now, after) = (self.segment_points(&q), self.segment_points(&qs));
        let links = self.model.link_names();
        for (k, &[a0, a1]) in now.iter().enumerate() {
            let found = (0..self.segments.len()).find_map(|m| {
                if self.segments[m].link != partner(self.segments[k].link) {
                    return None;
                }
                let [b0, b1] = after[m].map(|b| [b[0] + p[0], b[1] + p[1]]);
                if !far(a0, b0) && !far(a1, b1) {
                    Some((m, false))
                } else if !far(a0, b1) && !far(a1, b0) {
                    Some((m, true))
                } else {
                    None
                }
            });
            let Some((m, reversed)) = found else {
                let s = &self.segments[k];
                return Err(not_symmetric(format!(
                    "link `{}`'s segment to ({:.3}, {:.3}) has no counterpart on `{}`",
                    links[s.link],
                    s.ends[1][0],
                    s.ends[1][1],
                    links[partner(s.link)]
                )));
            };
            self.segments[k].partner = m;
            self.segments[k].reversed = reversed;
        }
        Ok(())
    }

    /// World positions of each segment's ends.
    fn segment_points(&self, q: &[f64]) -> Vec<[[f64; 2]; 2]> {
        let placements = self.model.link_placements(q);
        self.segments
            .iter()
            .map(|s| {
                let (r, o) = &placements[s.link];
                s.ends.map(|e| {
                    let w = r * DVector::from_column_slice(&e) + o;
                    [w[0], w[1]]
                })
            })
            .collect()
    }

    /// The stick figure at q in a fixed order of bodies: in a `swapped` half step (the legs'
    /// labels exchanged) each body is drawn by its partner's segment, with the same point
    /// order, so that a line keeps following one physical body when the roles change. Each
    /// line with the side it has in the unswapped labelling.
    pub fn figure(&self, q: &[f64], swapped: bool) -> Vec<(Vec<[f64; 2]>, Side)> {
        let pts = self.segment_points(q);
        self.segments
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let mut line = if swapped {
                    pts[s.partner].to_vec()
                } else {
                    pts[k].to_vec()
                };
                if swapped && s.reversed {
                    line.reverse();
                }
                (line, s.side)
            })
            .collect()
    }

    fn active(&self, feet: &[usize]) -> Vec<bool> {
        (0..self.model.contact_names().len())
            .map(|c| feet.contains(&c))
            .collect()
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

/// The two force rows of contact `c`.
fn contact_rows(c: usize) -> std::ops::Range<usize> {
    2 * c..2 * c + 2
}

impl Robot for GeneratedBiped {
    fn name(&self) -> &str {
        self.model.name()
    }
    fn source(&self) -> &str {
        self.model.source()
    }
    fn nq(&self) -> usize {
        self.model.nq()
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
        self.swap.clone()
    }
    fn leg_chain(&self) -> Vec<usize> {
        self.chain.clone()
    }
    fn leg_length(&self) -> f64 {
        self.leg
    }
    fn joint_position(&self, q: &[f64], joint: usize) -> [f64; 2] {
        let p = &self.model.link_placements(q)[self.joint_link[joint]].1;
        [p[0], p[1]]
    }
    fn foot_position(&self, q: &[f64], foot: Foot) -> [f64; 2] {
        let p = &self.model.contact_positions(q)[self.feet[foot as usize]];
        [p[0], p[1]]
    }
    fn foot_jacobian(&self, q: &[f64], foot: Foot) -> Vec<f64> {
        row_major(&self.model.contact_jacobians(q)[self.feet[foot as usize]])
    }
    fn foot_drift(&self, q: &[f64], qd: &[f64], foot: Foot) -> WithDerivatives {
        let d = self
            .model
            .contact_drift_derivatives(q, qd)
            .expect("checked in new(): the model has derivatives");
        let k = self.feet[foot as usize];
        let drift = &self.model.contact_drifts(q, qd)[k];
        WithDerivatives {
            value: vec![drift[0], drift[1]],
            extra: vec![],
            d_value: vec![rows(&d[0], contact_rows(k)), rows(&d[1], contact_rows(k))],
            d_extra: vec![],
        }
    }
    fn center_of_mass(&self, q: &[f64]) -> [f64; 2] {
        let c = self.model.center_of_mass(q);
        [c[0], c[1]]
    }
    fn skeleton_links(&self) -> Vec<String> {
        let names = self.model.link_names();
        self.segments
            .iter()
            .map(|s| names[s.link].to_string())
            .collect()
    }
    fn skeleton(&self, q: &[f64]) -> Vec<Vec<[f64; 2]>> {
        self.segment_points(q).iter().map(|s| s.to_vec()).collect()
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
            &self.active(&[self.feet[0]]),
        )?;
        let n = qdd.len();
        let r = contact_rows(self.feet[0]);
        Some(WithDerivatives {
            value: qdd.iter().skip(BASE).copied().collect(),
            extra: r.clone().map(|i| forces[i]).collect(),
            d_value: dq.iter().map(|m| block(m, BASE..n)).collect(),
            d_extra: df.iter().map(|m| block(m, r.clone())).collect(),
        })
    }
    fn double_support_dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Option<WithDerivatives> {
        let (qdd, forces, dq, df) = self.model.constrained_dynamics_derivatives(
            q,
            qd,
            tau,
            &self.active(&[self.feet[1]]),
        )?;
        let r = contact_rows(self.feet[1]);
        Some(WithDerivatives {
            value: qdd.iter().copied().collect(),
            extra: r.clone().map(|i| forces[i]).collect(),
            d_value: dq.iter().map(row_major).collect(),
            d_extra: df.iter().map(|m| rows(m, r.clone())).collect(),
        })
    }
    fn impact(&self, q: &[f64], qd: &[f64], rear_held: bool) -> Option<WithDerivatives> {
        let held = if rear_held {
            self.active(&self.feet)
        } else {
            self.active(&[self.feet[1]])
        };
        let (qd_plus, imp, dq, di) =
            self.floating
                .impulse_derivatives(&float(q), &float(qd), &held)?;
        let n = qd_plus.len();
        // q̇⁺ of the joints, then the base's (= the rear foot's) velocity.
        let order = || (BASE..n).chain(0..BASE);
        // Impulses: the front (swing) foot's, then the rear (stance) foot's.
        let feet = || contact_rows(self.feet[1]).chain(contact_rows(self.feet[0]));
        Some(WithDerivatives {
            value: order().map(|i| qd_plus[i]).collect(),
            extra: feet().map(|i| imp[i]).collect(),
            d_value: dq.iter().map(|m| block(m, order())).collect(),
            d_extra: di.iter().map(|m| block(m, feet())).collect(),
        })
    }
}
