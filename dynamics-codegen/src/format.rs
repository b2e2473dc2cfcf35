//! The YAML model format as written by users (documented in `docs/model-format.md`).
//! Unknown keys are rejected by serde; values are checked in [`crate::model`].

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    pub name: String,
    #[serde(default)]
    pub planar: bool,
    pub gravity: Vec<f64>,
    /// A link name, or `{ link: NAME, at: CONTACT | [x, y(, z)] }`.
    #[serde(default)]
    pub base: Option<serde_yaml::Value>,
    pub links: Vec<RawLink>,
    #[serde(default)]
    pub contacts: Vec<RawContact>,
    /// `{ feet: [STANCE, SWING], links: [[A, B], …] }`: how the labels move when two legs
    /// exchange roles (the walking layer's relabelling, checked in [`crate::model`]).
    #[serde(default)]
    pub leg_swap: Option<RawLegSwap>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLegSwap {
    /// The contacts of the stance and swing feet.
    pub feet: Vec<String>,
    /// Pairs (stance side, swing side) of links that exchange labels; the rest keep theirs.
    #[serde(default)]
    pub links: Vec<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLink {
    pub name: String,
    pub parent: String,
    pub joint: RawJoint,
    pub mass: f64,
    #[serde(default)]
    pub com: Option<Vec<f64>>,
    /// Planar: the scalar I_zz; spatial: `[ixx, iyy, izz, ixy, ixz, iyz]`; about the COM.
    #[serde(default)]
    pub inertia: Option<serde_yaml::Value>,
    #[serde(default)]
    pub shape: Option<RawShape>,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
pub enum RawJointType {
    Revolute,
    Prismatic,
    Fixed,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: RawJointType,
    /// Planar: `[x, y]`; spatial: `{ xyz: [..], rpy: [..] }`.
    #[serde(default)]
    pub origin: Option<serde_yaml::Value>,
    /// Planar only: rotation of the joint frame about z, radians.
    #[serde(default)]
    pub angle: Option<f64>,
    #[serde(default)]
    pub axis: Option<Vec<f64>>,
    #[serde(default)]
    pub actuated: Option<bool>,
    /// `{ lower, upper, velocity, effort }`, each optional (URDF's `<limit>`).
    #[serde(default)]
    pub limits: Option<RawLimits>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLimits {
    #[serde(default)]
    pub lower: Option<f64>,
    #[serde(default)]
    pub upper: Option<f64>,
    #[serde(default)]
    pub velocity: Option<f64>,
    #[serde(default)]
    pub effort: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawShape {
    #[serde(default)]
    pub ellipsoid: Option<LengthRadius>,
    #[serde(default)]
    pub cylinder: Option<LengthRadius>,
    #[serde(default, rename = "box")]
    pub cuboid: Option<BoxSize>,
    #[serde(default)]
    pub rod: Option<Length>,
    /// `point: {}` or `point: null`.
    #[serde(default)]
    pub point: Option<serde_yaml::Value>,
    #[serde(default)]
    pub along: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LengthRadius {
    pub length: f64,
    pub radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Length {
    pub length: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSize {
    pub size: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    pub name: String,
    pub link: String,
    pub point: Vec<f64>,
}
