//! Long generated bodies cut into functions of bounded size.
//!
//! rustc's time on one straight-line function grows faster than its length (LLVM's scheduling
//! and register allocation see every value at once), and a debug build of 10⁴ nested `let`
//! scopes overflows rustc's stack while it writes the debug info. So a body of more than
//! [`MAX_LETS`] statements becomes parts of about equal length, each a private
//! `#[inline(never)]` function; a value that one part defines and a later part (or the tail)
//! reads travels through one slot of a `[f64; SLOTS]` array, and a slot is reused once its last
//! reader has loaded it (linear scan over the parts).

use crate::emit::Body;
use proc_macro2::{Literal, TokenStream};
use quote::quote;
use std::collections::{BTreeMap, BTreeSet};

/// A body with more statements than this is split.
pub const MAX_LETS: usize = 1500;

/// The name of the slot array, in the generated function and its parts.
pub const SLOTS: &str = "spill";

/// One part: the arguments its statements read, and its body (loads, statements, stores).
pub struct Part {
    pub args: BTreeSet<String>,
    pub body: TokenStream,
}

pub struct Split {
    pub parts: Vec<Part>,
    /// Length of the slot array.
    pub slots: usize,
    /// Loads of the values the tail reads, for the calling function.
    pub prelude: TokenStream,
}

/// Cuts `body` into parts of at most `max_lets` statements; `None` when it is short enough.
pub fn split(body: &Body, max_lets: usize) -> Option<Split> {
    let max_lets = max_lets.max(1);
    if body.lets <= max_lets {
        return None;
    }
    let n_parts = body.lets.div_ceil(max_lets);
    let per_part = body.lets.div_ceil(n_parts);
    // part of each statement, counting `let`s only (a banner goes with what follows it)
    let mut part_of = Vec::with_capacity(body.stmts.len());
    let mut seen = 0usize;
    for st in &body.stmts {
        part_of.push((seen / per_part).min(n_parts - 1));
        if !st.defs.is_empty() {
            seen += 1;
        }
    }
    // part_of never decreases: each part is a contiguous run of statements
    let ranges: Vec<std::ops::Range<usize>> = (0..n_parts)
        .map(|p| {
            let start = part_of.partition_point(|&q| q < p);
            start..part_of.partition_point(|&q| q <= p)
        })
        .collect();
    let mut def_part: BTreeMap<u32, usize> = BTreeMap::new();
    for (st, &p) in body.stmts.iter().zip(&part_of) {
        for &d in &st.defs {
            def_part.insert(d, p);
        }
    }
    // imports[p]: the values part p (p = n_parts: the tail) reads from an earlier part
    let mut imports: Vec<BTreeSet<u32>> = vec![BTreeSet::new(); n_parts + 1];
    for (st, &p) in body.stmts.iter().zip(&part_of) {
        for r in &st.refs {
            if def_part[r] != p {
                imports[p].insert(*r);
            }
        }
    }
    imports[n_parts].extend(body.out_refs.iter().filter(|r| def_part.contains_key(r)));
    let mut last_use: BTreeMap<u32, usize> = BTreeMap::new();
    for (p, set) in imports.iter().enumerate() {
        for &v in set {
            last_use.insert(v, p);
        }
    }
    let mut exports: Vec<Vec<u32>> = vec![Vec::new(); n_parts];
    for &v in last_use.keys() {
        exports[def_part[&v]].push(v);
    }

    let mut slot_of: BTreeMap<u32, usize> = BTreeMap::new();
    let mut free: Vec<usize> = Vec::new();
    let mut slots = 0usize;
    let spill = quote::format_ident!("{}", SLOTS);
    let mut loads: Vec<TokenStream> = Vec::new();
    for (p, imported) in imports.iter().enumerate() {
        let mut code = TokenStream::new();
        for v in imported {
            let (name, k) = (&body.names[v], Literal::usize_unsuffixed(slot_of[v]));
            code.extend(quote! { let #name = #spill[#k]; });
        }
        // a slot whose last reader has loaded it is free for this part's stores
        for v in imported {
            if last_use[v] == p {
                free.push(slot_of[v]);
            }
        }
        if p == n_parts {
            loads.push(code);
            break;
        }
        for st in &body.stmts[ranges[p].clone()] {
            code.extend(st.code.clone());
        }
        for v in &exports[p] {
            let k = free.pop().unwrap_or_else(|| {
                slots += 1;
                slots - 1
            });
            slot_of.insert(*v, k);
            let (name, k) = (&body.names[v], Literal::usize_unsuffixed(k));
            code.extend(quote! { #spill[#k] = #name; });
        }
        loads.push(code);
    }
    let prelude = loads.pop().unwrap_or_default();
    let parts = loads
        .into_iter()
        .enumerate()
        .map(|(p, body_code)| Part {
            args: body.stmts[ranges[p].clone()]
                .iter()
                .filter_map(|st| st.arg.clone())
                .collect(),
            body: body_code,
        })
        .collect();
    Some(Split {
        parts,
        slots: slots.max(1),
        prelude,
    })
}
