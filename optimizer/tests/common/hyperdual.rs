//! Hyper-dual numbers f + a ε₁ + b ε₂ + c ε₁ε₂ (ε₁² = ε₂² = 0): one evaluation gives f, ∂f/∂xⱼ,
//! ∂f/∂xₖ and ∂²f/∂xⱼ∂xₖ exactly, so test problems are written once and differentiated here,
//! independently of the solver.
#![allow(dead_code)]

use std::ops::{Add, Div, Mul, Neg, Sub};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hd {
    pub v: f64,
    pub a: f64,
    pub b: f64,
    pub ab: f64,
}

impl Hd {
    pub const fn c(v: f64) -> Self {
        Self {
            v,
            a: 0.0,
            b: 0.0,
            ab: 0.0,
        }
    }
    fn chain(self, f: f64, df: f64, d2f: f64) -> Self {
        Self {
            v: f,
            a: df * self.a,
            b: df * self.b,
            ab: df * self.ab + d2f * self.a * self.b,
        }
    }
    pub fn sin(self) -> Self {
        self.chain(self.v.sin(), self.v.cos(), -self.v.sin())
    }
    pub fn cos(self) -> Self {
        self.chain(self.v.cos(), -self.v.sin(), -self.v.cos())
    }
    pub fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    pub fn ln(self) -> Self {
        self.chain(self.v.ln(), 1.0 / self.v, -1.0 / (self.v * self.v))
    }
    pub fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.v))
    }
    pub fn powi(self, k: i32) -> Self {
        let kf = k as f64;
        self.chain(
            self.v.powi(k),
            kf * self.v.powi(k - 1),
            kf * (kf - 1.0) * self.v.powi(k - 2),
        )
    }
    pub fn powf(self, p: f64) -> Self {
        self.chain(
            self.v.powf(p),
            p * self.v.powf(p - 1.0),
            p * (p - 1.0) * self.v.powf(p - 2.0),
        )
    }
    pub fn sq(self) -> Self {
        self * self
    }
}

impl Add for Hd {
    type Output = Hd;
    fn add(self, o: Hd) -> Hd {
        Hd {
            v: self.v + o.v,
            a: self.a + o.a,
            b: self.b + o.b,
            ab: self.ab + o.ab,
        }
    }
}
impl Sub for Hd {
    type Output = Hd;
    fn sub(self, o: Hd) -> Hd {
        Hd {
            v: self.v - o.v,
            a: self.a - o.a,
            b: self.b - o.b,
            ab: self.ab - o.ab,
        }
    }
}
impl Mul for Hd {
    type Output = Hd;
    fn mul(self, o: Hd) -> Hd {
        Hd {
            v: self.v * o.v,
            a: self.a * o.v + self.v * o.a,
            b: self.b * o.v + self.v * o.b,
            ab: self.ab * o.v + self.a * o.b + self.b * o.a + self.v * o.ab,
        }
    }
}
impl Div for Hd {
    type Output = Hd;
    fn div(self, o: Hd) -> Hd {
        self * o.chain(1.0 / o.v, -1.0 / (o.v * o.v), 2.0 / (o.v * o.v * o.v))
    }
}
impl Neg for Hd {
    type Output = Hd;
    fn neg(self) -> Hd {
        Hd {
            v: -self.v,
            a: -self.a,
            b: -self.b,
            ab: -self.ab,
        }
    }
}
macro_rules! scalar_ops {
    ($($tr:ident $f:ident),*) => {$(
        impl $tr<f64> for Hd { type Output = Hd; fn $f(self, o: f64) -> Hd { self.$f(Hd::c(o)) } }
        impl $tr<Hd> for f64 { type Output = Hd; fn $f(self, o: Hd) -> Hd { Hd::c(self).$f(o) } }
    )*};
}
scalar_ops!(Add add, Sub sub, Mul mul, Div div);

/// Seeds variables j (ε₁) and k (ε₂).
pub fn seed(x: &[f64], j: Option<usize>, k: Option<usize>) -> Vec<Hd> {
    x.iter()
        .enumerate()
        .map(|(i, &v)| Hd {
            v,
            a: if Some(i) == j { 1.0 } else { 0.0 },
            b: if Some(i) == k { 1.0 } else { 0.0 },
            ab: 0.0,
        })
        .collect()
}
