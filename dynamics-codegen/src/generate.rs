//! One generated module per model: runs each recursive algorithm once over symbols and emits a
//! same-named straight-line function (`mass_matrix` ← crba.rs, `aba` ← aba.rs, `impulse` ←
//! impulse.rs, ...). The generated code depends on nalgebra alone.

use crate::algorithms::{aba, contact, crba, energy, impulse, kinematics, rnea};
pub use crate::emit::Trigonometry;
use crate::emit::{lower, matrix_let, WIDTH};
use crate::expr::{self, Expr};
pub use crate::generate_derivatives::DerivativeAlgorithm;
use crate::model::Model;
use crate::spec::{inputs, vector_ctor, FnSpec};
use crate::split::{split, Split, MAX_LETS, SLOTS};
use crate::Error;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

pub const GENERATOR: &str = concat!("dynamics-codegen ", env!("CARGO_PKG_VERSION"));

/// FNV-1a, 64 bit: a stable fingerprint of the source text for the header.
pub fn fingerprint(text: &str) -> u64 {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

fn emit_fn(
    spec: &FnSpec,
    model_name: &str,
    titles: &mut Vec<String>,
    max_lets: usize,
    trig: Trigonometry,
) -> Result<(TokenStream, usize), Error> {
    let (outs, graph) = expr::record(|| (spec.build)());
    let zero: Vec<bool> = outs
        .iter()
        .map(|e| graph.constant_value(*e) == Some(0.0))
        .collect();
    let mut lower_with = |quads: bool| {
        lower(&graph, &outs, titles, trig, quads).map_err(|m| Error::Generate {
            model: model_name.to_string(),
            message: format!("{}: {m}", spec.name),
        })
    };
    let mut body = lower_with(forward(&spec.name) || derivative(&spec.name))?;
    let mut parts = split(&body, max_lets);
    if parts.is_some() && body.uses_width {
        // A body split into parts keeps one copy, so two lanes per kernel.
        body = lower_with(false)?;
        parts = split(&body, max_lets);
    }
    // Critical-path order where it was measured to pay: ABA and the impulse maps (the contact
    // solves were 3 % slower in it; docs/benchmarks.md, 2026-12-22, evening).
    if parts.is_none() && (spec.name == "aba" || spec.name.starts_with("impulse_")) {
        crate::schedule::by_height(&mut body, &graph);
    }
    let tail = (spec.finish)(&body.outs, &zero);
    let name = format_ident!("{}", spec.name);
    let arg_ident = |a: &str, used: bool| {
        if used || a == "active" {
            format_ident!("{}", a)
        } else {
            format_ident!("_{}", a)
        }
    };
    let param = |a: &str, ty: &TokenStream, used: bool| {
        let id = arg_ident(a, used);
        quote! { #id: #ty }
    };
    let args = spec
        .args
        .iter()
        .map(|(a, ty)| param(a, ty, body.used_args.contains(*a)));
    let ret = &spec.ret;
    let doc = &spec.doc;
    let (helpers, code) = match parts {
        None => {
            let stmts = body.stmts.iter().map(|s| &s.code);
            (TokenStream::new(), quote! { #(#stmts)* })
        }
        Some(Split {
            parts,
            slots,
            prelude,
        }) => {
            let spill = format_ident!("{}", SLOTS);
            let slots = Literal::usize_unsuffixed(slots);
            let count = parts.len();
            // The large models' `aba_derivatives` (an optimizer's inner loop) gets its parts
            // twice, generic and AVX2 + FMA, as the unsplit derivatives are (VEX code drops the
            // two-operand register copies); the other split functions keep one copy, which
            // keeps their compile time (issue 14, item 5).
            let twice = spec.name == "aba_derivatives";
            let mut helpers = TokenStream::new();
            let (mut calls, mut avx2_calls) = (TokenStream::new(), TokenStream::new());
            for (k, part) in parts.iter().enumerate() {
                let part_name = format_ident!("{}_part{}", spec.name, k + 1);
                let part_doc = format!(
                    " Part {} of {count} of [`{}`] (a long body is split so that rustc's time stays linear).",
                    k + 1,
                    spec.name
                );
                let read = spec.args.iter().filter(|(a, _)| part.args.contains(*a));
                let params: Vec<_> = read.clone().map(|(a, ty)| param(a, ty, true)).collect();
                let passed: Vec<_> = read.map(|(a, _)| format_ident!("{}", a)).collect();
                let part_body = &part.body;
                if twice {
                    let inner = format_ident!("{}_part{}_body", spec.name, k + 1);
                    let avx2 = format_ident!("{}_part{}_avx2", spec.name, k + 1);
                    helpers.extend(quote! {
                        #[doc = #part_doc]
                        #[inline(never)]
                        fn #part_name(#(#params,)* #spill: &mut [f64; #slots]) { #inner(#(#passed,)* #spill) }
                        #[cfg(target_arch = "x86_64")]
                        #[target_feature(enable = "avx2,fma")]
                        #[inline(never)]
                        unsafe fn #avx2(#(#params,)* #spill: &mut [f64; #slots]) { #inner(#(#passed,)* #spill) }
                        #[inline(always)]
                        fn #inner(#(#params,)* #spill: &mut [f64; #slots]) { #part_body }
                    });
                    avx2_calls.extend(quote! { #avx2(#(#passed,)* &mut #spill); });
                } else {
                    helpers.extend(quote! {
                        #[doc = #part_doc]
                        #[inline(never)]
                        fn #part_name(#(#params,)* #spill: &mut [f64; #slots]) { #part_body }
                    });
                }
                calls.extend(quote! { #part_name(#(#passed,)* &mut #spill); });
            }
            let calls = if twice {
                // The unsafe calls are sound: they run only where the CPU has the features.
                quote! {
                    'parts: {
                        #[cfg(target_arch = "x86_64")]
                        if dynamics_model::trig::Avx2::detect().is_some() {
                            unsafe { #avx2_calls }
                            break 'parts;
                        }
                        #calls
                    }
                }
            } else {
                calls
            };
            (
                helpers,
                quote! { let mut #spill = [0.0f64; #slots]; #calls #prelude },
            )
        }
    };
    // a tail may take the body's vectors too (the small models' −M⁻¹ ∂RNEA)
    let tail_uses_width = mentions(&tail, WIDTH);
    if helpers.is_empty() && (body.uses_width || tail_uses_width || derivative(&spec.name)) {
        let inner = format_ident!("{}_body", spec.name);
        let avx2 = format_ident!("{}_avx2", spec.name);
        let width = arg_ident(WIDTH, body.uses_width || tail_uses_width);
        let passed: Vec<_> = spec
            .args
            .iter()
            .map(|(a, _)| arg_ident(a, body.used_args.contains(*a)))
            .collect();
        let args: Vec<_> = args.collect();
        // The unsafe call is sound: the copy runs only where the CPU has its features (the
        // token `Avx2` exists only there).
        return Ok((
            quote! {
                #[doc = #doc]
                pub fn #name(#(#args),*) -> #ret {
                    #[cfg(target_arch = "x86_64")]
                    if let Some(width) = dynamics_model::trig::Avx2::detect() {
                        return unsafe { #avx2(width, #(#passed),*) };
                    }
                    #inner(dynamics_model::trig::Pairs, #(#passed),*)
                }
                #[cfg(target_arch = "x86_64")]
                #[target_feature(enable = "avx2,fma")]
                unsafe fn #avx2(width: dynamics_model::trig::Avx2, #(#args),*) -> #ret {
                    #inner(width, #(#passed),*)
                }
                #[inline(always)]
                fn #inner(#width: impl dynamics_model::trig::Width, #(#args),*) -> #ret {
                    #code
                    #tail
                }
            },
            body.lets,
        ));
    }
    let width = tail_uses_width.then(|| {
        let width = format_ident!("{}", WIDTH);
        quote! { let #width = dynamics_model::trig::Pairs; }
    });
    Ok((
        quote! {
            #[doc = #doc]
            pub fn #name(#(#args),*) -> #ret {
                #code
                #width
                #tail
            }
            #helpers
        },
        body.lets,
    ))
}

/// Whether `tokens` name the identifier `name` anywhere.
fn mentions(tokens: &TokenStream, name: &str) -> bool {
    tokens.clone().into_iter().any(|t| match t {
        proc_macro2::TokenTree::Ident(i) => i == name,
        proc_macro2::TokenTree::Group(g) => mentions(&g.stream(), name),
        _ => false,
    })
}

/// Which functions are compiled twice, for the generic target and for AVX2 + FMA, and chosen
/// per call (the token [`dynamics_model::trig::Avx2`]), where the body is not split into parts:
/// - the forward dynamics with two or more joints' sines ([`forward`]): the AVX2 copy
///   evaluates four per kernel instead of two, and its shorter latency for a last one or two
///   (biped `aba` 117 → 104 ns, the impulse 106 → 94 ns, contact 160 → 139 ns); `aba`'s and
///   the impulse maps' statements are in critical-path order ([`crate::schedule`]);
/// - the [`derivative`]s, whose two-operand SSE2 code is also about half register copies and
///   spills, which three-operand VEX code drops (biped `aba_derivatives` 393 → 313 ns).
///
/// Not the other functions, which would double their compile time for a few nanoseconds each
/// (docs/benchmarks.md, 2026-12-22). The results are the same bit for bit: no multiply-add is
/// fused (Rust does not contract), the same operations in the same order.
fn forward(name: &str) -> bool {
    name == "aba" || name.starts_with("constrained_dynamics_") || name.starts_with("impulse_")
}

/// See [`forward`].
fn derivative(name: &str) -> bool {
    name.ends_with("_derivatives") || name.ends_with("_partials")
}

/// What to generate beyond the dynamics themselves.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Exact first derivatives of forward dynamics, the contact algorithm, the impulse map and
    /// the contact drifts (code grows with NQ × the dynamics; off for very large models).
    pub derivatives: bool,
    /// Generate the floating-base variant of the model ([`Model::with_floating_base`]).
    pub floating_base: bool,
    /// A function body longer than this many statements is emitted as parts of about equal
    /// length ([`crate::split`]): rustc's time then stays linear in the module's size. The
    /// default suits both compile time and speed; 0 or `usize::MAX` are accepted.
    pub max_function_lets: usize,
    /// How `aba_derivatives` is computed (forward-mode tangents of ABA for small models,
    /// ∂RNEA and M⁻¹ for large ones, by default).
    pub derivative_algorithm: DerivativeAlgorithm,
    /// How the joints' sines and cosines are evaluated (batched, vectorised, by default).
    pub trigonometry: Trigonometry,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            derivatives: true,
            floating_base: false,
            max_function_lets: MAX_LETS,
            derivative_algorithm: DerivativeAlgorithm::Auto,
            trigonometry: Trigonometry::Batched,
        }
    }
}

/// Generates the module source (formatted, with header) for a checked model.
pub fn generate_module(model: &Model, module: &str, source_text: &str) -> Result<String, Error> {
    generate_module_with(model, module, source_text, Options::default())
}

/// [`generate_module`] with [`Options`].
/// What generation would refuse, checked before any work (and by `--check`): the module name
/// and the size limit of the derivative functions.
pub fn preflight(model: &Model, module: &str, options: Options) -> Result<(), Error> {
    let refuse = |message: String| Error::Generate {
        model: format!("{} ({})", model.name, model.source),
        message,
    };
    if let Some(why) = crate::identifier::problem(module) {
        return Err(refuse(format!("module name: {why}")));
    }
    if options.derivatives && model.nq > MAX_DOFS_WITH_DERIVATIVES {
        return Err(refuse(format!(
            "{} degrees of freedom; the derivative functions are generated for at most {MAX_DOFS_WITH_DERIVATIVES} \
             (their code grows with the number of joint pairs: a 64-joint chain gives 220 000 lines that rustc \
             needs 90 s to compile); leave them out with Builder::derivatives(false) or --no-derivatives",
            model.nq
        )));
    }
    Ok(())
}

/// The most degrees of freedom for which the derivative functions are generated (measured with
/// `examples/compile_time.rs`: a 64-joint chain gives 88 000 statements in 2.4 s, and rustc
/// needs 90 s for them at `opt-level = 2`).
pub const MAX_DOFS_WITH_DERIVATIVES: usize = 64;

/// The functions of every model: M, h, RNEA, ABA, the energies, the centre of mass, the link
/// placements.
fn dynamics_specs(model: &Model) -> Vec<FnSpec> {
    vec![
        mass_matrix_spec(model),
        bias_spec(model),
        rnea_spec(model),
        aba_spec(model),
        kinetic_energy_spec(model),
        potential_energy_spec(model),
        center_of_mass_spec(model),
        link_placements_spec(model),
    ]
}

/// `mass_matrix`'s spec.
fn mass_matrix_spec(model: &Model) -> FnSpec {
    let nq = model.nq;
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m1 = model.clone();
    FnSpec {
        name: "mass_matrix".into(),
        doc: " Joint-space mass matrix M(q) (CRBA).".into(),
        args: vec![("q", vq.clone())],
        ret: quote! { nalgebra::SMatrix<f64, NQ, NQ> },
        build: Box::new(move || {
            let q = inputs(&m1, "q");
            let fr = kinematics::frames(&m1, &q);
            crba::crba(&m1, &fr).into_iter().flatten().collect()
        }),
        finish: Box::new(move |outs, zero| {
            let m = format_ident!("m");
            let body = matrix_let(
                &m,
                quote! { nalgebra::SMatrix::<f64, NQ, NQ> },
                nq,
                nq,
                outs,
                zero,
            );
            quote! { #body m }
        }),
    }
}

/// `bias`'s spec.
fn bias_spec(model: &Model) -> FnSpec {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let tq = quote! { nalgebra::SVector<f64, NQ> };
    let m2 = model.clone();
    FnSpec {
        name: "bias".into(),
        doc: " Bias forces h(q, q̇) (Coriolis, centrifugal, gravity) with M q̈ + h = τ (RNEA at q̈ = 0).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone())],
        ret: tq.clone(),
        build: Box::new(move || {
            let (q, qd) = (inputs(&m2, "q"), inputs(&m2, "qd"));
            let fr = kinematics::frames(&m2, &q);
            rnea::rnea(&m2, &fr, &qd, &vec![Expr::constant(0.0); m2.nq], true)
        }),
        finish: Box::new(|outs, _| vector_ctor(quote! { NQ }, outs)),
    }
}

/// `rnea`'s spec.
fn rnea_spec(model: &Model) -> FnSpec {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let tq = quote! { nalgebra::SVector<f64, NQ> };
    let m3 = model.clone();
    FnSpec {
        name: "rnea".into(),
        doc: " Inverse dynamics τ = M(q) q̈ + h(q, q̇) (RNEA).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("qdd", vq.clone())],
        ret: tq.clone(),
        build: Box::new(move || {
            let (q, qd, qdd) = (inputs(&m3, "q"), inputs(&m3, "qd"), inputs(&m3, "qdd"));
            let fr = kinematics::frames(&m3, &q);
            rnea::rnea(&m3, &fr, &qd, &qdd, true)
        }),
        finish: Box::new(|outs, _| vector_ctor(quote! { NQ }, outs)),
    }
}

/// `aba`'s spec.
fn aba_spec(model: &Model) -> FnSpec {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let tq = quote! { nalgebra::SVector<f64, NQ> };
    let m4 = model.clone();
    FnSpec {
        name: "aba".into(),
        doc: " Forward dynamics q̈ = M⁻¹(τ − h) by the articulated-body algorithm, O(N).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("tau", vq.clone())],
        ret: tq.clone(),
        build: Box::new(move || {
            let (q, qd, tau) = (inputs(&m4, "q"), inputs(&m4, "qd"), inputs(&m4, "tau"));
            let fr = kinematics::frames(&m4, &q);
            let art = aba::articulated(&m4, &fr).coupled(&m4, &fr);
            aba::aba(&m4, &fr, &art, &qd, &tau)
        }),
        finish: Box::new(|outs, _| vector_ctor(quote! { NQ }, outs)),
    }
}

/// `kinetic_energy`'s spec.
fn kinetic_energy_spec(model: &Model) -> FnSpec {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m5 = model.clone();
    FnSpec {
        name: "kinetic_energy".into(),
        doc: " Kinetic energy ½ q̇ᵀ M q̇.".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone())],
        ret: quote! { f64 },
        build: Box::new(move || {
            let (q, qd) = (inputs(&m5, "q"), inputs(&m5, "qd"));
            let fr = kinematics::frames(&m5, &q);
            vec![energy::kinetic_energy(&m5, &fr, &qd)]
        }),
        finish: Box::new(|outs, _| outs[0].clone()),
    }
}

/// `potential_energy`'s spec.
fn potential_energy_spec(model: &Model) -> FnSpec {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m6 = model.clone();
    FnSpec {
        name: "potential_energy".into(),
        doc: " Potential energy −Σ mᵢ g·cᵢ (zero at the world origin).".into(),
        args: vec![("q", vq.clone())],
        ret: quote! { f64 },
        build: Box::new(move || {
            let q = inputs(&m6, "q");
            let fr = kinematics::frames(&m6, &q);
            vec![energy::potential_energy(&m6, &fr)]
        }),
        finish: Box::new(|outs, _| outs[0].clone()),
    }
}

/// `center_of_mass`'s spec.
fn center_of_mass_spec(model: &Model) -> FnSpec {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m7 = model.clone();
    FnSpec {
        name: "center_of_mass".into(),
        doc: " Centre of mass in world coordinates.".into(),
        args: vec![("q", vq.clone())],
        ret: quote! { nalgebra::SVector<f64, DIM> },
        build: Box::new(move || {
            let q = inputs(&m7, "q");
            let fr = kinematics::frames(&m7, &q);
            energy::center_of_mass(&m7, &fr)[..m7.contact_dim()].to_vec()
        }),
        finish: Box::new(|outs, _| vector_ctor(quote! { DIM }, outs)),
    }
}

/// `link_placements`'s spec.
fn link_placements_spec(model: &Model) -> FnSpec {
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let (d, nl) = (model.contact_dim(), model.links.len());
    let nl_l = Literal::usize_unsuffixed(nl);
    let m7b = model.clone();
    FnSpec {
        name: "link_placements".into(),
        doc: " Each link's placement (Pinocchio's `oMi`): rotation link → world, frame origin."
            .into(),
        args: vec![("q", vq.clone())],
        ret: quote! { [(nalgebra::SMatrix<f64, DIM, DIM>, nalgebra::SVector<f64, DIM>); #nl_l] },
        build: Box::new(move || {
            let q = inputs(&m7b, "q");
            let fr = kinematics::frames(&m7b, &q);
            let d = m7b.contact_dim();
            // i_X_0 rotates world into link coordinates: oRi = Eᵀ
            fr.x0
                .iter()
                .flat_map(|x| {
                    let mut v: Vec<Expr> = (0..d)
                        .flat_map(|r| (0..d).map(move |c| x.e[c][r]))
                        .collect();
                    v.extend_from_slice(&x.r[..d]);
                    v
                })
                .collect()
        }),
        finish: Box::new(move |outs, _| {
            let per = d * d + d;
            let links = (0..nl).map(|l| {
                let o = &outs[l * per..(l + 1) * per];
                let (rot, pos) = (&o[..d * d], &o[d * d..]);
                let p = vector_ctor(quote! { DIM }, pos);
                quote! { (Rotation::from_row_slice(&[#(#rot),*]), #p) }
            });
            quote! {
                type Rotation = nalgebra::SMatrix<f64, DIM, DIM>;
                [#(#links),*]
            }
        }),
    }
}

/// Segments (link, from, to) in link coordinates that draw the robot as a stick figure: from
/// each link's joint to its children's joints, its contact points and the far end of a uniform
/// body hung from the joint (twice the centre of mass: a `shape`'s end).
pub fn skeleton_segments(model: &Model) -> Vec<(usize, [f64; 3], [f64; 3])> {
    let near = |a: [f64; 3], b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-9);
    let mut out = Vec::new();
    for (i, l) in model.links.iter().enumerate() {
        let children = model
            .links
            .iter()
            .filter(|c| c.parent == Some(i))
            .map(|c| c.joint.origin.pos);
        let contacts = model
            .contacts
            .iter()
            .filter(|c| c.link == i)
            .map(|c| c.point);
        let end = (l.inertia.mass > 0.0).then(|| l.inertia.com.map(|x| 2.0 * x));
        let mut ends: Vec<[f64; 3]> = Vec::new();
        for p in children.chain(contacts).chain(end) {
            if !near(p, [0.0; 3]) && !ends.iter().any(|e| near(*e, p)) {
                ends.push(p);
            }
        }
        out.extend(ends.into_iter().map(|p| (i, [0.0; 3], p)));
    }
    out
}

/// The contact points' values as `[SVector<f64, DIM>; NC]`.
fn point_array(outs: &[TokenStream], nc: usize, dim: usize) -> TokenStream {
    let pts = (0..nc).map(|c| vector_ctor(quote! { DIM }, &outs[c * dim..(c + 1) * dim]));
    quote! { [#(#pts),*] }
}

/// The operational-space tail shared by the contact and impulse terms: `minv_jt`, `omega`
/// and `rhs` from the outputs after `extra` leading entries.
fn op_tail(outs: &[TokenStream], zero: &[bool], extra: usize, nq: usize, nr: usize) -> TokenStream {
    // outputs: [extra vector entries][minv_jt nq×nr][omega nr×nr][rhs nr]
    let k = format_ident!("minv_jt");
    let o = format_ident!("omega");
    let a = extra;
    let b = a + nq * nr;
    let cc = b + nr * nr;
    // minv_jt is stored column by column (one column per row of J)
    let mut kt = Vec::with_capacity(nq * nr);
    let mut kz = Vec::with_capacity(nq * nr);
    for r in 0..nq {
        for col in 0..nr {
            kt.push(outs[a + col * nq + r].clone());
            kz.push(zero[a + col * nq + r]);
        }
    }
    let kbody = matrix_let(
        &k,
        quote! { nalgebra::SMatrix::<f64, NQ, NR> },
        nq,
        nr,
        &kt,
        &kz,
    );
    let obody = matrix_let(
        &o,
        quote! { nalgebra::SMatrix::<f64, NR, NR> },
        nr,
        nr,
        &outs[b..cc],
        &zero[b..cc],
    );
    let rhs = vector_ctor(quote! { NR }, &outs[cc..cc + nr]);
    quote! {
        #kbody
        #obody
        let rhs = #rhs;
    }
}

/// The contact functions (models with contact points): positions, velocities, Jacobians,
/// drifts, the terms of the contact and impulse algorithms, and their solves for each of
/// `sets` ([`specialized_active_sets`]).
fn contact_specs(model: &Model, sets: &[Vec<usize>]) -> Vec<FnSpec> {
    vec![
        contact_positions_spec(model),
        contact_velocities_spec(model),
        contact_jacobians_spec(model),
        contact_drifts_spec(model),
        contact_terms_spec(model),
        impulse_terms_spec(model),
    ]
    .into_iter()
    .chain(sets.iter().flat_map(|set| {
        [
            active_set_spec(model, set, Solve::Contact),
            active_set_spec(model, set, Solve::Impulse),
        ]
    }))
    .collect()
}

/// Contacts up to which the contact and collision algorithms are also generated for each
/// active set, their LDLᵀ of Ω_A unrolled (2^NC − 1 sets: 7 at three contacts). Above
/// it only the run-time masked solve is generated (Solo-12's four feet would need 15 sets).
pub const MAX_CONTACTS_PER_SET: usize = 3;

/// The active sets (contact indices, increasing) that get their own unrolled solve: every
/// non-empty set of a model with at most [`MAX_CONTACTS_PER_SET`] contacts whose Ω_A is
/// positive definite at three test configurations. A set with a contact that cannot move
/// (the biped's stance foot, pinned at the base: zero rows of J) is left to the run-time
/// solve, which refuses it; unrolled, its zero pivot would fold to a division by zero.
pub fn specialized_active_sets(model: &Model) -> Vec<Vec<usize>> {
    let nc = model.contacts.len();
    if nc == 0 || nc > MAX_CONTACTS_PER_SET {
        return Vec::new();
    }
    let dim = model.contact_dim();
    // M's Cholesky factor and every contact's Jacobian at each test configuration
    let configurations: Vec<_> = (0..3)
        .map(|k| {
            let q: Vec<f64> = (0..model.nq)
                .map(|i| 0.4 * (1.3 * i as f64 + k as f64).sin())
                .collect();
            let jacobians: Vec<_> = (0..nc)
                .map(|c| crate::runtime::contact_jacobian(model, &q, c))
                .collect();
            (crate::runtime::mass_matrix(model, &q).cholesky(), jacobians)
        })
        .collect();
    let regular = |set: &[usize]| {
        configurations.iter().all(|(m, jacobians)| {
            let Some(m) = m else {
                return false;
            };
            let j = nalgebra::DMatrix::from_fn(set.len() * dim, model.nq, |r, c| {
                jacobians[set[r / dim]][(r % dim, c)]
            });
            let omega = &j * m.solve(&j.transpose());
            let scale = omega.diagonal().amax();
            omega.cholesky().is_some_and(|l| {
                (0..l.l_dirty().nrows()).all(|r| l.l_dirty()[(r, r)].powi(2) > 1e-9 * scale)
            })
        })
    };
    (1..1usize << nc)
        .map(|mask| (0..nc).filter(|c| mask & (1 << c) != 0).collect::<Vec<_>>())
        .filter(|set| regular(set))
        .collect()
}

/// The solve an active-set function does: the contact algorithm or the collision algorithm.
#[derive(Clone, Copy, PartialEq)]
enum Solve {
    Contact,
    Impulse,
}

/// The function name of an active set's solve: `constrained_dynamics_swing_foot`,
/// `impulse_stance_foot_and_swing_foot`.
fn active_set_name(model: &Model, set: &[usize], solve: Solve) -> String {
    let names: Vec<&str> = set
        .iter()
        .map(|&c| model.contacts[c].name.as_str())
        .collect();
    let stem = match solve {
        Solve::Contact => "constrained_dynamics",
        Solve::Impulse => "impulse",
    };
    format!("{stem}_{}", names.join("_and_"))
}

/// One active set's contact (paper eqs. 4–5) or collision (eq. 6) algorithm, straight-line:
/// only the active rows' M⁻¹Jᵀ, the LDLᵀ of Ω_A unrolled, and its pivots checked as the
/// run-time solve checks them (`None` when Ω_A is degenerate at this q).
fn active_set_spec(model: &Model, set: &[usize], solve: Solve) -> FnSpec {
    let (nc, dim, nq) = (model.contacts.len(), model.contact_dim(), model.nq);
    let na = set.len() * dim;
    let rows: Vec<bool> = (0..nc * dim).map(|r| set.contains(&(r / dim))).collect();
    let names: Vec<String> = set
        .iter()
        .map(|&c| format!("`{}`", model.contacts[c].name))
        .collect();
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m = model.clone();
    let (doc, args) = match solve {
        Solve::Contact => (
            format!(
                " The contact algorithm (paper eqs. 4–5) with exactly {} held, its Ω_A LDLᵀ \
                 unrolled: q̈ and the contact forces, `None` if Ω_A is degenerate at q. \
                 [`constrained_dynamics`] calls it for this active set.",
                names.join(" and ")
            ),
            vec![("q", vq.clone()), ("qd", vq.clone()), ("tau", vq.clone())],
        ),
        Solve::Impulse => (
            format!(
                " The collision algorithm (paper eq. 6) at exactly {}, its Ω_A LDLᵀ unrolled: \
                 q̇⁺ and the impulses, `None` if Ω_A is degenerate at q. [`impulse`] calls it \
                 for this active set.",
                names.join(" and ")
            ),
            vec![("q", vq.clone()), ("qd_minus", vq.clone())],
        ),
    };
    let set_fin = set.to_vec();
    FnSpec {
        name: active_set_name(model, set, solve).into(),
        doc,
        args,
        ret: quote! { Option<(nalgebra::SVector<f64, NQ>, [nalgebra::SVector<f64, DIM>; NC])> },
        build: Box::new(move || {
            let q = inputs(&m, "q");
            let fr = kinematics::frames(&m, &q);
            let art = aba::articulated(&m, &fr).coupled(&m, &fr);
            let (base, op, rhs) = match solve {
                Solve::Contact => {
                    let (qd, tau) = (inputs(&m, "qd"), inputs(&m, "tau"));
                    let t = contact::contact_terms(&m, &fr, &art, &qd, &tau);
                    (t.qdd_free, t.op, t.rhs)
                }
                Solve::Impulse => {
                    let qd = inputs(&m, "qd_minus");
                    let t = impulse::impulse_terms(&m, &fr, &art, &qd);
                    (qd, t.op, t.rhs)
                }
            };
            <Expr as crate::scalar::Scalar>::section(
                "LDLᵀ of Ω_A on the active rows, λ_A = −Ω_A⁻¹ rhs_A",
            );
            let (lambda, pivots) = contact::ldlt_solve(&op.omega, &rhs, &rows);
            let active: Vec<usize> = (0..rows.len()).filter(|&r| rows[r]).collect();
            let mut out: Vec<Expr> = (0..nq)
                .map(|i| {
                    active
                        .iter()
                        .fold(base[i], |acc, &r| acc + op.minv_jt[r][i] * lambda[r])
                })
                .collect();
            out.extend(active.iter().map(|&r| lambda[r]));
            out.extend(pivots);
            out.extend(active.iter().map(|&r| op.omega[r][r]));
            out
        }),
        finish: Box::new(move |outs, _| {
            let result = vector_ctor(quote! { NQ }, &outs[..nq]);
            let (lambda, rest) = outs[nq..].split_at(na);
            let (pivots, diagonal) = rest.split_at(na);
            let mut next = lambda.chunks(dim);
            let per_contact = (0..nc).map(|c| match set_fin.contains(&c) {
                true => vector_ctor(quote! { DIM }, next.next().unwrap_or_default()),
                false => quote! { nalgebra::SVector::<f64, DIM>::zeros() },
            });
            quote! {
                // None when Ω_A is degenerate, as the run-time solve judges it.
                dynamics_model::contact::regular_pivots([#(#pivots),*], [#(#diagonal),*])
                    .then_some((#result, [#(#per_contact),*]))
            }
        }),
    }
}

/// `contact_positions`'s spec.
fn contact_positions_spec(model: &Model) -> FnSpec {
    let nc = model.contacts.len();
    let dim = model.contact_dim();
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m8 = model.clone();
    FnSpec {
        name: "contact_positions".into(),
        doc: " World positions of the contact points, in the order of `CONTACT_NAMES`.".into(),
        args: vec![("q", vq.clone())],
        ret: quote! { [nalgebra::SVector<f64, DIM>; NC] },
        build: Box::new(move || {
            let q = inputs(&m8, "q");
            let fr = kinematics::frames(&m8, &q);
            let d = m8.contact_dim();
            m8.contacts
                .iter()
                .flat_map(|c| kinematics::contact_position(&fr, c)[..d].to_vec())
                .collect()
        }),
        finish: Box::new(move |outs, _| point_array(outs, nc, dim)),
    }
}

/// `contact_velocities`'s spec.
fn contact_velocities_spec(model: &Model) -> FnSpec {
    let nc = model.contacts.len();
    let dim = model.contact_dim();
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m9 = model.clone();
    FnSpec {
        name: "contact_velocities".into(),
        doc: " World velocities of the contact points (J_c q̇).".into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone())],
        ret: quote! { [nalgebra::SVector<f64, DIM>; NC] },
        build: Box::new(move || {
            let (q, qd) = (inputs(&m9, "q"), inputs(&m9, "qd"));
            let fr = kinematics::frames(&m9, &q);
            let (v, _) = kinematics::velocities_accelerations(&m9, &fr, &qd, None);
            let d = m9.contact_dim();
            m9.contacts
                .iter()
                .flat_map(|c| kinematics::contact_velocity(&fr, &v, c)[..d].to_vec())
                .collect()
        }),
        finish: Box::new(move |outs, _| point_array(outs, nc, dim)),
    }
}

/// `contact_jacobians`'s spec.
fn contact_jacobians_spec(model: &Model) -> FnSpec {
    let nc = model.contacts.len();
    let dim = model.contact_dim();
    let nq = model.nq;
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m10 = model.clone();
    FnSpec {
        name: "contact_jacobians".into(),
        doc: " Contact Jacobians J_c (DIM × NQ each, world frame).".into(),
        args: vec![("q", vq.clone())],
        ret: quote! { [nalgebra::SMatrix<f64, DIM, NQ>; NC] },
        build: Box::new(move || {
            let q = inputs(&m10, "q");
            let fr = kinematics::frames(&m10, &q);
            let d = m10.contact_dim();
            let mut out = Vec::new();
            for c in &m10.contacts {
                let cols = kinematics::contact_jacobian(&m10, &fr, c);
                for r in 0..d {
                    out.extend(cols.iter().map(|col| col[r]));
                }
            }
            out
        }),
        finish: Box::new(move |outs, zero| {
            let mut parts = Vec::new();
            let mut lets = TokenStream::new();
            for c in 0..nc {
                let j = format_ident!("j{}", c);
                let range = c * dim * nq..(c + 1) * dim * nq;
                lets.extend(matrix_let(
                    &j,
                    quote! { nalgebra::SMatrix::<f64, DIM, NQ> },
                    dim,
                    nq,
                    &outs[range.clone()],
                    &zero[range],
                ));
                parts.push(j);
            }
            quote! { #lets [#(#parts),*] }
        }),
    }
}

/// `contact_drifts`'s spec.
fn contact_drifts_spec(model: &Model) -> FnSpec {
    let nc = model.contacts.len();
    let dim = model.contact_dim();
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m11 = model.clone();
    FnSpec {
        name: "contact_drifts".into(),
        doc: " Contact drifts J̇_c q̇: the contact points' accelerations at q̈ = 0, without gravity."
            .into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone())],
        ret: quote! { [nalgebra::SVector<f64, DIM>; NC] },
        build: Box::new(move || {
            let (q, qd) = (inputs(&m11, "q"), inputs(&m11, "qd"));
            let fr = kinematics::frames(&m11, &q);
            contact::drift(&m11, &fr, &qd)
        }),
        finish: Box::new(move |outs, _| point_array(outs, nc, dim)),
    }
}

/// `contact_terms`'s spec.
fn contact_terms_spec(model: &Model) -> FnSpec {
    let nc = model.contacts.len();
    let dim = model.contact_dim();
    let nr = nc * dim;
    let nq = model.nq;
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m12 = model.clone();
    FnSpec {
        name: "contact_terms".into(),
        doc: " Terms of the contact algorithm for all contact rows (paper eq. 4): the free \
              acceleration q̈_f, M⁻¹J_cᵀ, Ω = J_c M⁻¹ J_cᵀ and J_c q̈_f + J̇_c q̇."
            .into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone()), ("tau", vq.clone())],
        ret: quote! { ContactTerms },
        build: Box::new(move || {
            let (q, qd, tau) = (inputs(&m12, "q"), inputs(&m12, "qd"), inputs(&m12, "tau"));
            let fr = kinematics::frames(&m12, &q);
            let art = aba::articulated(&m12, &fr).coupled(&m12, &fr);
            let t = contact::contact_terms(&m12, &fr, &art, &qd, &tau);
            let mut out = t.qdd_free.clone();
            out.extend(t.op.minv_jt.iter().flatten());
            out.extend(t.op.omega.iter().flatten());
            out.extend(t.rhs.iter());
            out
        }),
        finish: Box::new(move |outs, zero| {
            let qf = vector_ctor(quote! { NQ }, &outs[..nq]);
            let tail = op_tail(outs, zero, nq, nq, nr);
            quote! { let qdd_free = #qf; #tail ContactTerms { qdd_free, minv_jt, omega, rhs } }
        }),
    }
}

/// `impulse_terms`'s spec.
fn impulse_terms_spec(model: &Model) -> FnSpec {
    let nc = model.contacts.len();
    let dim = model.contact_dim();
    let nr = nc * dim;
    let nq = model.nq;
    let vq = quote! { &nalgebra::SVector<f64, NQ> };
    let m13 = model.clone();
    FnSpec {
        name: "impulse_terms".into(),
        doc: " Terms of the collision algorithm for all contact rows (paper eq. 6): M⁻¹J_cᵀ, Ω \
              and the contact velocities J_c q̇⁻."
            .into(),
        args: vec![("q", vq.clone()), ("qd", vq.clone())],
        ret: quote! { ImpulseTerms },
        build: Box::new(move || {
            let (q, qd) = (inputs(&m13, "q"), inputs(&m13, "qd"));
            let fr = kinematics::frames(&m13, &q);
            let art = aba::articulated(&m13, &fr).coupled(&m13, &fr);
            let t = impulse::impulse_terms(&m13, &fr, &art, &qd);
            let mut out: Vec<Expr> = t.op.minv_jt.iter().flatten().copied().collect();
            out.extend(t.op.omega.iter().flatten());
            out.extend(t.rhs.iter());
            out
        }),
        finish: Box::new(move |outs, zero| {
            let tail = op_tail(outs, zero, 0, nq, nr);
            quote! { #tail ImpulseTerms { minv_jt, omega, rhs } }
        }),
    }
}

pub fn generate_module_with(
    model: &Model,
    module: &str,
    source_text: &str,
    options: Options,
) -> Result<String, Error> {
    preflight(model, module, options)?;
    let mut titles = Vec::new();
    // one list for the per-set functions and for the dispatch that calls them
    let sets = specialized_active_sets(model);
    let (fns, stats) = functions(model, &sets, options, &mut titles)?;
    let support = support_code(model, &sets, options);
    let sizes = size_constants(model);
    let tables = model_tables(model);
    let tree = tree_constants(model);
    let leg_swap = leg_swap_module(model);
    let indices = index_modules(model);
    let mod_ident = format_ident!("{}", module);
    let mod_doc = format!(
        " Dynamics of `{}` ({} dofs, {} contacts, {}), generated from `{}`.",
        model.name,
        model.nq,
        model.contacts.len(),
        if model.planar { "planar" } else { "spatial" },
        model.source
    );
    let file = quote! {
        #[doc = #mod_doc]
        #[allow(clippy::all, clippy::pedantic, clippy::nursery)]
        pub mod #mod_ident {
            #sizes
            #tables
            #tree
            #leg_swap
            #indices
            /// A unit type naming this model, for trait implementations in embedding crates.
            #[derive(Clone, Copy, Debug, Default)]
            pub struct Handle;
            #(#fns)*
            #support
        }
    };
    let parsed: syn::File = syn::parse2(file).map_err(|e| Error::Generate {
        model: model.name.clone(),
        message: format!("internal error, generated code does not parse: {e}"),
    })?;
    let body = crate::emit::banners_to_comments(&prettyplease::unparse(&parsed), &titles);
    Ok(header(model, source_text, &stats) + &body)
}

/// Every generated function, and its statement count for the header.
fn functions(
    model: &Model,
    sets: &[Vec<usize>],
    options: Options,
    titles: &mut Vec<String>,
) -> Result<(Vec<TokenStream>, Vec<String>), Error> {
    let mut specs = dynamics_specs(model);
    if !model.contacts.is_empty() {
        specs.extend(contact_specs(model, sets));
    }
    if options.derivatives {
        specs.extend(crate::generate_derivatives::specs(
            model,
            options.derivative_algorithm,
        ));
    }
    let mut fns = Vec::new();
    let mut stats = Vec::new();
    for s in &specs {
        let (f, lets) = emit_fn(
            s,
            &model.name,
            titles,
            options.max_function_lets,
            options.trigonometry,
        )?;
        fns.push(f);
        stats.push(format!("{}: {lets}", s.name));
    }
    Ok((fns, stats))
}

/// The output types and the numeric tails of the functions (contact solves, derivatives).
fn support_code(model: &Model, sets: &[Vec<usize>], options: Options) -> TokenStream {
    let mut code = TokenStream::new();
    let forward = options.derivative_algorithm.forward_mode(model.nq);
    if options.derivatives {
        code.extend(crate::generate_derivatives::support(
            forward,
            crate::generate_derivatives::one_pass(model),
        ));
    }
    if !model.contacts.is_empty() {
        code.extend(contact_support(model, sets));
        if options.derivatives {
            code.extend(crate::generate_derivatives::contact_support(forward));
        }
    }
    code
}

/// The statements a generated module's functions have, read from its header (0 if it has none).
pub fn statement_count(code: &str) -> usize {
    code.lines()
        .take(8)
        .find_map(|l| l.strip_prefix("// Statements per function: "))
        .map(|l| {
            l.trim_end_matches('.')
                .split(", ")
                .filter_map(|f| f.rsplit(": ").next()?.parse::<usize>().ok())
                .sum()
        })
        .unwrap_or(0)
}

/// The file's header: generator, source and its fingerprint, dofs, contacts, statements.
fn header(model: &Model, source_text: &str, stats: &[String]) -> String {
    format!(
        "// @generated by {GENERATOR} from `{}` (fnv1a64 {:016x}). Do not edit.\n\
         // Model `{}`: {} dofs ({}), {} contacts ({}).\n\
         // Statements per function: {}.\n\n",
        model.source,
        fingerprint(source_text),
        model.name,
        model.nq,
        model.joint_names.join(", "),
        model.contacts.len(),
        model
            .contacts
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
        stats.join(", "),
    )
}

/// NAME, SOURCE and the sizes NQ, NC, DIM, NR; PLANAR, GRAVITY, TOTAL_MASS.
fn size_constants(model: &Model) -> TokenStream {
    let (nq, nc, dim) = (model.nq, model.contacts.len(), model.contact_dim());
    let (nq_l, nc_l, dim_l, nr_l) = (
        Literal::usize_unsuffixed(nq),
        Literal::usize_unsuffixed(nc),
        Literal::usize_unsuffixed(dim),
        Literal::usize_unsuffixed(nc * dim),
    );
    let gtok: Vec<TokenStream> = model.gravity[..dim]
        .iter()
        .map(|x| {
            let l = Literal::f64_unsuffixed(x.abs());
            if *x < 0.0 {
                quote! { -#l }
            } else {
                quote! { #l }
            }
        })
        .collect();
    let (name, source, planar) = (&model.name, &model.source, model.planar);
    let total_mass = Literal::f64_unsuffixed(model.total_mass());
    quote! {
        pub const NAME: &str = #name;
        pub const SOURCE: &str = #source;
        /// Number of generalized coordinates.
        pub const NQ: usize = #nq_l;
        /// Number of contact points.
        pub const NC: usize = #nc_l;
        /// Components of a contact point (2 planar, 3 spatial).
        pub const DIM: usize = #dim_l;
        /// Contact rows (NC × DIM).
        pub const NR: usize = #nr_l;
        pub const PLANAR: bool = #planar;
        pub const GRAVITY: [f64; DIM] = [#(#gtok),*];
        pub const TOTAL_MASS: f64 = #total_mass;
    }
}

/// Per joint: names, motors, limits; the link and contact names.
fn model_tables(model: &Model) -> TokenStream {
    let joint_names = &model.joint_names;
    let contact_names: Vec<&String> = model.contacts.iter().map(|c| &c.name).collect();
    let link_names: Vec<&String> = model.links.iter().map(|l| &l.name).collect();
    let nl_l = Literal::usize_unsuffixed(link_names.len());
    let actuated = model.actuated();
    let limits = model.limits();
    let limit_list = |f: &dyn Fn(&crate::model::Limits) -> f64| -> Vec<TokenStream> {
        limits
            .iter()
            .map(|l| match f(l) {
                v if v == f64::INFINITY => quote! { f64::INFINITY },
                v if v == f64::NEG_INFINITY => quote! { f64::NEG_INFINITY },
                v => {
                    let lit = Literal::f64_unsuffixed(v);
                    quote! { #lit }
                }
            })
            .collect()
    };
    let (lower, upper) = (limit_list(&|l| l.lower), limit_list(&|l| l.upper));
    let (velocity, effort) = (limit_list(&|l| l.velocity), limit_list(&|l| l.effort));
    quote! {
        /// Joint names in q order.
        pub const JOINT_NAMES: [&str; NQ] = [#(#joint_names),*];
        pub const ACTUATED: [bool; NQ] = [#(#actuated),*];
        /// Range of each coordinate (the model's `limits`; ±∞ where it gives none).
        pub const LOWER: [f64; NQ] = [#(#lower),*];
        pub const UPPER: [f64; NQ] = [#(#upper),*];
        /// Largest |q̇ᵢ| and |τᵢ| (∞ where the model gives none).
        pub const VELOCITY_LIMIT: [f64; NQ] = [#(#velocity),*];
        pub const EFFORT_LIMIT: [f64; NQ] = [#(#effort),*];
        /// Link names in topological order (parent before child).
        pub const LINK_NAMES: [&str; #nl_l] = [#(#link_names),*];
        pub const CONTACT_NAMES: [&str; NC] = [#(#contact_names),*];
    }
}

/// The tree (each link's parent and joint, each contact's link) and the stick figure.
fn tree_constants(model: &Model) -> TokenStream {
    let nl_l = Literal::usize_unsuffixed(model.links.len());
    let option = |o: Option<usize>| match o {
        Some(i) => {
            let i = Literal::usize_unsuffixed(i);
            quote! { Some(#i) }
        }
        None => quote! { None },
    };
    let link_parents = model.links.iter().map(|l| option(l.parent));
    let link_joints = model.links.iter().map(|l| option(l.joint.index));
    let contact_links = model
        .contacts
        .iter()
        .map(|c| Literal::usize_unsuffixed(c.link));
    let point = |p: [f64; 3]| {
        let p = p.map(|x| Literal::f64_unsuffixed(x + 0.0));
        quote! { [#(#p),*] }
    };
    let segments = skeleton_segments(model);
    let ns_l = Literal::usize_unsuffixed(segments.len());
    let segments = segments.iter().map(|&(l, a, b)| {
        let (l, a, b) = (Literal::usize_unsuffixed(l), point(a), point(b));
        quote! { (#l, #a, #b) }
    });
    let dof_parents = model.dof_parents().into_iter().map(option);
    quote! {
        /// Each dof's parent dof (the tree of M's sparsity; `None`: a root).
        pub const DOF_PARENTS: [Option<usize>; NQ] = [#(#dof_parents),*];
        /// Each link's parent link (`None`: the world).
        pub const LINK_PARENTS: [Option<usize>; #nl_l] = [#(#link_parents),*];
        /// Each link's joint, as an index into q.
        pub const LINK_JOINTS: [Option<usize>; #nl_l] = [#(#link_joints),*];
        /// The link each contact point is on.
        pub const CONTACT_LINKS: [usize; NC] = [#(#contact_links),*];
        /// A stick figure: segments (link, from, to) in link coordinates (place them with
        /// [`link_placements`]).
        pub const SKELETON: [(usize, [f64; 3], [f64; 3]); #ns_l] = [#(#segments),*];
    }
}

/// The module `leg_swap` of a model that declares one.
fn leg_swap_module(model: &Model) -> Option<TokenStream> {
    let s = model.leg_swap.as_ref()?;
    let a = model
        .leg_swap_matrix()
        .expect("a model with leg_swap has its matrix");
    let rows = a.chunks(model.nq).map(|r| {
        let r = r.iter().map(|x| Literal::f64_unsuffixed(*x + 0.0));
        quote! { [#(#r),*] }
    });
    let [f0, f1] = s.feet.map(Literal::usize_unsuffixed);
    let np = Literal::usize_unsuffixed(s.pairs.len());
    let pairs = s.pairs.iter().map(|&(a, b)| {
        let (a, b) = (Literal::usize_unsuffixed(a), Literal::usize_unsuffixed(b));
        quote! { (#a, #b) }
    });
    Some(quote! {
        /// The YAML's `leg_swap`: the relabelling when the legs exchange roles.
        pub mod leg_swap {
            use super::NQ;
            /// q' = A q, q̇' = A q̇ (and τ' = A⁻ᵀ τ).
            pub const A: [[f64; NQ]; NQ] = [#(#rows),*];
            /// Contact indices of the stance foot and the swing foot.
            pub const FEET: [usize; 2] = [#f0, #f1];
            /// Link pairs (stance side, swing side) that exchange labels.
            pub const PAIRS: [(usize, usize); #np] = [#(#pairs),*];
        }
    })
}

/// The modules `joint` and `contact`: an index constant per name.
fn index_modules(model: &Model) -> TokenStream {
    let consts = |names: Vec<&String>| -> Vec<TokenStream> {
        names
            .iter()
            .enumerate()
            .map(|(i, n)| {
                let id = format_ident!("{}", n.to_uppercase());
                let i = Literal::usize_unsuffixed(i);
                quote! { pub const #id: usize = #i; }
            })
            .collect()
    };
    let joint_consts = consts(model.joint_names.iter().collect());
    let contact_consts = consts(model.contacts.iter().map(|c| &c.name).collect());
    quote! {
        /// Index of each joint in q.
        pub mod joint { #(#joint_consts)* }
        /// Index of each contact point.
        pub mod contact { #(#contact_consts)* }
    }
}

/// The contact and collision algorithms' entry points: each active set of
/// [`specialized_active_sets`] goes to its own unrolled solve, any other to the run-time one
/// (choose the active rows, solve the small Ω system by Cholesky: `dynamics_model::contact`,
/// shared by every module).
fn contact_support(model: &Model, sets: &[Vec<usize>]) -> TokenStream {
    let nc = model.contacts.len();
    // `[true, false] => impulse_stance_foot(q, qd_minus),` for each set
    let arms = |solve: Solve, args: TokenStream| -> Vec<TokenStream> {
        sets.iter()
            .map(|set| {
                let flags = (0..nc).map(|c| set.contains(&c));
                let f = format_ident!("{}", active_set_name(model, set, solve));
                quote! { [#(#flags),*] => #f(#args), }
            })
            .collect()
    };
    let contact_arms = arms(Solve::Contact, quote! { q, qd, tau });
    let impulse_arms = arms(Solve::Impulse, quote! { q, qd_minus });
    quote! {
        /// Output of [`contact_terms`].
        #[derive(Clone, Debug)]
        pub struct ContactTerms {
            pub qdd_free: nalgebra::SVector<f64, NQ>,
            pub minv_jt: nalgebra::SMatrix<f64, NQ, NR>,
            pub omega: nalgebra::SMatrix<f64, NR, NR>,
            pub rhs: nalgebra::SVector<f64, NR>,
        }

        /// Output of [`impulse_terms`].
        #[derive(Clone, Debug)]
        pub struct ImpulseTerms {
            pub minv_jt: nalgebra::SMatrix<f64, NQ, NR>,
            pub omega: nalgebra::SMatrix<f64, NR, NR>,
            pub rhs: nalgebra::SVector<f64, NR>,
        }

        /// The active-set solve, shared by every generated module (crate `dynamics-model`).
        pub use dynamics_model::contact::{mask_rows, masked_cholesky, solve_active, split};

        /// The contact algorithm (paper eqs. 4–5): q̈ with the active contacts held, and their
        /// forces on the robot (zero for inactive contacts), M q̈ + h = τ + Σ J_iᵀ f_i; `None`
        /// if the active contacts are degenerate (Ω_A singular).
        pub fn constrained_dynamics(
            q: &nalgebra::SVector<f64, NQ>,
            qd: &nalgebra::SVector<f64, NQ>,
            tau: &nalgebra::SVector<f64, NQ>,
            active: &[bool; NC],
        ) -> Option<(nalgebra::SVector<f64, NQ>, [nalgebra::SVector<f64, DIM>; NC])> {
            match *active {
                #(#contact_arms)*
                _ => constrained_dynamics_any(q, qd, tau, active),
            }
        }

        /// [`constrained_dynamics`] by the run-time masked Cholesky of Ω, for any active set.
        pub fn constrained_dynamics_any(
            q: &nalgebra::SVector<f64, NQ>,
            qd: &nalgebra::SVector<f64, NQ>,
            tau: &nalgebra::SVector<f64, NQ>,
            active: &[bool; NC],
        ) -> Option<(nalgebra::SVector<f64, NQ>, [nalgebra::SVector<f64, DIM>; NC])> {
            let t = contact_terms(q, qd, tau);
            let lambda = solve_active(&t.omega, &t.rhs, active)?;
            Some((t.qdd_free + t.minv_jt * lambda, split(&lambda)))
        }

        /// The collision algorithm (paper eq. 6): q̇⁺ after an inelastic impact at the active
        /// contacts, and their impulses on the robot, M (q̇⁺ − q̇⁻) = Σ J_iᵀ Λ_i; `None` if the
        /// active contacts are degenerate.
        pub fn impulse(
            q: &nalgebra::SVector<f64, NQ>,
            qd_minus: &nalgebra::SVector<f64, NQ>,
            active: &[bool; NC],
        ) -> Option<(nalgebra::SVector<f64, NQ>, [nalgebra::SVector<f64, DIM>; NC])> {
            match *active {
                #(#impulse_arms)*
                _ => impulse_any(q, qd_minus, active),
            }
        }

        /// [`impulse`] by the run-time masked Cholesky of Ω, for any active set.
        pub fn impulse_any(
            q: &nalgebra::SVector<f64, NQ>,
            qd_minus: &nalgebra::SVector<f64, NQ>,
            active: &[bool; NC],
        ) -> Option<(nalgebra::SVector<f64, NQ>, [nalgebra::SVector<f64, DIM>; NC])> {
            let t = impulse_terms(q, qd_minus);
            let lambda = solve_active(&t.omega, &t.rhs, active)?;
            Some((qd_minus + t.minv_jt * lambda, split(&lambda)))
        }
    }
}
