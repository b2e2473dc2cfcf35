//! The emitter: expression DAG → straight-line Rust (quote/proc-macro2), formatted by
//! prettyplease. One `let` per shared or deep node, single-use nodes inlined, sin and cos of the
//! joints two at a time, inputs named after the joints; structural zeros never reach the output.

use crate::expr::{Expr, Graph, Node};
use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};
use std::collections::{HashMap, HashSet};

/// Operator precedence of a rendered expression (low to high).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Prec {
    Add,
    Mul,
    Unary,
    Atom,
}

/// Deepest chain of inlined operations before a `let` is forced (keeps lines readable).
const MAX_INLINE_DEPTH: u32 = 6;

/// One statement of a lowered body, with the bound nodes it defines and reads (what
/// [`crate::split`] needs to cut a long body into functions).
pub struct Stmt {
    pub code: TokenStream,
    pub defs: Vec<u32>,
    pub refs: Vec<u32>,
    /// The argument an input statement reads (`q` of `let q_hip = q[2];`).
    pub arg: Option<String>,
}

/// Lowered function body: `let` statements and one expression per requested output.
pub struct Body {
    pub stmts: Vec<Stmt>,
    pub outs: Vec<TokenStream>,
    /// The bound nodes the outputs read.
    pub out_refs: Vec<u32>,
    /// Each bound node's local.
    pub names: HashMap<u32, Ident>,
    /// Argument names (`q`, `qd`, ...) whose entries are read.
    pub used_args: HashSet<String>,
    pub lets: usize,
    /// Whether a statement calls [`WIDTH`]`.sin_cos4` or `.sin_cos2` (bodies lowered with
    /// `quads`).
    pub uses_width: bool,
}

/// The kernel-width argument (`impl dynamics_model::trig::Width`) of a body lowered with
/// `quads`: [`lower`] batches the joints four at a time through it.
pub const WIDTH: &str = "width";

struct Lowering<'g> {
    g: &'g Graph,
    bound: Vec<bool>,
    names: HashMap<u32, Ident>,
}

fn sanitize(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'v');
    }
    out
}

pub(crate) fn children(n: Node) -> [Option<Expr>; 2] {
    match n {
        Node::Const(_) | Node::Input(_) => [None, None],
        Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) | Node::Div(a, b) => [Some(a), Some(b)],
        Node::Neg(a) | Node::Sin(a) | Node::Cos(a) | Node::Sqrt(a) => [Some(a), None],
    }
}

/// How the generated code evaluates the joints' sines and cosines.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Trigonometry {
    /// The joint angles' (sin, cos) two at a time, `dynamics_model::trig::sin_cos2`, at the top
    /// of each function: inlined and vectorised, within one ulp of libm.
    #[default]
    Batched,
    /// One `f64::sin_cos` per joint (libm's values bit for bit).
    Libm,
}

/// Each reachable input whose sine or cosine is used, with those nodes, in node order.
fn trig_of_inputs(g: &Graph, reach: &[bool]) -> Vec<(u32, Option<u32>, Option<u32>)> {
    let mut of: HashMap<u32, (Option<u32>, Option<u32>)> = HashMap::new();
    for (id, node) in g.nodes.iter().enumerate().take(reach.len()) {
        if !reach[id] {
            continue;
        }
        match *node {
            Node::Sin(a) if matches!(g.nodes[a.0 as usize], Node::Input(_)) => {
                of.entry(a.0).or_default().0 = Some(id as u32)
            }
            Node::Cos(a) if matches!(g.nodes[a.0 as usize], Node::Input(_)) => {
                of.entry(a.0).or_default().1 = Some(id as u32)
            }
            _ => {}
        }
    }
    let mut v: Vec<_> = of.into_iter().map(|(a, (s, c))| (a, s, c)).collect();
    v.sort_unstable();
    v
}

/// Lowers `outputs`; a pass's banner becomes the marker `__section!(k)`, k its title's index
/// in `titles` (appended to as needed), for [`banners_to_comments`]. With `quads` (and
/// [`Trigonometry::Batched`]) the joints' sines go four at a time through [`WIDTH`]`.sin_cos4`
/// (one four-lane kernel in an AVX2 copy, two two-lane ones otherwise), a last one or two
/// through [`WIDTH`]`.sin_cos2`; without `quads`, two at a time through
/// `dynamics_model::trig::sin_cos2`.
pub fn lower(
    g: &Graph,
    outputs: &[Expr],
    titles: &mut Vec<String>,
    trig: Trigonometry,
    quads: bool,
) -> Result<Body, String> {
    let n = outputs.iter().map(|e| e.0 as usize + 1).max().unwrap_or(0);
    let mut reach = vec![false; n];
    for o in outputs {
        reach[o.0 as usize] = true;
    }
    let mut uses = vec![0u32; n];
    for id in (0..n).rev() {
        if !reach[id] {
            continue;
        }
        for ch in children(g.nodes[id]).into_iter().flatten() {
            reach[ch.0 as usize] = true;
            uses[ch.0 as usize] += 1;
        }
    }
    for o in outputs {
        uses[o.0 as usize] += 1;
    }
    let mut bound = vec![false; n];
    let mut depth = vec![0u32; n];
    for id in 0..n {
        if !reach[id] {
            continue;
        }
        let node = g.nodes[id];
        match node {
            Node::Const(bits) => {
                let v = f64::from_bits(bits);
                if !v.is_finite() {
                    return Err(format!("the model produces a non-finite constant ({v}); check masses, lengths and inertias"));
                }
            }
            Node::Input(_) => bound[id] = true,
            Node::Sin(_) | Node::Cos(_) => bound[id] = true,
            _ => {
                let d = 1 + children(node)
                    .into_iter()
                    .flatten()
                    .map(|c| {
                        if bound[c.0 as usize] {
                            0
                        } else {
                            depth[c.0 as usize]
                        }
                    })
                    .max()
                    .unwrap_or(0);
                if uses[id] > 1 || d > MAX_INLINE_DEPTH {
                    bound[id] = true;
                } else {
                    depth[id] = d;
                }
            }
        }
    }
    // names
    // argument names and the locals of the generated tails
    let mut taken: HashSet<String> = [
        "q",
        "qd",
        "qdd",
        "tau",
        "active",
        "m",
        "minv_jt",
        "omega",
        "rhs",
        "qdd_free",
        "t",
        "lambda",
        WIDTH,
        crate::split::SLOTS,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    taken.extend((0..64).map(|c| format!("j{c}")));
    let mut unique = |base: String| -> Ident {
        let mut name = base.clone();
        let mut k = 1;
        while taken.contains(&name) {
            k += 1;
            name = format!("{base}_{k}");
        }
        taken.insert(name.clone());
        Ident::new(&name, Span::call_site())
    };
    let mut names = HashMap::new();
    let mut counter = 0usize;
    for id in 0..n {
        if !reach[id] || !bound[id] {
            continue;
        }
        let base = match g.nodes[id] {
            Node::Input(k) => sanitize(&g.inputs[k as usize].1),
            Node::Sin(a) | Node::Cos(a) => {
                let prefix = if matches!(g.nodes[id], Node::Sin(_)) {
                    "s"
                } else {
                    "c"
                };
                match g.nodes[a.0 as usize] {
                    Node::Input(k) => {
                        let nm = sanitize(&g.inputs[k as usize].1);
                        format!("{prefix}_{}", nm.trim_start_matches("q_"))
                    }
                    _ => format!("{prefix}{id}"),
                }
            }
            _ => match g.names.get(&(id as u32)) {
                Some(h) => sanitize(h),
                None => {
                    counter += 1;
                    format!("t{counter}")
                }
            },
        };
        names.insert(id as u32, unique(base));
    }
    let low = Lowering { g, bound, names };
    let mut stmts = Vec::new();
    let mut used_args = HashSet::new();
    let mut done: HashSet<u32> = HashSet::new();
    let mut uses_width = false;
    if trig == Trigonometry::Batched {
        // The joint angles first, then their sines and cosines (one vectorised, inlined
        // kernel per two or four joints), before any other statement.
        let batch = trig_of_inputs(g, &reach);
        if batch.len() > 1 {
            for (arg, _, _) in &batch {
                stmts.push(low.input_stmt(*arg, &mut used_args)?);
                done.insert(*arg);
            }
            for group in batch.chunks(if quads { 4 } else { 2 }) {
                let (mut sins, mut coss, mut args, mut defs, mut refs) =
                    (vec![], vec![], vec![], vec![], vec![]);
                for &(arg, sin, cos) in group {
                    refs.push(arg);
                    let a = &low.names[&arg];
                    args.push(quote! { #a });
                    let mut name = |node: Option<u32>| match node {
                        Some(id) => {
                            done.insert(id);
                            defs.push(id);
                            let nm = &low.names[&id];
                            quote! { #nm }
                        }
                        None => quote! { _ },
                    };
                    sins.push(name(sin));
                    coss.push(name(cos));
                }
                let lanes = if group.len() > 2 { 4 } else { 2 };
                for _ in group.len()..lanes {
                    args.push(quote! { 0.0 });
                    sins.push(quote! { _ });
                    coss.push(quote! { _ });
                }
                // With a width, the last one or two joints take its kernel too (four lanes
                // have the shorter latency, and the dynamics wait on them).
                let call = if quads {
                    uses_width = true;
                    let width = Ident::new(WIDTH, Span::call_site());
                    if lanes == 4 {
                        quote! { #width.sin_cos4 }
                    } else {
                        quote! { #width.sin_cos2 }
                    }
                } else {
                    quote! { dynamics_model::trig::sin_cos2 }
                };
                stmts.push(Stmt::new(
                    quote! { let ([#(#sins),*], [#(#coss),*]) = #call(#(#args),*); },
                    defs,
                    refs,
                ));
            }
        }
    }
    let mut section = 0u32;
    let mut banners = 0;
    for id in 0..n {
        if !reach[id] || !low.bound[id] || done.contains(&(id as u32)) {
            continue;
        }
        let name = &low.names[&(id as u32)];
        // A banner where a pass begins (inputs and their sines come first, in no pass).
        let s = g.node_section.get(id).copied().unwrap_or(0);
        if s != section && !matches!(g.nodes[id], Node::Input(_) | Node::Sin(_) | Node::Cos(_)) {
            section = s;
            if let Some(title) = g.sections.get(s as usize).filter(|t| !t.is_empty()) {
                let k = Literal::usize_unsuffixed(crate::expr::index_of(titles, title));
                stmts.push(Stmt::new(quote! { __section!(#k); }, vec![], vec![]));
                banners += 1;
            }
        }
        match g.nodes[id] {
            Node::Input(_) => stmts.push(low.input_stmt(id as u32, &mut used_args)?),
            Node::Sin(a) | Node::Cos(a) => {
                let is_sin = matches!(g.nodes[id], Node::Sin(_));
                let partner = g
                    .nodes
                    .iter()
                    .enumerate()
                    .skip(id + 1)
                    .take(n.saturating_sub(id + 1))
                    .find(|(j, nd)| {
                        reach[*j]
                            && if is_sin {
                                **nd == Node::Cos(a)
                            } else {
                                **nd == Node::Sin(a)
                            }
                    })
                    .map(|(j, _)| j as u32);
                let (arg, _) = low.render(a, Prec::Atom);
                let refs = low.refs_of(a);
                let me = id as u32;
                stmts.push(match partner {
                    Some(p) => {
                        done.insert(p);
                        let other = &low.names[&p];
                        let (s, c) = if is_sin { (name, other) } else { (other, name) };
                        Stmt::new(quote! { let (#s, #c) = #arg.sin_cos(); }, vec![me, p], refs)
                    }
                    None if is_sin => Stmt::new(quote! { let #name = #arg.sin(); }, vec![me], refs),
                    None => Stmt::new(quote! { let #name = #arg.cos(); }, vec![me], refs),
                });
            }
            _ => {
                let e = low.render_node(id as u32).0;
                let mut refs = Vec::new();
                for c in children(g.nodes[id]).into_iter().flatten() {
                    low.collect_refs(c, &mut refs);
                }
                stmts.push(Stmt::new(quote! { let #name = #e; }, vec![id as u32], refs));
            }
        }
    }
    let outs = outputs
        .iter()
        .map(|o| low.render(*o, Prec::Add).0)
        .collect();
    let mut out_refs = Vec::new();
    for o in outputs {
        low.collect_refs(*o, &mut out_refs);
    }
    let lets = stmts.len() - banners;
    Ok(Body {
        stmts,
        outs,
        out_refs,
        names: low.names,
        used_args,
        lets,
        uses_width,
    })
}

impl Stmt {
    fn new(code: TokenStream, defs: Vec<u32>, refs: Vec<u32>) -> Stmt {
        Stmt {
            code,
            defs,
            refs,
            arg: None,
        }
    }
}

/// Turns the `__section!(k);` markers of formatted code into `// <titles[k]>` comments.
pub fn banners_to_comments(code: &str, titles: &[String]) -> String {
    let mut out = String::with_capacity(code.len());
    for line in code.lines() {
        let t = line.trim_start();
        let title = t
            .strip_prefix("__section!(")
            .and_then(|r| r.strip_suffix(");"))
            .and_then(|k| k.parse::<usize>().ok())
            .and_then(|k| titles.get(k));
        match title {
            Some(title) => {
                out.push_str(&line[..line.len() - t.len()]);
                out.push_str("// ");
                out.push_str(title);
            }
            None => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

fn wrap(t: TokenStream, p: Prec, min: Prec) -> TokenStream {
    if p < min {
        quote! { (#t) }
    } else {
        t
    }
}

impl Lowering<'_> {
    /// The bound nodes that rendering `e` reads (itself if bound, else through its inlined
    /// children).
    fn collect_refs(&self, e: Expr, out: &mut Vec<u32>) {
        if self.bound[e.0 as usize] {
            out.push(e.0);
        } else {
            for c in children(self.g.nodes[e.0 as usize]).into_iter().flatten() {
                self.collect_refs(c, out);
            }
        }
    }

    /// `let q_hip = q[2];` for an input node.
    fn input_stmt(&self, id: u32, used_args: &mut HashSet<String>) -> Result<Stmt, String> {
        let Node::Input(k) = self.g.nodes[id as usize] else {
            return Err("not an input".into());
        };
        let src = &self.g.inputs[k as usize].0;
        let (arg, idx) = src.split_once('[').ok_or("bad input")?;
        let idx: usize = idx
            .trim_end_matches(']')
            .parse()
            .map_err(|_| "bad input index")?;
        used_args.insert(arg.to_string());
        let arg_id = format_ident!("{}", arg);
        let idx = Literal::usize_unsuffixed(idx);
        let name = &self.names[&id];
        let mut st = Stmt::new(quote! { let #name = #arg_id[#idx]; }, vec![id], vec![]);
        st.arg = Some(arg.to_string());
        Ok(st)
    }

    fn refs_of(&self, e: Expr) -> Vec<u32> {
        let mut v = Vec::new();
        self.collect_refs(e, &mut v);
        v
    }

    fn render(&self, e: Expr, min: Prec) -> (TokenStream, Prec) {
        let (t, p) = if self.bound[e.0 as usize] {
            let id = &self.names[&e.0];
            (quote! { #id }, Prec::Atom)
        } else {
            self.render_node(e.0)
        };
        (wrap(t, p, min), p.max(min))
    }

    fn render_node(&self, id: u32) -> (TokenStream, Prec) {
        match self.g.nodes[id as usize] {
            Node::Const(bits) => {
                let v = f64::from_bits(bits);
                let lit = Literal::f64_unsuffixed(v.abs());
                if v < 0.0 {
                    (quote! { -#lit }, Prec::Unary)
                } else {
                    (quote! { #lit }, Prec::Atom)
                }
            }
            Node::Add(a, b) | Node::Sub(a, b) => {
                let l = self.render(a, Prec::Add).0;
                let r = self.render(b, Prec::Mul).0;
                if matches!(self.g.nodes[id as usize], Node::Add(..)) {
                    (quote! { #l + #r }, Prec::Add)
                } else {
                    (quote! { #l - #r }, Prec::Add)
                }
            }
            Node::Mul(a, b) | Node::Div(a, b) => {
                let l = self.render(a, Prec::Mul).0;
                let r = self.render(b, Prec::Unary).0;
                if matches!(self.g.nodes[id as usize], Node::Mul(..)) {
                    (quote! { #l * #r }, Prec::Mul)
                } else {
                    (quote! { #l / #r }, Prec::Mul)
                }
            }
            Node::Neg(a) => {
                let x = self.render(a, Prec::Unary).0;
                (quote! { -#x }, Prec::Unary)
            }
            Node::Sqrt(a) => {
                let x = self.render(a, Prec::Atom).0;
                (quote! { #x.sqrt() }, Prec::Atom)
            }
            Node::Sin(a) => {
                let x = self.render(a, Prec::Atom).0;
                (quote! { #x.sin() }, Prec::Atom)
            }
            Node::Cos(a) => {
                let x = self.render(a, Prec::Atom).0;
                (quote! { #x.cos() }, Prec::Atom)
            }
            Node::Input(_) => {
                let id = &self.names[&id];
                (quote! { #id }, Prec::Atom)
            }
        }
    }
}

/// Matrices with more nonzero entries than this are built from one array literal: thousands
/// of `m[(r, c)] =` index calls in one function are slow to compile.
const INDEXED_ENTRIES: usize = 256;

/// `let mut m = zeros(); m[(r, c)] = e;` for every entry that is not a structural zero (or, for
/// a large matrix, `from_row_slice` of all entries: the entries' expressions then run in row
/// order, as the algorithms build them. In column order, without nalgebra's transposing copy,
/// chain-50 took rustc 148–197 s instead of 49 s).
pub fn matrix_let(
    name: &Ident,
    ty: TokenStream,
    rows: usize,
    cols: usize,
    outs: &[TokenStream],
    zero: &[bool],
) -> TokenStream {
    if zero.iter().all(|z| *z) {
        return quote! { let #name = #ty::zeros(); };
    }
    if zero.iter().filter(|z| !**z).count() > INDEXED_ENTRIES {
        // nalgebra's own storage, column by column: no transposing copy (`from_row_slice` is
        // a bounds-checked loop: an eighth of chain-20's `aba_derivatives` tail in a profile)
        let columns = (0..cols).map(|c| {
            let column = (0..rows).map(|r| {
                let k = r * cols + c;
                if zero[k] {
                    quote! { 0.0 }
                } else {
                    outs[k].clone()
                }
            });
            quote! { [#(#column),*] }
        });
        return quote! { let #name = #ty::from_data(nalgebra::ArrayStorage([#(#columns),*])); };
    }
    let body = assign_matrix(name, rows, cols, outs, zero);
    quote! { let mut #name = #ty::zeros(); #body }
}

fn assign_matrix(
    name: &Ident,
    rows: usize,
    cols: usize,
    outs: &[TokenStream],
    zero: &[bool],
) -> TokenStream {
    let mut t = TokenStream::new();
    for r in 0..rows {
        for c in 0..cols {
            let k = r * cols + c;
            if !zero[k] {
                let e = &outs[k];
                let (rl, cl) = (Literal::usize_unsuffixed(r), Literal::usize_unsuffixed(c));
                t.extend(quote! { #name[(#rl, #cl)] = #e; });
            }
        }
    }
    t
}
