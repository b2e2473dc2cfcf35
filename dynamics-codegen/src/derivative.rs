//! Symbolic differentiation of the expression DAG (forward accumulation).
//!
//! For each independent variable the tangent of every node is built in id (topological) order
//! with the usual rules; the tangents are themselves nodes of the same hash-consed graph, so a
//! function and its derivative share every common subexpression (`d(a/b)` reuses the node `a/b`,
//! `d(sin q)` the node `cos q`), and structural zeros fold away: a node that does not depend on a
//! variable has a zero tangent and costs nothing.
//!
//! Forward accumulation suits the dynamics: the Jacobians wanted (∂q̈/∂(q, q̇, τ)) have about as
//! many outputs as inputs, and one tangent sweep per input keeps every sweep's code shareable.

use crate::expr::{Expr, Node};
use crate::scalar::Scalar;

/// `d outputs[i] / d vars[j]` as `result[i][j]`. Must run inside [`crate::expr::record`] or
/// [`crate::expr::extend`] on the graph the expressions belong to.
pub fn jacobian(outputs: &[Expr], vars: &[Expr]) -> Vec<Vec<Expr>> {
    let n = outputs.iter().map(|e| e.0 as usize + 1).max().unwrap_or(0);
    let nodes: Vec<Node> = (0..n as u32).map(|i| Expr(i).node()).collect();
    // which nodes the outputs need (tangents of the rest are never built)
    let mut needed = vec![false; n];
    for o in outputs {
        needed[o.0 as usize] = true;
    }
    for id in (0..n).rev() {
        if needed[id] {
            for c in children(nodes[id]).into_iter().flatten() {
                needed[c.0 as usize] = true;
            }
        }
    }
    let zero = Expr::constant(0.0);
    let first_tangent = crate::expr::node_count();
    let mut result = vec![vec![zero; vars.len()]; outputs.len()];
    for (j, var) in vars.iter().enumerate() {
        let var_name = crate::expr::label(*var);
        crate::expr::section(&format!("Tangents d/d{var_name} (forward accumulation)"));
        let mut t: Vec<Expr> = vec![zero; n];
        for id in 0..n {
            if !needed[id] {
                continue;
            }
            let e = Expr(id as u32);
            t[id] = if e == *var {
                Expr::constant(1.0)
            } else {
                let d = tangent(e, nodes[id], &t);
                // (a tangent that is a node of the function itself keeps that node's name)
                if d.0 as usize >= first_tangent {
                    if let Some(h) = crate::expr::hint(e) {
                        d.named(|| format!("d{h}_d{var_name}"));
                    }
                }
                d
            };
        }
        for (i, o) in outputs.iter().enumerate() {
            result[i][j] = t[o.0 as usize];
        }
    }
    result
}

fn children(n: Node) -> [Option<Expr>; 2] {
    match n {
        Node::Const(_) | Node::Input(_) => [None, None],
        Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => [Some(a), Some(b)],
        Node::Neg(a) | Node::Sin(a) | Node::Cos(a) | Node::Sqrt(a) => [Some(a), None],
    }
}

fn tangent(e: Expr, node: Node, t: &[Expr]) -> Expr {
    let d = |x: Expr| t[x.0 as usize];
    match node {
        Node::Const(_) | Node::Input(_) => Expr::constant(0.0),
        Node::Add(a, b) => d(a) + d(b),
        Node::Sub(a, b) => d(a) - d(b),
        Node::Mul(a, b) => d(a) * b + a * d(b),
        // d(a/b) = (da − (a/b) db) / b
        Node::Div(a, b) => {
            if d(b).is_zero() {
                d(a) / b
            } else {
                (d(a) - e * d(b)) / b
            }
        }
        Node::Neg(a) => -d(a),
        Node::Sin(a) => a.cos() * d(a),
        Node::Cos(a) => -(a.sin() * d(a)),
        Node::Sqrt(a) => d(a) / (Expr::constant(2.0) * e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::{evaluate, record};

    #[test]
    fn derivatives_match_finite_differences() {
        let ((outs, jac), g) = record(|| {
            let x = Expr::input("x[0]", "x");
            let y = Expr::input("x[1]", "y");
            let f = x.sin() * y / (Expr::constant(1.5) + x * x).sqrt() - y.cos() * x;
            let h = x * y * Expr::constant(0.0) + y; // structurally only y
            let outs = vec![f, h];
            let jac = jacobian(&outs, &[x, y]);
            (outs, jac)
        });
        assert_eq!(g.constant_value(jac[1][0]), Some(0.0));
        assert_eq!(g.constant_value(jac[1][1]), Some(1.0));
        let at = [0.7, -1.3];
        let flat: Vec<Expr> = jac.iter().flatten().copied().collect();
        let d = evaluate(&g, &at, &flat);
        let h = 1e-6;
        for j in 0..2 {
            let mut p = at;
            let mut m = at;
            p[j] += h;
            m[j] -= h;
            let fp = evaluate(&g, &p, &outs);
            let fm = evaluate(&g, &m, &outs);
            for i in 0..2 {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                assert!(
                    (d[i * 2 + j] - fd).abs() < 1e-8,
                    "d{i}/d{j}: {} vs {fd}",
                    d[i * 2 + j]
                );
            }
        }
    }
}
