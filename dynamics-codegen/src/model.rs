//! The checked model: what the algorithms run on (Pinocchio's `Model`: constant, validated).
//!
//! [`Model::from_yaml`] parses, validates every field (with file, line/column and field in each
//! error), re-roots the tree when `base` asks for it, welds `fixed` joints into their parents and
//! orders the links topologically (parent index < child index).

use crate::error::ModelError;
use crate::format::{RawJointType, RawLink, RawModel, RawShape};
use crate::identifier;
use crate::locate::Locations;
use crate::spatial::{mat_mul, mat_t_vec, rotation_about, transpose};
use std::collections::HashMap;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
    Fixed,
}

/// A rigid pose: `rot` has the child frame's axes as columns, `pos` its origin (parent coords).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub rot: [[f64; 3]; 3],
    pub pos: [f64; 3],
}

impl Pose {
    pub const IDENTITY: Pose = Pose {
        rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        pos: [0.0, 0.0, 0.0],
    };

    /// `self ∘ other`: other is expressed in self's frame.
    pub fn compose(&self, other: &Pose) -> Pose {
        let p = crate::spatial::mat_vec(&self.rot, other.pos);
        Pose {
            rot: mat_mul(&self.rot, &other.rot),
            pos: [self.pos[0] + p[0], self.pos[1] + p[1], self.pos[2] + p[2]],
        }
    }

    pub fn inverse(&self) -> Pose {
        let rt = transpose(&self.rot);
        let p = crate::spatial::mat_vec(&rt, self.pos);
        Pose {
            rot: rt,
            pos: [-p[0], -p[1], -p[2]],
        }
    }

    /// A point given in this pose's frame, in the parent frame.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = crate::spatial::mat_vec(&self.rot, p);
        [r[0] + self.pos[0], r[1] + self.pos[1], r[2] + self.pos[2]]
    }

    /// A point given in the parent frame, in this pose's frame.
    pub fn apply_inverse(&self, p: [f64; 3]) -> [f64; 3] {
        let d = [p[0] - self.pos[0], p[1] - self.pos[1], p[2] - self.pos[2]];
        mat_t_vec(&self.rot, d)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    /// Pose of the joint frame in the parent link's frame (at q = 0 the child frame is here).
    pub origin: Pose,
    /// Unit axis in the joint frame.
    pub axis: [f64; 3],
    pub actuated: bool,
    /// Index into q, q̇, τ (`None` for fixed joints).
    pub index: Option<usize>,
    pub limits: Limits,
}

/// A joint's range [lower, upper] of q, largest |q̇| and |τ| (±∞ where the model gives none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
    pub effort: f64,
}

impl Limits {
    pub const NONE: Limits = Limits {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        velocity: f64::INFINITY,
        effort: f64::INFINITY,
    };

    /// The limits of the joint's coordinate negated (a joint reversed by re-rooting).
    pub fn negated(self) -> Limits {
        Limits {
            lower: -self.upper,
            upper: -self.lower,
            ..self
        }
    }
}

/// Mass, centre of mass (link frame) and rotational inertia about the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub com: [f64; 3],
    pub icom: [[f64; 3]; 3],
}

impl Inertia {
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        com: [0.0; 3],
        icom: [[0.0; 3]; 3],
    };

    /// Expressed in a frame whose pose in the current frame is `frame`.
    pub fn in_frame(&self, frame: &Pose) -> Inertia {
        let rt = transpose(&frame.rot);
        Inertia {
            mass: self.mass,
            com: frame.apply_inverse(self.com),
            icom: mat_mul(&mat_mul(&rt, &self.icom), &frame.rot),
        }
    }

    /// Sum of two bodies (both in the same frame).
    pub fn combine(&self, o: &Inertia) -> Inertia {
        let m = self.mass + o.mass;
        if m == 0.0 {
            return Inertia::ZERO;
        }
        let com: [f64; 3] =
            std::array::from_fn(|k| (self.mass * self.com[k] + o.mass * o.com[k]) / m);
        let shift = |i: &Inertia| -> [[f64; 3]; 3] {
            let d: [f64; 3] = std::array::from_fn(|k| i.com[k] - com[k]);
            let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            std::array::from_fn(|r| {
                std::array::from_fn(|c| {
                    i.icom[r][c] + i.mass * ((if r == c { dd } else { 0.0 }) - d[r] * d[c])
                })
            })
        };
        let (a, b) = (shift(self), shift(o));
        Inertia {
            mass: m,
            com,
            icom: std::array::from_fn(|r| std::array::from_fn(|c| a[r][c] + b[r][c])),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    pub name: String,
    /// Index of the parent link; `None` for a link attached to the world.
    pub parent: Option<usize>,
    pub joint: Joint,
    pub inertia: Inertia,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    pub name: String,
    pub link: usize,
    /// The point in the link's frame.
    pub point: [f64; 3],
}

#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub name: String,
    /// The file the model came from (as given).
    pub source: String,
    pub planar: bool,
    pub gravity: [f64; 3],
    /// Topological order: a parent's index is smaller than its children's.
    pub links: Vec<Link>,
    pub contacts: Vec<Contact>,
    /// Number of generalized coordinates.
    pub nq: usize,
    /// Names of the generalized coordinates (joint names) in q order.
    pub joint_names: Vec<String>,
    /// Links welded into others by fixed joints: (welded link, the link it now belongs to).
    pub welded: Vec<(String, String)>,
    /// The YAML's `leg_swap`, resolved: how labels move when the legs exchange roles.
    pub leg_swap: Option<LegSwap>,
}

/// The relabelling of a walking robot when its legs exchange the stance and swing roles
/// (DESIGN §2): the swing foot becomes the stance foot, and each paired link takes its
/// partner's label. Only for planar models whose joints are all revolute: then each link's
/// absolute angle θ is a sum of joint angles, θ = T q, and the swap is linear, q' = A q with
/// A = T⁻¹ Π T (Π exchanges the paired links' angles). The walking layer also needs the stance
/// foot at the root joint (a re-rooted model names its feet the other way round).
#[derive(Clone, Debug, PartialEq)]
pub struct LegSwap {
    /// Contact indices of the stance foot and the swing foot.
    pub feet: [usize; 2],
    /// Link pairs (stance side, swing side); links in no pair keep their label.
    pub pairs: Vec<(usize, usize)>,
}

impl LegSwap {
    /// The link whose label `link` takes after the swap (itself if unpaired).
    pub fn partner(&self, link: usize) -> usize {
        dynamics_model::leg_swap_partner(&self.pairs, link)
    }
}

impl Model {
    /// Dimension of a contact point's position (2 in planar models, 3 in spatial ones).
    pub fn contact_dim(&self) -> usize {
        if self.planar {
            2
        } else {
            3
        }
    }

    pub fn actuated(&self) -> Vec<bool> {
        let mut a = vec![false; self.nq];
        for l in &self.links {
            if let Some(i) = l.joint.index {
                a[i] = l.joint.actuated;
            }
        }
        a
    }

    /// Each coordinate's limits, in q order.
    pub fn limits(&self) -> Vec<Limits> {
        let mut a = vec![Limits::NONE; self.nq];
        for l in &self.links {
            if let Some(i) = l.joint.index {
                a[i] = l.joint.limits;
            }
        }
        a
    }

    /// The leg swap q' = A q (row-major nq × nq) of the model's `leg_swap`.
    ///
    /// Row of link ℓ's joint: qℓ' = θ'ℓ − θ'parent(ℓ) with θ'ℓ = θpartner(ℓ), and θk is the sum
    /// of the joint angles from the root to k.
    pub fn leg_swap_matrix(&self) -> Option<Vec<f64>> {
        let swap = self.leg_swap.as_ref()?;
        let n = self.nq;
        let ancestors = |link: Option<usize>| -> Vec<f64> {
            let mut row = vec![0.0; n];
            let mut cur = link;
            while let Some(k) = cur {
                if let Some(j) = self.links[k].joint.index {
                    row[j] += 1.0;
                }
                cur = self.links[k].parent;
            }
            row
        };
        let mut a = vec![0.0; n * n];
        for (l, link) in self.links.iter().enumerate() {
            let Some(j) = link.joint.index else { continue };
            let theta = ancestors(Some(swap.partner(l)));
            let parent = ancestors(link.parent.map(|p| swap.partner(p)));
            for k in 0..n {
                a[j * n + k] = theta[k] - parent[k];
            }
        }
        Some(a)
    }

    /// The link that moves with q index `i`.
    pub fn link_of_dof(&self, i: usize) -> usize {
        self.links
            .iter()
            .position(|l| l.joint.index == Some(i))
            .expect("every dof has a link")
    }

    /// Each dof's parent dof: the joint of the nearest ancestor link that has one (`None`: a
    /// root). The tree of M's sparsity.
    pub fn dof_parents(&self) -> Vec<Option<usize>> {
        let mut parents = vec![None; self.nq];
        for l in &self.links {
            if let Some(i) = l.joint.index {
                let mut p = l.parent;
                while let Some(k) = p {
                    if self.links[k].joint.index.is_some() {
                        break;
                    }
                    p = self.links[k].parent;
                }
                parents[i] = p.and_then(|k| self.links[k].joint.index);
            }
        }
        parents
    }

    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.inertia.mass).sum()
    }
}

/// `limits` of a link's joint: finite numbers, lower ≤ upper, velocity and effort > 0.
fn joint_limits(ctx: &Ctx, path: &str, l: &crate::format::RawLink) -> Result<Limits, ModelError> {
    let Some(r) = &l.joint.limits else {
        return Ok(Limits::NONE);
    };
    let field = format!("{path}.joint.limits");
    for (name, v) in [
        ("lower", r.lower),
        ("upper", r.upper),
        ("velocity", r.velocity),
        ("effort", r.effort),
    ] {
        if let Some(v) = v {
            finite(ctx, &format!("{field}.{name}"), &[v])?;
        }
    }
    let lim = Limits {
        lower: r.lower.unwrap_or(f64::NEG_INFINITY),
        upper: r.upper.unwrap_or(f64::INFINITY),
        velocity: r.velocity.unwrap_or(f64::INFINITY),
        effort: r.effort.unwrap_or(f64::INFINITY),
    };
    if lim.lower > lim.upper {
        return Err(ctx.err(
            &field,
            format!("lower {} is above upper {}", lim.lower, lim.upper),
        ));
    }
    for (name, v) in [("velocity", lim.velocity), ("effort", lim.effort)] {
        if v <= 0.0 {
            return Err(ctx.err(
                &format!("{field}.{name}"),
                format!("must be positive, got {v}"),
            ));
        }
    }
    if matches!(l.joint.kind, crate::format::RawJointType::Fixed) {
        return Err(ctx.err(&field, "a fixed joint has no limits"));
    }
    Ok(lim)
}

/// Error context: the file name and the positions of its fields.
pub(crate) struct Ctx<'a> {
    pub file: &'a str,
    pub loc: &'a Locations,
}

impl Ctx<'_> {
    pub fn err(&self, field: &str, message: impl Into<String>) -> ModelError {
        let (line, column) = self.loc.find(field);
        ModelError {
            file: self.file.to_string(),
            line,
            column,
            field: field.to_string(),
            message: message.into(),
        }
    }
}

/// A model tree before ordering: links in file order, parents by index.
#[derive(Clone, Debug)]
pub(crate) struct Tree {
    pub links: Vec<Link>,
    pub contacts: Vec<Contact>,
    /// Field path of each link in the file (for error messages).
    pub paths: Vec<String>,
}

/// Links a model may have (the generated code grows with the square of the tree's depth and
/// more with derivatives; see [`crate::generate::MAX_LINKS_WITH_DERIVATIVES`]).
pub const MAX_LINKS: usize = 512;

/// The largest magnitude of any number in a model (SI units). Products of a few dozen such
/// numbers stay finite, so the folded constants of the generated code do.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Why `x` is not a usable model number.
fn out_of_range(x: f64) -> Option<String> {
    if !x.is_finite() {
        Some(format!("must be finite, got {x}"))
    } else if x.abs() > MAX_MAGNITUDE {
        Some(format!(
            "{x:e} is beyond the largest magnitude a model may hold ({MAX_MAGNITUDE:e}, SI units)"
        ))
    } else {
        None
    }
}

fn finite(ctx: &Ctx, field: &str, v: &[f64]) -> Result<(), ModelError> {
    match v.iter().find_map(|x| out_of_range(*x)) {
        Some(why) => Err(ctx.err(field, why)),
        None => Ok(()),
    }
}

fn vector(ctx: &Ctx, field: &str, v: &[f64], planar: bool) -> Result<[f64; 3], ModelError> {
    let want = if planar { 2 } else { 3 };
    if v.len() != want {
        let kind = if planar { "planar" } else { "spatial" };
        return Err(ctx.err(
            field,
            format!("expected {want} numbers in a {kind} model, got {}", v.len()),
        ));
    }
    finite(ctx, field, v)?;
    Ok([v[0], v[1], if planar { 0.0 } else { v[2] }])
}

fn number(ctx: &Ctx, field: &str, v: &serde_yaml::Value) -> Result<f64, ModelError> {
    match v.as_f64() {
        Some(x) => match out_of_range(x) {
            None => Ok(x),
            Some(why) => Err(ctx.err(field, why)),
        },
        None => Err(ctx.err(field, "expected a number")),
    }
}

fn numbers(ctx: &Ctx, field: &str, v: &serde_yaml::Value) -> Result<Vec<f64>, ModelError> {
    match v.as_sequence() {
        Some(seq) => seq
            .iter()
            .enumerate()
            .map(|(i, x)| number(ctx, &format!("{field}[{i}]"), x))
            .collect(),
        None => Err(ctx.err(field, "expected a list of numbers")),
    }
}

pub(crate) fn rpy(r: f64, p: f64, y: f64) -> [[f64; 3]; 3] {
    // URDF: R = Rz(yaw) Ry(pitch) Rx(roll)
    let rx = rotation_about([1.0, 0.0, 0.0], r.sin(), r.cos());
    let ry = rotation_about([0.0, 1.0, 0.0], p.sin(), p.cos());
    let rz = rotation_about([0.0, 0.0, 1.0], y.sin(), y.cos());
    mat_mul(&rz, &mat_mul(&ry, &rx))
}

fn joint_origin(ctx: &Ctx, path: &str, raw: &RawLink, planar: bool) -> Result<Pose, ModelError> {
    let j = &raw.joint;
    let field = format!("{path}.joint.origin");
    let mut pose = Pose::IDENTITY;
    if planar {
        if let Some(o) = &j.origin {
            let v = numbers(ctx, &field, o)?;
            pose.pos = vector(ctx, &field, &v, true)?;
        }
        if let Some(a) = j.angle {
            finite(ctx, &format!("{path}.joint.angle"), &[a])?;
            pose.rot = rotation_about([0.0, 0.0, 1.0], a.sin(), a.cos());
        }
    } else {
        if j.angle.is_some() {
            return Err(ctx.err(
                &format!("{path}.joint.angle"),
                "`angle` is for planar models; spatial joints give `origin: { xyz: [..], rpy: [..] }`",
            ));
        }
        if let Some(o) = &j.origin {
            let map = o.as_mapping().ok_or_else(|| {
                ctx.err(
                    &field,
                    "expected `{ xyz: [x, y, z], rpy: [roll, pitch, yaw] }` in a spatial model",
                )
            })?;
            for (k, v) in map {
                let key = k.as_str().unwrap_or("");
                let f = format!("{field}.{key}");
                let vals = numbers(ctx, &f, v)?;
                let v3 = vector(ctx, &f, &vals, false)?;
                match key {
                    "xyz" => pose.pos = v3,
                    "rpy" => pose.rot = rpy(v3[0], v3[1], v3[2]),
                    _ => {
                        return Err(
                            ctx.err(&f, format!("unknown key `{key}`, expected `xyz` or `rpy`"))
                        )
                    }
                }
            }
        }
    }
    Ok(pose)
}

fn joint_axis(ctx: &Ctx, path: &str, raw: &RawLink, planar: bool) -> Result<[f64; 3], ModelError> {
    let j = &raw.joint;
    let field = format!("{path}.joint.axis");
    let axis = match (&j.axis, j.kind, planar) {
        (None, RawJointType::Revolute, true) | (None, RawJointType::Fixed, _) => {
            return Ok([0.0, 0.0, 1.0])
        }
        (Some(_), RawJointType::Revolute, true) => {
            return Err(ctx.err(
                &field,
                "planar revolute joints turn about z and take no axis",
            ))
        }
        (None, _, _) => return Err(ctx.err(&format!("{path}.joint"), "missing field `axis`")),
        (Some(a), _, _) => vector(ctx, &field, a, planar)?,
    };
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if n < 1e-12 {
        return Err(ctx.err(&field, "axis must not be zero"));
    }
    Ok(axis.map(|x| x / n))
}

fn shape_inertia(
    ctx: &Ctx,
    path: &str,
    mass: f64,
    shape: &RawShape,
    planar: bool,
) -> Result<Inertia, ModelError> {
    let field = format!("{path}.shape");
    let kinds = [
        shape.ellipsoid.is_some(),
        shape.cylinder.is_some(),
        shape.cuboid.is_some(),
        shape.rod.is_some(),
        shape.point.is_some(),
    ];
    if kinds.iter().filter(|k| **k).count() != 1 {
        return Err(ctx.err(
            &field,
            "give exactly one of `ellipsoid`, `cylinder`, `box`, `rod`, `point`",
        ));
    }
    let along = match &shape.along {
        Some(a) => {
            let v = vector(ctx, &format!("{field}.along"), a, planar)?;
            let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            if n < 1e-12 {
                return Err(ctx.err(&format!("{field}.along"), "must not be zero"));
            }
            v.map(|x| x / n)
        }
        None if shape.point.is_some() => [0.0; 3],
        None => return Err(ctx.err(&field, "missing field `along`")),
    };
    let positive = |f: &str, v: f64| -> Result<f64, ModelError> {
        let at = format!("{field}.{f}");
        if let Some(why) = out_of_range(v) {
            Err(ctx.err(&at, why))
        } else if v <= 0.0 {
            Err(ctx.err(&at, format!("must be positive, got {v}")))
        } else {
            Ok(v)
        }
    };
    // (length along `along`, axial moment, transverse moment) about the COM
    let (length, axial, transverse) = if let Some(e) = &shape.ellipsoid {
        let (a, b) = (
            positive("ellipsoid.length", e.length)? / 2.0,
            positive("ellipsoid.radius", e.radius)?,
        );
        (
            e.length,
            mass * 2.0 * b * b / 5.0,
            mass * (a * a + b * b) / 5.0,
        )
    } else if let Some(cy) = &shape.cylinder {
        let (l, r) = (
            positive("cylinder.length", cy.length)?,
            positive("cylinder.radius", cy.radius)?,
        );
        (l, mass * r * r / 2.0, mass * (3.0 * r * r + l * l) / 12.0)
    } else if let Some(r) = &shape.rod {
        let l = positive("rod.length", r.length)?;
        (l, 0.0, mass * l * l / 12.0)
    } else if let Some(b) = &shape.cuboid {
        let size = vector(ctx, &format!("{field}.box.size"), &b.size, planar)?;
        for (k, s) in size.iter().enumerate().take(if planar { 2 } else { 3 }) {
            positive(&format!("box.size[{k}]"), *s)?;
        }
        let extent: f64 = (0..3).map(|k| size[k] * along[k].abs()).sum();
        let [x, y, z] = size;
        let icom = [
            [mass * (y * y + z * z) / 12.0, 0.0, 0.0],
            [0.0, mass * (x * x + z * z) / 12.0, 0.0],
            [0.0, 0.0, mass * (x * x + y * y) / 12.0],
        ];
        return Ok(Inertia {
            mass,
            com: along.map(|u| u * extent / 2.0),
            icom,
        });
    } else {
        (0.0, 0.0, 0.0)
    };
    // I = I_t (1 − u uᵀ) + I_a u uᵀ
    let icom = std::array::from_fn(|r| {
        std::array::from_fn(|c| {
            let uu = along[r] * along[c];
            transverse * ((if r == c { 1.0 } else { 0.0 }) - uu) + axial * uu
        })
    });
    Ok(Inertia {
        mass,
        com: along.map(|u| u * length / 2.0),
        icom,
    })
}

fn explicit_inertia(
    ctx: &Ctx,
    path: &str,
    raw: &RawLink,
    planar: bool,
) -> Result<Inertia, ModelError> {
    let com = match &raw.com {
        Some(c) => vector(ctx, &format!("{path}.com"), c, planar)?,
        None => [0.0; 3],
    };
    let field = format!("{path}.inertia");
    let icom = match &raw.inertia {
        None => [[0.0; 3]; 3],
        Some(v) if planar => {
            let izz = number(ctx, &field, v)?;
            if izz < 0.0 {
                return Err(ctx.err(&field, format!("I_zz must be non-negative, got {izz}")));
            }
            [[0.0; 3], [0.0; 3], [0.0, 0.0, izz]]
        }
        Some(v) => {
            let n = numbers(ctx, &field, v)?;
            if n.len() != 6 {
                return Err(ctx.err(
                    &field,
                    format!(
                        "expected [ixx, iyy, izz, ixy, ixz, iyz], got {} numbers",
                        n.len()
                    ),
                ));
            }
            let m = [[n[0], n[3], n[4]], [n[3], n[1], n[5]], [n[4], n[5], n[2]]];
            let eig = nalgebra::Matrix3::from_fn(|r, c| m[r][c])
                .symmetric_eigen()
                .eigenvalues;
            let mut e = [eig[0], eig[1], eig[2]];
            e.sort_by(|a, b| a.total_cmp(b));
            // A thin rod's zero moment comes out of a rotated tensor as ±1e-18: round-off of
            // the largest moment is no negative inertia.
            let round_off = 1e-12 * e[2].abs();
            if e[0] < -round_off || (raw.mass > 0.0 && e[1] <= round_off) {
                return Err(ctx.err(
                    &field,
                    format!(
                        "not positive definite (principal moments {:.6e}, {:.6e}, {:.6e})",
                        e[0], e[1], e[2]
                    ),
                ));
            }
            if e[0] + e[1] < e[2] * (1.0 - 1e-9) {
                return Err(ctx.err(&field, format!("principal moments {:.6e}, {:.6e}, {:.6e} break the triangle inequality (no rigid body has them)", e[0], e[1], e[2])));
            }
            m
        }
    };
    Ok(Inertia {
        mass: raw.mass,
        com,
        icom,
    })
}

/// Field-by-field validation into a tree in file order.
pub(crate) fn check(raw: &RawModel, ctx: &Ctx) -> Result<Tree, ModelError> {
    if let Some(why) = identifier::problem(&raw.name) {
        return Err(ctx.err("name", why));
    }
    if raw.links.len() > MAX_LINKS {
        return Err(ctx.err(
            "links",
            format!(
                "{} links; a model may have at most {MAX_LINKS}",
                raw.links.len()
            ),
        ));
    }
    if raw.links.is_empty() {
        return Err(ctx.err("links", "a model needs at least one link"));
    }
    let planar = raw.planar;
    let _ = vector(ctx, "gravity", &raw.gravity, planar)?;
    let mut index: HashMap<&str, usize> = HashMap::new();
    let mut joint_names: HashMap<&str, usize> = HashMap::new();
    for (i, l) in raw.links.iter().enumerate() {
        let path = format!("links[{i}]");
        if l.name == "world" {
            return Err(ctx.err(
                &format!("{path}.name"),
                "`world` is reserved for the fixed frame",
            ));
        }
        if let Some(j) = index.insert(&l.name, i) {
            return Err(ctx.err(
                &format!("{path}.name"),
                format!("duplicate link name `{}` (also links[{j}])", l.name),
            ));
        }
        if let Some(j) = joint_names.insert(&l.joint.name, i) {
            return Err(ctx.err(
                &format!("{path}.joint.name"),
                format!("duplicate joint name `{}` (also links[{j}])", l.joint.name),
            ));
        }
        for (what, name) in [("name", &l.name), ("joint.name", &l.joint.name)] {
            if let Some(why) = identifier::problem(name) {
                return Err(ctx.err(&format!("{path}.{what}"), why));
            }
        }
    }
    let joints: Vec<&str> = raw.links.iter().map(|l| l.joint.name.as_str()).collect();
    if let Some((i, j)) = identifier::upper_case_clash(&joints) {
        return Err(ctx.err(
            &format!("links[{j}].joint.name"),
            format!(
                "`{}` and `{}` (links[{i}]) are the same constant `joint::{}` once upper-cased",
                joints[j],
                joints[i],
                joints[j].to_uppercase()
            ),
        ));
    }
    let mut links = Vec::with_capacity(raw.links.len());
    let mut paths = Vec::new();
    for (i, l) in raw.links.iter().enumerate() {
        let path = format!("links[{i}]");
        let parent = if l.parent == "world" {
            None
        } else {
            match index.get(l.parent.as_str()) {
                Some(&p) => Some(p),
                None => {
                    return Err(ctx.err(
                        &format!("{path}.parent"),
                        format!("unknown parent link `{}`", l.parent),
                    ))
                }
            }
        };
        finite(ctx, &format!("{path}.mass"), &[l.mass])?;
        if l.mass < 0.0 {
            return Err(ctx.err(
                &format!("{path}.mass"),
                format!("must be non-negative, got {}", l.mass),
            ));
        }
        let inertia = match &l.shape {
            Some(s) => {
                if l.inertia.is_some() || l.com.is_some() {
                    return Err(ctx.err(
                        &format!("{path}.shape"),
                        "give either `shape` or `com`/`inertia`, not both",
                    ));
                }
                shape_inertia(ctx, &path, l.mass, s, planar)?
            }
            None => explicit_inertia(ctx, &path, l, planar)?,
        };
        let kind = match l.joint.kind {
            RawJointType::Revolute => JointKind::Revolute,
            RawJointType::Prismatic => JointKind::Prismatic,
            RawJointType::Fixed => JointKind::Fixed,
        };
        links.push(Link {
            name: l.name.clone(),
            parent,
            joint: Joint {
                name: l.joint.name.clone(),
                kind,
                origin: joint_origin(ctx, &path, l, planar)?,
                axis: joint_axis(ctx, &path, l, planar)?,
                actuated: l.joint.actuated.unwrap_or(true) && kind != JointKind::Fixed,
                index: None,
                limits: joint_limits(ctx, &path, l)?,
            },
            inertia,
        });
        paths.push(path);
    }
    // cycles: every link must reach the world
    for (i, _) in links.iter().enumerate() {
        let mut seen = 0;
        let mut cur = links[i].parent;
        while let Some(p) = cur {
            seen += 1;
            if seen > links.len() {
                return Err(ctx.err(
                    &format!("{}.parent", paths[i]),
                    format!(
                        "link `{}` is part of a cycle of parents and never reaches `world`",
                        links[i].name
                    ),
                ));
            }
            cur = links[p].parent;
        }
    }
    let mut contacts = Vec::new();
    let mut contact_names: HashMap<&str, usize> = HashMap::new();
    for (i, c) in raw.contacts.iter().enumerate() {
        let path = format!("contacts[{i}]");
        if let Some(j) = contact_names.insert(&c.name, i) {
            return Err(ctx.err(
                &format!("{path}.name"),
                format!("duplicate contact name `{}` (also contacts[{j}])", c.name),
            ));
        }
        if let Some(why) = identifier::problem(&c.name) {
            return Err(ctx.err(&format!("{path}.name"), why));
        }
        if let Some(j) = raw.contacts[..i]
            .iter()
            .position(|d| d.name.to_uppercase() == c.name.to_uppercase())
        {
            return Err(ctx.err(
                &format!("{path}.name"),
                format!(
                    "`{}` and `{}` (contacts[{j}]) are the same constant `contact::{}` once upper-cased",
                    c.name,
                    raw.contacts[j].name,
                    c.name.to_uppercase()
                ),
            ));
        }
        let link = *index.get(c.link.as_str()).ok_or_else(|| {
            ctx.err(
                &format!("{path}.link"),
                format!("unknown link `{}`", c.link),
            )
        })?;
        contacts.push(Contact {
            name: c.name.clone(),
            link,
            point: vector(ctx, &format!("{path}.point"), &c.point, planar)?,
        });
    }
    Ok(Tree {
        links,
        contacts,
        paths,
    })
}

/// Welds fixed joints, orders links topologically (stable in file order) and numbers the dofs
/// in list order.
pub(crate) fn finish(tree: Tree, raw: &RawModel, ctx: &Ctx) -> Result<Model, ModelError> {
    let Tree {
        mut links,
        mut contacts,
        ..
    } = tree;
    let mut welded = Vec::new();
    // Weld every fixed joint into its parent, one at a time: a chain of fixed joints collapses
    // whatever the order, since a welded link's mass and children move to its parent.
    while let Some(i) = (0..links.len())
        .rev()
        .find(|&i| links[i].joint.kind == JointKind::Fixed)
    {
        let pose = links[i].joint.origin;
        let parent = links[i].parent;
        if let Some(p) = parent {
            let moved = links[i].inertia.in_frame(&pose.inverse());
            links[p].inertia = links[p].inertia.combine(&moved);
            welded.push((links[i].name.clone(), links[p].name.clone()));
        } else {
            welded.push((links[i].name.clone(), "world".to_string()));
        }
        for c in contacts.iter_mut().filter(|c| c.link == i) {
            c.point = pose.apply(c.point);
            c.link = parent.unwrap_or(usize::MAX);
        }
        for l in links.iter_mut().filter(|l| l.parent == Some(i)) {
            l.parent = parent;
            l.joint.origin = pose.compose(&l.joint.origin);
        }
        links.remove(i);
        for l in links.iter_mut() {
            if let Some(p) = l.parent.as_mut() {
                if *p > i {
                    *p -= 1;
                }
            }
        }
        for c in contacts.iter_mut() {
            if c.link != usize::MAX && c.link > i {
                c.link -= 1;
            }
        }
    }
    // A contact on a link welded to the world can never move: almost surely a modelling slip.
    if let Some(i) = contacts.iter().position(|c| c.link == usize::MAX) {
        return Err(ctx.err(
            &format!("contacts[{i}].link"),
            format!(
                "contact `{}` is on a link welded to the world by fixed joints; it can never move",
                contacts[i].name
            ),
        ));
    }
    // dof numbering in list order
    let mut nq = 0;
    let mut joint_names = Vec::new();
    for l in links.iter_mut() {
        l.joint.index = Some(nq);
        joint_names.push(l.joint.name.clone());
        nq += 1;
    }
    // topological order, stable with respect to list order
    let mut order = Vec::with_capacity(links.len());
    let mut placed = vec![false; links.len()];
    while order.len() < links.len() {
        for i in 0..links.len() {
            if !placed[i] && links[i].parent.is_none_or(|p| placed[p]) {
                placed[i] = true;
                order.push(i);
            }
        }
    }
    let sorted = reorder(&links, &mut contacts, &order);
    let leg_swap = match &raw.leg_swap {
        Some(r) => Some(leg_swap(r, raw, &sorted, &contacts, &welded, ctx)?),
        None => None,
    };
    let g = &raw.gravity;
    Ok(Model {
        name: raw.name.clone(),
        source: ctx.file.to_string(),
        planar: raw.planar,
        gravity: [g[0], g[1], if raw.planar { 0.0 } else { g[2] }],
        links: sorted,
        contacts,
        nq,
        joint_names,
        welded,
        leg_swap,
    })
}

/// `leg_swap` resolved against the finished tree, every mistake located at its key.
fn leg_swap(
    r: &crate::format::RawLegSwap,
    raw: &RawModel,
    links: &[Link],
    contacts: &[Contact],
    welded: &[(String, String)],
    ctx: &Ctx,
) -> Result<LegSwap, ModelError> {
    if !raw.planar {
        return Err(ctx.err(
            "leg_swap",
            "a leg swap needs a planar model (its relabelling is linear only in the plane)",
        ));
    }
    if let Some(l) = links.iter().find(|l| l.joint.kind != JointKind::Revolute) {
        return Err(ctx.err(
            "leg_swap",
            format!(
                "a leg swap needs revolute joints only (joint `{}` is prismatic)",
                l.joint.name
            ),
        ));
    }
    if links.iter().filter(|l| l.parent.is_none()).count() != 1 {
        return Err(ctx.err(
            "leg_swap",
            "a leg swap needs one link attached to the world (the stance leg)",
        ));
    }
    if r.feet.len() != 2 {
        return Err(ctx.err(
            "leg_swap.feet",
            format!(
                "name two contacts, the stance foot and the swing foot (got {})",
                r.feet.len()
            ),
        ));
    }
    let mut feet = [0; 2];
    for (k, name) in r.feet.iter().enumerate() {
        feet[k] = contacts
            .iter()
            .position(|c| &c.name == name)
            .ok_or_else(|| {
                ctx.err(
                    &format!("leg_swap.feet[{k}]"),
                    format!("unknown contact `{name}`"),
                )
            })?;
    }
    if feet[0] == feet[1] {
        return Err(ctx.err(
            "leg_swap.feet[1]",
            "the two feet must be different contacts",
        ));
    }
    let link_index = |at: &str, name: &str| -> Result<usize, ModelError> {
        if let Some((_, into)) = welded.iter().find(|(w, _)| w == name) {
            return Err(ctx.err(
                at,
                format!("link `{name}` is welded into `{into}` by a fixed joint; name `{into}`"),
            ));
        }
        links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| ctx.err(at, format!("unknown link `{name}`")))
    };
    let mut pairs = Vec::new();
    let mut seen: Vec<usize> = Vec::new();
    for (k, pair) in r.links.iter().enumerate() {
        let at = format!("leg_swap.links[{k}]");
        if pair.len() != 2 {
            return Err(ctx.err(
                &at,
                format!(
                    "a pair is two links [stance side, swing side] (got {})",
                    pair.len()
                ),
            ));
        }
        let a = link_index(&format!("{at}[0]"), &pair[0])?;
        let b = link_index(&format!("{at}[1]"), &pair[1])?;
        if a == b {
            return Err(ctx.err(
                &at,
                format!(
                    "`{}` paired with itself (unpaired links keep their label)",
                    pair[0]
                ),
            ));
        }
        for (i, l) in [a, b].into_iter().enumerate() {
            if seen.contains(&l) {
                return Err(ctx.err(
                    &format!("{at}[{i}]"),
                    format!("link `{}` is in two pairs", links[l].name),
                ));
            }
            seen.push(l);
        }
        pairs.push((a, b));
    }
    let (stance, swing) = (contacts[feet[0]].link, contacts[feet[1]].link);
    if !pairs.contains(&(stance, swing)) {
        return Err(ctx.err(
            "leg_swap.links",
            format!(
                "the feet's links must be a pair, [{}, {}]: the swing foot becomes the stance foot",
                links[stance].name, links[swing].name
            ),
        ));
    }
    Ok(LegSwap { feet, pairs })
}

/// The links in `order` (old indices), with parents and contacts renumbered.
pub(crate) fn reorder(links: &[Link], contacts: &mut [Contact], order: &[usize]) -> Vec<Link> {
    let mut index = vec![0; links.len()];
    for (k, &i) in order.iter().enumerate() {
        index[i] = k;
    }
    for c in contacts.iter_mut() {
        c.link = index[c.link];
    }
    order
        .iter()
        .map(|&i| {
            let mut l = links[i].clone();
            l.parent = l.parent.map(|p| index[p]);
            l
        })
        .collect()
}
