//! The symbolic middle: a hash-consed expression DAG with constant folding.
//!
//! Every node is created through [`Graph::intern`], so structurally equal subexpressions are one
//! node (common-subexpression sharing for free), and the smart constructors fold constants and the
//! structural zeros and ones of the model away before a node is ever made. `sin q` and `cos q` of a
//! joint are single nodes, emitted once (as one `sin_cos`). Node ids are created after their
//! operands, so id order is a topological order.
//!
//! The graph lives in a thread-local so that [`Expr`] can implement the arithmetic operators and
//! the recursive algorithms can be written once, generic over [`crate::scalar::Scalar`].
//!
//! Constants fold exactly: each keeps an exact rational value beside its f64 — the decimal the
//! model wrote (the shortest decimal that rounds to the number) and the exact sums, products
//! and quotients of those — so `20 × 0.36` is emitted as `7.2`, not `7.199999999999999`, and a
//! cancellation the algebra makes exact (`(a + b) − a − b`) folds to 0 instead of `8.9e-16`.

use crate::scalar::Scalar;
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{ToPrimitive, Zero};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A node of the expression DAG (an index into the thread's current [`Graph`]).
#[derive(Copy, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Expr(pub(crate) u32);

#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// A constant, stored as its bit pattern (−0.0 is normalised to 0.0).
    Const(u64),
    /// An input of the generated function (index into [`Graph::inputs`]).
    Input(u32),
    Add(Expr, Expr),
    Sub(Expr, Expr),
    Mul(Expr, Expr),
    Div(Expr, Expr),
    Neg(Expr),
    Sin(Expr),
    Cos(Expr),
    Sqrt(Expr),
}

#[derive(Default)]
pub struct Graph {
    pub nodes: Vec<Node>,
    map: HashMap<Node, u32>,
    /// Rust source of each input (e.g. `q[2]`) and a readable name for it.
    pub inputs: Vec<(String, String)>,
    /// Optional readable names for nodes (first hint wins), used by the emitter.
    pub names: HashMap<u32, String>,
    /// The exact value of constant nodes (absent where it would grow too long).
    exact: HashMap<u32, BigRational>,
    /// Titles of the algorithms' passes ([`section`]) and the pass each node was made in.
    pub sections: Vec<String>,
    pub node_section: Vec<u32>,
    current: u32,
}

/// A readable label of a node: an input's name (`q_stance_knee`), else `e<id>`.
pub fn label(e: Expr) -> String {
    with_graph(|g| match g.node(e) {
        Node::Input(k) => g.inputs[k as usize].1.clone(),
        _ => format!("e{}", e.0),
    })
}

/// Nodes in the graph so far (a node made later has an id at least this).
pub fn node_count() -> usize {
    with_graph(|g| g.nodes.len())
}

/// The name hint given to a node, if any.
pub fn hint(e: Expr) -> Option<String> {
    with_graph(|g| g.names.get(&e.0).cloned())
}

/// Starts a pass: the nodes made from now on belong to it (the emitter writes its title as a
/// banner comment before the first statement of the pass).
pub fn section(title: &str) {
    with_graph(|g| {
        if g.sections.is_empty() {
            g.sections.push(String::new());
        }
        g.current = index_of(&mut g.sections, title) as u32;
    })
}

/// The index of `title` in `list`, appended if it is not there yet.
pub(crate) fn index_of(list: &mut Vec<String>, title: &str) -> usize {
    match list.iter().position(|t| t == title) {
        Some(k) => k,
        None => {
            list.push(title.to_string());
            list.len() - 1
        }
    }
}

/// Exact values longer than this many bits (numerator or denominator) are dropped: the
/// constant then folds in f64 from there on.
const EXACT_BITS: u64 = 1024;

/// The shortest decimal that rounds to `v`, as an exact rational (`None` for ±∞ and NaN).
fn decimal(v: f64) -> Option<BigRational> {
    if !v.is_finite() {
        return None;
    }
    // `{:e}` prints the shortest round-trip digits: d.ddde±x
    let text = format!("{v:e}");
    let (mantissa, exponent) = text.split_once('e')?;
    let exponent: i32 = exponent.parse().ok()?;
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    let digits: BigInt = format!("{int}{frac}").parse().ok()?;
    let shift = exponent - frac.len() as i32;
    let ten = BigInt::from(10);
    Some(if shift >= 0 {
        BigRational::from_integer(digits * num_traits::pow(ten, shift as usize))
    } else {
        BigRational::new(digits, num_traits::pow(ten, (-shift) as usize))
    })
}

thread_local! {
    static GRAPH: RefCell<Option<Graph>> = const { RefCell::new(None) };
}

fn with_graph<R>(f: impl FnOnce(&mut Graph) -> R) -> R {
    GRAPH.with(|g| {
        let mut g = g.borrow_mut();
        let g = g
            .as_mut()
            .expect("symbolic expression used outside expr::record (internal error)");
        f(g)
    })
}

/// Runs `build` with a fresh graph on this thread and returns its result with the graph.
pub fn record<R>(build: impl FnOnce() -> R) -> (R, Graph) {
    GRAPH.with(|g| {
        let previous = g.borrow_mut().replace(Graph::default());
        assert!(previous.is_none(), "expr::record does not nest");
    });
    let out = build();
    let graph = GRAPH.with(|g| g.borrow_mut().take()).unwrap_or_default();
    (out, graph)
}

/// Re-enters a graph previously returned by [`record`] (to extend it, e.g. with derivatives).
pub fn extend<R>(graph: Graph, build: impl FnOnce() -> R) -> (R, Graph) {
    GRAPH.with(|g| {
        let previous = g.borrow_mut().replace(graph);
        assert!(previous.is_none(), "expr::extend does not nest");
    });
    let out = build();
    let graph = GRAPH.with(|g| g.borrow_mut().take()).unwrap_or_default();
    (out, graph)
}

impl Graph {
    fn intern(&mut self, node: Node) -> Expr {
        if let Some(&id) = self.map.get(&node) {
            return Expr(id);
        }
        let id = self.nodes.len() as u32;
        self.nodes.push(node);
        self.node_section.push(self.current);
        self.map.insert(node, id);
        Expr(id)
    }

    pub fn node(&self, e: Expr) -> Node {
        self.nodes[e.0 as usize]
    }

    fn exact_of(&self, e: Expr) -> Option<BigRational> {
        self.exact.get(&e.0).cloned()
    }

    pub fn constant_value(&self, e: Expr) -> Option<f64> {
        match self.node(e) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }
}

impl Expr {
    /// A named input of the generated function; `source` is its Rust expression (`q[0]`).
    pub fn input(source: &str, name: &str) -> Expr {
        with_graph(|g| {
            let idx = match g.inputs.iter().position(|(s, _)| s == source) {
                Some(i) => i,
                None => {
                    g.inputs.push((source.to_string(), name.to_string()));
                    g.inputs.len() - 1
                }
            };
            g.intern(Node::Input(idx as u32))
        })
    }

    pub fn constant(v: f64) -> Expr {
        let v = if v == 0.0 { 0.0 } else { v };
        with_graph(|g| {
            let e = g.intern(Node::Const(v.to_bits()));
            if let std::collections::hash_map::Entry::Vacant(slot) = g.exact.entry(e.0) {
                if let Some(r) = decimal(v) {
                    slot.insert(r);
                }
            }
            e
        })
    }

    /// The constant of exact value `r` (its f64 the nearest to r).
    fn exact(r: BigRational) -> Expr {
        let v = r.to_f64().unwrap_or(f64::NAN);
        if r.numer().bits() > EXACT_BITS || r.denom().bits() > EXACT_BITS || !v.is_finite() {
            return Expr::constant(v);
        }
        let v = if v == 0.0 { 0.0 } else { v };
        with_graph(|g| {
            let e = g.intern(Node::Const(v.to_bits()));
            g.exact.entry(e.0).or_insert(r);
            e
        })
    }

    /// `op` of two constants: exactly when both are exact, else in f64.
    fn fold(
        a: Expr,
        b: Expr,
        exact: impl Fn(&BigRational, &BigRational) -> Option<BigRational>,
        float: impl Fn(f64, f64) -> f64,
    ) -> Expr {
        let (ea, eb) = with_graph(|g| (g.exact_of(a), g.exact_of(b)));
        if let (Some(x), Some(y)) = (ea, eb) {
            if let Some(r) = exact(&x, &y) {
                return Expr::exact(r);
            }
        }
        Expr::constant(float(a.value().unwrap(), b.value().unwrap()))
    }

    pub fn node(self) -> Node {
        with_graph(|g| g.node(self))
    }

    pub fn value(self) -> Option<f64> {
        match self.node() {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    pub fn is_const(self, v: f64) -> bool {
        self.value() == Some(v)
    }

    pub fn is_zero(self) -> bool {
        self.is_const(0.0)
    }

    /// Gives the node a readable name for the emitted code (the first name given wins).
    pub fn named(self, name: impl FnOnce() -> String) -> Expr {
        with_graph(|g| {
            if !matches!(g.node(self), Node::Const(_) | Node::Input(_)) {
                g.names.entry(self.0).or_insert_with(name);
            }
        });
        self
    }

    fn make(node: Node) -> Expr {
        with_graph(|g| g.intern(node))
    }

    fn ordered(a: Expr, b: Expr) -> (Expr, Expr) {
        if a.0 <= b.0 {
            (a, b)
        } else {
            (b, a)
        }
    }

    fn neg_of(self) -> Option<Expr> {
        match self.node() {
            Node::Neg(x) => Some(x),
            _ => None,
        }
    }
}

impl Add for Expr {
    type Output = Expr;
    fn add(self, b: Expr) -> Expr {
        let a = self;
        match (a.value(), b.value()) {
            (Some(_), Some(_)) => return Expr::fold(a, b, |x, y| Some(x + y), |x, y| x + y),
            (Some(0.0), _) => return b,
            (_, Some(0.0)) => return a,
            _ => {}
        }
        // gather constants: c + (d + x) = (c + d) + x, c + (x − d) = (c − d) + x
        for (c, other) in [(a, b), (b, a)] {
            if let (Some(_), Some((d, x))) = (c.value(), other.constant_term()) {
                return (c + d) + x;
            }
        }
        // x + (−c) is written x − c
        match (a.value(), b.value()) {
            (Some(c), _) if c < 0.0 => return Expr::make(Node::Sub(b, -a)),
            (_, Some(c)) if c < 0.0 => return Expr::make(Node::Sub(a, -b)),
            _ => {}
        }
        if let Some(nb) = b.neg_of() {
            return a - nb;
        }
        if let Some(na) = a.neg_of() {
            return b - na;
        }
        let (a, b) = Expr::ordered(a, b);
        Expr::make(Node::Add(a, b))
    }
}

impl Expr {
    /// `(d, x)` when this node is `d + x` or `x − d` (as `−d + x`) with a constant d.
    fn constant_term(self) -> Option<(Expr, Expr)> {
        match self.node() {
            Node::Add(p, q) => match (p.value(), q.value()) {
                (Some(_), None) => Some((p, q)),
                (None, Some(_)) => Some((q, p)),
                _ => None,
            },
            Node::Sub(p, q) => q.value().filter(|_| p.value().is_none()).map(|_| (-q, p)),
            _ => None,
        }
    }
}

impl Sub for Expr {
    type Output = Expr;
    fn sub(self, b: Expr) -> Expr {
        let a = self;
        if a == b {
            return Expr::constant(0.0);
        }
        match (a.value(), b.value()) {
            (Some(_), Some(_)) => return Expr::fold(a, b, |x, y| Some(x - y), |x, y| x - y),
            (Some(0.0), _) => return -b,
            (_, Some(0.0)) => return a,
            (_, Some(y)) if y < 0.0 => return a + (-b),
            _ => {}
        }
        // (d + x) − c = (d − c) + x
        if let (Some(_), Some((d, x))) = (b.value(), a.constant_term()) {
            return (d - b) + x;
        }
        if let Some(nb) = b.neg_of() {
            return a + nb;
        }
        if let Some(na) = a.neg_of() {
            return -(na + b);
        }
        Expr::make(Node::Sub(a, b))
    }
}

impl Mul for Expr {
    type Output = Expr;
    fn mul(self, b: Expr) -> Expr {
        let a = self;
        match (a.value(), b.value()) {
            (Some(_), Some(_)) => return Expr::fold(a, b, |x, y| Some(x * y), |x, y| x * y),
            (Some(0.0), _) | (_, Some(0.0)) => return Expr::constant(0.0),
            (Some(1.0), _) => return b,
            (_, Some(1.0)) => return a,
            (Some(-1.0), _) => return -b,
            (_, Some(-1.0)) => return -a,
            (Some(x), _) if x < 0.0 => return -((-a) * b),
            (_, Some(y)) if y < 0.0 => return -(a * (-b)),
            _ => {}
        }
        // x · (c / x) = c and (x · z) · (c / x) = c · z: the articulated-inertia projection
        // I − U D⁻¹ Uᵀ along the joint axis (U's component along it is D)
        for (x, y) in [(a, b), (b, a)] {
            if let Node::Div(num, den) = y.node() {
                if num.value().is_some() {
                    if den == x {
                        return num;
                    }
                    if let Node::Mul(p, q) = x.node() {
                        if p == den {
                            return num * q;
                        }
                        if q == den {
                            return num * p;
                        }
                    }
                }
            }
        }
        match (a.neg_of(), b.neg_of()) {
            (Some(x), Some(y)) => return x * y,
            (Some(x), None) => return -(x * b),
            (None, Some(y)) => return -(a * y),
            _ => {}
        }
        let (a, b) = Expr::ordered(a, b);
        Expr::make(Node::Mul(a, b))
    }
}

impl Div for Expr {
    type Output = Expr;
    fn div(self, b: Expr) -> Expr {
        let a = self;
        match (a.value(), b.value()) {
            (Some(_), Some(y)) if y != 0.0 => {
                return Expr::fold(a, b, |x, y| (!y.is_zero()).then(|| x / y), |x, y| x / y)
            }
            (Some(0.0), _) => return Expr::constant(0.0),
            (_, Some(1.0)) => return a,
            (_, Some(-1.0)) => return -a,
            _ => {}
        }
        if a == b {
            return Expr::constant(1.0);
        }
        match (a.neg_of(), b.neg_of()) {
            (Some(x), Some(y)) => return x / y,
            (Some(x), None) => return -(x / b),
            (None, Some(y)) => return -(a / y),
            _ => {}
        }
        Expr::make(Node::Div(a, b))
    }
}

impl Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        if let Some(v) = self.value() {
            return match with_graph(|g| g.exact_of(self)) {
                Some(r) => Expr::exact(-r),
                None => Expr::constant(-v),
            };
        }
        match self.node() {
            Node::Neg(x) => x,
            Node::Sub(x, y) => Expr::make(Node::Sub(y, x)),
            _ => Expr::make(Node::Neg(self)),
        }
    }
}

impl std::fmt::Debug for Expr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "e{}", self.0)
    }
}

impl Scalar for Expr {
    fn constant(v: f64) -> Self {
        Expr::constant(v)
    }
    fn named(self, name: &dyn Fn() -> String) -> Self {
        Expr::named(self, name)
    }
    fn is_constant(self) -> bool {
        self.value().is_some()
    }
    fn section(title: &str) {
        section(title)
    }
    fn sin(self) -> Self {
        match self.value() {
            Some(v) => Expr::constant(v.sin()),
            None => Expr::make(Node::Sin(self)),
        }
    }
    fn cos(self) -> Self {
        match self.value() {
            Some(v) => Expr::constant(v.cos()),
            None => Expr::make(Node::Cos(self)),
        }
    }
    fn sqrt(self) -> Self {
        match self.value() {
            Some(v) => Expr::constant(v.sqrt()),
            None => Expr::make(Node::Sqrt(self)),
        }
    }
}

/// Evaluates expressions numerically for given input values (used by tests of the DAG itself).
pub fn evaluate(graph: &Graph, inputs: &[f64], outputs: &[Expr]) -> Vec<f64> {
    let max = outputs
        .iter()
        .map(|e| e.0)
        .max()
        .map_or(0, |m| m as usize + 1);
    let mut val = vec![0.0; max];
    for (i, node) in graph.nodes.iter().take(max).enumerate() {
        let v = |e: &Expr| val[e.0 as usize];
        val[i] = match node {
            Node::Const(b) => f64::from_bits(*b),
            Node::Input(k) => inputs[*k as usize],
            Node::Add(a, b) => v(a) + v(b),
            Node::Sub(a, b) => v(a) - v(b),
            Node::Mul(a, b) => v(a) * v(b),
            Node::Div(a, b) => v(a) / v(b),
            Node::Neg(a) => -v(a),
            Node::Sin(a) => v(a).sin(),
            Node::Cos(a) => v(a).cos(),
            Node::Sqrt(a) => v(a).sqrt(),
        };
    }
    outputs.iter().map(|e| val[e.0 as usize]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folds_structural_zeros_and_ones_and_shares() {
        let ((a, b, c, d), g) = record(|| {
            let x = Expr::input("x", "x");
            let y = Expr::input("y", "y");
            let zero = Expr::constant(0.0);
            let one = Expr::constant(1.0);
            let a = x * one + zero * y; // = x
            let b = (x * y) + (y * x); // shares x*y
            let c = x - x; // = 0
            let d = -(-x); // = x
            (a, b, c, d)
        });
        assert_eq!(g.node(a), Node::Input(0));
        assert!(matches!(g.node(b), Node::Add(p, q) if p == q));
        assert_eq!(g.constant_value(c), Some(0.0));
        assert_eq!(g.node(d), Node::Input(0));
    }

    #[test]
    fn gathers_constants_of_sums() {
        let ((a, b), g) = record(|| {
            let x = Expr::input("x", "x");
            let a = (Expr::constant(20.0) + x) - Expr::constant(16.0); // 4 + x
            let b = Expr::constant(1.0) + (x - Expr::constant(3.0)); // −2 + x
            (a, b)
        });
        let consts = |p: Expr, q: Expr| [g.constant_value(p), g.constant_value(q)];
        assert!(
            matches!(g.node(a), Node::Add(p, q) if consts(p, q).contains(&Some(4.0))),
            "one addition of 4"
        );
        assert!(matches!(g.node(b), Node::Sub(_, q) if g.constant_value(q) == Some(2.0)));
    }

    #[test]
    fn constants_fold_in_exact_decimal_arithmetic() {
        let ((a, b, c), g) = record(|| {
            let x = Expr::input("x", "x");
            // 20 × 0.36 is 7.199999999999999 in f64; the model means 7.2
            let a = Expr::constant(20.0) * Expr::constant(0.36);
            // (0.1 + 0.2) − 0.3 is 5.6e-17 in f64
            let b = (Expr::constant(0.1) + Expr::constant(0.2)) - Expr::constant(0.3);
            // gathered constants too: (0.1 + x) + 0.2 − 0.3 = x
            let c = ((Expr::constant(0.1) + x) + Expr::constant(0.2)) - Expr::constant(0.3);
            (a, b, c)
        });
        assert_eq!(g.constant_value(a), Some(7.2));
        assert_eq!(g.constant_value(b), Some(0.0));
        assert_eq!(g.node(c), Node::Input(0));
        // the f64 of an exact quotient is the nearest one
        let (d, g) = record(|| Expr::constant(1.0) / Expr::constant(3.0));
        assert_eq!(g.constant_value(d), Some(1.0 / 3.0));
        assert_eq!(decimal(1e-300).unwrap().to_f64(), Some(1e-300));
        assert_eq!(decimal(-2.5e20).unwrap().to_f64(), Some(-2.5e20));
    }

    #[test]
    fn one_sin_per_argument() {
        let ((s1, s2), _) = record(|| {
            let q = Expr::input("q[0]", "q0");
            (q.sin(), q.sin())
        });
        assert_eq!(s1, s2);
    }
}
