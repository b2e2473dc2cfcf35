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

use crate::scalar::Scalar;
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
        self.map.insert(node, id);
        Expr(id)
    }

    pub fn node(&self, e: Expr) -> Node {
        self.nodes[e.0 as usize]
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
        with_graph(|g| g.intern(Node::Const(v.to_bits())))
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
            (Some(x), Some(y)) => return Expr::constant(x + y),
            (Some(0.0), _) => return b,
            (_, Some(0.0)) => return a,
            _ => {}
        }
        // gather constants: c + (d + x) = (c + d) + x, c + (x − d) = (c − d) + x
        for (c, other) in [(a, b), (b, a)] {
            if let (Some(cv), Some((dv, x))) = (c.value(), other.constant_term()) {
                return Expr::constant(cv + dv) + x;
            }
        }
        // x + (−c) is written x − c
        match (a.value(), b.value()) {
            (Some(c), _) if c < 0.0 => return Expr::make(Node::Sub(b, Expr::constant(-c))),
            (_, Some(c)) if c < 0.0 => return Expr::make(Node::Sub(a, Expr::constant(-c))),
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
    fn constant_term(self) -> Option<(f64, Expr)> {
        match self.node() {
            Node::Add(p, q) => match (p.value(), q.value()) {
                (Some(d), None) => Some((d, q)),
                (None, Some(d)) => Some((d, p)),
                _ => None,
            },
            Node::Sub(p, q) => q.value().filter(|_| p.value().is_none()).map(|d| (-d, p)),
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
            (Some(x), Some(y)) => return Expr::constant(x - y),
            (Some(0.0), _) => return -b,
            (_, Some(0.0)) => return a,
            (_, Some(y)) if y < 0.0 => return a + Expr::constant(-y),
            _ => {}
        }
        // (d + x) − c = (d − c) + x
        if let (Some(cv), Some((dv, x))) = (b.value(), a.constant_term()) {
            return Expr::constant(dv - cv) + x;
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
            (Some(x), Some(y)) => return Expr::constant(x * y),
            (Some(0.0), _) | (_, Some(0.0)) => return Expr::constant(0.0),
            (Some(1.0), _) => return b,
            (_, Some(1.0)) => return a,
            (Some(-1.0), _) => return -b,
            (_, Some(-1.0)) => return -a,
            (Some(x), _) if x < 0.0 => return -(Expr::constant(-x) * b),
            (_, Some(y)) if y < 0.0 => return -(a * Expr::constant(-y)),
            _ => {}
        }
        // x · (c / x) = c: the articulated-inertia projection I − U D⁻¹ Uᵀ along the joint axis
        for (x, y) in [(a, b), (b, a)] {
            if let Node::Div(num, den) = y.node() {
                if den == x && num.value().is_some() {
                    return num;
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
            (Some(x), Some(y)) if y != 0.0 => return Expr::constant(x / y),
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
            return Expr::constant(-v);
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
    fn one_sin_per_argument() {
        let ((s1, s2), _) = record(|| {
            let q = Expr::input("q[0]", "q0");
            (q.sin(), q.sin())
        });
        assert_eq!(s1, s2);
    }
}
