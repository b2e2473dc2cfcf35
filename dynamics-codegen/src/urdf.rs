//! URDF in: a robot description as ROS, Pinocchio, Drake and RBDL read it, converted to this
//! generator's YAML model (docs/model-format.md) and checked by the same code.
//!
//! - `<link>`: `<inertial>` (mass, the inertia tensor about the centre of mass in the frame
//!   `<origin xyz rpy>`, rotated here into the link frame: I = R I' Rᵀ); visual and collision
//!   elements are ignored. A link without `<inertial>` is massless.
//! - `<joint>`: `revolute` and `continuous` (turning about `<axis>`, default x), `prismatic`,
//!   `fixed` (welded, as in the YAML); `<origin xyz rpy>` is the child frame in the parent's, as
//!   in the YAML; `<limit>` becomes the joint's `limits`. `floating`,
//!   `planar` and `<mimic>` are errors naming the element, unless the joint is listed in `weld`
//!   (welded at its zero, as Pinocchio's reduced models lock joints).
//! - A floating base is an option ([`UrdfOptions::floating`]): six virtual joints before the
//!   root.
//! - The root link (a child of no joint) is fixed to the world; a link named `world` is the
//!   world itself (the convention of URDFs that attach their base by a `world_joint`).
//! - Names that are not identifiers (`base_link-base_fixed_joint`) have every other character
//!   replaced by `_`; two names that then collide are an error.
//!
//! Every error names the URDF file, the line and column, and the element; an error the YAML
//! check finds in the converted model is reported at the URDF element it came from.

use crate::error::ModelError;
use crate::model::{Inertia, Pose};
use std::collections::{HashMap, HashSet};

/// The YAML model converted from a URDF, and for each of its lines the URDF line it came from.
pub struct Converted {
    pub yaml: String,
    pub source_lines: Vec<usize>,
}

struct Out {
    yaml: String,
    lines: Vec<usize>,
}

impl Out {
    fn line(&mut self, at: usize, text: String) {
        self.yaml.push_str(&text);
        self.yaml.push('\n');
        self.lines.push(at);
    }
}

fn fmt(v: f64) -> String {
    // Shortest round-trip form, always with a decimal point or exponent (a YAML float).
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn list(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter().map(|x| fmt(*x)).collect::<Vec<_>>().join(", ")
    )
}

/// An identifier from a URDF name (see the module documentation).
fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) || s == "_" {
        s.insert(0, 'j');
    }
    s
}

struct Ctx<'a> {
    file: &'a str,
    doc: &'a roxmltree::Document<'a>,
}

impl Ctx<'_> {
    fn err(&self, node: roxmltree::Node, what: &str, message: impl Into<String>) -> ModelError {
        let pos = self.doc.text_pos_at(node.range().start);
        ModelError {
            file: self.file.to_string(),
            line: pos.row as usize,
            column: pos.col as usize,
            field: what.to_string(),
            message: message.into(),
        }
    }

    fn line(&self, node: roxmltree::Node) -> usize {
        self.doc.text_pos_at(node.range().start).row as usize
    }

    fn numbers(
        &self,
        node: roxmltree::Node,
        attr: &str,
        n: usize,
        what: &str,
    ) -> Result<Option<Vec<f64>>, ModelError> {
        let Some(text) = node.attribute(attr) else {
            return Ok(None);
        };
        let v: Result<Vec<f64>, _> = text.split_whitespace().map(str::parse::<f64>).collect();
        match v {
            Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(Some(v)),
            _ => Err(self.err(
                node,
                what,
                format!(
                    "`{attr}=\"{text}\"`: expected {n} finite number{}",
                    if n == 1 { "" } else { "s" }
                ),
            )),
        }
    }

    fn number(
        &self,
        node: roxmltree::Node,
        attr: &str,
        what: &str,
    ) -> Result<Option<f64>, ModelError> {
        Ok(self.numbers(node, attr, 1, what)?.map(|v| v[0]))
    }

    /// `<origin xyz rpy>` of `parent` (identity when absent).
    fn origin(
        &self,
        parent: roxmltree::Node,
        what: &str,
    ) -> Result<([f64; 3], [f64; 3]), ModelError> {
        let Some(o) = child(parent, "origin") else {
            return Ok(([0.0; 3], [0.0; 3]));
        };
        let xyz = self.numbers(o, "xyz", 3, what)?.unwrap_or(vec![0.0; 3]);
        let rpy = self.numbers(o, "rpy", 3, what)?.unwrap_or(vec![0.0; 3]);
        Ok(([xyz[0], xyz[1], xyz[2]], [rpy[0], rpy[1], rpy[2]]))
    }

    /// The `joint:` line of a URDF joint: its type (welded ones fixed), origin, axis, limits.
    fn joint_yaml(
        &self,
        j: roxmltree::Node,
        jname: &str,
        weld: &[String],
    ) -> Result<String, ModelError> {
        let what = format!("joint `{jname}`");
        let kind = j.attribute("type").unwrap_or("");
        let welded = weld.iter().any(|w| w == jname);
        if !welded {
            if let Some(m) = child(j, "mimic") {
                return Err(self.err(
                    m,
                    &what,
                    format!(
                        "mimics `{}`: mimic joints are not supported (weld it: `--weld {jname}`)",
                        m.attribute("joint").unwrap_or("?")
                    ),
                ));
            }
        }
        let kind = match (kind, welded) {
            (_, true) | ("fixed", _) => "fixed",
            ("revolute" | "continuous", _) => "revolute",
            ("prismatic", _) => "prismatic",
            ("floating" | "planar", _) => {
                return Err(self.err(j, &what, format!(
                    "type `{kind}` is not supported (a floating base is an option of the model, not a joint)"
                )))
            }
            (other, _) => {
                return Err(self.err(j, &what, format!(
                    "type `{other}`: expected revolute, continuous, prismatic or fixed"
                )))
            }
        };
        let (xyz, rpy) = self.origin(j, &what)?;
        let axis = match child(j, "axis") {
            Some(a) => self
                .numbers(a, "xyz", 3, &what)?
                .unwrap_or(vec![1.0, 0.0, 0.0]),
            None => vec![1.0, 0.0, 0.0],
        };
        let axis = if kind == "fixed" {
            String::new()
        } else {
            format!(", axis: {}", list(&axis))
        };
        // <limit>: the range for revolute and prismatic joints (a continuous joint has none),
        // |q̇| and |τ| where positive (0 is URDF's "unspecified").
        let mut limits = vec![];
        if let (Some(lim), false) = (child(j, "limit"), kind == "fixed") {
            let mut put = |key: &str, positive: bool| -> Result<(), ModelError> {
                if let Some(v) = self.number(lim, key, &what)? {
                    if !positive || v > 0.0 {
                        limits.push(format!("{key}: {}", fmt(v)));
                    }
                }
                Ok(())
            };
            if j.attribute("type") != Some("continuous") {
                put("lower", false)?;
                put("upper", false)?;
            }
            put("velocity", true)?;
            put("effort", true)?;
        }
        let limits = if limits.is_empty() {
            String::new()
        } else {
            format!(", limits: {{ {} }}", limits.join(", "))
        };
        Ok(format!(
            "    joint: {{ name: {}, type: {kind}, origin: {{ xyz: {}, rpy: {} }}{axis}{limits} }}",
            identifier(jname),
            list(&xyz),
            list(&rpy)
        ))
    }

    /// The mass lines of a URDF link: `<inertial>`'s tensor, given about the centre of mass
    /// in the frame `<origin>`, expressed in the link frame (I = R I' Rᵀ, com = xyz) by the
    /// model's own change of frame; massless without `<inertial>`.
    fn inertial_yaml(
        &self,
        l: roxmltree::Node,
        name: &str,
        out: &mut Out,
    ) -> Result<(), ModelError> {
        let what = format!("link `{name}`");
        let Some(inertial) = child(l, "inertial") else {
            out.line(self.line(l), "    mass: 0.0".into());
            return Ok(());
        };
        let at = self.line(inertial);
        let mass = child(inertial, "mass")
            .map(|m| self.number(m, "value", &what))
            .transpose()?
            .flatten()
            .unwrap_or(0.0);
        let (xyz, rpy) = self.origin(inertial, &what)?;
        let mut i = [0.0; 6];
        if let Some(n) = child(inertial, "inertia") {
            for (k, a) in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]
                .iter()
                .enumerate()
            {
                i[k] = self.number(n, a, &what)?.unwrap_or(0.0);
            }
        }
        let given = Inertia {
            mass,
            com: [0.0; 3],
            icom: [[i[0], i[1], i[2]], [i[1], i[3], i[4]], [i[2], i[4], i[5]]],
        };
        let frame = Pose {
            rot: crate::model::rpy(rpy[0], rpy[1], rpy[2]),
            pos: xyz,
        };
        let Inertia { com, icom: m, .. } = given.in_frame(&frame.inverse());
        out.line(at, format!("    mass: {}", fmt(mass)));
        out.line(at, format!("    com: {}", list(&com)));
        // A zero tensor (a point mass) is the format's default; given explicitly it would read
        // as a degenerate body.
        if m.iter().flatten().any(|v| *v != 0.0) {
            out.line(
                at,
                format!(
                    "    inertia: {}",
                    list(&[m[0][0], m[1][1], m[2][2], m[0][1], m[0][2], m[1][2]])
                ),
            );
        }
        Ok(())
    }
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.has_tag_name(tag))
}

/// How a URDF becomes a model.
#[derive(Clone, Debug, Default)]
pub struct UrdfOptions {
    /// Joints to weld at their zero whatever their type (mimic joints, a gripper's fingers).
    pub weld: Vec<String>,
    /// Set the root link free (a URDF has no floating base): six massless virtual links before
    /// it, q = (x, y, z, yaw, pitch, roll, joints…), the orientation R = Rz(yaw) Ry(pitch)
    /// Rx(roll) of the root in the world (URDF's rpy convention; singular at pitch = ±π/2),
    /// joints `floating_x` … `floating_roll`.
    pub floating: bool,
    /// Contact points (feet, end effectors): a point of a link, in the link's frame.
    pub contacts: Vec<UrdfContact>,
}

/// A contact point of a URDF model: `point` (metres, in the frame of `link`), called `name`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrdfContact {
    pub name: String,
    pub link: String,
    #[serde(default)]
    pub point: [f64; 3],
}

impl UrdfContact {
    /// The origin of `link`, named after it.
    pub fn at_origin(link: &str) -> Self {
        Self {
            name: link.to_string(),
            link: link.to_string(),
            point: [0.0; 3],
        }
    }
}

/// The overlay file beside a URDF; its format is [`UrdfOptions::from_overlay`]'s.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOverlay {
    #[serde(default)]
    floating: bool,
    #[serde(default)]
    weld: Vec<String>,
    #[serde(default)]
    contacts: Vec<RawOverlayContact>,
}

#[derive(serde::Deserialize)]
#[serde(untagged)]
enum RawOverlayContact {
    Link(String),
    Point(UrdfContact),
}

impl UrdfOptions {
    /// Reads the overlay file beside a URDF (what a URDF cannot say); errors name the file,
    /// line and column:
    ///
    /// ```yaml
    /// floating: true                  # six virtual joints before the root link
    /// weld: [finger_joint1]           # joints welded at their zero
    /// contacts:
    ///   - FL_FOOT                     # the origin of a link, named after it
    ///   - { name: heel, link: FL_LOWER_LEG, point: [0.0, 0.0, -0.16] }
    /// ```
    pub fn from_overlay(text: &str, file: &str) -> Result<Self, ModelError> {
        let raw: RawOverlay = serde_yaml::from_str(text).map_err(|e| {
            let (line, column) = e.location().map_or((0, 0), |l| (l.line(), l.column()));
            let message = e.to_string();
            // serde's untagged enums say only that no form matched: say which forms exist.
            let message = if message.contains("did not match any variant") {
                "a contact is a link name or { name, link, point: [x, y, z] }".to_string()
            } else {
                message
            };
            ModelError {
                file: file.to_string(),
                line,
                column,
                field: String::new(),
                message,
            }
        })?;
        Ok(Self {
            weld: raw.weld,
            floating: raw.floating,
            contacts: raw
                .contacts
                .into_iter()
                .map(|c| match c {
                    RawOverlayContact::Link(l) => UrdfContact::at_origin(&l),
                    RawOverlayContact::Point(p) => p,
                })
                .collect(),
        })
    }

    /// [`UrdfOptions::from_overlay`] of a file.
    pub fn from_overlay_file(path: impl AsRef<std::path::Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ModelError {
            file: file.clone(),
            line: 0,
            column: 0,
            field: String::new(),
            message: e.to_string(),
        })?;
        Self::from_overlay(&text, &file)
    }

    /// These options with `more`'s welds and contacts added and its floating flag or-ed in.
    pub fn merged(mut self, more: UrdfOptions) -> Self {
        self.weld.extend(more.weld);
        self.contacts.extend(more.contacts);
        self.floating |= more.floating;
        self
    }
}

/// The virtual joints of [`UrdfOptions::floating`]: name, type, axis.
pub const FLOATING_JOINTS: [(&str, &str, [f64; 3]); 6] = [
    ("floating_x", "prismatic", [1.0, 0.0, 0.0]),
    ("floating_y", "prismatic", [0.0, 1.0, 0.0]),
    ("floating_z", "prismatic", [0.0, 0.0, 1.0]),
    ("floating_yaw", "revolute", [0.0, 0.0, 1.0]),
    ("floating_pitch", "revolute", [0.0, 1.0, 0.0]),
    ("floating_roll", "revolute", [1.0, 0.0, 0.0]),
];

/// Converts a URDF document.
pub fn to_yaml(text: &str, file: &str, o: &UrdfOptions) -> Result<Converted, ModelError> {
    let weld = &o.weld;
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let p = e.pos();
        ModelError {
            file: file.to_string(),
            line: p.row as usize,
            column: p.col as usize,
            field: "xml".into(),
            message: e.to_string(),
        }
    })?;
    let ctx = Ctx { file, doc: &doc };
    let robot = doc.root_element();
    if !robot.has_tag_name("robot") {
        return Err(ctx.err(
            robot,
            "robot",
            format!(
                "the root element is <{}>, not <robot>",
                robot.tag_name().name()
            ),
        ));
    }
    let name_of = |n: roxmltree::Node, what: &str| -> Result<String, ModelError> {
        n.attribute("name")
            .map(str::to_string)
            .ok_or_else(|| ctx.err(n, what, "has no `name`"))
    };
    let robot_name = identifier(&name_of(robot, "robot")?);
    let links: Vec<roxmltree::Node> = robot
        .children()
        .filter(|n| n.has_tag_name("link"))
        .collect();
    let joints: Vec<roxmltree::Node> = robot
        .children()
        .filter(|n| n.has_tag_name("joint"))
        .collect();
    // Names, their identifiers, and collisions after sanitising.
    let mut link_ids: HashMap<String, String> = HashMap::new();
    let mut taken: HashSet<String> = HashSet::new();
    for &l in &links {
        let name = name_of(l, "link")?;
        if name == "world" {
            continue;
        }
        let id = identifier(&name);
        if !taken.insert(id.clone()) || link_ids.insert(name.clone(), id.clone()).is_some() {
            return Err(ctx.err(
                l,
                &format!("link `{name}`"),
                format!("a second link named `{id}`"),
            ));
        }
    }
    let mut joint_taken: HashSet<String> = HashSet::new();
    // child link → (joint node, parent link name)
    let mut parent_of: HashMap<String, (roxmltree::Node, String)> = HashMap::new();
    for &j in &joints {
        let name = name_of(j, "joint")?;
        let what = format!("joint `{name}`");
        let id = identifier(&name);
        if !joint_taken.insert(id.clone()) {
            return Err(ctx.err(j, &what, format!("a second joint named `{id}`")));
        }
        let link_attr = |tag: &str| -> Result<String, ModelError> {
            let n = child(j, tag).ok_or_else(|| ctx.err(j, &what, format!("has no <{tag}>")))?;
            n.attribute("link")
                .map(str::to_string)
                .ok_or_else(|| ctx.err(n, &what, format!("<{tag}> has no `link`")))
        };
        let (p, c) = (link_attr("parent")?, link_attr("child")?);
        for l in [&p, &c] {
            if l != "world" && !link_ids.contains_key(l) {
                return Err(ctx.err(
                    j,
                    &what,
                    format!("names link `{l}`, which the file does not define"),
                ));
            }
        }
        if c == "world" {
            return Err(ctx.err(j, &what, "`world` cannot be a child"));
        }
        if parent_of.insert(c.clone(), (j, p)).is_some() {
            return Err(ctx.err(
                j,
                &what,
                format!("link `{c}` is the child of a second joint"),
            ));
        }
    }
    let mut out = Out {
        yaml: String::new(),
        lines: Vec::new(),
    };
    let top = ctx.line(robot);
    out.line(
        top,
        format!("# Converted from {file} by {}.", crate::GENERATOR),
    );
    out.line(top, format!("name: {robot_name}"));
    out.line(top, "gravity: [0.0, 0.0, -9.81]".into());
    out.line(top, "links:".into());
    if o.floating {
        let roots = links
            .iter()
            .filter(|l| {
                l.attribute("name")
                    .is_some_and(|n| n != "world" && !parent_of.contains_key(n))
            })
            .count();
        let attached = parent_of.values().any(|(_, p)| p == "world");
        if roots != 1 || attached {
            return Err(ctx.err(
                robot,
                "floating",
                format!(
                    "a floating base needs exactly one root link and nothing attached to \
                     `world` (found {roots} root links{})",
                    if attached {
                        " and a joint to `world`"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let mut parent = "world";
        for (name, kind, axis) in FLOATING_JOINTS {
            if taken.contains(name) || joint_taken.contains(name) {
                return Err(ctx.err(
                    robot,
                    "floating",
                    format!("the floating base adds `{name}`, which the file already has"),
                ));
            }
            out.line(top, format!("  - name: {name}"));
            out.line(top, format!("    parent: {parent}"));
            out.line(
                top,
                format!(
                    "    joint: {{ name: {name}, type: {kind}, axis: {} }}",
                    list(&axis)
                ),
            );
            out.line(top, "    mass: 0.0".into());
            parent = name;
        }
    }
    for &l in &links {
        let name = name_of(l, "link")?;
        if name == "world" {
            continue;
        }
        let id = &link_ids[&name];
        let at = ctx.line(l);
        out.line(at, format!("  - name: {id}"));
        match parent_of.get(&name) {
            None if o.floating => {
                out.line(at, format!("    parent: {}", FLOATING_JOINTS[5].0));
                out.line(
                    at,
                    format!("    joint: {{ name: {id}_to_floating_base, type: fixed }}"),
                );
            }
            None => {
                out.line(at, "    parent: world".into());
                out.line(
                    at,
                    format!("    joint: {{ name: {id}_to_world, type: fixed }}"),
                );
            }
            Some((j, p)) => {
                let jname = name_of(*j, "joint")?;
                let jat = ctx.line(*j);
                let parent = if p == "world" {
                    "world".to_string()
                } else {
                    link_ids[p].clone()
                };
                out.line(jat, format!("    parent: {parent}"));
                out.line(jat, ctx.joint_yaml(*j, &jname, weld)?);
            }
        }
        ctx.inertial_yaml(l, &name, &mut out)?;
    }
    if !o.contacts.is_empty() {
        out.line(top, "contacts:".into());
    }
    for c in &o.contacts {
        let Some(id) = link_ids.get(&c.link) else {
            let l = &c.link;
            return Err(ctx.err(robot, "contacts", format!("`{l}` is no link of the file")));
        };
        let name = if c.name == c.link { id } else { &c.name };
        let [px, py, pz] = c.point;
        out.line(
            top,
            format!("  - {{ name: {name}, link: {id}, point: [{px:?}, {py:?}, {pz:?}] }}"),
        );
    }
    for w in weld {
        if !joints
            .iter()
            .any(|j| j.attribute("name") == Some(w.as_str()))
        {
            return Err(ctx.err(robot, "weld", format!("`{w}` is no joint of the file")));
        }
    }
    Ok(Converted {
        yaml: out.yaml,
        source_lines: out.lines,
    })
}

/// A URDF file as a checked model: converted, then checked as a YAML model would be; an error
/// of the check is reported at the URDF line the offending YAML line came from.
pub fn model(text: &str, file: &str, o: &UrdfOptions) -> Result<crate::Model, ModelError> {
    let c = to_yaml(text, file, o)?;
    crate::Model::from_yaml(&c.yaml, file).map_err(|mut e| {
        e.line = c
            .source_lines
            .get(e.line.saturating_sub(1))
            .copied()
            .unwrap_or(0);
        e.column = 1;
        e
    })
}
