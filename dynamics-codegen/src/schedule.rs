//! Critical-path list scheduling of a lowered body: the statements in the order of their
//! height, the longest chain of latencies from a statement to the function's end, among those
//! whose operands are ready. The CPU executes out of order, but only within the window of
//! instructions it has fetched (Zen 3: 256); in the passes' own order the window fills with
//! work that waits on a long chain (ABA's backward pass over the articulated inertias) while
//! the statements that start the next link of that chain sit beyond it. Critical-path first
//! puts them in the window early. Same statements, same expressions: same values bit for bit.
//!
//! Biped `aba` 99 → 91 ns, the impulse maps 86 → 84 ns; the contact solves were 3 % slower
//! in this order and keep the passes' (docs/benchmarks.md, 2026-12-22, evening), as do the
//! derivatives, bound by throughput rather than latency. The latencies are a rough model, so
//! this is a heuristic: measure before applying it to another function.

use crate::emit::{children, Body, Stmt};
use crate::expr::{Graph, Node};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

/// Latency in cycles of one operation, roughly a current x86-64 core's (Zen 3, Golden Cove):
/// add, subtract and multiply 3, divide 13, square root 20, a sine kernel 60.
fn latency(node: Node) -> u32 {
    match node {
        Node::Const(_) | Node::Input(_) => 0,
        Node::Neg(_) => 1,
        Node::Add(..) | Node::Sub(..) | Node::Mul(..) => 3,
        Node::Div(..) => 13,
        Node::Sqrt(_) => 20,
        Node::Sin(_) | Node::Cos(_) => 60,
    }
}

/// Latency of node `id`'s expression as its statement renders it: its inlined (unbound)
/// operands' chains; a bound operand is another statement's, ready when that one is.
fn depth(g: &Graph, body: &Body, id: u32, own: bool) -> u32 {
    if !own && body.names.contains_key(&id) {
        return 0;
    }
    // A joint's sine reads its angle, an input statement's (bound): zero.
    let node = g.nodes[id as usize];
    latency(node)
        + children(node)
            .into_iter()
            .flatten()
            .map(|c| depth(g, body, c.0, false))
            .max()
            .unwrap_or(0)
}

/// Reorders `body.stmts` by height (ties: the original order). A pass's banner stays just
/// before the statement it preceded: where the pass begins, though its statements now
/// interleave with the other passes'.
pub fn by_height(body: &mut Body, g: &Graph) {
    let stmts = std::mem::take(&mut body.stmts);
    // Banners (no definitions) travel with the next statement that defines something.
    let mut items: Vec<(Vec<Stmt>, Stmt)> = Vec::new();
    let mut pending = Vec::new();
    for s in stmts {
        if s.defs.is_empty() {
            pending.push(s);
        } else {
            items.push((std::mem::take(&mut pending), s));
        }
    }
    let n = items.len();
    let mut defined_by = HashMap::new();
    for (i, (_, s)) in items.iter().enumerate() {
        for &d in &s.defs {
            defined_by.insert(d, i);
        }
    }
    let mut operands: Vec<Vec<usize>> = items
        .iter()
        .map(|(_, s)| {
            s.refs
                .iter()
                .filter_map(|r| defined_by.get(r).copied())
                .collect()
        })
        .collect();
    for o in &mut operands {
        o.sort_unstable();
        o.dedup();
    }
    let mut users = vec![Vec::new(); n];
    for (i, o) in operands.iter().enumerate() {
        for &j in o {
            users[j].push(i);
        }
    }
    // The lowering emits operands before users, so one reverse sweep gives every height.
    let mut height = vec![0u32; n];
    for i in (0..n).rev() {
        let s = &items[i].1;
        let own = s
            .defs
            .iter()
            .map(|&d| depth(g, body, d, true))
            .max()
            .unwrap_or(0);
        height[i] = own + users[i].iter().map(|&u| height[u]).max().unwrap_or(0);
    }
    // The inputs' loads stay first, in their order (as the sines that follow them).
    for (i, (_, s)) in items.iter().enumerate() {
        if s.arg.is_some() {
            height[i] = u32::MAX - i as u32;
        }
    }
    let mut waiting: Vec<usize> = operands.iter().map(Vec::len).collect();
    let mut ready: BinaryHeap<(u32, Reverse<usize>)> = (0..n)
        .filter(|&i| waiting[i] == 0)
        .map(|i| (height[i], Reverse(i)))
        .collect();
    let mut order = Vec::with_capacity(n);
    while let Some((_, Reverse(i))) = ready.pop() {
        order.push(i);
        for &u in &users[i] {
            waiting[u] -= 1;
            if waiting[u] == 0 {
                ready.push((height[u], Reverse(u)));
            }
        }
    }
    debug_assert_eq!(order.len(), n, "the statements' dependences have a cycle");
    let mut slots: Vec<Option<(Vec<Stmt>, Stmt)>> = items.into_iter().map(Some).collect();
    for i in order {
        let (banners, s) = slots[i].take().expect("each statement is scheduled once");
        body.stmts.extend(banners);
        body.stmts.push(s);
    }
    // Banners after the last statement (none in practice) keep their place at the end.
    body.stmts.extend(pending);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::emit::{lower, Trigonometry};
    use crate::expr::{record, Expr};

    /// A short computation written first and a long chain after it: the chain's first link
    /// moves ahead of the short one, every statement still after its operands.
    #[test]
    fn the_longest_chain_goes_first_and_operands_stay_before_their_users() {
        let ((outs, short, first), g) = record(|| {
            let a = Expr::input("q[0]", "a");
            let b = Expr::input("q[1]", "b");
            let short = b * Expr::constant(3.0) + Expr::constant(1.0);
            let first = a * a + b;
            let mut x = first;
            for _ in 0..8 {
                x = x * x + a;
            }
            (vec![x, short * short], short, first)
        });
        let mut body = lower(&g, &outs, &mut vec![], Trigonometry::Batched, false).unwrap();
        let position = |body: &Body, e: Expr| {
            body.stmts
                .iter()
                .position(|s| s.defs.contains(&e.0))
                .unwrap()
        };
        assert!(position(&body, short) < position(&body, first));
        let before: Vec<String> = body.stmts.iter().map(|s| s.code.to_string()).collect();
        by_height(&mut body, &g);
        assert!(position(&body, first) < position(&body, short));
        let mut after: Vec<String> = body.stmts.iter().map(|s| s.code.to_string()).collect();
        let mut sorted = before.clone();
        sorted.sort();
        after.sort();
        assert_eq!(sorted, after, "the same statements");
        let mut defined = std::collections::HashSet::new();
        for s in &body.stmts {
            for r in &s.refs {
                assert!(
                    defined.contains(r),
                    "{} reads a later statement's value",
                    s.code
                );
            }
            defined.extend(s.defs.iter().copied());
        }
    }
}
