//! The scalar the recursive algorithms are written over.
//!
//! Every algorithm in [`crate::algorithms`] is generic over [`Scalar`]: run with `f64` it is the
//! numeric runtime implementation (the oracle and benchmark baseline); run with
//! [`crate::expr::Expr`] it records the symbolic expression DAG that the emitter turns into
//! straight-line Rust.

use std::fmt::Debug;
use std::ops::{Add, Div, Mul, Neg, Sub};

pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    fn constant(v: f64) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn sqrt(self) -> Self;

    /// A readable name for this value in generated code (`v_torso_wz`); numbers ignore it.
    fn named(self, _name: &dyn Fn() -> String) -> Self {
        self
    }
    /// Whether this value is a known constant (folded in generated code; numbers: never), for
    /// algorithms whose cheapest form depends on it.
    fn is_constant(self) -> bool {
        false
    }
    /// Starts a pass of an algorithm: generated code gets a banner comment before the first
    /// statement computed in it. Numbers ignore it.
    fn section(_title: &str) {}

    fn zero() -> Self {
        Self::constant(0.0)
    }
    fn one() -> Self {
        Self::constant(1.0)
    }
}

impl Scalar for f64 {
    fn constant(v: f64) -> Self {
        v
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// Names the six components of a spatial motion vector (ω; v) `{base}_wx` … `{base}_vz`.
pub fn name_motion<S: Scalar>(v: [S; 6], base: &str) -> [S; 6] {
    name_components(v, base, ["wx", "wy", "wz", "vx", "vy", "vz"])
}

/// Names the six components of a spatial force vector (n; f) `{base}_nx` … `{base}_fz`.
pub fn name_force<S: Scalar>(f: [S; 6], base: &str) -> [S; 6] {
    name_components(f, base, ["nx", "ny", "nz", "fx", "fy", "fz"])
}

fn name_components<S: Scalar>(v: [S; 6], base: &str, parts: [&str; 6]) -> [S; 6] {
    let mut k = 0;
    v.map(|x| {
        let part = parts[k];
        k += 1;
        x.named(&|| format!("{base}_{part}"))
    })
}
